// The state machine's invariant check (core/runtime_check.h, TCL-ROB's
// tcl_rob_check): a runtime driven through its states by real commands on
// the `ideal` HAL satisfies every invariant; each invariant, broken on
// purpose in a copy of a consistent state, is reported by its own code; the
// assertion aborts naming it; and the cycle runs the check exactly in the
// builds that are meant to (the sanitizer build: MODICAS_STATE_CHECKS=1).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

extern "C" {
#include "core/config.h"
#include "core/runtime.h"
#include "core/runtime_check.h"
}

namespace {

struct Rt {
  std::unique_ptr<modicas_runtime> rt{new modicas_runtime};
  uint32_t seq = 0;

  Rt() {
    modicas_config cfg;
    config_defaults(&cfg);
    std::strncpy(cfg.hal, "ideal", sizeof(cfg.hal) - 1);
    char err[256];
    if (runtime_open(rt.get(), &cfg, err, sizeof err) != 0) ADD_FAILURE() << err;
  }
  ~Rt() { runtime_close(rt.get()); }

  command make(cmd_kind k) {
    command c;
    std::memset(&c, 0, sizeof c);
    c.kind = k;
    c.seq = ++seq;
    c.host = 1;
    if (k == CMD_INIT) {
      c.u.config.tcp[0] = NAN;
      c.u.config.tool_mass = NAN;
      c.u.config.tool_com[0] = NAN;
    }
    if (k == CMD_UNLOCK)
      for (int i = 0; i < 6; i++) c.u.unlock.release[i] = 1;
    return c;
  }
  // Hands the command to the cycle and runs `cycles` cycles.
  void send(const command &c, int cycles = 1) {
    ASSERT_EQ(runtime_submit(rt.get(), &c), 1);
    run(cycles);
  }
  void send(cmd_kind k, int cycles = 1) { send(make(k), cycles); }
  void run(int cycles) {
    for (int i = 0; i < cycles; i++) {
      if (runtime_cycle(rt.get())) hal_sim_step(rt->hal, rt->dt);  // as the sim executive
      ack a;
      while (runtime_pop_ack(rt.get(), &a)) {
      }
      telemetry_sample s;
      while (runtime_pop_telemetry(rt.get(), &s)) {
      }
    }
  }
  command ptp(double dq1_deg) {
    command c = make(CMD_PTP);
    for (int i = 0; i < 6; i++) c.u.ptp.q[i] = rt->robot.q[i];
    c.u.ptp.q[0] += dq1_deg * M_PI / 180.0;
    c.wait = 1;
    return c;
  }
};

// A consistent state of each kind, reached through commands.
enum class At { Config, Wait, Running, Moving, Ramp };

void reach(Rt &r, At at) {
  r.run(2);
  if (at == At::Config) return;
  r.send(CMD_INIT);
  if (at == At::Wait) return;
  r.send(CMD_START);
  r.send(CMD_UNLOCK, 2);
  if (at == At::Running) return;
  r.send(r.ptp(20.0), 50);
  if (at == At::Moving) return;
  r.send(CMD_ABORT);
}

}  // namespace

TEST(RuntimeCheck, EveryStateReachedByCommandsSatisfiesTheInvariants) {
  Rt r;
  modicas_runtime *rt = r.rt.get();
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  r.run(3);
  ASSERT_EQ(rt->state, SYS_CONFIG);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  r.send(CMD_INIT);
  ASSERT_EQ(rt->state, SYS_WAIT);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  r.send(CMD_UNLOCK);  // the emergency mode
  ASSERT_TRUE(rt->emergency);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  command lock = r.make(CMD_UNLOCK);
  std::memset(lock.u.unlock.release, 0, 6);
  r.send(lock);
  ASSERT_FALSE(rt->emergency);
  r.send(CMD_START);
  ASSERT_EQ(rt->state, SYS_RUNNING);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  r.send(CMD_UNLOCK, 2);
  command p = r.ptp(15.0);
  ASSERT_EQ(runtime_submit(rt, &p), 1);
  r.run(1);  // taken (INIT) and started (the INIT cycle) in one cycle
  EXPECT_EQ(rt->rob.sub, ROB_PTP) << rt->fault_reason;
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  r.run(20);
  ASSERT_EQ(rt->rob.sub, ROB_PTP) << rt->fault_reason;
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  // a new target for the active PTP: re-planned in place
  command p2 = r.ptp(5.0);
  ASSERT_EQ(runtime_submit(rt, &p2), 1);
  ASSERT_EQ(runtime_submit(rt, &p2), 1);  // the same again, in the same cycle: via INIT
  r.run(1);
  EXPECT_EQ(rt->rob.sub, ROB_PTP) << rt->fault_reason;
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  // a new target for the active controller alone: an in-place update, pending
  // only between the cycle's steps 5 and 6 (seen here on a copy of TCL-ROB)
  command p3 = r.ptp(-5.0);
  tcl_rob copy = rt->rob;
  tcl_rob_request(&copy, &p3);
  EXPECT_EQ(copy.pending_mode, ROB_PENDING_IN_PLACE);
  EXPECT_EQ(copy.sub, ROB_PTP);
  EXPECT_EQ(tcl_rob_check(&copy), ROB_INV_OK);
  r.run(30);
  r.send(CMD_ABORT);
  ASSERT_EQ(rt->rob.sub, ROB_RAMP);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  r.run(2000);
  EXPECT_EQ(rt->rob.sub, ROB_HOLD);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  r.send(CMD_STOP, 2000);
  ASSERT_EQ(rt->state, SYS_WAIT);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  r.send(CMD_EXIT);
  ASSERT_EQ(rt->state, SYS_EXIT);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
  runtime_close(rt);
  EXPECT_EQ(runtime_check_state(rt), RT_INV_OK);
}

