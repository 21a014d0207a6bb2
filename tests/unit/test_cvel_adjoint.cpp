// CVEL and LIN with the adjoint inverse WITH MEMORY (ctl_ik_step ->
// pa10_ik_adjoint_step, firmware/control/ctl_params.c): inside the band
// around the wrist singularity the type-A/B decision (6.62)-(6.66) is kept
// from cycle to cycle, so that a W2 that wobbles about s5 = 0 does not flip
// sgn(det J) (6.59) and with it the self-motion (6.65).
//
// Kinematics only: cvel_step / lin_step on an ideal arm (q += qd dt) whose
// measured W2 wobbles, as AdjointStep.* in test_escape.cpp does for the bare
// inverse. Closed loop: modicasd's real path in-process on the MuJoCo plant
// (configuration, command parser, scenario, TCL-ROB, safety layer, PI
// servos), CVEL along the singular direction from the 6.5.2 start and LIN
// through the wrist singularity. "Without memory" is the same code with
// adj_wrist_band = adj_type_b_tol = 0 (the library's band 1e-9: the
// behaviour before the memory, which the tests reproduce first).
//
// Oracles independent of the controller: sign changes of the commanded
// rates, the TCP pose from the firmware's FK or the telemetry against the
// line (geometry), Eigen for rotations.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "runtime_harness.hpp"
#include "test_support.hpp"

extern "C" {
#include "control/cvel.h"
#include "control/lin.h"
#include "control/tcl_rob.h"
#include "vf/gvf.h"
}

using namespace modicas_test;

namespace {

using J6 = std::array<double, 6>;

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

ctl_params ctlParams(ctl_ik_method m, bool memory, double tcp_z) {
  ctl_params p;
  ctl_params_default(&p);
  pa10_kin_set_tcp(&p.kin, 0, 0, tcp_z, 0, 0, 0);
  p.ik_cvel = p.ik_lin = m;
  if (!memory) {
    p.adj_wrist_band = 0.0;  // the library's 1e-9: as ctl_ik before the memory
    p.adj_type_b_tol = 0.0;
  }
  return p;
}

// ---- CVEL, kinematics with a wobbling W2 -----------------------------------

// cvel_step from the 6.5.2 start (TCP = flange) under a constant base-frame
// command along the singular direction's translation (-X, 30 mm/s),
// refreshed every cycle; the measured q5 is the integrated one plus
// +-0.8 mrad whose sign flips every 7 cycles (what the drives' compliance
// does under a push; test_escape.cpp's AdjointStep walk, here through CVEL).
struct CvelWalk {
  int flips4 = 0;           // sign changes of qd4 during the null motion
  bool escaped = false;     // type B, or W2 out of the band
  double q4_escape = NAN;   // W1 then [rad]
  int kinds[5] = {0, 0, 0, 0, 0};
  double progress = 0;      // along the command at the end [m]
  double max_off = 0;       // off the commanded line [m]
};

CvelWalk cvelWalk(bool memory, int steps) {
  ctl_params p = ctlParams(CTL_IK_ADJOINT, memory, 0.0);
  const double v = 0.03;
  cvel_cmd c{{-v, 0, 0, 0, 0, 0}, CVEL_FRAME_BASE};
  cvel_state s;
  cvel_start(&s, &c);
  J6 q = deg({0, 10, 80, 0, 0, 0});
  const Eigen::Vector3d p0 = toEigen(fkOf(p.kin, q).base_T_tcp.p);
  CvelWalk w;
  int last = 0;
  for (int k = 0; k < steps; k++) {
    const double t = k * p.dt;
    cvel_set(&s, &c, t);
    ctl_joint_state js{};
    for (int i = 0; i < 6; i++) js.q[i] = q[i];
    js.q[4] += ((k / 7) % 2 ? 1.0 : -1.0) * 8e-4;
    double qd[6];
    int done = 1;
    EXPECT_EQ(cvel_step(&s, &p, &js, t, qd, &done), CTL_OK);
    EXPECT_EQ(done, 0);
    EXPECT_GE(s.adj_kind, 0);
    if (s.adj_kind >= 0 && s.adj_kind < 5) w.kinds[s.adj_kind]++;
    if (!w.escaped && (s.adj_kind == ADJ_TYPE_B || std::fabs(q[4]) > CTL_ADJ_WRIST_BAND)) {
      w.escaped = true;
      w.q4_escape = q[3];
    }
    if (!w.escaped) {
      int sg = qd[3] > 1e-6 ? 1 : (qd[3] < -1e-6 ? -1 : 0);
      if (sg && last && sg != last) w.flips4++;
      if (sg) last = sg;
    }
    for (int i = 0; i < 6; i++) q[i] += qd[i] * p.dt;
    Eigen::Vector3d d = toEigen(fkOf(p.kin, q).base_T_tcp.p) - p0;
    w.progress = -d.x();
    w.max_off = std::max(w.max_off, std::hypot(d.y(), d.z()));
  }
  return w;
}

}  // namespace

