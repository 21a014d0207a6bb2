// test_mujoco_plant.cpp - the "mujoco" HAL instance (sim_hal/mujoco_plant.c)
// through the public HAL wrappers: the PA10 servo (velocity tracking, step
// response, torque limits), brakes, emergency mode, the drive watchdog, the
// plant clock, determinism, the FT sensor, the hand, the navigation camera,
// fault injection and offscreen rendering. docs/plant.md quotes the numbers
// these tests print.
//
// Oracles: a second, independent MuJoCo instance of the same model file for
// static wrenches and camera-frame poses; the data sheet's torque limits;
// closed-form statistics for the noise sources.

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <png.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

extern "C" {
#include "hal.h"
#include "mujoco_plant.h"
}

#ifndef MODICAS_SOURCE_DIR
#error "MODICAS_SOURCE_DIR must be defined (the Makefile does it for tests/)"
#endif

namespace {

using Vec6 = std::array<double, 6>;
using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

const char *const kModelPath = MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml";
constexpr double kPeriod = 0.001;       // the executive's 1 kHz [s]
constexpr uint64_t kStepNs = 650000;    // the model's timestep [ns]
constexpr double kG = 9.81;
constexpr double kHandleMass = 0.15;
constexpr Vec6 kTauMax = {200, 200, 80, 15, 15, 10};
const char *const kJoint[6] = {"S1", "S2", "E1", "W1", "W2", "W3"};

// A working pose with gravity load on S2, E1 and W2 (flange pointing down
// and forward), one with the arm stretched out horizontally (largest S1
// inertia), and the straight-up zero pose (strongest S2/E1 coupling).
constexpr Vec6 kWork = {0.0, 0.5236, 1.5708, 0.0, 1.0472, 0.0};
constexpr Vec6 kStretched = {0.0, 1.5708, 0.0, 0.0, 0.0, 0.0};
constexpr Vec6 kZero = {0, 0, 0, 0, 0, 0};

hal_options options(const Vec6 &q0, uint64_t seed = 1) {
  hal_options o;
  hal_options_default(&o);
  for (int i = 0; i < 6; i++) o.q0[i] = q0[i];
  o.seed = seed;
  return o;
}

hal_robot_command command(bool servo, bool release_all, const Vec6 &qd = {}) {
  hal_robot_command c;
  std::memset(&c, 0, sizeof c);
  c.servo_on = servo ? 1 : 0;
  for (int i = 0; i < 6; i++) {
    c.qd[i] = qd[i];
    c.brake_release[i] = release_all ? 1 : 0;
  }
  return c;
}

// The instance, opened for one test and closed at its end.
class Plant {
 public:
  explicit Plant(const hal_options &o) : inst_(hal_mujoco_instance()) { rc_ = hal_open(inst_, &o); }
  ~Plant() { hal_close(inst_); }
  Plant(const Plant &) = delete;
  Plant &operator=(const Plant &) = delete;

  int rc() const { return rc_; }
  hal_instance *inst() const { return inst_; }

  hal_robot_state read() const {
    hal_robot_state s;
    std::memset(&s, 0, sizeof s);
    EXPECT_EQ(hal_robot_read(inst_, &s), HAL_OK);
    return s;
  }
  // One control period as the executive runs it: write, then step.
  void cycle(const hal_robot_command &c, double dt = kPeriod) {
    EXPECT_EQ(hal_robot_write(inst_, &c), HAL_OK);
    EXPECT_EQ(hal_sim_step(inst_, dt), HAL_OK);
  }
  void cycles(const hal_robot_command &c, int n) {
    for (int k = 0; k < n; k++) cycle(c);
  }
  hal_fts_sample fts() const {
    hal_fts_sample s;
    std::memset(&s, 0, sizeof s);
    EXPECT_EQ(hal_fts_read(inst_, &s), HAL_OK);
    return s;
  }
  Vec6 trueWrench() const {
    Vec6 w{};
    EXPECT_EQ(hal_sim_true_wrench(inst_, w.data()), HAL_OK);
    return w;
  }

