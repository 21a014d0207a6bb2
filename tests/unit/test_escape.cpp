// Thesis 6.5.2 in the closed loop: escape from the wrist singularity along
// the singular direction, on the MuJoCo plant, with the simulated hand of
// `make experiments` (host_tools/experiments/hand_model.hpp) pushing 4-10 N
// along the line. modicasd's real path in-process (configuration, HAL
// "mujoco", command parser, scenario, sim-clock executive): TCL-ROB, GVF,
// the adjoint inverse with memory (pa10_ik_adjoint_step), the safety layer,
// the plant's PI servos and their compliance under the hand.
//
// The oracle is independent of the controller: the TCP pose of every
// telemetry sample against the line through the start pose (geometry), the
// joint rate commands (sign changes), and at the pose where the TCP starts
// to move the singular direction of J from Eigen's SVD.
//
// Also here: TCL-ROB's GVF acceleration limit (tcl_rob_gvf_accel_limit):
// a deceleration toward the new command is not held back by the ramp of
// the rest of the motion.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "../../host_tools/experiments/hand_plant.hpp"
#include "runtime_harness.hpp"
#include "test_support.hpp"

extern "C" {
#include "control/tcl_rob.h"
}

using namespace modicas_test;

namespace {

constexpr double kDegE = M_PI / 180.0;
// The thesis's 6.5.2 start (q5 = 0) and its line "along Y" (our -X).
const std::array<double, 6> kQ0Deg = {0, 10, 80, 0, 0, 0};
const Eigen::Vector3d kLine(-1, 0, 0);

struct EscapeRun {
  std::string error;
  std::vector<telemetry_sample> tel;
  std::vector<int> adj;          // per sample: kin_adjoint_case of the cycle (-1: not GVF/adjoint)
  int legs = 0, stuck = 0;
  double t_release = 0;
};

struct Drv {
  modicas_runtime *rt;
  modicas_exp::Hand *hand;
  EscapeRun *out;
  bool done = false, exit_sent = false;
  double t_done = 0;
};

void poll(void *user, cpm *parser, double) {
  Drv *d = static_cast<Drv *>(user);
  modicas_runtime *rt = d->rt;
  if (d->out->tel.empty()) return;
  d->out->adj.back() = rt->rob.sub == ROB_GVF && rt->rob.ginfo.ik == CTL_IK_ADJOINT ? rt->rob.ginfo.adj_kind : -1;
  if (rt->t < 1.2) return;  // GVF starts at 1.0 s, the hand at 1.2 s
  const telemetry_sample &s = d->out->tel.back();
  hal_hand h{};
  h.mode = HAL_HAND_WRENCH;
  if (!d->done) {
    double w[6];
    if (!modicas_exp::hand_step_sample(*d->hand, rt->t, rt->dt, s, w)) {
      d->done = true;
      d->t_done = rt->t;
    }
    std::memcpy(h.wrench, w, sizeof w);
    h.switch_pressed = d->done ? 0 : 3;
  } else {
    h.switch_pressed = 0;
    if (!d->exit_sent && rt->t > d->t_done + 0.3) {
      modicas_exp::hand_run_exit(parser);
      d->exit_sent = true;
    }
  }
  hal_sim_set_hand(rt->hal, &h);
}

// Out along the line to +60 mm, back through the singular pose to -60 mm,
// out again (3 legs), as 6.5.2 of `make experiments` (which does 5).
EscapeRun runEscape(const char *ik, double rate, double force_scale, int legs = 3) {
  static std::unique_ptr<modicas_runtime> rt(new modicas_runtime);
  static std::unique_ptr<scenario> sc(new scenario);
  EscapeRun out;
  double q0[6];
  const double tcp[6] = {0, 0, 0, 0, 0, 0};  // TCP = EE, as the thesis's 6.5
  for (int i = 0; i < 6; i++) q0[i] = kQ0Deg[i] * kDegE;
  const modicas_config cfg = modicas_exp::hand_run_config(rate, q0, tcp);
  std::string text = std::string("@0 INIT\n@1 START\n@2 UNLOCK\nt=1.000 GVF axis at=tcp l=-1,0,0 kd=0.9 kv=5,5 ik=") + ik + "\n";  // the thesis's gains, as make experiments
  out.error = modicas_exp::hand_run_open(rt.get(), sc.get(), cfg, text.c_str(), "escape");
  if (!out.error.empty()) return out;
  modicas_exp::HandSetup hs;
  hs.drive = modicas_exp::Drive::Line;
  hs.dir = kLine;
  hs.lo = -0.06;
  hs.hi = 0.06;
  hs.first_dir = +1;
  hs.legs = legs;
  hs.stuck_time = 20.0;
  hs.k_force = 0.005 / force_scale;  // the GVF's own gain stays 0.005: force_scale x the push
  modicas_exp::Hand hand(hs);
  Drv drv{rt.get(), &hand, &out};
  cpm parser;
  cpm_init(&parser, rt.get());
  exec_options eo{};
  eo.max_time = 120.0;
  eo.user = &out;
  eo.on_sample = [](void *u, const telemetry_sample *s) {
    EscapeRun *o = static_cast<EscapeRun *>(u);
    o->tel.push_back(*s);
    o->adj.push_back(-1);
  };
  eo.poll = poll;
  eo.poll_user = &drv;
  std::unique_ptr<exec_stats> st(new exec_stats());
  executive_run(rt.get(), &parser, sc.get(), &eo, st.get());
  out.legs = hand.legs_done();
  out.stuck = hand.stuck_count();
  out.t_release = drv.done ? drv.t_done : rt->t;
  if (rt->faults) out.error = std::string("fault: ") + rt->fault_reason;
  return out;
}

// Sign changes of x, with a dead zone of +-thr (a rate inside it has no sign).
int signChanges(const std::vector<double> &x, double thr) {
  int n = 0, last = 0;
  for (double v : x) {
    int s = v > thr ? 1 : (v < -thr ? -1 : 0);
    if (s && last && s != last) n++;
    if (s) last = s;
  }
  return n;
}

struct EscapeStats {
  double travel = 0;        // range of the progress along the line [m]
  double max_off = 0;       // largest distance from the line [m]
  double max_ori = 0;       // largest rotation from the start orientation [rad]
  int flips4 = 0, flips6 = 0;          // sign changes of the commanded qd4, qd6 (whole run)
  int flips4_null = 0;                 // ... during the null motion (type A until type B)
  double null_travel = 0;   // TCP motion along the line during the null motion [m]
  double q4_escape = NAN;   // W1 when the TCP had moved 1 mm along the line [rad]
  double y_dot_u = NAN;     // |singular direction . command| at that pose (Eigen)
  int type_a = 0, type_b = 0;
};

EscapeStats analyse(const EscapeRun &r) {
  EscapeStats e;
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_kin_set_tcp(&kp, 0, 0, 0, 0, 0, 0);
  const telemetry_sample *s0 = nullptr;
  for (const auto &s : r.tel)
    if (s.t >= 1.0 && s.substate == ROB_GVF) {
      s0 = &s;
      break;
    }
  if (!s0) return e;
  const Eigen::Vector3d p0(s0->tcp_p[0], s0->tcp_p[1], s0->tcp_p[2]);
  const Eigen::Quaterniond r0(s0->tcp_q[0], s0->tcp_q[1], s0->tcp_q[2], s0->tcp_q[3]);
  double pmin = 0, pmax = 0;
  bool in_null = false, left = false, moved = false;
  std::vector<double> qd4, qd6, qd4_null;
  for (size_t i = 0; i < r.tel.size(); i++) {
    const auto &s = r.tel[i];
    if (s.t < 1.0 || s.t > r.t_release || s.substate != ROB_GVF) continue;
    Eigen::Vector3d d = Eigen::Vector3d(s.tcp_p[0], s.tcp_p[1], s.tcp_p[2]) - p0;
    double along = d.dot(kLine);
    pmin = std::min(pmin, along);
    pmax = std::max(pmax, along);
    e.max_off = std::max(e.max_off, (d - along * kLine).norm());
    Eigen::Quaterniond q(s.tcp_q[0], s.tcp_q[1], s.tcp_q[2], s.tcp_q[3]);
    e.max_ori = std::max(e.max_ori, q.normalized().angularDistance(r0.normalized()));
    qd4.push_back(s.qd_cmd[3] / kDegE);
    qd6.push_back(s.qd_cmd[5] / kDegE);
    if (r.adj[i] == ADJ_TYPE_A) in_null = true;
    if (in_null && r.adj[i] == ADJ_TYPE_B) left = true;
    if (in_null && !left) {
      qd4_null.push_back(s.qd_cmd[3] / kDegE);
      e.null_travel = std::max(e.null_travel, std::fabs(along));
    }
    if (!moved && std::fabs(along) > 1e-3) {
      moved = true;
      e.q4_escape = s.q[3];
      // the singular direction at this pose with W2 back at 0 (the pose of
      // the escape; 1 mm later W2 is a fraction of a degree off)
      double q[6];
      for (int j = 0; j < 6; j++) q[j] = s.q[j];
      q[4] = 0.0;
      pa10_fk fk;
      pa10_fk_compute(&kp, q, &fk);
      kin_mat6 J;
      pa10_jacobian(&fk, PA10_POINT_TCP, &J);
      Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(toEigen(J), Eigen::ComputeFullU);
      Eigen::Matrix<double, 6, 1> y = svd.matrixU().col(5), u;
      u << kLine, 0, 0, 0;
      e.y_dot_u = std::fabs(y.dot(u));
    }
    if (r.adj[i] == ADJ_TYPE_A) e.type_a++;
    if (r.adj[i] == ADJ_TYPE_B) e.type_b++;
  }
  e.travel = pmax - pmin;
  // +-3 deg/s: the chatter was a +-15 deg/s square wave; after the escape
  // the regular solution turns W1/W3 at ~1 deg/s with the hand's legs
  e.flips4 = signChanges(qd4, 3.0);
  e.flips6 = signChanges(qd6, 3.0);
  e.flips4_null = signChanges(qd4_null, 0.5);
  return e;
}

void printStats(const char *what, const EscapeRun &r, const EscapeStats &e) {
  std::printf("%s: travel %.1f mm, off the line %.4f mm, rotation %.4f deg, qd4/qd6 sign changes %d/%d "
              "(%d in the null motion), TCP moved %.4f mm along the line in the null motion, q4 at the escape %.1f deg, "
              "|y.u| %.4f, type A/B cycles %d/%d, legs %d (stuck %d)\n",
              what, e.travel * 1e3, e.max_off * 1e3, e.max_ori / kDegE, e.flips4, e.flips6, e.flips4_null,
              e.null_travel * 1e3, e.q4_escape / kDegE, e.y_dot_u, e.type_a, e.type_b, r.legs, r.stuck);
}

void expectEscape(const EscapeRun &r, const EscapeStats &e, int legs, double force_scale = 1.0) {
  ASSERT_EQ(r.error, "");
  // every leg reached its end: none was abandoned for lack of progress
  EXPECT_EQ(r.legs, legs);
  EXPECT_EQ(r.stuck, 0) << "a leg made no progress for 20 s";
  // out to +60 mm and back through the singular pose to -60 mm
  EXPECT_GT(e.travel, 0.1) << "the TCP did not escape along the line";
  // ... on the line (the thesis: 0.86 mm / 0.36 deg)
  EXPECT_LT(e.max_off, 1e-3) << "the TCP left the line";
  EXPECT_LT(e.max_ori / kDegE, 0.5);
  // the null motion first: the TCP stands while W1/W3 turn, in one
  // direction, until the singular direction is orthogonal to the line
  EXPECT_GT(e.type_a, 0);
  EXPECT_GT(e.type_b, 0);
  EXPECT_EQ(e.flips4_null, 0) << "the self-motion reversed";
  // (what it moves is the drives' compliance under the push: ~0.02 mm/N)
  EXPECT_LT(e.null_travel, 0.25e-3 * force_scale);
  EXPECT_GT(std::fabs(e.q4_escape) / kDegE, 80.0);
  EXPECT_LT(std::fabs(e.q4_escape) / kDegE, 100.0);
  EXPECT_LT(e.y_dot_u, 0.05) << "escaped before the singular direction was orthogonal to the line";
  // no chatter: W1 and W3 change their direction only with the hand's
  // reversals (before the fix: a +-15 deg/s square wave, 52 changes in
  // these 3 legs, 102 in the 5 of `make experiments`)
  EXPECT_LE(e.flips4, 2 * legs);
  EXPECT_LE(e.flips6, 2 * legs);
}

}  // namespace

