// LIN Cartesian position controller (firmware/control/lin.c): straight-line
// path, slerp orientation against Eigen, minimal-time cubic, rpy instance,
// and the path check. The arm is an ideal integrator q += qd_cmd * dt.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "test_support.hpp"

extern "C" {
#include "control/lin.h"
}

using namespace modicas_test;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

using J6 = std::array<double, 6>;

ctl_params params(ctl_ik_method m = CTL_IK_DLS) {
  ctl_params p;
  ctl_params_default(&p);
  pa10_kin_set_tcp(&p.kin, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
  p.ik_lin = m;
  return p;
}

ctl_joint_state atRest(const J6 &q) {
  ctl_joint_state js{};
  for (int i = 0; i < 6; i++) js.q[i] = q[i];
  return js;
}

kin_pose tcpPose(const ctl_params &p, const double *q) {
  pa10_fk fk;
  if (pa10_fk_compute(&p.kin, q, &fk) != KIN_OK) std::abort();
  return fk.base_T_tcp;
}

kin_pose makePose(const Vector3d &pos, const Matrix3d &R) {
  kin_pose T;
  T.R = fromEigen(R);
  for (int i = 0; i < 3; i++) T.p.v[i] = pos(i);
  return T;
}

double cubic(double T, double t) {
  double u = std::clamp(t / T, 0.0, 1.0);
  return 3 * u * u - 2 * u * u * u;
}

// Angle of the rotation between two orientations [rad].
double angleBetween(const Matrix3d &A, const Matrix3d &B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

// The thesis's working pose, with a 100 mm tool.
const J6 kWork = deg({0, 15, 100, 0, -25, 0});

struct LineCase {
  Vector3d dp;
  Vector3d axis;
  double angle_deg;
};

// Runs LIN from q0 to (p0 + dp, Rot(axis, angle) R0); checks the line, the
// slerp, done, and returns the largest distance from the line [m].
void runLine(const ctl_params &p, const J6 &q0, const LineCase &c, double *max_dev) {
  kin_pose P0 = tcpPose(p, q0.data());
  Vector3d p0 = toEigen(P0.p), p1 = p0 + c.dp;
  Matrix3d R0 = toEigen(P0.R);
  Matrix3d R1 = Eigen::AngleAxisd(c.angle_deg * kDeg, c.axis.normalized()).toRotationMatrix() * R0;
  kin_pose target = makePose(p1, R1);

  ctl_joint_state js = atRest(q0);
  lin_cmd cmd;
  char why[200] = "";
  ASSERT_EQ(lin_check(&p, &js, &target, &cmd, why, sizeof why), CTL_OK) << why;

  lin_state s;
  lin_init(&s);
  lin_start(&s, &p, &js, &cmd);
  const double T = s.T;
  EXPECT_NEAR(T, cmd.T, 1e-12);
  EXPECT_NEAR(T, lin_duration(&p, c.dp.norm(), std::fabs(c.angle_deg) * kDeg), 1e-9);

  Quaterniond Q0(R0), Q1(R1);
  Vector3d u = c.dp.normalized();
  *max_dev = 0;
  double max_ori = 0, max_prog = 0;
  int first_done = -1;
  const int n = (int)std::ceil(T / p.dt) + 200;
  for (int k = 0; k < n; k++) {
    const double t = k * p.dt;
    J6 qd;
    int done = 0;
    ASSERT_EQ(lin_step(&s, &p, &js, t, qd.data(), &done), CTL_OK);
    if (done && first_done < 0) first_done = k;
    for (int i = 0; i < 6; i++) js.q[i] += qd[i] * p.dt;
    // measured pose at t + dt
    kin_pose P = tcpPose(p, js.q);
    Vector3d pe = toEigen(P.p) - p0;
    *max_dev = std::max(*max_dev, (pe - pe.dot(u) * u).norm());
    const double sv = cubic(T, t + p.dt);
    max_prog = std::max(max_prog, std::fabs(pe.dot(u) - sv * c.dp.norm()));
    Matrix3d Rs = Q0.slerp(sv, Q1).toRotationMatrix();
    max_ori = std::max(max_ori, angleBetween(Rs, toEigen(P.R)));
  }
  EXPECT_LT(max_prog, 1e-4) << "progress along the line differs from s(t) L";
  EXPECT_LT(max_ori, 3e-4) << "orientation is off the slerp path";
  ASSERT_GE(first_done, 0) << "never done";
  EXPECT_GE(first_done * p.dt, T - 1e-12);
  EXPECT_LT(first_done * p.dt, T + 0.2);
  kin_pose P = tcpPose(p, js.q);
  EXPECT_LT((toEigen(P.p) - p1).norm(), p.lin_tol_pos);
  EXPECT_LT(angleBetween(R1, toEigen(P.R)), p.lin_tol_ori);
}

}  // namespace

TEST(ControlLin, TcpFollowsTheStraightLineAndTheSlerpWithDls) {
  ctl_params p = params(CTL_IK_DLS);
  double dev;
  runLine(p, kWork, {{0.06, -0.05, 0.08}, {1, 1, 0}, 25.0}, &dev);
  EXPECT_LT(dev, 0.5e-3);
  EXPECT_LT(dev, 5e-5) << "ideal integrator: the line should be followed far better";
}

TEST(ControlLin, TcpFollowsTheStraightLineAndTheSlerpWithTheAdjoint) {
  ctl_params p = params(CTL_IK_ADJOINT);
  double dev;
  runLine(p, kWork, {{-0.04, 0.1, -0.05}, {0, 0.3, 1}, -30.0}, &dev);
  EXPECT_LT(dev, 0.5e-3);
  EXPECT_LT(dev, 5e-5);
}

TEST(ControlLin, ReferenceOrientationIsEigensSlerp) {
  ctl_params p = params();
  ctl_joint_state js = atRest(kWork);
  kin_pose P0 = tcpPose(p, js.q);
  Matrix3d R0 = toEigen(P0.R);
  // 170 deg: the long rotation, where the shorter-arc choice matters
  Matrix3d R1 = Eigen::AngleAxisd(170 * kDeg, Vector3d(0.2, -1, 0.4).normalized()) * R0;
  kin_pose target = makePose(toEigen(P0.p) + Vector3d(0.02, 0, 0), R1);
  lin_cmd cmd{};
  cmd.target = target;
  lin_state s;
  lin_init(&s);
  lin_start(&s, &p, &js, &cmd);
  EXPECT_NEAR(s.theta, 170 * kDeg, 1e-9);
  Quaterniond Q0(R0), Q1(R1);
  for (int k = 0; k <= 100; k++) {
    double tau = s.T * k / 100.0;
    kin_pose ref;
    kin_vec6 tw;
    lin_reference(&s, tau, &ref, &tw);
    Matrix3d Rs = Q0.slerp(cubic(s.T, tau), Q1).toRotationMatrix();
    EXPECT_LT(angleBetween(Rs, toEigen(ref.R)), 1e-9) << k;
    // the reference angular velocity is the derivative of the slerp
    double h = 1e-6;
    kin_pose r2;
    kin_vec6 tw2;
    lin_reference(&s, std::min(tau + h, s.T), &r2, &tw2);
    lin_reference(&s, std::max(tau - h, 0.0), &ref, &tw2);
    Eigen::AngleAxisd d(toEigen(r2.R) * toEigen(ref.R).transpose());
    Vector3d w_num = d.axis() * d.angle() / (std::min(tau + h, s.T) - std::max(tau - h, 0.0));
    Vector3d w_ref(tw.v[3], tw.v[4], tw.v[5]);
    EXPECT_LT((w_num - w_ref).norm(), 1e-6) << k;
  }
}

TEST(ControlLin, DurationIsTheMinimalCubicAndRespectsEveryPeak) {
  ctl_params p = params();
  // translation-bound (speed), translation-bound (acceleration), rotation-bound
  struct C {
    double L, th;
  } cases[] = {{0.5, 0.0}, {0.02, 0.0}, {0.01, 1.0}, {0.0, 0.02}};
  for (const auto &c : cases) {
    double T = lin_duration(&p, c.L, c.th);
    double vpk = 1.5 * c.L / T, apk = 6 * c.L / (T * T);
    double wpk = 1.5 * c.th / T, alpk = 6 * c.th / (T * T);
    EXPECT_LE(vpk, p.lin_v_max * (1 + 1e-12));
    EXPECT_LE(apk, p.lin_a_max * (1 + 1e-12));
    EXPECT_LE(wpk, p.lin_w_max * (1 + 1e-12));
    EXPECT_LE(alpk, p.lin_alpha_max * (1 + 1e-12));
    // minimal: one of the four is at its limit
    double r = std::max({vpk / p.lin_v_max, apk / p.lin_a_max, wpk / p.lin_w_max,
                         alpk / p.lin_alpha_max});
    EXPECT_NEAR(r, 1.0, 1e-12) << c.L << " " << c.th;
  }
  EXPECT_EQ(lin_duration(&p, 0.0, 0.0), 0.0);
}

TEST(ControlLin, RpyInstanceEqualsMatrixInstance) {
  ctl_params p = params();
  ctl_joint_state js = atRest(kWork);
  const double roll = -80 * kDeg, pitch = 10 * kDeg, yaw = -5 * kDeg;
  // R = Rz(yaw) Ry(pitch) Rx(roll), built with Eigen
  Matrix3d R = (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Vector3d::UnitX()))
                   .toRotationMatrix();
  kin_pose P0 = tcpPose(p, js.q);
  Vector3d pos = toEigen(P0.p) + Vector3d(0.03, 0.02, -0.04);
  ASSERT_LT(angleBetween(R, toEigen(P0.R)), 40 * kDeg);  // a plausible target
  lin_cmd a, b;
  char why[200] = "";
  kin_pose target = makePose(pos, R);
  ASSERT_EQ(lin_check(&p, &js, &target, &a, why, sizeof why), CTL_OK) << why;
  double pv[3] = {pos(0), pos(1), pos(2)};
  ASSERT_EQ(lin_check_rpy(&p, &js, pv, roll, pitch, yaw, &b, why, sizeof why), CTL_OK) << why;
  EXPECT_NEAR(a.T, b.T, 1e-12);
  EXPECT_LT((toEigen(a.target.R) - toEigen(b.target.R)).norm(), 1e-14);
  lin_state sa, sb;
  lin_init(&sa);
  lin_init(&sb);
  lin_start(&sa, &p, &js, &a);
  lin_start(&sb, &p, &js, &b);
  for (int k = 0; k < 50; k++) {
    J6 qa, qb;
    int da, db;
    ASSERT_EQ(lin_step(&sa, &p, &js, k * p.dt, qa.data(), &da), CTL_OK);
    ASSERT_EQ(lin_step(&sb, &p, &js, k * p.dt, qb.data(), &db), CTL_OK);
    for (int i = 0; i < 6; i++) EXPECT_NEAR(qa[i], qb[i], 1e-12);
    for (int i = 0; i < 6; i++) js.q[i] += qa[i] * p.dt;
  }
}

