// test_mujoco_oracle.cpp - MuJoCo as an independent oracle for the firmware
// kinematics (firmware/kin/pa10_kin.h), and checks of the MJCF model
// sim_hal/models/pa10_6c.xml itself against the data sheet (pa10-6c.md).
//
// MuJoCo computes poses by composing the body frames of the MJCF tree and the
// Jacobians from the joint axes (mj_jacSite); the firmware uses the closed form
// of the thesis, (6.1)-(6.10). The two share nothing but the four lengths, so
// agreement to rounding at random poses over the whole joint range checks both.
//
// Conventions compared:
//   - firmware rotation matrices are row-major base_R_frame; so is
//     mjData::site_xmat (3x3, row-major, site frame to world).
//   - firmware Jacobian rows are [v; w] in the base frame; mj_jacSite gives
//     jacp (rows = v) and jacr (rows = w), each 3 x nv, row-major, world frame.
//   - the MuJoCo world frame is the PA10 base frame {0}.

#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "test_support.hpp"

#ifndef MODICAS_SOURCE_DIR
#error "MODICAS_SOURCE_DIR must be defined (the Makefile does it for tests/)"
#endif

namespace {

using modicas_test::kDeg;

const char *const kModelPath = MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml";
const char *const kJointNames[6] = {"S1", "S2", "E1", "W1", "W2", "W3"};

// Data sheet (pa10-6c.md).
constexpr std::array<double, 6> kLimitDegDataSheet = {177, 91, 137, 255, 165, 255};
constexpr std::array<double, 6> kArmature = {0.75, 0.75, 0.2125, 0.00575, 0.00575, 0.00575};
struct BodyMass {
  const char *name;
  double kg;
};
constexpr BodyMass kMasses[] = {{"base", 3.04},   {"S1_link", 9.78}, {"upper_arm", 11.9},
                                {"forearm", 4.3}, {"W1_link", 3.45}, {"W2_link", 1.46},
                                {"W3_link", 0.24}};
constexpr double kHandleMass = 0.15;  // the default tool, see the model header
constexpr double kG = 9.81;

constexpr int kRandomPoses = 10000;
constexpr double kTolPos = 1e-9;  // [m]
constexpr double kTolRot = 1e-9;  // [1]
constexpr double kTolJac = 1e-9;  // [m] or [1]

// ---------------------------------------------------------------------------
// RAII holder for a loaded model and its data.
struct Mj {
  mjModel *m = nullptr;
  mjData *d = nullptr;
  std::string error;

  Mj() {
    char err[1024] = "";
    m = mj_loadXML(kModelPath, nullptr, err, sizeof err);
    error = err;
    if (m) d = mj_makeData(m);
  }
  ~Mj() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  Mj(const Mj &) = delete;
  Mj &operator=(const Mj &) = delete;

  int id(mjtObj type, const char *name) const { return mj_name2id(m, type, name); }

  // Joint vector into qpos (the six hinges are the only dofs, in order).
  void setQ(const double q[6]) {
    for (int i = 0; i < 6; i++) d->qpos[m->jnt_qposadr[i]] = q[i];
  }
  // Positions only: frames, then the com-based quantities mj_jac needs.
  void kinematics() {
    mj_kinematics(m, d);
    mj_comPos(m, d);
  }
};

#define ASSERT_MODEL_LOADED(mj)                                                    \
  ASSERT_NE((mj).m, nullptr) << "mj_loadXML(" << kModelPath << "): " << (mj).error; \
  ASSERT_NE((mj).d, nullptr)

// Pose of a site, firmware types.
kin_pose sitePose(const Mj &mj, int site) {
  kin_pose T;
  for (int i = 0; i < 3; i++) {
    T.p.v[i] = mj.d->site_xpos[3 * site + i];
    for (int j = 0; j < 3; j++) T.R.m[i][j] = mj.d->site_xmat[9 * site + 3 * i + j];
  }
  return T;
}

// a^-1 * b for rigid poses.
kin_pose relativePose(const kin_pose &a, const kin_pose &b) {
  kin_pose r;
  kin_m3_mul_tn(&a.R, &b.R, &r.R);
  kin_vec3 dp;
  kin_v3_sub(&b.p, &a.p, &dp);
  kin_m3_mul_tv(&a.R, &dp, &r.p);
  return r;
}

// 6 x nv site Jacobian, rows [v; w], as a firmware 6x6.
kin_mat6 siteJacobian(const Mj &mj, int site) {
  const int nv = mj.m->nv;
  std::vector<mjtNum> jacp(3 * nv), jacr(3 * nv);
  mj_jacSite(mj.m, mj.d, jacp.data(), jacr.data(), site);
  kin_mat6 J;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 6; j++) {
      J.m[i][j] = jacp[i * nv + mj.m->jnt_dofadr[j]];
      J.m[i + 3][j] = jacr[i * nv + mj.m->jnt_dofadr[j]];
    }
  return J;
}