TEST(Escape652, AdjointEscapesAlongTheSingularDirectionOnThePlant) {
  EscapeRun r = runEscape("adjoint", 200.0, 1.0);
  EscapeStats e = analyse(r);
  printStats("6.5.2 adjoint 200 Hz", r, e);
  expectEscape(r, e, 3);
}

TEST(Escape652, AdjointEscapesAt1kHzAndWithHarderPushes) {
  // The decisions must not depend on the loop rate, nor on how hard the
  // hand pushes (8-20 N deflects W2 by up to 0.22 deg through the drives'
  // compliance, 16-40 N further; the held decision must survive it, or be
  // taken for the other zero once, not flip).
  {
    EscapeRun r = runEscape("adjoint", 1000.0, 1.0);
    EscapeStats e = analyse(r);
    printStats("6.5.2 adjoint 1 kHz", r, e);
    expectEscape(r, e, 3);
  }
  for (double scale : {2.0, 4.0}) {
    EscapeRun r = runEscape("adjoint", 200.0, scale);
    EscapeStats e = analyse(r);
    char what[80];
    std::snprintf(what, sizeof what, "6.5.2 adjoint 200 Hz, %.0f-%.0f N", 4 * scale, 10 * scale);
    printStats(what, r, e);
    expectEscape(r, e, 3, scale);
  }
}