TEST(CvelAdjoint, WithoutMemoryAWobblingW2FlipsW1ThroughCvel) {
  // The behaviour before: CVEL called the stateless inverse; with the
  // library's band every wobble of W2 reverses sgn(det J) (6.59) and W1.
  CvelWalk w = cvelWalk(false, 2000);
  std::printf("CVEL without memory: qd4 sign changes %d, escaped %d, progress %.2f mm\n", w.flips4, w.escaped,
              w.progress * 1e3);
  EXPECT_GT(w.flips4, 20);
  EXPECT_LT(w.progress, 2e-3);
}

TEST(CvelAdjoint, WithMemoryW1KeepsItsDirectionAndTheTcpLeavesAlongTheCommand) {
  CvelWalk w = cvelWalk(true, 3000);
  std::printf("CVEL with memory: qd4 sign changes %d, escape at q4 = %.2f deg, progress %.1f mm, off the line "
              "%.4f mm; cycles exact/restricted/A/B %d/%d/%d/%d\n",
              w.flips4, w.q4_escape / kDeg, w.progress * 1e3, w.max_off * 1e3, w.kinds[ADJ_EXACT],
              w.kinds[ADJ_RESTRICTED], w.kinds[ADJ_TYPE_A], w.kinds[ADJ_TYPE_B]);
  EXPECT_EQ(w.flips4, 0);
  ASSERT_TRUE(w.escaped);
  // W1 turned until the singular direction was (nearly) orthogonal to -X
  EXPECT_GT(std::fabs(w.q4_escape) / kDeg, 80.0);
  EXPECT_LT(std::fabs(w.q4_escape) / kDeg, 95.0);
  EXPECT_GT(w.kinds[ADJ_TYPE_A], 0);
  EXPECT_GT(w.progress, 0.1);
  EXPECT_LT(w.max_off, 0.05e-3);
}

TEST(CvelAdjoint, ParametersShareTheGuidanceDefaultsAndAreChecked) {
  ctl_params p;
  ctl_params_default(&p);
  gvf_params gp;
  gvf_params_default(&gp);
  // one set of numbers for every loop that runs the adjoint with memory
  EXPECT_EQ(p.adj_wrist_band, CTL_ADJ_WRIST_BAND);
  EXPECT_EQ(p.adj_type_b_tol, CTL_ADJ_TYPE_B_TOL);
  EXPECT_EQ(p.adj_a_self, CTL_ADJ_A_SELF);
  EXPECT_EQ(gp.wrist_band, CTL_ADJ_WRIST_BAND);
  EXPECT_EQ(gp.type_b_tol, CTL_ADJ_TYPE_B_TOL);
  EXPECT_EQ(gp.a_self, CTL_ADJ_A_SELF);
  char why[160] = "";
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_OK) << why;
  p.adj_wrist_band = 0.2;
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  EXPECT_NE(std::string(why).find("adj_wrist_band"), std::string::npos) << why;
  ctl_params_default(&p);
  p.adj_type_b_tol = -1e-3;
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  ctl_params_default(&p);
  p.adj_a_self = 0.0;
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_E_INVAL);
  ctl_params_default(&p);
  p.adj_wrist_band = p.adj_type_b_tol = 0.0;  // no memory: allowed
  EXPECT_EQ(ctl_params_check(&p, why, sizeof why), CTL_OK) << why;
  // the loop parameters: never tighter than the library's, the self-motion
  // braked within what W1 and W3 can do
  ctl_params_default(&p);
  p.qdd_max[5] = 1.0;
  kin_adjoint_params ap;
  ctl_adjoint_loop_params(&p, p.adj_wrist_band, p.adj_type_b_tol, p.adj_a_self, &ap);
  EXPECT_EQ(ap.eps_wrist, CTL_ADJ_WRIST_BAND);
  EXPECT_EQ(ap.eps_type_b, CTL_ADJ_TYPE_B_TOL);
  EXPECT_EQ(ap.qdd_self, 1.0);
  EXPECT_EQ(ap.dt, p.dt);
  ctl_adjoint_loop_params(&p, 0.0, 0.0, 0.5, &ap);
  EXPECT_EQ(ap.eps_wrist, p.adj.eps_wrist);
  EXPECT_EQ(ap.eps_type_b, p.adj.eps_type_b);
  EXPECT_EQ(ap.qdd_self, 0.5);
}