struct MaxErr {
  double pos = 0, rot = 0, jac = 0;
  std::array<double, 6> q_pos{}, q_rot{}, q_jac{};
};

void track(double e, double &max, std::array<double, 6> &at, const double q[6]) {
  if (!(e <= max)) {  // also catches NaN
    max = e;
    std::copy(q, q + 6, at.begin());
  }
}

std::string qStr(const std::array<double, 6> &q) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "q = (%.6f, %.6f, %.6f, %.6f, %.6f, %.6f) deg", q[0] / kDeg,
                q[1] / kDeg, q[2] / kDeg, q[3] / kDeg, q[4] / kDeg, q[5] / kDeg);
  return buf;
}

// Compares the firmware's pose and Jacobian of `point` with the model's
// `site` at kRandomPoses uniform random joint vectors within the limits.
MaxErr compareRandomPoses(Mj &mj, const pa10_kin_params &kp, pa10_point point, int site,
                          std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  MaxErr e;
  for (int n = 0; n < kRandomPoses; n++) {
    const std::array<double, 6> q = modicas_test::randomJoints(rng);
    mj.setQ(q.data());
    mj.kinematics();

    pa10_fk fk;
    if (pa10_fk_compute(&kp, q.data(), &fk) != KIN_OK) {
      ADD_FAILURE() << "pa10_fk_compute failed at " << qStr(q);
      return e;
    }
    const kin_pose &Tf = point == PA10_POINT_TCP ? fk.base_T_tcp : fk.base_T_ee;
    const kin_pose Tm = sitePose(mj, site);
    kin_mat6 Jf;
    pa10_jacobian(&fk, point, &Jf);
    const kin_mat6 Jm = siteJacobian(mj, site);

    double ep = 0, er = 0, ej = 0;
    for (int i = 0; i < 3; i++) {
      ep = std::max(ep, std::fabs(Tf.p.v[i] - Tm.p.v[i]));
      for (int j = 0; j < 3; j++) er = std::max(er, std::fabs(Tf.R.m[i][j] - Tm.R.m[i][j]));
    }
    for (int i = 0; i < 6; i++)
      for (int j = 0; j < 6; j++) ej = std::max(ej, std::fabs(Jf.m[i][j] - Jm.m[i][j]));
    track(ep, e.pos, e.q_pos, q.data());
    track(er, e.rot, e.q_rot, q.data());
    track(ej, e.jac, e.q_jac, q.data());
  }
  return e;
}

void reportAndCheck(const char *what, const MaxErr &e, double seconds) {
  std::printf("[ oracle   ] %s: %d poses in %.3f s; max |dp| = %.3e m, max |dR| = %.3e, "
              "max |dJ| = %.3e\n",
              what, kRandomPoses, seconds, e.pos, e.rot, e.jac);
  EXPECT_LE(e.pos, kTolPos) << what << ": worst position at " << qStr(e.q_pos);
  EXPECT_LE(e.rot, kTolRot) << what << ": worst rotation at " << qStr(e.q_rot);
  EXPECT_LE(e.jac, kTolJac) << what << ": worst Jacobian at " << qStr(e.q_jac);
}

// The tool transform flange -> site, read from the model at q = 0.
kin_pose toolFromModel(Mj &mj, int site) {
  const double q0[6] = {0, 0, 0, 0, 0, 0};
  mj.setQ(q0);
  mj.kinematics();
  return relativePose(sitePose(mj, mj.id(mjOBJ_SITE, "flange")), sitePose(mj, site));
}