TEST(Escape652, DlsLeavesTheLineWhereTheAdjointStaysOnIt) {
  // The thesis's comparison: DLS turns S1 and leaves the fixture by
  // millimetres before W1/W3 move (7.9 mm there); one leg is enough.
  EscapeRun r = runEscape("dls", 200.0, 1.0, 1);
  ASSERT_EQ(r.error, "");
  EscapeStats e = analyse(r);
  printStats("6.5.2 dls 200 Hz", r, e);
  EXPECT_GT(e.max_off, 2e-3);
}

// ---- TCL-ROB's GVF acceleration limit -----------------------------------------

namespace {

ctl_params defaultCtl() {
  ctl_params p;
  ctl_params_default(&p);
  return p;
}

// The previous rule: one common factor on the change, qd_prev + k (qd - qd_prev).
void oldRule(const ctl_params &p, const double prev[6], double qd[6]) {
  double k = 1.0;
  for (int i = 0; i < 6; i++) {
    double dq = std::fabs(qd[i] - prev[i]), lim = p.qdd_max[i] * p.dt;
    if (dq > lim && dq * k > lim) k = lim / dq;
  }
  for (int i = 0; i < 6; i++) qd[i] = prev[i] + k * (qd[i] - prev[i]);
}

double maxChangeRatio(const ctl_params &p, const double prev[6], const double qd[6]) {
  double r = 0;
  for (int i = 0; i < 6; i++) r = std::max(r, std::fabs(qd[i] - prev[i]) / (p.qdd_max[i] * p.dt));
  return r;
}

}  // namespace

