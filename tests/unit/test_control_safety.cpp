// Safety layer (firmware/control/safety.c): non-finite commands, joint
// position braking, speed clamp, acceleration and jerk limits, TCP speed,
// measured-state faults, the latch and the ramp to zero, flags to string.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "test_support.hpp"

extern "C" {
#include "control/safety.h"
}

using namespace modicas_test;

namespace {

using J6 = std::array<double, 6>;

ctl_params params() {
  ctl_params p;
  ctl_params_default(&p);
  pa10_kin_set_tcp(&p.kin, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
  return p;
}

const J6 kWork = deg({0, 15, 100, 0, -25, 0});

ctl_joint_state state(const J6 &q, const J6 &qd = J6{}) {
  ctl_joint_state js{};
  for (int i = 0; i < 6; i++) {
    js.q[i] = q[i];
    js.qd[i] = qd[i];
  }
  return js;
}

std::string flagsStr(uint32_t f) {
  char buf[256];
  safety_flags_str(f, buf, sizeof buf);
  return buf;
}

}  // namespace

TEST(ControlSafety, NonFiniteCommandBecomesZeroAndAFault) {
  ctl_params p = params();
  safety_state s;
  safety_init(&s, nullptr);
  ctl_joint_state js = state(kWork);
  J6 in = deg({1, 2, 3, 4, 5, 6}), out;
  in[2] = NAN;
  uint32_t f = 0;
  safety_filter(&s, &p, &js, in.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_NONFINITE) << flagsStr(f);
  EXPECT_TRUE(safety_is_fault(f));
  EXPECT_TRUE(s.latched & SAFETY_NONFINITE);
  for (double v : out) EXPECT_EQ(v, 0.0);  // from rest: hold
  EXPECT_TRUE(safety_stopped(&s));

  // while moving: no jump to zero, a ramp; Inf likewise
  J6 moving = deg({20, -20, 10, 40, -40, 30});
  safety_init(&s, moving.data());
  in = moving;
  in[0] = INFINITY;
  safety_filter(&s, &p, &js, in.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_NONFINITE);
  for (int i = 0; i < 6; i++) {
    EXPECT_TRUE(std::isfinite(out[i]));
    EXPECT_LE(std::fabs(out[i] - moving[i]), p.qdd_max[i] * p.dt * (1 + 1e-12));
    EXPECT_LT(std::fabs(out[i]), std::fabs(moving[i]));
  }
  EXPECT_FALSE(safety_stopped(&s));
}

TEST(ControlSafety, VelocityClampKeepsTheDirection) {
  ctl_params p = params();
  for (int i = 0; i < 6; i++) p.qdd_max[i] = 1e6;  // isolate the speed clamp
  safety_state s;
  safety_init(&s, nullptr);
  ctl_joint_state js = state(kWork);
  J6 in = deg({10, -60, 20, 90, -30, 200}), out;  // S2 2x, W3 3.3x too fast
  uint32_t f;
  safety_filter(&s, &p, &js, in.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_VEL_CLAMP) << flagsStr(f);
  EXPECT_FALSE(safety_is_fault(f));
  double k = out[0] / in[0], worst = 0;
  for (int i = 0; i < 6; i++) {
    EXPECT_NEAR(out[i], k * in[i], 1e-15) << i;  // one factor for all: direction kept
    worst = std::max(worst, std::fabs(out[i]) / p.qd_max[i]);
  }
  EXPECT_NEAR(worst, 1.0, 1e-12);  // the worst joint exactly at its limit
  EXPECT_NEAR(k, p.qd_max[5] / in[5], 1e-12);

  // within the limits: untouched, no flag
  J6 ok = deg({10, -20, 20, 50, -30, 50});
  safety_filter(&s, &p, &js, ok.data(), out.data(), &f);
  EXPECT_EQ(f, 0u) << flagsStr(f);
  for (int i = 0; i < 6; i++) EXPECT_EQ(out[i], ok[i]);
}

TEST(ControlSafety, AccelerationLimitTurnsAStepIntoARamp) {
  ctl_params p = params();
  safety_state s;
  safety_init(&s, nullptr);
  ctl_joint_state js = state(kWork);
  J6 in = deg({25, -25, 10, 50, 0, -50}), out, prev{};
  uint32_t f;
  int k_reach = -1;
  for (int k = 0; k < 200; k++) {
    safety_filter(&s, &p, &js, in.data(), out.data(), &f);
    bool reached = true;
    for (int i = 0; i < 6; i++) {
      EXPECT_LE(std::fabs(out[i] - prev[i]), p.qdd_max[i] * p.dt * (1 + 1e-12)) << k;
      if (out[i] != in[i]) reached = false;
    }
    for (int i = 0; i < 6; i++) js.qd[i] = out[i];  // an ideal drive follows
    EXPECT_FALSE(safety_is_fault(f)) << flagsStr(f);
    if (!reached) {
      EXPECT_TRUE(f & SAFETY_ACC_CLAMP) << k;
    } else if (k_reach < 0) {
      k_reach = k;
    }
    prev = out;
  }
  // the slowest joint (S1/S2: 25 deg/s at 100 deg/s^2) needs 0.25 s
  EXPECT_EQ(k_reach, (int)std::ceil(0.25 / p.dt) - 1);
  EXPECT_FALSE(f & SAFETY_ACC_CLAMP);
  // and back to zero: also a ramp
  J6 zero{};
  safety_filter(&s, &p, &js, zero.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_ACC_CLAMP);
  EXPECT_NEAR(out[0], in[0] - p.qdd_max[0] * p.dt, 1e-15);
}

TEST(ControlSafety, OptionalJerkLimitBoundsTheChangeOfAcceleration) {
  ctl_params p = params();
  for (int i = 0; i < 6; i++) p.qddd_max[i] = 2000 * kDeg;  // [rad/s^3]
  safety_state s;
  safety_init(&s, nullptr);
  ctl_joint_state js = state(kWork);
  J6 in = deg({25, 0, 0, 0, 0, 0}), out;
  uint32_t f, any = 0;
  double a_prev = 0, v_prev = 0;
  for (int k = 0; k < 300; k++) {
    safety_filter(&s, &p, &js, in.data(), out.data(), &f);
    any |= f;
    double a = (out[0] - v_prev) / p.dt;
    EXPECT_LE(std::fabs(a - a_prev), p.qddd_max[0] * p.dt * (1 + 1e-9)) << k;
    EXPECT_LE(std::fabs(a), p.qdd_max[0] * (1 + 1e-12)) << k;
    EXPECT_LE(std::fabs(out[0]), p.qd_max[0] * (1 + 1e-12)) << k;
    a_prev = a;
    v_prev = out[0];
    js.qd[0] = out[0];
  }
  EXPECT_TRUE(any & SAFETY_JERK_CLAMP);
  EXPECT_FALSE(safety_is_fault(any)) << flagsStr(any);
  EXPECT_EQ(out[0], in[0]);  // arrives
}

TEST(ControlSafety, PositionLimitBrakesEveryModesOutput) {
  // Whatever the controller asks, a joint stops before q_max - margin; the
  // deceleration stays within qdd_max (ideal drive).
  ctl_params p = params();
  for (int j = 0; j < 6; j++) {
    for (int dir : {+1, -1}) {
      J6 q0 = kWork;
      q0[j] = dir * (p.q_max[j] - 15 * kDeg);
      ctl_joint_state js = state(q0);
      safety_state s;
      safety_init(&s, nullptr);
      J6 in{}, out, prev{};
      in[j] = dir * 10.0;  // far too fast, toward the limit
      const double stop = dir > 0 ? p.q_max[j] - p.q_margin : p.q_min[j] + p.q_margin;
      uint32_t f, any = 0;
      for (int k = 0; k < 1500; k++) {
        safety_filter(&s, &p, &js, in.data(), out.data(), &f);
        any |= f;
        ASSERT_LE(std::fabs(out[j] - prev[j]), p.qdd_max[j] * p.dt * (1 + 1e-9)) << j << " " << k;
        prev = out;
        for (int i = 0; i < 6; i++) {
          js.qd[i] = out[i];
          js.q[i] += out[i] * p.dt;
        }
        ASSERT_LE(dir * (js.q[j] - stop), 1e-12) << "joint " << j << " passed its braking point";
      }
      EXPECT_TRUE(any & SAFETY_POS_LIMIT);
      EXPECT_FALSE(safety_is_fault(any)) << flagsStr(any);
      EXPECT_NEAR(js.q[j], stop, 1e-9);
    }
  }
}

TEST(ControlSafety, TcpSpeedLimitScalesTheWholeVector) {
  ctl_params p = params();
  safety_state s;
  J6 in = deg({10, -8, 12, 0, 5, 0}), out;
  safety_init(&s, in.data());  // already moving: no acceleration clamp
  ctl_joint_state js = state(kWork, in);
  pa10_fk fk = fkOf(p.kin, kWork);
  kin_mat6 J;
  pa10_jacobian(&fk, PA10_POINT_TCP, &J);
  Eigen::Matrix<double, 6, 1> v;
  for (int i = 0; i < 6; i++) v(i) = in[i];
  double speed_in = (toEigen(J) * v).head<3>().norm();
  ASSERT_GT(speed_in, 0.1);
  uint32_t f;
  safety_filter(&s, &p, &js, in.data(), out.data(), &f);
  EXPECT_FALSE(f & SAFETY_TCP_SPEED) << "off by default";
  safety_set_tcp_limit(&s, 0.05);
  safety_init(&s, in.data());
  safety_set_tcp_limit(&s, 0.05);
  p.qdd_max[0] = p.qdd_max[1] = p.qdd_max[2] = p.qdd_max[4] = 1e6;  // isolate
  safety_filter(&s, &p, &js, in.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_TCP_SPEED) << flagsStr(f);
  for (int i = 0; i < 6; i++) v(i) = out[i];
  EXPECT_NEAR((toEigen(J) * v).head<3>().norm(), 0.05, 1e-12);
  double k = out[0] / in[0];
  for (int i = 0; i < 6; i++) EXPECT_NEAR(out[i], k * in[i], 1e-15);
}

TEST(ControlSafety, MeasuredPositionAndVelocityFaults) {
  ctl_params p = params();
  safety_state s;
  J6 zero{}, out;
  uint32_t f;

  J6 q = kWork;
  q[1] = p.q_max[1] - 0.5 * kDeg;  // inside the margin band: allowed
  ctl_joint_state js = state(q);
  safety_init(&s, nullptr);
  safety_filter(&s, &p, &js, zero.data(), out.data(), &f);
  EXPECT_FALSE(safety_is_fault(f)) << flagsStr(f);
  q[1] = p.q_max[1] + 0.1 * kDeg;  // beyond the data sheet range
  js = state(q);
  safety_filter(&s, &p, &js, zero.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_MEAS_POS) << flagsStr(f);
  EXPECT_TRUE(safety_is_fault(f));
  q[1] = p.q_min[1] - 0.1 * kDeg;
  js = state(q);
  safety_init(&s, nullptr);
  safety_filter(&s, &p, &js, zero.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_MEAS_POS);

  J6 qd{};
  qd[4] = 1.1 * p.qd_max[4];  // not yet
  js = state(kWork, qd);
  safety_init(&s, qd.data());
  safety_filter(&s, &p, &js, qd.data(), out.data(), &f);
  EXPECT_FALSE(f & SAFETY_MEAS_VEL) << flagsStr(f);
  qd[4] = -1.25 * p.qd_max[4];
  js = state(kWork, qd);
  safety_init(&s, qd.data());
  safety_filter(&s, &p, &js, qd.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_MEAS_VEL) << flagsStr(f);

  js = state(kWork);
  js.qd[0] = NAN;
  safety_init(&s, nullptr);
  safety_filter(&s, &p, &js, zero.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_MEAS_NONFINITE);
  for (double v : out) EXPECT_TRUE(std::isfinite(v));
}

TEST(ControlSafety, TrackingFaultOnlyWhenTheDriveLagsForTooLong) {
  ctl_params p = params();
  safety_state s;
  J6 cmd{}, out;
  cmd[2] = 0.3;  // rad/s
  safety_init(&s, cmd.data());
  ctl_joint_state js = state(kWork);  // the drive does not move at all
  uint32_t f;
  const int n_fault = (int)std::ceil(p.track_err_time / p.dt - 1e-9);
  for (int k = 1; k <= n_fault; k++) {
    safety_filter(&s, &p, &js, cmd.data(), out.data(), &f);
    if (k < n_fault) {
      ASSERT_FALSE(f & SAFETY_TRACKING) << k;
      ASSERT_EQ(out[2], 0.3);
    }
  }
  EXPECT_TRUE(f & SAFETY_TRACKING) << flagsStr(f);

  // a short lag (a few cycles) then following: no fault
  safety_init(&s, cmd.data());
  for (int k = 0; k < 100; k++) {
    js.qd[2] = (k < 5) ? 0.0 : out[2];
    safety_filter(&s, &p, &js, cmd.data(), out.data(), &f);
    ASSERT_FALSE(safety_is_fault(f)) << k << " " << flagsStr(f);
  }
}

TEST(ControlSafety, LatchedFaultRampsToZeroAndHoldsUntilReset) {
  ctl_params p = params();
  safety_state s;
  J6 v0 = deg({20, -10, 15, 40, -30, 25}), out, prev = v0;
  safety_init(&s, v0.data());
  ctl_joint_state js = state(kWork, v0);
  js.qd[3] = 3.0 * p.qd_max[3];  // one cycle of a bad reading
  uint32_t f;
  safety_filter(&s, &p, &js, v0.data(), out.data(), &f);
  EXPECT_TRUE(f & SAFETY_MEAS_VEL);
  for (int i = 0; i < 6; i++) {  // the first ramp step
    EXPECT_LT(std::fabs(out[i]), std::fabs(v0[i]));
    EXPECT_LE(std::fabs(out[i] - v0[i]), p.qdd_max[i] * p.dt * (1 + 1e-12));
  }
  prev = out;
  js = state(kWork, v0);  // the reading is fine again: the fault stays latched
  int k_stop = -1;
  for (int k = 1; k < 200; k++) {
    safety_filter(&s, &p, &js, v0.data(), out.data(), &f);
    EXPECT_FALSE(safety_is_fault(f)) << k;
    EXPECT_TRUE(s.latched & SAFETY_MEAS_VEL);
    double kk = out[0] / v0[0];
    for (int i = 0; i < 6; i++) {
      EXPECT_NEAR(out[i], kk * v0[i], 1e-15) << "direction lost at " << k;
      EXPECT_LE(std::fabs(out[i] - prev[i]), p.qdd_max[i] * p.dt * (1 + 1e-12));
    }
    prev = out;
    if (safety_stopped(&s) && k_stop < 0) k_stop = k;
    for (int i = 0; i < 6; i++) js.qd[i] = out[i];
  }
  ASSERT_GT(k_stop, 0);
  double T = 0;
  for (int i = 0; i < 6; i++) T = std::max(T, std::fabs(v0[i]) / p.qdd_max[i]);
  EXPECT_NEAR((k_stop + 1) * p.dt, T, p.dt + 1e-12);
  for (double v : out) EXPECT_EQ(v, 0.0);

  safety_reset(&s);
  EXPECT_FALSE(safety_stopped(&s));
  safety_filter(&s, &p, &js, v0.data(), out.data(), &f);
  EXPECT_GT(out[0], 0.0);  // commands pass again (acceleration-limited)
  EXPECT_TRUE(f & SAFETY_ACC_CLAMP);
}

TEST(ControlSafety, RampToZeroStopsAllJointsTogether) {
  ctl_params p = params();
  J6 v = deg({30, -5, 0, 60, -1, 10});
  int k = 0, stopped = 0;
  J6 prev = v;
  while (!stopped && k < 1000) {
    stopped = safety_ramp_to_zero(&p, v.data(), v.data());
    k++;
    double dmax = 0;
    for (int i = 0; i < 6; i++) {
      ASSERT_LE(std::fabs(v[i] - prev[i]), p.qdd_max[i] * p.dt * (1 + 1e-12));
      ASSERT_GE(v[i] * prev[i], 0.0);
      dmax = std::max(dmax, std::fabs(v[i] - prev[i]) / (p.qdd_max[i] * p.dt));
    }
    if (!stopped) {
      EXPECT_NEAR(dmax, 1.0, 1e-9) << "the slowest joint brakes at qdd_max";
    }
    prev = v;
  }
  EXPECT_TRUE(stopped);
  // S1 (30 deg/s at 100) and W1 (60 at 200) both need 0.3 s
  EXPECT_EQ(k, (int)std::ceil(0.3 / p.dt - 1e-9));
  for (double x : v) EXPECT_EQ(x, 0.0);
}

TEST(ControlSafety, FlagsToStringAndClassification) {
  EXPECT_EQ(flagsStr(0), "none");
  EXPECT_EQ(flagsStr(SAFETY_VEL_CLAMP | SAFETY_ACC_CLAMP), "SAFETY_VEL_CLAMP|SAFETY_ACC_CLAMP");
  EXPECT_EQ(flagsStr(SAFETY_TRACKING), "SAFETY_TRACKING");
  EXPECT_EQ(flagsStr(SAFETY_POS_LIMIT | (1u << 30)), "SAFETY_POS_LIMIT|0x40000000");
  char small[8];
  size_t need = safety_flags_str(SAFETY_MEAS_POS | SAFETY_MEAS_VEL, small, sizeof small);
  EXPECT_EQ(need, std::string("SAFETY_MEAS_POS|SAFETY_MEAS_VEL").size());
  EXPECT_EQ(std::string(small), "SAFETY_");  // cut, terminated
  EXPECT_EQ(safety_flags_str(SAFETY_NONFINITE, nullptr, 0), std::string("SAFETY_NONFINITE").size());

  const uint32_t faults[] = {SAFETY_NONFINITE, SAFETY_MEAS_NONFINITE, SAFETY_MEAS_POS,
                             SAFETY_MEAS_VEL, SAFETY_TRACKING};
  const uint32_t limits[] = {SAFETY_POS_LIMIT, SAFETY_VEL_CLAMP, SAFETY_ACC_CLAMP,
                             SAFETY_JERK_CLAMP, SAFETY_TCP_SPEED};
  for (uint32_t b : faults) EXPECT_TRUE(safety_is_fault(b)) << flagsStr(b);
  for (uint32_t b : limits) EXPECT_FALSE(safety_is_fault(b)) << flagsStr(b);
  EXPECT_EQ(safety_faults(SAFETY_TRACKING | SAFETY_ACC_CLAMP), (uint32_t)SAFETY_TRACKING);
}

extern "C" {
#include "control/lin.h"
#include "control/ptp.h"
}

TEST(ControlSafety, PlannedPtpAndLinMotionsPassTheFilterUntouched) {
  // The planners stay inside the limits the filter enforces, so on an ideal
  // drive the filter never has to reshape them (no flag at all): a flag
  // here would mean the safety layer distorts a planned path.
  ctl_params p = params();
  ctl_joint_state js = state(kWork);
  safety_state s;
  safety_init(&s, nullptr);
  ptp_state ps;
  ptp_init(&ps, &p);
  ptp_cmd pc;
  J6 qt = deg({-40, 30, 70, 90, -60, 120});
  ASSERT_EQ(ptp_check(&p, qt.data(), nullptr, nullptr, &pc, nullptr, 0), CTL_OK);
  ptp_start(&ps, &p, &js, &pc);
  uint32_t any = 0, f;
  J6 cmd, out;
  int done = 0, k = 0;
  for (; k < 2000 && !done; k++) {
    ASSERT_EQ(ptp_step(&ps, &p, &js, k * p.dt, cmd.data(), &done), CTL_OK);
    safety_filter(&s, &p, &js, cmd.data(), out.data(), &f);
    any |= f;
    for (int i = 0; i < 6; i++) {
      js.qd[i] = out[i];
      js.q[i] += out[i] * p.dt;
    }
  }
  EXPECT_TRUE(done);
  EXPECT_EQ(any, 0u) << "PTP: " << flagsStr(any);

  lin_state ls;
  lin_init(&ls);
  pa10_fk fk = fkOf(p.kin, {js.q[0], js.q[1], js.q[2], js.q[3], js.q[4], js.q[5]});
  kin_pose target = fk.base_T_tcp;
  target.p.v[0] += 0.08;
  target.p.v[2] -= 0.1;
  lin_cmd lc;
  char why[200] = "";
  ASSERT_EQ(lin_check(&p, &js, &target, &lc, why, sizeof why), CTL_OK) << why;
  lin_start(&ls, &p, &js, &lc);
  any = 0;
  done = 0;
  for (k = 0; k < 2000 && !done; k++) {
    ASSERT_EQ(lin_step(&ls, &p, &js, k * p.dt, cmd.data(), &done), CTL_OK);
    safety_filter(&s, &p, &js, cmd.data(), out.data(), &f);
    any |= f;
    for (int i = 0; i < 6; i++) {
      js.qd[i] = out[i];
      js.q[i] += out[i] * p.dt;
    }
  }
  EXPECT_TRUE(done);
  EXPECT_EQ(any, 0u) << "LIN: " << flagsStr(any);
}
