// PTP joint position controller (firmware/control/ptp.c): synchronous
// minimal-time trapezoidal profiles, limits, P loop, re-planning, the check.
// The arm is an ideal integrator q += qd_cmd * dt.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "test_support.hpp"

extern "C" {
#include "control/ptp.h"
}

using namespace modicas_test;

namespace {

using J6 = std::array<double, 6>;

ctl_params params() {
  ctl_params p;
  ctl_params_default(&p);
  return p;
}

// Independent minimal time of a rest-to-rest trapezoid.
double minTime(double d, double v, double a) {
  d = std::fabs(d);
  if (d >= v * v / a) return d / v + v / a;
  return 2.0 * std::sqrt(d / a);
}

struct Trace {
  std::vector<J6> q, cmd;
  std::vector<int> done;
};

// Steps the controller from k0 to k1 on an ideal arm; js is updated.
void simulate(ptp_state &s, const ctl_params &p, ctl_joint_state &js, int k0, int k1, Trace &r,
              double lag = 1.0) {
  for (int k = k0; k < k1; k++) {
    J6 cmd{};
    int done = 0;
    ASSERT_EQ(ptp_step(&s, &p, &js, k * p.dt, cmd.data(), &done), CTL_OK);
    J6 q;
    for (int i = 0; i < 6; i++) {
      js.qd[i] = lag * cmd[i];
      js.q[i] += js.qd[i] * p.dt;
      q[i] = js.q[i];
    }
    r.q.push_back(q);
    r.cmd.push_back(cmd);
    r.done.push_back(done);
  }
}

ctl_joint_state atRest(const J6 &q) {
  ctl_joint_state js{};
  for (int i = 0; i < 6; i++) js.q[i] = q[i];
  return js;
}

// Largest |cmd| / vmax and |dcmd| / (amax dt) over a run (the first
// command is compared against the start velocity v0).
void maxRatios(const Trace &r, const ctl_params &p, const double *vmax, const double *amax,
               const J6 &v0, double &vr, double &ar) {
  vr = ar = 0;
  J6 prev = v0;
  for (const auto &c : r.cmd) {
    for (int i = 0; i < 6; i++) {
      vr = std::max(vr, std::fabs(c[i]) / vmax[i]);
      ar = std::max(ar, std::fabs(c[i] - prev[i]) / (amax[i] * p.dt));
    }
    prev = c;
  }
}

}  // namespace

TEST(ControlPtp, AllJointsArriveTogetherAtTheSlowestJointsMinimalTime) {
  ctl_params p = params();
  J6 q0 = deg({0, 10, 20, 0, -30, 0}), q1 = deg({40, -20, 90, 100, 30, -120});
  char why[160];
  ptp_cmd cmd;
  ASSERT_EQ(ptp_check(&p, q1.data(), nullptr, nullptr, &cmd, why, sizeof why), CTL_OK) << why;
  ptp_state s;
  ptp_init(&s, &p);
  ctl_joint_state js = atRest(q0);
  ptp_start(&s, &p, &js, &cmd);

  double T = 0;
  for (int i = 0; i < 6; i++) T = std::max(T, minTime(q1[i] - q0[i], p.ptp_vmax[i], p.ptp_amax[i]));
  EXPECT_NEAR(ptp_duration(&s), T, 1e-12);

  Trace r;
  const int n = (int)std::ceil(T / p.dt) + 100;
  simulate(s, p, js, 0, n, r);

  // Arrival cycle per joint: from which cycle on it stays at its target.
  std::vector<int> arrive(6, -1);
  for (int i = 0; i < 6; i++) {
    for (int k = n - 1; k >= 0; k--) {
      if (std::fabs(r.q[k][i] - q1[i]) > 1e-9) {
        arrive[i] = k + 1;
        break;
      }
    }
  }
  int lo = *std::min_element(arrive.begin(), arrive.end());
  int hi = *std::max_element(arrive.begin(), arrive.end());
  EXPECT_LE(hi - lo, 1) << "joints arrive at cycles " << lo << " .. " << hi;
  // q[k] is the state after step k, i.e. at time (k + 1) dt.
  EXPECT_NEAR((hi + 1) * p.dt, T, p.dt + 1e-12);

  double vr, ar;
  maxRatios(r, p, p.ptp_vmax, p.ptp_amax, J6{}, vr, ar);
  EXPECT_LE(vr, 1.0 + 1e-9);
  EXPECT_LE(ar, 1.0 + 1e-9);
  EXPECT_GT(vr, 0.99);  // the slowest joint really uses its vmax (minimal time)

  for (int i = 0; i < 6; i++) EXPECT_LT(std::fabs(r.q.back()[i] - q1[i]), p.ptp_tol);
  // done: first set in the first cycle with t >= T, and stays set
  int first_done = -1;
  for (int k = 0; k < n; k++)
    if (r.done[k]) {
      first_done = k;
      break;
    }
  ASSERT_GE(first_done, 0);
  EXPECT_GE(first_done * p.dt, T - 1e-12);
  EXPECT_LT(first_done * p.dt, T + p.dt);
  for (int k = first_done; k < n; k++) EXPECT_TRUE(r.done[k]) << k;
}

