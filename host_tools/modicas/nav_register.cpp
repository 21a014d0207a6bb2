// nav_register.cpp - `modicas calibrate-nav`, `modicas register-patient`
// (nav_register.hpp).
#include "nav_register.hpp"

#include "host_steps.hpp"

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "target_config.hpp"

extern "C" {
#include "kin/kin_math.h"
#include "kin/pa10_kin.h"
#include "proto_text.h"
}

using navreg::Pose;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr uint16_t kLoopRob = 0, kLoopNav = 2;
constexpr double kNoNavWall = 3.0;  // [s] wall time without any TEL_NAV packet: none configured
constexpr unsigned kValid = 1u;  // HAL_NAV_B_VALID (hal.h; the TEL_NAV status bits)

struct NavFrame {
  double t = 0;
  unsigned status[3] = {0, 0, 0};
  Pose body[3];  // robot, patient, pointer (hal_nav_index), camera frame
};

struct RobSample {
  double t = 0;
  double q[6] = {0};
};

// TEL_ROB and TEL_NAV from the DRM's receive thread.
struct Collector {
  std::mutex mu;
  std::deque<NavFrame> nav;
  std::deque<RobSample> rob;
  double rob_t = NAN;
  uint32_t faults = 0;
  uint64_t nav_packets = 0;
};

bool field(const modicas_tel *t, const char *name, int n, double *out) {
  int got = 0;
  const double *v = modicas_tel_get(t, name, &got);
  if (!v || got != n) return false;
  for (int i = 0; i < n; i++) out[i] = v[i];
  return true;
}

Pose pose_of(const double p[3], const double q[4]) {
  return Pose(navreg::quat_to_rot(q[0], q[1], q[2], q[3]), Eigen::Vector3d(p[0], p[1], p[2]));
}

void on_tel(void *user, const modicas_tel *t) {
  auto *c = static_cast<Collector *>(user);
  double time = 0;
  if (!field(t, "t", 1, &time)) return;
  std::lock_guard<std::mutex> lock(c->mu);
  if (t->loop == kLoopRob) {
    RobSample s;
    s.t = time;
    double faults = 0;
    if (!field(t, "q", 6, s.q)) return;
    if (field(t, "faults", 1, &faults)) c->faults = static_cast<uint32_t>(faults);
    c->rob_t = time;
    c->rob.push_back(s);
    if (c->rob.size() > 20000) c->rob.pop_front();
    return;
  }
  if (t->loop != kLoopNav) return;
  NavFrame f;
  f.t = time;
  double st[3], p[3][3], q[3][4];
  if (!field(t, "status", 3, st) || !field(t, "robot_p", 3, p[0]) || !field(t, "robot_q", 4, q[0]) ||
      !field(t, "patient_p", 3, p[1]) || !field(t, "patient_q", 4, q[1]) || !field(t, "pointer_p", 3, p[2]) ||
      !field(t, "pointer_q", 4, q[2]))
    return;
  for (int i = 0; i < 3; i++) {
    f.status[i] = static_cast<unsigned>(st[i]);
    if (f.status[i] & kValid) f.body[i] = pose_of(p[i], q[i]);
  }
  c->nav_packets++;
  c->nav.push_back(f);
  if (c->nav.size() > 2000) c->nav.pop_front();
}

std::string pose_text(const double q[6], double vmax, double amax) {
  char b[256];
  std::snprintf(b, sizeof b, "PTP %.6f %.6f %.6f %.6f %.6f %.6f vmax=%g amax=%g wait", q[0] / kDeg, q[1] / kDeg,
                q[2] / kDeg, q[3] / kDeg, q[4] / kDeg, q[5] / kDeg, vmax, amax);
  return b;
}

double halton(int index, int base) {
  double f = 1.0, r = 0.0;
  for (int i = index; i > 0; i /= base) {
    f /= base;
    r += f * (i % base);
  }
  return r;
}

