// The `pa10_can` master against the virtual drives of pa10-sim, in-process
// (tests/unit/can_fake_bus.hpp): modicasd's real path (scenario -> command
// parser -> cycle -> HAL) over the CAN profile without a CAN socket, so that
// start-up, the cycle, every fault and its reaction are checked here in
// milliseconds and deterministically. The vcan tests (tests/vcan) run the
// same over real sockets in a VM.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "can_fake_bus.hpp"
#include "runtime_harness.hpp"

extern "C" {
#include "can_cia402.h"
#include "can_fault.h"
#include "can_pdo.h"
}

using namespace modicas_test;
using can_test::Captured;
using can_test::FakeBus;

namespace {

constexpr double kRate = 250.0;
constexpr double kDt = 1.0 / kRate;
const double kHome[6] = {0, 30, 90, 0, 60, 0};
const double kLong[6] = {60, 0, 60, 60, 30, 60};

const char *kRecover =
    "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 60 0 60 60 30 60\n"
    "t=1.6 RESET\nt=1.7 START\nt=1.8 UNLOCK\nt=1.9 PTP 0 30 90 0 60 0 wait\ndone+0.1 EXIT\n";
const char *kRecoverLate =
    "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 60 0 60 60 30 60\n"
    "t=1.5 RESET\nt=2.2 RESET\nt=2.3 START\nt=2.4 UNLOCK\nt=2.5 PTP 0 30 90 0 60 0 wait\n"
    "done+0.1 EXIT\n";
const char *kLongExit = "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 60 0 60 60 30 60 wait\ndone+0.1 EXIT\n";

// gtest's stderr capture, with a record of whether it is on, so that the
// fixture's teardown can end a capture that a failed ASSERT left running
// (a second CaptureStderr while one is active is undefined in gtest).
bool &capturing() {
  static bool on = false;
  return on;
}
void captureStderr() {
  if (capturing()) testing::internal::GetCapturedStderr();
  testing::internal::CaptureStderr();
  capturing() = true;
}
std::string capturedStderr() {
  if (!capturing()) return "";
  capturing() = false;
  return testing::internal::GetCapturedStderr();
}

struct CanRun {
  RunResult r;
  std::string err;  // what pa10_can printed (its fault log and summary)
  std::vector<Captured> log;
  std::vector<can_fault_event> faults;
  pa10_can_stats stats{};
  std::string install_error;
};

CanRun runCan(const std::string &scn, const std::vector<std::string> &faults = {},
              bool fd = false, const std::string &spec = "vcan0", double max_time = 30.0) {
  CanRun out;
  FakeBus b;
  out.install_error =
      can_test::install(b, faults, fd, kDt, spec.find("multi_axis") != std::string::npos);
  if (!out.install_error.empty()) return out;
  captureStderr();
  out.r = runScenario(
      "pa10_can", scn,
      [&](modicas_config &c) {
        std::strncpy(c.can_iface, spec.c_str(), sizeof(c.can_iface) - 1);
        c.rate_hz = kRate;
      },
      max_time);
  out.err = capturedStderr();
  // the runtime closes the HAL on every path; if it did not, close it here
  // so that this run's failure stays this test's
  hal_instance *can = hal_find("pa10_can");
  if (can && can->opened) {
    ADD_FAILURE() << "runScenario left the pa10_can HAL open";
    hal_close(can);
  }
  out.log = b.log;
  for (int i = 0; i < pa10_can_fault_count(); i++) {
    can_fault_event e;
    pa10_can_fault_get(i, &e);
    out.faults.push_back(e);
  }
  pa10_can_stats_get(&out.stats);
  can_test::uninstall(b);
  return out;
}

double deg(double r) { return r * 180.0 / M_PI; }

// Largest deviation of the last sample from want [deg]; +inf without samples
// (a run that failed must fail the comparison, not read past the end).
double finalDev(const RunResult &r, const double want[6]) {
  if (r.tel.empty()) return INFINITY;
  double m = 0;
  for (int i = 0; i < 6; i++) m = std::max(m, std::fabs(deg(r.tel.back().q[i]) - want[i]));
  return m;
}

// First telemetry row with any of the fault bits.
const telemetry_sample *firstFault(const RunResult &r, uint32_t bits) {
  for (const auto &s : r.tel)
    if (s.faults & bits) return &s;
  return nullptr;
}

// Ticks from the injection at t_inject to the detection.
long detectionCycles(const RunResult &r, uint32_t bits, double t_inject) {
  const telemetry_sample *s = firstFault(r, bits);
  if (!s) return -1;
  return std::lround((s->t - t_inject) / kDt);
}

bool ackAt(const RunResult &r, cmd_kind k, ack_kind a, double t) {
  for (const auto &x : r.acks)
    if (x.cmd == k && x.kind == a && std::fabs((double)x.tick * kDt - t) < 0.5 * kDt) return true;
  return false;
}

// Brakes at once: the detection cycle leaves RUNNING with every brake applied.
void expectBrakesAtOnce(const RunResult &r, uint32_t bits) {
  const telemetry_sample *s = firstFault(r, bits);
  ASSERT_NE(s, nullptr);
  EXPECT_NE(s->state, SYS_RUNNING);
  EXPECT_EQ(s->brakes_released, 0);
}

std::vector<Captured> fromMaster(const std::vector<Captured> &log, bool master) {
  std::vector<Captured> v;
  for (const auto &c : log)
    if (c.from_master == master) v.push_back(c);
  return v;
}

}  // namespace

