// The paced sim clock (--clock sim --pace P): after a stall the schedule
// restarts from the late cycle instead of running the next cycles back to
// back (executive.h). Wall-clock peers (CAN heartbeats, DDS leases) rely on
// simulated time never running faster than P x wall time over any stretch.
//
// Only lower bounds on wall time are asserted: a busy machine can make a run
// slower, never faster, so these checks do not depend on the machine's load.
#include <gtest/gtest.h>

#include <time.h>

#include <cstring>
#include <memory>
#include <string>

extern "C" {
#include "comm/cpm.h"
#include "core/config.h"
#include "core/executive.h"
#include "core/runtime.h"
#include "core/scenario.h"
}

namespace {

double nowS() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Stall {
  int calls = 0;
  int at = 0;            // the poll call that stalls
  double seconds = 0.0;  // for how long
  double t_resumed = 0;  // wall clock when the stall ended
  double t_end = 0;      // wall clock of the last poll call
  int calls_after = 0;   // poll calls after the stall
};

void stallOnce(void *user, cpm *, double) {
  auto *s = static_cast<Stall *>(user);
  s->calls++;
  if (s->calls == s->at) {
    timespec ts{0, static_cast<long>(s->seconds * 1e9)};
    nanosleep(&ts, nullptr);
    s->t_resumed = nowS();
  } else if (s->calls > s->at) {
    s->calls_after++;
    s->t_end = nowS();
  }
}

// Runs the ideal HAL for `sim_s` seconds of simulated time at `pace` with a
// stall in the poll hook of cycle `at`.
void runPaced(double pace, double sim_s, int at, double stall_s, Stall *s, exec_stats *st) {
  static std::unique_ptr<modicas_runtime> rt(new modicas_runtime);
  static std::unique_ptr<scenario> sc(new scenario);
  modicas_config cfg;
  config_defaults(&cfg);
  std::strncpy(cfg.hal, "ideal", sizeof(cfg.hal) - 1);
  char err[512];
  ASSERT_EQ(config_validate(&cfg, err, sizeof err), 0) << err;
  std::string text = "@0 INIT\nt=" + std::to_string(sim_s) + " EXIT\n";
  ASSERT_EQ(scenario_parse(sc.get(), text.c_str(), "test", err, sizeof err), 0) << err;
  ASSERT_EQ(runtime_open(rt.get(), &cfg, err, sizeof err), 0) << err;
  cpm parser;
  cpm_init(&parser, rt.get());
  s->at = at;
  s->seconds = stall_s;
  exec_options eo{};
  eo.pace = pace;
  eo.max_time = sim_s + 1.0;
  eo.poll = stallOnce;
  eo.poll_user = s;
  ASSERT_EQ(executive_run(rt.get(), &parser, sc.get(), &eo, st), 0);
}

}  // namespace

TEST(ExecutivePace, AStallIsNotCaughtUpByRunningFaster) {
  // 1 kHz, 0.4 s simulated at real time; cycle 100 stalls for 0.15 s. Caught
  // up, the remaining 0.3 s of simulated time would take only 0.15 s of wall
  // time and the run 0.4 s; restarted, they take 0.3 s and the run >= 0.55 s.
  Stall s;
  std::unique_ptr<exec_stats> st(new exec_stats);
  runPaced(1.0, 0.4, 100, 0.15, &s, st.get());
  ASSERT_GT(s.calls_after, 250);
  EXPECT_GE(st->pace_resyncs, 1u);
  double after_sim = s.calls_after * 1e-3;  // simulated time after the stall
  double after_wall = s.t_end - s.t_resumed;
  EXPECT_GE(after_wall, 0.97 * after_sim - 0.002)
      << "after the stall the run went " << after_sim / after_wall << "x real time";
  EXPECT_GE(st->wall_time, 0.4 + 0.15 - 0.005);
}

TEST(ExecutivePace, PaceTwoRunsAtMostTwiceRealTime) {
  // The same at --pace 2: after the stall, simulated time advances at most
  // twice as fast as the wall clock.
  Stall s;
  std::unique_ptr<exec_stats> st(new exec_stats);
  runPaced(2.0, 0.4, 100, 0.1, &s, st.get());
  EXPECT_GE(st->pace_resyncs, 1u);
  double after_sim = s.calls_after * 1e-3;
  double after_wall = s.t_end - s.t_resumed;
  EXPECT_GE(after_wall, 0.97 * after_sim / 2.0 - 0.002);
  EXPECT_GE(st->wall_time, 0.4 / 2.0 + 0.1 - 0.005);
}
