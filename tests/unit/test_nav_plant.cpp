// test_nav_plant.cpp - the hand-eye calibration (host_tools/nav/) on the
// MuJoCo plant's camera against the model's true transforms.
//
// The plant is opened at each calibration pose (brakes on: it stays there),
// its camera frames of the robot's RB (hal_nav_read, body HAL_NAV_ROBOT =
// the site tool_marker in the camera frame nav_camera) are averaged, the
// flange pose comes from the firmware's forward kinematics of the plant's
// joint angles; Park-Martin solves. The oracle is the model itself, read
// with MuJoCo: X = T_flange_marker from the sites "flange" and
// "tool_marker", Y = T_base_cam from the site "nav_camera" (world = base).

#include <gtest/gtest.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop
#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "nav_reg.hpp"

extern "C" {
#include "hal.h"
#include "kin/pa10_kin.h"
#include "mujoco_plant.h"
}

#ifndef MODICAS_SOURCE_DIR
#error "MODICAS_SOURCE_DIR must be defined (the Makefile does it for tests/)"
#endif

using navreg::Pose;

namespace {

constexpr double kDeg = M_PI / 180.0;
const char *const kModel = MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml";

// The model's site pose in the world frame at joint angles q (MuJoCo only).
struct Truth {
  mjModel *m = nullptr;
  mjData *d = nullptr;
  Truth() {
    char err[512] = "";
    m = mj_loadXML(kModel, nullptr, err, sizeof err);
    if (m) d = mj_makeData(m);
  }
  ~Truth() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  Truth(const Truth &) = delete;
  Truth &operator=(const Truth &) = delete;
  Pose site(const char *name, const double q[6]) {
    for (int i = 0; i < 6; i++) d->qpos[i] = q[i];
    mj_kinematics(m, d);
    const int s = mj_name2id(m, mjOBJ_SITE, name);
    EXPECT_GE(s, 0) << name;
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R(d->site_xmat + 9 * s);
    return Pose(R, Eigen::Vector3d(d->site_xpos + 3 * s));
  }
};

struct Measured {
  bool seen = false;
  Pose A, B;  // T_base_flange (FK of the plant's joints), T_cam_marker (camera, averaged)
};

// Opens the plant at q with the brakes on, averages `frames` camera frames
// of the robot's RB.
Measured measure(const double q[6], double noise, uint64_t seed, int frames) {
  Measured out;
  hal_options o;
  hal_options_default(&o);
  for (int i = 0; i < 6; i++) o.q0[i] = q[i];
  o.seed = seed;
  o.nav_noise_sigma = noise;
  hal_instance *inst = hal_mujoco_instance();
  EXPECT_EQ(hal_open(inst, &o), HAL_OK);
  hal_robot_command c;
  std::memset(&c, 0, sizeof c);  // servos off, brakes applied
  std::vector<Pose> bs;
  hal_robot_state st;
  std::memset(&st, 0, sizeof st);
  for (int k = 0; k < 20 * frames && static_cast<int>(bs.size()) < frames; k++) {
    EXPECT_EQ(hal_robot_write(inst, &c), HAL_OK);
    EXPECT_EQ(hal_sim_step(inst, 0.001), HAL_OK);
    hal_nav_frame f;
    if (hal_nav_read(inst, &f) != HAL_OK) continue;
    const hal_nav_body &b = f.body[HAL_NAV_ROBOT];
    if (!(b.status & HAL_NAV_B_VALID)) continue;
    bs.push_back(Pose(navreg::quat_to_rot(b.q[0], b.q[1], b.q[2], b.q[3]), Eigen::Vector3d(b.p[0], b.p[1], b.p[2])));
  }
  EXPECT_EQ(hal_robot_read(inst, &st), HAL_OK);
  hal_close(inst);
  if (static_cast<int>(bs.size()) < frames) return out;
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_fk fk;
  EXPECT_EQ(pa10_fk_compute(&kp, st.q, &fk), KIN_OK);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) out.A.R(i, j) = fk.base_T_ee.R.m[i][j];
    out.A.t(i) = fk.base_T_ee.p.v[i];
  }
  out.B = navreg::pose_mean(bs);
  out.seen = true;
  return out;
}

