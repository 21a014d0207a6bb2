// test_lin_singular.cpp - LIN through the wrist singularity (issue 13 §2):
// the time law of firmware/control/lin.h slows the line only where the
// adjoint's self-motion (6.65) needs it. On the MuJoCo plant (modicasd's
// path in-process: CPM check, the cycle, the plant at 1 kHz), lines from
// W2 = +4 to -4 deg at several W1 angles and TCP speeds (W2 crosses 0, or
// the line passes within 0.4 deg of it and W1 turns by 180 deg): accepted,
// followed within 0.5 mm and 0.2 deg of the line and the slerp, no safety
// limit flag, and their time compared with a line of the same length and
// direction away from the singularity and with the nominal time plus the
// self-motion's own (W1's turn at LIN_PLAN_VEL qd_max). The judge is
// MuJoCo's own kinematics (the model's flange site and the tool offset
// applied to the measured joint angles), not the firmware's FK.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>
#include <string>

#include "runtime_harness.hpp"
#include "test_support.hpp"

extern "C" {
#include "control/lin.h"
#include "control/safety.h"
#include "control/tcl_rob.h"
}

#ifndef MODICAS_SOURCE_DIR
#error "MODICAS_SOURCE_DIR must be defined (the Makefile does it for tests/)"
#endif

using namespace modicas_test;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

using J6 = std::array<double, 6>;
constexpr double kTool = 0.1;  // [m] along the flange's z

// MuJoCo's kinematics of the model the plant runs: the TCP of q.
struct MjFk {
  mjModel *m = nullptr;
  mjData *d = nullptr;
  int flange = -1;
  MjFk() {
    char err[512] = "";
    m = mj_loadXML(MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml", nullptr, err, sizeof err);
    if (m) {
      d = mj_makeData(m);
      flange = mj_name2id(m, mjOBJ_SITE, "flange");
    }
  }
  ~MjFk() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  void tcp(const double q[6], Vector3d *p, Matrix3d *R) {
    for (int i = 0; i < 6; i++) d->qpos[m->jnt_qposadr[i]] = q[i];
    mj_kinematics(m, d);
    Matrix3d Rf;
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) Rf(i, j) = d->site_xmat[9 * flange + 3 * i + j];
    Vector3d pf(d->site_xpos[3 * flange], d->site_xpos[3 * flange + 1], d->site_xpos[3 * flange + 2]);
    *R = Rf;
    *p = pf + Rf * Vector3d(0, 0, kTool);
  }
};

struct LinOnPlant {
  std::string why;       // the check's refusal, if any
  bool accepted = false, done = false;
  double T_plan = 0;     // the check's planned duration [s] (ideal arm, same rate)
  double t_lin = 0;      // from LIN's first cycle to TSK-DONE [s]
  double max_dev = 0;    // off the line [m] (MuJoCo's kinematics)
  double max_ori = 0;    // off the start = target orientation [rad]
  uint32_t safety = 0;   // OR of the safety flags during LIN
  uint32_t faults = 0;
  double min_abs_w2 = 1e9, q4_range = 0;
  bool w2_crossed = false;
  double v_peak = 0;     // largest TCP speed [m/s]
  std::vector<std::array<double, 4>> trace;  // t [s], TCP speed [m/s], W1, W2 [rad] during LIN
};

