// gui_producer.cpp - see gui_producer.hpp.
#include <civetweb.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <sys/stat.h>

#include "console.hpp"

using nlohmann::json;

namespace {
console *con_of(const mg_connection *conn)
{
  return static_cast<console *>(mg_get_user_data(mg_get_context(conn)));
}

const char *mime_of(const std::string &p)
{
  auto ends = [&](const char *e) {
    size_t n = strlen(e);
    return p.size() >= n && p.compare(p.size() - n, n, e) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".json")) return "application/json";
  if (ends(".png")) return "image/png";
  if (ends(".svg")) return "image/svg+xml";
  return "application/octet-stream";
}

int send_path(mg_connection *conn, const std::string &path)
{
  struct stat st;
  if (stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    mg_send_http_error(conn, 404, "not found");
    return 404;
  }
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string body = ss.str();
  mg_send_http_ok(conn, mime_of(path), (long long)body.size());
  mg_write(conn, body.data(), body.size());
  return 200;
}

int on_index(mg_connection *conn, void *)
{
  console *c = con_of(conn);
  return send_path(conn, c->gui.www + "/index.html");
}

int on_static(mg_connection *conn, void *)
{
  console *c = con_of(conn);
  const mg_request_info *ri = mg_get_request_info(conn);
  std::string uri = ri->local_uri ? ri->local_uri : "";
  const std::string pre = "/static/";
  if (uri.compare(0, pre.size(), pre) != 0) {
    mg_send_http_error(conn, 404, "not found");
    return 404;
  }
  std::string name = uri.substr(pre.size());
  if (name.empty() || name.find("..") != std::string::npos || name[0] == '/') {
    mg_send_http_error(conn, 404, "not found");
    return 404;
  }
  return send_path(conn, c->gui.www + "/" + name);
}

int on_model(mg_connection *conn, void *)
{
  console *c = con_of(conn);
  return send_path(conn, c->gui.www + "/model.json");
}

// ---- the WebSocket ----------------------------------------------------------------

int ws_connect(const mg_connection *conn, void *) { (void)conn; return 0; }

bool token_ok(console *c, const char *query)
{
  if (c->token.empty()) return true;
  if (!query) return false;
  char v[128];
  if (mg_get_var(query, strlen(query), "token", v, sizeof v) <= 0) return false;
  return c->token == v;
}

void ws_ready(mg_connection *conn, void *)
{
  console *c = con_of(conn);
  const mg_request_info *ri = mg_get_request_info(conn);
  ws_client w;
  w.conn = conn;
  w.host = ri->remote_addr;
  w.authed = token_ok(c, ri->query_string);
  uint32_t id;
  {
    std::lock_guard<std::mutex> g(c->gui.mu);
    id = c->gui.next_id++;
    w.id = id;
    c->gui.clients[id] = w;
  }
  mg_set_user_connection_data(conn, reinterpret_cast<void *>(static_cast<uintptr_t>(id)));
  json h;
  gui_for_each(c, [&](ws_client &x) {
    if (x.id != id) return;
  });
  {
    ws_client copy;
    gui_for_each(c, [&](ws_client &x) {
      if (x.id == id) copy = x;
    });
    h = gh_hello(c, copy);
  }
  gui_for_each(c, [&](ws_client &x) {
    if (x.id != id) return;
    gui_write(x, h.dump());
    x.ready = true;
  });
  gh_broadcast_control(c);
}

struct route {
  console *c;
  uint32_t client;
};

void on_cev_reply(void *ctx, const cev_reply *r)
{
  route *rt = static_cast<route *>(ctx);
  static const char *names[] = {"accepted", "done", "failed", "error"};
  json j = {{"type", "reply"}, {"id", r->id}, {"status", names[r->status & 3]}, {"code", r->code},
            {"reason", r->reason}, {"data", r->data}};
  gui_send(rt->c, rt->client, j.dump());
  if (r->status != CEV_ACCEPTED) delete rt;
}

void send_error(console *c, uint32_t id, const json &msg, const std::string &why)
{
  json j = {{"type", "reply"}, {"id", msg.value("id", (uint64_t)0)}, {"status", "error"}, {"code", 0},
            {"reason", why}, {"data", ""}};
  gui_send(c, id, j.dump());
}

void handle(console *c, uint32_t id, const json &m)
{
  std::string type = m.value("type", "");
  std::string why;
  if (type == "cmd") {
    cev_request rq;
    memset(&rq, 0, sizeof rq);
    rq.source = CEV_SRC_GUI;
    rq.client = id;
    rq.id = m.value("id", (uint64_t)0);
    std::string line = m.value("line", "");
    if (line.size() >= sizeof rq.line) return send_error(c, id, m, "line too long");
    snprintf(rq.line, sizeof rq.line, "%s", line.c_str());
    rq.wait = m.value("wait", false) ? 1 : 0;
    route *rt = new route{c, id};
    if (cev_submit(c, &rq, on_cev_reply, rt) != 0) {
      delete rt;
      send_error(c, id, m, "busy: the event consumer's queue is full");
    }
  } else if (type == "take_control") {
    if (gh_take_control(c, id, &why) != 0) send_error(c, id, m, why);
  } else if (type == "release_control") {
    gh_release_control(c, id);
  } else if (type == "jog") {
    int dir = m.value("dir", 0);
    if (jog_request(c, id, m.value("axis", -1), dir, m.value("mode", "jvel"), &why) != 0)
      send_error(c, id, m, why);
  } else if (type == "jog_stop") {
    jog_release(c, id);
  } else if (type == "task") {
    if (exec_dispatch(c, id, m, &why) != 0) send_error(c, id, m, why);
  } else if (type == "grant_external") {
    if (gh_holder(&c->gh) != id) return send_error(c, id, m, "this browser does not hold control");
    c->external_granted = m.value("on", false) ? 1 : 0;
  } else if (type == "auth") {
    bool ok = !c->token.empty() && m.value("token", "") == c->token;
    if (c->token.empty()) ok = true;
    gui_for_each(c, [&](ws_client &w) {
      if (w.id == id) {
        w.authed = ok;
        w.last_gui.clear();
      }
    });
    if (!ok) send_error(c, id, m, "wrong token");
    gui_send(c, id, json{{"type", "auth"}, {"ok", ok}}.dump());
  } else if (type == "ping") {
    gui_send(c, id, json{{"type", "pong"}, {"t", m.value("t", 0.0)}, {"now", modicas_now()}}.dump());
  } else {
    send_error(c, id, m, "unknown message type '" + type + "'");
  }
}

