// event_consumer.cpp - console_event.h and event_consumer.hpp.
#include <cmath>
#include <cstdio>
#include <cstring>

#include "console.hpp"
#include "proto_text.h"

static void reply(const cev_item &it, cev_status st, int code, const char *reason, const char *data)
{
  cev_reply r;
  memset(&r, 0, sizeof r);
  r.id = it.rq.id;
  r.status = st;
  r.code = code;
  snprintf(r.reason, sizeof r.reason, "%s", reason ? reason : "");
  snprintf(r.data, sizeof r.data, "%s", data ? data : "");
  if (it.fn) it.fn(it.ctx, &r);
}

// A GET's values at this edge: rad -> deg, m -> mm; GET state: the state's name.
static void format_get(const modicas_result &res, char *out, size_t len)
{
  out[0] = 0;
  if (!res.entry) return;
  if (strcmp(res.entry->tag, "GET_STATE") == 0) {
    int n = 0;
    const double *s = modicas_reply_get(&res, "state", &n);
    snprintf(out, len, "%s", s && n == 1 ? proto_state_name((int)s[0]) : "?");
    return;
  }
  const proto_layout &L = res.entry->reply;
  size_t k = 0;
  for (int i = 0; i < L.nfields; i++) {
    const proto_lfield &f = L.f[i];
    double scale = 1;
    if (strcmp(f.unit, "rad") == 0) scale = 180.0 / M_PI;
    else if (strcmp(f.unit, "m") == 0) scale = 1000.0;
    for (int j = 0; j < f.n && f.slot + j < res.done.ndata; j++) {
      int w = snprintf(out + k, len - k, "%s%.6g", k ? " " : "", res.done.data[f.slot + j] * scale);
      if (w < 0 || (size_t)w >= len - k) return;
      k += (size_t)w;
    }
  }
}

// Who may command: 0, or -1 with the reason.
static int authorized(console *c, const cev_request &rq, char *why, size_t len)
{
  if (rq.source == CEV_SRC_EXTERNAL) {
    if (!cev_external_granted(c)) {
      snprintf(why, len, "external control is not granted (the console's switch, or --allow-external)");
      return -1;
    }
    return 0;
  }
  if (gh_holder(&c->gh) != rq.client) {
    snprintf(why, len, "this browser does not hold control (take control first)");
    return -1;
  }
  return 0;
}

static void finish(const cev_item &it, int rc, const modicas_result &res, const char *err)
{
  if (rc == MODICAS_OK) {
    char data[CEV_DATA_MAX];
    format_get(res, data, sizeof data);
    reply(it, CEV_DONE, 0, "", data);
  } else if (rc == MODICAS_E_REFUSED) {
    reply(it, CEV_FAILED, res.done.code, res.done.reason[0] ? res.done.reason : err, "");
  } else if (rc == MODICAS_E_TASK) {
    reply(it, CEV_FAILED, res.task.code, res.task.reason[0] ? res.task.reason : err, "");
  } else {
    reply(it, CEV_FAILED, 0, err, "");
  }
}

static double timeout_for(const proto_command &pc, int wait)
{
  if (wait) return 3600;              // a waited task: as long as it takes (STOP ends it)
  if (pc.kind == PROTO_CMD_INIT) return 30;
  return 5;
}

static void worker_main(console *c, int idx)
{
  event_consumer *ev = &c->ev;
  cev_worker &w = ev->workers[idx];
  std::unique_lock<std::mutex> lk(ev->mu);
  for (;;) {
    w.cv.wait(lk, [&] { return ev->quit || w.has; });
    if (ev->quit && !w.has) return;
    cev_item it = w.item;
    w.has = false;
    lk.unlock();
    proto_command pc;
    char err[256] = "";
    modicas_result res;
    memset(&res, 0, sizeof res);
    int rc;
    if (proto_text_command(it.rq.line, &pc, err, sizeof err) != 0) {
      reply(it, CEV_ERROR, 0, err, "");
    } else {
      rc = modicas_send_command(c->dds.task[idx], &pc, MODICAS_WAIT, timeout_for(pc, 1), &res, err,
                                sizeof err);
      if (rc == MODICAS_OK || rc == MODICAS_E_TASK ||
          (rc == MODICAS_E_TIMEOUT && res.done.kind == PROTO_ACK_CMD_DONE))
        reply(it, CEV_ACCEPTED, 0, "", "");
      finish(it, rc, res, err);
    }
    lk.lock();
    w.busy = false;
  }
}

