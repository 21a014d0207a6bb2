// test_mujoco_nav.cpp - the "mujoco" instance's navigation (sim_hal/mujoco_plant.c,
// docs/plant.md "Navigation camera", "Patient", "Ground truth for ndi-sim"):
// the patient's motion law (breathing, drift, shift, rest pose), the three
// rigid bodies and the pointer, the camera's noise, its measurement volume,
// occlusion, and the ground-truth datagrams.
//
// Oracles: the plant's own MuJoCo body pose (mujoco_plant_pose) for the
// patient's motion, fitted here by least squares and zero crossings; an
// independent MuJoCo instance of the model file for the marker sites'
// camera-frame poses; closed-form geometry for the volume and the line of
// sight; the datagram decoded from the byte layout of docs/plant.md.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

extern "C" {
#include "hal.h"
#include "mujoco_plant.h"
}

namespace {

using Vec6 = std::array<double, 6>;
using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

const char *const kModelPath = MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml";
constexpr double kPeriod = 0.001;
constexpr uint64_t kStepNs = 650000;
constexpr Vec6 kWork = {0.0, 0.5236, 1.5708, 0.0, 1.0472, 0.0};

hal_options options(uint64_t seed = 1) {
  hal_options o;
  hal_options_default(&o);
  for (int i = 0; i < 6; i++) o.q0[i] = kWork[i];
  o.seed = seed;
  return o;
}

class Plant {
 public:
  explicit Plant(const hal_options &o) : inst_(hal_mujoco_instance()) { rc_ = hal_open(inst_, &o); }
  ~Plant() { hal_close(inst_); }
  Plant(const Plant &) = delete;
  Plant &operator=(const Plant &) = delete;
  int rc() const { return rc_; }
  hal_instance *inst() const { return inst_; }
  // One period, brakes on, servo off: the arm holds its pose.
  void cycle() {
    hal_robot_command c;
    std::memset(&c, 0, sizeof c);
    EXPECT_EQ(hal_robot_write(inst_, &c), HAL_OK);
    EXPECT_EQ(hal_sim_step(inst_, kPeriod), HAL_OK);
  }
  Eigen::Vector3d bodyPos(const char *name) const {
    double p[3], q[4];
    EXPECT_EQ(mujoco_plant_pose(inst_, 0, name, p, q), HAL_OK);
    return Eigen::Vector3d(p);
  }
  uint64_t now() const {
    hal_robot_state s;
    EXPECT_EQ(hal_robot_read(inst_, &s), HAL_OK);
    return s.stamp_ns;
  }

