// modicas-experiments - the thesis's experiments of 5.9 and 6.5 on the
// MuJoCo plant in simulated time (issue 6 section 3, docs/experiments.md).
//
// Each experiment runs modicasd's real path in-process (configuration, HAL
// by name, command parser, scenario feeder, sim-clock executive; the same
// way as tests/unit/runtime_harness.hpp): INIT, START, UNLOCK, the GVF
// command of the experiment, and the simulated hand (hand_model.hpp) driven
// every cycle through the executive's poll hook. The errors are the (5.31)
// norms along V that GVF itself reports in the telemetry (vf_e_pos,
// vf_e_ori), averaged over every cycle from the fixture's start until the
// hand lets go.
//
// Output (--out DIR, default build/experiments):
//   results.json     the tables, the key structure; 200 Hz at the top
//                    level, 1 kHz under "at_1khz"
//
// With --can SPEC (issue 13 section 1) the same runs go over the CAN path:
// HAL pa10_can on SPEC (IFACE,fd,multi_axis,lockstep) with pa10-sim's
// MuJoCo backend as the plant, started per run (can_plant.hpp), the hand
// sent to it each cycle; results.json then holds "at_1khz_canfd" (rate R:
// "at_RHz_canfd"), to be merged into the direct runs' results.json
// (scripts/experiments_report.py --merge).
//   kd_sweep.json    5.9.1 (not part of the structure)
//   runs.json        one entry per run: setup, fixture, csv, metrics
//   runs/<rate>/<name>.csv  telemetry decimated to 200 Hz for the plots
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdarg>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "can_plant.hpp"
#include "hand_plant.hpp"

extern "C" {
#include "comm/cpm.h"
#include "control/tcl_rob.h"
#include "core/command.h"
#include "core/config.h"
#include "core/executive.h"
#include "core/runtime.h"
#include "core/scenario.h"
#include "pa10_can.h"
#include "kin/kin_ik.h"
#include "kin/pa10_kin.h"
}

using json = nlohmann::ordered_json;
using namespace modicas_exp;

namespace {

constexpr double DEG = M_PI / 180.0;

// ---- kinematics helpers (the firmware's own FK and DLS) -----------------------

struct Kin {
  pa10_kin_params kp;
  explicit Kin(const double tcp[6]) {
    pa10_kin_params_default(&kp);
    pa10_kin_set_tcp(&kp, tcp[0], tcp[1], tcp[2], tcp[3], tcp[4], tcp[5]);
  }
  kin_pose fk(const double q[6]) const {
    pa10_fk f;
    pa10_fk_compute(&kp, q, &f);
    return f.base_T_tcp;
  }
};

kin_mat3 toK(const Eigen::Matrix3d &M) {
  kin_mat3 R;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) R.m[i][j] = M(i, j);
  return R;
}

Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d &M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  return R;
}

// The thesis's base frame vs ours: the thesis's 5.9.1 target (621, 0, 548) mm,
// rpy (-90, 0, -90) is the pose of q = {0,15,100,0,-25,0} (6.5.1) rotated so
// that at S1 = 0 the arm reaches along +X; firmware/kin reaches along +Y at
// S1 = 0 (pa10_kin.h). And 6.5.2's "singular direction parallel to Y" at
// {0,10,80,0,0,0} is our X. So: our base = Rz(+90 deg) * thesis base,
// (x, y, z)_ours = (-y, x, z)_thesis. Every Cartesian quantity of the thesis
// (poses, directions, curves) goes through these two.
const Eigen::Matrix3d kThesisToBase = (Eigen::Matrix3d() << 0, -1, 0, 1, 0, 0, 0, 0, 1).finished();
Eigen::Vector3d th2b(const Eigen::Vector3d &v) { return kThesisToBase * v; }
kin_pose th2b(const kin_pose &T) {
  kin_pose o;
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) R(i, j) = T.R.m[i][j];
  o.R = toK(kThesisToBase * R);
  Eigen::Vector3d p = th2b(Eigen::Vector3d(T.p.v[0], T.p.v[1], T.p.v[2]));
  for (int i = 0; i < 3; i++) o.p.v[i] = p[i];
  return o;
}
// "X,Y,Z,R,P,Y" [mm, deg] of a pose, for at=
std::string at_str(const kin_pose &T) {
  double r, p, y;
  kin_rot_to_rpy(&T.R, &r, &p, &y);
  char b[160];
  std::snprintf(b, sizeof b, "%.4f,%.4f,%.4f,%.6f,%.6f,%.6f", T.p.v[0] * 1e3, T.p.v[1] * 1e3, T.p.v[2] * 1e3,
                r * 180 / M_PI, p * 180 / M_PI, y * 180 / M_PI);
  return b;
}

// Newton iterations with the firmware's DLS step (pa10_ik_dls) from a seed.
// Returns the residual norm (position [m] + orientation [rad]).
double ik_solve(const Kin &k, const kin_pose &T, double q[6]) {
  kin_dls_params dp;
  kin_dls_params_default(&dp);
  double res = 1e9;
  for (int it = 0; it < 300; it++) {
    pa10_fk f;
    pa10_fk_compute(&k.kp, q, &f);
    kin_vec3 er;
    kin_orientation_error_base(&T.R, &f.base_T_tcp.R, &er);
    kin_vec6 x;
    for (int i = 0; i < 3; i++) {
      x.v[i] = T.p.v[i] - f.base_T_tcp.p.v[i];
      x.v[3 + i] = er.v[i];
    }
    res = kin_v6_norm(&x);
    if (res < 1e-11) break;
    kin_vec6 qd;
    if (pa10_ik_dls(&k.kp, &f, PA10_POINT_TCP, &dp, &x, &qd, nullptr) != 0) break;
    double n = kin_v6_norm(&qd), s = n > 0.3 ? 0.3 / n : 1.0;
    for (int i = 0; i < 6; i++) q[i] += s * qd.v[i];
  }
  return res;
}

double wrap_pi(double a) { return std::remainder(a, 2 * M_PI); }