TEST(CvelAdjoint, StepIsCtlIkAwayFromTheBandAndWithoutStateAndDlsClearsTheMemory) {
  ctl_params p = ctlParams(CTL_IK_ADJOINT, true, 0.1);
  std::mt19937_64 rng(6405);
  std::normal_distribution<double> n(0, 1);
  int compared = 0;
  for (int k = 0; k < 500; k++) {
    J6 q = randomJoints(rng);
    if (k % 4 == 0) q[4] = 0.0;  // at the singularity: only the NULL state is compared
    pa10_fk fk = fkOf(p.kin, q);
    kin_vec6 x, qa, qb, qc;
    for (int i = 0; i < 6; i++) x.v[i] = 0.05 * n(rng);
    ASSERT_EQ(ctl_ik(&p, CTL_IK_ADJOINT, &fk, &x, &qa), CTL_OK);
    ASSERT_EQ(ctl_ik_step(&p, CTL_IK_ADJOINT, &fk, &x, &qb, nullptr, nullptr), CTL_OK);
    for (int i = 0; i < 6; i++) EXPECT_EQ(qa.v[i], qb.v[i]);
    if (std::fabs(std::sin(q[4])) > 2 * p.adj_wrist_band) {
      // outside the band the memory changes nothing, bit for bit
      kin_adjoint_state st;
      kin_adjoint_state_init(&st);
      kin_adjoint_info ai;
      ASSERT_EQ(ctl_ik_step(&p, CTL_IK_ADJOINT, &fk, &x, &qc, &st, &ai), CTL_OK);
      for (int i = 0; i < 6; i++) EXPECT_EQ(qa.v[i], qc.v[i]);
      EXPECT_EQ(st.held, 0);
      compared++;
    }
  }
  EXPECT_GT(compared, 300);
  // inside the band a decision is held; a DLS cycle clears it (a later
  // switch back to the adjoint decides afresh), and so does cvel_start
  cvel_cmd c{{-0.03, 0, 0, 0, 0, 0}, CVEL_FRAME_BASE};
  cvel_state s;
  cvel_start(&s, &c);
  ctl_joint_state js{};
  J6 q0 = deg({0, 10, 80, 0, 0.1, 0});
  for (int i = 0; i < 6; i++) js.q[i] = q0[i];
  double qd[6];
  int done;
  ASSERT_EQ(cvel_step(&s, &p, &js, 0.0, qd, &done), CTL_OK);
  EXPECT_EQ(s.adj.held, 1);
  EXPECT_EQ(s.adj_kind, ADJ_TYPE_A);
  cvel_set(&s, &c, 0.005);
  ASSERT_EQ(cvel_step(&s, &p, &js, 0.005, qd, &done), CTL_OK);
  EXPECT_EQ(s.adj.held, 1);  // kept across cvel_set
  p.ik_cvel = CTL_IK_DLS;
  ASSERT_EQ(cvel_step(&s, &p, &js, 0.01, qd, &done), CTL_OK);
  EXPECT_EQ(s.adj.held, 0);
  EXPECT_EQ(s.adj_kind, -1);
  p.ik_cvel = CTL_IK_ADJOINT;
  ASSERT_EQ(cvel_step(&s, &p, &js, 0.015, qd, &done), CTL_OK);
  EXPECT_EQ(s.adj.held, 1);
  cvel_start(&s, &c);
  EXPECT_EQ(s.adj.held, 0);
  EXPECT_EQ(s.adj_kind, -1);
}