TEST(GvfAccelLimit, FromRestItIsTheCommonFactorRampAndWithinLimitsNothing) {
  ctl_params p = defaultCtl();
  const double zero[6] = {0, 0, 0, 0, 0, 0};
  double qd[6] = {0.1, -0.05, 0.02, 0.3, 0.0, -0.3}, ref[6];
  std::memcpy(ref, qd, sizeof ref);
  oldRule(p, zero, ref);
  EXPECT_EQ(tcl_rob_gvf_accel_limit(&p, zero, qd), 1);
  for (int i = 0; i < 6; i++) EXPECT_NEAR(qd[i], ref[i], 1e-15);
  EXPECT_LE(maxChangeRatio(p, zero, qd), 1 + 1e-9);
  // a change within qdd_max dt is passed as it is
  const double prev[6] = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  double small[6] = {0.105, 0.095, 0.1, 0.11, 0.1, 0.09};
  double copy[6];
  std::memcpy(copy, small, sizeof copy);
  EXPECT_EQ(tcl_rob_gvf_accel_limit(&p, prev, small), 0);
  for (int i = 0; i < 6; i++) EXPECT_EQ(small[i], copy[i]);
}

TEST(GvfAccelLimit, ADecelerationIsNotHeldBackByTheRampOfTheNewCommand) {
  // prev = a + l: along the fixture (a) and across it (l, e.g. the sliding
  // that a cone allowed); the new command (a line) is 1.5 a: a speed-up
  // along the fixture beyond qdd_max dt, and l must go. The old common
  // factor ramped both together, so l died out at the pace of the speed-up
  // (the TCP drifted off the new fixture for many cycles); now l goes at
  // once (it is within what the joints can brake in a cycle) and the
  // speed-up is ramped. Eigen decomposes the result into a and l.
  ctl_params p = defaultCtl();
  Eigen::Matrix<double, 6, 1> a, l;
  a << 0.10, 0.05, -0.05, 0.0, 0.0, 0.0;
  l << 0.0, 0.005, 0.005, 0.003, 0.0, 0.0;
  double prev[6], qd[6], qd_old[6];
  for (int i = 0; i < 6; i++) {
    prev[i] = a[i] + l[i];
    qd[i] = qd_old[i] = 1.5 * a[i];
  }
  EXPECT_EQ(tcl_rob_gvf_accel_limit(&p, prev, qd), 1);
  oldRule(p, prev, qd_old);
  auto lateral = [&](const double *x) {
    Eigen::Matrix<double, 6, 2> M;
    M << a, l;
    Eigen::Matrix<double, 6, 1> v;
    for (int i = 0; i < 6; i++) v[i] = x[i];
    Eigen::Vector2d c = M.colPivHouseholderQr().solve(v);
    EXPECT_LT((M * c - v).norm(), 1e-12);  // still a combination of a and l
    return c;
  };
  Eigen::Vector2d c_new = lateral(qd), c_old = lateral(qd_old);
  std::printf("accel limit: across-fixture part left %.3f (old rule %.3f), along %.3f (old %.3f)\n", c_new[1],
              c_old[1], c_new[0], c_old[0]);
  EXPECT_NEAR(c_new[1], 0.0, 1e-12) << "the motion across the new fixture was not stopped at once";
  EXPECT_GT(c_old[1], 0.5);          // the old rule kept most of it
  EXPECT_GT(c_new[0], 1.0);          // and the speed along still rises
  EXPECT_LE(maxChangeRatio(p, prev, qd), 1 + 1e-9);
  // A push that eases off (the new command 0.6 x the old, in the same
  // direction): taken at once when the joints can brake that much ...
  double prev2[6] = {0.01, 0.005, -0.005, 0.01, 0.0, -0.01}, qd2[6];
  for (int i = 0; i < 6; i++) qd2[i] = 0.6 * prev2[i];
  double want[6];
  std::memcpy(want, qd2, sizeof want);
  tcl_rob_gvf_accel_limit(&p, prev2, qd2);
  for (int i = 0; i < 6; i++) EXPECT_EQ(qd2[i], want[i]);
  // ... and a stop from above that at the joints' full deceleration, along
  // the last motion (the common factor: the TCP stays on its fixture).
  double prev3[6] = {0.1, 0.05, -0.05, 0.2, 0.0, -0.2}, qd3[6] = {0, 0, 0, 0, 0, 0};
  tcl_rob_gvf_accel_limit(&p, prev3, qd3);
  double k = qd3[0] / prev3[0];
  for (int i = 0; i < 6; i++) EXPECT_NEAR(qd3[i], k * prev3[i], 1e-15);
  EXPECT_NEAR(maxChangeRatio(p, prev3, qd3), 1.0, 1e-9);  // as fast as the limits allow
}