// Every CAN test leaves the process as it found it, whether it passed or
// failed: the pa10_can HAL instance closed, the fake bus uninstalled, the
// stderr capture ended. A test that ASSERTs out between hal_open() and
// hal_close() used to leave the instance open; every later CAN test then
// failed with "HAL instance not open (or already open)" and one segfaulted.
// The bus of a test that installs its own is the fixture's (bus_), so that
// it outlives the test body until the teardown has closed the HAL over it.
class CanFixture : public testing::Test {
 protected:
  FakeBus bus_;
  void TearDown() override {
    hal_instance *can = hal_find("pa10_can");
    if (can && can->opened) {
      if (!HasFailure()) ADD_FAILURE() << "the test left the pa10_can HAL open";
      hal_close(can);
    }
    if (can_test::bus()) can_test::uninstall(*can_test::bus());
    capturedStderr();
  }
};
class CanEndToEnd : public CanFixture {};
class CanFaults : public CanFixture {};

// ---- start-up, the cycle, the end -----------------------------------------------------

TEST_F(CanEndToEnd, StartUpResetsConfiguresVerifiesAndStartsEveryNode) {
  CanRun c = runCan("@2 EXIT\n");
  ASSERT_EQ(c.install_error, "");
  ASSERT_EQ(c.r.error, "");
  EXPECT_EQ(c.r.rc, 0);
  auto m = fromMaster(c.log, true);
  ASSERT_FALSE(m.empty());
  // the first frame: NMT reset node, all nodes
  EXPECT_EQ(m[0].m.id, CANP_COB_NMT);
  EXPECT_EQ(m[0].m.data[0], CANP_NMT_RESET_NODE);
  EXPECT_EQ(m[0].m.data[1], 0);
  // every drive: identity read, csv mode written and read back; then NMT start
  for (int j = 0; j < 6; j++) {
    bool read_product = false, wrote_mode = false, read_mode = false;
    for (const auto &f : m) {
      if (f.m.id != CANP_COB_SDO_RX + CANP_NODE_DRIVE(j)) continue;
      uint16_t idx = can_get_u16(f.m.data + 1);
      uint8_t sub = f.m.data[3];
      if (f.m.data[0] == 0x40 && idx == CANP_OD_IDENTITY && sub == 2) read_product = true;
      if (f.m.data[0] == 0x2F && idx == CANP_OD_MODES && f.m.data[4] == CANP_MODE_CSV) wrote_mode = true;
      if (f.m.data[0] == 0x40 && idx == CANP_OD_MODES_DISPLAY) read_mode = true;
    }
    EXPECT_TRUE(read_product && wrote_mode && read_mode) << "drive " << j;
  }
  size_t start = 0;
  for (size_t i = 0; i < m.size(); i++)
    if (m[i].m.id == CANP_COB_NMT && m[i].m.data[0] == CANP_NMT_START) start = i;
  ASSERT_GT(start, 0u);
  for (size_t i = start; i < m.size(); i++)
    EXPECT_NE(m[i].m.id & 0x780u, CANP_COB_SDO_RX) << "no SDO after NMT start";
}

TEST_F(CanEndToEnd, EveryCycleSendsSixRpdosThenSyncAndGetsSixTpdosAndTheFtSample) {
  CanRun c = runCan("@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 20 20 80 10 50 10 wait\ndone+0.1 EXIT\n");
  ASSERT_EQ(c.r.rc, 0) << c.r.fault_reason;
  std::vector<size_t> syncs;
  for (size_t i = 0; i < c.log.size(); i++)
    if (c.log[i].from_master && c.log[i].m.id == CANP_COB_SYNC) syncs.push_back(i);
  // the start-up SYNC of hal_open, one per cycle, then the servo-off
  // write(s) of EXIT and hal_close's own
  ASSERT_GE(syncs.size(), c.r.tel.size() + 2);
  ASSERT_LE(syncs.size(), c.r.tel.size() + 4);
  for (size_t k = 0; k < syncs.size(); k++)
    EXPECT_EQ(c.log[syncs[k]].m.data[0], canp_sync_next((uint8_t)(k % CANP_SYNC_OVERFLOW)))
        << "SYNC counter " << k;
  for (size_t k = 0; k < c.r.tel.size(); k++) {
    int rpdo[7] = {0}, tpdo[7] = {0}, fts = 0;
    for (size_t i = syncs[k] + 1; i < syncs[k + 1]; i++) {
      const can_msg &f = c.log[i].m;
      if (c.log[i].from_master && f.id > CANP_COB_RPDO1 && f.id <= CANP_COB_RPDO1 + 6) {
        EXPECT_EQ(f.len, 8);
        rpdo[f.id - CANP_COB_RPDO1]++;
      }
      if (!c.log[i].from_master && f.id > CANP_COB_TPDO1 && f.id <= CANP_COB_TPDO1 + 6)
        tpdo[f.id - CANP_COB_TPDO1]++;
      if (f.id == CANP_COB_TPDO1 + CANP_NODE_FTS || f.id == CANP_COB_TPDO2 + CANP_NODE_FTS) fts++;
    }
    for (int n = 1; n <= 6; n++) {
      EXPECT_EQ(rpdo[n], 1) << "cycle " << k << " node " << n;
      EXPECT_EQ(tpdo[n], 1) << "cycle " << k << " node " << n;
    }
    EXPECT_EQ(fts, 2) << "cycle " << k;
  }
}

TEST_F(CanEndToEnd, PtpOverCanFollowsTheSamePathAsTheIdealPlantInProcess) {
  const char *scn = "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 20 20 80 10 50 10 wait\ndone+0.1 EXIT\n";
  CanRun c = runCan(scn);
  RunResult ideal = runScenario("ideal", scn, [](modicas_config &cfg) { cfg.rate_hz = kRate; });
  ASSERT_EQ(c.r.rc, 0) << c.r.fault_reason;
  ASSERT_EQ(ideal.rc, 0);
  ASSERT_EQ(c.r.tel.size(), ideal.tel.size());
  double worst = 0;
  for (size_t k = 0; k < ideal.tel.size(); k++)
    for (int i = 0; i < 6; i++)
      worst = std::max(worst, std::fabs(c.r.tel[k].q[i] - ideal.tel[k].q[i]));
  // positions travel in whole microradians: a few of them, never more
  EXPECT_LT(worst, 2e-5);
  const double want[6] = {20, 20, 80, 10, 50, 10};
  EXPECT_LT(finalDev(c.r, want), 0.01);
}