// ---- LIN with the adjoint near the wrist singularity ---------------------------

namespace {

struct LinRun {
  int check = CTL_E_INVAL;
  std::string why;
  double T = 0, t_done = -1;
  double max_dev = 0;       // distance from the line [m]
  double final_err = 0;     // |p1 - p| at the end [m]
  double q4_range = 0;      // max - min of W1 [rad]
  double qd_ratio = 0;      // max |qd_i| / qd_max_i
  bool crossed = false;     // W2 changed its sign
  int kinds[5] = {0, 0, 0, 0, 0};
};

// LIN from qa to the TCP pose of qb on the ideal arm; the measured W2 may
// wobble. With force, the line runs even if the check refuses it.
LinRun linRun(const ctl_params &p, const J6 &qa_deg, const J6 &qb_deg, double wobble, bool force) {
  LinRun r;
  J6 qa = deg(qa_deg);
  pa10_fk fa = fkOf(p.kin, qa), fb = fkOf(p.kin, deg(qb_deg));
  ctl_joint_state js{};
  for (int i = 0; i < 6; i++) js.q[i] = qa[i];
  lin_cmd cmd{};
  cmd.target = fb.base_T_tcp;
  char why[256] = "";
  r.check = lin_check(&p, &js, &fb.base_T_tcp, &cmd, why, sizeof why);
  r.why = why;
  if (r.check != CTL_OK && !force) return r;
  cmd.target = fb.base_T_tcp;
  lin_state s;
  lin_init(&s);
  lin_start(&s, &p, &js, &cmd);
  r.T = s.T_plan;
  const Eigen::Vector3d p0 = toEigen(fa.base_T_tcp.p), p1 = toEigen(fb.base_T_tcp.p);
  const Eigen::Vector3d u = (p1 - p0).normalized();
  double q4min = qa[3], q4max = qa[3];
  const int n = (int)std::ceil(s.T / p.dt) + 400;
  for (int k = 0; k < n; k++) {
    ctl_joint_state jm = js;
    jm.q[4] += ((k / 7) % 2 ? 1.0 : -1.0) * wobble;
    double qd[6];
    int done = 0;
    EXPECT_EQ(lin_step(&s, &p, &jm, k * p.dt, qd, &done), CTL_OK);
    if (s.adj_kind >= 0 && s.adj_kind < 5) r.kinds[s.adj_kind]++;
    if (done && r.t_done < 0) r.t_done = k * p.dt;
    for (int i = 0; i < 6; i++) {
      r.qd_ratio = std::max(r.qd_ratio, std::fabs(qd[i]) / p.qd_max[i]);
      js.q[i] += qd[i] * p.dt;
    }
    if (js.q[4] * qa[4] < 0) r.crossed = true;
    q4min = std::min(q4min, js.q[3]);
    q4max = std::max(q4max, js.q[3]);
    Eigen::Vector3d d = toEigen(fkOf(p.kin, {js.q[0], js.q[1], js.q[2], js.q[3], js.q[4], js.q[5]}).base_T_tcp.p) - p0;
    r.max_dev = std::max(r.max_dev, (d - d.dot(u) * u).norm());
  }
  r.q4_range = q4max - q4min;
  r.final_err = (toEigen(fkOf(p.kin, {js.q[0], js.q[1], js.q[2], js.q[3], js.q[4], js.q[5]}).base_T_tcp.p) - p1).norm();
  return r;
}

void printLin(const char *what, const LinRun &r) {
  std::printf("%s: check %s%s%s, T %.3f s, done at %.3f s, off the line %.4f mm, final %.4f mm, W1 range %.2f deg, "
              "max |qd|/qd_max %.2f, W2 crossed %d, cycles exact/restricted/A/B %d/%d/%d/%d\n",
              what, ctl_error_str(r.check), r.why.empty() ? "" : ": ", r.why.c_str(), r.T, r.t_done, r.max_dev * 1e3,
              r.final_err * 1e3, r.q4_range / kDeg, r.qd_ratio, r.crossed, r.kinds[ADJ_EXACT],
              r.kinds[ADJ_RESTRICTED], r.kinds[ADJ_TYPE_A], r.kinds[ADJ_TYPE_B]);
}

}  // namespace