TEST(ControlPtp, ReferenceStaysWithinEveryJointsLimits) {
  // The reference sampled finely (not only at the cycle): speed <= vmax,
  // acceleration <= amax, and the short-distance joints use a triangle.
  ctl_params p = params();
  J6 q0 = deg({0, 0, 0, 0, 0, 0}), q1 = deg({-3, 45, -60, 2, 0.5, 170});
  J6 vmax = deg({10, 20, 25, 50, 60, 40}), amax = deg({50, 90, 100, 150, 200, 120});
  ptp_cmd cmd;
  ASSERT_EQ(ptp_check(&p, q1.data(), vmax.data(), amax.data(), &cmd, nullptr, 0), CTL_OK);
  ptp_state s;
  ptp_init(&s, &p);
  ctl_joint_state js = atRest(q0);
  ptp_start(&s, &p, &js, &cmd);
  double T = 0;
  for (int i = 0; i < 6; i++) T = std::max(T, minTime(q1[i] - q0[i], vmax[i], amax[i]));
  ASSERT_NEAR(ptp_duration(&s), T, 1e-12);

  const double h = 1e-4;
  J6 qr, qdr, qd_prev{};
  for (double tau = 0; tau <= T + 0.01; tau += h) {
    ptp_reference(&s, tau, qr.data(), qdr.data());
    for (int i = 0; i < 6; i++) {
      EXPECT_LE(std::fabs(qdr[i]), vmax[i] * (1 + 1e-9)) << i << " " << tau;
      EXPECT_LE(std::fabs(qdr[i] - qd_prev[i]), amax[i] * h * (1 + 1e-6) + 1e-12) << i << " " << tau;
      // position between start and target (no overshoot)
      EXPECT_GE(qr[i], std::min(q0[i], q1[i]) - 1e-12);
      EXPECT_LE(qr[i], std::max(q0[i], q1[i]) + 1e-12);
    }
    qd_prev = qdr;
  }
  ptp_reference(&s, T, qr.data(), qdr.data());
  for (int i = 0; i < 6; i++) {
    EXPECT_EQ(qr[i], q1[i]);
    EXPECT_EQ(qdr[i], 0.0);
  }
}

TEST(ControlPtp, ReplanMidMotionHasNoVelocityJump) {
  ctl_params p = params();
  J6 q0 = deg({0, 0, 30, 0, 20, 0}), qa = deg({60, 30, 90, 90, -40, 90}),
     qb = deg({-20, -10, 10, -45, 60, 0});
  ptp_cmd ca, cb;
  ASSERT_EQ(ptp_check(&p, qa.data(), nullptr, nullptr, &ca, nullptr, 0), CTL_OK);
  ASSERT_EQ(ptp_check(&p, qb.data(), nullptr, nullptr, &cb, nullptr, 0), CTL_OK);
  ptp_state s;
  ptp_init(&s, &p);
  ctl_joint_state js = atRest(q0);
  ptp_start(&s, &p, &js, &ca);

  Trace r;
  const int k_switch = 250;  // 1.25 s: cruising
  simulate(s, p, js, 0, k_switch, r);
  J6 qref_old, qdref_old;
  ptp_reference(&s, k_switch * p.dt, qref_old.data(), qdref_old.data());
  double vnorm = 0;
  for (double v : qdref_old) vnorm += v * v;
  ASSERT_GT(vnorm, 0.01) << "the arm must be moving at the re-plan";

  ptp_set(&s, &p, &js, &cb, k_switch * p.dt);
  J6 qref_new, qdref_new;
  ptp_reference(&s, 0.0, qref_new.data(), qdref_new.data());
  for (int i = 0; i < 6; i++) {
    EXPECT_NEAR(qref_new[i], qref_old[i], 1e-12);
    EXPECT_NEAR(qdref_new[i], qdref_old[i], 1e-12);
  }
  const int n = k_switch + (int)std::ceil(ptp_duration(&s) / p.dt) + 50;
  simulate(s, p, js, k_switch, n, r);

  double vr, ar;
  maxRatios(r, p, p.ptp_vmax, p.ptp_amax, J6{}, vr, ar);
  EXPECT_LE(vr, 1.0 + 1e-9);
  EXPECT_LE(ar, 1.0 + 1e-9) << "velocity jump larger than amax dt";
  for (int i = 0; i < 6; i++) EXPECT_LT(std::fabs(js.q[i] - qb[i]), p.ptp_tol);
  EXPECT_TRUE(r.done.back());
}

