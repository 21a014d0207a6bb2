// The motion controllers through the whole runtime on the MuJoCo plant
// (servo, gravity, torque limits) and on the ideal HAL: PTP, LIN, JVEL/CVEL
// timeouts, joint limits, brakes, determinism. Oracles: the telemetry, the
// firmware's FK only for the pose of the target, Eigen's slerp.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>

#include "runtime_harness.hpp"
#include "test_support.hpp"

using namespace modicas_test;

namespace {

const char *kPrefix = "@0 INIT\n@1 START\n@2 UNLOCK\n";

uint64_t tickOf(const RunResult &r, uint32_t seq, ack_kind k) {
  const ack *a = r.find(seq, k);
  return a ? a->tick : UINT64_MAX;
}

}  // namespace

TEST(RuntimeMotion, PtpOnThePlantIsSynchronousWithinItsLimitsAndReachesTheTarget) {
  const double vmax = 20 * kDeg, amax = 40 * kDeg;
  const std::array<double, 6> target_deg = {20, 40, 80, 10, 50, -20};
  RunResult r = runScenario("mujoco", std::string(kPrefix) +
                                          "@5 PTP 20 40 80 10 50 -20 vmax=20 amax=40 wait\n"
                                          "done+0.2 EXIT\n");
  ASSERT_EQ(r.error, "");
  ASSERT_TRUE(r.has(4, ACK_TSK_DONE)) << "PTP never finished";
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;
  uint64_t t0 = tickOf(r, 4, ACK_CMD_DONE), t1 = tickOf(r, 4, ACK_TSK_DONE);
  // Reference: all joints start and finish together (within one cycle).
  std::array<uint64_t, 6> start{}, finish{};
  start.fill(UINT64_MAX);
  const auto *prev = &r.tel.front();
  double dt = 1e-3;
  for (const auto &s : r.tel) {
    if (s.tick <= t0 || s.tick > t1) { prev = &s; continue; }
    for (int j = 0; j < 6; j++) {
      double vref = (s.q_ref[j] - prev->q_ref[j]) / dt;
      if (std::fabs(vref) > 1e-9 && start[j] == UINT64_MAX) start[j] = s.tick;
      if (std::fabs(vref) > 1e-9) finish[j] = s.tick;
      EXPECT_LE(std::fabs(vref), vmax * (1 + 1e-6)) << "joint " << j << " tick " << s.tick;
      // the measured speed may exceed the reference only by the P correction
      EXPECT_LE(std::fabs(s.qd[j]), vmax * 1.05) << "joint " << j << " tick " << s.tick;
    }
    prev = &s;
  }
  for (int j = 0; j < 6; j++) {
    EXPECT_LE(std::max(start[j], start[0]) - std::min(start[j], start[0]), 1u) << j;
    EXPECT_LE(std::max(finish[j], finish[0]) - std::min(finish[j], finish[0]), 1u) << j;
  }
  // Reference acceleration within amax (second differences).
  for (size_t k = 2; k < r.tel.size(); k++) {
    const auto &a = r.tel[k - 2], &b = r.tel[k - 1], &c = r.tel[k];
    if (c.tick <= t0 + 1 || c.tick > t1) continue;
    for (int j = 0; j < 6; j++) {
      double acc = (c.q_ref[j] - 2 * b.q_ref[j] + a.q_ref[j]) / (dt * dt);
      EXPECT_LE(std::fabs(acc), amax * 1.001 + 1e-6) << "joint " << j << " tick " << c.tick;
    }
  }
  // Final error under the tolerance, on the plant with gravity.
  const auto &last = r.tel.back();
  for (int j = 0; j < 6; j++)
    EXPECT_LT(std::fabs(last.q[j] - target_deg[j] * kDeg), 1e-3) << "joint " << j;
  EXPECT_EQ(r.final_state, SYS_EXIT);
}