// ---- the adjoint with memory, kinematics only ------------------------------------

namespace {

// One closed-loop walk from the 6.5.2 start under a constant command along
// the singular direction's translation (-X), while W2 "wobbles": the
// measured q5 is the integrated one plus +-0.8 mrad whose sign flips every
// 7 cycles (what the drives' compliance under the hand does on the plant).
struct Walk {
  int flips4 = 0;            // sign changes of qd4 during the null motion
  bool reached_b = false;    // the null motion ended
  double q4_b = NAN;         // W1 then [rad]
  int kinds[5] = {0, 0, 0, 0, 0};
  double progress = 0;       // along the command after the walk [m]
  double max_off = 0;        // off the commanded line [m]
  double max_ori = 0;        // rotation from the start orientation [rad]
};

Walk walk(bool with_memory, int steps) {
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_kin_set_tcp(&kp, 0, 0, 0, 0, 0, 0);
  kin_adjoint_params ap;
  kin_adjoint_params_default(&ap);
  ap.qdot_max = 2.0;
  ap.v_max = 0.25;
  ap.dt = 0.005;
  if (with_memory) {  // gvf_params_default's values
    ap.eps_wrist = 5e-3;
    ap.eps_type_b = 2e-3;
    ap.qdd_self = 1.75;
  }
  kin_adjoint_state st;
  kin_adjoint_state_init(&st);
  std::array<double, 6> q = {0, 10 * kDegE, 80 * kDegE, 0, 0, 0};
  const double v = 0.03;
  kin_vec6 x = {{-v, 0, 0, 0, 0, 0}};
  pa10_fk fk0;
  pa10_fk_compute(&kp, q.data(), &fk0);
  const Eigen::Vector3d p0 = toEigen(fk0.base_T_tcp.p);
  const Eigen::Matrix3d R0 = toEigen(fk0.base_T_tcp.R);
  Walk w;
  int last = 0;
  for (int k = 0; k < steps; k++) {
    double qm[6];
    for (int i = 0; i < 6; i++) qm[i] = q[i];
    qm[4] += ((k / 7) % 2 ? 1.0 : -1.0) * 8e-4;
    pa10_fk fk;
    pa10_fk_compute(&kp, qm, &fk);
    kin_vec6 qd;
    kin_adjoint_info info;
    int rc = with_memory ? pa10_ik_adjoint_step(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info, &st)
                         : pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info);
    EXPECT_EQ(rc, KIN_OK);
    // the null motion ends with type B, or when the regular solution (on
    // the side of the held zero) has taken W2 out of the band
    if (!w.reached_b && (info.kind == ADJ_TYPE_B || std::fabs(q[4]) > 5e-3)) {
      w.reached_b = true;
      w.q4_b = q[3];
    }
    w.kinds[info.kind]++;
    if (!w.reached_b) {
      int s = qd.v[3] > 1e-6 ? 1 : (qd.v[3] < -1e-6 ? -1 : 0);
      if (s && last && s != last) w.flips4++;
      if (s) last = s;
    }
    for (int i = 0; i < 6; i++) q[i] += qd.v[i] * ap.dt;
    pa10_fk_compute(&kp, q.data(), &fk);
    Eigen::Vector3d d = toEigen(fk.base_T_tcp.p) - p0;
    w.max_ori = std::max(w.max_ori, Eigen::AngleAxisd(toEigen(fk.base_T_tcp.R) * R0.transpose()).angle());
    w.progress = -d.x();
    w.max_off = std::max(w.max_off, std::hypot(d.y(), d.z()));
  }
  return w;
}

}  // namespace