namespace {

struct Breach {
  const char *what;
  At at;
  std::function<void(modicas_runtime *)> corrupt;
  int expect;
};

const std::vector<Breach> &breaches() {
  static const std::vector<Breach> b = {
      {"state beyond the enum", At::Wait, [](modicas_runtime *rt) { rt->state = (sys_state)7; },
       RT_INV_STATE_RANGE},
      {"INITIALIZATION after open", At::Config,
       [](modicas_runtime *rt) { rt->state = SYS_INIT; }, RT_INV_STATE_RANGE},
      {"closed in WAIT", At::Wait, [](modicas_runtime *rt) { rt->closed = 1; },
       RT_INV_CLOSED_NOT_EXIT},
      {"STOP pending in WAIT", At::Wait, [](modicas_runtime *rt) { rt->stop_requested = 1; },
       RT_INV_ENDING_OUTSIDE_RUNNING},
      {"EXIT pending in CONFIGURATION", At::Config,
       [](modicas_runtime *rt) { rt->exit_requested = 1; }, RT_INV_ENDING_OUTSIDE_RUNNING},
      {"HPL-FTS running in WAIT", At::Wait,
       [](modicas_runtime *rt) { rt->task[TASK_HPL_FTS].running = 1; },
       RT_INV_TASKS_OUTSIDE_RUNNING},
      {"TCL-ROB holding in WAIT", At::Wait, [](modicas_runtime *rt) { rt->rob.sub = ROB_HOLD; },
       RT_INV_TASKS_OUTSIDE_RUNNING},
      {"RUNNING with TCL-ROB stopped", At::Running,
       [](modicas_runtime *rt) { rt->task[TASK_TCL_ROB].running = 0; },
       RT_INV_RUNNING_WITHOUT_ROB},
      {"RUNNING with TCL-ROB OFF", At::Running, [](modicas_runtime *rt) { tcl_rob_off(&rt->rob); },
       RT_INV_RUNNING_WITHOUT_ROB},
      {"a brake released in CONFIGURATION", At::Config,
       [](modicas_runtime *rt) { rt->brake_release[2] = 1; }, RT_INV_BRAKES_IN_CONFIG},
      {"an owner in CONFIGURATION", At::Config, [](modicas_runtime *rt) { rt->owner = 5; },
       RT_INV_OWNER_IN_CONFIG},
      {"WAIT, brake released, no emergency", At::Wait,
       [](modicas_runtime *rt) { rt->brake_release[0] = 1; }, RT_INV_EMERGENCY},
      {"WAIT, emergency with the brakes applied", At::Wait,
       [](modicas_runtime *rt) { rt->emergency = 1; }, RT_INV_EMERGENCY},
      {"RUNNING in emergency mode", At::Running, [](modicas_runtime *rt) { rt->emergency = 1; },
       RT_INV_EMERGENCY},
      {"a fault reason without a fault", At::Wait,
       [](modicas_runtime *rt) { std::strcpy(rt->fault_reason, "stale"); }, RT_INV_FAULT_REASON},
      {"an unrecoverable fault in WAIT", At::Wait,
       [](modicas_runtime *rt) {
         rt->faults = FAULT_FATAL;
         std::strcpy(rt->fault_reason, "x");
       },
       RT_INV_FATAL_NOT_EXIT},
      {"sub-state beyond the enum", At::Running,
       [](modicas_runtime *rt) { rt->rob.sub = (rob_substate)42; }, ROB_INV_SUB_RANGE},
      {"INIT as the next sub-state", At::Moving, [](modicas_runtime *rt) { rt->rob.next = ROB_INIT; },
       ROB_INV_NEXT_RANGE},
      {"pending_mode beyond the enum", At::Running,
       [](modicas_runtime *rt) { rt->rob.pending_mode = (rob_pending)3; }, ROB_INV_PENDING_RANGE},
      {"a switch pending outside INIT", At::Moving,
       [](modicas_runtime *rt) {
         rt->rob.pending.kind = CMD_JVEL;
         rt->rob.pending_mode = ROB_PENDING_SWITCH;
       },
       ROB_INV_SWITCH_NOT_IN_INIT},
      {"a switch in INIT to another controller", At::Moving,
       [](modicas_runtime *rt) {
         rt->rob.pending.kind = CMD_JVEL;
         rt->rob.pending_mode = ROB_PENDING_SWITCH;
         rt->rob.sub = ROB_INIT;
         rt->rob.next = ROB_LIN;
       },
       ROB_INV_SWITCH_NOT_IN_INIT},
      {"an in-place update for another controller", At::Moving,
       [](modicas_runtime *rt) {
         rt->rob.pending.kind = CMD_CVEL;
         rt->rob.pending_mode = ROB_PENDING_IN_PLACE;
       },
       ROB_INV_IN_PLACE_OTHER_SUB},
      {"INIT with nothing pending towards PTP", At::Moving,
       [](modicas_runtime *rt) {
         rt->rob.sub = ROB_INIT;
         rt->rob.next = ROB_PTP;
       },
       ROB_INV_INIT_WITHOUT_TARGET},
      {"OFF with an active task", At::Wait, [](modicas_runtime *rt) { rt->rob.active_seq = 9; },
       ROB_INV_OFF_NOT_CLEAR},
      {"OFF with a set point left", At::Wait, [](modicas_runtime *rt) { rt->rob.qd_prev[4] = 1e-3; },
       ROB_INV_OFF_NOT_CLEAR},
      {"RAMP marked stopped", At::Ramp, [](modicas_runtime *rt) { rt->rob.stopped = 1; },
       ROB_INV_RAMP_STOPPED},
      {"guidance holding and braking", At::Running,
       [](modicas_runtime *rt) { rt->rob.gvf_holding = rt->rob.gvf_ramping = 1; },
       ROB_INV_GVF_HOLD_AND_RAMP},
  };
  return b;
}

}  // namespace

