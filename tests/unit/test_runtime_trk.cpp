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

std::function<void(modicas_runtime &)> registered() {
  return [](modicas_runtime &rt) {
    ASSERT_TRUE(cameraPose(&rt.nav_reg.base_T_cam));
    rt.nav_reg.has_robot = 1;
  };
}

Eigen::Vector3d tcp(const telemetry_sample &s) { return {s.tcp_p[0], s.tcp_p[1], s.tcp_p[2]}; }

const char *kStart = "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 0 30 90 0 60 0 wait\n";

}  // namespace

TEST(RuntimeTrk, AStillPatientIsHeldAndStopEndsTheTask) {
  RunResult r = runScenario("mujoco", std::string(kStart) + "done+0.3 TRK wait\n+2.0 STOP\n+0.5 EXIT\n",
                            {}, 0.0, registered());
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
  Eigen::Vector3d first;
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
