// calibrate_tool.cpp - `modicas calibrate-tool` (calibrate_tool.hpp).
#include "calibrate_tool.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

#include "host_steps.hpp"
#include "target_config.hpp"

extern "C" {
#include "kin/kin_math.h"
#include "proto_text.h"
#include "tool_calib.h"
}

namespace {

constexpr double kDeg = M_PI / 180.0;

struct Sample {
  double t;
  double q[6];
  double w[6];
};

// Pairs each HPL-FTS packet with the TCL-ROB packet of the same cycle
// (called from the DRM's receive thread). The two loops are two instances
// of one keyed topic, and a reader that takes several samples at once gets
// them grouped by instance (all TCL-ROB, then all HPL-FTS): so the joint
// angles of the last cycles are kept by tick, not only the newest.
struct Collector {
  static constexpr int kRobRing = 256;
  std::mutex mu;
  uint64_t rob_tick = UINT64_MAX;
  double rob_t = 0, rob_q[6] = {0};
  uint32_t rob_state = 0, rob_faults = 0;
  bool have_rob = false;
  struct {
    uint64_t tick = UINT64_MAX;
    double q[6] = {0};
  } rob_ring[kRobRing];
  std::deque<Sample> samples;
  uint64_t unpaired = 0;
};

bool field(const modicas_tel *t, const char *name, int n, double *out) {
  int got = 0;
  const double *v = modicas_tel_get(t, name, &got);
  if (!v || got != n) return false;
  for (int i = 0; i < n; i++) out[i] = v[i];
  return true;
}

void on_tel(void *user, const modicas_tel *t) {
  auto *c = static_cast<Collector *>(user);
  double tick = 0, time = 0;
  if (!field(t, "tick", 1, &tick) || !field(t, "t", 1, &time)) return;
  std::lock_guard<std::mutex> lock(c->mu);
  if (t->loop == 0) {
    double q[6], st = 0, faults = 0;
    if (!field(t, "q", 6, q)) return;
    field(t, "state", 1, &st);
    field(t, "faults", 1, &faults);
    c->rob_tick = static_cast<uint64_t>(tick);
    c->rob_t = time;
    std::memcpy(c->rob_q, q, sizeof q);
    c->rob_state = static_cast<uint32_t>(st);
    c->rob_faults = static_cast<uint32_t>(faults);
    c->have_rob = true;
    auto &slot = c->rob_ring[c->rob_tick % Collector::kRobRing];
    slot.tick = c->rob_tick;
    std::memcpy(slot.q, q, sizeof q);
    return;
  }
  Sample s;
  double f[3], m[3];
  if (!field(t, "fs", 3, f) || !field(t, "ms", 3, m)) return;
  const uint64_t ftick = static_cast<uint64_t>(tick);
  const auto &slot = c->rob_ring[ftick % Collector::kRobRing];
  if (slot.tick != ftick) {
    c->unpaired++;
    return;
  }
  s.t = time;
  std::memcpy(s.q, slot.q, sizeof s.q);
  for (int i = 0; i < 3; i++) {
    s.w[i] = f[i];
    s.w[3 + i] = m[i];
  }
  c->samples.push_back(s);
}

std::string pose_text(const double q[6], double vmax, double amax) {
  char b[256];
  std::snprintf(b, sizeof b, "PTP %.6f %.6f %.6f %.6f %.6f %.6f vmax=%g amax=%g", q[0] / kDeg, q[1] / kDeg,
                q[2] / kDeg, q[3] / kDeg, q[4] / kDeg, q[5] / kDeg, vmax, amax);
  return b;
}

}  // namespace

static_assert(kToolNameMax == TOOL_CALIB_NAME_LEN - 1, "the tool record's name length");