TEST_F(CanEndToEnd, LinOverCanReachesItsTarget) {
  CanRun c = runCan(
      "@0 INIT\n@1 START\n@2 UNLOCK\n@3 LIN 100 600 350 180 0 0 wait\ndone+0.1 EXIT\n");
  ASSERT_EQ(c.r.rc, 0) << c.r.fault_reason;
  ASSERT_FALSE(c.r.tel.empty());
  const auto &s = c.r.tel.back();
  EXPECT_NEAR(s.tcp_p[0], 0.100, 5e-4);
  EXPECT_NEAR(s.tcp_p[1], 0.600, 5e-4);
  EXPECT_NEAR(s.tcp_p[2], 0.350, 5e-4);
}

TEST_F(CanEndToEnd, CanFdRunsOneGroupRpdoAndOneFtFrameAndTheSameMotion) {
  CanRun c = runCan("@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 20 20 80 10 50 10 wait\ndone+0.1 EXIT\n",
                    {}, true, "vcan0,fd");
  ASSERT_EQ(c.r.rc, 0) << c.r.fault_reason;
  int group = 0, single = 0, fts16 = 0, fts2 = 0;
  for (const auto &f : c.log) {
    if (f.from_master && f.m.id == CANP_COB_RPDO_GROUP) {
      EXPECT_EQ(f.m.len, 48);
      EXPECT_TRUE(f.m.flags & CAN_MSG_FD);
      EXPECT_TRUE(f.m.flags & CAN_MSG_BRS);
      group++;
    }
    if (f.from_master && f.m.id > CANP_COB_RPDO1 && f.m.id <= CANP_COB_RPDO1 + 6) single++;
    if (f.m.id == CANP_COB_TPDO1 + CANP_NODE_FTS && f.m.len == 16) fts16++;
    if (f.m.id == CANP_COB_TPDO2 + CANP_NODE_FTS) fts2++;
  }
  EXPECT_GE(group, (int)c.r.tel.size() + 2);
  EXPECT_LE(group, (int)c.r.tel.size() + 4);
  EXPECT_EQ(single, 0);
  EXPECT_GT(fts16, 0);
  EXPECT_EQ(fts2, 0);
  const double want[6] = {20, 20, 80, 10, 50, 10};
  EXPECT_LT(finalDev(c.r, want), 0.01);
}

TEST_F(CanEndToEnd, CanFdNeedsAnFdInterface) {
  FakeBus &b = bus_;
  ASSERT_EQ(can_test::install(b, {}, true, kDt), "");
  b.mtu = CAN_MTU;
  captureStderr();
  RunResult r = runScenario("pa10_can", "@1 EXIT\n", [](modicas_config &c) {
    std::strcpy(c.can_iface, "vcan0,fd");
    c.rate_hz = kRate;
  });
  std::string err = capturedStderr();
  can_test::uninstall(b);
  EXPECT_NE(err.find("vcan0: not CAN FD capable (MTU 16"), std::string::npos) << err;
  EXPECT_NE(r.error.find("open failed"), std::string::npos) << r.error;
}

TEST_F(CanEndToEnd, ServoOnlyWhileRunningAndBrakesOnlyAfterUnlock) {
  CanRun c = runCan("@0 INIT\n@10 START\n@30 UNLOCK\n@50 STOP\n@70 EXIT\n");
  ASSERT_EQ(c.r.rc, 0) << c.r.fault_reason;
  for (const auto &s : c.r.tel) {
    uint32_t servo = s.drive_bits & HAL_DRV_SERVO_ON, brake = s.drive_bits & HAL_DRV_BRAKE_ON;
    if (s.tick < 10) {               // CONFIG, WAIT
      EXPECT_FALSE(servo) << s.tick;
    }
    if (s.tick >= 14 && s.tick < 50) {  // 402: 3 steps + 1 report
      EXPECT_TRUE(servo) << s.tick;
    }
    if (s.tick < 31) {                 // until UNLOCK
      EXPECT_TRUE(brake) << s.tick;
    }
    if (s.tick >= 32 && s.tick < 50) {
      EXPECT_FALSE(brake) << s.tick;
    }
    if (s.tick >= 56) {               // after the ramp of STOP
      EXPECT_FALSE(servo) << s.tick;
    }
  }
}

TEST_F(CanEndToEnd, EmergencyModeReleasesTheBrakesWithTheServosOff) {
  CanRun c = runCan("@0 INIT\n@5 UNLOCK\n@20 UNLOCK lock\n@30 EXIT\n");
  ASSERT_EQ(c.r.rc, 0) << c.r.fault_reason;
  for (const auto &s : c.r.tel) {
    EXPECT_FALSE(s.drive_bits & HAL_DRV_SERVO_ON) << s.tick;
    if (s.tick >= 7 && s.tick < 20) {
      EXPECT_FALSE(s.drive_bits & HAL_DRV_BRAKE_ON) << s.tick;
    }
    if (s.tick >= 22) {
      EXPECT_TRUE(s.drive_bits & HAL_DRV_BRAKE_ON) << s.tick;
    }
  }
}

