// The state machine of Fig. 4.10 and the command table of Fig. 4.6, driven
// through the real path (scenario -> command parser -> cycle) on the
// `ideal` HAL.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>

#include "runtime_harness.hpp"

using namespace modicas_test;

namespace {

// A valid line for every command of Table 4.1.
const std::map<cmd_kind, std::string> kLine = {
    {CMD_ABORT, "ABORT"},
    {CMD_CVEL, "CVEL 0 0 0 0 0 0"},
    {CMD_EXIT, "EXIT"},
    {CMD_GET, "GET joints"},
    {CMD_GVF, "GVF axis l=0,1,0"},
    {CMD_INIT, "INIT"},
    {CMD_JVEL, "JVEL 0 0 0 0 0 0"},
    {CMD_LIN, "LIN 0 600 500 0 0 0"},
    {CMD_PTP, "PTP 0 30 90 0 60 0"},
    {CMD_RESET, "RESET"},
    {CMD_SET, "SET ik dls"},
    {CMD_START, "START"},
    {CMD_STOP, "STOP"},
    {CMD_TRK, "TRK"},
    {CMD_UNLOCK, "UNLOCK"},
};

// Scenario prefix that brings the target into a state.
std::string reach(sys_state s) {
  switch (s) {
    case SYS_CONFIG: return "";
    case SYS_WAIT: return "@0 INIT\n";
    case SYS_RUNNING: return "@0 INIT\n@1 START\n";
    default: return "";
  }
}
int prefixCommands(sys_state s) { return s == SYS_CONFIG ? 0 : (s == SYS_WAIT ? 1 : 2); }

sys_state stateAt(const RunResult &r, uint64_t tick) {
  for (const auto &s : r.tel)
    if (s.tick == tick) return (sys_state)s.state;
  return SYS__COUNT;
}

}  // namespace

TEST(RuntimeStates, StartsInConfigurationAfterInitialization) {
  RunResult r = runScenario("ideal", "@3 EXIT\n");
  ASSERT_EQ(r.error, "");
  ASSERT_FALSE(r.tel.empty());
  EXPECT_EQ(r.tel.front().state, SYS_CONFIG);
  EXPECT_EQ(r.final_state, SYS_EXIT);
  EXPECT_EQ(r.rc, 0);
}

TEST(RuntimeStates, EveryTransitionOfFigure410) {
  // CONFIG -INIT-> WAIT -START-> RUNNING -STOP-> WAIT -START-> RUNNING -EXIT-> EXIT
  RunResult r = runScenario("ideal",
                            "@0 INIT\n@10 START\n@20 UNLOCK\n@30 STOP\n@200 START\n@300 EXIT\n");
  ASSERT_EQ(r.error, "");
  EXPECT_TRUE(r.has(1, ACK_INIT_DONE));
  EXPECT_EQ(stateAt(r, 5), SYS_WAIT);
  EXPECT_EQ(stateAt(r, 15), SYS_RUNNING);
  EXPECT_EQ(stateAt(r, 199), SYS_WAIT);      // STOP ramps (nothing moved) and leaves
  EXPECT_EQ(stateAt(r, 250), SYS_RUNNING);
  EXPECT_EQ(r.final_state, SYS_EXIT);
  // In WAIT after STOP the brakes are applied and the servos off.
  for (const auto &s : r.tel)
    if (s.tick > 60 && s.tick < 200) {
      EXPECT_EQ(s.servo_on, 0);
      EXPECT_EQ(s.brakes_released, 0);
    }
  // Running: servos on.
  for (const auto &s : r.tel)
    if (s.tick > 15 && s.tick < 30) {
      EXPECT_EQ(s.servo_on, 1);
    }
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;
  EXPECT_LT(r.tel.back().tick, 400u);  // EXIT ramped and ended promptly
  EXPECT_EQ(r.rc, 0);
}

TEST(RuntimeStates, ExitFromConfigurationAndFromWait) {
  RunResult a = runScenario("ideal", "@5 EXIT\n");
  EXPECT_EQ(a.final_state, SYS_EXIT);
  EXPECT_LE(a.tel.back().tick, 6u);
  RunResult b = runScenario("ideal", "@0 INIT\n@5 EXIT\n");
  EXPECT_EQ(b.final_state, SYS_EXIT);
  EXPECT_LE(b.tel.back().tick, 6u);
}