// Hands a model tool to the firmware through its public API (position +
// roll-pitch-yaw), and checks that the firmware holds the same transform.
void setFirmwareTool(pa10_kin_params &kp, const kin_pose &tool) {
  double roll, pitch, yaw;
  kin_rot_to_rpy(&tool.R, &roll, &pitch, &yaw);
  pa10_kin_set_tcp(&kp, tool.p.v[0], tool.p.v[1], tool.p.v[2], roll, pitch, yaw);
  for (int i = 0; i < 3; i++) {
    EXPECT_NEAR(kp.ee_T_tcp.p.v[i], tool.p.v[i], 1e-15);
    for (int j = 0; j < 3; j++) EXPECT_NEAR(kp.ee_T_tcp.R.m[i][j], tool.R.m[i][j], 1e-14);
  }
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---------------------------------------------------------------------------
// The model itself.

TEST(MujocoModel, LoadsWithSixNamedHingesAndDataSheetRanges) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  if (!mj.error.empty()) std::printf("[ mujoco   ] loader message: %s\n", mj.error.c_str());

  ASSERT_EQ(mj.m->njnt, 6);
  ASSERT_EQ(mj.m->nq, 6);
  ASSERT_EQ(mj.m->nv, 6);
  // One motor per joint (the plant's servo torque, sim_hal/mujoco_plant.c):
  // gear 1, ctrlrange = the data sheet's torque limits.
  constexpr std::array<double, 6> kTorqueLimit = {200, 200, 80, 15, 15, 10};
  ASSERT_EQ(mj.m->nu, 6);
  for (int a = 0; a < 6; a++) {
    EXPECT_EQ(mj.m->actuator_trntype[a], mjTRN_JOINT) << "actuator " << a;
    EXPECT_EQ(mj.m->actuator_trnid[2 * a], a) << "actuator " << a << " drives joint " << a;
    EXPECT_EQ(mj.m->actuator_gear[6 * a], 1.0) << "actuator " << a;
    EXPECT_EQ(mj.m->actuator_ctrllimited[a], 1) << "actuator " << a;
    EXPECT_EQ(mj.m->actuator_ctrlrange[2 * a], -kTorqueLimit[a]) << "actuator " << a;
    EXPECT_EQ(mj.m->actuator_ctrlrange[2 * a + 1], kTorqueLimit[a]) << "actuator " << a;
  }
  for (int i = 0; i < 6; i++) {
    SCOPED_TRACE(kJointNames[i]);
    const int j = mj.id(mjOBJ_JOINT, kJointNames[i]);
    ASSERT_EQ(j, i) << "joint order must be S1..W3";
    EXPECT_EQ(mj.m->jnt_type[j], mjJNT_HINGE);
    EXPECT_EQ(mj.m->jnt_qposadr[j], i);
    EXPECT_EQ(mj.m->jnt_dofadr[j], i);
    EXPECT_EQ(mj.m->jnt_limited[j], 1);
    EXPECT_NEAR(mj.m->jnt_range[2 * j], -kLimitDegDataSheet[i] * kDeg, 1e-12);
    EXPECT_NEAR(mj.m->jnt_range[2 * j + 1], kLimitDegDataSheet[i] * kDeg, 1e-12);
    // and the helper that draws the random poses uses the same limits
    EXPECT_EQ(modicas_test::kLimitDeg[i], kLimitDegDataSheet[i]);
  }
  // Joint axes in the joint's body frame: S1, W1, W3 +Z; S2, E1, W2 -X.
  const double axes[6][3] = {{0, 0, 1}, {-1, 0, 0}, {-1, 0, 0},
                             {0, 0, 1}, {-1, 0, 0}, {0, 0, 1}};
  for (int j = 0; j < 6; j++)
    for (int k = 0; k < 3; k++) EXPECT_EQ(mj.m->jnt_axis[3 * j + k], axes[j][k]) << kJointNames[j];

  EXPECT_DOUBLE_EQ(mj.m->opt.timestep, 0.00065);
  EXPECT_EQ(mj.m->opt.integrator, mjINT_EULER);
  EXPECT_DOUBLE_EQ(mj.m->opt.gravity[0], 0.0);
  EXPECT_DOUBLE_EQ(mj.m->opt.gravity[1], 0.0);
  EXPECT_DOUBLE_EQ(mj.m->opt.gravity[2], -kG);
  for (int g = 0; g < mj.m->ngeom; g++) {
    EXPECT_EQ(mj.m->geom_contype[g], 0) << "geom " << g << " must be visual only";
    EXPECT_EQ(mj.m->geom_conaffinity[g], 0) << "geom " << g << " must be visual only";
  }
  for (const char *s : {"flange", "ft_site", "tcp"}) EXPECT_GE(mj.id(mjOBJ_SITE, s), 0) << s;
  for (const char *s : {"ft_force", "ft_torque"}) EXPECT_GE(mj.id(mjOBJ_SENSOR, s), 0) << s;
}