TEST_F(CanEndToEnd, AfterExitTheNodesSendOnlyHeartbeats) {
  FakeBus &b = bus_;
  ASSERT_EQ(can_test::install(b, {}, false, kDt), "");
  captureStderr();
  RunResult r = runScenario("pa10_can", "@0 INIT\n@1 START\n@2 UNLOCK\n@3 JVEL 5 0 0 0 0 0\n@50 EXIT\n",
                            [](modicas_config &c) {
                              std::strcpy(c.can_iface, "vcan0");
                              c.rate_hz = kRate;
                            });
  capturedStderr();
  ASSERT_EQ(r.rc, 0) << r.fault_reason;
  size_t end = b.log.size();
  b.advance(1000000000ull);  // one more second on the bus
  can_test::uninstall(b);
  // the master's last frame: NMT enter pre-operational
  size_t last = 0;
  for (size_t i = 0; i < end; i++)
    if (b.log[i].from_master) last = i;
  ASSERT_LT(last, end);
  ASSERT_TRUE(b.log[last].from_master);
  EXPECT_EQ(b.log[last].m.id, CANP_COB_NMT);
  EXPECT_EQ(b.log[last].m.data[0], CANP_NMT_PREOP);
  int hb = 0;
  for (size_t i = last + 1; i < b.log.size(); i++) {
    EXPECT_EQ(b.log[i].m.id & 0x780u, CANP_COB_HEARTBEAT) << "frame 0x" << std::hex << b.log[i].m.id;
    EXPECT_EQ(b.log[i].m.data[0], CANP_NMT_PREOPERATIONAL);
    hb++;
  }
  EXPECT_GE(hb, 7 * 9);  // 7 nodes, 10 Hz, one second
  // the last set points before that: servos off, brakes applied
  for (size_t i = last; i-- > 0;) {
    if (b.log[i].m.id == CANP_COB_RPDO1 + 1) {
      canp_drive_rx rx;
      ASSERT_EQ(canp_unpack_drive_rx(b.log[i].m.data, b.log[i].m.len, &rx), 0);
      EXPECT_EQ(rx.pa10, 0);
      EXPECT_EQ(rx.target_velocity, 0);
      break;
    }
  }
}

// ---- faults: detection time, reaction, report, recovery --------------------------------

TEST_F(CanFaults, EmcyIsADriveFaultInOneCycleBrakesAtOnceAndResetsThroughTheControlword) {
  CanRun c = runCan(kRecover, {"at 1.0 emcy S2 0x2310"});
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE, 1.0), 1);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_EMCY);
  EXPECT_EQ(c.faults[0].node, 2);
  EXPECT_EQ(c.faults[0].code, 0x2310);
  char line[160];
  can_fault_format(&c.faults[0], line, sizeof line);
  EXPECT_STREQ(line, "drive S2 (node 2): EMCY 0x2310 continuous over-current");
  EXPECT_NE(c.err.find("pa10_can: fault at cycle 251 (t=1.004 s): drive S2 (node 2): EMCY 0x2310"),
            std::string::npos)
      << c.err;
  bool told = false;  // the runtime's unsolicited CMD-FAIL names the joint
  for (const auto &a : c.r.acks)
    if (a.kind == ACK_CMD_FAIL && a.seq == 0 && std::string(a.reason).find("drive S2") == 0) told = true;
  EXPECT_TRUE(told);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 1.6));
  // the fault reset went out once, as a rising edge of bit 7
  int resets = 0;
  for (const auto &f : c.log)
    if (f.from_master && f.m.id == CANP_COB_RPDO1 + 2 && (can_get_u16(f.m.data) & CANP_CW_FAULT_RESET))
      resets++;
  EXPECT_EQ(resets, 1);
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanFaults, SilentDriveIsDetectedAfterThreeCyclesAndResetWaitsForItsReturn) {
  CanRun c = runCan(kRecoverLate, {"at 1.0 silent E1 0.8"});
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE, 1.0), 3);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_TPDO_MISSING);
  EXPECT_EQ(c.faults[0].node, 3);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_FAIL, 1.5));
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 2.2));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanFaults, LostHeartbeatIsDetectedWithinTheConsumerTime) {
  CanRun c = runCan(kRecoverLate, {"at 1.0 heartbeat-stop W2 0.8"});
  const telemetry_sample *s = firstFault(c.r, FAULT_DRIVE);
  ASSERT_NE(s, nullptr);
  // the last heartbeat came at most one period before the stop
  double lat = s->t - 1.0;
  EXPECT_GE(lat, (CANP_HB_CONSUMER_MS - CANP_HB_PRODUCER_MS) * 1e-3 - kDt);
  EXPECT_LE(lat, CANP_HB_CONSUMER_MS * 1e-3 + kDt);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_HEARTBEAT_LOST);
  EXPECT_EQ(c.faults[0].node, 5);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_FAIL, 1.5));
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 2.2));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
}

TEST_F(CanFaults, ThreeLostSetPointsTripTheDriveWatchdog) {
  CanRun c = runCan(kRecover, {"at 1.0 drop-rpdo W1 3"});
  // set points of cycles 251-253 lost; the drive trips at SYNC 253 and
  // says so in the TPDO the master reads in cycle 254
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE_WATCHDOG, 1.0), 4);
  expectBrakesAtOnce(c.r, FAULT_DRIVE_WATCHDOG);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_WATCHDOG);
  EXPECT_EQ(c.faults[0].code, CANP_EMCY_RPDO_TIMEOUT);
  const telemetry_sample *wd = firstFault(c.r, FAULT_DRIVE_WATCHDOG);
  ASSERT_NE(wd, nullptr);
  EXPECT_NE(wd->drive_bits & HAL_DRV_WATCHDOG, 0u);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 1.6));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanFaults, TwoLostSetPointsAreNoFault) {
  CanRun c = runCan(kLongExit, {"at 1.0 drop-rpdo W1 2"});
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_TRUE(c.faults.empty());
}

TEST_F(CanFaults, TwoLostTpdosAreToleratedThreeAreAFault) {
  CanRun two = runCan(kLongExit, {"at 1.0 drop-tpdo W3 2"});
  EXPECT_EQ(two.r.rc, 0) << two.r.fault_reason;
  EXPECT_EQ(two.stats.tpdo_late, 2u);
  EXPECT_LT(finalDev(two.r, kLong), 0.01);
  CanRun three = runCan(kRecover, {"at 1.0 drop-tpdo W3 3"});
  EXPECT_EQ(detectionCycles(three.r, FAULT_DRIVE, 1.0), 3);
  ASSERT_FALSE(three.faults.empty());
  EXPECT_EQ(three.faults[0].cause, CANF_TPDO_MISSING);
  EXPECT_EQ(three.faults[0].node, 6);
  EXPECT_EQ(three.r.rc, 0) << three.r.fault_reason;
}