// Best IK solution over a few seeds: converged, inside the limits, closest to the first seed.
bool ik_best(const Kin &k, const modicas_config &cfg, const kin_pose &T,
             const std::vector<std::array<double, 6>> &seeds_deg, double q_out[6]) {
  double best = 1e300;
  bool ok = false;
  for (const auto &sd : seeds_deg) {
    double q[6];
    for (int i = 0; i < 6; i++) q[i] = sd[i] * DEG;
    if (ik_solve(k, T, q) > 1e-9) continue;
    bool inside = true;
    for (int i = 0; i < 6; i++) {
      q[i] = wrap_pi(q[i]);
      if (q[i] < cfg.q_min[i] + cfg.joint_margin + 0.05 || q[i] > cfg.q_max[i] - cfg.joint_margin - 0.05)
        inside = false;
    }
    if (!inside) continue;
    double d = 0;
    for (int i = 0; i < 6; i++) d += std::pow(q[i] - seeds_deg[0][i] * DEG, 2);
    if (d < best) {
      best = d;
      ok = true;
      std::memcpy(q_out, q, sizeof q);
    }
  }
  return ok;
}

// Moves the target from q0's TCP pose along dir (fixed orientation), exact
// IK in 1 mm steps; returns the distance [m] at which |sin q5| is smallest
// (or q5 changes sign) within max_d.
double singular_distance(const Kin &k, const double q0[6], const Eigen::Vector3d &dir,
                         double max_d, double *min_s5) {
  double q[6];
  std::memcpy(q, q0, sizeof q);
  kin_pose T0 = k.fk(q0);
  double best = 1e9, at = 0, prev = q0[4];
  for (int i = 1; i <= (int)(max_d * 1000); i++) {
    kin_pose T = T0;
    for (int j = 0; j < 3; j++) T.p.v[j] += i * 1e-3 * dir[j];
    if (ik_solve(k, T, q) > 1e-8) break;
    double s5 = std::fabs(std::sin(q[4]));
    if (s5 < best) {
      best = s5;
      at = i * 1e-3;
    }
    if (prev * q[4] < 0) {
      at = i * 1e-3;
      best = 0;
      break;
    }
    prev = q[4];
  }
  if (min_s5) *min_s5 = best;
  return at;
}

// ---- experiments ----------------------------------------------------------------

// The DLS of the "dls_thesis" run of 6.5.3: lambda0 [m^2], w_t [m^3] of (6.34)
// (--dls-thesis L0,WT; the thesis does not print its values).
double g_thesis_dls[2] = {3e-4, 0.03};

// --can: the CAN path (empty spec: the plant in process)
CanPlantSetup g_can;
int g_can_attempts = 3;  // --can-attempts: a run that was not clean (a VM stall) is run again

struct Experiment {
  std::string name;      // file name
  std::string section;   // "5.9.2.1"
  std::string table;     // results.json key ("table_5_1", "kd_sweep", ...)
  std::string sub;       // "sinus"/"circle" for table 5.3, else ""
  std::string variant;   // "none", "manual", "autonomous", "dls", "adjoint", "kd=0.5"
  double q0[6];          // [rad]
  double tcp[6];         // [m, rad]
  std::string gvf;       // the GVF command (scenario syntax)
  HandSetup hand;
  double t_gvf = 1.0, t_hand = 1.2, max_time = 150.0;
  double dls_lambda0 = -1, dls_w_t = -1;  // >= 0: the DLS damping (6.34) of this run
  json fixture;          // for the plots: reference geometry
};

struct RunOut {
  std::vector<telemetry_sample> tel;
  std::vector<std::array<double, 4>> hand;  // per sample: progress, fx, fy, fz
  std::vector<int> adj;                      // per sample: the adjoint's case (kin_adjoint_case)
  std::vector<ack> acks;
  double t_release = 0;
  int legs = 0, stuck = 0;
  std::string error;
  double wall = 0, sim = 0;
  // the CAN path: the master's statistics of the run (pa10_can_stats_get)
  bool on_can = false;
  pa10_can_stats can{};
  int attempts = 1;
  std::vector<std::string> failed_attempts;  // why an earlier attempt was not clean
  // a lockstep wait that ran out (250 ms without the TPDOs: a stalled VM) lets
  // the cycle go on with old feedback: not the deterministic CAN path
  bool clean() const { return error.empty() && (!on_can || can.lockstep_timeouts == 0); }
};

struct Driver {
  modicas_runtime *rt;
  Hand *hand;
  const Experiment *ex;
  RunOut *out;
  CanPlant *can;  // the CAN path's plant, or nullptr: the plant in process
  bool done = false, exit_sent = false;
  double t_done = 0;
  double w[6] = {0};
};

void poll_hand(void *user, cpm *parser, double) {
  Driver *d = static_cast<Driver *>(user);
  modicas_runtime *rt = d->rt;
  double t = rt->t;
  // on the CAN path a fault (a VM stall that tripped the heartbeat consumer)
  // ends the run at once: it is not a result and may be run again
  if (d->can && rt->faults && !d->exit_sent) {
    hand_run_exit(parser);
    d->exit_sent = true;
    return;
  }
  if (t < d->ex->t_gvf || d->out->tel.empty()) return;
  const telemetry_sample &s = d->out->tel.back();
  d->out->adj.back() = rt->rob.ginfo.ik == CTL_IK_ADJOINT ? rt->rob.ginfo.adj_kind : -1;
  hal_hand h{};
  h.mode = HAL_HAND_WRENCH;
  if (!d->done) {
    if (t >= d->ex->t_hand) {
      if (!hand_step_sample(*d->hand, t, rt->dt, s, d->w)) {
        d->done = true;
        d->t_done = t;
        d->out->t_release = t;
        d->out->legs = d->hand->legs_done();
        d->out->stuck = d->hand->stuck_count();
      }
      std::memcpy(h.wrench, d->w, sizeof d->w);
      d->out->hand.back() = {d->hand->progress(), d->w[0], d->w[1], d->w[2]};
    }
    h.switch_pressed = d->done ? 0 : 3;
  } else {
    h.switch_pressed = 0;
    if (!d->exit_sent && t > d->t_done + 0.3) {
      hand_run_exit(parser);
      d->exit_sent = true;
    }
  }
  if (!d->can) {
    hal_sim_set_hand(rt->hal, &h);
  } else if (!d->can->send_hand(h.wrench, h.switch_pressed) && d->out->error.empty()) {
    d->out->error = "could not send the hand to pa10-sim";
  }
}

