// TRK (patient tracking, thesis 4.5.6) end to end on the MuJoCo plant: the
// plant's camera sees the patient's rigid body, HPL-NAV reads it, TCL-ROB's
// TRK sub-state keeps the tool-patient relation. The registration (robot
// base to camera) is the camera site's true pose, read from the model with
// MuJoCo itself (the oracle); the checks are on the telemetry.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "runtime_harness.hpp"

extern "C" {
#include "proto_text.h"
}

using namespace modicas_test;

namespace {

const char *const kModelPath = MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml";

// base_T_cam: the site "nav_camera" in the world frame (= the PA10 base).
bool cameraPose(kin_pose *out) {
  char err[512] = "";
  mjModel *m = mj_loadXML(kModelPath, nullptr, err, sizeof err);
  if (!m) return false;
  mjData *d = mj_makeData(m);
  mj_kinematics(m, d);
  int id = mj_name2id(m, mjOBJ_SITE, "nav_camera");
  bool ok = id >= 0;
  if (ok) {
    for (int r = 0; r < 3; r++) {
      for (int c = 0; c < 3; c++) out->R.m[r][c] = d->site_xmat[9 * id + 3 * r + c];
      out->p.v[r] = d->site_xpos[3 * id + r];
    }
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  return ok;
}

// flange_T_marker: the site "tool_marker" in the site "flange" (q = 0), so
// that the encoder/camera redundancy check (nav_check.h) sees a true registration.
bool markerPose(kin_pose *out) {
  char err[512] = "";
  mjModel *m = mj_loadXML(kModelPath, nullptr, err, sizeof err);
  if (!m) return false;
  mjData *d = mj_makeData(m);
  mj_kinematics(m, d);
  int f = mj_name2id(m, mjOBJ_SITE, "flange"), k = mj_name2id(m, mjOBJ_SITE, "tool_marker");
  bool ok = f >= 0 && k >= 0;
  if (ok) {
    using M = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    M Rf(d->site_xmat + 9 * f), Rk(d->site_xmat + 9 * k);
    Eigen::Vector3d pf(d->site_xpos + 3 * f), pk(d->site_xpos + 3 * k);
    M R = Rf.transpose() * Rk;
    Eigen::Vector3d p = Rf.transpose() * (pk - pf);
    for (int r = 0; r < 3; r++) {
      for (int c = 0; c < 3; c++) out->R.m[r][c] = R(r, c);
      out->p.v[r] = p(r);
    }
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  return ok;
}

std::function<void(modicas_runtime &)> registered() {
  return [](modicas_runtime &rt) {
    ASSERT_TRUE(cameraPose(&rt.nav_reg.base_T_cam));
    ASSERT_TRUE(markerPose(&rt.nav_reg.flange_T_marker));
    rt.nav_reg.has_robot = 1;
  };
}

Eigen::Vector3d tcp(const telemetry_sample &s) { return {s.tcp_p[0], s.tcp_p[1], s.tcp_p[2]}; }

const char *kStart = "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 0 30 90 0 60 0 wait\n";

}  // namespace

TEST(RuntimeTrk, AStillPatientIsHeldAndStopEndsTheTask) {
  // the camera without noise: the controller's own drift (the noise's
  // effect is TheToolFollowsABreathingPatient's)
  RunResult r = runScenario("mujoco", std::string(kStart) + "done+0.3 TRK wait\n+2.0 STOP\n+0.5 EXIT\n",
                            [](modicas_config &c) { c.nav_noise_sigma = 0.0; }, 0.0, registered());
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;
  const uint32_t trk_seq = 5;
  ASSERT_TRUE(r.has(trk_seq, ACK_CMD_DONE)) << "TRK was not taken";
  // STOP ends the waited task (TSK-DONE, superseded "stopped (STOP)")
  const ack *done = r.find(trk_seq, ACK_TSK_DONE);
  ASSERT_NE(done, nullptr);
  EXPECT_EQ(done->code, ERR_SUPERSEDED) << done->reason;
  // while in TRK the tool stays where it was (the patient does not move)
  int n = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  double drift = 0;
  for (const auto &s : r.tel) {
    if (s.substate != ROB_TRK) continue;
    if (n++ == 0) first = tcp(s);
    drift = std::max(drift, (tcp(s) - first).norm());
  }
  EXPECT_GT(n, 1500) << "TRK did not run for the 2 s";
  EXPECT_LT(drift, 0.1e-3) << "the tool drifted by " << drift * 1e3 << " mm";
  std::printf("TRK on a still patient: %d cycles, drift %.4f mm\n", n, drift * 1e3);
}

TEST(RuntimeTrk, RefusedWithoutANavigationLoopAndWithoutARegistration) {
  // HPL-NAV off in the configuration
  RunResult r = runScenario(
      "mujoco", std::string(kStart) + "done+0.1 TRK\n+0.2 EXIT\n",
      [](modicas_config &c) { c.loop_nav = 0; }, 0.0, registered());
  ASSERT_EQ(r.error, "");
  const ack *f = r.find(5, ACK_CMD_FAIL);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->code, ERR_NOT_AVAILABLE);
  EXPECT_NE(std::string(f->reason).find("HPL-NAV"), std::string::npos) << f->reason;
  // no registration
  r = runScenario("mujoco", std::string(kStart) + "done+0.1 TRK\n+0.2 EXIT\n");
  ASSERT_EQ(r.error, "");
  f = r.find(5, ACK_CMD_FAIL);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->code, ERR_NOT_AVAILABLE);
  EXPECT_NE(std::string(f->reason).find("registration"), std::string::npos) << f->reason;
  for (const auto &s : r.tel) EXPECT_NE(s.substate, ROB_TRK);
}