 private:
  hal_instance *inst_;
  int rc_;
};

#define ASSERT_OPEN(p) ASSERT_EQ((p).rc(), HAL_OK) << hal_strerror((p).rc())

hal_patient_cmd patient(hal_patient_op op, double a = 0, double b = 0, double c = 0, double d = 0,
                        double e = 0, double f = 0) {
  hal_patient_cmd m;
  m.op = op;
  const double v[6] = {a, b, c, d, e, f};
  for (int i = 0; i < 6; i++) m.v[i] = v[i];
  return m;
}

// An independent MuJoCo instance: site poses at the arm's pose, with the
// mocap bodies placed as a test says.
struct Oracle {
  mjModel *m = nullptr;
  mjData *d = nullptr;
  Oracle() {
    char err[512] = "";
    m = mj_loadXML(kModelPath, nullptr, err, sizeof err);
    if (m) d = mj_makeData(m);
    if (d) at();
  }
  ~Oracle() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  Oracle(const Oracle &) = delete;
  Oracle &operator=(const Oracle &) = delete;
  void at() {
    for (int i = 0; i < 6; i++) d->qpos[i] = kWork[i];
    mj_kinematics(m, d);
  }
  void mocap(const char *body, const double p[3], const double q[4]) {
    const int b = mj_name2id(m, mjOBJ_BODY, body), k = m->body_mocapid[b];
    for (int i = 0; i < 3; i++) d->mocap_pos[3 * k + i] = p[i];
    for (int i = 0; i < 4; i++) d->mocap_quat[4 * k + i] = q[i];
    at();
  }
  int site(const char *n) const { return mj_name2id(m, mjOBJ_SITE, n); }
  Eigen::Vector3d pos(const char *n) const { return Eigen::Vector3d(d->site_xpos + 3 * site(n)); }
  Mat3 rot(const char *n) const { return Mat3(d->site_xmat + 9 * site(n)); }
  // The site's position in the camera frame.
  Eigen::Vector3d inCamera(const char *n) const {
    return rot("nav_camera").transpose() * (pos(n) - pos("nav_camera"));
  }
  Eigen::Vector3d toCamera(const Eigen::Vector3d &w) const {
    return rot("nav_camera").transpose() * (w - pos("nav_camera"));
  }
  Eigen::Vector3d fromCamera(const Eigen::Vector3d &c) const {
    return pos("nav_camera") + rot("nav_camera") * c;
  }
  Eigen::Vector4d quatInCamera(const char *n) const {
    const Mat3 R = rot("nav_camera").transpose() * rot(n);
    double q[4];
    mju_mat2Quat(q, R.data());
    if (q[0] < 0)
      for (double &x : q) x = -x;
    return Eigen::Vector4d(q[0], q[1], q[2], q[3]);
  }
};

bool readFrame(Plant &p, hal_nav_frame *f) { return hal_nav_read(p.inst(), f) == HAL_OK; }

}  // namespace

// ---------------------------------------------------------------------------
// The patient's motion law, from the plant's own MuJoCo body pose

TEST(MujocoNavPatient, BreathesAlongTheSurfaceNormalWithTheGivenAmplitudeAndFrequency) {
  Plant p(options());
  ASSERT_OPEN(p);
  p.cycle();
  const Eigen::Vector3d rest = p.bodyPos("patient");
  const hal_patient_cmd c = patient(HAL_PATIENT_BREATHE, 5e-3, 0.2);
  ASSERT_EQ(hal_sim_patient(p.inst(), &c), HAL_OK);
  // 10 s = two breaths; the pose of each period's last step (plant time
  // now - one step) against its time.
  std::vector<double> t, z;
  double off_normal = 0;
  for (int k = 0; k < 10000; k++) {
    p.cycle();
    const Eigen::Vector3d d = p.bodyPos("patient") - rest;
    t.push_back((double)(p.now() - kStepNs) * 1e-9);
    z.push_back(d.z());  // the box's rest pose is upright: the normal is +z
    off_normal = std::max(off_normal, std::hypot(d.x(), d.y()));
  }
  EXPECT_LT(off_normal, 1e-12) << "moves along the normal only";
  // Amplitude: half of peak to peak.
  const double hi = *std::max_element(z.begin(), z.end()), lo = *std::min_element(z.begin(), z.end());
  EXPECT_NEAR((hi - lo) / 2, 5e-3, 1e-6);
  // Frequency: zero crossings (two per period) over the run.
  std::vector<double> up;
  for (size_t i = 1; i < z.size(); i++)
    if ((z[i - 1] < 0) != (z[i] < 0)) up.push_back(t[i]);
  ASSERT_GE(up.size(), 3u);
  const double f_zc = (double)(up.size() - 1) / (2 * (up.back() - up.front()));
  EXPECT_NEAR(f_zc, 0.2, 1e-3);
  // Least squares of z = a sin(w t') + b cos(w t') at the fitted frequency,
  // t' from the command: a = 5 mm, b = 0 (it starts at the rest pose).
  const double w = 2 * M_PI * 0.2, t0 = t.front() - 1e-3;
  Eigen::MatrixXd A(z.size(), 2);
  Eigen::VectorXd y(z.size());
  for (size_t i = 0; i < z.size(); i++) {
    A(i, 0) = std::sin(w * (t[i] - t0));
    A(i, 1) = std::cos(w * (t[i] - t0));
    y(i) = z[i];
  }
  const Eigen::Vector2d ab = A.colPivHouseholderQr().solve(y);
  EXPECT_NEAR(ab(0), 5e-3, 2e-5);
  EXPECT_NEAR(ab(1), 0.0, 2e-5);
  std::printf("[ patient  ] breathing: amplitude %.4f mm, %.4f Hz (zero crossings), fit a %.4f mm b %.4f mm\n",
              1e3 * (hi - lo) / 2, f_zc, 1e3 * ab(0),
              1e3 * ab(1));
}