TEST_F(CanFaults, DelayedTpdosAreStaleAfterThreeCycles) {
  CanRun c = runCan(kRecover, {"at 1.0 delay-tpdo S1 2 0.3"});
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE, 1.0), 3);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_TPDO_STALE);
  EXPECT_EQ(c.faults[0].node, 1);
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
}

TEST_F(CanFaults, OneDelayedCycleIsNoFault) {
  CanRun c = runCan(kLongExit, {"at 1.0 delay-tpdo S1 1 0.008"});
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_TRUE(c.faults.empty());
  EXPECT_GE(c.stats.tpdo_late, 1u);
}

TEST_F(CanFaults, BusOffStopsAtOnceAndIsFatalAfterTenCycles) {
  CanRun c = runCan(kLongExit, {"at 1.0 bus-off 2.0"});
  EXPECT_EQ(detectionCycles(c.r, FAULT_HAL_READ, 1.0), 1);
  expectBrakesAtOnce(c.r, FAULT_HAL_READ);
  EXPECT_EQ(detectionCycles(c.r, FAULT_FATAL, 1.0), 10);
  EXPECT_EQ(c.r.final_state, SYS_EXIT);
  EXPECT_EQ(c.r.rc, 1);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_BUS_OFF);
  EXPECT_EQ(c.faults[0].node, 0);
}

TEST_F(CanFaults, ErrorPassiveRampsToAStopAndResetWaitsForErrorActive) {
  CanRun c = runCan(kRecoverLate, {"at 1.0 error-passive 0.9"});
  const telemetry_sample *s = firstFault(c.r, FAULT_HAL_WRITE);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(std::lround((s->t - 1.0) / kDt), 1);
  // ramp: still RUNNING with the brakes released for some cycles
  size_t i = (size_t)(s - c.r.tel.data());
  size_t n = 0;
  while (i + n < c.r.tel.size() && c.r.tel[i + n].state == SYS_RUNNING) {
    EXPECT_EQ(c.r.tel[i + n].brakes_released, 0x3f);
    n++;
  }
  EXPECT_GE(n, 5u);
  ASSERT_LT(i + n, c.r.tel.size());
  EXPECT_EQ(c.r.tel[i + n].brakes_released, 0);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_FAIL, 1.5));
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 2.2));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanFaults, SilentFtSensorIsAnFtsFaultWithARamp) {
  CanRun c = runCan(kRecover, {"at 1.0 silent fts 0.2"});
  long cyc = detectionCycles(c.r, FAULT_FTS, 1.0);
  EXPECT_GE(cyc, 1);
  EXPECT_LE(cyc, 3);
  const telemetry_sample *s = firstFault(c.r, FAULT_FTS);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->state, SYS_RUNNING);  // a ramp, not the brakes
  EXPECT_EQ(s->brakes_released, 0x3f);
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
}

// RESET while the FT sensor is still silent is refused, as for a drive;
// taken, the fault would come back with the next START (it did before).
TEST_F(CanFaults, ResetWaitsForASilentFtSensorToTalkAgain) {
  CanRun c = runCan(kRecoverLate, {"at 1.0 silent fts 0.8"});
  EXPECT_GE(detectionCycles(c.r, FAULT_FTS, 1.0), 1);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_FAIL, 1.5));
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 2.2));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanFaults, WrongIdentityFailsTheStartUpNamingTheDrive) {
  CanRun c = runCan("@1 EXIT\n", {"identity W3"});
  const std::string &err = c.err;
  EXPECT_NE(c.r.error.find("open failed"), std::string::npos) << c.r.error;
  EXPECT_NE(err.find("drive W3 (node 6): wrong identity: product code: 0x1018:02 is 0x000a1007, "
                     "expected 0x000a1006"),
            std::string::npos)
      << err;
}

TEST_F(CanFaults, MissingNodeFailsTheStartUpNamingIt) {
  CanRun c = runCan("@1 EXIT\n", {"silent W1"});
  const std::string &err = c.err;
  EXPECT_NE(c.r.error.find("open failed"), std::string::npos);
  EXPECT_NE(err.find("drive W1 (node 4): no boot-up message"), std::string::npos) << err;
}

TEST_F(CanFaults, SocketFailureFailsTheOpen) {
  FakeBus &b = bus_;
  ASSERT_EQ(can_test::install(b, {}, false, kDt), "");
  b.fail_socket = 1;
  captureStderr();
  RunResult r = runScenario("pa10_can", "@1 EXIT\n", [](modicas_config &c) {
    std::strcpy(c.can_iface, "vcan0");
    c.rate_hz = kRate;
  });
  std::string err = capturedStderr();
  can_test::uninstall(b);
  EXPECT_NE(r.error.find("open failed"), std::string::npos);
  EXPECT_NE(err.find("socket(vcan0)"), std::string::npos) << err;
}

TEST_F(CanFaults, AFrameThatCannotBeSentIsAWriteFaultWithARamp) {
  FakeBus &b = bus_;
  ASSERT_EQ(can_test::install(b, {}, false, kDt), "");
  b.fail_sends = 1;
  b.fail_sends_after_syncs = 251;  // start-up SYNC + 250 cycles: one RPDO fails in cycle 250
  captureStderr();
  RunResult r = runScenario("pa10_can", kLongExit, [](modicas_config &c) {
    std::strcpy(c.can_iface, "vcan0");
    c.rate_hz = kRate;
  });
  std::string err = capturedStderr();
  EXPECT_NE(err.find("bus: frame could not be sent (errno 105)"), std::string::npos) << err;
  can_test::uninstall(b);
  const telemetry_sample *s = firstFault(r, FAULT_HAL_WRITE);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->tick, 250u);
  EXPECT_EQ(s->state, SYS_RUNNING);
  EXPECT_EQ(r.rc, 1);
}