TEST(RuntimeTrk, ALostCameraDuringTrackingIsAFaultThatStopsTheArm) {
  RunResult r = runScenario("mujoco",
                            std::string(kStart) +
                                "done+0.3 TRK wait\n+0.5 FAULT nav-silent 100000\n+1.0 EXIT\n",
                            {}, 0.0, registered());
  ASSERT_EQ(r.error, "");
  EXPECT_TRUE(r.faults & FAULT_NAV) << r.fault_reason;
  ASSERT_TRUE(r.has(5, ACK_CMD_DONE));
  // the arm left TRK and stands still at the end
  ASSERT_FALSE(r.tel.empty());
  const auto &last = r.tel.back();
  EXPECT_NE(last.substate, ROB_TRK);
  for (int i = 0; i < 6; i++) EXPECT_NEAR(last.qd_cmd[i], 0.0, 1e-12);
}

TEST(RuntimeTrk, TheTextSyntaxAndTheConfigurationKeys) {
  proto_command c;
  char err[160];
  ASSERT_EQ(proto_text_command("TRK wait", &c, err, sizeof err), 0) << err;
  EXPECT_EQ(c.kind, PROTO_CMD_TRK);
  EXPECT_TRUE(c.wait);
  EXPECT_NE(proto_text_command("TRK 5", &c, err, sizeof err), 0);
  EXPECT_NE(std::string(err).find("unexpected"), std::string::npos) << err;
  modicas_config cfg;
  config_defaults(&cfg);
  ASSERT_EQ(config_load_string(&cfg,
                               "[trk]\nd_max_mm = 12\npatient_v_max_mm_s = 20\nv_max_mm_s = 40\n"
                               "hold_after_ms = 150\ncompensate = 0\nhold_fault_s = 2\n",
                               "t.ini", err, sizeof err),
            0)
      << err;
  EXPECT_DOUBLE_EQ(cfg.trk_d_max, 0.012);
  EXPECT_DOUBLE_EQ(cfg.trk_v_patient_max, 0.020);
  EXPECT_DOUBLE_EQ(cfg.trk_v_max, 0.040);
  EXPECT_DOUBLE_EQ(cfg.trk_hold_after, 0.150);
  EXPECT_EQ(cfg.trk_compensate, 0);
  EXPECT_DOUBLE_EQ(cfg.trk_hold_fault, 2.0);
  EXPECT_EQ(config_validate(&cfg, err, sizeof err), 0) << err;
  EXPECT_NE(config_load_string(&cfg, "[trk]\nd_max_mm = 0\n", "t.ini", err, sizeof err), 0);
  // the filter's ranges keep it stable (beta < 4 - 2 alpha for alpha <= 1, beta <= 1.9)
  EXPECT_NE(config_load_string(&cfg, "[trk]\nfilter_beta = 2\n", "t.ini", err, sizeof err), 0);
}

TEST(RuntimeTrk, APatientTooFarStopsTrackingWithItsReason) {
  // d_max smaller than the camera's noise would ever reach: a 0.5 mm limit
  // with 0.25 mm RMS noise stops at once with the workspace reason
  RunResult r = runScenario(
      "mujoco", std::string(kStart) + "done+0.3 TRK wait\n+2.0 EXIT\n",
      [](modicas_config &c) {
        c.trk_d_max = 0.0005;
        c.trk_v_patient_max = 10.0;
        c.nav_noise_sigma = 0.00025;
      },
      0.0, registered());
  ASSERT_EQ(r.error, "");
  const ack *done = r.find(5, ACK_TSK_DONE);
  ASSERT_NE(done, nullptr);
  EXPECT_EQ(done->code, ERR_WORKSPACE) << done->reason;
  EXPECT_NE(std::string(done->reason).find("farther"), std::string::npos) << done->reason;
  // and the arm ramped to a stand in HOLD
  bool held = false;
  for (const auto &s : r.tel)
    if (s.t > done->tick * 1e-3 + 0.5 && s.substate == ROB_HOLD) held = true;
  EXPECT_TRUE(held);
}