int ws_data(mg_connection *conn, int bits, char *data, size_t len, void *)
{
  console *c = con_of(conn);
  uint32_t id = (uint32_t) reinterpret_cast<uintptr_t>(mg_get_user_connection_data(conn));
  int op = bits & 0xf;
  if (op == MG_WEBSOCKET_OPCODE_CONNECTION_CLOSE) return 0;
  if (op != MG_WEBSOCKET_OPCODE_TEXT) return 1;
  json m;
  try {
    m = json::parse(std::string(data, len));
  } catch (const std::exception &e) {
    gui_send(c, id, json{{"type", "reply"}, {"id", 0}, {"status", "error"}, {"code", 0},
                         {"reason", std::string("not JSON: ") + e.what()}, {"data", ""}}.dump());
    return 1;
  }
  if (!m.is_object() || !m.contains("type")) {
    send_error(c, id, json::object(), "a message is a JSON object with \"type\"");
    return 1;
  }
  try {
    handle(c, id, m);
  } catch (const std::exception &e) {
    send_error(c, id, m, std::string("bad message: ") + e.what());
  }
  return 1;
}

void ws_close(const mg_connection *conn, void *)
{
  console *c = con_of(conn);
  uint32_t id = (uint32_t) reinterpret_cast<uintptr_t>(mg_get_user_connection_data(conn));
  jog_release(c, id);          // leaving the page stops the arm
  {
    std::lock_guard<std::mutex> g(c->gui.mu);
    c->gui.clients.erase(id);
  }
  gh_release_control(c, id);
}
}  // namespace

int gui_write(ws_client &w, const std::string &text)
{
  mg_lock_connection(w.conn);
  int rc = mg_websocket_write(w.conn, MG_WEBSOCKET_OPCODE_TEXT, text.data(), text.size());
  mg_unlock_connection(w.conn);
  if (rc > 0) w.tx_frames++;
  return rc > 0 ? 0 : -1;
}

int gui_send(console *c, uint32_t client, const std::string &text)
{
  std::lock_guard<std::mutex> g(c->gui.mu);
  auto it = c->gui.clients.find(client);
  if (it == c->gui.clients.end()) return -1;
  return gui_write(it->second, text);
}

void gui_broadcast(console *c, const std::string &text)
{
  std::lock_guard<std::mutex> g(c->gui.mu);
  for (auto &kv : c->gui.clients)
    if (kv.second.ready) gui_write(kv.second, text);
}

void gui_for_each(console *c, const std::function<void(ws_client &)> &fn)
{
  std::lock_guard<std::mutex> g(c->gui.mu);
  for (auto &kv : c->gui.clients) fn(kv.second);
}

size_t gui_count(console *c)
{
  std::lock_guard<std::mutex> g(c->gui.mu);
  return c->gui.clients.size();
}

int gui_producer_start(console *c, std::string *err)
{
  struct stat st;
  if (stat((c->gui.www + "/index.html").c_str(), &st) != 0) {
    *err = "no page in " + c->gui.www + " (index.html; --www DIR)";
    return -1;
  }
  mg_init_library(MG_FEATURES_WEBSOCKET);
  if (!mg_check_feature(MG_FEATURES_WEBSOCKET)) {
    *err = "this civetweb has no WebSocket support";
    return -1;
  }
  std::string ports = c->opt.http;
  const char *options[] = {"listening_ports", ports.c_str(), "num_threads", "24",
                           "websocket_timeout_ms", "3600000", "enable_keep_alive", "yes", nullptr};
  mg_callbacks cb;
  memset(&cb, 0, sizeof cb);
  c->gui.ctx = mg_start(&cb, c, options);
  if (!c->gui.ctx) {
    *err = "cannot listen on " + ports + " (taken, or not an address of this machine)";
    return -1;
  }
  mg_set_request_handler(c->gui.ctx, "/$", on_index, nullptr);
  mg_set_request_handler(c->gui.ctx, "/index.html$", on_index, nullptr);
  mg_set_request_handler(c->gui.ctx, "/static/", on_static, nullptr);
  mg_set_request_handler(c->gui.ctx, "/model.json$", on_model, nullptr);
  mg_set_websocket_handler(c->gui.ctx, "/ws$", ws_connect, ws_ready, ws_data, ws_close, nullptr);
  mg_server_port sp[4];
  int n = mg_get_server_ports(c->gui.ctx, 4, sp);
  c->gui.port = n > 0 ? sp[0].port : 0;
  return 0;
}

void gui_producer_stop(console *c)
{
  if (c->gui.ctx) mg_stop(c->gui.ctx);
  c->gui.ctx = nullptr;
}