RunOut run_one(const Experiment &ex, double rate) {
  static std::unique_ptr<modicas_runtime> rt(new modicas_runtime);
  static std::unique_ptr<scenario> sc(new scenario);
  RunOut out;
  modicas_config cfg = hand_run_config(rate, ex.q0, ex.tcp);
  std::unique_ptr<CanPlant> can;
  if (!g_can.spec.empty()) {
    std::strncpy(cfg.hal, "pa10_can", sizeof(cfg.hal) - 1);
    std::snprintf(cfg.can_iface, sizeof cfg.can_iface, "%s", g_can.spec.c_str());
    CanPlantSetup cs = g_can;
    std::memcpy(cs.q0, ex.q0, sizeof cs.q0);
    cs.seed = cfg.seed;
    cs.fts_noise = cfg.fts_noise_sigma;
    can.reset(new CanPlant);
    out.error = can->start(cs);
    if (!out.error.empty()) return out;
  }
  char line[2048];
  std::snprintf(line, sizeof line, "@0 INIT\n@1 START\n@2 UNLOCK\nt=%.3f %s\n", ex.t_gvf, ex.gvf.c_str());
  out.error = hand_run_open(rt.get(), sc.get(), cfg, line, ex.name.c_str());
  if (!out.error.empty()) return out;
  if (ex.dls_lambda0 >= 0) {  // the cycle's own parameters (TCL-ROB runs GVF with them)
    rt->rob.p.dls.lambda0 = ex.dls_lambda0;
    rt->rob.p.dls.w_t = ex.dls_w_t;
  }
  Hand hand(ex.hand);
  Driver drv{rt.get(), &hand, &ex, &out, can.get()};
  cpm parser;
  cpm_init(&parser, rt.get());
  exec_options eo{};
  eo.max_time = ex.max_time;
  eo.user = &out;
  eo.on_ack = [](void *u, const ack *a) { static_cast<RunOut *>(u)->acks.push_back(*a); };
  eo.on_sample = [](void *u, const telemetry_sample *s) {
    RunOut *o = static_cast<RunOut *>(u);
    o->tel.push_back(*s);
    o->hand.push_back({NAN, 0, 0, 0});
    o->adj.push_back(-1);
  };
  eo.poll = poll_hand;
  eo.poll_user = &drv;
  std::unique_ptr<exec_stats> st(new exec_stats());
  executive_run(rt.get(), &parser, sc.get(), &eo, st.get());
  out.wall = st->wall_time;
  out.sim = st->sim_time;
  if (!drv.done) {
    out.t_release = rt->t;
    out.legs = hand.legs_done();
    out.stuck = hand.stuck_count();
  }
  if (can) {
    out.on_can = true;
    pa10_can_stats_get(&out.can);
  }
  runtime_close(rt.get());
  if (can) can->stop();
  if (rt->faults && out.error.empty()) out.error = std::string("fault: ") + rt->fault_reason;
  for (const auto &a : out.acks)
    if (a.kind == ACK_CMD_FAIL && out.error.empty())
      out.error = std::string("CMD-FAIL ") + cmd_name(a.cmd) + ": " + a.reason;
  return out;
}

struct Metrics {
  double mean_pos = 0, max_pos = 0, mean_ori = 0, max_ori = 0;  // [mm], [deg]
  double travel = 0, v_mean = 0;  // progress range, mean TCP speed [mm/s]
  int n = 0;
  // the wrist (6.5): sign changes of the commanded qd4 / qd6 outside +-3 deg/s
  // (the chatter of 6.5.2 was a +-15 deg/s square wave), cycles of the
  // adjoint's type A / type B, time from the hand's first push until the TCP
  // has moved 10 mm along the fixture (-1: never)
  int flips4 = 0, flips6 = 0, type_a = 0, type_b = 0;
  double t_escape = -1;
};

int sign_changes(const std::vector<double> &x, double thr) {
  int n = 0, last = 0;
  for (double v : x) {
    int s = v > thr ? 1 : (v < -thr ? -1 : 0);
    if (s && last && s != last) n++;
    if (s) last = s;
  }
  return n;
}

Metrics metrics(const Experiment &ex, const RunOut &r) {
  Metrics m;
  double sp = 0, so = 0, vs = 0;
  int nv = 0;
  double pmin = 1e9, pmax = -1e9;
  std::vector<double> qd4, qd6;
  for (size_t i = 0; i < r.tel.size(); i++) {
    const auto &s = r.tel[i];
    if (s.t < ex.t_gvf || s.t > r.t_release || s.substate != ROB_GVF) continue;
    qd4.push_back(s.qd_cmd[3] / DEG);
    qd6.push_back(s.qd_cmd[5] / DEG);
    if (r.adj[i] == ADJ_TYPE_A) m.type_a++;
    if (r.adj[i] == ADJ_TYPE_B) m.type_b++;
    if (m.t_escape < 0 && !std::isnan(r.hand[i][0]) && std::fabs(r.hand[i][0]) > 0.01) m.t_escape = s.t - ex.t_hand;
    double ep = s.vf_e_pos * 1e3, eo = s.vf_e_ori / DEG;
    sp += ep;
    so += eo;
    m.max_pos = std::max(m.max_pos, ep);
    m.max_ori = std::max(m.max_ori, eo);
    m.n++;
    if (!std::isnan(r.hand[i][0])) {
      pmin = std::min(pmin, r.hand[i][0]);
      pmax = std::max(pmax, r.hand[i][0]);
    }
    if (i > 0) {
      double v = 0;
      for (int j = 0; j < 3; j++) v += std::pow(s.tcp_p[j] - r.tel[i - 1].tcp_p[j], 2);
      vs += std::sqrt(v) / (s.t - r.tel[i - 1].t) * 1e3;
      nv++;
    }
  }
  if (m.n) {
    m.mean_pos = sp / m.n;
    m.mean_ori = so / m.n;
  }
  m.travel = pmax > pmin ? pmax - pmin : 0;
  m.flips4 = sign_changes(qd4, 3.0);
  m.flips6 = sign_changes(qd6, 3.0);
  m.v_mean = nv ? vs / nv : 0;
  return m;
}