TEST(ControlLin, CheckRejectsTargetsOutsideTheWorkspace) {
  ctl_params p = params();
  ctl_joint_state js = atRest(kWork);
  kin_pose P0 = tcpPose(p, js.q);
  lin_cmd cmd, before;
  std::memset(&cmd, 0x33, sizeof cmd);
  before = cmd;
  char why[200];

  kin_pose far = P0;
  far.p.v[1] += 1.0;  // 1 m further out: beyond l2 + l3
  EXPECT_EQ(lin_check(&p, &js, &far, &cmd, why, sizeof why), CTL_E_WORKSPACE);
  EXPECT_NE(std::string(why).find("wrist centre"), std::string::npos) << why;

  kin_pose low = P0;
  low.p.v[2] = -0.05;
  EXPECT_EQ(lin_check(&p, &js, &low, &cmd, why, sizeof why), CTL_E_WORKSPACE);
  EXPECT_NE(std::string(why).find("floor"), std::string::npos) << why;

  kin_pose skew = P0;
  skew.R.m[0][1] += 1e-4;
  EXPECT_EQ(lin_check(&p, &js, &skew, &cmd, why, sizeof why), CTL_E_NOT_ROTATION);
  kin_pose mirror = P0;
  for (int i = 0; i < 3; i++) mirror.R.m[i][0] = -mirror.R.m[i][0];  // det -1
  EXPECT_EQ(lin_check(&p, &js, &mirror, &cmd, why, sizeof why), CTL_E_NOT_ROTATION);
  kin_pose nan = P0;
  nan.p.v[0] = NAN;
  EXPECT_EQ(lin_check(&p, &js, &nan, &cmd, why, sizeof why), CTL_E_NOT_FINITE);
  double pv[3] = {P0.p.v[0], P0.p.v[1], P0.p.v[2]};
  EXPECT_EQ(lin_check_rpy(&p, &js, pv, INFINITY, 0, 0, &cmd, why, sizeof why), CTL_E_NOT_FINITE);
  EXPECT_EQ(std::memcmp(&cmd, &before, sizeof cmd), 0) << "a rejection must change nothing";

  // a small rotation-free step: accepted (the check is not merely strict)
  kin_pose near = P0;
  near.p.v[2] += 0.05;
  EXPECT_EQ(lin_check(&p, &js, &near, &cmd, why, sizeof why), CTL_OK) << why;
}