static void consumer_main(console *c)
{
  event_consumer *ev = &c->ev;
  std::unique_lock<std::mutex> lk(ev->mu);
  for (;;) {
    ev->cv.wait(lk, [&] { return ev->quit || !ev->q.empty(); });
    if (ev->quit) {
      while (!ev->q.empty()) {
        cev_item it = ev->q.front();
        ev->q.pop_front();
        lk.unlock();
        reply(it, CEV_ERROR, 0, "the console is shutting down", "");
        lk.lock();
      }
      return;
    }
    cev_item it = ev->q.front();
    ev->q.pop_front();
    lk.unlock();

    char why[256] = "";
    proto_command pc;
    if (authorized(c, it.rq, why, sizeof why) != 0) {
      reply(it, CEV_ERROR, 0, why, "");
    } else if (proto_text_command(it.rq.line, &pc, why, sizeof why) != 0) {
      reply(it, CEV_ERROR, 0, why, "");
    } else if (it.rq.wait) {
      lk.lock();
      int k = -1;
      for (int i = 0; i < DDS_TASK_CLIENTS; i++)
        if (!ev->workers[i].busy) {
          k = i;
          break;
        }
      if (k >= 0) {
        ev->workers[k].busy = true;
        ev->workers[k].has = true;
        ev->workers[k].item = it;
        ev->workers[k].cv.notify_one();
      }
      lk.unlock();
      if (k < 0) reply(it, CEV_FAILED, PROTO_ERR_BUSY, "too many waited tasks in flight", "");
    } else {
      modicas_result res;
      memset(&res, 0, sizeof res);
      std::unique_lock<std::mutex> g(c->dds.cmd_lock);
      int rc = modicas_send_command(c->dds.cmd, &pc, 0, timeout_for(pc, 0), &res, why, sizeof why);
      g.unlock();
      finish(it, rc, res, why);
    }
    lk.lock();
  }
}

int event_consumer_start(console *c)
{
  c->ev.quit = false;
  c->ev.th = std::thread(consumer_main, c);
  for (int i = 0; i < DDS_TASK_CLIENTS; i++) c->ev.workers[i].th = std::thread(worker_main, c, i);
  return 0;
}

void event_consumer_stop(console *c)
{
  {
    std::lock_guard<std::mutex> g(c->ev.mu);
    c->ev.quit = true;
  }
  c->ev.cv.notify_all();
  for (auto &w : c->ev.workers) w.cv.notify_all();
  if (c->ev.th.joinable()) c->ev.th.join();
  // A waiter still blocked in a task (libmodicas cannot be interrupted) is
  // left to the process's end; its participant is then not closed.
  std::lock_guard<std::mutex> g(c->ev.mu);
  for (int i = 0; i < DDS_TASK_CLIENTS; i++) {
    cev_worker &w = c->ev.workers[i];
    if (!w.th.joinable()) continue;
    if (w.busy) {
      w.th.detach();
      c->dds.task_abandoned[i] = true;
    } else {
      c->ev.mu.unlock();
      w.th.join();
      c->ev.mu.lock();
    }
  }
}

extern "C" int cev_submit(struct console *c, const cev_request *rq, cev_reply_fn fn, void *ctx)
{
  std::lock_guard<std::mutex> g(c->ev.mu);
  if (c->ev.quit || c->ev.q.size() >= CEV_QUEUE_MAX) return -1;
  cev_item it;
  it.rq = *rq;
  it.rq.line[CEV_LINE_MAX - 1] = 0;
  it.fn = fn;
  it.ctx = ctx;
  c->ev.q.push_back(it);
  c->ev.cv.notify_one();
  return 0;
}

extern "C" int cev_external_granted(const struct console *c)
{
  return c->opt.allow_external || c->external_granted.load();
}