TEST(MujocoModel, MassesAndArmatureMatchDataSheet) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  for (const BodyMass &b : kMasses) {
    const int id = mj.id(mjOBJ_BODY, b.name);
    ASSERT_GE(id, 0) << b.name;
    EXPECT_NEAR(mj.m->body_mass[id], b.kg, 1e-12) << b.name;
    for (int k = 0; k < 3; k++) EXPECT_GT(mj.m->body_inertia[3 * id + k], 0.0) << b.name;
  }
  const int handle = mj.id(mjOBJ_BODY, "handle"), ft = mj.id(mjOBJ_BODY, "ft_sensor");
  ASSERT_GE(handle, 0);
  ASSERT_GE(ft, 0);
  EXPECT_NEAR(mj.m->body_mass[handle], kHandleMass, 1e-12);
  EXPECT_EQ(mj.m->body_mass[ft], 0.0) << "the sensor body is massless (model header)";
  // The sensor and the tool are welded (no joints of their own).
  EXPECT_EQ(mj.m->body_jntnum[ft], 0);
  EXPECT_EQ(mj.m->body_jntnum[handle], 0);
  EXPECT_EQ(mj.m->body_parentid[ft], mj.id(mjOBJ_BODY, "W3_link"));
  EXPECT_EQ(mj.m->body_parentid[handle], ft);

  for (int j = 0; j < 6; j++) {
    EXPECT_NEAR(mj.m->dof_armature[j], kArmature[j], 1e-15) << kJointNames[j];
    EXPECT_GT(mj.m->dof_damping[j], 0.0) << kJointNames[j];
  }
}

TEST(MujocoModel, LoadsAndStepsStably) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  const double q[6] = {0.3, 0.2, 0.5, -0.4, 0.6, 0.1};
  mj.setQ(q);
  for (int n = 0; n < 1538; n++) mj_step(mj.m, mj.d);  // one second
  EXPECT_NEAR(mj.d->time, 1538 * 0.00065, 1e-9);
  for (int i = 0; i < 6; i++) {
    EXPECT_TRUE(std::isfinite(mj.d->qpos[i]));
    EXPECT_TRUE(std::isfinite(mj.d->qvel[i]));
    EXPECT_LT(std::fabs(mj.d->qpos[i]), mj.m->jnt_range[2 * i + 1] + 0.05) << kJointNames[i];
  }
  // It falls under gravity: the unactuated arm must have moved.
  EXPECT_GT(std::fabs(mj.d->qpos[1] - q[1]), 0.01);
  for (int w = 0; w < mjNWARNING; w++)
    EXPECT_EQ(mj.d->warning[w].number, 0) << "MuJoCo warning " << w;
}

// The data sheet's reference poses (pa10-6c.md), through MuJoCo alone.
TEST(MujocoModel, ReferencePosesOfDataSheet) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  const int flange = mj.id(mjOBJ_SITE, "flange");
  ASSERT_GE(flange, 0);
  struct Ref {
    std::array<double, 6> q_deg;
    std::array<double, 3> p_mm;
    double R[3][3];
    double det_mm3;  // det J, rows [v; w], lengths in mm
  };
  const Ref refs[] = {
      {{0, 0, 0, 0, 0, 0}, {0, 0, 1317}, {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 0},
      {{0, 15, 100, 0, -25, 0}, {0, 621.496, 548.810}, {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}, 4.957881e7},
      {{0, 10, 80, 0, 0, 0}, {0, 628.142, 760.163}, {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}, 0},
      {{0, 11, 81, 0, -2, 0}, {0, 635.572, 741.980}, {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}}, 4.210954e6},
      {{0, 30, 90, 0, 60, 0}, {0, 640.692, 396.711}, {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}}, -1.198488e8},
  };
  for (const Ref &r : refs) {
    const std::array<double, 6> q = modicas_test::deg(r.q_deg);
    SCOPED_TRACE(qStr(q));
    mj.setQ(q.data());
    mj.kinematics();
    const kin_pose T = sitePose(mj, flange);
    for (int i = 0; i < 3; i++) {
      EXPECT_NEAR(T.p.v[i] * 1e3, r.p_mm[i], 1e-3) << "p[" << i << "] mm";
      for (int j = 0; j < 3; j++) EXPECT_NEAR(T.R.m[i][j], r.R[i][j], 1e-9) << "R" << i << j;
    }
    // det J of MuJoCo's own Jacobian, lengths in mm: each of the three v rows
    // scales by 1e3.
    const Eigen::Matrix<double, 6, 6> J = modicas_test::toEigen(siteJacobian(mj, flange));
    const double det_mm3 = J.determinant() * 1e9;
    if (r.det_mm3 == 0)
      EXPECT_NEAR(det_mm3, 0.0, 1e-3);
    else
      EXPECT_NEAR(det_mm3 / r.det_mm3, 1.0, 1e-6) << "det J = " << det_mm3 << " mm^3";
  }

  // The dissertation's experiment target: p = (621, 0, 548) mm,
  // rpy (-90, 0, -90) deg, reached at q = (-90, 14.986, 100.124, 0, -25.110, 0)
  // deg (q rounded to 1e-3 deg, i.e. about 0.02 mm at 1 m reach).
  const std::array<double, 6> qt = modicas_test::deg({-90, 14.986, 100.124, 0, -25.110, 0});
  mj.setQ(qt.data());
  mj.kinematics();
  const kin_pose T = sitePose(mj, flange);
  const double p_target[3] = {621, 0, 548};
  for (int i = 0; i < 3; i++) EXPECT_NEAR(T.p.v[i] * 1e3, p_target[i], 0.05) << "target p[" << i << "]";
  kin_mat3 R_target;
  kin_rpy_to_rot(-90 * kDeg, 0, -90 * kDeg, &R_target);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) EXPECT_NEAR(T.R.m[i][j], R_target.m[i][j], 1e-4) << "target R" << i << j;
}