// ---- the sensor path crosses the bus ------------------------------------------------

TEST_F(CanEndToEnd, TheFtSampleAndTheSwitchesCrossTheBus) {
  FakeBus &b = bus_;
  ASSERT_EQ(can_test::install(b, {"hand 10 -5 2 0.3 -0.2 0.1", "switch 3"}, false, kDt), "");
  hal_instance *can = hal_find("pa10_can");
  ASSERT_NE(can, nullptr);
  hal_options o;
  hal_options_default(&o);
  o.control_period = kDt;
  o.can_iface = "vcan0";
  captureStderr();
  ASSERT_EQ(hal_open(can, &o), HAL_OK);
  hal_robot_command off{};
  hal_robot_state st;
  hal_fts_sample s{};
  for (int k = 0; k < 5; k++) {
    ASSERT_EQ(hal_robot_read(can, &st), HAL_OK);
    int rc = hal_fts_read(can, &s);
    EXPECT_EQ(rc, HAL_OK) << "cycle " << k;  // a new sample every cycle
    ASSERT_EQ(hal_robot_write(can, &off), HAL_OK);
  }
  // the plant's own reading of the same sample
  hal_fts_sample truth{};
  hal_fts_read(b.sim->backend, &truth);
  hal_close(can);
  capturedStderr();
  can_test::uninstall(b);
  double worst_f = 0, worst_t = 0, norm = 0;
  for (int i = 0; i < 3; i++) {
    worst_f = std::max(worst_f, std::fabs(s.raw[i] - truth.raw[i]));
    worst_t = std::max(worst_t, std::fabs(s.raw[3 + i] - truth.raw[3 + i]));
    norm += s.raw[i] * s.raw[i];
  }
  EXPECT_NEAR(std::sqrt(norm), std::sqrt(100.0 + 25.0 + 4.0), 0.05);  // the hand's force
  EXPECT_LE(worst_f, 0.5 * CANP_FTS_FORCE_SCALE + 1e-9);   // half a count
  EXPECT_LE(worst_t, 0.5 * CANP_FTS_TORQUE_SCALE + 1e-9);
  EXPECT_TRUE(s.status & HAL_FTS_VALID);
  EXPECT_EQ(s.switches, 3);
}

// ---- the multi-axis profile: one CiA 402 device (node 1) with six axes ----------------

namespace {
const char *kMaxis = "vcan0,fd,multi_axis";
const char *kPtpScn = "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 20 20 80 10 50 10 wait\ndone+0.1 EXIT\n";
}  // namespace

class CanMultiAxis : public CanFixture {};

TEST_F(CanMultiAxis, StartUpConfiguresOneDeviceWithItsSixAxesAtTheirOffsets) {
  CanRun c = runCan("@2 EXIT\n", {}, true, kMaxis);
  ASSERT_EQ(c.install_error, "");
  ASSERT_EQ(c.r.error, "");
  EXPECT_EQ(c.r.rc, 0);
  EXPECT_NE(c.err.find("2 nodes up"), std::string::npos) << c.err;
  bool mode[6] = {false}, type[6] = {false}, product = false;
  int other = 0;
  for (const auto &f : fromMaster(c.log, true)) {
    if ((f.m.id & 0x780u) != CANP_COB_SDO_RX) continue;
    uint8_t node = (uint8_t)(f.m.id & 0x7Fu);
    if (node != CANP_NODE_MAXIS && node != CANP_NODE_FTS) other++;
    if (node != CANP_NODE_MAXIS) continue;
    uint16_t idx = can_get_u16(f.m.data + 1);
    if (f.m.data[0] == 0x40 && idx == CANP_OD_IDENTITY && f.m.data[3] == 2) product = true;
    for (int k = 0; k < 6; k++) {
      // written by hand here: axis k's objects are 0x800 k above the single-axis ones
      if (f.m.data[0] == 0x2F && idx == 0x6060 + 0x800 * k && f.m.data[4] == 9) mode[k] = true;
      if (f.m.data[0] == 0x40 && idx == 0x67FF + 0x800 * k) type[k] = true;
    }
  }
  EXPECT_EQ(other, 0) << "SDOs only to the device and the FT sensor";
  EXPECT_TRUE(product);
  for (int k = 0; k < 6; k++) EXPECT_TRUE(mode[k] && type[k]) << "axis " << k;
}

