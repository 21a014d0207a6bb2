// test_fts_support.hpp - helpers of the HPL-FTS tests (test_fts_*.cpp): a
// HAL instance opened for one test, HPL-FTS driven by it cycle by cycle
// with the firmware's own forward kinematics, and Eigen views.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cstring>

extern "C" {
#include "fts/hpl_fts.h"
#include "tool_calib.h"
#include "hal.h"
#include "kin/pa10_kin.h"
#include "mujoco_plant.h"
}

namespace fts_test {

using Vec6 = std::array<double, 6>;
using V6 = Eigen::Matrix<double, 6, 1>;

constexpr double kPeriod = 0.001;  // 1 kHz [s]
constexpr double kG = 9.81;

inline V6 v6(const double *w) {
  V6 r;
  for (int i = 0; i < 6; i++) r(i) = w[i];
  return r;
}

inline hal_options plantOptions(const Vec6 &q0, uint64_t seed = 1) {
  hal_options o;
  hal_options_default(&o);
  for (int i = 0; i < 6; i++) o.q0[i] = q0[i];
  o.seed = seed;
  o.control_period = kPeriod;
  return o;
}

inline hal_robot_command hwCommand(bool servo, bool release, const Vec6 &qd = {}) {
  hal_robot_command c;
  std::memset(&c, 0, sizeof c);
  c.servo_on = servo ? 1 : 0;
  for (int i = 0; i < 6; i++) {
    c.qd[i] = qd[i];
    c.brake_release[i] = release ? 1 : 0;
  }
  return c;
}

// The model's default tool geometry: TCP 100 mm along the flange z.
inline pa10_kin_params modelKin() {
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_kin_set_tcp(&kp, 0, 0, 0.10, 0, 0, 0);
  return kp;
}

// HPL-FTS parameters for exact tests: the default chain, no tare, no drift
// tracking, the given dead load.
inline hpl_fts_params exactParams(double mass, const double com[3], double period = kPeriod) {
  hpl_fts_params p;
  hpl_fts_params_default(&p, period);
  p.tool.mass = mass;
  for (int i = 0; i < 3; i++) p.tool.com[i] = com[i];
  p.tare_s = 0.0;
  p.bias_tau_s = 0.0;
  return p;
}

// One HAL instance, opened for one test and closed at its end, with
// HPL-FTS on top, run as the executive runs it: read the arm, FK,
// HPL-FTS, write, step.
class Rig {
 public:
  Rig(hal_instance *inst, const hal_options &o, const hpl_fts_params &p)
      : inst_(inst), kp_(modelKin()) {
    rc_ = hal_open(inst_, &o);
    fts_rc_ = hpl_fts_init(&fts_, &p);
  }
  ~Rig() { hal_close(inst_); }
  Rig(const Rig &) = delete;
  Rig &operator=(const Rig &) = delete;

  int rc() const { return rc_; }
  int ftsRc() const { return fts_rc_; }
  hal_instance *inst() const { return inst_; }
  hpl_fts &fts() { return fts_; }
  const hpl_fts_output &out() const { return fts_.out; }
  const pa10_kin_params &kin() const { return kp_; }
  const pa10_fk &fk() const { return fk_; }
  const hal_robot_state &robot() const { return st_; }

  // Reads the arm and computes the FK (no step).
  void sense() {
    std::memset(&st_, 0, sizeof st_);
    EXPECT_EQ(hal_robot_read(inst_, &st_), HAL_OK);
    EXPECT_EQ(pa10_fk_compute(&kp_, st_.q, &fk_), KIN_OK);
  }
  // One control period: sense, optionally HPL-FTS, write, step.
  int cycle(const hal_robot_command &c, bool run_fts = true) {
    sense();
    int f = run_fts ? hpl_fts_exec(&fts_, inst_, &kp_, &fk_) : HPL_FTS_OK;
    EXPECT_EQ(hal_robot_write(inst_, &c), HAL_OK);
    EXPECT_EQ(hal_sim_step(inst_, kPeriod), HAL_OK);
    return f;
  }
  void cycles(const hal_robot_command &c, int n, bool run_fts = true) {
    for (int k = 0; k < n; k++) cycle(c, run_fts);
  }
  // HPL-FTS on the sample waiting now (after a step), without stepping.
  int exec() {
    sense();
    return hpl_fts_exec(&fts_, inst_, &kp_, &fk_);
  }
  Vec6 trueWrench() const {
    Vec6 w{};
    EXPECT_EQ(hal_sim_true_wrench(inst_, w.data()), HAL_OK);
    return w;
  }
  void setHand(const hal_hand &h) { EXPECT_EQ(hal_sim_set_hand(inst_, &h), HAL_OK); }

 private:
  hal_instance *inst_;
  pa10_kin_params kp_;
  int rc_ = -99, fts_rc_ = -99;
  hpl_fts fts_;
  hal_robot_state st_{};
  pa10_fk fk_{};
};

inline hal_hand handWrench(const Vec6 &w, uint8_t switches = 1) {
  hal_hand h;
  std::memset(&h, 0, sizeof h);
  h.mode = HAL_HAND_WRENCH;
  for (int i = 0; i < 6; i++) h.wrench[i] = w[i];
  h.switch_pressed = switches;
  return h;
}

inline Eigen::Matrix3d rotOf(const kin_mat3 &R) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) r(i, j) = R.m[i][j];
  return r;
}

}  // namespace fts_test