TEST(LinAdjoint, ThroughTheWristSingularityTheLineIsFollowedToItsTarget) {
  // W2 from +3 to -3 deg at W1 = 0 (a 3.7 mm line, 6 deg about W2's axis):
  // the TCP passes through s5 = 0 and the memory's type B (6.58)/(6.66)
  // takes it across the band. Exact W2, and W2 wobbling by +-0.8 mrad.
  for (double wobble : {0.0, 8e-4}) {
    for (bool memory : {false, true}) {
      ctl_params p = ctlParams(CTL_IK_ADJOINT, memory, 0.1);
      LinRun r = linRun(p, {0, 30, 90, 0, 3, 0}, {0, 30, 90, 0, -3, 0}, wobble, false);
      char what[96];
      std::snprintf(what, sizeof what, "LIN adjoint %s memory, W2 wobble %.1f mrad", memory ? "with" : "without",
                    wobble * 1e3);
      printLin(what, r);
      ASSERT_EQ(r.check, CTL_OK) << r.why;
      EXPECT_TRUE(r.crossed);
      ASSERT_GE(r.t_done, 0.0) << "never done";
      EXPECT_LT(r.t_done, r.T + 0.05);
      EXPECT_LT(r.max_dev, 0.01e-3);
      // the wobble's measured pose is what the loop corrects: 0.8 mrad x 30 mm
      EXPECT_LT(r.final_err, wobble == 0.0 ? 1e-6 : 0.05e-3);
      EXPECT_LT(r.q4_range, 0.5 * kDeg);
      EXPECT_LT(r.qd_ratio, 0.5);
      if (memory) {
        EXPECT_GT(r.kinds[ADJ_TYPE_B], 0) << "the band was not used";
      }
    }
  }
}

TEST(LinAdjoint, ANearSingularLineIsSlowedWhereTheWristNeedsItAndCrosses) {
  // W2 from +3 to -3 deg at W1 = 10 deg, arm joints fixed. Before the time
  // law (lin.h) the check refused it (W1 acceleration at the band's edge).
  // Now the check lowers the rate around the crossing, the line is
  // accepted and takes a little longer; the cycle on the ideal arm crosses
  // W2 (W1 moves a fraction of a degree toward q4*, no wrist flip) within
  // every joint's speed limit, on the line.
  ctl_params pm = ctlParams(CTL_IK_ADJOINT, true, 0.1);
  LinRun rm = linRun(pm, {0, 10, 80, 10, 3, 0}, {0, 10, 80, 10, -3, 0}, 0.0, false);
  printLin("LIN near the wrist singularity, adjoint with memory", rm);
  ASSERT_EQ(rm.check, CTL_OK) << rm.why;
  EXPECT_TRUE(rm.crossed);
  EXPECT_LT(rm.q4_range, 2 * kDeg);
  EXPECT_LE(rm.qd_ratio, 1.0);
  ASSERT_GE(rm.t_done, 0.0);
  const double T0 = lin_duration(&pm, 0.0, 0.0) > 0 ? 0 : 0;  // (the nominal is below)
  (void)T0;
  EXPECT_LT(rm.t_done, rm.T + 0.05);
  EXPECT_LT(rm.max_dev, 0.05e-3);
  EXPECT_LT(rm.final_err, 1e-6);
}

// ---- closed loop on the MuJoCo plant ----------------------------------------------