// LIN from q0 (at rest) by d [m] and the rotation Rd (base frame: R1 =
// Rd R0), at the TCP speed limit v [m/s], with the adjoint, on the plant
// at 1 kHz.
LinOnPlant linOnPlant(const J6 &q0, const Vector3d &d, const Matrix3d &Rd, double v, double max_time = 60.0) {
  LinOnPlant out;
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_kin_set_tcp(&kp, 0, 0, kTool, 0, 0, 0);
  pa10_fk f0 = fkOf(kp, q0);
  const Vector3d p0 = toEigen(f0.base_T_tcp.p), p1 = p0 + d;
  const Matrix3d R0 = toEigen(f0.base_T_tcp.R), R1 = Rd * R0;
  const Eigen::Quaterniond Q0(R0), Q1(R1);
  const Vector3d ypr = R1.eulerAngles(2, 1, 0);  // R = Rz(yaw) Ry(pitch) Rx(roll)
  char text[400];
  std::snprintf(text, sizeof text,
                "@0 INIT\n@1 START\n@2 UNLOCK\nt=0.5 SET ik adjoint\n"
                "t=1.0 LIN %.6f %.6f %.6f %.9f %.9f %.9f wait\ndone+0.2 EXIT\n",
                p1.x() * 1e3, p1.y() * 1e3, p1.z() * 1e3, ypr[2] / kDeg, ypr[1] / kDeg, ypr[0] / kDeg);
  RunResult r = runScenario(
      "mujoco", text,
      [&](modicas_config &c) {
        c.rate_hz = 1000.0;
        c.tcp_v_max = v;
        c.lin_v_max = v;
        if (c.coop_v_max > v) c.coop_v_max = v;
        for (int i = 0; i < 6; i++) {
          c.q0[i] = q0[i];
          c.tcp[i] = 0.0;
        }
        c.tcp[2] = kTool;
      },
      max_time);
  EXPECT_EQ(r.error, "");
  out.faults = r.faults;
  for (const auto &a : r.acks) {
    if (a.cmd == CMD_LIN && a.kind == ACK_CMD_FAIL) out.why = a.reason;
    if (a.cmd == CMD_LIN && a.kind == ACK_CMD_DONE) out.accepted = true;
  }
  MjFk mj;
  EXPECT_NE(mj.m, nullptr);
  if (!mj.m) return out;
  const Vector3d u = d.normalized();
  double t_first = -1, t_done = -1, q4min = 1e9, q4max = -1e9;
  Vector3d p_prev = Vector3d::Zero();
  double t_prev = -1;
  double w2_first = 0;
  for (const auto &s : r.tel) {
    if (s.substate != ROB_LIN) {
      if (t_first >= 0 && t_done < 0) t_done = s.t;  // LIN left for hold: done
      continue;
    }
    if (t_first < 0) {
      t_first = s.t;
      w2_first = s.q[4];
    }
    Vector3d p;
    Matrix3d R;
    mj.tcp(s.q, &p, &R);
    Vector3d e = p - p0;
    out.max_dev = std::max(out.max_dev, (e - e.dot(u) * u).norm());
    // off the slerp at the TCP's own progress along the line
    const double sp = std::clamp(e.dot(u) / d.norm(), 0.0, 1.0);
    const Matrix3d Rs = Q0.slerp(sp, Q1).toRotationMatrix();
    out.max_ori = std::max(out.max_ori, Eigen::AngleAxisd(Rs.transpose() * R).angle());
    out.safety |= s.safety;
    out.min_abs_w2 = std::min(out.min_abs_w2, std::fabs(s.q[4]));
    if (s.q[4] * w2_first < 0) out.w2_crossed = true;
    q4min = std::min(q4min, s.q[3]);
    q4max = std::max(q4max, s.q[3]);
    if (t_prev >= 0 && s.t > t_prev) {
      const double sp = (p - p_prev).norm() / (s.t - t_prev);
      out.v_peak = std::max(out.v_peak, sp);
      out.trace.push_back({s.t - t_first, sp, s.q[3], s.q[4]});
    }
    p_prev = p;
    t_prev = s.t;
  }
  out.q4_range = q4max - q4min;
  for (const auto &a : r.acks)
    if (a.cmd == CMD_LIN && a.kind == ACK_TSK_DONE) out.done = true;
  if (t_first >= 0 && t_done >= 0) out.t_lin = t_done - t_first;

  // the check's own plan for the same line from the same rest pose
  ctl_params p;
  ctl_params_default(&p);
  p.kin = kp;
  p.dt = 1e-3;
  p.ik_lin = CTL_IK_ADJOINT;
  p.lin_v_max = v;
  ctl_joint_state js{};
  for (int i = 0; i < 6; i++) js.q[i] = q0[i];
  kin_pose target = f0.base_T_tcp;
  for (int i = 0; i < 3; i++) target.p.v[i] = p1(i);
  target.R = fromEigen(R1);
  lin_cmd cmd;
  char why[200] = "";
  if (lin_check(&p, &js, &target, &cmd, why, sizeof why) == CTL_OK) out.T_plan = cmd.T;
  return out;
}