int calibrate_tool(modicas_client *m, const CalibrateToolOptions &o, CalibrateToolResult *out, std::string *err) {
  TargetConfig cfg;
  target_config_defaults(&cfg);
  if (!o.config.empty() && target_config_load(o.config, &cfg, err) != 0) return MODICAS_E_USAGE;
  // The kinematics as modicasd builds them (runtime_kin_from_config).
  pa10_kin_params kin;
  pa10_kin_params_default(&kin);
  pa10_kin_set_tcp(&kin, cfg.tcp[0], cfg.tcp[1], cfg.tcp[2], cfg.tcp[3], cfg.tcp[4], cfg.tcp[5]);
  char e[512] = "";
  // The sensor frame as HPL-FTS takes it ([fts] sensor_mm / sensor_rpy_deg).
  kin_pose ee_T_sensor;
  kin_pose_from_xyz_rpy(cfg.fts_sensor[0], cfg.fts_sensor[1], cfg.fts_sensor[2], cfg.fts_sensor[3],
                        cfg.fts_sensor[4], cfg.fts_sensor[5], &ee_T_sensor);
  if (!(o.settle_s >= 0) || !(o.collect_s > 0) || !(o.vmax_deg_s > 0) || !(o.amax_deg_s2 > 0)) {
    *err = "settle >= 0, collect > 0, vmax > 0 and amax > 0 are required";
    return MODICAS_E_USAGE;
  }

  int rc = host_bring_up(m, true, err);
  if (rc != MODICAS_OK) return rc;

  // Home: the given pose (moved to first) or where the arm stands.
  double home[6];
  modicas_result res;
  if (!o.home_deg.empty()) {
    for (int i = 0; i < 6; i++) home[i] = o.home_deg[static_cast<size_t>(i)] * kDeg;
    if ((rc = host_send_text(m, pose_text(home, o.vmax_deg_s, o.amax_deg_s2) + " wait", true, o.timeout_s, nullptr,
                        err)) != MODICAS_OK)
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

  tool_calib_plan plan;
  int st = tool_calib_plan_default(&plan, &kin, &ee_T_sensor, home, cfg.q_min, cfg.q_max, cfg.joint_margin);
  if (st != TOOL_CALIB_OK) {
    *err = std::string("calibration poses around this home: ") + tool_calib_strerror(st) +
           " (move the arm so that the wrist can turn, or give --home)";
    return MODICAS_E_USAGE;
  }
  plan.settle_s = o.settle_s;
  plan.collect_s = o.collect_s;
  tool_calib_run run;
  tool_calib_run_begin(&run, &plan);

  Collector col;
  if ((rc = modicas_drm_start(m, 1, 1000, on_tel, &col, e, sizeof e)) != MODICAS_OK) {
    *err = e;
    return rc;
  }
  const double wall0 = modicas_now();
  double t_begin = NAN;
  int last_pose = -1;
  while (run.phase != TOOL_CALIB_DONE && run.phase != TOOL_CALIB_FAILED) {
    if (o.cancelled && o.cancelled()) {
      *err = "stopped";
      modicas_drm_stop(m);
      return MODICAS_E_TASK;
    }
    if (modicas_now() - wall0 > o.timeout_s) {
      *err = "calibration did not finish within the timeout";
      modicas_drm_stop(m);
      return MODICAS_E_TIMEOUT;
    }
    if (run.phase == TOOL_CALIB_MOVE) {
      const double *target = tool_calib_run_target(&run);
      if (o.verbose) std::fprintf(stderr, "modicas calibrate-tool: pose %d/%d\n", run.pose + 1, plan.n_poses);
      if (o.progress) o.progress(run.pose, plan.n_poses);
      rc = host_send_text(m, pose_text(target, o.vmax_deg_s, o.amax_deg_s2) + " wait", true, o.timeout_s, nullptr, err);
      if (rc != MODICAS_OK) {
        modicas_drm_stop(m);
        return rc;
      }
      // The TCL-ROB packet of a cycle after TSK-DONE: its time is "arrived".
      double t_arrived = NAN;
      for (int k = 0; k < 2000 && std::isnan(t_arrived); k++) {
        {
          std::lock_guard<std::mutex> lock(col.mu);
          col.samples.clear();  // taken while moving
          if (col.have_rob) t_arrived = col.rob_t;
        }
        if (std::isnan(t_arrived)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      if (std::isnan(t_arrived)) {
        *err = "no telemetry from the target (is it publishing TEL_ROB?)";
        modicas_drm_stop(m);
        return MODICAS_E_TIMEOUT;
      }
      if (std::isnan(t_begin)) t_begin = t_arrived;
      tool_calib_run_arrived(&run, t_arrived);
      last_pose = run.pose;
      continue;
    }
    std::deque<Sample> batch;
    uint32_t faults = 0;
    {
      std::lock_guard<std::mutex> lock(col.mu);
      batch.swap(col.samples);
      faults = col.rob_faults;
    }
    if (faults != 0) {
      *err = "a fault was latched on the target during the calibration";
      modicas_drm_stop(m);
      return MODICAS_E_TASK;
    }
    for (const Sample &s : batch) {
      if (run.phase != TOOL_CALIB_SETTLE && run.phase != TOOL_CALIB_COLLECT) break;
      if (tool_calib_run_sample(&run, s.t, s.q, s.w) != TOOL_CALIB_OK) break;
      out->target_time_s = s.t - t_begin;
    }
    if (batch.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  (void)last_pose;
  modicas_drm_stop(m);
  if (run.phase == TOOL_CALIB_FAILED) {
    *err = std::string("calibration failed: ") + tool_calib_strerror(run.status);
    return MODICAS_E_TASK;
  }
  tool_calib_result solved{};
  st = tool_calib_run_finish(&run, &solved);
  if (st != TOOL_CALIB_OK) {
    *err = std::string("calibration failed: ") + tool_calib_strerror(st);
    return MODICAS_E_TASK;
  }
  out->poses = plan.n_poses;
  if (o.progress) o.progress(plan.n_poses, plan.n_poses);
  tool_calib_tool tool{};
  tool_calib_to_tool(&solved, &plan.ee_T_sensor, o.name.c_str(), &tool);
  char quality[512], text[2048];
  if (tool_calib_format_quality(&solved, out->poses, quality, sizeof quality) != 0 ||
      tool_calib_format_tool(&tool, quality, text, sizeof text) != 0) {
    *err = "the tool record does not fit its buffer";
    return MODICAS_E_USAGE;
  }
  out->record = text;
  out->mass = tool.mass;
  std::memcpy(out->com, tool.com, sizeof out->com);
  std::memcpy(out->bias, solved.bias, sizeof out->bias);
  out->sd_mass = solved.sd_mass;
  std::memcpy(out->sd_com, solved.sd_com, sizeof out->sd_com);
  out->rms_force = solved.rms_force;
  out->rms_torque = solved.rms_torque;
  out->samples = solved.n;
  // Back home, so that the arm ends where it started.
  rc = host_send_text(m, pose_text(home, o.vmax_deg_s, o.amax_deg_s2) + " wait", true, o.timeout_s, nullptr, err);
  return rc;
}