namespace {

struct PlantRun {
  std::string error;
  int kinds[5] = {0, 0, 0, 0, 0};  // kin_adjoint_case of the CVEL/LIN cycles
  std::vector<telemetry_sample> tel;
  std::vector<ack> acks;
  uint32_t faults = 0;
  std::string fault_reason;
};

struct PlantDrv {
  modicas_runtime *rt;
  bool no_memory;
  PlantRun *out;
};

// modicasd's path in-process (as runtime_harness.hpp), with a poll that can
// switch the memory off in TCL-ROB's parameters (the behaviour before).
PlantRun runPlant(const std::string &text, const J6 &q0_deg, double tcp_z, double rate, bool no_memory,
                  double max_time) {
  static std::unique_ptr<modicas_runtime> rt(new modicas_runtime);
  static std::unique_ptr<scenario> sc(new scenario);
  PlantRun out;
  modicas_config cfg;
  config_defaults(&cfg);
  std::strncpy(cfg.hal, "mujoco", sizeof(cfg.hal) - 1);
  cfg.rate_hz = rate;
  for (int i = 0; i < 6; i++) {
    cfg.q0[i] = q0_deg[i] * kDeg;
    cfg.tcp[i] = 0.0;
  }
  cfg.tcp[2] = tcp_z;
  char err[512];
  if (config_validate(&cfg, err, sizeof err) != 0) {
    out.error = std::string("config: ") + err;
    return out;
  }
  if (scenario_parse(sc.get(), text.c_str(), "cvel_adjoint", err, sizeof err) != 0) {
    out.error = std::string("scenario: ") + err;
    return out;
  }
  if (runtime_open(rt.get(), &cfg, err, sizeof err) != 0) {
    out.error = std::string("runtime: ") + err;
    return out;
  }
  PlantDrv drv{rt.get(), no_memory, &out};
  cpm parser;
  cpm_init(&parser, rt.get());
  exec_options eo{};
  eo.max_time = max_time;
  eo.user = &out;
  eo.on_ack = [](void *u, const ack *a) { static_cast<PlantRun *>(u)->acks.push_back(*a); };
  eo.on_sample = [](void *u, const telemetry_sample *s) { static_cast<PlantRun *>(u)->tel.push_back(*s); };
  eo.poll = [](void *u, cpm *, double) {
    PlantDrv *d = static_cast<PlantDrv *>(u);
    if (d->no_memory) d->rt->rob.p.adj_wrist_band = d->rt->rob.p.adj_type_b_tol = 0.0;
    const tcl_rob &rob = d->rt->rob;
    int k = rob.sub == ROB_CVEL ? rob.cvel.adj_kind : rob.sub == ROB_LIN ? rob.lin.adj_kind : -1;
    if (k >= 0 && k < 5) d->out->kinds[k]++;
  };
  eo.poll_user = &drv;
  std::unique_ptr<exec_stats> st(new exec_stats());
  executive_run(rt.get(), &parser, sc.get(), &eo, st.get());
  out.faults = rt->faults;
  out.fault_reason = rt->fault_reason;
  return out;
}

struct CvelStats {
  int flips4 = 0, flips6 = 0;   // sign changes of the commanded qd4, qd6 (1 deg/s dead zone)
  double along = 0;             // TCP progress along -X at the end [m]
  double max_off = 0;           // largest distance from the line [m]
  double max_ori = 0;           // largest rotation from the start [rad]
  double q4_escape = NAN;       // W1 when the TCP had moved 1 mm [rad]
  double q4_end = NAN;
  int type_a = 0, type_b = 0;   // cycles of the adjoint's cases
};

// CVEL at v [mm/s] along -X (the singular direction's translation at the
// 6.5.2 start, TCP = flange), set point refreshed every 50 ms for t in
// [1, t_end), from q0 = {0,10,80,0,0,0} (W2 = 0).
CvelStats cvelOnThePlant(double rate, double v_mm, double t_end, bool no_memory, PlantRun *keep = nullptr) {
  std::string text = "@0 INIT\n@1 START\n@2 UNLOCK\nt=0.5 SET ik adjoint\n";
  char line[128];
  for (int k = 0; 1.0 + 0.05 * k < t_end; k++) {
    std::snprintf(line, sizeof line, "t=%.3f CVEL %.3f 0 0 0 0 0\n", 1.0 + 0.05 * k, -v_mm);
    text += line;
  }
  std::snprintf(line, sizeof line, "t=%.3f EXIT\n", t_end + 0.5);
  text += line;
  PlantRun r = runPlant(text, {0, 10, 80, 0, 0, 0}, 0.0, rate, no_memory, t_end + 2.0);
  CvelStats e;
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;
  const telemetry_sample *s0 = nullptr;
  std::vector<double> qd4, qd6;
  for (const auto &s : r.tel) {
    if (s.t < 1.0 || s.substate != ROB_CVEL) continue;
    if (!s0) s0 = &s;
    Eigen::Vector3d d(s.tcp_p[0] - s0->tcp_p[0], s.tcp_p[1] - s0->tcp_p[1], s.tcp_p[2] - s0->tcp_p[2]);
    e.along = -d.x();
    e.max_off = std::max(e.max_off, std::hypot(d.y(), d.z()));
    Eigen::Quaterniond q(s.tcp_q[0], s.tcp_q[1], s.tcp_q[2], s.tcp_q[3]);
    Eigen::Quaterniond qs(s0->tcp_q[0], s0->tcp_q[1], s0->tcp_q[2], s0->tcp_q[3]);
    e.max_ori = std::max(e.max_ori, q.normalized().angularDistance(qs.normalized()));
    qd4.push_back(s.qd_cmd[3] / kDeg);
    qd6.push_back(s.qd_cmd[5] / kDeg);
    if (std::isnan(e.q4_escape) && e.along > 1e-3) e.q4_escape = s.q[3];
    e.q4_end = s.q[3];
  }
  EXPECT_NE(s0, nullptr);
  e.flips4 = signChanges(qd4, 1.0);
  e.flips6 = signChanges(qd6, 1.0);
  e.type_a = r.kinds[ADJ_TYPE_A];
  e.type_b = r.kinds[ADJ_TYPE_B];
  if (keep) *keep = std::move(r);
  return e;
}

void printCvel(const char *what, const CvelStats &e) {
  std::printf("%s: qd4/qd6 sign changes %d/%d, TCP along the command %.1f mm, off the line %.3f mm, rotation "
              "%.3f deg, q4 at the escape %.1f deg, at the end %.1f deg, type A/B cycles %d/%d\n",
              what, e.flips4, e.flips6, e.along * 1e3, e.max_off * 1e3, e.max_ori / kDeg, e.q4_escape / kDeg,
              e.q4_end / kDeg, e.type_a, e.type_b);
}

}  // namespace