TEST_F(CanMultiAxis, EveryCycleIsFourFramesAndTheMotionIsThatOfThePerJointProfile) {
  CanRun c = runCan(kPtpScn, {}, true, kMaxis);
  CanRun pj = runCan(kPtpScn, {}, true, "vcan0,fd");
  ASSERT_EQ(c.r.rc, 0) << c.r.fault_reason;
  ASSERT_EQ(pj.r.rc, 0) << pj.r.fault_reason;
  std::vector<size_t> syncs;
  for (size_t i = 0; i < c.log.size(); i++)
    if (c.log[i].from_master && c.log[i].m.id == CANP_COB_SYNC) syncs.push_back(i);
  ASSERT_GE(syncs.size(), c.r.tel.size() + 2);
  for (size_t k = 0; k + 1 < c.r.tel.size(); k++) {
    int rpdo = 0, tpdo = 0, fts = 0, pdo_other = 0;
    // the RPDO of cycle k precedes its SYNC; the answers follow it
    for (size_t i = syncs[k] + 1; i < syncs[k + 1]; i++) {
      const can_msg &f = c.log[i].m;
      uint32_t fn = f.id & 0x780u;
      bool pdo = fn == CANP_COB_RPDO1 || fn == CANP_COB_TPDO1 || fn == CANP_COB_TPDO2;
      if (c.log[i].from_master && f.id == 0x201) {
        EXPECT_EQ(f.len, 32);
        EXPECT_TRUE((f.flags & CAN_MSG_FD) && (f.flags & CAN_MSG_BRS));
        rpdo++;
      } else if (!c.log[i].from_master && f.id == 0x181) {
        EXPECT_EQ(f.len, 48);
        EXPECT_TRUE(f.flags & CAN_MSG_FD);
        tpdo++;
      } else if (!c.log[i].from_master && f.id == CANP_COB_TPDO1 + CANP_NODE_FTS) {
        EXPECT_EQ(f.len, 16);
        fts++;
      } else if (pdo) {
        pdo_other++;
      }
    }
    EXPECT_EQ(rpdo, 1) << "cycle " << k;
    EXPECT_EQ(tpdo, 1) << "cycle " << k;
    EXPECT_EQ(fts, 1) << "cycle " << k;
    EXPECT_EQ(pdo_other, 0) << "cycle " << k;
  }
  // the same set points and states cross the bus: the same trajectory
  ASSERT_EQ(c.r.tel.size(), pj.r.tel.size());
  double worst = 0;
  for (size_t k = 0; k < c.r.tel.size(); k++)
    for (int i = 0; i < 6; i++) worst = std::max(worst, std::fabs(c.r.tel[k].q[i] - pj.r.tel[k].q[i]));
  EXPECT_EQ(worst, 0.0);
  const double want[6] = {20, 20, 80, 10, 50, 10};
  EXPECT_LT(finalDev(c.r, want), 0.01);
}

TEST_F(CanMultiAxis, NeedsCanFd) {
  pa10_can_spec s;
  char err[200];
  EXPECT_EQ(pa10_can_parse_spec("vcan0,multi_axis", &s, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("needs CAN FD"), std::string::npos) << err;
  ASSERT_EQ(pa10_can_parse_spec("vcan0,multi_axis,fd,lockstep", &s, err, sizeof err), 0);
  EXPECT_TRUE(s.multi_axis && s.fd && s.lockstep);
  ASSERT_EQ(pa10_can_parse_spec("vcan0,fd,multi_axis,per_joint", &s, err, sizeof err), 0);
  EXPECT_FALSE(s.multi_axis);
}

TEST_F(CanMultiAxis, EmcyOfAnAxisIsThatDrivesFaultAndResetsThroughItsControlword) {
  CanRun c = runCan(kRecover, {"at 1.0 emcy S2 0x2310"}, true, kMaxis);
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE, 1.0), 1);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_EQ(c.faults.size(), 1u);  // that axis only
  EXPECT_EQ(c.faults[0].cause, CANF_EMCY);
  EXPECT_EQ(c.faults[0].node, 1);
  EXPECT_EQ(c.faults[0].axis, 2);
  char line[160];
  can_fault_format(&c.faults[0], line, sizeof line);
  EXPECT_STREQ(line, "axis S2 (node 1, axis 2): EMCY 0x2310 continuous over-current");
  bool told = false;
  for (const auto &a : c.r.acks)
    if (a.kind == ACK_CMD_FAIL && a.seq == 0 && std::string(a.reason).find("drive S2") == 0) told = true;
  EXPECT_TRUE(told);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 1.6));
  // the fault reset went out once, in axis 2's controlword (bytes 5..6) only
  int resets = 0, elsewhere = 0;
  for (const auto &f : c.log) {
    if (!f.from_master || f.m.id != 0x201) continue;
    for (int k = 0; k < 6; k++)
      if (can_get_u16(f.m.data + 5 * k) & CANP_CW_FAULT_RESET) (k == 1 ? resets : elsewhere)++;
  }
  EXPECT_EQ(resets, 1);
  EXPECT_EQ(elsewhere, 0);
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanMultiAxis, EmcyOfTheWholeDeviceFaultsEveryAxis) {
  CanRun c = runCan(kRecover, {"at 1.0 emcy dev 0x3210"}, true, kMaxis);
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE, 1.0), 1);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_EQ(c.faults.size(), 6u);
  for (int k = 0; k < 6; k++) {
    EXPECT_EQ(c.faults[k].cause, CANF_EMCY);
    EXPECT_EQ(c.faults[k].code, 0x3210);
  }
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 1.6));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanMultiAxis, SilentAxisIsStaleAfterThreeCyclesAndResetWaitsForItsReturn) {
  CanRun c = runCan(kRecoverLate, {"at 1.0 silent E1 0.8"}, true, kMaxis);
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE, 1.0), 3);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_TPDO_STALE);  // the device still sends; the axis's echo stands
  EXPECT_EQ(c.faults[0].axis, 3);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_FAIL, 1.5));
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 2.2));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanMultiAxis, SilentDeviceIsDetectedAfterThreeCyclesOnEveryAxis) {
  CanRun c = runCan(kRecoverLate, {"at 1.0 silent dev 0.8"}, true, kMaxis);
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE, 1.0), 3);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_GE(c.faults.size(), 6u);
  for (int k = 0; k < 6; k++) {
    EXPECT_EQ(c.faults[k].cause, CANF_TPDO_MISSING);
    EXPECT_EQ(c.faults[k].axis, k + 1);
  }
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_FAIL, 1.5));
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 2.2));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanMultiAxis, LostHeartbeatOfTheDeviceIsDetectedWithinTheConsumerTime) {
  CanRun c = runCan(kRecoverLate, {"at 1.0 heartbeat-stop dev 0.8"}, true, kMaxis);
  const telemetry_sample *s = firstFault(c.r, FAULT_DRIVE);
  ASSERT_NE(s, nullptr);
  double lat = s->t - 1.0;
  EXPECT_GE(lat, (CANP_HB_CONSUMER_MS - CANP_HB_PRODUCER_MS) * 1e-3 - kDt);
  EXPECT_LE(lat, CANP_HB_CONSUMER_MS * 1e-3 + kDt);
  expectBrakesAtOnce(c.r, FAULT_DRIVE);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_HEARTBEAT_LOST);
  EXPECT_EQ(c.faults[0].node, 1);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_FAIL, 1.5));
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 2.2));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
}