TEST(MujocoNavPatient, DriftShiftStillAndRestPose) {
  Plant p(options());
  ASSERT_OPEN(p);
  p.cycle();
  const Eigen::Vector3d rest = p.bodyPos("patient");
  const hal_patient_cmd drift = patient(HAL_PATIENT_DRIFT, 1e-3, -2e-3, 0);
  ASSERT_EQ(hal_sim_patient(p.inst(), &drift), HAL_OK);
  const uint64_t t0 = p.now();
  for (int k = 0; k < 2000; k++) p.cycle();
  const double dt = (double)(p.now() - kStepNs - t0) * 1e-9;
  Eigen::Vector3d d = p.bodyPos("patient") - rest;
  EXPECT_NEAR(d.x(), 1e-3 * dt, 1e-9);
  EXPECT_NEAR(d.y(), -2e-3 * dt, 1e-9);
  EXPECT_NEAR(d.z(), 0.0, 1e-12);
  // A sudden 10 mm shift: in the very next step.
  const hal_patient_cmd still = patient(HAL_PATIENT_STILL);
  ASSERT_EQ(hal_sim_patient(p.inst(), &still), HAL_OK);
  p.cycle();
  const Eigen::Vector3d before = p.bodyPos("patient");
  const hal_patient_cmd shift = patient(HAL_PATIENT_SHIFT, 0, 0, 10e-3);
  ASSERT_EQ(hal_sim_patient(p.inst(), &shift), HAL_OK);
  p.cycle();
  d = p.bodyPos("patient") - before;
  EXPECT_NEAR(d.norm(), 10e-3, 1e-12);
  EXPECT_NEAR(d.z(), 10e-3, 1e-12);
  for (int k = 0; k < 500; k++) p.cycle();
  EXPECT_NEAR((p.bodyPos("patient") - before).z(), 10e-3, 1e-12) << "still: stays";
  // A rest pose: position and roll-pitch-yaw, and breathing along its new normal.
  const hal_patient_cmd pose = patient(HAL_PATIENT_POSE, 0.6, 0.1, 0.25, 0, 0, M_PI / 2);
  ASSERT_EQ(hal_sim_patient(p.inst(), &pose), HAL_OK);
  p.cycle();
  double pp[3], q[4];
  ASSERT_EQ(mujoco_plant_pose(p.inst(), 0, "patient", pp, q), HAL_OK);
  EXPECT_NEAR(pp[0], 0.6, 1e-12);
  EXPECT_NEAR(pp[1], 0.1, 1e-12);
  EXPECT_NEAR(pp[2], 0.25, 1e-12);
  EXPECT_NEAR(std::fabs(q[0]), std::cos(M_PI / 4), 1e-12);
  EXPECT_NEAR(std::fabs(q[3]), std::sin(M_PI / 4), 1e-12);
  // Refused: negative amplitude, an amplitude without frequency, NaN, a huge drift.
  for (const hal_patient_cmd &bad :
       {patient(HAL_PATIENT_BREATHE, -1e-3, 0.2), patient(HAL_PATIENT_BREATHE, 5e-3, 0),
        patient(HAL_PATIENT_BREATHE, NAN, 0.2), patient(HAL_PATIENT_DRIFT, 1, 0, 0),
        patient((hal_patient_op)9)})
    EXPECT_EQ(hal_sim_patient(p.inst(), &bad), HAL_EINVAL);
}