TEST(AdjointStep, WithoutMemoryAWobblingW2FlipsTheSelfMotion) {
  // The root cause, kinematically: at |s5| ~ 1e-3 the library's default
  // band (1e-9) takes the regular branch, whose sign is sgn(det J) = the
  // sign of s5 (6.59); every wobble of W2 reverses W1 and W3.
  Walk w = walk(false, 2000);
  std::printf("no memory: qd4 sign changes %d, reached type B %d, progress %.2f mm\n", w.flips4, w.reached_b,
              w.progress * 1e3);
  EXPECT_GT(w.flips4, 20);
  EXPECT_LT(w.progress, 2e-3);
}

TEST(AdjointStep, WithMemoryTheSelfMotionKeepsItsDirectionAndTheArmEscapes) {
  Walk w = walk(true, 3000);
  std::printf("memory: qd4 sign changes %d, null motion ended at q4 = %.2f deg, progress %.1f mm, off the "
              "line %.4f mm, rotation %.4f deg; cycles exact/restricted/A/B %d/%d/%d/%d\n",
              w.flips4, w.q4_b / kDegE, w.progress * 1e3, w.max_off * 1e3, w.max_ori / kDegE, w.kinds[1],
              w.kinds[2], w.kinds[3], w.kinds[4]);
  // W1 turns one way only, until the singular direction is (nearly)
  // orthogonal to the command; in the cycles where the wobble puts W2 on
  // the held zero's side the exact solution moves the TCP along the line
  // already (there the regular solution is the same inside and outside
  // the band), in the others the self-motion (6.65) holds it
  EXPECT_EQ(w.flips4, 0);
  ASSERT_TRUE(w.reached_b);
  EXPECT_GT(std::fabs(w.q4_b) / kDegE, 80.0);
  EXPECT_LT(std::fabs(w.q4_b) / kDegE, 95.0);
  EXPECT_GT(w.kinds[ADJ_TYPE_A], 0);
  EXPECT_GT(w.progress, 0.1);
  // the self-motion at |s5| = 0.8 mrad is not exactly a null motion: the
  // TCP turns by at most s5 x the self-motion's angle (0.07 deg)
  EXPECT_LT(w.max_off, 0.05e-3);
  EXPECT_LT(w.max_ori / kDegE, 0.1);
}