std::string flags(uint32_t f) {
  char b[256];
  safety_flags_str(f, b, sizeof b);
  return b;
}

void print(const char *what, const LinOnPlant &r) {
  std::printf("%s: %s%s, planned %.3f s, took %.3f s, off the line %.4f mm, %.4f deg, W1 range %.2f deg, "
              "min |W2| %.4f deg, W2 crossed %d, peak %.1f mm/s, safety %s\n",
              what, r.accepted ? "accepted" : "refused", r.why.empty() ? "" : (": " + r.why).c_str(), r.T_plan,
              r.t_lin, r.max_dev * 1e3, r.max_ori / kDeg, r.q4_range / kDeg, r.min_abs_w2 / kDeg, r.w2_crossed,
              r.v_peak * 1e3, flags(r.safety).c_str());
}

}  // namespace

TEST(LinSingularPlant, ThroughTheWristSingularityAtSeveralW1AnglesAndSpeeds) {
  // The line between the TCP poses of qa = {-8, 18, 97, W1, +4, 0} and
  // qb = {8, 24, 92, W1, -4, 0} (214 mm, 10 deg): the wrist passes W2 = 0
  // near W1, at W1 = 0, 25, 50 and -50 deg, at 30, 100 and 200 mm/s (the
  // line's speed limit). At W1 = 25 deg W2 crosses 0 (the adjoint's
  // self-motion and type B); at 0, 50 and -50 deg the line passes 0.16-0.21
  // deg from W2 = 0 and the regular solution turns W1 and W3 by 180 deg
  // within ~30 mm of the line. Its twin: the same translation and rotation
  // from qa with W2 = -40 deg, away from the singularity (the same length
  // and angle, so the same nominal cubic).
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_kin_set_tcp(&kp, 0, 0, kTool, 0, 0, 0);
  ctl_params p0;
  ctl_params_default(&p0);
  const double w1_speed = LIN_PLAN_VEL * p0.qd_max[3];  // the self-motion's speed [rad/s]
  const double speeds[] = {0.03, 0.1, 0.2};
  const double angles[] = {0.0, 25.0, 50.0, -50.0};
  std::printf("W1 [deg] | v [mm/s] | nominal [s] | planned [s] | plant [s] | twin [s] | ratio | W1 turn [deg] | "
              "nominal + self-motion [s] | off line [mm] | off slerp [deg]\n");
  for (double w1 : angles) {
    for (double v : speeds) {
      const J6 qa = deg({-8, 18, 97, w1, 4, 0}), qb = deg({8, 24, 92, w1, -4, 0});
      const J6 qr = deg({-8, 18, 97, w1, -40, 0});
      pa10_fk fa = fkOf(kp, qa), fb = fkOf(kp, qb);
      const Vector3d d = toEigen(fb.base_T_tcp.p) - toEigen(fa.base_T_tcp.p);
      const Matrix3d Rd = toEigen(fb.base_T_tcp.R) * toEigen(fa.base_T_tcp.R).transpose();
      LinOnPlant g = linOnPlant(qr, d, Rd, v);
      // the check's plan on the ideal arm first, for the plant run's length
      ctl_params p = p0;
      p.kin = kp;
      p.dt = 1e-3;
      p.ik_lin = CTL_IK_ADJOINT;
      p.lin_v_max = v;
      ctl_joint_state js{};
      for (int i = 0; i < 6; i++) js.q[i] = qa[i];
      lin_cmd cmd;
      char why[200] = "";
      ASSERT_EQ(lin_check(&p, &js, &fb.base_T_tcp, &cmd, why, sizeof why), CTL_OK) << why;
      LinOnPlant s = linOnPlant(qa, d, Rd, v, 2.0 * cmd.T + 10.0);
      char what[96];
      std::snprintf(what, sizeof what, "W1 %.0f deg, %.0f mm/s, through W2 = 0", w1, v * 1e3);
      print(what, s);
      std::snprintf(what, sizeof what, "W1 %.0f deg, %.0f mm/s, at W2 = -40 deg", w1, v * 1e3);
      print(what, g);
      // the self-motion's own time: W1's whole turn at the speed the plan
      // gives it, LIN_PLAN_VEL qd_max (W3 turns as much at the same limit)
      const double T_nom = g.T_plan, T_self = s.q4_range / w1_speed;
      std::printf("%8.0f | %8.0f | %11.3f | %11.3f | %9.3f | %8.3f | %5.2f | %13.1f | %25.3f | %13.4f | %15.4f\n", w1,
                  v * 1e3, T_nom, s.T_plan, s.t_lin, g.t_lin, s.t_lin / g.t_lin, s.q4_range / kDeg, T_nom + T_self,
                  s.max_dev * 1e3, s.max_ori / kDeg);
      // MODICAS_LIN_PLOT_DIR=DIR: the traces of this pair as CSV for
      // scripts/lin_singular_plot.py (docs/lin_singular.png)
      if (const char *dir = std::getenv("MODICAS_LIN_PLOT_DIR")) {
        for (int k = 0; k < 2; k++) {
          char fn[512];
          std::snprintf(fn, sizeof fn, "%s/lin_w1_%.0f_v_%.0f_%s.csv", dir, w1, v * 1e3, k ? "regular" : "singular");
          if (FILE *f = std::fopen(fn, "w")) {
            std::fprintf(f, "t_s,v_mm_s,w1_deg,w2_deg\n");
            for (const auto &r : (k ? g : s).trace)
              std::fprintf(f, "%.4f,%.4f,%.5f,%.5f\n", r[0], r[1] * 1e3, r[2] / kDeg, r[3] / kDeg);
            std::fclose(f);
          }
        }
      }
      ASSERT_TRUE(s.accepted) << s.why;
      ASSERT_TRUE(g.accepted) << g.why;
      EXPECT_EQ(s.faults, 0u);
      EXPECT_TRUE(s.done);
      EXPECT_TRUE(g.done);
      EXPECT_LT(s.min_abs_w2, 0.6 * kDeg) << "the line does not pass the singularity";
      EXPECT_GT(s.q4_range, 30.0 * kDeg) << "the wrist did not need its self-motion";
      EXPECT_LE(s.max_dev, 0.5e-3);
      EXPECT_LE(s.max_ori, 0.2 * kDeg);
      EXPECT_EQ(s.safety & SAFETY_LIMIT_MASK, 0u) << flags(s.safety);
      EXPECT_EQ(g.safety & SAFETY_LIMIT_MASK, 0u) << flags(g.safety);
      // the regular twin runs the nominal cubic (its plan, plus the 0.2 s
      // the plant needs to settle within lin_tol)
      EXPECT_NEAR(g.t_lin, T_nom, 0.35);
      EXPECT_GE(s.t_lin, g.t_lin - 0.05);
      // The singular line: slow only where the wrist needs it. Its time is
      // at least the twin's and at most the nominal time plus the self-
      // motion's own time plus a margin for the TCP's braking into the
      // slow stretch and its acceleration out of it: the plan brakes at
      // LIN_PLAN_ACC qdd_max of the fastest wrist joint through dq/ds, which
      // grows as 1/|W2| toward the crossing, so the TCP slows over the last
      // ~20 mm before it (measured 0.4-4.3 s; bound 5 s + 20 %). The
      // plant's time is the ideal arm's plan within 10 % + 0.3 s (the
      // settling, and at W1 = 25 deg the self-motion, whose length depends
      // on where the drives' sag puts the wrist: measured up to 1.05 s
      // longer at 30 mm/s).
      EXPECT_LE(s.t_lin, 1.2 * (T_nom + T_self) + 5.0);
      EXPECT_NEAR(s.t_lin, s.T_plan, 0.1 * s.T_plan + 0.3);
    }
  }
}

