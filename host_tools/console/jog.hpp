// jog.hpp - the jog module: JVEL (one joint) or CVEL (one Cartesian axis of
// the base frame) set points only while a jog button is held. A browser
// sends `jog` {axis 0..5, dir +1|-1, mode jvel|cvel} every 100 ms while the
// button is down; the module repeats the set point at 20 Hz and sends a zero
// set point (the arm ramps to rest) 250 ms after the last `jog`, at once on
// `jog_stop`, when the browser goes, or loses control. Should the console
// itself die, the target's cmd_timeout (0.1 s, [control]) ramps the arm to
// rest. Only the browser holding control may jog.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

struct jog_module {
  std::thread th;
  std::mutex mu;
  std::condition_variable cv;
  bool quit = false;
  bool active = false;
  uint32_t client = 0;
  int axis = 0, dir = 0;
  bool cartesian = false;
  double last_msg = 0;          // CLOCK_MONOTONIC [s]
  uint64_t sent = 0, stops = 0;
};

struct console;
int jog_start(console *c);
void jog_stop_module(console *c);
// A `jog` message: 0, or -1 with the reason.
int jog_request(console *c, uint32_t client, int axis, int dir, const std::string &mode,
                std::string *why);
// `jog_stop`, a browser gone, control lost: stops if that browser jogs.
void jog_release(console *c, uint32_t client);