TEST(ControlLin, CheckRejectsAPathThatCrossesAJointLimit) {
  // S1 at 170 deg (soft limit 177 - 2 = 175 deg); the target is the same arm
  // pose turned to S1 = 180 deg: a reachable pose, but the line to it needs
  // S1 to pass its limit.
  ctl_params p = params();
  J6 q0 = deg({170, 15, 100, 0, -25, 0}), qt = deg({180, 15, 100, 0, -25, 0});
  ctl_joint_state js = atRest(q0);
  kin_pose target = tcpPose(p, qt.data());
  lin_cmd cmd, before;
  std::memset(&cmd, 0x11, sizeof cmd);
  before = cmd;
  char why[200] = "";
  EXPECT_EQ(lin_check(&p, &js, &target, &cmd, why, sizeof why), CTL_E_PATH_LIMIT) << why;
  std::string w(why);
  EXPECT_NE(w.find("S1"), std::string::npos) << w;
  EXPECT_NE(w.find("s = "), std::string::npos) << w;
  EXPECT_EQ(std::memcmp(&cmd, &before, sizeof cmd), 0);

  // the same line 10 deg further from the limit is accepted
  J6 q0b = deg({160, 15, 100, 0, -25, 0}), qtb = deg({170, 15, 100, 0, -25, 0});
  js = atRest(q0b);
  target = tcpPose(p, qtb.data());
  EXPECT_EQ(lin_check(&p, &js, &target, &cmd, why, sizeof why), CTL_OK) << why;
}