TEST(LinSingularPlant, AFlipBeyondW1sRangeIsRefusedWithItsReason) {
  // At W1 = 90 deg the same line passes 0.47 deg from W2 = 0 and the only
  // continuous solution turns W1 from 90 to 270 deg, beyond its range of
  // +-255 deg (less the margin): no speed helps, the check says which joint
  // and where (the time law does not refuse a line it could slow).
  ctl_params p;
  ctl_params_default(&p);
  pa10_kin_set_tcp(&p.kin, 0, 0, kTool, 0, 0, 0);
  p.dt = 1e-3;
  p.ik_lin = CTL_IK_ADJOINT;
  const J6 qa = deg({-8, 18, 97, 90, 4, 0}), qb = deg({8, 24, 92, 90, -4, 0});
  ctl_joint_state js{};
  for (int i = 0; i < 6; i++) js.q[i] = qa[i];
  lin_cmd cmd;
  char why[200] = "";
  const kin_pose target = fkOf(p.kin, qb).base_T_tcp;
  const int rc = lin_check(&p, &js, &target, &cmd, why, sizeof why);
  std::printf("W1 = 90 deg: %s: %s\n", ctl_error_str(rc), why);
  EXPECT_EQ(rc, CTL_E_PATH_LIMIT) << why;
  EXPECT_NE(std::string(why).find("joint W1"), std::string::npos) << why;
}