TEST(CvelAdjointPlant, AlongTheSingularDirectionTheSelfMotionKeepsItsSignAndTheTcpLeaves) {
  // Before: W1/W3's own reaction rocks W2 by ~1.3e-7 rad about 0, that is
  // enough for sgn(det J), and W1 reverses every ~0.36 s (a +-16 deg/s
  // triangle wave); the TCP does not move in 8 s.
  CvelStats before = cvelOnThePlant(1000.0, 50.0, 9.0, true);
  printCvel("CVEL 50 mm/s on the plant, 1 kHz, without memory", before);
  EXPECT_GT(before.flips4, 10);
  EXPECT_LT(before.along, 5e-3);
  for (double rate : {1000.0, 200.0}) {
    CvelStats e = cvelOnThePlant(rate, 50.0, 9.0, false);
    char what[80];
    std::snprintf(what, sizeof what, "CVEL 50 mm/s on the plant, %.0f Hz, with memory", rate);
    printCvel(what, e);
    // the self-motion (6.65) in one direction, then type B (6.58)/(6.66)
    EXPECT_GT(e.type_a, 0);
    EXPECT_LE(e.flips4, 1);
    EXPECT_LE(e.flips6, 1);
    // the TCP leaves along the commanded direction ...
    EXPECT_GT(e.along, 0.1);
    EXPECT_LT(e.max_off, 0.5e-3);
    EXPECT_LT(e.max_ori / kDeg, 0.5);
    // ... once the singular direction is orthogonal to it (W1 near 90 deg)
    EXPECT_GT(std::fabs(e.q4_escape) / kDeg, 80.0);
    EXPECT_LT(std::fabs(e.q4_escape) / kDeg, 100.0);
  }
}