 private:
  hal_instance *inst_;
  int rc_;
};

#define ASSERT_OPEN(p) ASSERT_EQ((p).rc(), HAL_OK) << hal_strerror((p).rc())

// An independent instance of the model for the oracles: kinematics at a
// given q only (no plant code involved).
struct Oracle {
  mjModel *m = nullptr;
  mjData *d = nullptr;
  Oracle() {
    char err[512] = "";
    m = mj_loadXML(kModelPath, nullptr, err, sizeof err);
    if (m) d = mj_makeData(m);
  }
  ~Oracle() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  Oracle(const Oracle &) = delete;
  Oracle &operator=(const Oracle &) = delete;
  void at(const double q[6]) {
    for (int i = 0; i < 6; i++) d->qpos[i] = q[i];
    mj_kinematics(m, d);
    mj_comPos(m, d);
  }
  int site(const char *n) const { return mj_name2id(m, mjOBJ_SITE, n); }
  Eigen::Vector3d pos(int s) const { return Eigen::Vector3d(d->site_xpos + 3 * s); }
  Mat3 rot(int s) const { return Mat3(d->site_xmat + 9 * s); }
  // The static wrench the sensor reads: the handle's weight (pointing down)
  // that the tool side applies to the sensor, sensor frame, moment about its
  // origin (docs/fts.md's sign convention).
  Vec6 staticFt() const {
    const int fs = site("ft_site"), hb = mj_name2id(m, mjOBJ_BODY, "handle");
    const Eigen::Vector3d Fw(0, 0, -kHandleMass * kG);
    const Eigen::Vector3d c(d->xipos + 3 * hb);
    const Eigen::Vector3d Mw = (c - pos(fs)).cross(Fw);
    const Eigen::Vector3d F = rot(fs).transpose() * Fw, M = rot(fs).transpose() * Mw;
    return {F(0), F(1), F(2), M(0), M(1), M(2)};
  }
  // A wrench at the TCP in base axes (sim_true_wrench's) as the sensor sees
  // it: moved to the sensor origin and rotated into the sensor frame.
  Vec6 atSensor(const Vec6 &w) const {
    const int fs = site("ft_site"), tcp = site("tcp");
    const Eigen::Vector3d F(w[0], w[1], w[2]), T(w[3], w[4], w[5]);
    const Eigen::Vector3d Ts = T + (pos(tcp) - pos(fs)).cross(F);
    const Eigen::Vector3d Fe = rot(fs).transpose() * F, Te = rot(fs).transpose() * Ts;
    return {Fe(0), Fe(1), Fe(2), Te(0), Te(1), Te(2)};
  }
};

double maxAbsDiff(const Vec6 &a, const double *b) {
  double e = 0;
  for (int i = 0; i < 6; i++) e = std::max(e, std::fabs(a[i] - b[i]));
  return e;
}

// ---------------------------------------------------------------------------
// Step response of one joint: hold the pose with the servo for 0.3 s, then a
// velocity step of amp. Settling: the last sample outside +-2 % of the step.
struct StepResult {
  double settle_ms = 0, overshoot = 0;
  int saturated = 0;
};

StepResult stepResponse(const Vec6 &q0, int j, double amp) {
  StepResult r;
  Plant p(options(q0));
  EXPECT_EQ(p.rc(), HAL_OK);
  if (p.rc() != HAL_OK) return r;
  p.cycles(command(true, true), 300);
  Vec6 qd{};
  qd[j] = amp;
  const hal_robot_command c = command(true, true, qd);
  for (int k = 1; k <= 100; k++) {
    p.cycle(c);
    const hal_robot_state s = p.read();
    const double e = s.qd[j] - amp;
    if (std::fabs(e) > 0.02 * amp) r.settle_ms = k * kPeriod * 1e3;
    r.overshoot = std::max(r.overshoot, e / amp);
    for (int i = 0; i < 6; i++) r.saturated |= (s.drive[i] & HAL_DRV_TORQUE_SAT) != 0;
  }
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------
// Lifecycle

TEST(MujocoPlantLifecycle, OpensConfiguredServoOffBrakesApplied) {
  hal_instance *inst = hal_mujoco_instance();
  ASSERT_NE(inst, nullptr);
  EXPECT_STREQ(inst->name, "mujoco");
  EXPECT_EQ(inst->caps, (uint32_t)(HAL_CAP_ROBOT | HAL_CAP_FTS | HAL_CAP_NAV | HAL_CAP_SIM |
                                   HAL_CAP_RENDER));
  EXPECT_EQ(hal_find("mujoco"), inst);
  char buf[512];
  EXPECT_EQ(hal_missing_services(inst, buf, sizeof buf), 0) << buf;

  Plant p(options(kWork));
  ASSERT_OPEN(p);
  const hal_robot_state s = p.read();
  EXPECT_EQ(s.stamp_ns, 0u);
  for (int i = 0; i < 6; i++) {
    EXPECT_EQ(s.q[i], kWork[i]) << kJoint[i];
    EXPECT_EQ(s.qd[i], 0.0) << kJoint[i];
    EXPECT_EQ(s.tau[i], 0.0) << kJoint[i];
    EXPECT_EQ(s.drive[i], (uint32_t)HAL_DRV_BRAKE_ON) << kJoint[i];
  }
  // The first FT sample exists right after open.
  const hal_fts_sample f = p.fts();
  EXPECT_EQ(f.seq, 1u);
  EXPECT_EQ(f.status, (uint32_t)HAL_FTS_VALID);
}

TEST(MujocoPlantLifecycle, RejectsBadOptionsAndDoubleOpen) {
  hal_instance *inst = hal_mujoco_instance();
  {
    Plant p(options(kZero));
    ASSERT_OPEN(p);
    hal_options o = options(kZero);
    EXPECT_EQ(hal_open(inst, &o), HAL_ESTATE);
    EXPECT_EQ(inst->api->open(inst, &o), HAL_ESTATE) << "the slot itself checks too";
  }
  hal_options o = options(kZero);
  o.q0[2] = NAN;
  EXPECT_EQ(hal_open(inst, &o), HAL_EINVAL);
  o = options(kZero);
  o.q0[1] = 1.6;  // S2 beyond +-91 deg
  EXPECT_EQ(hal_open(inst, &o), HAL_EINVAL);
  o = options(kZero);
  o.nav_latency = 1.0;  // 60 frames in flight: more than the ring holds
  EXPECT_EQ(hal_open(inst, &o), HAL_EINVAL);
  o = options(kZero);
  o.fts_noise_sigma = -1;
  EXPECT_EQ(hal_open(inst, &o), HAL_EINVAL);
  o = options(kZero);
  o.model_path = "/nonexistent/pa10.xml";
  EXPECT_EQ(hal_open(inst, &o), HAL_EIO);
  EXPECT_EQ(inst->opened, 0);

  // Every service answers HAL_ESTATE while closed, also when called directly.
  hal_robot_state st;
  EXPECT_EQ(inst->api->robot_read(inst, &st), HAL_ESTATE);
  EXPECT_EQ(inst->api->sim_step(inst, kPeriod), HAL_ESTATE);
  hal_close(inst);  // closing a closed instance is harmless
  inst->api->close(inst);

  // After all that it opens normally, also twice in a row.
  for (int n = 0; n < 2; n++) {
    Plant p(options(kZero));
    ASSERT_OPEN(p);
  }
}

TEST(MujocoPlantLifecycle, ClockStepsFixedTimestepsForAnyPeriod) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  const hal_robot_command c = command(false, false);
  uint64_t control_ns = 0;
  for (int k = 1; k <= 1000; k++) {
    p.cycle(c);
    control_ns += 1000000;
    const uint64_t t = p.read().stamp_ns;
    ASSERT_EQ(t % kStepNs, 0u);
    ASSERT_LE(t, control_ns);
    ASSERT_LT(control_ns - t, kStepNs) << "period " << k;
  }
  // 1000 periods of 1 ms are 1538 steps of 0.65 ms (999.7 ms).
  EXPECT_EQ(p.read().stamp_ns, 1538u * kStepNs);
  // Exact multiples step exactly.
  p.cycle(c, 0.0013);  // the 0.3 ms carried over + 1.3 ms: 2 steps
  EXPECT_EQ(p.read().stamp_ns, 1540u * kStepNs);
  EXPECT_EQ(hal_sim_step(p.inst(), -1.0), HAL_EINVAL);
  EXPECT_EQ(hal_sim_step(p.inst(), NAN), HAL_EINVAL);
}

// ---------------------------------------------------------------------------
// Servo

// The arm held by the servo against gravity, then a set point of 0.1 rad/s
// on one joint: from 50 ms after the step on, every joint tracks its set
// point (the others: 0) to 1e-3 rad/s, while the gravity torque changes
// with the motion.
TEST(MujocoPlantServo, TracksVelocitySetPointOfEachJointUnderGravity) {
  const double amp = 0.1;
  for (int j = 0; j < 6; j++) {
    SCOPED_TRACE(kJoint[j]);
    Plant p(options(kWork));
    ASSERT_OPEN(p);
    p.cycles(command(true, true), 200);
    Vec6 qd{};
    qd[j] = amp;
    const hal_robot_command c = command(true, true, qd);
    double worst = 0, worst_other = 0;
    for (int k = 1; k <= 250; k++) {
      p.cycle(c);
      if (k < 50) continue;
      const hal_robot_state s = p.read();
      for (int i = 0; i < 6; i++) {
        EXPECT_EQ(s.drive[i] & (HAL_DRV_BRAKE_ON | HAL_DRV_TORQUE_SAT), 0u) << kJoint[i];
        const double e = std::fabs(s.qd[i] - qd[i]);
        if (i == j)
          worst = std::max(worst, e);
        else
          worst_other = std::max(worst_other, e);
      }
    }
    EXPECT_LT(worst, 1e-3) << "set point joint, 50..250 ms";
    EXPECT_LT(worst_other, 1e-3) << "the other joints (set point 0)";
    std::printf("[ servo    ] %s: |qd - set point| <= %.2e rad/s (others %.2e) from 50 ms\n",
                kJoint[j], worst, worst_other);
  }
}

// A 0.04 rad/s step from a held pose: settles (2 % band) well within 20 ms,
// overshoot under 2 %, in three poses: working, stretched, zero. (0.04: at
// full reach S1's step of 0.05 rad/s already asks for more than 200 N m.)
TEST(MujocoPlantServo, VelocityStepSettlesWithin20msWithoutOscillation) {
  const Vec6 *poses[3] = {&kWork, &kStretched, &kZero};
  const char *names[3] = {"working", "stretched", "zero"};
  for (int p = 0; p < 3; p++) {
    std::printf("[ step     ] %-9s pose:", names[p]);
    for (int j = 0; j < 6; j++) {
      SCOPED_TRACE(std::string(names[p]) + " pose, " + kJoint[j]);
      const StepResult r = stepResponse(*poses[p], j, 0.04);
      EXPECT_LE(r.settle_ms, 17.0);
      EXPECT_LT(r.overshoot, 0.02);
      EXPECT_EQ(r.saturated, 0);
      std::printf("  %s %4.1f ms %3.1f%%", kJoint[j], r.settle_ms, 100 * r.overshoot);
    }
    std::printf("\n");
  }
}

TEST(MujocoPlantServo, HoldsThePoseAgainstGravity) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  const hal_robot_command c = command(true, true);
  double sag = 0;
  for (int k = 0; k < 500; k++) {
    p.cycle(c);
    const hal_robot_state s = p.read();
    for (int i = 0; i < 6; i++) sag = std::max(sag, std::fabs(s.q[i] - kWork[i]));
  }
  const hal_robot_state a = p.read();
  p.cycles(c, 500);
  const hal_robot_state b = p.read();
  double drift = 0;
  for (int i = 0; i < 6; i++) {
    drift = std::max(drift, std::fabs(b.q[i] - a.q[i]));
    EXPECT_LT(std::fabs(b.qd[i]), 1e-9) << kJoint[i];
  }
  // The integrator starts at zero at the brake release: the arm sags until
  // it has built up the gravity torque, then holds.
  EXPECT_LT(sag, 1e-3);
  EXPECT_LT(drift, 1e-7);
  std::printf("[ servo    ] brake release under gravity: sag %.2e rad, "
              "then drift %.1e rad in 0.5 s; "
              "tau S2 %.2f E1 %.2f W2 %.3f N m\n",
              sag, drift, b.tau[1], b.tau[2], b.tau[4]);
  // At rest the motor torques are the gravity torques (MuJoCo's bias force
  // of an independent instance at the same pose, zero velocity).
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  for (int i = 0; i < 6; i++) o.d->qpos[i] = b.q[i];
  mj_forward(o.m, o.d);
  for (int i = 0; i < 6; i++) EXPECT_NEAR(b.tau[i], o.d->qfrc_bias[i], 1e-6) << kJoint[i];
  EXPECT_GT(std::fabs(b.tau[1]), 10.0);
}