void write_csv(const std::string &path, const RunOut &r, double rate) {
  FILE *f = std::fopen(path.c_str(), "w");
  if (!f) return;
  std::fprintf(f,
               "t_s,gvf,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,e_pos_mm,e_ori_deg,"
               "q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,qd1_deg_s,qd2_deg_s,qd3_deg_s,"
               "qd4_deg_s,qd5_deg_s,qd6_deg_s,progress,hand_fx_n,hand_fy_n,hand_fz_n,flags,comp,adj\n");
  int dec = std::max(1, (int)std::lround(rate / 200.0));
  for (size_t i = 0; i < r.tel.size(); i += dec) {
    const auto &s = r.tel[i];
    Eigen::Quaterniond q(s.tcp_q[0], s.tcp_q[1], s.tcp_q[2], s.tcp_q[3]);
    kin_mat3 R = toK(q.normalized().toRotationMatrix());
    double ro, pi, ya;
    kin_rot_to_rpy(&R, &ro, &pi, &ya);
    std::fprintf(f, "%.4f,%d,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.6f,%.6f", s.t, s.substate == ROB_GVF,
                 s.tcp_p[0] * 1e3, s.tcp_p[1] * 1e3, s.tcp_p[2] * 1e3, ro / DEG, pi / DEG, ya / DEG,
                 s.vf_e_pos * 1e3, s.vf_e_ori / DEG);
    for (int j = 0; j < 6; j++) std::fprintf(f, ",%.5f", s.q[j] / DEG);
    for (int j = 0; j < 6; j++) std::fprintf(f, ",%.5f", s.qd[j] / DEG);
    const auto &h = r.hand[i];
    std::fprintf(f, ",%.6f,%.4f,%.4f,%.4f,%u,%u,%d\n", std::isnan(h[0]) ? 0.0 : h[0], h[1], h[2], h[3],
                 s.gvf_flags, s.gvf_comp, r.adj[i]);
  }
  std::fclose(f);
}

// ---- the experiment list ----------------------------------------------------------

std::string fmt(const char *f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char *f, ...) {
  char b[2048];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(b, sizeof b, f, ap);
  va_end(ap);
  return b;
}

json pose_json(const kin_pose &T) {
  double r, p, y;
  kin_rot_to_rpy(&T.R, &r, &p, &y);
  return json{{"p_mm", {T.p.v[0] * 1e3, T.p.v[1] * 1e3, T.p.v[2] * 1e3}},
              {"rpy_deg", {r / DEG, p / DEG, y / DEG}}};
}

// +-140 deg: beyond about +-150 deg E1 (q3) runs into its limit from this
// start (docs/experiments.md), so the thesis's full 360 deg is not done.
double kRotStroke = 140 * DEG;