// ---------------------------------------------------------------------------
// MuJoCo as the oracle for the firmware.

TEST(MujocoOracle, FlangePoseAndJacobianAtRandomPoses) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  const int flange = mj.id(mjOBJ_SITE, "flange");
  ASSERT_GE(flange, 0);
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  const auto t0 = std::chrono::steady_clock::now();
  const MaxErr e = compareRandomPoses(mj, kp, PA10_POINT_FLANGE, flange, 0x5A10F1A9u);
  reportAndCheck("flange", e, seconds(t0));
}

// The model's default tool, read from the model (not hard-coded), handed to
// the firmware as its tool transform.
TEST(MujocoOracle, TcpPoseAndJacobianAtRandomPoses) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  const int tcp = mj.id(mjOBJ_SITE, "tcp");
  ASSERT_GE(tcp, 0);
  const kin_pose tool = toolFromModel(mj, tcp);
  std::printf("[ oracle   ] model tcp relative to flange: p = (%.6f, %.6f, %.6f) m\n", tool.p.v[0],
              tool.p.v[1], tool.p.v[2]);
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  setFirmwareTool(kp, tool);
  const auto t0 = std::chrono::steady_clock::now();
  const MaxErr e = compareRandomPoses(mj, kp, PA10_POINT_TCP, tcp, 0x7C9u);
  reportAndCheck("tcp (model default tool)", e, seconds(t0));
}

// A general tool (offset in all three axes, rotated about a skew axis): the
// tcp site is moved in the loaded mjModel, read back and given to the
// firmware the same way.
TEST(MujocoOracle, GeneralToolPoseAndJacobianAtRandomPoses) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  const int tcp = mj.id(mjOBJ_SITE, "tcp");
  ASSERT_GE(tcp, 0);
  const mjtNum pos[3] = {0.031, -0.047, 0.123};
  mjtNum axis[3] = {0.3, -0.5, 0.8};
  mju_normalize3(axis);
  mju_copy3(mj.m->site_pos + 3 * tcp, pos);
  mju_axisAngle2Quat(mj.m->site_quat + 4 * tcp, axis, 2.1);
  const kin_pose tool = toolFromModel(mj, tcp);
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  setFirmwareTool(kp, tool);
  const auto t0 = std::chrono::steady_clock::now();
  const MaxErr e = compareRandomPoses(mj, kp, PA10_POINT_TCP, tcp, 0xBADC0FFEEu);
  reportAndCheck("tcp (general tool)", e, seconds(t0));
}

// ---------------------------------------------------------------------------
// The force/torque sensor.
//
// MuJoCo's <force>/<torque> sensors report the interaction wrench that the
// parent body exerts on the subtree of the site's body (cfrc_int), expressed
// in the site frame, the torque taken about the site's origin. At rest that
// wrench holds the tool up: F = -m_tool * gravity (world), i.e. at q = 0
// (flange z up) ft_force = (0, 0, +m_handle * 9.81) N and ft_torque = 0.