TEST(RuntimeStates, ExitWhileMovingRampsDownFirst) {
  // JVEL set points refreshed every 50 ms (the timeout is 100 ms)
  std::string text = "@0 INIT\n@1 START\n@2 UNLOCK\n";
  for (int k = 3; k < 500; k += 50) text += "@" + std::to_string(k) + " JVEL 20 0 0 0 0 0\n";
  text += "@500 EXIT\n";
  RunResult r = runScenario("ideal", text);
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.final_state, SYS_EXIT);
  // It moved, then decelerated to zero before the brakes came on.
  double vmax = 0;
  for (const auto &s : r.tel) vmax = std::max(vmax, std::fabs(s.qd_cmd[0]));
  EXPECT_GT(vmax, 0.3);
  const auto &last = r.tel.back();
  EXPECT_GT(last.tick, 500u);
  for (int i = 0; i < 6; i++) EXPECT_EQ(last.qd_cmd[i], 0.0);
}

TEST(RuntimeStates, RecoverableFaultGoesToWaitWithTheSourceAndNeedsReset) {
  RunResult r = runScenario("ideal",
                            "@0 INIT\n@1 START\n@2 UNLOCK\n@3 JVEL 10 0 0 0 0 0\n"
                            "@100 FAULT drive 2\n"
                            "@200 START\n"       // seq 5: refused, fault latched
                            "@210 RESET\n"       // seq 6
                            "@220 START\n"       // seq 7: accepted
                            "@300 EXIT\n");
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(stateAt(r, 150), SYS_WAIT);
  EXPECT_TRUE(r.has(5, ACK_CMD_FAIL, ERR_FAULT_ACTIVE));
  const ack *fail = r.find(5, ACK_CMD_FAIL);
  ASSERT_NE(fail, nullptr);
  EXPECT_NE(std::string(fail->reason).find("E1"), std::string::npos) << fail->reason;
  // the unsolicited fault report names the joint
  bool reported = false;
  for (const auto &a : r.acks)
    if (a.seq == 0 && a.kind == ACK_CMD_FAIL && std::string(a.reason).find("E1") != std::string::npos)
      reported = true;
  EXPECT_TRUE(reported);
  EXPECT_TRUE(r.has(6, ACK_CMD_DONE));
  EXPECT_TRUE(r.has(7, ACK_CMD_DONE));
  EXPECT_EQ(stateAt(r, 250), SYS_RUNNING);
  EXPECT_EQ(r.final_state, SYS_EXIT);
}

TEST(RuntimeStates, UnrecoverableFaultGoesToExit) {
  RunResult r = runScenario("ideal", "@0 INIT\n@1 START\n@50 FAULT read 1000\n@900 GET joints\n");
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.final_state, SYS_EXIT);
  EXPECT_TRUE(r.faults & FAULT_FATAL);
  EXPECT_LT(r.tel.back().tick, 100u);  // fatal within RT_READ_FAIL_FATAL cycles
  EXPECT_EQ(r.rc, 1);
}

TEST(RuntimeStates, EmergencyModeReleasesBrakesWithServosOff) {
  RunResult r = runScenario("ideal", "@0 INIT\n@5 UNLOCK\n@50 START\n@60 UNLOCK lock\n@70 START\n@80 EXIT\n");
  ASSERT_EQ(r.error, "");
  for (const auto &s : r.tel)
    if (s.tick > 6 && s.tick < 50) {
      EXPECT_EQ(s.state, SYS_WAIT);
      EXPECT_EQ(s.servo_on, 0);
      EXPECT_EQ(s.brakes_released, 0x3f);
    }
  EXPECT_TRUE(r.has(3, ACK_CMD_FAIL, ERR_BRAKES));  // START refused while unlocked
  EXPECT_TRUE(r.has(5, ACK_CMD_DONE));              // START after locking
  EXPECT_EQ(stateAt(r, 75), SYS_RUNNING);
}