TEST(MujocoPlantServo, ReportsTorqueSaturationAtTheDataSheetLimits) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  p.cycles(command(true, true), 100);
  // 2 rad/s on the arm's joints and 5 rad/s on the wrist at once: far
  // beyond what the torques can accelerate in one period.
  const Vec6 fast = {2, 2, 2, 5, 5, 5};
  p.cycle(command(true, true, fast));
  hal_robot_state s = p.read();
  for (int i = 0; i < 6; i++) {
    EXPECT_NE(s.drive[i] & HAL_DRV_TORQUE_SAT, 0u) << kJoint[i];
    EXPECT_NEAR(std::fabs(s.tau[i]), kTauMax[i], 1e-12) << kJoint[i];
  }
  // Back to zero velocity: the bit clears once the loop is linear again.
  p.cycles(command(true, true), 300);
  s = p.read();
  for (int i = 0; i < 6; i++) {
    EXPECT_EQ(s.drive[i] & HAL_DRV_TORQUE_SAT, 0u) << kJoint[i];
    EXPECT_LT(std::fabs(s.tau[i]), kTauMax[i]) << kJoint[i];
  }
}

TEST(MujocoPlantServo, ReportsTheJointLimit) {
  Vec6 q0 = kWork;
  q0[0] = 3.05;  // S1 limit: 177 deg = 3.0892 rad
  Plant p(options(q0));
  ASSERT_OPEN(p);
  EXPECT_EQ(p.read().drive[0] & HAL_DRV_LIMIT, 0u);
  p.cycles(command(true, true, {0.5, 0, 0, 0, 0, 0}), 200);
  const hal_robot_state s = p.read();
  EXPECT_NE(s.drive[0] & HAL_DRV_LIMIT, 0u);
  EXPECT_NEAR(s.q[0], 3.0892327760299634, 5e-3);
  for (int i = 1; i < 6; i++) EXPECT_EQ(s.drive[i] & HAL_DRV_LIMIT, 0u) << kJoint[i];
}

// ---------------------------------------------------------------------------
// Brakes and emergency mode

TEST(MujocoPlantBrakes, HoldTheArmUnderGravityWithServosOff) {
  const Vec6 q0 = {0.3, 1.2, 0.5, -0.4, 0.6, 0.1};  // S2 carries most of the arm
  Plant p(options(q0));
  ASSERT_OPEN(p);
  const hal_robot_command c = command(false, false);
  double drift = 0;
  for (int k = 0; k < 5000; k++) {  // 5 s
    p.cycle(c);
    if (k % 50 != 0 && k != 4999) continue;
    const hal_robot_state s = p.read();
    for (int i = 0; i < 6; i++) drift = std::max(drift, std::fabs(s.q[i] - q0[i]));
  }
  EXPECT_LT(drift, 1e-6);
  std::printf("[ brakes   ] servo off, brakes on, 5 s under gravity: max drift %.2e rad\n", drift);
}

TEST(MujocoPlantBrakes, EmergencyModeLetsTheArmFall) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  p.cycles(command(false, true), 300);
  const hal_robot_state s = p.read();
  for (int i = 0; i < 6; i++) {
    EXPECT_EQ(s.drive[i] & (HAL_DRV_SERVO_ON | HAL_DRV_BRAKE_ON), 0u) << kJoint[i];
    EXPECT_EQ(s.tau[i], 0.0) << kJoint[i];
  }
  // S2 and E1 carry the arm's weight: they fall by much more than noise.
  EXPECT_GT(std::fabs(s.q[1] - kWork[1]), 0.05);
  EXPECT_GT(std::fabs(s.q[2] - kWork[2]), 0.05);
}