TEST(MujocoNavPatient, TheCameraSeesThePatientBreathe) {
  // The patient marker in the frames (noise-free), back in the world
  // through the oracle's camera pose, follows the body's law too.
  Plant p(options());
  ASSERT_OPEN(p);
  Oracle o;
  ASSERT_NE(o.d, nullptr);
  const Eigen::Vector3d marker0 = o.pos("patient_marker");
  const hal_patient_cmd c = patient(HAL_PATIENT_BREATHE, 5e-3, 0.2);
  ASSERT_EQ(hal_sim_patient(p.inst(), &c), HAL_OK);
  const uint64_t t0 = p.now();
  int frames = 0;
  for (int k = 0; k < 6000; k++) {
    p.cycle();
    hal_nav_frame f;
    if (!readFrame(p, &f)) continue;
    frames++;
    ASSERT_EQ(f.n_bodies, 3u);
    ASSERT_TRUE(f.body[HAL_NAV_PATIENT].status & HAL_NAV_B_VALID);
    const Eigen::Vector3d w = o.fromCamera(Eigen::Vector3d(f.body[HAL_NAV_PATIENT].p));
    const double t = (double)(f.stamp_ns - t0) * 1e-9;
    const double expect = 5e-3 * std::sin(2 * M_PI * 0.2 * t);
    EXPECT_NEAR(w.z() - marker0.z(), expect, 1e-9) << "t " << t;
    EXPECT_NEAR(w.x(), marker0.x(), 1e-9);
    EXPECT_EQ(f.frame_number, f.seq);
  }
  EXPECT_NEAR(frames, 360, 1);
}

// ---------------------------------------------------------------------------
// Bodies, pointer, noise

TEST(MujocoNavBodies, ThreeBodiesAtTheirSitePosesAndThePointerWhereItIsPut) {
  Plant p(options());
  ASSERT_OPEN(p);
  Oracle o;
  ASSERT_NE(o.d, nullptr);
  // The pointer's tip on fiducial 2, its shaft tilted 20 deg about x.
  const Eigen::Vector3d fid = o.pos("fiducial_2");
  const double q[4] = {std::cos(M_PI / 18), std::sin(M_PI / 18), 0, 0};
  ASSERT_EQ(hal_sim_set_pointer(p.inst(), fid.data(), q), HAL_OK);
  o.mocap("pointer", fid.data(), q);
  EXPECT_LT((o.pos("pointer_tip") - fid).norm(), 1e-12);
  hal_nav_frame f;
  int n = 0;
  for (int k = 0; k < 100; k++) {
    p.cycle();
    if (!readFrame(p, &f)) continue;
    n++;
    const char *site[3] = {"tool_marker", "patient_marker", "pointer_marker"};
    for (int b = 0; b < 3; b++) {
      ASSERT_EQ(f.body[b].status & (HAL_NAV_B_VALID | HAL_NAV_B_MISSING | HAL_NAV_B_OUT_OF_VOLUME),
                (uint32_t)HAL_NAV_B_VALID)
          << site[b];
      EXPECT_EQ(f.body[b].valid, 1);
      EXPECT_EQ(f.body[b].handle, b + 1);
      EXPECT_EQ(f.body[b].rms, 0.0) << "no noise: a perfect fit";
      const Eigen::Vector3d pc = o.inCamera(site[b]);
      const Eigen::Vector4d qc = o.quatInCamera(site[b]);
      for (int i = 0; i < 3; i++) EXPECT_NEAR(f.body[b].p[i], pc(i), 1e-6) << site[b];
      // the held arm sags by ~1e-7 rad on its brakes: 1e-6
      for (int i = 0; i < 4; i++) EXPECT_NEAR(f.body[b].q[i], qc(i), 1e-6) << site[b];
    }
  }
  EXPECT_EQ(n, 6);
  double pp[3], pq[4];
  ASSERT_EQ(mujoco_plant_pose(p.inst(), 1, "pointer_tip", pp, pq), HAL_OK);
  for (int i = 0; i < 3; i++) EXPECT_NEAR(pp[i], fid(i), 1e-12);
  const double bad[3] = {NAN, 0, 0}, zero_q[4] = {0, 0, 0, 0};
  EXPECT_EQ(hal_sim_set_pointer(p.inst(), bad, q), HAL_EINVAL);
  EXPECT_EQ(hal_sim_set_pointer(p.inst(), fid.data(), zero_q), HAL_EINVAL);
}

