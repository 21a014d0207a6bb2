// JVEL and CVEL velocity controllers (firmware/control/jvel.c, cvel.c):
// checks, forwarding, the set-point timeout ramp, the joint-limit stop.
// The arm is an ideal integrator q += qd_cmd * dt.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "test_support.hpp"

extern "C" {
#include "control/cvel.h"
#include "control/jvel.h"
#include "control/safety.h"
}

using namespace modicas_test;
using Vec6 = Eigen::Matrix<double, 6, 1>;

namespace {

using J6 = std::array<double, 6>;

ctl_params params() {
  ctl_params p;
  ctl_params_default(&p);
  pa10_kin_set_tcp(&p.kin, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
  return p;
}

ctl_joint_state atRest(const J6 &q) {
  ctl_joint_state js{};
  for (int i = 0; i < 6; i++) js.q[i] = q[i];
  return js;
}

const J6 kWork = deg({0, 15, 100, 0, -25, 0});

double norm6(const J6 &v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}

// J(q) qd: the TCP twist that a joint velocity produces.
Vec6 twistOf(const ctl_params &p, const double *q, const J6 &qd) {
  pa10_fk fk;
  if (pa10_fk_compute(&p.kin, q, &fk) != KIN_OK) std::abort();
  kin_mat6 J;
  pa10_jacobian(&fk, PA10_POINT_TCP, &J);
  Vec6 v;
  for (int i = 0; i < 6; i++) v(i) = qd[i];
  return toEigen(J) * v;
}

}  // namespace

// ---- JVEL --------------------------------------------------------------------

TEST(ControlJvel, CheckRejectsNonFiniteAndTooFast) {
  ctl_params p = params();
  char why[160];
  J6 qd = deg({10, -10, 20, 50, -50, 59});
  EXPECT_EQ(jvel_check(&p, qd.data(), why, sizeof why), CTL_OK);
  qd[1] = -31 * kDeg;
  EXPECT_EQ(jvel_check(&p, qd.data(), why, sizeof why), CTL_E_VEL_LIMIT);
  EXPECT_NE(std::string(why).find("S2"), std::string::npos) << why;
  qd[1] = 0;
  qd[5] = NAN;
  EXPECT_EQ(jvel_check(&p, qd.data(), why, sizeof why), CTL_E_NOT_FINITE);
  EXPECT_NE(std::string(why).find("W3"), std::string::npos) << why;
}

TEST(ControlJvel, ForwardsTheSetPointAndRefreshesItsTimestamp) {
  ctl_params p = params();
  ctl_joint_state js = atRest(kWork);
  jvel_state s;
  J6 a = deg({5, -5, 10, 20, -20, 30}), b = deg({-1, 2, -3, 4, -5, 6}), out;
  jvel_start(&s, a.data());
  int done = 1;
  ASSERT_EQ(jvel_step(&s, &p, &js, 0.0, out.data(), &done), CTL_OK);
  EXPECT_EQ(done, 0);
  for (int i = 0; i < 6; i++) EXPECT_EQ(out[i], a[i]);
  // refreshed every 50 ms for 2 s: never stale
  for (int k = 1; k < 400; k++) {
    double t = k * p.dt;
    if (k % 10 == 0) jvel_set(&s, (k % 20 ? a : b).data(), t);
    ASSERT_EQ(jvel_step(&s, &p, &js, t, out.data(), &done), CTL_OK);
    ASSERT_FALSE(jvel_is_stale(&s)) << k;
  }
  for (int i = 0; i < 6; i++) EXPECT_EQ(out[i], a[i]);  // k = 390 set a (390 % 20 != 0)
}

TEST(ControlJvel, StaleSetPointRampsToZero) {
  ctl_params p = params();
  ctl_joint_state js = atRest(kWork);
  jvel_state s;
  J6 a = deg({20, -25, 15, 50, -40, 60}), out, prev = a;
  jvel_start(&s, a.data());
  int done;
  const int k_to = (int)std::floor(p.cmd_timeout / p.dt);
  double T_stop = 0;
  for (int i = 0; i < 6; i++) T_stop = std::max(T_stop, std::fabs(a[i]) / p.qdd_max[i]);
  int k_zero = -1;
  for (int k = 0; k < 400; k++) {
    ASSERT_EQ(jvel_step(&s, &p, &js, k * p.dt, out.data(), &done), CTL_OK);
    for (int i = 0; i < 6; i++) js.q[i] += out[i] * p.dt;
    if (k <= k_to) {
      for (int i = 0; i < 6; i++) ASSERT_EQ(out[i], a[i]) << "before the timeout " << k;
    } else {
      ASSERT_TRUE(jvel_is_stale(&s));
      EXPECT_LE(norm6(out), norm6(prev)) << "not monotonic at " << k;
      for (int i = 0; i < 6; i++) {
        EXPECT_LE(std::fabs(out[i] - prev[i]), p.qdd_max[i] * p.dt * (1 + 1e-9)) << k;
        EXPECT_GE(out[i] * a[i], 0.0) << "sign change at " << k;  // no reversal
      }
      if (k_zero < 0 && norm6(out) == 0.0) k_zero = k;
    }
    prev = out;
  }
  ASSERT_GT(k_zero, 0) << "never stopped";
  // stops in the time the slowest joint needs at qdd_max (within a cycle)
  EXPECT_NEAR((k_zero - k_to) * p.dt, T_stop, p.dt + 1e-9);
  // a fresh set point resumes
  jvel_set(&s, a.data(), 400 * p.dt);
  ASSERT_EQ(jvel_step(&s, &p, &js, 400 * p.dt, out.data(), &done), CTL_OK);
  EXPECT_FALSE(jvel_is_stale(&s));
}

TEST(ControlJvel, JointDrivenIntoItsLimitStopsBeforeIt) {
  ctl_params p = params();
  for (int dir : {+1, -1}) {
    for (int j : {0, 2, 4}) {  // S1, E1, W2
      J6 q0 = kWork;
      q0[j] = dir * (p.q_max[j] - 20 * kDeg);
      ctl_joint_state js = atRest(q0);
      J6 sp{};
      sp[j] = dir * p.qd_max[j];
      jvel_state s;
      jvel_start(&s, sp.data());
      J6 out, prev{};
      int done;
      const double stop = dir > 0 ? p.q_max[j] - p.q_margin : p.q_min[j] + p.q_margin;
      double extreme = q0[j];
      for (int k = 0; k < 1000; k++) {
        double t = k * p.dt;
        jvel_set(&s, sp.data(), t);  // the host keeps pushing
        ASSERT_EQ(jvel_step(&s, &p, &js, t, out.data(), &done), CTL_OK);
        // braking never needs more than qdd_max (the start from rest aside)
        if (k > 0) {
          EXPECT_LE(std::fabs(out[j] - prev[j]), p.qdd_max[j] * p.dt * (1 + 1e-9)) << j << " " << k;
        }
        prev = out;
        for (int i = 0; i < 6; i++) js.q[i] += out[i] * p.dt;
        extreme = dir > 0 ? std::max(extreme, js.q[j]) : std::min(extreme, js.q[j]);
      }
      EXPECT_LE(dir * (extreme - stop), 1e-12) << "joint " << j << " passed its braking point";
      EXPECT_LT(dir * extreme, p.q_max[j]);
      EXPECT_NEAR(js.q[j], stop, 1e-9) << "stopped early";
      EXPECT_EQ(out[j], 0.0);
      // away from the limit is free
      sp[j] = -dir * 10 * kDeg;
      jvel_set(&s, sp.data(), 1000 * p.dt);
      ASSERT_EQ(jvel_step(&s, &p, &js, 1000 * p.dt, out.data(), &done), CTL_OK);
      EXPECT_EQ(out[j], sp[j]);
    }
  }
}

TEST(ControlJvel, NonFiniteMeasurementGivesZeroAndAnError) {
  ctl_params p = params();
  ctl_joint_state js = atRest(kWork);
  js.q[3] = NAN;
  jvel_state s;
  J6 a = deg({1, 1, 1, 1, 1, 1}), out;
  jvel_start(&s, a.data());
  int done;
  EXPECT_EQ(jvel_step(&s, &p, &js, 0.0, out.data(), &done), CTL_E_NOT_FINITE);
  for (double v : out) EXPECT_EQ(v, 0.0);
}

// ---- CVEL --------------------------------------------------------------------

TEST(ControlCvel, CheckRejectsNonFiniteTooFastAndUnknownFrames) {
  ctl_params p = params();
  char why[160];
  cvel_cmd c{{0.1, 0.1, 0.1, 0.2, 0.2, 0.2}, CVEL_FRAME_BASE};
  EXPECT_EQ(cvel_check(&p, &c, why, sizeof why), CTL_OK);
  c.twist[0] = 0.25;  // |v| = 0.287 > 0.25
  EXPECT_EQ(cvel_check(&p, &c, why, sizeof why), CTL_E_VEL_LIMIT);
  EXPECT_NE(std::string(why).find("TCP speed"), std::string::npos) << why;
  c.twist[0] = 0.1;
  c.twist[5] = 0.4;  // |w| = 0.49 ok; 0.45 -> 0.53 not
  EXPECT_EQ(cvel_check(&p, &c, why, sizeof why), CTL_OK);
  c.twist[5] = 0.45;
  EXPECT_EQ(cvel_check(&p, &c, why, sizeof why), CTL_E_VEL_LIMIT);
  c.twist[5] = NAN;
  EXPECT_EQ(cvel_check(&p, &c, why, sizeof why), CTL_E_NOT_FINITE);
  c.twist[5] = 0;
  c.frame = (cvel_frame)7;
  EXPECT_EQ(cvel_check(&p, &c, why, sizeof why), CTL_E_INVAL);
}

TEST(ControlCvel, BaseAndTcpFrameTwistsAreRealised) {
  for (ctl_ik_method m : {CTL_IK_DLS, CTL_IK_ADJOINT}) {
    ctl_params p = params();
    p.ik_cvel = m;
    ctl_joint_state js = atRest(kWork);
    cvel_cmd c{{0.05, -0.08, 0.03, 0.1, -0.2, 0.15}, CVEL_FRAME_BASE};
    cvel_state s;
    cvel_start(&s, &c);
    J6 out;
    int done = 1;
    ASSERT_EQ(cvel_step(&s, &p, &js, 0.0, out.data(), &done), CTL_OK);
    EXPECT_EQ(done, 0);
    Vec6 want;
    for (int i = 0; i < 6; i++) want(i) = c.twist[i];
    EXPECT_LT((twistOf(p, js.q, out) - want).norm(), 1e-9) << m;

    c.frame = CVEL_FRAME_TCP;
    cvel_set(&s, &c, 0.01);
    ASSERT_EQ(cvel_step(&s, &p, &js, 0.01, out.data(), &done), CTL_OK);
    pa10_fk fk = fkOf(p.kin, kWork);
    Eigen::Matrix3d R = toEigen(fk.base_T_tcp.R);
    Vec6 wantb;
    wantb << R * want.head<3>(), R * want.tail<3>();
    EXPECT_LT((twistOf(p, js.q, out) - wantb).norm(), 1e-9) << m;
  }
}

TEST(ControlCvel, StaleTwistRampsToZero) {
  ctl_params p = params();
  ctl_joint_state js = atRest(kWork);
  cvel_cmd c{{0.1, 0.05, -0.08, 0.0, 0.2, -0.1}, CVEL_FRAME_TCP};
  cvel_state s;
  cvel_start(&s, &c);
  J6 out, prev{};
  int done;
  const int k_to = (int)std::floor(p.cmd_timeout / p.dt);
  double prev_tw = 1e9;
  int k_zero = -1;
  for (int k = 0; k < 300; k++) {
    ASSERT_EQ(cvel_step(&s, &p, &js, k * p.dt, out.data(), &done), CTL_OK);
    Vec6 tw = twistOf(p, js.q, out);
    if (k > k_to) {
      ASSERT_TRUE(cvel_is_stale(&s));
      EXPECT_LE(tw.head<3>().norm(), prev_tw * (1 + 1e-12)) << k;
      EXPECT_GE(tw.head<3>().norm(), prev_tw - p.a_max_tcp * p.dt - 1e-9) << k;
      for (int i = 0; i < 6; i++)
        EXPECT_LE(std::fabs(out[i] - prev[i]), p.qdd_max[i] * p.dt) << i << " " << k;
      if (k_zero < 0 && norm6(out) == 0.0) k_zero = k;
    }
    prev_tw = tw.head<3>().norm();
    prev = out;
    for (int i = 0; i < 6; i++) js.q[i] += out[i] * p.dt;
  }
  ASSERT_GT(k_zero, 0) << "never stopped";
  // |v| = 0.14 m/s at 0.5 m/s^2: 0.28 s; |w| = 0.22 rad/s at 1 rad/s^2: 0.22 s
  double T = std::max(std::sqrt(0.1 * 0.1 + 0.05 * 0.05 + 0.08 * 0.08) / p.a_max_tcp,
                      std::sqrt(0.2 * 0.2 + 0.1 * 0.1) / p.alpha_max_tcp);
  EXPECT_NEAR((k_zero - k_to) * p.dt, T, p.dt + 1e-9);
}

TEST(ControlCvel, RotationAboutTheBaseAxisStopsS1BeforeItsLimit) {
  // A base-frame twist that turns the TCP about the base Z axis (v = w x p)
  // is pure S1 motion; S1 must stop at q_max - margin.
  ctl_params p = params();
  J6 q0 = deg({165, 15, 100, 0, -25, 0});
  ctl_joint_state js = atRest(q0);
  double w = 0.3;  // rad/s
  cvel_state s;
  cvel_cmd c{};
  double extreme = q0[0];
  for (int k = 0; k < 600; k++) {
    pa10_fk fk = fkOf(p.kin, {js.q[0], js.q[1], js.q[2], js.q[3], js.q[4], js.q[5]});
    const double *pt = fk.base_T_tcp.p.v;
    c = cvel_cmd{{-w * pt[1], w * pt[0], 0, 0, 0, w}, CVEL_FRAME_BASE};
    if (k == 0)
      cvel_start(&s, &c);
    else
      cvel_set(&s, &c, k * p.dt);
    J6 out;
    int done;
    ASSERT_EQ(cvel_step(&s, &p, &js, k * p.dt, out.data(), &done), CTL_OK);
    for (int i = 0; i < 6; i++) js.q[i] += out[i] * p.dt;
    extreme = std::max(extreme, js.q[0]);
  }
  EXPECT_LE(extreme, p.q_max[0] - p.q_margin + 1e-12);
  EXPECT_NEAR(js.q[0], p.q_max[0] - p.q_margin, 1e-6);
}