TEST(MujocoPlantBrakes, OneReleasedBrakeFreesOnlyItsJoint) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  hal_robot_command c = command(false, false);
  c.brake_release[2] = 1;  // E1
  p.cycles(c, 300);
  const hal_robot_state s = p.read();
  for (int i = 0; i < 6; i++) {
    if (i == 2) {
      EXPECT_GT(std::fabs(s.q[i] - kWork[i]), 0.05);
      EXPECT_EQ(s.drive[i] & HAL_DRV_BRAKE_ON, 0u);
    } else {
      EXPECT_LT(std::fabs(s.q[i] - kWork[i]), 1e-6) << kJoint[i];
      EXPECT_NE(s.drive[i] & HAL_DRV_BRAKE_ON, 0u) << kJoint[i];
    }
  }
  // Applying the brake again stops the joint where it is.
  p.cycles(command(false, false), 20);
  const double q_locked = p.read().q[2];
  p.cycles(command(false, false), 300);
  EXPECT_LT(std::fabs(p.read().q[2] - q_locked), 1e-5);
}

// ---------------------------------------------------------------------------
// Drive watchdog

TEST(MujocoPlantWatchdog, StopsAfterExactlyThreeMissedPeriods) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  const hal_robot_command c = command(true, true, {0, 0.05, 0, 0, 0, 0});
  p.cycles(c, 100);
  for (int missed = 1; missed <= 2; missed++) {
    ASSERT_EQ(hal_sim_step(p.inst(), kPeriod), HAL_OK);
    const hal_robot_state s = p.read();
    for (int i = 0; i < 6; i++) {
      EXPECT_EQ(s.drive[i] & HAL_DRV_WATCHDOG, 0u) << missed << " missed, " << kJoint[i];
      EXPECT_NE(s.drive[i] & HAL_DRV_SERVO_ON, 0u) << missed << " missed, " << kJoint[i];
    }
  }
  ASSERT_EQ(hal_sim_step(p.inst(), kPeriod), HAL_OK);  // the third
  hal_robot_state s = p.read();
  for (int i = 0; i < 6; i++) {
    EXPECT_NE(s.drive[i] & HAL_DRV_WATCHDOG, 0u) << kJoint[i];
    EXPECT_NE(s.drive[i] & HAL_DRV_BRAKE_ON, 0u) << kJoint[i];
    EXPECT_EQ(s.drive[i] & HAL_DRV_SERVO_ON, 0u) << kJoint[i];
  }
  // Latched: commands are ignored, the arm stays braked.
  p.cycles(c, 50);
  const double q_s2 = p.read().q[1];
  p.cycles(c, 50);
  s = p.read();
  EXPECT_NE(s.drive[1] & HAL_DRV_WATCHDOG, 0u);
  EXPECT_NE(s.drive[1] & HAL_DRV_BRAKE_ON, 0u);
  EXPECT_LT(std::fabs(s.q[1] - q_s2), 1e-6);
  // Cleared: the next command runs again.
  ASSERT_EQ(hal_robot_clear_fault(p.inst()), HAL_OK);
  p.cycles(c, 100);
  s = p.read();
  EXPECT_EQ(s.drive[1] & HAL_DRV_WATCHDOG, 0u);
  EXPECT_NE(s.drive[1] & HAL_DRV_SERVO_ON, 0u);
  EXPECT_NEAR(s.qd[1], 0.05, 1e-3);
}

TEST(MujocoPlantWatchdog, FedByEveryWriteNotByRejectedOnes) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  const hal_robot_command c = command(true, true);
  // Writing every period never trips it (also with a period of 2 ms).
  for (int k = 0; k < 500; k++) p.cycle(c, k % 2 ? kPeriod : 2 * kPeriod);
  EXPECT_EQ(p.read().drive[0] & HAL_DRV_WATCHDOG, 0u);
  // A non-finite command is rejected whole and feeds nothing.
  hal_robot_command bad = c;
  bad.qd[3] = NAN;
  for (int k = 0; k < 3; k++) {
    EXPECT_EQ(hal_robot_write(p.inst(), &bad), HAL_EINVAL);
    EXPECT_EQ(p.inst()->api->robot_write(p.inst(), &bad), HAL_EINVAL) << "the slot itself";
    bad.qd[3] = k == 0 ? INFINITY : -INFINITY;
    ASSERT_EQ(hal_sim_step(p.inst(), kPeriod), HAL_OK);
  }
  const hal_robot_state s = p.read();
  EXPECT_NE(s.drive[3] & HAL_DRV_WATCHDOG, 0u);
  EXPECT_LT(std::fabs(s.qd[3]), 1e-3) << "the rejected set point never took effect";
}

// ---------------------------------------------------------------------------
// Determinism