TEST(AdjointStep, NullStateIsTheStatelessInverseAndTheMemoryClearsOutsideTheBand) {
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_kin_set_tcp(&kp, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
  kin_adjoint_params ap;
  kin_adjoint_params_default(&ap);
  ap.dt = 0.005;
  std::mt19937_64 rng(652);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 500; k++) {
    auto q = randomJoints(rng);
    if (k % 3 == 0) q[4] = 0.0;  // at the singularity, types A and B
    pa10_fk fk = fkOf(kp, q);
    kin_vec6 x, qa, qb;
    for (int i = 0; i < 6; i++) x.v[i] = 0.05 * n(rng);
    kin_adjoint_info ia, ib;
    ASSERT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qa, &ia), KIN_OK);
    ASSERT_EQ(pa10_ik_adjoint_step(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qb, &ib, nullptr), KIN_OK);
    EXPECT_EQ(ia.kind, ib.kind);
    for (int i = 0; i < 6; i++) EXPECT_EQ(qa.v[i], qb.v[i]);
  }
  // the memory: held inside the band, cleared outside it (2 x the band
  // while held), and away from the band the result is the stateless one
  ap.eps_wrist = 5e-3;
  ap.eps_type_b = 2e-3;
  kin_adjoint_state st;
  kin_adjoint_state_init(&st);
  kin_vec6 x = {{-0.03, 0, 0, 0, 0, 0}}, qd, qs;
  kin_adjoint_info info;
  pa10_fk fk = fkOf(kp, deg({0, 10, 80, 0, 0.1, 0}));
  ASSERT_EQ(pa10_ik_adjoint_step(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info, &st), KIN_OK);
  EXPECT_EQ(st.held, 1);
  fk = fkOf(kp, deg({0, 10, 80, 0, 0.5, 0}));  // 8.7 mrad: inside 2 x 5e-3
  ASSERT_EQ(pa10_ik_adjoint_step(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info, &st), KIN_OK);
  EXPECT_EQ(st.held, 1);
  fk = fkOf(kp, deg({0, 10, 80, 0, 0.8, 0}));  // 14 mrad: outside
  ASSERT_EQ(pa10_ik_adjoint_step(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info, &st), KIN_OK);
  EXPECT_EQ(st.held, 0);
  ASSERT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qs, nullptr), KIN_OK);
  for (int i = 0; i < 6; i++) EXPECT_EQ(qd.v[i], qs.v[i]);
}