// The state x command table of Fig. 4.6 / 4.10 (thesis 4.3.1), written out
// here as a literal, NOT derived from cmd_allowed(): a one-token change in
// firmware/core/command.c's table must fail this test. 1 = the state takes
// the command.
//   CONFIG  (4.3.1): the host's configuration, INIT; "INIT ... has to be
//           executed before any other commands can be used" (4.2.2).
//           Departure (today's table): GET (read-only) and EXIT (a host may
//           end the session without configuring it) are also taken.
//   WAIT    (4.3.1): reconfiguration (SET, INIT again), the reset after an
//           error (RESET), the emergency mode (UNLOCK with the servos off),
//           START into running; GET and EXIT as in every live state.
//   RUNNING (4.3.1): "all system functions" - every command but INIT (the
//           configuration belongs to CONFIG/WAIT), RESET (a fault leaves
//           running first: RESET is a WAIT command) and START (already
//           running).
//   INITIALIZATION and EXIT take nothing.
// (The PDF's figures are not in the text copy of the thesis; the columns
// follow its text, 4.2.2 and 4.3.1, and the comment in command.c.)
const std::map<cmd_kind, std::array<int, SYS__COUNT>> kTable = {
    //               INIT CONFIG WAIT RUNNING EXIT
    {CMD_ABORT,  {{0,   0,     0,   1,      0}}},
    {CMD_CVEL,   {{0,   0,     0,   1,      0}}},
    {CMD_EXIT,   {{0,   1,     1,   1,      0}}},  // CONFIG: departure (see above)
    {CMD_GET,    {{0,   1,     1,   1,      0}}},  // CONFIG: departure (see above)
    {CMD_GVF,    {{0,   0,     0,   1,      0}}},
    {CMD_INIT,   {{0,   1,     1,   0,      0}}},
    {CMD_JVEL,   {{0,   0,     0,   1,      0}}},
    {CMD_LIN,    {{0,   0,     0,   1,      0}}},
    {CMD_PTP,    {{0,   0,     0,   1,      0}}},
    {CMD_RESET,  {{0,   0,     1,   0,      0}}},
    {CMD_SET,    {{0,   0,     1,   1,      0}}},
    {CMD_START,  {{0,   0,     1,   0,      0}}},
    {CMD_STOP,   {{0,   0,     0,   1,      0}}},
    {CMD_TRK,    {{0,   0,     0,   1,      0}}},
    {CMD_UNLOCK, {{0,   0,     1,   1,      0}}},
};

TEST(RuntimeStates, TheCommandTableIsFigure46) {
  static_assert(SYS_INIT == 0 && SYS_CONFIG == 1 && SYS_WAIT == 2 && SYS_RUNNING == 3 &&
                    SYS_EXIT == 4 && SYS__COUNT == 5,
                "the table's columns");
  ASSERT_EQ(kTable.size(), (size_t)CMD__COUNT - 1);  // every command but CMD_NONE
  ASSERT_EQ(kLine.size(), kTable.size());
  for (int s = 0; s < SYS__COUNT; s++) {
    EXPECT_FALSE(cmd_allowed((sys_state)s, CMD_NONE)) << sys_state_name((sys_state)s);
    for (const auto &[k, row] : kTable)
      EXPECT_EQ(cmd_allowed((sys_state)s, k) != 0, row[s] != 0)
          << cmd_name(k) << " in " << sys_state_name((sys_state)s);
  }
}

// The runtime's replies against the same literal table, through the real
// path: a command the state does not take gets CMD-FAIL WRONG_STATE and
// changes nothing; one it takes gets a reply that is not WRONG_STATE (it may
// still be refused for its own reason: brakes, TRK without a registration).
TEST(RuntimeStates, EveryCommandIsRefusedInEveryStateThatDoesNotTakeIt) {
  int refused = 0, taken = 0;
  for (sys_state s : {SYS_CONFIG, SYS_WAIT, SYS_RUNNING}) {
    for (const auto &[k, line] : kLine) {
      ASSERT_EQ(kTable.count(k), 1u);
      const bool takes = kTable.at(k)[s] != 0;
      std::string text = reach(s) + "@5 " + line + "\n@20 EXIT\n";
      RunResult r = runScenario("ideal", text);
      ASSERT_EQ(r.error, "") << text;
      uint32_t seq = prefixCommands(s) + 1;
      ASSERT_TRUE(r.find(seq, ACK_CMD_DONE) != nullptr || r.find(seq, ACK_CMD_FAIL) != nullptr)
          << cmd_name(k) << " in " << sys_state_name(s) << ": no reply";
      if (!takes) {
        EXPECT_TRUE(r.has(seq, ACK_CMD_FAIL, ERR_WRONG_STATE))
            << cmd_name(k) << " in " << sys_state_name(s);
        EXPECT_FALSE(r.has(seq, ACK_CMD_DONE)) << cmd_name(k) << " in " << sys_state_name(s);
        EXPECT_EQ(stateAt(r, 10), s) << cmd_name(k) << " changed the state";
        refused++;
      } else {
        EXPECT_FALSE(r.has(seq, ACK_CMD_FAIL, ERR_WRONG_STATE))
            << cmd_name(k) << " refused in " << sys_state_name(s);
        taken++;
      }
    }
  }
  // the table's counts in these three states: 3 + 7 + 12 taken
  EXPECT_EQ(taken, 22);
  EXPECT_EQ(refused, 3 * 15 - 22);
}