TEST(ControlLin, CheckRejectsAPathNeedingTooMuchJointSpeed) {
  // E1 as good as frozen: even at the time law's lowest rate (LIN_RATE_MIN)
  // the line needs more of it than it has.
  ctl_params p = params();
  p.qd_max[2] = 0.05 * kDeg;
  ctl_joint_state js = atRest(kWork);
  kin_pose target = tcpPose(p, js.q);
  target.p.v[1] += 0.15;  // reach out: E1 must open
  lin_cmd cmd;
  char why[200] = "";
  EXPECT_EQ(lin_check(&p, &js, &target, &cmd, why, sizeof why), CTL_E_VEL_LIMIT) << why;
  EXPECT_NE(std::string(why).find("E1"), std::string::npos) << why;
}

TEST(ControlLin, ASlowJointSlowsTheLineInsteadOfRefusingIt) {
  // E1 at 2 deg/s: the nominal cubic (0.1 m/s) needs several times that;
  // the check's time law lowers the rate, the line is accepted, takes
  // longer, and the cycle (on the ideal arm) keeps E1 within 2 deg/s and
  // the TCP on the line.
  ctl_params p = params();
  p.qd_max[2] = 2.0 * kDeg;
  ctl_joint_state js = atRest(kWork);
  kin_pose P0 = tcpPose(p, js.q), target = P0;
  target.p.v[1] += 0.15;
  lin_cmd cmd;
  char why[200] = "";
  ASSERT_EQ(lin_check(&p, &js, &target, &cmd, why, sizeof why), CTL_OK) << why;
  const double T0 = lin_duration(&p, 0.15, 0.0);
  std::printf("E1 at 2 deg/s: nominal %.3f s, planned %.3f s, lowest rate %.3f\n", T0, cmd.T,
              *std::min_element(cmd.rate, cmd.rate + LIN_KNOTS));
  EXPECT_GT(cmd.T, 2.0 * T0);
  lin_state s;
  lin_init(&s);
  lin_start(&s, &p, &js, &cmd);
  EXPECT_NEAR(s.T_plan, cmd.T, 1e-12);
  double max_e1 = 0, max_dev = 0;
  int first_done = -1;
  const Vector3d p0 = toEigen(P0.p), u = Vector3d(0, 1, 0);
  const int n = (int)std::ceil(cmd.T / p.dt) + 200;
  for (int k = 0; k < n && first_done < 0; k++) {
    J6 qd;
    int done = 0;
    ASSERT_EQ(lin_step(&s, &p, &js, k * p.dt, qd.data(), &done), CTL_OK);
    if (done) first_done = k;
    max_e1 = std::max(max_e1, std::fabs(qd[2]));
    for (int i = 0; i < 6; i++) js.q[i] += qd[i] * p.dt;
    Vector3d pe = toEigen(tcpPose(p, js.q).p) - p0;
    max_dev = std::max(max_dev, (pe - pe.dot(u) * u).norm());
  }
  ASSERT_GE(first_done, 0) << "never done";
  EXPECT_NEAR(first_done * p.dt, cmd.T, 0.2);
  EXPECT_LE(max_e1, p.qd_max[2] * (1 + 1e-9));
  EXPECT_LT(max_dev, 0.05e-3);
}

