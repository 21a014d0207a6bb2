// exec.cpp - see exec.h.
#include <chrono>
#include <cstring>

#include "console.hpp"

using nlohmann::json;

bool exec_context::holds_control() const { return gh_holder(&c_->gh) == client_; }

bool exec_context::stopping() const { return slot_ && slot_->stop.load(); }

bool exec_context::sleep(double s) const
{
  if (!slot_) {
    std::this_thread::sleep_for(std::chrono::duration<double>(s));
    return true;
  }
  std::unique_lock<std::mutex> lk(slot_->mu);
  return !slot_->cv.wait_for(lk, std::chrono::duration<double>(s), [&] { return slot_->stop.load(); });
}

void exec_context::progress(double p, const std::string &text) const
{
  if (slot_) slot_->progress = p;
  broadcast(json{{"type", "task"}, {"panel", panel_}, {"state", "running"}, {"progress", p}, {"text", text}});
}

void exec_context::send(const json &msg) const { gui_send(c_, client_, msg.dump()); }
void exec_context::broadcast(const json &msg) const { gui_broadcast(c_, msg.dump()); }

int exec_context::latest(uint16_t loop, modicas_tel *out) const { return dds_client_latest(&c_->dds, loop, out); }

namespace {
struct pending {
  std::mutex mu;
  std::condition_variable cv;
  bool final = false;
  cev_reply r{};
};
void on_reply(void *ctx, const cev_reply *r)
{
  auto *sp = static_cast<std::shared_ptr<pending> *>(ctx);
  std::shared_ptr<pending> p = *sp;
  bool fin = r->status != CEV_ACCEPTED;
  {
    std::lock_guard<std::mutex> g(p->mu);
    if (fin) {
      p->r = *r;
      p->final = true;
    }
  }
  p->cv.notify_all();
  if (fin) delete sp;
}
}  // namespace

cev_status exec_context::command(const std::string &line, bool wait, cev_reply *out) const
{
  cev_reply dummy;
  if (!out) out = &dummy;
  memset(out, 0, sizeof *out);
  cev_request rq;
  memset(&rq, 0, sizeof rq);
  rq.source = CEV_SRC_GUI;
  rq.client = client_;
  snprintf(rq.line, sizeof rq.line, "%s", line.c_str());
  rq.wait = wait ? 1 : 0;
  auto p = std::make_shared<pending>();
  auto *sp = new std::shared_ptr<pending>(p);
  if (cev_submit(c_, &rq, on_reply, sp) != 0) {
    delete sp;
    out->status = CEV_ERROR;
    snprintf(out->reason, sizeof out->reason, "busy: the event consumer's queue is full");
    return CEV_ERROR;
  }
  std::unique_lock<std::mutex> lk(p->mu);
  for (;;) {
    if (p->final) {
      *out = p->r;
      return out->status;
    }
    if (stopping()) {
      out->status = CEV_ERROR;
      snprintf(out->reason, sizeof out->reason, "stopped");
      return CEV_ERROR;
    }
    p->cv.wait_for(lk, std::chrono::milliseconds(20));
  }
}

static void end_task(console *c, const std::string &panel, exec_slot *s)
{
  (void)c;
  (void)panel;
  if (!s->th.joinable()) return;
  {
    std::lock_guard<std::mutex> g(s->mu);
    s->stop = true;
  }
  s->cv.notify_all();
  s->th.join();
}

int exec_register(console *c, std::unique_ptr<exec_module> m)
{
  std::lock_guard<std::mutex> g(c->exec.mu);
  std::string p = m->panel();
  if (c->exec.slots.count(p)) return -1;
  auto s = std::make_unique<exec_slot>();
  s->module = std::move(m);
  c->exec.slots[p] = std::move(s);
  return 0;
}

static const char *result_name(exec_result r)
{
  return r == EXEC_DONE ? "done" : r == EXEC_STOPPED ? "stopped" : "failed";
}

int exec_dispatch(console *c, uint32_t client, const json &msg, std::string *why)
{
  std::string panel = msg.value("panel", "");
  std::string action = msg.value("action", "");
  std::lock_guard<std::mutex> g(c->exec.mu);
  auto it = c->exec.slots.find(panel);
  if (it == c->exec.slots.end()) {
    *why = "no execution module for panel '" + panel + "'";
    return -1;
  }
  exec_slot *s = it->second.get();
  if (action == "stop") {
    end_task(c, panel, s);
    return 0;
  }
  exec_context ctx(c, panel, client, nullptr);
  std::unique_ptr<exec_task> t;
  try {
    t = s->module->on_message(ctx, msg);
  } catch (const std::exception &e) {
    *why = std::string("panel ") + panel + ": " + e.what();
    return -1;
  }
  if (!t) return 0;
  if (!ctx.holds_control()) {
    *why = "this browser does not hold control (take control first)";
    return -1;
  }
  end_task(c, panel, s);   // a new task of a panel ends its old one
  s->stop = false;
  s->running = true;
  s->progress = 0;
  s->state = "running";
  gui_broadcast(c, json{{"type", "task"}, {"panel", panel}, {"state", "running"}, {"progress", 0.0},
                        {"text", ""}}.dump());
  exec_task *raw = t.release();
  s->th = std::thread([c, panel, s, client, raw] {
    std::unique_ptr<exec_task> task(raw);
    exec_context tctx(c, panel, client, s);
    std::string text;
    exec_result r;
    try {
      r = task->run(tctx, &text);
    } catch (const std::exception &e) {
      r = EXEC_FAILED;
      text = e.what();
    }
    if (r != EXEC_FAILED && s->stop.load()) r = EXEC_STOPPED;
    s->state = result_name(r);
    s->running = false;
    gui_broadcast(c, json{{"type", "task"}, {"panel", panel}, {"state", result_name(r)},
                          {"progress", r == EXEC_DONE ? 1.0 : s->progress}, {"text", text}}.dump());
  });
  return 0;
}

void exec_stop(console *c, const std::string &panel)
{
  std::lock_guard<std::mutex> g(c->exec.mu);
  auto it = c->exec.slots.find(panel);
  if (it != c->exec.slots.end()) end_task(c, panel, it->second.get());
}

void exec_shutdown(console *c)
{
  std::lock_guard<std::mutex> g(c->exec.mu);
  for (auto &kv : c->exec.slots) end_task(c, kv.first, kv.second.get());
}

bool exec_motion_blanked(console *c)
{
  std::lock_guard<std::mutex> g(c->exec.mu);
  for (auto &kv : c->exec.slots)
    if (kv.second->running.load() && kv.second->module->blanks_motion()) return true;
  return false;
}

json exec_panels(console *c)
{
  std::lock_guard<std::mutex> g(c->exec.mu);
  json j = json::object();
  for (auto &kv : c->exec.slots) j[kv.first] = kv.second->state;
  return j;
}