TEST(RuntimeStates, OnlyTheInitHostMayCommand) {
  RunResult r = runScenario("ideal", "@0 INIT\n@5 HOST 2\n@6 START\n@7 GET joints\n@8 HOST 1\n@9 START\n@20 EXIT\n");
  ASSERT_EQ(r.error, "");
  EXPECT_TRUE(r.has(2, ACK_CMD_FAIL, ERR_NOT_OWNER));
  EXPECT_TRUE(r.has(3, ACK_CMD_DONE));  // GET is fine for anyone
  EXPECT_TRUE(r.has(4, ACK_CMD_DONE));
  EXPECT_EQ(stateAt(r, 15), SYS_RUNNING);
}

TEST(RuntimeStates, MotionNeedsReleasedBrakesAndTrkNeedsARegistration) {
  RunResult r = runScenario("ideal", "@0 INIT\n@1 START\n@5 PTP 0 30 90 0 60 0\n@6 GVF axis l=0,1,0\n@7 TRK\n@20 EXIT\n");
  EXPECT_TRUE(r.has(3, ACK_CMD_FAIL, ERR_BRAKES));
  EXPECT_TRUE(r.has(4, ACK_CMD_FAIL, ERR_BRAKES));
  EXPECT_TRUE(r.has(5, ACK_CMD_FAIL, ERR_NOT_AVAILABLE));  // no [nav] registration
  ASSERT_NE(r.find(5, ACK_CMD_FAIL), nullptr);
  EXPECT_NE(std::string(r.find(5, ACK_CMD_FAIL)->reason).find("registration"), std::string::npos);
}

TEST(RuntimeStates, ImplausibleCommandsAreRefusedWithTheirOwnCodeAndChangeNothing) {
  RunResult r = runScenario("ideal",
                            "@0 INIT\n@1 START\n@2 UNLOCK\n"
                            "@5 PTP 0 30 90 0 170 0\n"        // W2 beyond 165 deg
                            "@6 JVEL 500 0 0 0 0 0\n"         // above qd_max
                            "@7 PTP 0 30 90 0 60 0 vmax=1000 amax=10\n"
                            "@8 PTP 0 30 90 0 60 0 vmax=10 amax=100000\n"
                            "@9 LIN 5000 0 0 0 0 0\n"         // outside the workspace
                            "@10 CVEL nan 0 0 0 0 0\n"
                            "@40 EXIT\n");
  ASSERT_EQ(r.error, "");
  EXPECT_TRUE(r.has(4, ACK_CMD_FAIL, ERR_JOINT_LIMIT));
  EXPECT_TRUE(r.has(5, ACK_CMD_FAIL, ERR_VEL_LIMIT));
  EXPECT_TRUE(r.has(6, ACK_CMD_FAIL, ERR_VEL_LIMIT));
  EXPECT_TRUE(r.has(7, ACK_CMD_FAIL, ERR_ACC_LIMIT));
  EXPECT_TRUE(r.has(8, ACK_CMD_FAIL, ERR_WORKSPACE));
  EXPECT_TRUE(r.has(9, ACK_CMD_FAIL, ERR_NOT_FINITE));
  // nothing moved
  const auto &first = r.tel.front();
  for (const auto &s : r.tel) {
    EXPECT_EQ(s.substate == ROB_HOLD || s.substate == ROB_OFF || s.substate == ROB_INIT ||
                  s.substate == ROB_RAMP, true);
    for (int i = 0; i < 6; i++) EXPECT_NEAR(s.q[i], first.q[i], 1e-12);
  }
}
