// gui_producer.hpp - the GUI producer (thesis 4.6.1): the console's HTTP and
// WebSocket server (civetweb). `GET /` the page, `GET /static/NAME` its
// assets, `GET /model.json` the arm's geometry (all from the www directory),
// `GET /ws` the WebSocket: one JSON object per text frame, always with
// "type" (docs/console.md). Each browser's message becomes an event: `cmd`
// goes to the event consumer (cev_submit), `take_control` / `release_control`
// / `grant_external` / `auth` to the GUI handler, `jog` / `jog_stop` to the
// jog module, `task` to the execution module of its panel. A browser that
// goes releases control and stops its jog.
//
// Contract: gui_producer_start returns 0 or -1 with a reason (the port is
// taken, the www directory is missing). gui_send / gui_broadcast may be
// called from any thread; a write to a browser is serialised per connection.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>

struct mg_context;
struct mg_connection;

struct ws_client {
  uint32_t id = 0;
  mg_connection *conn = nullptr;
  bool authed = false;          // may take control (loopback, or the token)
  std::string host;             // the browser's address
  std::string last_gui;         // the last `gui` message sent (sent on change)
  uint64_t tx_frames = 0;
  bool ready = false;
};

struct gui_producer {
  mg_context *ctx = nullptr;
  std::mutex mu;                // clients
  std::map<uint32_t, ws_client> clients;
  uint32_t next_id = 1;
  std::string www;
  int port = 0;
  std::string url;
};

struct console;
int gui_producer_start(console *c, std::string *err);
void gui_producer_stop(console *c);
// One text frame to a browser: 0, or -1 if it is gone.
int gui_send(console *c, uint32_t client, const std::string &text);
void gui_broadcast(console *c, const std::string &text);
// fn for each connected browser, under the clients' lock (fn may gui_write).
void gui_for_each(console *c, const std::function<void(ws_client &)> &fn);
// Inside gui_for_each only: a frame to that browser.
int gui_write(ws_client &w, const std::string &text);
size_t gui_count(console *c);