TEST(LinSingularPlant, LinesThatCannotBeFollowedAreStillRefusedWithTheirReason) {
  ctl_params p;
  ctl_params_default(&p);
  pa10_kin_set_tcp(&p.kin, 0, 0, kTool, 0, 0, 0);
  p.ik_lin = CTL_IK_ADJOINT;
  char why[200] = "";
  lin_cmd cmd;
  // out of reach
  {
    ctl_joint_state js{};
    J6 q = deg({0, 20, 95, 0, -30, 0});
    for (int i = 0; i < 6; i++) js.q[i] = q[i];
    kin_pose T = fkOf(p.kin, q).base_T_tcp;
    T.p.v[1] += 0.8;
    EXPECT_EQ(lin_check(&p, &js, &T, &cmd, why, sizeof why), CTL_E_WORKSPACE) << why;
    std::printf("out of reach: %s\n", why);
  }
  // past the shoulder singularity: the wrist centre 25 mm in front of the
  // S1 axis, the line (constant orientation) takes it 25 mm behind and 2 mm
  // to the side: it passes the axis at 1 mm, where S1 would have to turn by
  // almost 180 deg within a few millimetres of the line
  {
    ctl_joint_state js{};
    J6 q = deg({0, -55, 110, 0, -30, 0});
    for (int i = 0; i < 6; i++) js.q[i] = q[i];
    pa10_fk f = fkOf(p.kin, q);
    kin_pose T = f.base_T_tcp;
    T.p.v[1] -= 2.0 * f.dh;
    T.p.v[0] += 0.002;
    int rc = lin_check(&p, &js, &T, &cmd, why, sizeof why);
    std::printf("past the shoulder singularity (dh = %.1f mm at the start): %s: %s\n", f.dh * 1e3,
                ctl_error_str(rc), why);
    EXPECT_EQ(rc, CTL_E_UNREACHABLE) << why;
    EXPECT_NE(std::string(why).find("shoulder"), std::string::npos) << why;
  }
  // the elbow singularity (E1 = 0, the arm stretched) lies beyond the
  // workspace check's reach l2 + l3 - ws_margin: a line to it is refused
  // as out of reach before any simulation
  {
    ctl_joint_state js{};
    J6 q = deg({0, 30, 30, 0, -60, 0});
    for (int i = 0; i < 6; i++) js.q[i] = q[i];
    J6 qs = deg({0, 30, 0, 0, -60, 0});
    kin_pose T = fkOf(p.kin, qs).base_T_tcp;
    int rc = lin_check(&p, &js, &T, &cmd, why, sizeof why);
    std::printf("to the stretched arm (E1 = 0): %s: %s\n", ctl_error_str(rc), why);
    EXPECT_EQ(rc, CTL_E_WORKSPACE) << why;
  }
}
