// jog.cpp - see jog.hpp.
#include <chrono>
#include <cstdio>
#include <cstring>

#include "console.hpp"

static void send_setpoint(console *c, bool cartesian, int axis, double speed)
{
  double v[6] = {0, 0, 0, 0, 0, 0};
  if (axis >= 0 && axis < 6) v[axis] = speed;
  char line[200], err[256];
  snprintf(line, sizeof line, "%s %.6g %.6g %.6g %.6g %.6g %.6g", cartesian ? "CVEL" : "JVEL", v[0], v[1],
           v[2], v[3], v[4], v[5]);
  dds_client_send_line(&c->dds, line, 1.0, nullptr, err, sizeof err);
}

static void jog_main(console *c)
{
  jog_module *j = &c->jog;
  std::unique_lock<std::mutex> lk(j->mu);
  while (!j->quit) {
    j->cv.wait_for(lk, std::chrono::milliseconds(50));
    if (j->quit) break;
    if (!j->active) continue;
    bool timeout = modicas_now() - j->last_msg > 0.25;
    bool lost = gh_holder(&c->gh) != j->client;
    bool cart = j->cartesian;
    int axis = j->axis;
    double speed = j->dir * (cart ? (axis < 3 ? c->limits.jog_mms : c->limits.jog_degs) : c->limits.jog_degs);
    if (timeout || lost) {
      j->active = false;
      j->stops++;
      lk.unlock();
      send_setpoint(c, cart, -1, 0);
      lk.lock();
      continue;
    }
    j->sent++;
    lk.unlock();
    send_setpoint(c, cart, axis, speed);
    lk.lock();
  }
}

int jog_start(console *c)
{
  c->jog.quit = false;
  c->jog.th = std::thread(jog_main, c);
  return 0;
}

void jog_stop_module(console *c)
{
  jog_release(c, c->jog.client);
  {
    std::lock_guard<std::mutex> g(c->jog.mu);
    c->jog.quit = true;
  }
  c->jog.cv.notify_all();
  if (c->jog.th.joinable()) c->jog.th.join();
}

int jog_request(console *c, uint32_t client, int axis, int dir, const std::string &mode, std::string *why)
{
  if (gh_holder(&c->gh) != client) {
    *why = "this browser does not hold control (take control first)";
    return -1;
  }
  if (axis < 0 || axis > 5 || (dir != 1 && dir != -1) || (mode != "jvel" && mode != "cvel")) {
    *why = "jog: axis 0..5, dir +1|-1, mode jvel|cvel";
    return -1;
  }
  jog_module *j = &c->jog;
  std::unique_lock<std::mutex> lk(j->mu);
  bool cart = mode == "cvel";
  bool changed = !j->active || j->axis != axis || j->dir != dir || j->cartesian != cart || j->client != client;
  j->active = true;
  j->client = client;
  j->axis = axis;
  j->dir = dir;
  j->cartesian = cart;
  j->last_msg = modicas_now();
  lk.unlock();
  if (changed) {   // the first set point at once, not at the next 50 ms tick
    double speed = dir * (cart ? (axis < 3 ? c->limits.jog_mms : c->limits.jog_degs) : c->limits.jog_degs);
    send_setpoint(c, cart, axis, speed);
  }
  return 0;
}

void jog_release(console *c, uint32_t client)
{
  jog_module *j = &c->jog;
  std::unique_lock<std::mutex> lk(j->mu);
  if (!j->active || j->client != client) return;
  j->active = false;
  j->stops++;
  bool cart = j->cartesian;
  lk.unlock();
  send_setpoint(c, cart, -1, 0);
}