namespace {

struct RunLog {
  std::vector<double> q, raw, nav;
};

RunLog noisyRun(uint64_t seed) {
  RunLog log;
  hal_options o = options(kWork, seed);
  o.fts_noise_sigma = 0.3;
  o.fts_bias_drift = 0.05;
  o.nav_noise_sigma = 0.5e-3;
  o.nav_latency = 0.03;
  Plant p(o);
  EXPECT_EQ(p.rc(), HAL_OK);
  if (p.rc() != HAL_OK) return log;
  hal_hand h;
  std::memset(&h, 0, sizeof h);
  h.mode = HAL_HAND_SPRING;
  h.k_lin = 300;
  h.d_lin = 5;
  h.k_rot = 2;
  h.d_rot = 0.05;
  h.target_p[0] = 0.05;
  h.target_p[1] = 0.6;
  h.target_p[2] = 0.45;
  h.target_v[2] = 0.02;
  h.tremor_amp = 0.5;
  h.tremor_hz = 9;
  h.tremor_dir[1] = 1;
  h.noise_sigma = 0.2;
  EXPECT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  for (int k = 0; k < 600; k++) {
    const double w = 0.3 * std::sin(0.01 * k);
    p.cycle(command(true, true, {w, -w, w, w, -w, w}));
    const hal_robot_state s = p.read();
    log.q.insert(log.q.end(), s.q, s.q + 6);
    const hal_fts_sample f = p.fts();
    log.raw.insert(log.raw.end(), f.raw, f.raw + 6);
    hal_nav_frame nf;
    if (hal_nav_read(p.inst(), &nf) == HAL_OK)
      for (int b = 0; b < 2; b++) log.nav.insert(log.nav.end(), nf.body[b].p, nf.body[b].p + 3);
  }
  return log;
}

bool bitwiseEqual(const std::vector<double> &a, const std::vector<double> &b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST(MujocoPlantDeterminism, IdenticalInputsGiveBitIdenticalRuns) {
  const RunLog a = noisyRun(42), b = noisyRun(42), c = noisyRun(43);
  ASSERT_EQ(a.q.size(), 600u * 6);
  ASSERT_GT(a.nav.size(), 0u);
  EXPECT_TRUE(bitwiseEqual(a.q, b.q));
  EXPECT_TRUE(bitwiseEqual(a.raw, b.raw));
  EXPECT_TRUE(bitwiseEqual(a.nav, b.nav));
  // Another seed: other noise, so other readings and another hand.
  EXPECT_FALSE(bitwiseEqual(a.raw, c.raw));
  EXPECT_FALSE(bitwiseEqual(a.nav, c.nav));
  EXPECT_FALSE(bitwiseEqual(a.q, c.q));
}

TEST(MujocoPlantDeterminism, RenderingDoesNotDisturbTheSimulation) {
  std::vector<double> q[2];
  for (int run = 0; run < 2; run++) {
    Plant p(options(kWork));
    ASSERT_OPEN(p);
    for (int k = 0; k < 100; k++) {
      p.cycle(command(true, true, {0.1, 0.1, -0.1, 0.2, 0.2, 0.2}));
      if (run == 1 && k == 50) {
        const std::string path = ::testing::TempDir() + "modicas_plant_det.png";
        ASSERT_EQ(hal_render_png(p.inst(), path.c_str(), 64, 48), HAL_OK);
        std::remove(path.c_str());
      }
      const hal_robot_state s = p.read();
      q[run].insert(q[run].end(), s.q, s.q + 6);
    }
  }
  EXPECT_TRUE(bitwiseEqual(q[0], q[1]));
}

// ---------------------------------------------------------------------------
// Force/torque sensor

TEST(MujocoPlantFts, ReadsTheHandleWeightWithoutNoise) {
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  for (const Vec6 &q0 : {kZero, kWork, Vec6{0.3, 1.2, 0.5, -0.4, 0.6, 0.1}}) {
    Plant p(options(q0));
    ASSERT_OPEN(p);
    p.cycles(command(false, false), 200);  // braked: static once the lock has settled
    const hal_fts_sample f = p.fts();
    EXPECT_EQ(f.status, (uint32_t)HAL_FTS_VALID);
    o.at(q0.data());
    const Vec6 e = o.staticFt();
    EXPECT_LT(maxAbsDiff(e, f.raw), 1e-6);
    EXPECT_NEAR(std::hypot(std::hypot(f.raw[0], f.raw[1]), f.raw[2]), kHandleMass * kG, 1e-6);
  }
}

// The hand pushes on the servo-held arm (tracking zero velocity): the sensor
// reads the weight plus the hand's wrench, both in its own frame; the true
// wrench is the hand's at the TCP in base axes.
TEST(MujocoPlantFts, HandWrenchAppearsInTheReadingWithServosOn) {
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  p.cycles(command(true, true), 200);
  hal_hand h;
  std::memset(&h, 0, sizeof h);
  h.mode = HAL_HAND_WRENCH;
  const double w_base[6] = {5, -3, 8, 0.2, 0.1, -0.3};
  std::memcpy(h.wrench, w_base, sizeof w_base);
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  p.cycles(command(true, true), 300);
  const hal_robot_state s = p.read();
  const hal_fts_sample f = p.fts();
  const Vec6 tw = p.trueWrench();

  // The true wrench is the given one (base frame, at the TCP); the oracle
  // at the arm's current pose moves it to the sensor and into its frame.
  EXPECT_LT(maxAbsDiff(tw, w_base), 1e-12);
  o.at(s.q);
  const Vec6 hand_s = o.atSensor(tw);
  const Vec6 weight = o.staticFt();
  double e = 0;
  for (int i = 0; i < 6; i++) e = std::max(e, std::fabs(f.raw[i] - (weight[i] + hand_s[i])));
  EXPECT_LT(e, 1e-3) << "raw = weight + hand wrench at the sensor";
  std::printf("[ fts      ] servo-held arm, hand wrench: |raw - (weight + hand)| = %.2e\n", e);
}

TEST(MujocoPlantFts, NoiseHasTheConfiguredStatistics) {
  hal_options opt = options(kWork, 7);
  opt.fts_noise_sigma = 0.5;
  Plant p(opt);
  ASSERT_OPEN(p);
  const int n = 4000;
  std::vector<Vec6> raw(n);
  for (int k = 0; k < n; k++) {
    p.cycle(command(false, false));
    const hal_fts_sample f = p.fts();
    std::copy(f.raw, f.raw + 6, raw[k].begin());
  }
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  o.at(kWork.data());
  const Vec6 e = o.staticFt();
  for (int i = 0; i < 6; i++) {
    double mean = 0, var = 0;
    for (const Vec6 &r : raw) mean += r[i];
    mean /= n;
    for (const Vec6 &r : raw) var += (r[i] - mean) * (r[i] - mean);
    const double sd = std::sqrt(var / (n - 1)), sigma = i < 3 ? 0.5 : 0.05;
    EXPECT_NEAR(sd / sigma, 1.0, 0.05) << "channel " << i;
    EXPECT_NEAR(mean, e[i], 4 * sigma / std::sqrt(n)) << "channel " << i;
  }

}

// Drift only: the increments from one period to the next are the random
// walk's, sigma = drift * sqrt(period) (torques: 0.1 m times that).
TEST(MujocoPlantFts, BiasDriftIsARandomWalkOfTheConfiguredRate) {
  hal_options opt = options(kWork, 8);
  opt.fts_bias_drift = 2.0;  // [N/sqrt(s)]
  Plant p(opt);
  ASSERT_OPEN(p);
  const int n = 4000;
  Vec6 prev{};
  std::array<double, 6> sum2{};
  for (int k = 0; k <= n; k++) {
    p.cycle(command(false, false));
    const hal_fts_sample f = p.fts();
    if (k > 0)
      for (int i = 0; i < 6; i++) sum2[i] += (f.raw[i] - prev[i]) * (f.raw[i] - prev[i]);
    std::copy(f.raw, f.raw + 6, prev.begin());
  }
  for (int i = 0; i < 6; i++) {
    const double sigma = 2.0 * std::sqrt(kPeriod) * (i < 3 ? 1.0 : 0.1);
    EXPECT_NEAR(std::sqrt(sum2[i] / n) / sigma, 1.0, 0.05) << "channel " << i;
  }
}

TEST(MujocoPlantFts, OneSamplePerPeriodStaleOtherwiseAndSaturation) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  hal_fts_sample f = p.fts();
  const uint32_t seq0 = f.seq;
  // Nothing new without a period.
  EXPECT_EQ(hal_fts_read(p.inst(), &f), HAL_ENODATA);
  EXPECT_NE(f.status & HAL_FTS_STALE, 0u);
  EXPECT_EQ(f.seq, seq0);
  for (int k = 1; k <= 5; k++) {
    p.cycle(command(false, false));
    f = p.fts();
    EXPECT_EQ(f.seq, seq0 + k);
    EXPECT_EQ(f.stamp_ns % kStepNs, 0u);
    EXPECT_LE(f.stamp_ns, p.read().stamp_ns);
  }
  // 600 N on the braked arm: beyond the 500 N range.
  hal_hand h;
  std::memset(&h, 0, sizeof h);
  h.mode = HAL_HAND_WRENCH;
  h.wrench[2] = -600;
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  p.cycle(command(false, false));
  f = p.fts();
  EXPECT_EQ(f.status, (uint32_t)(HAL_FTS_VALID | HAL_FTS_SATURATED));
  h.wrench[2] = 0;
  h.wrench[3] = 60;  // 60 N m: beyond 50 N m
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  p.cycle(command(false, false));
  EXPECT_EQ(p.fts().status, (uint32_t)(HAL_FTS_VALID | HAL_FTS_SATURATED));
  h.mode = HAL_HAND_OFF;
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  p.cycle(command(false, false));
  EXPECT_EQ(p.fts().status, (uint32_t)HAL_FTS_VALID);
}

// ---------------------------------------------------------------------------
// The hand

TEST(MujocoPlantHand, SpringPullsTowardItsTargetAndShowsInTheSensor) {
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  p.cycles(command(true, true), 200);
  o.at(p.read().q);
  const int tcp = o.site("tcp");
  const Eigen::Vector3d p0 = o.pos(tcp);
  hal_hand h;
  std::memset(&h, 0, sizeof h);
  h.mode = HAL_HAND_SPRING;
  h.k_lin = 500;
  h.d_lin = 10;
  h.k_rot = 1;
  h.d_rot = 0.02;
  const Eigen::Vector3d offset(0.01, -0.004, 0.006);
  for (int i = 0; i < 3; i++) h.target_p[i] = p0(i) + offset(i);
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);  // target_R = 0: hold the orientation
  p.cycles(command(true, true), 200);                  // the servo holds the arm still

