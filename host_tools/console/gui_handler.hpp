// gui_handler.hpp - the GUI handler (thesis 4.6.4): what each browser may
// show and use. It keeps control ownership (one browser holds control; the
// others watch read-only; it is released when that browser goes) and runs
// the loop that updates every page: `tel` (decimated to opt.tel_hz, sent as
// soon as a new packet arrives once the interval has passed), `status`
// (10 Hz) and, per browser when it changes, `gui` {enabled: {widget: bool}}:
// the command/state table of Fig. 4.6 (firmware/core/command.c,
// cmd_allowed; the target checks again), control, and the motion widgets
// blanked while an execution module's task asks for it (calibration).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

struct gui_handler {
  std::mutex mu;
  uint32_t holder = 0;          // browser id holding control, 0 none
  std::string holder_host;
  std::thread th;
  bool quit = false;
  std::condition_variable cv;
  double lateness_us = -1;      // the target's last wake-up lateness (GET timing, 1 Hz)
  double late_max_us = -1;
  double rate_rob = 0, rate_fts = 0, rate_cycle = 0;
  uint64_t tel_sent = 0;
};

struct console;
struct ws_client;
int gui_handler_start(console *c);
void gui_handler_stop(console *c);
uint32_t gh_holder(gui_handler *g);
// take_control: 0, or -1 with the reason (read-only browser, held by another).
int gh_take_control(console *c, uint32_t client, std::string *why);
void gh_release_control(console *c, uint32_t client);
// The `hello` message for a new browser.
nlohmann::json gh_hello(console *c, const ws_client &w);
// The widgets the page may enable for this browser (by the state of the
// latest telemetry; state -1: no telemetry).
nlohmann::json gh_enabled(console *c, uint32_t client, bool authed, int state);
// Sends `control` to every browser (after a change of holder).
void gh_broadcast_control(console *c);