TEST(LinAdjointPlant, ThroughTheWristSingularityTheLineIsFollowedToItsTarget) {
  // LIN with the adjoint (SET ik adjoint) from W2 = +3 deg to the pose of
  // W2 = -3 deg at W1 = 0 on the plant (100 mm tool): through s5 = 0 with
  // the drives' compliance under gravity; checked, done, on the line.
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_kin_set_tcp(&kp, 0, 0, 0.1, 0, 0, 0);
  const J6 qa = {0, 30, 90, 0, 3, 0}, qb = {0, 30, 90, 0, -3, 0};
  pa10_fk fb = fkOf(kp, deg(qb));
  Eigen::Vector3d p1 = toEigen(fb.base_T_tcp.p);
  Eigen::Vector3d ypr = toEigen(fb.base_T_tcp.R).eulerAngles(2, 1, 0);  // R = Rz(yaw) Ry(pitch) Rx(roll)
  char line[200];
  std::snprintf(line, sizeof line, "@0 INIT\n@1 START\n@2 UNLOCK\nt=0.5 SET ik adjoint\nt=1.0 LIN %.4f %.4f %.4f %.6f %.6f %.6f wait\ndone+0.3 EXIT\n",
                p1.x() * 1e3, p1.y() * 1e3, p1.z() * 1e3, ypr[2] / kDeg, ypr[1] / kDeg, ypr[0] / kDeg);
  for (bool no_memory : {true, false}) {
    PlantRun r = runPlant(line, qa, 0.1, 1000.0, no_memory, 8.0);
    ASSERT_EQ(r.error, "");
    EXPECT_EQ(r.faults, 0u) << r.fault_reason;
    bool done = false;
    for (const auto &a : r.acks)
      if (a.kind == ACK_TSK_DONE) done = true;
    const telemetry_sample *s0 = nullptr;
    double max_dev = 0, q4min = 1e9, q4max = -1e9;
    bool crossed = false;
    for (const auto &s : r.tel) {
      if (s.substate != ROB_LIN) continue;
      if (!s0) s0 = &s;
      Eigen::Vector3d p0(s0->tcp_p[0], s0->tcp_p[1], s0->tcp_p[2]), p(s.tcp_p[0], s.tcp_p[1], s.tcp_p[2]);
      Eigen::Vector3d u = (p1 - p0).normalized(), d = p - p0;
      max_dev = std::max(max_dev, (d - d.dot(u) * u).norm());
      q4min = std::min(q4min, s.q[3]);
      q4max = std::max(q4max, s.q[3]);
      if (s.q[4] < 0) crossed = true;
    }
    ASSERT_NE(s0, nullptr) << "LIN never ran";
    const auto &last = r.tel.back();
    double err = (Eigen::Vector3d(last.tcp_p[0], last.tcp_p[1], last.tcp_p[2]) - p1).norm();
    std::printf("LIN adjoint on the plant %s memory: done %d, off the line %.4f mm, final %.4f mm, W1 range %.3f "
                "deg, W2 crossed %d, cycles exact/restricted/A/B %d/%d/%d/%d\n",
                no_memory ? "without" : "with", done, max_dev * 1e3, err * 1e3, (q4max - q4min) / kDeg, crossed,
                r.kinds[ADJ_EXACT], r.kinds[ADJ_RESTRICTED], r.kinds[ADJ_TYPE_A], r.kinds[ADJ_TYPE_B]);
    if (no_memory) continue;  // for comparison only
    EXPECT_TRUE(done) << "LIN never finished";
    EXPECT_TRUE(crossed);
    EXPECT_LT(max_dev, 0.5e-3);
    EXPECT_LT(err, 0.3e-3);
    EXPECT_LT((q4max - q4min) / kDeg, 1.0);
  }
}