  const hal_robot_state s = p.read();
  o.at(s.q);
  const Vec6 tw = p.trueWrench();
  // k * (target - TCP), base frame. The TCP has given way a little (the
  // velocity servo's integrator is a position spring of M kp / ti per
  // joint), and is at rest again.
  const Eigen::Vector3d target = p0 + offset;
  const Eigen::Vector3d Fe = 500.0 * (target - o.pos(tcp));
  for (int i = 0; i < 3; i++) EXPECT_NEAR(tw[i], Fe(i), 1e-3) << "force " << i;
  EXPECT_GT(Fe.norm(), 0.9 * 500.0 * offset.norm()) << "the servo holds most of the pull";
  std::printf("[ hand     ] spring pull %.3f N of %.3f N at the held arm (TCP gave way %.2f mm)\n",
              Fe.norm(), 500.0 * offset.norm(), (o.pos(tcp) - p0).norm() * 1e3);
  const Vec6 weight = o.staticFt(), hand_s = o.atSensor(tw);
  const hal_fts_sample f = p.fts();
  for (int i = 0; i < 6; i++) EXPECT_NEAR(f.raw[i], weight[i] + hand_s[i], 1e-3) << "raw " << i;

  // Servos off and brakes released: the spring (with gravity) moves the arm.
  h.target_v[2] = 0.0;
  h.f_max = 3.0;  // and the clamp holds the force to 3 N
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  p.cycles(command(false, true), 20);
  const Vec6 tw2 = p.trueWrench();
  EXPECT_LE(std::hypot(std::hypot(tw2[0], tw2[1]), tw2[2]), 3.0 + 1e-12);
}

// The rotational spring turns the tool toward target_R: only W3 (the flange
// axis) free, servos off, target = the TCP turned by 0.2 rad about its z.
TEST(MujocoPlantHand, RotationalSpringTurnsTheToolTowardTheTarget) {
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  o.at(kWork.data());
  const Mat3 R = o.rot(o.site("tcp"));
  const Mat3 Rt = R * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  hal_hand h;
  std::memset(&h, 0, sizeof h);
  h.mode = HAL_HAND_SPRING;
  h.k_rot = 1.0;
  h.d_rot = 0.05;
  for (int i = 0; i < 9; i++) h.target_R[i] = Rt.data()[i];
  const Eigen::Vector3d tcp = o.pos(o.site("tcp"));
  for (int i = 0; i < 3; i++) h.target_p[i] = tcp(i);  // k_lin = 0 anyway
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  hal_robot_command c = command(false, false);
  c.brake_release[5] = 1;
  p.cycles(c, 1500);
  const hal_robot_state s = p.read();
  EXPECT_NEAR(s.q[5] - kWork[5], 0.2, 0.01);
  for (int i = 0; i < 5; i++) EXPECT_NEAR(s.q[i], kWork[i], 1e-6) << kJoint[i];
}

TEST(MujocoPlantHand, TremorAndMovingTargetAndInputChecks) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  hal_hand h;
  std::memset(&h, 0, sizeof h);
  h.mode = HAL_HAND_WRENCH;
  h.tremor_amp = 2.0;
  h.tremor_hz = 10.0;
  h.tremor_dir[0] = 3.0;  // normalised by the plant
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  // A 10 Hz tremor of 2 N along x: over 0.1 s the hand's force swings
  // through 0 and +-2 N (checked on its norm).
  double lo = 1e9, hi = 0;
  for (int k = 0; k < 100; k++) {
    p.cycle(command(false, false));
    const Vec6 w = p.trueWrench();
    const double fn = std::hypot(std::hypot(w[0], w[1]), w[2]);
    lo = std::min(lo, fn);
    hi = std::max(hi, fn);
  }
  EXPECT_NEAR(hi, 2.0, 0.01);
  EXPECT_LT(lo, 0.15);

  // A target moving at 0.1 m/s away from the braked arm's TCP: with k = 100
  // N/m and no damping the pull grows as k v t.
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  o.at(kWork.data());
  const Eigen::Vector3d p0 = o.pos(o.site("tcp"));
  hal_hand m;
  std::memset(&m, 0, sizeof m);
  m.mode = HAL_HAND_SPRING;
  m.k_lin = 100;
  for (int i = 0; i < 3; i++) m.target_p[i] = p0(i);
  m.target_v[0] = 0.1;
  const uint64_t t_set = p.read().stamp_ns;
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &m), HAL_OK);
  p.cycles(command(false, false), 100);
  // the wrench belongs to the last step, one step before the plant time
  const double t = (double)(p.read().stamp_ns - kStepNs - t_set) * 1e-9;
  const Vec6 w = p.trueWrench();
  EXPECT_NEAR(std::hypot(std::hypot(w[0], w[1]), w[2]), 100 * 0.1 * t, 1e-6);

  hal_hand bad = h;
  bad.mode = (hal_hand_mode)7;
  EXPECT_EQ(hal_sim_set_hand(p.inst(), &bad), HAL_EINVAL);
  bad = h;
  bad.k_lin = NAN;
  EXPECT_EQ(hal_sim_set_hand(p.inst(), &bad), HAL_EINVAL);
  bad = h;
  bad.k_lin = -1;
  EXPECT_EQ(hal_sim_set_hand(p.inst(), &bad), HAL_EINVAL);
  bad = h;
  bad.mode = HAL_HAND_SPRING;
  bad.target_R[0] = 2;  // not a rotation
  EXPECT_EQ(hal_sim_set_hand(p.inst(), &bad), HAL_EINVAL);
  bad.target_R[0] = -1;
  bad.target_R[4] = 1;
  bad.target_R[8] = 1;  // orthogonal, but a reflection
  EXPECT_EQ(hal_sim_set_hand(p.inst(), &bad), HAL_EINVAL);
  bad.target_R[0] = 1;
  EXPECT_EQ(hal_sim_set_hand(p.inst(), &bad), HAL_OK);

  h.switch_pressed = 3;
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  uint8_t sw = 0;
  EXPECT_EQ(mujoco_plant_hand_switches(p.inst(), &sw), HAL_OK);
  EXPECT_EQ(sw, 3);
}