TEST_F(CanMultiAxis, ThreeLostSetPointsOfAnAxisTripItsWatchdog) {
  CanRun c = runCan(kRecover, {"at 1.0 drop-rpdo W1 3"}, true, kMaxis);
  EXPECT_EQ(detectionCycles(c.r, FAULT_DRIVE_WATCHDOG, 1.0), 4);
  expectBrakesAtOnce(c.r, FAULT_DRIVE_WATCHDOG);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_WATCHDOG);
  EXPECT_EQ(c.faults[0].axis, 4);
  EXPECT_TRUE(ackAt(c.r, CMD_RESET, ACK_CMD_DONE, 1.6));
  EXPECT_EQ(c.r.rc, 0) << c.r.fault_reason;
  EXPECT_LT(finalDev(c.r, kHome), 0.01);
}

TEST_F(CanMultiAxis, BusOffStopsAtOnceAndIsFatalAfterTenCycles) {
  CanRun c = runCan(kLongExit, {"at 1.0 bus-off 2.0"}, true, kMaxis);
  EXPECT_EQ(detectionCycles(c.r, FAULT_HAL_READ, 1.0), 1);
  expectBrakesAtOnce(c.r, FAULT_HAL_READ);
  EXPECT_EQ(detectionCycles(c.r, FAULT_FATAL, 1.0), 10);
  EXPECT_EQ(c.r.rc, 1);
  ASSERT_FALSE(c.faults.empty());
  EXPECT_EQ(c.faults[0].cause, CANF_BUS_OFF);
}

TEST_F(CanMultiAxis, WrongOrMissingDeviceFailsTheStartUpNamingIt) {
  CanRun w = runCan("@1 EXIT\n", {"identity dev"}, true, kMaxis);
  EXPECT_NE(w.r.error.find("open failed"), std::string::npos) << w.r.error;
  EXPECT_NE(w.err.find("multi-axis device (node 1): wrong identity: product code: 0x1018:02 is "
                       "0x000a1070, expected 0x000a1060"),
            std::string::npos)
      << w.err;
  CanRun m = runCan("@1 EXIT\n", {"silent dev"}, true, kMaxis);
  EXPECT_NE(m.r.error.find("open failed"), std::string::npos);
  EXPECT_NE(m.err.find("multi-axis device (node 1): no boot-up message"), std::string::npos) << m.err;
}

// A master of the other profile stops at start-up, naming why.
TEST_F(CanMultiAxis, AMasterOfTheOtherProfileStopsAtStartUp) {
  auto run = [&](bool sim_maxis, const char *spec) {
    FakeBus &b = bus_;
    EXPECT_EQ(can_test::install(b, {}, true, kDt, sim_maxis), "");
    captureStderr();
    RunResult r = runScenario("pa10_can", "@1 EXIT\n", [&](modicas_config &c) {
      std::strcpy(c.can_iface, spec);
      c.rate_hz = kRate;
    });
    std::string err = capturedStderr();
    can_test::uninstall(b);
    EXPECT_NE(r.error.find("open failed"), std::string::npos) << r.error;
    return err;
  };
  // per-joint master, multi-axis device: nodes 2..6 never boot
  std::string e1 = run(true, "vcan0,fd");
  EXPECT_NE(e1.find("drive S2 (node 2): no boot-up message"), std::string::npos) << e1;
  // multi-axis master, six drives: node 1 is a single drive
  std::string e2 = run(false, "vcan0,fd,multi_axis");
  EXPECT_NE(e2.find("multi-axis device (node 1): wrong identity: product code: 0x1018:02 is "
                    "0x000a1006, expected 0x000a1060"),
            std::string::npos)
      << e2;
}

// At 2 kHz the FT sensor (1 kHz at most) answers every second SYNC: the
// master writes transmission type 2 with SYNC start value 1 (CiA 301), so
// the sample comes with the SYNCs of odd counter; no FT fault, the motion
// as at 250 Hz.
TEST_F(CanMultiAxis, At2kHzTheFtSampleAnswersEverySecondSync) {
  FakeBus &b = bus_;
  const double dt = 0.0005;
  ASSERT_EQ(can_test::install(b, {}, true, dt, true), "");
  captureStderr();
  RunResult r = runScenario("pa10_can", kPtpScn, [&](modicas_config &c) {
    std::strcpy(c.can_iface, kMaxis);
    c.rate_hz = 2000;
  });
  std::string err = capturedStderr();
  auto log = b.log;
  can_test::uninstall(b);
  ASSERT_EQ(r.rc, 0) << r.fault_reason << err;
  bool type2 = false, start1 = false;
  int syncs = 0, fts = 0, odd = 0;
  for (const auto &f : log) {
    if (f.from_master && f.m.id == CANP_COB_SDO_RX + CANP_NODE_FTS && f.m.data[0] == 0x2F &&
        can_get_u16(f.m.data + 1) == 0x1800) {
      if (f.m.data[3] == 2 && f.m.data[4] == 2) type2 = true;
      if (f.m.data[3] == 6 && f.m.data[4] == 1) start1 = true;
    }
    if (f.from_master && f.m.id == CANP_COB_SYNC) syncs++;
    if (!f.from_master && f.m.id == CANP_COB_TPDO1 + CANP_NODE_FTS) {
      fts++;
      if (f.m.data[14] % 2 == 1) odd++;  // the sample counter = its SYNC's counter
    }
  }
  EXPECT_TRUE(type2 && start1);
  EXPECT_NEAR(fts, syncs / 2.0, 2.0);
  EXPECT_EQ(odd, fts);
  const double want[6] = {20, 20, 80, 10, 50, 10};
  EXPECT_LT(finalDev(r, want), 0.01);
}