std::vector<Experiment> build_experiments(std::string *err, json *setup) {
  std::vector<Experiment> xs;
  modicas_config cfg;
  config_defaults(&cfg);
  const double tcp0[6] = {0, 0, 0, 0, 0, 0};
  Kin k0(tcp0);

  // 5.9.1 / 5.9.2.1 / 5.9.3: T_TAR = (621, 0, 548) mm, rpy (-90, 0, -90) deg, TCP = EE.
  kin_pose Ttar_th, Ttar;
  kin_pose_from_xyz_rpy(0.621, 0, 0.548, -90 * DEG, 0, -90 * DEG, &Ttar_th);
  Ttar = th2b(Ttar_th);
  const std::vector<std::array<double, 6>> seeds = {
      {0, 15, 100, 0, -25, 0}, {0, 30, 90, 0, 60, 0}, {0, -30, -90, 0, -60, 0}, {0, 30, 90, 180, -60, 180},
      {0, 10, 120, 0, 50, 0}, {0, 45, 60, 0, 75, 0}};
  double q_tar[6], q_off[6];
  if (!ik_best(k0, cfg, Ttar, seeds, q_tar)) {
    *err = "no IK solution for T_TAR of 5.9.1";
    return xs;
  }
  kin_pose Toff = Ttar;
  Toff.p.v[2] += 0.006;
  std::memcpy(q_off, q_tar, sizeof q_off);
  if (ik_solve(k0, Toff, q_off) > 1e-9) {
    *err = "no IK solution for the 6 mm offset pose of 5.9.1";
    return xs;
  }
  auto qdeg = [](const double q[6]) {
    json j = json::array();
    for (int i = 0; i < 6; i++) j.push_back(std::round(q[i] / DEG * 1e4) / 1e4);
    return j;
  };
  (*setup)["5.9.1"] = {{"T_TAR_thesis_frame", pose_json(Ttar_th)}, {"T_TAR", pose_json(Ttar)}, {"start", pose_json(k0.fk(q_off))},
                       {"q0_deg", qdeg(q_off)},
                       {"how", "q0 from Newton iterations of pa10_fk_compute + pa10_ik_dls to T_TAR + 6 mm z"}};
  (*setup)["5.9.2.1"] = {{"T_TAR", pose_json(Ttar)}, {"q0_deg", qdeg(q_tar)}};

  HandSetup line_y;
  line_y.drive = Drive::Line;
  line_y.dir = th2b(Eigen::Vector3d(0, 1, 0));  // the thesis's Y: our -X
  line_y.lo = -0.10;
  line_y.hi = 0.10;
  line_y.legs = 4;

  // 5.9.1: the k_d sweep (k_d = 0: no compensation)
  for (double kd : {0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99}) {
    Experiment e;
    e.name = fmt("kd_%02d", (int)std::lround(kd * 100));
    e.section = "5.9.1";
    e.table = "kd_sweep";
    e.variant = fmt("kd=%.2f", kd);
    std::memcpy(e.q0, q_off, sizeof e.q0);
    std::memcpy(e.tcp, tcp0, sizeof e.tcp);
    e.gvf = kd == 0.0 ? fmt("GVF axis at=%s l=-1,0,0 comp=none", at_str(Ttar).c_str())
                      : fmt("GVF axis at=%s l=-1,0,0 comp=manual kd=%.2f", at_str(Ttar).c_str(), kd);
    e.hand = line_y;
    e.fixture = {{"kind", "line"}, {"T_TAR", pose_json(Ttar)}, {"l", {-1, 0, 0}}};
    xs.push_back(e);
  }
  // 5.9.2.1: Table 5.1
  for (const char *v : {"none", "manual", "autonomous"}) {
    Experiment e;
    e.name = std::string("t51_") + v;
    e.section = "5.9.2.1";
    e.table = "table_5_1";
    e.variant = v;
    std::memcpy(e.q0, q_tar, sizeof e.q0);
    std::memcpy(e.tcp, tcp0, sizeof e.tcp);
    const char *comp = std::string(v) == "none" ? "none" : std::string(v) == "manual" ? "manual" : "auto";
    e.gvf = fmt("GVF axis at=tcp l=-1,0,0 comp=%s kd=0.9 kv=5,5", comp);
    e.hand = line_y;
    e.fixture = {{"kind", "line"}, {"T_TAR", pose_json(Ttar)}, {"l", {-1, 0, 0}}};
    xs.push_back(e);
  }

  // 5.9.2.2: Table 5.2, the thesis's EE_T_TCP and T_TAR (orthonormalised:
  // the printed matrices are rounded to 3-4 digits).
  Eigen::Matrix3d Rt;
  Rt << 0.998, -0.06, -0.016, 0.017, 0.011, 1, -0.06, -0.998, 0.012;
  Rt = orthonormalize(Rt);
  Eigen::Matrix3d Rtar;
  Rtar << -0.0476, -0.5816, -0.8122, -0.998, 0.0601, 0.015, 0.04, -0.8111, -0.5835;
  Rtar = orthonormalize(Rtar);
  kin_mat3 Rtk = toK(Rt);
  double tr, tp, ty;
  kin_rot_to_rpy(&Rtk, &tr, &tp, &ty);
  double tcp_r[6] = {-0.003, 0.219, 0.129, tr, tp, ty};
  Kin kr(tcp_r);
  kin_pose Trot_th, Trot;
  Trot_th.R = toK(Rtar);
  Trot_th.p.v[0] = -0.4864;
  Trot_th.p.v[1] = 0.0032;
  Trot_th.p.v[2] = 0.2603;
  Trot = th2b(Trot_th);
  double q_rot[6];
  const std::vector<std::array<double, 6>> seeds_r = {
      {180, 30, 90, 0, 60, 0}, {180, -30, -90, 0, -60, 0}, {180, 30, 90, 90, 60, 0},
      {180, 30, 90, -90, 60, 0}, {180, 10, 100, 0, 30, 0}, {0, -30, -90, 0, -60, 0},
      {180, 45, 45, 90, 90, 0}, {180, 45, 45, -90, 90, 0}, {90, 30, 90, 0, 60, 0}, {-90, 30, 90, 0, 60, 0},
      {0, 30, 90, 0, 60, 0}, {170, 30, 90, 0, 60, 0}, {-170, 30, 90, 0, 60, 0}};
  if (!ik_best(kr, cfg, Trot, seeds_r, q_rot)) {
    *err = "no IK solution for T_TAR of 5.9.2.2";
    return xs;
  }
  double r_lever = Eigen::Vector3d(0.003, 0.219, 0.129).norm();
  (*setup)["5.9.2.2"] = {{"EE_T_TCP", {{"p_mm", {-3, 219, 129}}, {"rpy_deg", {tr / DEG, tp / DEG, ty / DEG}}}},
                         {"T_TAR_thesis_frame", pose_json(Trot_th)}, {"T_TAR", pose_json(Trot)}, {"q0_deg", qdeg(q_rot)},
                         {"how", "matrices of 5.9.2.2 orthonormalised by SVD; q0 by pa10_ik_dls Newton iterations"}};
  for (const char *v : {"none", "manual", "autonomous"}) {
    Experiment e;
    e.name = std::string("t52_") + v;
    e.section = "5.9.2.2";
    e.table = "table_5_2";
    e.variant = v;
    std::memcpy(e.q0, q_rot, sizeof e.q0);
    std::memcpy(e.tcp, tcp_r, sizeof e.tcp);
    const char *comp = std::string(v) == "none" ? "none" : std::string(v) == "manual" ? "manual" : "auto";
    e.gvf = fmt("GVF rotaxis at=tcp a=0,0,1 frame=base comp=%s kd=0.9 kv=5,5", comp);
    e.hand.drive = Drive::Rot;
    e.hand.dir = {0, 0, 1};
    e.hand.lo = -kRotStroke;   // the thesis: "360 deg back and forth"
    e.hand.hi = kRotStroke;
    e.hand.legs = 3;
    e.hand.lever = r_lever;
    e.max_time = 200;
    e.fixture = {{"kind", "rotaxis"}, {"T_TAR", pose_json(Trot)}, {"a", {0, 0, 1}}};
    xs.push_back(e);
  }

  // 5.9.3: Table 5.3. Sinus in ZX around T_TAR: x 521..721 mm, z = 548 + 40
  // sin(2 pi (x - 521) / 200); circle in XY: 300 deg of radius 80 mm around
  // (621, 0, 548) ... both as Catmull-Rom splines through 25 points.
  for (const char *shape : {"sinus", "circle"}) {
    std::vector<Eigen::Vector3d> ctrl, dense;
    auto curve = [&](double u) -> Eigen::Vector3d {  // u in [0, 1]
      // in the thesis's frame, then to ours
      if (std::string(shape) == "sinus")
        return th2b(Eigen::Vector3d(0.521 + 0.2 * u, 0.0, 0.548 + 0.04 * std::sin(2 * M_PI * u)));
      double a = (-150 + 300 * u) * DEG;  // centre (0.541, 0, 0.548): the arc passes T_TAR at a = 0
      return th2b(Eigen::Vector3d(0.541 + 0.08 * std::cos(a), 0.08 * std::sin(a), 0.548));
    };
    const int NP = 25;
    for (int i = 0; i < NP; i++) ctrl.push_back(curve(i / double(NP - 1)));
    for (int i = 0; i <= 2000; i++) dense.push_back(curve(i / 2000.0));
    std::string pts;
    for (const auto &c : ctrl) pts += fmt("%s%.3f,%.3f,%.3f", pts.empty() ? "" : ";", c.x() * 1e3, c.y() * 1e3, c.z() * 1e3);
    double L = 0;
    for (size_t i = 1; i < dense.size(); i++) L += (dense[i] - dense[i - 1]).norm();
    // start at the point of the curve nearest T_TAR (the sinus's middle, the circle's a = 0)
    Eigen::Vector3d p_start = curve(0.5);
    kin_pose Ts = Ttar;
    for (int j = 0; j < 3; j++) Ts.p.v[j] = p_start[j];
    double q_s[6];
    std::memcpy(q_s, q_tar, sizeof q_s);
    if (ik_solve(k0, Ts, q_s) > 1e-9) {
      *err = std::string("no IK solution for the start of the ") + shape;
      return xs;
    }
    (*setup)[std::string("5.9.3 ") + shape] = {{"q0_deg", qdeg(q_s)}, {"length_mm", L * 1e3}, {"points", NP}};
    json jpts = json::array();
    for (const auto &c : ctrl) jpts.push_back({c.x() * 1e3, c.y() * 1e3, c.z() * 1e3});
    for (const char *v : {"manual", "autonomous"}) {
      Experiment e;
      e.name = std::string("t53_") + shape + "_" + v;
      e.section = "5.9.3";
      e.table = "table_5_3";
      e.sub = shape;
      e.variant = v;
      std::memcpy(e.q0, q_s, sizeof e.q0);
      std::memcpy(e.tcp, tcp0, sizeof e.tcp);
      kin_pose Tor = Ttar;
      Tor.p = kin_vec3{{0, 0, 0}};
      e.gvf = fmt("GVF spline at=%s pts=%s mu=10 comp=%s kd=0.9 kv=5,5", at_str(Tor).c_str(), pts.c_str(),
                  std::string(v) == "manual" ? "manual" : "auto");
      e.hand.drive = Drive::Path;
      e.hand.path = dense;
      e.hand.lo = 0.02;       // the legs end 20 mm before either end of the curve
      e.hand.hi = L - 0.02;   // (the boundary's transition is 10 mm)
      e.hand.legs = 4;        // "two times back and forth until the boundaries are reached"
      e.hand.first_dir = +1;
      e.max_time = 200;
      e.fixture = {{"kind", "spline"}, {"shape", shape}, {"pts_mm", jpts}, {"T_TAR", pose_json(Ttar)}};
      xs.push_back(e);
    }
  }

  // 6.5: TCP = EE, fixtures at the start pose, ik=dls or ik=adjoint.
  struct S65 {
    const char *sec, *table, *name;
    std::array<double, 6> q0;
    Eigen::Vector3d dir;
    const char *l;
  };
  const S65 s65[] = {
      {"6.5.1", "table_6_1", "t61", {0, 15, 100, 0, -25, 0}, {0, 0, 1}, "0,0,1"},
      // the thesis's Y is our -X
      {"6.5.2", "escape_6_5_2", "e652", {0, 10, 80, 0, 0, 0}, {-1, 0, 0}, "-1,0,0"},
      {"6.5.3", "table_6_2", "t62", {0, 11, 81, 0, -2, 0}, {-1, 0, 0}, "-1,0,0"},
  };
  for (const auto &s : s65) {
    double q0[6];
    for (int i = 0; i < 6; i++) q0[i] = s.q0[i] * DEG;
    // where along +-dir is the wrist singular (q5 = 0)?
    double ms_p, ms_m;
    double dp = singular_distance(k0, q0, s.dir, 0.25, &ms_p);
    double dm = singular_distance(k0, q0, -s.dir, 0.25, &ms_m);
    HandSetup h;
    h.drive = Drive::Line;
    h.dir = s.dir;
    h.legs = 6;
    double lo, hi;
    int first;
    if (std::string(s.sec) == "6.5.2") {
      // starts at the singularity: out along +Y, back through it, out along -Y
      lo = -0.06;
      hi = 0.06;
      first = +1;
      h.legs = 5;
      h.stuck_time = 20.0;  // the adjoint's null-space motion first (thesis Fig. 6.14)
    } else {
      // through (or past) the singular pose and 40 mm beyond, back 40 mm beyond the start
      bool plus = dp > 0 && (dm <= 0 || ms_p <= ms_m);
      double dsing = plus ? dp : dm;
      if (dsing <= 0) dsing = 0.05;
      if (plus) {
        lo = -0.04;
        hi = dsing + 0.04;
        first = +1;
      } else {
        lo = -(dsing + 0.04);
        hi = 0.04;
        first = -1;
      }
    }
    h.lo = lo;
    h.hi = hi;
    h.first_dir = first;
    kin_pose T0 = k0.fk(q0);
    (*setup)[s.sec] = {{"q0_deg", s.q0}, {"T_TAR", pose_json(T0)},
                       {"singular_at_mm", {{"plus", dp * 1e3}, {"plus_min_sin_q5", ms_p},
                                           {"minus", -dm * 1e3}, {"minus_min_sin_q5", ms_m}}},
                       {"legs_mm", {lo * 1e3, hi * 1e3}}};
    std::vector<std::string> iks = {"dls", "adjoint"};
    // 6.5.3 once more with the DLS damped as strongly as the thesis's result
    // needs (docs/kinematics.md, "Table 6.2"): (6.34) with lambda0, w_t
    if (std::string(s.sec) == "6.5.3") iks.push_back("dls_thesis");
    for (const std::string &ikv : iks) {
      const char *ik = ikv == "dls_thesis" ? "dls" : ikv.c_str();
      Experiment e;
      e.name = std::string(s.name) + "_" + ikv;
      if (ikv == "dls_thesis") {
        e.dls_lambda0 = g_thesis_dls[0];
        e.dls_w_t = g_thesis_dls[1];
      }
      e.section = s.sec;
      e.table = s.table;
      e.variant = ikv;
      std::memcpy(e.q0, q0, sizeof e.q0);
      std::memcpy(e.tcp, tcp0, sizeof e.tcp);
      e.gvf = fmt("GVF axis at=tcp l=%s ik=%s kd=0.9 kv=5,5", s.l, ik);  // the thesis's gains
      e.hand = h;
      e.fixture = {{"kind", "line"}, {"T_TAR", pose_json(T0)}, {"l", {s.dir.x(), s.dir.y(), s.dir.z()}}};
      xs.push_back(e);
    }
  }
  return xs;
}