TEST(RuntimeMotion, LinOnThePlantFollowsTheStraightLineAndTheQuaternionPath) {
  // From q0 = {0,30,90,0,60,0} (TCP at (0, 640.7, 296.7) mm, R = Rx(180))
  // to a point 150 mm away with the orientation turned by 20 deg about z.
  RunResult r = runScenario("mujoco", std::string(kPrefix) +
                                          "@500 LIN 80 560 380 -180 0 20 wait\n"
                                          "done+0.2 EXIT\n");
  ASSERT_EQ(r.error, "");
  ASSERT_TRUE(r.has(4, ACK_TSK_DONE)) << "LIN never finished";
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;
  uint64_t t0 = tickOf(r, 4, ACK_CMD_DONE);
  const telemetry_sample *s0 = nullptr;
  for (const auto &s : r.tel)
    if (s.tick == t0) s0 = &s;
  ASSERT_NE(s0, nullptr);
  Eigen::Vector3d p0(s0->tcp_p[0], s0->tcp_p[1], s0->tcp_p[2]);
  Eigen::Vector3d p1(0.080, 0.560, 0.380);
  Eigen::Quaterniond q0(s0->tcp_q[0], s0->tcp_q[1], s0->tcp_q[2], s0->tcp_q[3]);
  Eigen::Matrix3d R1 = (Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();
  Eigen::Quaterniond q1(R1);
  Eigen::Vector3d dir = (p1 - p0).normalized();
  double L = (p1 - p0).norm();
  double max_dev = 0, max_ori = 0;
  for (const auto &s : r.tel) {
    if (s.tick < t0) continue;
    Eigen::Vector3d p(s.tcp_p[0], s.tcp_p[1], s.tcp_p[2]);
    double along = (p - p0).dot(dir);
    Eigen::Vector3d off = (p - p0) - along * dir;
    max_dev = std::max(max_dev, off.norm());
    // the orientation at the same fraction of the path
    double frac = std::clamp(along / L, 0.0, 1.0);
    Eigen::Quaterniond qr = q0.slerp(frac, q1);
    Eigen::Quaterniond qm(s.tcp_q[0], s.tcp_q[1], s.tcp_q[2], s.tcp_q[3]);
    max_ori = std::max(max_ori, qr.angularDistance(qm));
  }
  EXPECT_LT(max_dev, 0.5e-3) << "TCP left the line by " << max_dev * 1e3 << " mm";
  EXPECT_LT(max_ori, 0.5 * kDeg) << "orientation off the slerp path by " << max_ori / kDeg << " deg";
  const auto &last = r.tel.back();
  EXPECT_LT((Eigen::Vector3d(last.tcp_p[0], last.tcp_p[1], last.tcp_p[2]) - p1).norm(), 0.3e-3);
  std::printf("LIN on the plant: max deviation from the line %.4f mm, from the slerp path %.4f deg\n",
              max_dev * 1e3, max_ori / kDeg);
}

TEST(RuntimeMotion, JvelAndCvelTimeoutsRampToZero) {
  for (const char *cmd : {"JVEL 0 0 0 0 20 0", "CVEL 0 0 30 0 0 0"}) {
    RunResult r = runScenario("mujoco", std::string(kPrefix) + "@5 " + cmd + "\n@800 EXIT\n");
    ASSERT_EQ(r.error, "");
    EXPECT_EQ(r.faults, 0u) << r.fault_reason;
    // the set point is 100 ms old at tick ~105: from there the command falls
    // to zero, monotonically, no step larger than qdd_max dt
    double peak = 0;
    uint64_t peak_tick = 0;
    for (const auto &s : r.tel) {
      double n = 0;
      for (double v : s.qd_cmd) n += v * v;
      if (std::sqrt(n) > peak) { peak = std::sqrt(n); peak_tick = s.tick; }
    }
    EXPECT_GT(peak, 0.05) << cmd;
    EXPECT_GE(peak_tick, 100u) << cmd;
    EXPECT_LE(peak_tick, 110u) << cmd;
    const telemetry_sample *prev = nullptr;
    bool zero = false;
    for (const auto &s : r.tel) {
      if (s.tick <= peak_tick) { prev = &s; continue; }
      for (int j = 0; j < 6; j++) {
        EXPECT_LE(std::fabs(s.qd_cmd[j]), std::fabs(prev->qd_cmd[j]) + 1e-12) << cmd << " j" << j;
        EXPECT_LE(std::fabs(s.qd_cmd[j] - prev->qd_cmd[j]), 200 * kDeg * 1e-3 * 1.0001);
      }
      double n = 0;
      for (double v : s.qd_cmd) n += std::fabs(v);
      if (n == 0.0 && s.tick < 400) zero = true;
      prev = &s;
    }
    EXPECT_TRUE(zero) << cmd << ": not stopped within 0.4 s";
  }
}

TEST(RuntimeMotion, AJointDrivenTowardItsLimitStopsBeforeIt) {
  // W2 from 60 deg toward +165 deg at 60 deg/s, the set point refreshed.
  std::string text = kPrefix;
  for (int k = 5; k < 3000; k += 50) text += "@" + std::to_string(k) + " JVEL 0 0 0 0 60 0\n";
  text += "@3000 EXIT\n";
  for (const char *hal : {"ideal", "mujoco"}) {
    RunResult r = runScenario(hal, text);
    ASSERT_EQ(r.error, "");
    double qmax = -1;
    for (const auto &s : r.tel) qmax = std::max(qmax, s.q[4]);
    EXPECT_LT(qmax, 165 * kDeg) << hal;
    EXPECT_GT(qmax, 160 * kDeg) << hal;  // it did get there (limit minus the 2 deg margin)
    EXPECT_EQ(r.faults, 0u) << hal << ": " << r.fault_reason;
  }
}

TEST(RuntimeMotion, BrakesHoldTheArmUnderGravityWithTheServosOff) {
  // CONFIGURATION and WAIT: servos off, brakes applied, 5 s on the plant.
  RunResult r = runScenario("mujoco", "@0 INIT\nt=5 EXIT\n");
  ASSERT_EQ(r.error, "");
  const auto &a = r.tel.front(), &b = r.tel.back();
  EXPECT_GT(b.t, 4.9);
  for (int j = 0; j < 6; j++) EXPECT_NEAR(b.q[j], a.q[j], 1e-6) << "joint " << j;
  for (const auto &s : r.tel) EXPECT_EQ(s.servo_on, 0);
}

TEST(RuntimeMotion, TheSameScenarioTwiceGivesBitIdenticalTelemetry) {
  std::string text = std::string(kPrefix) +
                     "@5 PTP 10 35 85 5 55 -10 wait\n"
                     "done LIN 60 600 340 -180 0 10 wait\n"
                     "done+0.1 JVEL 0 0 0 5 0 0\n"
                     "+0.3 EXIT\n";
  RunResult a = runScenario("mujoco", text, [](modicas_config &c) { c.fts_noise_sigma = 0.5; });
  RunResult b = runScenario("mujoco", text, [](modicas_config &c) { c.fts_noise_sigma = 0.5; });
  ASSERT_EQ(a.error, "");
  ASSERT_EQ(a.tel.size(), b.tel.size());
  ASSERT_GT(a.tel.size(), 500u);
  EXPECT_EQ(std::memcmp(a.tel.data(), b.tel.data(), a.tel.size() * sizeof(telemetry_sample)), 0);
  // and a different seed changes the noisy FT values (the test could fail)
  RunResult c = runScenario("mujoco", text, [](modicas_config &c) {
    c.fts_noise_sigma = 0.5;
    c.seed = 2;
  });
  ASSERT_EQ(c.tel.size(), a.tel.size());
  EXPECT_NE(std::memcmp(a.tel.data(), c.tel.data(), a.tel.size() * sizeof(telemetry_sample)), 0);
}