TEST(ControlPtp, StartIgnoresAMeasuredDisturbanceVelocityAndStartsAllJointsTogether) {
  // Right after a brake release the arm sags: the measured velocity is not
  // zero although nothing was commanded. The plan starts at rest, so every
  // joint's reference leaves its start in the first cycle (a plan seeded
  // with the sag would first brake the sagging joints, alone).
  ctl_params p = params();
  J6 q0 = deg({10, 10, 40, 0, 30, 0}), q1 = deg({-30, 20, 60, 10, 40, 5});
  ptp_cmd cmd;
  ASSERT_EQ(ptp_check(&p, q1.data(), nullptr, nullptr, &cmd, nullptr, 0), CTL_OK);
  ptp_state s;
  ptp_init(&s, &p);
  ctl_joint_state js = atRest(q0);
  J6 sag = deg({0, -1.5, 1.2, 0, -0.8, 0});
  for (int i = 0; i < 6; i++) js.qd[i] = sag[i];
  ptp_start(&s, &p, &js, &cmd);
  J6 qr, qdr, qr1, qdr1;
  ptp_reference(&s, 0.0, qr.data(), qdr.data());
  ptp_reference(&s, p.dt, qr1.data(), qdr1.data());
  for (int i = 0; i < 6; i++) {
    EXPECT_EQ(qr[i], q0[i]);
    EXPECT_EQ(qdr[i], 0.0);
    EXPECT_NE(qr1[i], q0[i]) << "joint " << i << " does not start in the first cycle";
    EXPECT_EQ((qr1[i] - q0[i]) * (q1[i] - q0[i]) > 0, true) << i;  // toward the target
  }
  // the sagging drive: it moves at the sag for 20 cycles, then follows
  Trace r;
  for (int k = 0; k < 20; k++) {
    J6 c;
    int done;
    ASSERT_EQ(ptp_step(&s, &p, &js, k * p.dt, c.data(), &done), CTL_OK);
    for (int i = 0; i < 6; i++) js.q[i] += (c[i] + sag[i]) * p.dt;
  }
  simulate(s, p, js, 20, (int)std::ceil(ptp_duration(&s) / p.dt) + 300, r);
  for (int i = 0; i < 6; i++) EXPECT_LT(std::fabs(js.q[i] - q1[i]), p.ptp_tol);
  EXPECT_TRUE(r.done.back());
}

TEST(ControlPtp, PositionLoopReachesTheTargetWithALaggingDrive) {
  // The drive realises only 80 % of each command: the feed-forward alone
  // would stop 20 % short; the P term must close the gap.
  ctl_params p = params();
  J6 q0 = deg({0, 0, 0, 0, 0, 0}), q1 = deg({20, 10, -30, 40, 25, -10});
  ptp_cmd cmd;
  ASSERT_EQ(ptp_check(&p, q1.data(), nullptr, nullptr, &cmd, nullptr, 0), CTL_OK);
  ptp_state s;
  ptp_init(&s, &p);
  ctl_joint_state js = atRest(q0);
  ptp_start(&s, &p, &js, &cmd);
  Trace r;
  simulate(s, p, js, 0, (int)std::ceil(ptp_duration(&s) / p.dt) + 400, r, 0.8);
  for (int i = 0; i < 6; i++) EXPECT_LT(std::fabs(js.q[i] - q1[i]), p.ptp_tol) << i;
  EXPECT_TRUE(r.done.back());
  // and it was not done before the profile time
  const int kT = (int)std::floor(ptp_duration(&s) / p.dt);
  for (int k = 0; k < kT; k++) ASSERT_FALSE(r.done[k]) << k;
}