TEST(MujocoNavBodies, NoiseHasTheConfigured3dRms) {
  hal_options opt = options(5);
  opt.nav_noise_sigma = 0.25e-3;
  Plant p(opt);
  ASSERT_OPEN(p);
  Oracle o;
  ASSERT_NE(o.d, nullptr);
  const char *site[3] = {"tool_marker", "patient_marker", "pointer_marker"};
  double sum2[3] = {}, mean[3][3] = {};
  int n = 0;
  for (int k = 0; k < 60000; k++) {
    p.cycle();
    hal_nav_frame f;
    if (!readFrame(p, &f)) continue;
    n++;
    for (int b = 0; b < 3; b++) {
      ASSERT_TRUE(f.body[b].valid);
      EXPECT_EQ(f.body[b].rms, 0.25e-3);
      const Eigen::Vector3d e = Eigen::Vector3d(f.body[b].p) - o.inCamera(site[b]);
      sum2[b] += e.squaredNorm();
      for (int i = 0; i < 3; i++) mean[b][i] += e(i);
    }
  }
  ASSERT_EQ(n, 3600);
  for (int b = 0; b < 3; b++) {
    const double rms = std::sqrt(sum2[b] / n);
    // 3 n squared normals: the RMS's relative standard error is 1 / sqrt(6 n) = 0.7 %
    EXPECT_NEAR(rms / 0.25e-3, 1.0, 0.03) << site[b];
    for (int i = 0; i < 3; i++)
      EXPECT_NEAR(mean[b][i] / n, 0.0, 4 * 0.25e-3 / std::sqrt(3.0 * n)) << site[b] << " axis " << i;
    std::printf("[ nav noise] %s: 3D RMS %.4f mm over %d frames\n", site[b], 1e3 * rms, n);
  }
}

// ---------------------------------------------------------------------------
// Measurement volume and occlusion