TEST(ControlLin, DoneHoldsTheTargetAndIdleCommandsNothing) {
  ctl_params p = params();
  ctl_joint_state js = atRest(kWork);
  lin_state s;
  lin_init(&s);
  J6 qd;
  int done = 1;
  ASSERT_EQ(lin_step(&s, &p, &js, 0.0, qd.data(), &done), CTL_OK);
  EXPECT_EQ(done, 0);
  for (double v : qd) EXPECT_EQ(v, 0.0);
  // a zero-length LIN is done at once, and holds against a disturbance
  lin_cmd cmd{};
  cmd.target = tcpPose(p, js.q);
  lin_start(&s, &p, &js, &cmd);
  ASSERT_EQ(lin_step(&s, &p, &js, 0.0, qd.data(), &done), CTL_OK);
  EXPECT_EQ(done, 1);
  js.q[1] += 0.01;  // pushed away
  for (int k = 1; k < 400; k++) {
    ASSERT_EQ(lin_step(&s, &p, &js, k * p.dt, qd.data(), &done), CTL_OK);
    if (k == 1) {
      EXPECT_EQ(done, 0);
    }
    for (int i = 0; i < 6; i++) js.q[i] += qd[i] * p.dt;
  }
  EXPECT_EQ(done, 1);
  kin_pose P = tcpPose(p, js.q);
  EXPECT_LT((toEigen(P.p) - toEigen(cmd.target.p)).norm(), p.lin_tol_pos);
  // non-finite measurement: error and zero command
  js.q[0] = NAN;
  EXPECT_EQ(lin_step(&s, &p, &js, 3.0, qd.data(), &done), CTL_E_NOT_FINITE);
  for (double v : qd) EXPECT_EQ(v, 0.0);
}