// calibrate-nav's kind of plan: a working pose and offsets on every joint,
// the wrist's largest.
std::vector<std::array<double, 6>> plan(int n) {
  const double home[6] = {0.0, 30 * kDeg, 90 * kDeg, 0.0, 60 * kDeg, 0.0};
  const double span[6] = {10, 8, 8, 30, 25, 40};
  std::vector<std::array<double, 6>> out;
  for (int k = 0; k < n; k++) {
    std::array<double, 6> q;
    for (int j = 0; j < 6; j++) q[j] = home[j] + span[j] * kDeg * std::sin(1.7 * (k + 1) * (j + 1) + 0.3 * j);
    out.push_back(q);
  }
  return out;
}

void run_case(double noise, double tol_pos, double tol_ang, const char *label) {
  Truth truth;
  ASSERT_NE(truth.m, nullptr);
  const auto poses = plan(14);
  std::vector<Pose> A, B;
  double q0[6];
  for (int i = 0; i < 6; i++) q0[i] = poses[0][i];
  const Pose X_true = truth.site("flange", q0).inverse() * truth.site("tool_marker", q0);
  const Pose Y_true = truth.site("nav_camera", q0);
  for (size_t k = 0; k < poses.size(); k++) {
    const Measured m = measure(poses[k].data(), noise, 100 + k, 30);
    if (!m.seen) continue;
    A.push_back(m.A);
    B.push_back(m.B);
  }
  ASSERT_GE(A.size(), 10u) << "the robot's RB was seen at too few poses";
  const size_t hold = 3;
  std::vector<Pose> As(A.begin(), A.end() - hold), Bs(B.begin(), B.end() - hold);
  std::vector<Pose> Ah(A.end() - hold, A.end()), Bh(B.end() - hold, B.end());
  navreg::HandEyeSolution s;
  std::string why;
  ASSERT_EQ(navreg::hand_eye_park_martin(As, Bs, {}, &s, &why), navreg::NAVREG_OK) << why;
  double ex = 0, ax = 0, ey = 0, ay = 0;
  navreg::pose_diff(s.X, X_true, &ex, &ax);
  navreg::pose_diff(s.Y, Y_true, &ey, &ay);
  navreg::Residuals fit, chk;
  navreg::hand_eye_residuals(s.X, s.Y, As, Bs, &fit, &why);
  navreg::hand_eye_residuals(s.X, s.Y, Ah, Bh, &chk, &why);
  std::printf("[ nav reg  ] plant, %s: %zu poses (+%zu held out): X %.3g mm %.3g deg, T_base_cam %.3g mm %.3g deg "
              "from the MJCF; residual %.3g mm, held-out %.3g mm\n",
              label, As.size(), hold, ex * 1e3, ax / kDeg, ey * 1e3, ay / kDeg, fit.rms_pos * 1e3,
              chk.rms_pos * 1e3);
  EXPECT_LT(ex, tol_pos);
  EXPECT_LT(ax, tol_ang);
  EXPECT_LT(ey, 3 * tol_pos);
  EXPECT_LT(ay, tol_ang);
  EXPECT_LT(chk.rms_pos, 3 * std::max(fit.rms_pos, 1e-6));
}

}  // namespace

// Without camera noise the only differences are the kinematics' against the
// MJCF's and the brakes' give (2e-7 rad): X and Y to a micrometre.
TEST(NavPlant, HandEyeWithoutNoiseFindsTheModelsTransforms) { run_case(0.0, 5e-6, 5e-6, "no noise"); }

// With the Vicra's 0.25 mm per axis on each frame (30 frames a pose).
TEST(NavPlant, HandEyeWithCameraNoiseIsBounded) { run_case(0.25e-3, 0.5e-3, 0.1 * kDeg, "0.25 mm noise"); }