TEST(ControlPtp, PtpOfQKeepsTheLimitsOfTheLastCommand) {
  ctl_params p = params();
  J6 q0 = deg({0, 0, 0, 0, 0, 0}), q1 = deg({30, 0, 0, 0, 0, 0}), q2 = deg({0, 0, 0, 0, 0, 0});
  J6 vmax = deg({5, 5, 5, 5, 5, 5}), amax = deg({20, 20, 20, 20, 20, 20});
  ptp_cmd c1, c2;
  ASSERT_EQ(ptp_check(&p, q1.data(), vmax.data(), amax.data(), &c1, nullptr, 0), CTL_OK);
  ASSERT_EQ(ptp_check(&p, q2.data(), nullptr, nullptr, &c2, nullptr, 0), CTL_OK);
  ptp_state s;
  ptp_init(&s, &p);
  ctl_joint_state js = atRest(q0);
  ptp_start(&s, &p, &js, &c1);
  EXPECT_NEAR(ptp_duration(&s), minTime(30 * kDeg, 5 * kDeg, 20 * kDeg), 1e-12);
  js = atRest(q1);
  ptp_start(&s, &p, &js, &c2);  // ptp(q): the 5 deg/s stay in force
  EXPECT_NEAR(ptp_duration(&s), minTime(30 * kDeg, 5 * kDeg, 20 * kDeg), 1e-12);
  ptp_init(&s, &p);  // defaults again
  ptp_start(&s, &p, &js, &c2);
  EXPECT_NEAR(ptp_duration(&s), minTime(30 * kDeg, p.ptp_vmax[0], p.ptp_amax[0]), 1e-12);
}

TEST(ControlPtp, CheckRejectsWithAReasonAndChangesNothing) {
  ctl_params p = params();
  ptp_cmd cmd, before;
  std::memset(&cmd, 0x5a, sizeof cmd);
  before = cmd;
  char why[160];
  J6 ok = deg({0, 0, 0, 0, 0, 0});

  J6 bad = ok;
  bad[2] = 136 * kDeg;  // E1 limit 137 minus 2 deg margin
  EXPECT_EQ(ptp_check(&p, bad.data(), nullptr, nullptr, &cmd, why, sizeof why), CTL_E_JOINT_LIMIT);
  EXPECT_NE(std::string(why).find("E1"), std::string::npos) << why;
  EXPECT_EQ(std::memcmp(&cmd, &before, sizeof cmd), 0);

  bad = ok;
  bad[4] = NAN;
  EXPECT_EQ(ptp_check(&p, bad.data(), nullptr, nullptr, &cmd, why, sizeof why), CTL_E_NOT_FINITE);
  EXPECT_NE(std::string(why).find("W2"), std::string::npos) << why;

  J6 vmax{}, amax{};
  for (int i = 0; i < 6; i++) {
    vmax[i] = p.qd_max[i];
    amax[i] = p.qdd_max[i];
  }
  EXPECT_EQ(ptp_check(&p, ok.data(), vmax.data(), amax.data(), &cmd, why, sizeof why), CTL_OK);
  std::memcpy(&cmd, &before, sizeof cmd);
  vmax[3] *= 1.01;
  EXPECT_EQ(ptp_check(&p, ok.data(), vmax.data(), amax.data(), &cmd, why, sizeof why), CTL_E_VEL_LIMIT);
  EXPECT_NE(std::string(why).find("W1"), std::string::npos) << why;
  vmax[3] = p.qd_max[3];
  amax[0] = 0.0;
  EXPECT_EQ(ptp_check(&p, ok.data(), vmax.data(), amax.data(), &cmd, why, sizeof why), CTL_E_ACC_LIMIT);
  EXPECT_EQ(ptp_check(&p, ok.data(), vmax.data(), nullptr, &cmd, why, sizeof why), CTL_E_INVAL);
  EXPECT_EQ(std::memcmp(&cmd, &before, sizeof cmd), 0);
}