// ---------------------------------------------------------------------------
// Navigation

namespace {

Eigen::Vector3d inCamera(const Oracle &o, const char *site) {
  const int c = o.site("nav_camera"), s = o.site(site);
  return o.rot(c).transpose() * (o.pos(s) - o.pos(c));
}

}  // namespace

TEST(MujocoPlantNav, FramesAt60HzWithTheConfiguredLatency) {
  hal_options opt = options(kWork);
  opt.nav_latency = 0.035;
  Plant p(opt);
  ASSERT_OPEN(p);
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  o.at(kWork.data());
  const Eigen::Vector3d tool = inCamera(o, "tool_marker"), patient = inCamera(o, "patient_marker");

  hal_nav_frame f;
  EXPECT_EQ(hal_nav_read(p.inst(), &f), HAL_ENODATA) << "no frame before the first step";
  int in_first_second = 0, total = 0, moved_seen_at = -1;
  uint32_t last_seq = 0;
  uint64_t last_stamp = 0;
  const double moved[3] = {0.75, 0.05, 0.2}, q_id[4] = {1, 0, 0, 0};
  for (int k = 1; k <= 1500; k++) {
    if (k == 1000) {
      ASSERT_EQ(mujoco_plant_set_patient(p.inst(), moved, q_id), HAL_OK);
    }
    p.cycle(command(false, false));
    const uint64_t now = p.read().stamp_ns;
    const int rc = hal_nav_read(p.inst(), &f);
    if (rc == HAL_ENODATA) continue;
    ASSERT_EQ(rc, HAL_OK);
    total++;
    EXPECT_EQ(f.seq, last_seq + 1) << "read every period: no frame skipped";
    // Delivered no earlier than latency after capture, within one period.
    EXPECT_GE(now, f.stamp_ns + 35000000u);
    EXPECT_LT(now, f.stamp_ns + 35000000u + 1000000u + kStepNs);
    if (last_seq) {
      const double dt = (double)(f.stamp_ns - last_stamp) * 1e-9;
      EXPECT_NEAR(dt, 1.0 / 60, 0.65e-3);
    }
    if (f.stamp_ns < 1000000000u) in_first_second++;
    last_seq = f.seq;
    last_stamp = f.stamp_ns;
    ASSERT_EQ(f.n_bodies, 3u);
    EXPECT_EQ(f.body[0].valid, 1);
    EXPECT_EQ(f.body[1].valid, 1);
    for (int i = 0; i < 3; i++) EXPECT_NEAR(f.body[0].p[i], tool(i), 1e-6) << "tool " << i;
    const bool shows_move = std::fabs(f.body[1].p[0] - patient(0)) > 1e-3 ||
                            std::fabs(f.body[1].p[1] - patient(1)) > 1e-3 ||
                            std::fabs(f.body[1].p[2] - patient(2)) > 1e-3;
    if (shows_move && moved_seen_at < 0) moved_seen_at = k;
    if (!shows_move) {
      for (int i = 0; i < 3; i++) EXPECT_NEAR(f.body[1].p[i], patient(i), 1e-9) << "patient " << i;
    }
  }
  EXPECT_NEAR(in_first_second, 60, 1);
  EXPECT_NEAR(total, 1.465 * 60, 2);
  // The patient moved at 999 ms; the first frame that shows it was captured
  // after that, so it arrives after 999 ms + latency.
  EXPECT_GE(moved_seen_at, 999 + 35);
  EXPECT_LE(moved_seen_at, 999 + 35 + 18);
  std::printf("[ nav      ] %d frames in the first second, move seen %d ms after it happened "
              "(latency 35 ms + frame phase)\n",
              in_first_second, moved_seen_at - 999);
}

TEST(MujocoPlantNav, PoseNoiseAndOrientation) {
  hal_options opt = options(kWork, 11);
  opt.nav_noise_sigma = 1e-3;
  opt.nav_rate_hz = 100;
  Plant p(opt);
  ASSERT_OPEN(p);
  Oracle o;
  ASSERT_NE(o.m, nullptr);
  o.at(kWork.data());
  const Eigen::Vector3d patient = inCamera(o, "patient_marker");
  const int cam = o.site("nav_camera"), pm = o.site("patient_marker");
  const Mat3 R = o.rot(cam).transpose() * o.rot(pm);
  double q_expect[4];
  mju_mat2Quat(q_expect, R.data());
  if (q_expect[0] < 0)
    for (double &x : q_expect) x = -x;

  double sum2 = 0;
  int n = 0;
  for (int k = 0; k < 3000; k++) {
    p.cycle(command(false, false));
    hal_nav_frame f;
    if (hal_nav_read(p.inst(), &f) != HAL_OK) continue;
    for (int i = 0; i < 3; i++) {
      const double e = f.body[1].p[i] - patient(i);
      sum2 += e * e;
    }
    n += 3;
    for (int i = 0; i < 4; i++) EXPECT_NEAR(f.body[1].q[i], q_expect[i], 1e-12);
    EXPECT_GE(f.body[0].q[0], 0.0);
  }
  EXPECT_NEAR(n / 3, 300, 1);
  // nav_noise_sigma is the 3D RMS of the position error (sigma / sqrt(3) per axis)
  EXPECT_NEAR(std::sqrt(sum2 / (n / 3)) / 1e-3, 1.0, 0.08);
}

// ---------------------------------------------------------------------------
// Fault injection (hal_sim_inject)