TEST(RuntimeCheck, EachBrokenInvariantIsReportedByItsOwnCode) {
  std::set<int> seen;
  for (const Breach &b : breaches()) {
    SCOPED_TRACE(b.what);
    Rt r;
    reach(r, b.at);
    modicas_runtime *rt = r.rt.get();
    if (b.at == At::Ramp) {
      ASSERT_EQ(rt->rob.sub, ROB_RAMP);
    }
    if (b.at == At::Moving) {
      ASSERT_EQ(rt->rob.sub, ROB_PTP);
    }
    ASSERT_EQ(runtime_check_state(rt), RT_INV_OK) << "the state before the corruption";
    std::unique_ptr<modicas_runtime> copy(new modicas_runtime);
    std::memcpy(static_cast<void *>(copy.get()), rt, sizeof *rt);
    b.corrupt(copy.get());
    EXPECT_EQ(runtime_check_state(copy.get()), b.expect)
        << runtime_invariant_name(runtime_check_state(copy.get()));
    seen.insert(b.expect);
  }
  // every invariant of both enums has a case here, and a name of its own
  std::set<std::string> names;
  for (int i = RT_INV_STATE_RANGE; i < RT_INV__END; i++) {
    EXPECT_TRUE(seen.count(i)) << "no case for " << runtime_invariant_name(i);
    names.insert(runtime_invariant_name(i));
  }
  for (int i = ROB_INV_SUB_RANGE; i < ROB_INV__END; i++) {
    EXPECT_TRUE(seen.count(i)) << "no case for " << runtime_invariant_name(i);
    names.insert(runtime_invariant_name(i));
  }
  EXPECT_EQ(names.size(), (size_t)(RT_INV__END - 1 + ROB_INV__END - ROB_INV_SUB_RANGE));
  EXPECT_EQ(names.count("?"), 0u);
  EXPECT_STREQ(runtime_invariant_name(RT_INV__END), "?");
  EXPECT_STREQ(runtime_invariant_name(ROB_INV__END), "?");
}

TEST(RuntimeCheckDeathTest, TheAssertionAbortsNamingTheInvariant) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  Rt r;
  reach(r, At::Wait);
  runtime_assert_state(r.rt.get(), "test");  // consistent: returns
  r.rt->faults = FAULT_FATAL;
  std::strcpy(r.rt->fault_reason, "x");
  EXPECT_DEATH(runtime_assert_state(r.rt.get(), "test"),
               "state invariant violated \\(test\\): an unrecoverable fault latched outside EXIT");
}

TEST(RuntimeCheckDeathTest, TheCycleChecksExactlyInTheBuildsThatEnableIt) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  // The library and this test are built with the same flags: the sanitizer
  // build (MODICAS_STATE_CHECKS=1) checks in the cycle, the release build not.
  EXPECT_EQ(runtime_state_checks_enabled(), MODICAS_STATE_CHECKS);
  Rt r;
  reach(r, At::Wait);
  // a corruption the cycle itself would not trip over: TCL-ROB holding in WAIT
  // (TCL-ROB runs only in RUNNING)
  r.rt->rob.sub = ROB_HOLD;
  if (runtime_state_checks_enabled()) {
    EXPECT_DEATH(runtime_cycle(r.rt.get()),
                 "state invariant violated \\(cycle start\\): a task loop runs");
  } else {
    EXPECT_EQ(runtime_cycle(r.rt.get()), 1);
    EXPECT_EQ(r.rt->state, SYS_WAIT);
  }
}