TEST(MujocoFtSensor, ReadsHandleWeightAtZeroPose) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  const int fs = mj.id(mjOBJ_SENSOR, "ft_force"), ts = mj.id(mjOBJ_SENSOR, "ft_torque");
  ASSERT_GE(fs, 0);
  ASSERT_GE(ts, 0);
  ASSERT_EQ(mj.m->sensor_dim[fs], 3);
  ASSERT_EQ(mj.m->sensor_dim[ts], 3);
  const int site = mj.id(mjOBJ_SITE, "ft_site");
  EXPECT_EQ(mj.m->sensor_objtype[fs], mjOBJ_SITE);
  EXPECT_EQ(mj.m->sensor_objid[fs], site);
  EXPECT_EQ(mj.m->site_bodyid[site], mj.id(mjOBJ_BODY, "ft_sensor"));

  mj_resetData(mj.m, mj.d);  // q = 0, qvel = 0
  mj_forward(mj.m, mj.d);
  // Straight up: all centres of mass on the S1 axis, no gravity torque, so
  // the arm is at rest (qacc = 0) and the reading is purely static.
  for (int i = 0; i < 6; i++) EXPECT_NEAR(mj.d->qacc[i], 0.0, 1e-9) << kJointNames[i];
  const mjtNum *F = mj.d->sensordata + mj.m->sensor_adr[fs];
  const mjtNum *M = mj.d->sensordata + mj.m->sensor_adr[ts];
  EXPECT_NEAR(F[0], 0.0, 1e-12);
  EXPECT_NEAR(F[1], 0.0, 1e-12);
  EXPECT_NEAR(F[2], kHandleMass * kG, 1e-12);
  for (int i = 0; i < 3; i++) EXPECT_NEAR(M[i], 0.0, 1e-12) << "torque " << i;
  std::printf("[ ft       ] q = 0: ft_force = (%.6g, %.6g, %.6g) N, ft_torque = (%.3g, %.3g, %.3g) N m\n",
              F[0], F[1], F[2], M[0], M[1], M[2]);
}

// At random poses, held at rest by gravity compensation (qfrc_applied =
// qfrc_bias, so qacc = 0), the sensor reads exactly the static wrench of the
// handle: F = R_site^T (-m g), M = R_site^T ((c_handle - p_site) x (-m g)).
// This places the sensor between the flange and the handle in any pose.
TEST(MujocoFtSensor, StaticWrenchOfHandleAtRandomPoses) {
  Mj mj;
  ASSERT_MODEL_LOADED(mj);
  const int fs = mj.id(mjOBJ_SENSOR, "ft_force"), ts = mj.id(mjOBJ_SENSOR, "ft_torque");
  const int site = mj.id(mjOBJ_SITE, "ft_site"), handle = mj.id(mjOBJ_BODY, "handle");
  ASSERT_GE(fs, 0);
  ASSERT_GE(ts, 0);
  std::mt19937_64 rng(0xF7u);
  double maxF = 0, maxM = 0;
  for (int n = 0; n < 200; n++) {
    const std::array<double, 6> q = modicas_test::randomJoints(rng);
    mj_resetData(mj.m, mj.d);
    mj.setQ(q.data());
    mj_forward(mj.m, mj.d);
    mju_copy(mj.d->qfrc_applied, mj.d->qfrc_bias, mj.m->nv);  // qvel = 0: gravity only
    mj_forward(mj.m, mj.d);
    for (int i = 0; i < 6; i++) ASSERT_NEAR(mj.d->qacc[i], 0.0, 1e-8) << qStr(q);

    const Eigen::Vector3d g(mj.m->opt.gravity[0], mj.m->opt.gravity[1], mj.m->opt.gravity[2]);
    const Eigen::Vector3d Fw = -kHandleMass * g;
    const Eigen::Vector3d c(mj.d->xipos + 3 * handle), p(mj.d->site_xpos + 3 * site);
    const Eigen::Vector3d Mw = (c - p).cross(Fw);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R(mj.d->site_xmat + 9 * site);
    const Eigen::Vector3d Fe = R.transpose() * Fw, Me = R.transpose() * Mw;
    const Eigen::Vector3d F(mj.d->sensordata + mj.m->sensor_adr[fs]);
    const Eigen::Vector3d M(mj.d->sensordata + mj.m->sensor_adr[ts]);
    maxF = std::max(maxF, (F - Fe).cwiseAbs().maxCoeff());
    maxM = std::max(maxM, (M - Me).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(maxF, 1e-9);
  EXPECT_LE(maxM, 1e-9);
}

}  // namespace