TEST(MujocoNavVolume, OutOfVolumeAndPartialByTheConeAndPlanes) {
  Plant p(options());
  ASSERT_OPEN(p);
  Oracle o;
  ASSERT_NE(o.d, nullptr);
  // Pointer marker positions in the camera frame, and the status each must
  // have (cone 30 deg about +z, z = 0.95 .. 3.0 m, margins 20 mm and 1 deg).
  struct Case {
    Eigen::Vector3d c;
    uint32_t want;
  };
  const double t29 = std::tan(29.5 * M_PI / 180), t31 = std::tan(31 * M_PI / 180);
  const Case cases[] = {
      {{0.0, 0.0, 1.7}, HAL_NAV_B_VALID},
      {{0.0, 0.0, 0.96}, HAL_NAV_B_VALID | HAL_NAV_B_PARTIAL},
      {{0.0, 0.0, 0.90}, HAL_NAV_B_OUT_OF_VOLUME},
      // far out along the axis is below the floor (which would occlude): up (-y) a little
      {{0.0, -1.2, 2.99}, HAL_NAV_B_VALID | HAL_NAV_B_PARTIAL},
      {{0.0, -1.2, 3.10}, HAL_NAV_B_OUT_OF_VOLUME},
      {{1.5 * t29, 0.0, 1.5}, HAL_NAV_B_VALID | HAL_NAV_B_PARTIAL},
      {{0.0, -1.5 * t31, 1.5}, HAL_NAV_B_OUT_OF_VOLUME},
      {{0.0, 0.0, -1.0}, HAL_NAV_B_OUT_OF_VOLUME},
  };
  const double q_id[4] = {1, 0, 0, 0};
  const Eigen::Vector3d tip_to_marker = o.pos("pointer_marker") - o.pos("pointer_tip");
  for (const Case &k : cases) {
    // the tip such that the marker lands at k.c (the pointer upright)
    const Eigen::Vector3d tip = o.fromCamera(k.c) - tip_to_marker;
    ASSERT_EQ(hal_sim_set_pointer(p.inst(), tip.data(), q_id), HAL_OK);
    hal_nav_frame f;
    bool got = false;
    for (int i = 0; i < 40 && !got; i++) {
      p.cycle();
      got = readFrame(p, &f);
    }
    // two frames: the first may have been captured before the move
    got = false;
    for (int i = 0; i < 40 && !got; i++) {
      p.cycle();
      got = readFrame(p, &f);
    }
    ASSERT_TRUE(got);
    const hal_nav_body &b = f.body[HAL_NAV_POINTER];
    EXPECT_EQ(b.status, k.want) << "marker at " << k.c.transpose();
    EXPECT_EQ(b.valid, (k.want & HAL_NAV_B_VALID) ? 1 : 0);
    if (b.valid) {
      for (int i = 0; i < 3; i++) EXPECT_NEAR(b.p[i], k.c(i), 1e-9);
    }
    EXPECT_TRUE(f.body[HAL_NAV_PATIENT].valid) << "the others unaffected";
  }
}

TEST(MujocoNavVolume, ABodyOnTheLineOfSightOccludesAMarker) {
  Plant p(options());
  ASSERT_OPEN(p);
  Oracle o;
  ASSERT_NE(o.d, nullptr);
  // The pointer's shaft (vertical, 0 .. 0.15 m above its tip) put across
  // the line of sight from the camera to the patient marker, 70 % of the
  // way (1.25 m from the camera: the pointer's marker is in the volume).
  const Eigen::Vector3d cam = o.pos("nav_camera"), pm = o.pos("patient_marker");
  const Eigen::Vector3d x = cam + 0.7 * (pm - cam);
  const Eigen::Vector3d tip = x - Eigen::Vector3d(0, 0, 0.07);
  const double q_id[4] = {1, 0, 0, 0};
  auto frameAfterMove = [&](hal_nav_frame *f) {
    int got = 0;
    for (int i = 0; i < 80 && got < 2; i++) {
      p.cycle();
      if (readFrame(p, f)) got++;
    }
    return got == 2;
  };
  hal_nav_frame f;
  ASSERT_EQ(hal_sim_set_pointer(p.inst(), tip.data(), q_id), HAL_OK);
  ASSERT_TRUE(frameAfterMove(&f));
  EXPECT_EQ(f.body[HAL_NAV_PATIENT].status, (uint32_t)HAL_NAV_B_MISSING);
  EXPECT_EQ(f.body[HAL_NAV_PATIENT].valid, 0);
  EXPECT_TRUE(f.body[HAL_NAV_POINTER].valid) << "the pointer itself is seen";
  EXPECT_TRUE(f.body[HAL_NAV_ROBOT].valid);
  // 5 cm aside (across the line of sight, horizontally): seen again.
  const Eigen::Vector3d los = (pm - cam).normalized();
  const Eigen::Vector3d side = los.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d tip2 = tip + 0.05 * side;
  ASSERT_EQ(hal_sim_set_pointer(p.inst(), tip2.data(), q_id), HAL_OK);
  ASSERT_TRUE(frameAfterMove(&f));
  EXPECT_EQ(f.body[HAL_NAV_PATIENT].status, (uint32_t)HAL_NAV_B_VALID);
  // An injected occlusion of the robot's RB and the pointer; then cleared.
  ASSERT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_NAV_OCCLUDE, (1 << HAL_NAV_ROBOT) | (1 << HAL_NAV_POINTER)),
            HAL_OK);
  ASSERT_TRUE(frameAfterMove(&f));
  EXPECT_EQ(f.body[HAL_NAV_ROBOT].status, (uint32_t)HAL_NAV_B_MISSING);
  EXPECT_EQ(f.body[HAL_NAV_POINTER].status, (uint32_t)HAL_NAV_B_MISSING);
  EXPECT_EQ(f.body[HAL_NAV_PATIENT].status, (uint32_t)HAL_NAV_B_VALID);
  ASSERT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_NAV_OCCLUDE, 0), HAL_OK);
  ASSERT_TRUE(frameAfterMove(&f));
  EXPECT_EQ(f.body[HAL_NAV_ROBOT].status, (uint32_t)HAL_NAV_B_VALID);
  EXPECT_EQ(hal_sim_inject(p.inst(), HAL_INJECT_NAV_OCCLUDE, 8), HAL_EINVAL);
}