namespace {

// The plant's patient law (docs/plant.md, "Patient"): breathing moves the box
// by n A sin(2 pi f (t - t_b)) along its surface normal n (up, for the
// model's box), a pure translation. A tool that keeps its relation to the
// patient moves by the same displacement: the oracle of the tracking error.
struct BreathRun {
  double rms = 0, max = 0, amp = 0;
  int n = 0;
  uint32_t faults = 0;
};

BreathRun breathing(uint8_t compensate, double latency) {
  const double A = 0.005, f = 0.2, t_b = 1.5, t_end = 11.5;
  RunResult r = runScenario(
      "mujoco",
      std::string(kStart) + "t=1.0 TRK wait\nt=1.5 PATIENT breathe 5 0.2\nt=11.5 STOP\nt=12.0 EXIT\n",
      [&](modicas_config &c) {
        c.nav_latency = latency;
        c.trk_compensate = compensate;
      },
      0.0, registered());
  BreathRun b;
  EXPECT_EQ(r.error, "");
  b.faults = r.faults;
  bool have0 = false;
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  double sum2 = 0;
  for (const auto &s : r.tel) {
    if (s.substate != ROB_TRK) continue;
    if (!have0 && s.t < t_b) {
      p0 = tcp(s);
      have0 = true;
    }
    if (s.t < t_b + 2.0 || s.t > t_end - 0.01) continue;  // after the start transient
    Eigen::Vector3d want = p0 + Eigen::Vector3d(0, 0, A * std::sin(2 * M_PI * f * (s.t - t_b)));
    double e = (tcp(s) - want).norm();
    sum2 += e * e;
    b.max = std::max(b.max, e);
    b.amp = std::max(b.amp, std::abs(tcp(s).z() - p0.z()));
    b.n++;
  }
  b.rms = b.n ? std::sqrt(sum2 / b.n) : 1.0;
  return b;
}

}  // namespace

TEST(RuntimeTrk, TheToolFollowsABreathingPatient) {
  // 5 mm at 0.2 Hz, the camera at 60 Hz with 20 ms latency and its default
  // noise (0.25 mm RMS, docs/plant.md)
  BreathRun comp = breathing(1, 0.020), raw = breathing(0, 0.020);
  std::printf("TRK, breathing 5 mm at 0.2 Hz, 20 ms latency: rms %.4f mm max %.4f mm (tool moved "
              "%.3f mm); without compensation rms %.4f mm max %.4f mm\n",
              comp.rms * 1e3, comp.max * 1e3, comp.amp * 1e3, raw.rms * 1e3, raw.max * 1e3);
  EXPECT_EQ(comp.faults, 0u);
  EXPECT_GT(comp.n, 7000);
  EXPECT_GT(comp.amp, 0.0045) << "the tool did not follow the patient";
  EXPECT_LT(comp.rms, 0.3e-3);
  EXPECT_LT(comp.rms, raw.rms) << "latency compensation did not help";
}

TEST(RuntimeTrk, AnOccludedPatientMarkerHoldsThenIsAFault) {
  RunResult r = runScenario("mujoco",
                            std::string(kStart) +
                                "t=1.0 TRK wait\nt=1.5 PATIENT breathe 5 0.2\n"
                                "t=2.0 FAULT nav-occlude 2\nt=4.0 EXIT\n",
                            {}, 0.0, registered());
  ASSERT_EQ(r.error, "");
  EXPECT_TRUE(r.faults & FAULT_NAV) << r.fault_reason;
  EXPECT_NE(r.fault_reason.find("TRK"), std::string::npos) << r.fault_reason;
  // between the occlusion (+ hold_after) and the fault (+ hold_fault_s) the
  // arm holds: its commanded speeds are zero
  double t_fault = -1;
  for (const auto &s : r.tel)
    if ((s.faults & FAULT_NAV) && t_fault < 0) t_fault = s.t;
  EXPECT_GT(t_fault, 2.0 + 0.1 + 1.0 - 0.05);
  EXPECT_LT(t_fault, 2.0 + 0.1 + 1.0 + 0.1);
  for (const auto &s : r.tel) {
    if (s.t > 2.0 + 0.1 + 0.05 && s.t < t_fault - 0.01 && s.substate == ROB_TRK) {
      for (int i = 0; i < 6; i++) EXPECT_NEAR(s.qd_cmd[i], 0.0, 1e-3) << "t=" << s.t;
    }
  }
}

TEST(RuntimeTrk, ASuddenShiftStopsTheArmInsteadOfChasing) {
  RunResult r = runScenario("mujoco",
                            std::string(kStart) + "t=1.0 TRK wait\nt=1.5 PATIENT shift 0 0 10\nt=3.0 EXIT\n",
                            {}, 0.0, registered());
  ASSERT_EQ(r.error, "");
  const ack *done = r.find(5, ACK_TSK_DONE);
  ASSERT_NE(done, nullptr);
  EXPECT_EQ(done->code, ERR_VEL_LIMIT) << done->reason;
  // the tool did not follow the 10 mm: it stayed within 2 mm of where it was
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  bool have = false;
  double moved = 0;
  for (const auto &s : r.tel) {
    if (s.t < 1.4) continue;
    if (!have) { p0 = tcp(s); have = true; }
    moved = std::max(moved, (tcp(s) - p0).norm());
  }
  EXPECT_LT(moved, 2e-3) << "the arm chased the shift by " << moved * 1e3 << " mm";
}