void mkdirs(const std::string &p) {
  std::string cur;
  std::stringstream ss(p);
  std::string part;
  if (!p.empty() && p[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    mkdir(cur.c_str(), 0755);
  }
}

void usage() {
  std::printf(
      "usage: modicas-experiments [--out DIR] [--only NAME] [--rates 200,1000] [--list]\n"
      "\n"
      "Runs the experiments of the dissertation's 5.9 and 6.5 on the MuJoCo plant in\n"
      "simulated time with the simulated hand of docs/experiments.md, and writes\n"
      "DIR/results.json (the tables; 200 Hz at the top level, 1 kHz under \"at_1khz\"),\n"
      "DIR/kd_sweep.json (5.9.1), DIR/runs.json and DIR/runs/<rate>/<name>.csv.\n"
      "\n"
      "  --out DIR      output directory (default build/experiments)\n"
      "  --only NAME    run only experiments whose name or section contains NAME\n"
      "                 (e.g. t51, 5.9.3, adjoint; several: t51,t62; =NAME: that run only)\n"
      "  --rates LIST   control rates [Hz], comma-separated (default 200,1000)\n"
      "  --dls-thesis L0,WT  lambda0 [m^2] and w_t [m^3] of (6.34) for the run\n"
      "                 t62_dls_thesis (default 0.0003,0.03; docs/kinematics.md)\n"
      "  --can SPEC     on the CAN path: HAL pa10_can on SPEC (IFACE,fd,multi_axis,\n"
      "                 lockstep), pa10-sim --backend mujoco --lockstep as the plant,\n"
      "                 one per run; the tables go under \"at_1khz_canfd\" (rate R:\n"
      "                 \"at_RHz_canfd\"), also for 200 Hz; needs a CAN interface\n"
      "                 (vcan0 in the VM: make experiments-canfd)\n"
      "  --pa10-sim PATH  the pa10-sim program (default: next to this program)\n"
      "  --can-attempts N  on the CAN path, runs that were not clean (a fault or a\n"
      "                 lockstep wait that ran out: a stalled VM) are\n"
      "                 run again, N attempts in all (default 3; runs.json says why)\n"
      "  --list         list the experiments and exit\n"
      "\n"
      "Exit codes: 0 every run finished without an error; 1 a run failed (a\n"
      "fault, a refused command, pa10-sim did not start) or no IK solution for a\n"
      "setup; 2 usage.\n");
}

}  // namespace