// ---------------------------------------------------------------------------
// Ground-truth datagrams

namespace {

uint32_t u32(const uint8_t *b) { return b[0] | b[1] << 8 | b[2] << 16 | (uint32_t)b[3] << 24; }
uint64_t u64(const uint8_t *b) { return u32(b) | (uint64_t)u32(b + 4) << 32; }
double f64(const uint8_t *b) {
  const uint64_t v = u64(b);
  double x;
  std::memcpy(&x, &v, sizeof x);
  return x;
}

}  // namespace

TEST(MujocoNavTruth, OneDatagramPerFrameNoiseFreeWithTheDocumentedLayout) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, (sockaddr *)&a, sizeof a), 0);
  socklen_t len = sizeof a;
  ASSERT_EQ(getsockname(fd, (sockaddr *)&a, &len), 0);
  int big = 1 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  const std::string addr = "127.0.0.1:" + std::to_string(ntohs(a.sin_port));

  hal_options opt = options(3);
  opt.nav_noise_sigma = 0.5e-3;  // the frames are noisy, the truth is not
  opt.nav_latency = 0.02;
  opt.nav_truth_udp = addr.c_str();
  Oracle o;
  ASSERT_NE(o.d, nullptr);
  std::vector<hal_nav_frame> frames;
  uint64_t sent = 0, failed = 0;
  {
    Plant p(opt);
    ASSERT_OPEN(p);
    hal_inject_kind k = HAL_INJECT_NAV_OCCLUDE;
    for (int i = 0; i < 1000; i++) {
      if (i == 500) {
        ASSERT_EQ(hal_sim_inject(p.inst(), k, 1 << HAL_NAV_POINTER), HAL_OK);
      }
      p.cycle();
      hal_nav_frame f;
      if (readFrame(p, &f)) frames.push_back(f);
    }
    ASSERT_EQ(mujoco_plant_truth_stats(p.inst(), &sent, &failed), HAL_OK);
  }
  EXPECT_EQ(failed, 0u);
  EXPECT_EQ(sent, 60u) << "one per captured frame in 1 s";
  const char *site[3] = {"tool_marker", "patient_marker", "pointer_marker"};
  std::vector<std::vector<uint8_t>> dg;
  uint8_t buf[2048];
  for (;;) {
    const ssize_t n = recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n < 0) break;
    dg.emplace_back(buf, buf + n);
  }
  close(fd);
  ASSERT_EQ(dg.size(), 60u);
  // Frames are delivered 20 ms after capture: the first 59 - 1 truths have a frame.
  size_t matched = 0;
  for (size_t i = 0; i < dg.size(); i++) {
    const uint8_t *b = dg[i].data();
    ASSERT_EQ(dg[i].size(), 16u + 3 * 68u);
    EXPECT_EQ(u32(b), 0x5442524Du);
    EXPECT_EQ(std::memcmp(b, "MRBT", 4), 0) << "magic spells MRBT";
    EXPECT_EQ(b[4] | b[5] << 8, 1);
    EXPECT_EQ(b[6] | b[7] << 8, 3);
    const uint64_t stamp = u64(b + 8);
    EXPECT_EQ(stamp % kStepNs, 0u) << "plant time: whole steps";
    for (uint32_t r = 0; r < 3; r++) {
      const uint8_t *rec = b + 16 + 68 * r;
      EXPECT_EQ(u32(rec), r);
      const bool occluded = r == HAL_NAV_POINTER && stamp >= 500000000u;
      EXPECT_EQ(u32(rec + 4), occluded ? 0u : 1u) << "record " << r << " at " << stamp;
      const Eigen::Vector3d pc = o.inCamera(site[r]);
      const Eigen::Vector4d qc = o.quatInCamera(site[r]);
      for (int k = 0; k < 3; k++) EXPECT_NEAR(f64(rec + 8 + 8 * k), pc(k), 1e-6);
      for (int k = 0; k < 4; k++) EXPECT_NEAR(f64(rec + 32 + 8 * k), qc(k), 1e-6);
    }
    for (const hal_nav_frame &f : frames) {
      if (f.stamp_ns != stamp) continue;
      matched++;
      // the frame is the truth plus noise (0.5 mm 3D RMS: within 3 mm)
      for (int k = 0; k < 3; k++) {
        const double e = f.body[HAL_NAV_PATIENT].p[k] - f64(b + 16 + 68 + 8 + 8 * k);
        EXPECT_LT(std::fabs(e), 3e-3);
      }
    }
  }
  EXPECT_EQ(matched, frames.size()) << "every frame has its truth, same stamp";
  EXPECT_NEAR((double)frames.size(), 59.0, 1.0);
}

