// Encoder / navigation redundancy (firmware/nav/nav_check.h, issue 11
// section 5): the flange pose from the encoders (FK) against the robot's
// rigid body seen by the plant's camera. The registration is the plant's
// truth, read from the MJCF with MuJoCo itself (the oracle): base_T_cam is
// the site "nav_camera", flange_T_marker the site "tool_marker" in the site
// "flange". Faults are injected: an encoder offset on the plant
// (FAULT encoder-offset), a registration shifted by 5 mm, a camera latency
// beyond the limit.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "runtime_harness.hpp"

extern "C" {
#include "nav/nav_check.h"
#include "kin/kin_quat.h"
}

using namespace modicas_test;

namespace {

const char *const kModel = MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml";

using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// A site's pose in the world (= base) frame at q = 0.
bool sitePose(mjModel *m, mjData *d, const char *name, Mat3 *R, Eigen::Vector3d *p) {
  int id = mj_name2id(m, mjOBJ_SITE, name);
  if (id < 0) return false;
  *R = Mat3(d->site_xmat + 9 * id);
  *p = Eigen::Vector3d(d->site_xpos + 3 * id);
  return true;
}

void toKin(const Mat3 &R, const Eigen::Vector3d &p, kin_pose *out) {
  for (int r = 0; r < 3; r++) {
    for (int c = 0; c < 3; c++) out->R.m[r][c] = R(r, c);
    out->p.v[r] = p(r);
  }
}

// The true registration: base_T_cam and flange_T_marker from the model.
bool trueRegistration(nav_registration *reg) {
  char err[512] = "";
  mjModel *m = mj_loadXML(kModel, nullptr, err, sizeof err);
  if (!m) return false;
  mjData *d = mj_makeData(m);
  mj_kinematics(m, d);
  Mat3 Rc, Rf, Rm;
  Eigen::Vector3d pc, pf, pm;
  bool ok = sitePose(m, d, "nav_camera", &Rc, &pc) && sitePose(m, d, "flange", &Rf, &pf) &&
            sitePose(m, d, "tool_marker", &Rm, &pm);
  if (ok) {
    toKin(Rc, pc, &reg->base_T_cam);
    toKin(Rf.transpose() * Rm, Rf.transpose() * (pm - pf), &reg->flange_T_marker);
    reg->has_robot = 1;
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  return ok;
}

// The runtime's check, read after the run (runScenario's runtime is static).
const nav_check *g_chk = nullptr;

std::function<void(modicas_runtime &)> registered(double shift_x = 0.0) {
  return [shift_x](modicas_runtime &rt) {
    ASSERT_TRUE(trueRegistration(&rt.nav_reg));
    rt.nav_reg.base_T_cam.p.v[0] += shift_x;
    g_chk = &rt.nav_chk;
  };
}

std::function<void(modicas_runtime &)> unregistered() {
  return [](modicas_runtime &rt) { g_chk = &rt.nav_chk; };
}

// Three PTP motions at the default joint speeds, the camera at its
// defaults (60 Hz, 0.25 mm noise) with 20 ms latency.
const char *kMotions =
    "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 0 30 90 0 60 0 wait\n"
    "done+0.1 PTP 20 45 70 15 45 20 wait\n"
    "done+0.1 PTP -20 15 110 -15 75 -20 wait\n"
    "done+0.2 EXIT\n";

void latency20(modicas_config &c) { c.nav_latency = 0.020; }

double firstFaultTime(const RunResult &r, uint32_t bit) {
  for (const auto &s : r.tel)
    if (s.faults & bit) return s.t;
  return -1;
}

}  // namespace

TEST(NavCheck, InterpolatesTheJointHistoryAndRejectsStampsOutsideIt) {
  nav_check c;
  nav_check_params p;
  nav_check_default_params(&p);
  ASSERT_EQ(nav_check_init(&c, &p), NAV_CHECK_OK);
  double q[6];
  EXPECT_EQ(nav_check_q_at(&c, 1000, q), -1) << "an empty ring has no q";
  // q_j(t) = j + 2 t [rad], t in ms, one entry a millisecond: 300 entries
  // overflow the ring of 256
  for (int k = 0; k < 300; k++) {
    double qk[6];
    for (int j = 0; j < 6; j++) qk[j] = j + 2.0 * k;
    nav_check_record(&c, (uint64_t)k * 1000000u, qk);
  }
  ASSERT_EQ(nav_check_q_at(&c, 250250000u, q), 0);  // t = 250.25 ms
  for (int j = 0; j < 6; j++) EXPECT_NEAR(q[j], j + 500.5, 1e-9);
  ASSERT_EQ(nav_check_q_at(&c, 299000000u, q), 0);  // the newest entry itself
  EXPECT_NEAR(q[0], 598.0, 1e-12);
  EXPECT_EQ(nav_check_q_at(&c, 299000001u, q), -1) << "newer than the newest";
  EXPECT_EQ(nav_check_q_at(&c, 43000000u, q), -1) << "older than the ring (44 ms is the oldest)";
  ASSERT_EQ(nav_check_q_at(&c, 44000000u, q), 0);
  EXPECT_NEAR(q[5], 5 + 88.0, 1e-12);
  // frames checked against this history: the robot's RB where FK(q) and an
  // identity registration put it, stamped in the past, the future, too far
  {
    pa10_kin_params kp;
    pa10_kin_params_default(&kp);
    nav_registration reg;
    nav_registration_clear(&reg);
    kin_pose_identity(&reg.base_T_cam);
    kin_pose_identity(&reg.flange_T_marker);
    reg.has_robot = 1;
    nav_check c2;
    ASSERT_EQ(nav_check_init(&c2, &p), NAV_CHECK_OK);
    const double q0[6] = {0.1, 0.5, 1.4, 0.2, 0.9, -0.3};
    for (int k = 0; k <= 100; k++) nav_check_record(&c2, (uint64_t)k * 1000000u, q0);
    pa10_fk fk;
    ASSERT_EQ(pa10_fk_compute(&kp, q0, &fk), 0);
    hal_nav_frame f{};
    f.n_bodies = 3;
    f.body[HAL_NAV_ROBOT].valid = 1;
    for (int i = 0; i < 3; i++) f.body[HAL_NAV_ROBOT].p[i] = fk.base_T_ee.p.v[i];
    kin_quat qq;
    kin_rot_to_quat(&fk.base_T_ee.R, &qq);
    double qa[4] = {qq.w, qq.x, qq.y, qq.z};
    for (int i = 0; i < 4; i++) f.body[HAL_NAV_ROBOT].q[i] = qa[i];
    f.seq = 1;
    f.stamp_ns = 80000000u;  // 20 ms old
    EXPECT_EQ(nav_check_frame(&c2, &kp, &reg, &f), NAV_CHECK_OK);
    EXPECT_LT(c2.pos_err, 1e-12);
    EXPECT_NEAR(c2.latency, 0.020, 1e-12);
    EXPECT_EQ(nav_check_frame(&c2, &kp, &reg, &f), NAV_CHECK_SKIP) << "the same seq again";
    f.seq = 2;
    f.stamp_ns = 105000000u;  // 5 ms ahead: the newest q
    EXPECT_EQ(nav_check_frame(&c2, &kp, &reg, &f), NAV_CHECK_OK);
    EXPECT_EQ(c2.bad_run, 0);
    // 4 mm off along x: bad, the third in a row is the mismatch
    f.body[HAL_NAV_ROBOT].p[0] += 4e-3;
    for (uint32_t k = 3; k <= 5; k++) {
      f.seq = k;
      f.stamp_ns = 90000000u;
      EXPECT_EQ(nav_check_frame(&c2, &kp, &reg, &f), k < 5 ? NAV_CHECK_OK : NAV_CHECK_MISMATCH);
    }
    EXPECT_NEAR(c2.pos_err, 4e-3, 1e-9);
    EXPECT_NE(std::string(c2.reason).find("4.00 mm"), std::string::npos) << c2.reason;
    f.body[HAL_NAV_ROBOT].p[0] -= 4e-3;
    f.seq = 6;  // a good frame ends the run
    EXPECT_EQ(nav_check_frame(&c2, &kp, &reg, &f), NAV_CHECK_OK);
    EXPECT_EQ(c2.bad_run, 0);
    f.seq = 7;
    f.stamp_ns = 300000000u;  // 200 ms ahead: the clocks disagree, a bad frame
    EXPECT_EQ(nav_check_frame(&c2, &kp, &reg, &f), NAV_CHECK_OK);
    EXPECT_EQ(c2.bad_run, 1);
  }
  // bad parameters
  nav_check_params bad = p;
  bad.frames = 0;
  EXPECT_EQ(nav_check_init(&c, &bad), NAV_CHECK_EINVAL);
  bad = p;
  bad.pos_max = NAN;
  EXPECT_EQ(nav_check_init(&c, &bad), NAV_CHECK_EINVAL);
}

TEST(NavCheck, MotionsWithTheTrueRegistrationNeverTrip) {
  RunResult r = runScenario("mujoco", kMotions, latency20, 0.0, registered());
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;
  ASSERT_NE(g_chk, nullptr);
  EXPECT_TRUE(r.has(5, ACK_TSK_DONE)) << "the motions did not finish";
  // ~60 frames a second over several seconds, all compared
  EXPECT_GT(g_chk->checked, 150u);
  EXPECT_EQ(g_chk->bad_frames, 0u);
  std::printf("true registration, 20 ms latency, default noise: %llu frames, max %.3f mm %.3f deg, "
              "last latency %.1f ms\n",
              (unsigned long long)g_chk->checked, g_chk->max_pos_err * 1e3,
              g_chk->max_ang_err * 180 / M_PI, g_chk->latency * 1e3);
  // the margin: the largest error stays well under the 3 mm / 1.5 deg limits
  EXPECT_LT(g_chk->max_pos_err, 1.5e-3);
  EXPECT_LT(g_chk->max_ang_err, 0.75 * M_PI / 180);
}

TEST(NavCheck, A2DegEncoderOffsetOnS2StopsTheArm) {
  std::string sc =
      "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 0 30 90 0 60 0 wait\n"
      "done+0.1 PTP 20 45 70 15 45 20 wait\n"
      "t=1.5 FAULT encoder-offset 2 2\nt=4.0 EXIT\n";
  RunResult r = runScenario("mujoco", sc, latency20, 0.0, registered());
  ASSERT_EQ(r.error, "");
  ASSERT_TRUE(r.faults & FAULT_NAV_MISMATCH) << r.fault_reason;
  EXPECT_NE(r.fault_reason.find("mismatch"), std::string::npos) << r.fault_reason;
  EXPECT_NE(r.fault_reason.find("mm"), std::string::npos) << r.fault_reason;
  double tf = firstFaultTime(r, FAULT_NAV_MISMATCH);
  std::printf("2 deg on S2 at 1.5 s: FAULT_NAV_MISMATCH at %.3f s: %s\n", tf, r.fault_reason.c_str());
  EXPECT_GT(tf, 1.5);
  // three frames at 60 Hz after the 20 ms latency, and a frame of slack
  EXPECT_LT(tf, 1.5 + 0.020 + 4.0 / 60.0 + 0.005);
  EXPECT_EQ(r.final_state, SYS_EXIT);
  // the arm stopped: WAIT after the ramp, joints still
  bool waited = false;
  for (const auto &s : r.tel)
    if (s.t > tf && s.state == SYS_WAIT) waited = true;
  EXPECT_TRUE(waited) << "the runtime did not reach WAIT after the fault";
  const telemetry_sample &last = r.tel.back();
  for (int j = 0; j < 6; j++) EXPECT_NEAR(last.qd_cmd[j], 0.0, 1e-9);
}

TEST(NavCheck, A5mmRegistrationErrorIsAFault) {
  RunResult r = runScenario("mujoco", kMotions, latency20, 0.0, registered(5e-3));
  ASSERT_EQ(r.error, "");
  ASSERT_TRUE(r.faults & FAULT_NAV_MISMATCH) << r.fault_reason;
  double tf = firstFaultTime(r, FAULT_NAV_MISMATCH);
  std::printf("5 mm registration error: fault at %.3f s: %s\n", tf, r.fault_reason.c_str());
  // the reason names the error: 5 mm less the noise
  double mm = -1;
  ASSERT_EQ(std::sscanf(r.fault_reason.c_str(), "encoder/camera mismatch: %lf mm", &mm), 1) << r.fault_reason;
  EXPECT_NEAR(mm, 5.0, 1.0);
  EXPECT_FALSE(r.has(5, ACK_TSK_DONE, ERR_NONE)) << "the second motion was not stopped";
}

TEST(NavCheck, ACameraLatencyBeyondTheLimitIsAFault) {
  RunResult r = runScenario(
      "mujoco", kMotions,
      [](modicas_config &c) {
        c.nav_latency = 0.150;
        c.nav_timeout = 0.5;
      },
      0.0, registered());
  ASSERT_EQ(r.error, "");
  ASSERT_TRUE(r.faults & FAULT_NAV_MISMATCH) << r.fault_reason;
  EXPECT_NE(r.fault_reason.find("old"), std::string::npos) << r.fault_reason;
  std::printf("150 ms latency: %s\n", r.fault_reason.c_str());
  // within the limit (a 90 ms camera against 100 ms): no fault
  r = runScenario(
      "mujoco", kMotions,
      [](modicas_config &c) {
        c.nav_latency = 0.090;
        c.nav_timeout = 0.5;
      },
      0.0, registered());
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;
}

TEST(NavCheck, OffWithoutARegistration) {
  RunResult r = runScenario("mujoco", "@0 INIT\n@1 START\n@2 UNLOCK\n@3 PTP 0 30 90 0 60 0 wait\n"
                                      "t=1.5 FAULT encoder-offset 2 2\nt=2.5 EXIT\n",
                            latency20, 0.0, unregistered());
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.faults, 0u) << r.fault_reason;
  ASSERT_NE(g_chk, nullptr);
  EXPECT_EQ(g_chk->checked, 0u);
}