TEST(MujocoPlantInject, FaultsShowAsTheHalDescribes) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  const hal_robot_command c = command(true, true);
  p.cycles(c, 50);
  // A drive fault on W2: the drive stops and brakes, W2 shows FAULT.
  ASSERT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_DRIVE_FAULT, 4), HAL_OK);
  p.cycle(c);
  hal_robot_state s = p.read();
  for (int i = 0; i < 6; i++) {
    EXPECT_EQ((s.drive[i] & HAL_DRV_FAULT) != 0, i == 4) << kJoint[i];
    EXPECT_NE(s.drive[i] & HAL_DRV_BRAKE_ON, 0u) << kJoint[i];
    EXPECT_EQ(s.drive[i] & HAL_DRV_SERVO_ON, 0u) << kJoint[i];
  }
  ASSERT_EQ(hal_robot_clear_fault(p.inst()), HAL_OK);
  p.cycle(c);
  s = p.read();
  EXPECT_EQ(s.drive[4] & HAL_DRV_FAULT, 0u);
  EXPECT_NE(s.drive[4] & HAL_DRV_SERVO_ON, 0u);
  // Read errors.
  ASSERT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_READ_ERROR, 2), HAL_OK);
  EXPECT_EQ(hal_robot_read(p.inst(), &s), HAL_EIO);
  EXPECT_EQ(hal_robot_read(p.inst(), &s), HAL_EIO);
  EXPECT_EQ(hal_robot_read(p.inst(), &s), HAL_OK);
  // Stale FT samples, then a NaN one.
  ASSERT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_FTS_STALE, 3), HAL_OK);
  hal_fts_sample f;
  p.fts();
  for (int k = 0; k < 3; k++) {
    p.cycle(c);
    EXPECT_EQ(hal_fts_read(p.inst(), &f), HAL_ENODATA);
  }
  p.cycle(c);
  EXPECT_EQ(hal_fts_read(p.inst(), &f), HAL_OK);
  ASSERT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_FTS_NAN, 0), HAL_OK);
  p.cycle(c);
  EXPECT_TRUE(std::isnan(p.fts().raw[0]));
  p.cycle(c);
  EXPECT_FALSE(std::isnan(p.fts().raw[0]));
  // Lost writes trip the watchdog.
  ASSERT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_STOP_WRITES, 3), HAL_OK);
  p.cycles(c, 3);
  EXPECT_NE(p.read().drive[0] & HAL_DRV_WATCHDOG, 0u);
  EXPECT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_DRIVE_FAULT, 6), HAL_EINVAL);
  EXPECT_EQ(hal_sim_inject(p.inst(), (hal_inject_kind)99, 0), HAL_EINVAL);
}

// ---------------------------------------------------------------------------
// Rendering

namespace {

// Decodes a PNG file; empty on failure.
std::vector<unsigned char> readPng(const std::string &path, int *w, int *h) {
  png_image img;
  std::memset(&img, 0, sizeof img);
  img.version = PNG_IMAGE_VERSION;
  std::vector<unsigned char> px;
  if (!png_image_begin_read_from_file(&img, path.c_str())) return px;
  img.format = PNG_FORMAT_RGB;
  px.resize(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, px.data(), 0, nullptr)) {
    png_image_free(&img);
    px.clear();
    return px;
  }
  *w = (int)img.width;
  *h = (int)img.height;
  return px;
}

}  // namespace

TEST(MujocoPlantRender, WritesAPngOfTheScene) {
  Plant p(options({-1.5708, 0.2615, 1.7475, 0, -0.4383, 0}));
  ASSERT_OPEN(p);
  p.cycles(command(true, true), 10);
  const std::string path = ::testing::TempDir() + "modicas_plant_render.png";
  std::remove(path.c_str());
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(hal_render_png(p.inst(), path.c_str(), 640, 480), HAL_OK);
  const double first = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int w = 0, h = 0;
  const std::vector<unsigned char> px = readPng(path, &w, &h);
  ASSERT_FALSE(px.empty()) << path;
  EXPECT_EQ(w, 640);
  EXPECT_EQ(h, 480);
  // Not one colour: sky, floor, arm and patient give many.
  std::vector<uint32_t> colours;
  for (size_t i = 0; i + 2 < px.size(); i += 3 * 7)
    colours.push_back((uint32_t)px[i] << 16 | (uint32_t)px[i + 1] << 8 | px[i + 2]);
  std::sort(colours.begin(), colours.end());
  const size_t distinct = std::unique(colours.begin(), colours.end()) - colours.begin();
  EXPECT_GT(distinct, 100u);
  // The sky (gradient, light at the top) is above the floor (dark).
  const auto lum = [&](int x, int y) {
    const unsigned char *q = &px[3 * (y * w + x)];
    return 0.3 * q[0] + 0.59 * q[1] + 0.11 * q[2];
  };
  EXPECT_NE(lum(5, 5), lum(5, h - 5));
  // A second picture reuses the context; sizes beyond the buffer are refused.
  const std::string small = ::testing::TempDir() + "modicas_plant_render_small.png";
  ASSERT_EQ(hal_render_png(p.inst(), small.c_str(), 320, 240), HAL_OK);
  EXPECT_FALSE(readPng(small, &w, &h).empty());
  EXPECT_EQ(w, 320);
  std::remove(small.c_str());
  EXPECT_EQ(hal_render_png(p.inst(), path.c_str(), 4000, 100), HAL_EINVAL);
  EXPECT_EQ(hal_render_png(p.inst(), path.c_str(), 0, 100), HAL_EINVAL);
  EXPECT_EQ(hal_render_png(p.inst(), "/nonexistent/dir/x.png", 64, 48), HAL_EIO);
  std::printf("[ render   ] 640 x 480 PNG in %.2f s (context set-up included): %s\n", first,
              path.c_str());
}

// ---------------------------------------------------------------------------
// Speed (reported, loosely checked): simulated seconds per wall second with
// the executive's 1 kHz period, servos on, hand spring and both sensors read.
TEST(MujocoPlantSpeed, SimulatesFasterThanRealTime) {
  Plant p(options(kWork));
  ASSERT_OPEN(p);
  hal_hand h;
  std::memset(&h, 0, sizeof h);
  h.mode = HAL_HAND_SPRING;
  h.k_lin = 200;
  h.d_lin = 5;
  ASSERT_EQ(hal_sim_set_hand(p.inst(), &h), HAL_OK);
  const int n = 2000;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < n; k++) {
    p.cycle(command(true, true, {0.05, 0.05, -0.05, 0.1, 0.1, 0.1}));
    (void)p.read();
    hal_fts_sample f;
    hal_nav_frame nf;
    (void)hal_fts_read(p.inst(), &f);
    (void)hal_nav_read(p.inst(), &nf);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double ratio = n * kPeriod / wall;
  std::printf("[ speed    ] %.1f simulated s per wall s at 1 kHz (%.1f us per period)\n", ratio,
              wall / n * 1e6);
  EXPECT_GT(ratio, 1.0);
}