TEST(MujocoNavTruth, BadAddressIsRefusedAtOpenAndOffByDefault) {
  for (const char *bad : {"127.0.0.1", "127.0.0.1:0", "127.0.0.1:70000", "nohost:1234", ":99", "1.2.3.4:x"}) {
    hal_options opt = options();
    opt.nav_truth_udp = bad;
    Plant p(opt);
    EXPECT_EQ(p.rc(), HAL_EINVAL) << bad;
  }
  Plant p(options());
  ASSERT_OPEN(p);
  for (int i = 0; i < 100; i++) p.cycle();
  uint64_t sent = 1, failed = 1;
  ASSERT_EQ(mujoco_plant_truth_stats(p.inst(), &sent, &failed), HAL_OK);
  EXPECT_EQ(sent, 0u);
  EXPECT_EQ(failed, 0u);
}

TEST(MujocoNavPatient, MotionIsDeterministic) {
  auto run = [](std::vector<double> *out) {
    hal_options opt = options(9);
    opt.nav_noise_sigma = 0.25e-3;
    Plant p(opt);
    ASSERT_OPEN(p);
    const hal_patient_cmd b = patient(HAL_PATIENT_BREATHE, 5e-3, 0.2);
    const hal_patient_cmd d = patient(HAL_PATIENT_DRIFT, 0.2e-3, 0, 0);
    ASSERT_EQ(hal_sim_patient(p.inst(), &b), HAL_OK);
    for (int k = 0; k < 1500; k++) {
      if (k == 700) {
        ASSERT_EQ(hal_sim_patient(p.inst(), &d), HAL_OK);
      }
      p.cycle();
      hal_nav_frame f;
      if (readFrame(p, &f))
        for (int bb = 0; bb < 3; bb++) out->insert(out->end(), f.body[bb].p, f.body[bb].p + 3);
    }
  };
  std::vector<double> a, b;
  run(&a);
  run(&b);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}