// Waits (wall time `timeout_s`) for `frames` camera frames after target
// time t_from in which every body of `need` (bit per hal_nav_index) is
// valid; returns them. Frames that lack a body are not counted.
bool collect_frames(Collector &col, double t_from, unsigned need, int frames, double timeout_s,
                    std::vector<NavFrame> *got, double *t_last) {
  got->clear();
  const double wall0 = modicas_now();
  while (static_cast<int>(got->size()) < frames) {
    if (modicas_now() - wall0 > timeout_s) return false;
    std::deque<NavFrame> batch;
    {
      std::lock_guard<std::mutex> lock(col.mu);
      // No TEL_NAV packet at all for 3 s: no navigation system on the target.
      if (col.nav_packets == 0 && modicas_now() - wall0 > kNoNavWall) return false;
      batch.swap(col.nav);
    }
    for (const NavFrame &f : batch) {
      if (f.t < t_from) continue;
      bool ok = true;
      for (int b = 0; b < 3; b++)
        if ((need & (1u << b)) && !(f.status[b] & kValid)) ok = false;
      if (ok && static_cast<int>(got->size()) < frames) {
        got->push_back(f);
        *t_last = f.t;
      }
    }
    if (batch.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

// The target time now: the newest TCL-ROB packet's.
bool target_now(Collector &col, double *t) {
  for (int k = 0; k < 2000; k++) {
    {
      std::lock_guard<std::mutex> lock(col.mu);
      if (!std::isnan(col.rob_t)) {
        *t = col.rob_t;
        return true;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// Waits until the target's time has passed t (wall timeout 30 s).
bool wait_target_time(Collector &col, double t) {
  const double wall0 = modicas_now();
  while (modicas_now() - wall0 < 30.0) {
    {
      std::lock_guard<std::mutex> lock(col.mu);
      if (!std::isnan(col.rob_t) && col.rob_t >= t) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

struct DrmGuard {
  modicas_client *m;
  ~DrmGuard() { modicas_drm_stop(m); }
};

}  // namespace

// ---- calibrate-nav ------------------------------------------------------------------------

int calibrate_nav(modicas_client *m, const CalibrateNavOptions &o, CalibrateNavResult *out, std::string *err) {
  TargetConfig cfg;
  target_config_defaults(&cfg);
  if (!o.config.empty() && target_config_load(o.config, &cfg, err) != 0) return MODICAS_E_USAGE;
  if (o.check < 1 || o.poses - o.check < 3) {
    *err = "--poses N --check K needs K >= 1 and N - K >= 3 (hand-eye calibration needs 3 poses at least)";
    return MODICAS_E_USAGE;
  }
  if (!(o.settle_s >= 0) || o.frames < 1 || !(o.vmax_deg_s > 0) || !(o.amax_deg_s2 > 0)) {
    *err = "settle >= 0, frames >= 1, vmax > 0 and amax > 0 are required";
    return MODICAS_E_USAGE;
  }
  pa10_kin_params kin;
  pa10_kin_params_default(&kin);  // the flange frame (T06) does not depend on the TCP

  int rc = host_bring_up(m, true, err);
  if (rc != MODICAS_OK) return rc;
  double home[6];
  modicas_result res;
  if (!o.home_deg.empty()) {
    for (int i = 0; i < 6; i++) home[i] = o.home_deg[static_cast<size_t>(i)] * kDeg;
    if ((rc = host_send_text(m, pose_text(home, o.vmax_deg_s, o.amax_deg_s2), true, o.timeout_s, nullptr, err)) !=
        MODICAS_OK)
      return rc;
  }
  if ((rc = host_send_text(m, "GET joints", false, 5.0, &res, err)) != MODICAS_OK) return rc;
  int n = 0;
  const double *q_now = modicas_reply_get(&res, "q", &n);
  if (!q_now || n != 6) {
    *err = "GET joints: no joint vector in the reply";
    return MODICAS_E_MDL;
  }
  if (o.home_deg.empty()) std::memcpy(home, q_now, sizeof home);

  // The plan: home plus Halton-spread offsets, inside the joint limits.
  static const double span_deg[6] = {10, 8, 8, 30, 25, 40};
  static const int base[6] = {2, 3, 5, 7, 11, 13};
  std::vector<std::array<double, 6>> plan;
  for (int k = 0; k < o.poses; k++) {
    std::array<double, 6> q;
    for (int j = 0; j < 6; j++) {
      double v = home[j] + (2.0 * halton(k + 1, base[j]) - 1.0) * span_deg[j] * kDeg;
      const double lo = cfg.q_min[j] + cfg.joint_margin + 1e-3, hi = cfg.q_max[j] - cfg.joint_margin - 1e-3;
      q[static_cast<size_t>(j)] = std::min(std::max(v, lo), hi);
    }
    plan.push_back(q);
  }

  Collector col;
  char e[512] = "";
  if ((rc = modicas_drm_start(m, 1, 1000, on_tel, &col, e, sizeof e)) != MODICAS_OK) {
    *err = e;
    return rc;
  }
  DrmGuard guard{m};
  std::vector<Pose> A, B;
  const double wall0 = modicas_now();
  double t_begin = NAN, t_end = NAN;
  out->planned = o.poses;
  for (int k = 0; k < o.poses; k++) {
    if (modicas_now() - wall0 > o.timeout_s) {
      *err = "calibration did not finish within the timeout";
      return MODICAS_E_TIMEOUT;
    }
    if (o.verbose) std::fprintf(stderr, "modicas calibrate-nav: pose %d/%d\n", k + 1, o.poses);
    if ((rc = host_send_text(m, pose_text(plan[static_cast<size_t>(k)].data(), o.vmax_deg_s, o.amax_deg_s2), true,
                        o.timeout_s, nullptr, err)) != MODICAS_OK)
      return rc;
    double t_arrived = NAN;
    if (!target_now(col, &t_arrived)) {
      *err = "no telemetry from the target (is it publishing TEL_ROB?)";
      return MODICAS_E_TIMEOUT;
    }
    if (std::isnan(t_begin)) t_begin = t_arrived;
    std::vector<NavFrame> frames;
    double t_last = t_arrived;
    if (!collect_frames(col, t_arrived + o.settle_s, 1u << 0, o.frames, o.pose_timeout_s, &frames, &t_last)) {
      std::lock_guard<std::mutex> lock(col.mu);
      if (col.nav_packets == 0) {
        *err = "no navigation telemetry (TEL_NAV) from the target: is a navigation system configured (--nav)?";
        return MODICAS_E_TIMEOUT;
      }
      if (o.verbose) std::fprintf(stderr, "modicas calibrate-nav: pose %d: the robot's RB not seen, skipped\n", k + 1);
      out->skipped++;
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(col.mu);
      if (col.faults != 0) {
        *err = "a fault was latched on the target during the calibration";
        return MODICAS_E_TASK;
      }
    }
    std::vector<Pose> bs;
    for (const NavFrame &f : frames) bs.push_back(f.body[0]);
    const Pose b = navreg::pose_mean(bs);
    // The joint angles over the same window (the arm stands still).
    double q[6] = {0, 0, 0, 0, 0, 0};
    int nq = 0;
    {
      std::lock_guard<std::mutex> lock(col.mu);
      for (const RobSample &s : col.rob)
        if (s.t >= frames.front().t && s.t <= t_last) {
          for (int j = 0; j < 6; j++) q[j] += s.q[j];
          nq++;
        }
      if (nq == 0 && !col.rob.empty()) {
        std::memcpy(q, col.rob.back().q, sizeof q);
        nq = 1;
      }
      col.rob.clear();
    }
    for (int j = 0; j < 6; j++) q[j] /= nq;
    pa10_fk fk;
    if (pa10_fk_compute(&kin, q, &fk) != KIN_OK) {
      *err = "the joint angles of TCL-ROB are not finite";
      return MODICAS_E_TASK;
    }
    Pose a;
    for (int i = 0; i < 3; i++) {
      for (int j = 0; j < 3; j++) a.R(i, j) = fk.base_T_ee.R.m[i][j];
      a.t(i) = fk.base_T_ee.p.v[i];
    }
    A.push_back(a);
    B.push_back(b);
    t_end = t_last;
  }
  const int usable = static_cast<int>(A.size());
  if (usable - o.check < 3) {
    *err = "only " + std::to_string(usable) + " of " + std::to_string(o.poses) +
           " poses saw the robot's RB; the solution needs 3 and the check " + std::to_string(o.check) +
           " (aim the camera at the arm, or give another --home)";
    return MODICAS_E_TASK;
  }
  std::vector<Pose> As(A.begin(), A.end() - o.check), Bs(B.begin(), B.end() - o.check);
  std::vector<Pose> Ah(A.end() - o.check, A.end()), Bh(B.end() - o.check, B.end());
  navreg::HandEyeSolution pm, tl;
  std::string why;
  int st = navreg::hand_eye_park_martin(As, Bs, {}, &pm, &why);
  if (st != navreg::NAVREG_OK) {
    *err = "hand-eye calibration: " + why;
    return MODICAS_E_TASK;
  }
  if (navreg::hand_eye_tsai_lenz(As, Bs, {}, &tl, &why) != navreg::NAVREG_OK) {
    *err = "hand-eye calibration (Tsai-Lenz cross-check): " + why;
    return MODICAS_E_TASK;
  }
  navreg::hand_eye_residuals(pm.X, pm.Y, As, Bs, &out->fit, &why);
  navreg::hand_eye_residuals(pm.X, pm.Y, Ah, Bh, &out->check, &why);
  double dp = 0, da = 0;
  navreg::pose_diff(pm.X, tl.X, &dp, &da);

  navreg::RobotRegistration &r = out->reg;
  r.base_T_cam = pm.Y;
  r.flange_T_marker = pm.X;
  r.method = "park-martin";
  r.poses = static_cast<int>(As.size());
  r.residual_mm = out->fit.rms_pos * 1e3;
  r.residual_deg = out->fit.rms_ang / kDeg;
  r.check_poses = o.check;
  r.check_mm = out->check.rms_pos * 1e3;
  r.check_deg = out->check.rms_ang / kDeg;
  r.cross_check_mm = dp * 1e3;
  r.cross_check_deg = da / kDeg;
  r.date = navreg::utc_now_iso8601();
  out->motions = pm.motions;
  out->axis_spread = pm.axis_spread;
  out->target_time_s = std::isnan(t_end) ? 0 : t_end - t_begin;
  out->section = navreg::format_robot_section(r);
  // Back home.
  return host_send_text(m, pose_text(home, o.vmax_deg_s, o.amax_deg_s2), true, o.timeout_s, nullptr, err);
}

// ---- register-patient -----------------------------------------------------------------------

int read_points_file(const std::string &path, std::vector<Fiducial> *out, std::string *err) {
  std::ifstream f(path);
  if (!f) {
    *err = path + ": cannot open: " + std::strerror(errno);
    return -1;
  }
  std::vector<Fiducial> pts;
  std::string line;
  for (int no = 1; std::getline(f, line); no++) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream ss(line);
    Fiducial fd;
    if (!(ss >> fd.name)) continue;  // blank
    double x, y, z;
    const std::string where = path + ":" + std::to_string(no) + ": ";
    if (!(ss >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      *err = where + "expected NAME X Y Z (mm, image frame)";
      return -1;
    }
    fd.image = Eigen::Vector3d(x, y, z) * 1e-3;
    std::string at;
    if (ss >> at) {
      double wx, wy, wz;
      if (at != "@" || !(ss >> wx >> wy >> wz) || !std::isfinite(wx) || !std::isfinite(wy) || !std::isfinite(wz)) {
        *err = where + "after X Y Z only '@ WX WY WZ' (mm, the plant's world frame) may follow";
        return -1;
      }
      fd.has_world = true;
      fd.world = Eigen::Vector3d(wx, wy, wz) * 1e-3;
      std::string rest;
      if (ss >> rest) {
        *err = where + "unexpected '" + rest + "' after the world position";
        return -1;
      }
    }
    for (const Fiducial &o : pts)
      if (o.name == fd.name) {
        *err = where + "fiducial '" + fd.name + "' given twice";
        return -1;
      }
    pts.push_back(fd);
  }
  if (pts.empty()) {
    *err = path + ": no fiducials";
    return -1;
  }
  *out = pts;
  return 0;
}

int register_patient(modicas_client *m, const RegisterPatientOptions &o, RegisterPatientResult *out,
                     std::string *err) {
  std::vector<Fiducial> fids;
  if (read_points_file(o.points_file, &fids, err) != 0) return MODICAS_E_USAGE;
  if (fids.size() < 3) {
    *err = o.points_file + ": " + std::to_string(fids.size()) +
           " fiducials; paired-point registration needs at least 3 (4 or more recommended)";
    return MODICAS_E_USAGE;
  }
  if (o.sim_touch)
    for (const Fiducial &f : fids)
      if (!f.has_world) {
        *err = o.points_file + ": fiducial '" + f.name + "' has no '@ WX WY WZ' world position for --sim-touch";
        return MODICAS_E_USAGE;
      }
  if (!o.sim_touch && !o.in) {
    *err = "no input to wait for Enter on";
    return MODICAS_E_USAGE;
  }
  int rc = host_bring_up(m, false, err);
  if (rc != MODICAS_OK) return rc;
  Collector col;
  char e[512] = "";
  if ((rc = modicas_drm_start(m, 1, 1000, on_tel, &col, e, sizeof e)) != MODICAS_OK) {
    *err = e;
    return rc;
  }
  DrmGuard guard{m};
  std::vector<Eigen::Vector3d> P, Q;
  const double wall0 = modicas_now();
  for (const Fiducial &fd : fids) {
    if (modicas_now() - wall0 > o.timeout_s) {
      *err = "registration did not finish within the timeout";
      return MODICAS_E_TIMEOUT;
    }
    double t_from = NAN;
    if (o.sim_touch) {
      char line[256];
      // The tip on the fiducial, the shaft upright (the pointer's +z up):
      // SET pointer X Y Z ROLL PITCH YAW (mm, deg, base frame; docs/scenario.md).
      std::snprintf(line, sizeof line, "SET pointer %.6f %.6f %.6f 0 0 0", fd.world.x() * 1e3, fd.world.y() * 1e3,
                    fd.world.z() * 1e3);
      if ((rc = host_send_text(m, line, false, 5.0, nullptr, err)) != MODICAS_OK) return rc;
      double t_now = NAN;
      if (!target_now(col, &t_now)) {
        *err = "no telemetry from the target (is it publishing TEL_ROB?)";
        return MODICAS_E_TIMEOUT;
      }
      t_from = t_now + o.settle_s;
      wait_target_time(col, t_from);
    } else {
      std::fprintf(stderr, "touch fiducial %s (%.1f %.1f %.1f mm) with the pointer and press Enter\n", fd.name.c_str(),
                   fd.image.x() * 1e3, fd.image.y() * 1e3, fd.image.z() * 1e3);
      std::string dummy;
      if (!std::getline(*o.in, dummy)) {
        *err = "input ended before every fiducial was touched";
        return MODICAS_E_USAGE;
      }
      if (!target_now(col, &t_from)) {
        *err = "no telemetry from the target (is it publishing TEL_ROB?)";
        return MODICAS_E_TIMEOUT;
      }
    }
    std::vector<NavFrame> frames;
    double t_last = 0;
    if (!collect_frames(col, t_from, (1u << 1) | (1u << 2), o.frames, o.point_timeout_s, &frames, &t_last)) {
      std::lock_guard<std::mutex> lock(col.mu);
      *err = col.nav_packets == 0
                 ? "no navigation telemetry (TEL_NAV) from the target: is a navigation system configured (--nav)?"
                 : "fiducial " + fd.name + ": the pointer and the patient's RB were not both seen in " +
                       std::to_string(o.frames) + " frames";
      return col.nav_packets == 0 ? MODICAS_E_TIMEOUT : MODICAS_E_TASK;
    }
    Eigen::Vector3d tip = Eigen::Vector3d::Zero();
    for (const NavFrame &f : frames) tip += f.body[1].inverse() * (f.body[2] * o.tip_offset);
    tip /= static_cast<double>(frames.size());
    if (o.verbose)
      std::fprintf(stderr, "modicas register-patient: %s at %.2f %.2f %.2f mm in the patient RB's frame\n",
                   fd.name.c_str(), tip.x() * 1e3, tip.y() * 1e3, tip.z() * 1e3);
    P.push_back(fd.image);
    Q.push_back(tip);
    out->names.push_back(fd.name);
  }
  navreg::PairedPointSolution arun, horn;
  std::string why;
  if (navreg::paired_point_solve(navreg::PairedPointMethod::Arun, P, Q, {}, &arun, &why) != navreg::NAVREG_OK ||
      navreg::paired_point_solve(navreg::PairedPointMethod::Horn, P, Q, {}, &horn, &why) != navreg::NAVREG_OK) {
    *err = "paired-point registration: " + why;
    return MODICAS_E_TASK;
  }
  double dp = 0, da = 0;
  navreg::pose_diff(arun.T, horn.T, &dp, &da);
  out->horn_diff_mm = dp * 1e3;
  out->horn_diff_deg = da / kDeg;
  for (double r : arun.residuals) out->residual_mm.push_back(r * 1e3);
  // Leave one out: the error at a fiducial the solution did not use (a TRE
  // estimate at the fiducials).
  for (size_t i = 0; i < P.size(); i++) {
    std::vector<Eigen::Vector3d> p, q;
    for (size_t j = 0; j < P.size(); j++)
      if (j != i) {
        p.push_back(P[j]);
        q.push_back(Q[j]);
      }
    navreg::PairedPointSolution s;
    std::vector<double> tre;
    if (navreg::paired_point_solve(navreg::PairedPointMethod::Arun, p, q, {}, &s, nullptr) == navreg::NAVREG_OK &&
        navreg::paired_point_tre(s.T, {P[i]}, {Q[i]}, &tre, nullptr) == navreg::NAVREG_OK)
      out->loo_mm.push_back(tre[0] * 1e3);
    else
      out->loo_mm.push_back(NAN);
  }
  navreg::PatientRegistration &r = out->reg;
  r.marker_T_image = arun.T;
  r.method = "arun";
  r.fiducials = arun.n;
  r.fre_mm = arun.fre * 1e3;
  r.max_mm = arun.max_residual * 1e3;
  r.date = navreg::utc_now_iso8601();
  out->section = navreg::format_patient_section(r);
  return MODICAS_OK;
}