int main(int argc, char **argv) {
  std::string out_dir = "build/experiments", only;
  std::vector<double> rates = {200, 1000};
  bool list = false;
  for (int i = 1; i < argc; i++) {
    std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "modicas-experiments: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    } else if (a == "--out") {
      out_dir = next();
    } else if (a == "--only") {
      only = next();
    } else if (a == "--rates") {
      rates.clear();
      std::stringstream ss(next());
      std::string r;
      while (std::getline(ss, r, ',')) {
        char *end;
        double v = std::strtod(r.c_str(), &end);
        if (*end || v < 10 || v > 10000) {
          std::fprintf(stderr, "modicas-experiments: bad rate '%s'\n", r.c_str());
          return 2;
        }
        rates.push_back(v);
      }
    } else if (a == "--dls-thesis") {
      if (std::sscanf(next().c_str(), "%lf,%lf", &g_thesis_dls[0], &g_thesis_dls[1]) != 2 ||
          !(g_thesis_dls[0] >= 0) || !(g_thesis_dls[1] > 0)) {
        std::fprintf(stderr, "modicas-experiments: --dls-thesis needs L0,WT (>= 0, > 0)\n");
        return 2;
      }
    } else if (a == "--can") {
      g_can.spec = next();
    } else if (a == "--can-attempts") {
      g_can_attempts = std::atoi(next().c_str());
      if (g_can_attempts < 1 || g_can_attempts > 10) {
        std::fprintf(stderr, "modicas-experiments: --can-attempts needs 1..10\n");
        return 2;
      }
    } else if (a == "--pa10-sim") {
      g_can.pa10_sim = next();
    } else if (a == "--list") {
      list = true;
    } else {
      std::fprintf(stderr, "modicas-experiments: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  std::string err;
  json setup;
  std::vector<Experiment> all = build_experiments(&err, &setup);
  if (!err.empty()) {
    std::fprintf(stderr, "modicas-experiments: %s\n", err.c_str());
    return 1;
  }
  std::vector<const Experiment *> xs;
  for (const auto &e : all)
    if (only.empty()) {
      xs.push_back(&e);
    } else {
      std::stringstream ss(only);
      std::string o;
      while (std::getline(ss, o, ','))
        if (o.size() > 1 && o[0] == '=' ? e.name == o.substr(1)
                                        : !o.empty() && (e.name.find(o) != std::string::npos ||
                                                         e.section.find(o) != std::string::npos ||
                                                         e.variant.find(o) != std::string::npos)) {
          xs.push_back(&e);
          break;
        }
    }
  if (list) {
    for (const auto *e : xs) std::printf("%-22s %-8s %-12s %s\n", e->name.c_str(), e->section.c_str(), e->variant.c_str(), e->gvf.c_str());
    return 0;
  }
  if (xs.empty()) {
    std::fprintf(stderr, "modicas-experiments: no experiment matches '%s'\n", only.c_str());
    return 2;
  }
  mkdirs(out_dir);
  std::string key_suffix;
  if (!g_can.spec.empty()) {
    key_suffix = "_canfd";
    g_can.dir = out_dir;
    if (g_can.pa10_sim.empty()) {
      char self[4096];
      ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
      std::string d = n > 0 ? std::string(self, (size_t)n) : std::string(argv[0]);
      g_can.pa10_sim = d.substr(0, d.rfind('/') + 1) + "pa10-sim";
    }
  }
  auto rate_key = [&](double rate) {
    if (rate == 1000) return "at_1khz" + key_suffix;
    return fmt("at_%dhz", (int)rate) + key_suffix;
  };
  json results, kd, runs = json::array();
  int total = (int)(xs.size() * rates.size()), idx = 0, failures = 0;
  auto t_all = std::chrono::steady_clock::now();
  struct Row {
    std::string name, sec, var;
    double rate;
    Metrics m;
    std::string err;
  };
  std::vector<Row> rows;
  for (double rate : rates) {
    std::string rdir = fmt("runs/%d", (int)rate);
    mkdirs(out_dir + "/" + rdir);
    json &res = rate == 200 && key_suffix.empty() ? results : results[rate_key(rate)];
    for (const auto *e : xs) {
      idx++;
      std::printf("[%d/%d] %s %-10s %-10s @%d Hz ... ", idx, total, e->section.c_str(), e->variant.c_str(),
                  e->name.c_str(), (int)rate);
      std::fflush(stdout);
      RunOut r = run_one(*e, rate);
      // on the CAN path in a TCG VM on a loaded machine a stall of the VM
      // can trip the heartbeat consumer or outlast a lockstep wait: such a
      // run is not the CAN path's result; it is run again (runs.json keeps why)
      std::vector<std::string> why;
      for (int a = 2; !key_suffix.empty() && !r.clean() && a <= g_can_attempts; a++) {
        why.push_back(r.error.empty() ? fmt("%llu late TPDOs, %llu lockstep waits ran out",
                                            (unsigned long long)r.can.tpdo_late,
                                            (unsigned long long)r.can.lockstep_timeouts)
                                      : r.error);
        std::printf("not clean (%s), attempt %d ... ", why.back().c_str(), a);
        std::fflush(stdout);
        r = run_one(*e, rate);
        r.attempts = a;
      }
      r.failed_attempts = why;
      if (!key_suffix.empty() && r.error.empty() && !r.clean())
        r.error = fmt("not clean: %llu late TPDOs, %llu lockstep waits ran out", (unsigned long long)r.can.tpdo_late,
                      (unsigned long long)r.can.lockstep_timeouts);
      Metrics m = metrics(*e, r);
      std::printf("%.1f s sim, %.2f s wall: e_pos mean %.4f max %.4f mm, e_ori mean %.4f max %.4f deg%s%s\n",
                  r.sim, r.wall, m.mean_pos, m.max_pos, m.mean_ori, m.max_ori, r.error.empty() ? "" : "  ERROR: ",
                  r.error.c_str());
      if (!r.error.empty()) failures++;
      std::string csv = rdir + "/" + e->name + ".csv";
      write_csv(out_dir + "/" + csv, r, rate);
      json wrist = {{"qd4_sign_changes", m.flips4}, {"qd6_sign_changes", m.flips6},
                    {"type_a_cycles", m.type_a}, {"type_b_cycles", m.type_b}, {"t_escape_s", m.t_escape}};
      json mj;
      if (e->table == "table_6_1" || e->table == "table_6_2")
        mj = {{"max_pos_mm", m.max_pos}, {"mean_pos_mm", m.mean_pos}, {"max_ori_deg", m.max_ori}, {"mean_ori_deg", m.mean_ori}};
      else if (e->table == "escape_6_5_2")
        mj = {{"max_pos_mm", m.max_pos}, {"max_ori_deg", m.max_ori}};
      else
        mj = {{"mean_pos_mm", m.mean_pos}, {"mean_ori_deg", m.mean_ori}};
      if (!key_suffix.empty() && !r.error.empty()) {
        // a CAN run that did not finish cleanly is no result (runs.json says why)
      } else if (e->table == "kd_sweep") {
        json &kr = rate == 200 && key_suffix.empty() ? kd : kd[rate_key(rate)];
        kr[e->variant] = {{"mean_pos_mm", m.mean_pos}, {"mean_ori_deg", m.mean_ori},
                          {"max_pos_mm", m.max_pos}, {"max_ori_deg", m.max_ori}};
      } else if (!e->sub.empty()) {
        res[e->table][e->sub][e->variant] = mj;
      } else {
        res[e->table][e->variant] = mj;
      }
      json q0 = json::array();
      for (int i = 0; i < 6; i++) q0.push_back(e->q0[i] / DEG);
      runs.push_back({{"name", e->name}, {"section", e->section}, {"table", e->table}, {"sub", e->sub},
                      {"variant", e->variant}, {"rate_hz", rate}, {"csv", csv}, {"gvf", e->gvf},
                      {"path", g_can.spec.empty() ? "in-process MuJoCo plant" : "CAN " + g_can.spec + ", pa10-sim MuJoCo"},
                      {"q0_deg", q0}, {"tcp", {e->tcp[0] * 1e3, e->tcp[1] * 1e3, e->tcp[2] * 1e3, e->tcp[3] / DEG, e->tcp[4] / DEG, e->tcp[5] / DEG}},
                      {"fixture", e->fixture}, {"t_gvf", e->t_gvf}, {"t_release", r.t_release},
                      {"legs", r.legs}, {"legs_planned", e->hand.legs}, {"stuck_reversals", r.stuck},
                      {"hand_legs", {e->hand.lo, e->hand.hi}},
                      {"sim_s", r.sim}, {"wall_s", r.wall}, {"error", r.error},
                      {"metrics", {{"mean_pos_mm", m.mean_pos}, {"max_pos_mm", m.max_pos}, {"mean_ori_deg", m.mean_ori},
                                   {"max_ori_deg", m.max_ori}, {"travel", m.travel}, {"mean_speed_mm_s", m.v_mean}, {"samples", m.n}}},
                      {"wrist", e->section.rfind("6.5", 0) == 0 ? wrist : json()}});
      if (r.on_can)
        runs.back()["can"] = {{"cycles", r.can.cycles}, {"tx_frames", r.can.tx_frames}, {"rx_frames", r.can.rx_frames},
                              {"tpdo_late", r.can.tpdo_late}, {"lockstep_timeouts", r.can.lockstep_timeouts},
                              {"error_frames", r.can.error_frames}, {"attempts", r.attempts},
                              {"failed_attempts", r.failed_attempts}};
      rows.push_back({e->name, e->section, e->variant, rate, m, r.error});
      // on the CAN path (a slow VM, a run may not finish in time) the tables
      // so far after every run
      if (!key_suffix.empty()) {
        std::ofstream f(out_dir + "/results.json");
        f << results.dump(2) << "\n";
        std::ofstream g(out_dir + "/runs.json");
        g << json{{"runs", runs}}.dump(2) << "\n";
      }
    }
  }
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();
  auto dump = [&](const std::string &name, const json &j) {
    std::ofstream f(out_dir + "/" + name);
    f << j.dump(2) << "\n";
  };
  if (only.empty() || !results.empty()) dump("results.json", results);
  if (!kd.empty()) dump("kd_sweep.json", kd);
  json hand = {{"speed_mm_s", {20, 50}}, {"speed_profile", "35 + 15 sin(2 pi t / 4.1 s) mm/s"},
               {"off_fixture_fraction", HandConst::off_frac}, {"torque_disturbance_nm", HandConst::torque_dist},
               {"tremor_n", HandConst::tremor_amp}, {"tremor_hz", HandConst::tremor_hz},
               {"sensor_noise_n", HandConst::sensor_noise}};
  dump("runs.json", {{"hand", hand}, {"setup", setup}, {"wall_s", wall}, {"runs", runs}});

  std::printf("\n%-22s %-8s %-11s %6s %10s %10s %10s %10s\n", "run", "section", "variant", "Hz", "mean mm", "max mm",
              "mean deg", "max deg");
  for (const auto &r : rows)
    std::printf("%-22s %-8s %-11s %6d %10.4f %10.4f %10.4f %10.4f%s\n", r.name.c_str(), r.sec.c_str(), r.var.c_str(),
                (int)r.rate, r.m.mean_pos, r.m.max_pos, r.m.mean_ori, r.m.max_ori, r.err.empty() ? "" : "  (error)");
  std::printf("\n%d runs in %.1f s wall; results in %s/results.json\n", total, wall, out_dir.c_str());
  return failures ? 1 : 0;
}
