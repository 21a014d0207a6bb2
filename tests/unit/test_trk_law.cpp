// The patient-tracking law (firmware/nav/trk_law.c, thesis 4.5.6, Fig. 4.18)
// against Eigen: the rigid-motion helpers, the relation fixed at the start,
// and a closed loop with a breathing patient seen by a 60 Hz camera with
// 20 ms latency, whose true tool-patient error is computed with Eigen.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_support.hpp"

extern "C" {
#include "kin/kin_quat.h"
#include "nav/trk_law.h"
}

using namespace modicas_test;

namespace {

Eigen::Isometry3d toIso(const kin_pose &T) {
  Eigen::Isometry3d r = Eigen::Isometry3d::Identity();
  r.linear() = toEigen(T.R);
  r.translation() = Eigen::Vector3d(T.p.v[0], T.p.v[1], T.p.v[2]);
  return r;
}

kin_pose fromIso(const Eigen::Isometry3d &T) {
  kin_pose r;
  Eigen::Matrix3d R = T.linear();
  r.R = fromEigen(R);
  for (int i = 0; i < 3; i++) r.p.v[i] = T.translation()[i];
  return r;
}

Eigen::Isometry3d randomPose(std::mt19937_64 &rng, double scale = 1.0) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = scale * Eigen::Vector3d(n(rng), n(rng), n(rng));
  return T;
}

double angleOf(const Eigen::Matrix3d &R) { return Eigen::AngleAxisd(R).angle(); }

// The scene of Fig. 4.17: camera 1.5 m from the base, looking at the patient.
struct Scene {
  Eigen::Isometry3d base_T_cam, base_T_mp0, mp_T_tcp;
  Scene() {
    base_T_cam = Eigen::Translation3d(1.6, -1.0, 1.5) *
                 Eigen::AngleAxisd(2.4, Eigen::Vector3d(0.3, -0.5, 0.8).normalized());
    base_T_mp0 = Eigen::Translation3d(0.65, -0.15, 0.2) *
                 Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
    mp_T_tcp = Eigen::Translation3d(-0.03, 0.1, 0.12) *
               Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
  }
  // breathing: amp [m] along the patient's z at f [Hz], with a small roll
  Eigen::Isometry3d patient(double t, double amp, double f, double roll_amp) const {
    double s = std::sin(2 * M_PI * f * t);
    return base_T_mp0 * Eigen::Translation3d(0, 0, amp * s) *
           Eigen::AngleAxisd(roll_amp * s, Eigen::Vector3d::UnitX());
  }
};

struct LoopResult {
  double rms_pos = 0, max_pos = 0, max_ori = 0;
  trk_status last = TRK_TRACKING;
};

// 1 kHz cycle; the TCP follows the commanded twist exactly (an ideal arm);
// the camera samples the true patient pose every 1/60 s, delivered latency
// later. Errors from t = 2 s on (after the start transient).
LoopResult runLoop(const Scene &sc, uint8_t compensate, double latency, double amp, double f,
                   double roll, double noise_m, double T_end = 10.0) {
  trk_params p;
  trk_params_default(&p);
  p.compensate = compensate;
  trk_state s;
  kin_pose bTc = fromIso(sc.base_T_cam);
  Eigen::Isometry3d tcp = sc.base_T_mp0 * sc.mp_T_tcp;
  kin_pose cTm0 = fromIso(sc.base_T_cam.inverse() * sc.base_T_mp0);
  kin_pose btcp = fromIso(tcp);
  EXPECT_EQ(trk_start(&s, &p, &bTc, &cTm0, 0, &btcp), 0);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, noise_m);
  const double dt = 1e-3, frame = 1.0 / 60.0;
  int next_frame = 1;
  LoopResult r;
  double sum2 = 0;
  int cnt = 0;
  for (int k = 1; k * dt <= T_end; k++) {
    double t = k * dt;
    uint64_t now = (uint64_t)llround(t * 1e9);
    // a frame captured at next_frame*frame arrives latency later
    while (next_frame * frame + latency <= t + 1e-12) {
      double tc = next_frame * frame;
      Eigen::Isometry3d m = sc.patient(tc, amp, f, roll);
      if (noise_m > 0) m.translation() += Eigen::Vector3d(n(rng), n(rng), n(rng));
      kin_pose cTm = fromIso(sc.base_T_cam.inverse() * m);
      trk_sample(&s, &cTm, (uint64_t)llround(tc * 1e9));
      next_frame++;
    }
    double tw[6];
    kin_pose des;
    kin_pose cur = fromIso(tcp);
    r.last = trk_step(&s, now, &cur, tw, &des);
    // integrate the ideal TCP
    kin_vec3 v = {{tw[0], tw[1], tw[2]}}, w = {{tw[3], tw[4], tw[5]}};
    kin_pose nxt;
    trk_pose_advance(&cur, &v, &w, dt, &nxt);
    tcp = toIso(nxt);
    if (t >= 2.0) {
      Eigen::Isometry3d want = sc.patient(t + dt, amp, f, roll) * sc.mp_T_tcp;
      double e = (want.translation() - tcp.translation()).norm();
      double eo = angleOf(want.linear().transpose() * tcp.linear());
      sum2 += e * e;
      cnt++;
      r.max_pos = std::max(r.max_pos, e);
      r.max_ori = std::max(r.max_ori, eo);
    }
  }
  r.rms_pos = std::sqrt(sum2 / std::max(cnt, 1));
  return r;
}

}  // namespace

TEST(TrkLaw, PoseInverseAndAdvanceMatchEigen) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < 500; k++) {
    Eigen::Isometry3d T = randomPose(rng);
    kin_pose t = fromIso(T), ti;
    trk_pose_inverse(&t, &ti);
    EXPECT_LT((toIso(ti).matrix() - T.inverse().matrix()).norm(), 1e-12);
    Eigen::Vector3d v(n(rng), n(rng), n(rng)), w(n(rng), n(rng), n(rng));
    double dt = 0.01 + 0.05 * std::abs(n(rng));
    kin_vec3 kv = {{v[0], v[1], v[2]}}, kw = {{w[0], w[1], w[2]}};
    kin_pose a;
    trk_pose_advance(&t, &kv, &kw, dt, &a);
    Eigen::Matrix3d R = Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix() *
                        T.linear();
    EXPECT_LT((toEigen(a.R) - R).norm(), 1e-12);
    EXPECT_LT((toIso(a).translation() - (T.translation() + v * dt)).norm(), 1e-12);
  }
}

TEST(TrkLaw, StartFixesTheToolPatientRelation) {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 100; k++) {
    Eigen::Isometry3d bTc = randomPose(rng), cTm = randomPose(rng), bTt = randomPose(rng);
    trk_params p;
    trk_params_default(&p);
    trk_state s;
    kin_pose a = fromIso(bTc), b = fromIso(cTm), c = fromIso(bTt);
    ASSERT_EQ(trk_start(&s, &p, &a, &b, 100, &c), 0);
    Eigen::Isometry3d want = (bTc * cTm).inverse() * bTt;
    EXPECT_LT((toIso(s.mp_T_tcp).matrix() - want.matrix()).norm(), 1e-12);
    // with the patient still, the desired pose is where the tool is: zero twist
    double tw[6];
    kin_pose des;
    EXPECT_EQ(trk_step(&s, 100 + 1000000, &c, tw, &des), TRK_TRACKING);
    for (double x : tw) EXPECT_NEAR(x, 0.0, 1e-9);
  }
}

TEST(TrkLaw, RejectsBadArgumentsAndOldSamples) {
  Scene sc;
  trk_params p;
  trk_params_default(&p);
  trk_state s;
  kin_pose bTc = fromIso(sc.base_T_cam), cTm = fromIso(sc.base_T_cam.inverse() * sc.base_T_mp0);
  kin_pose tcp = fromIso(sc.base_T_mp0 * sc.mp_T_tcp);
  trk_params bad = p;
  bad.v_max = -1;
  EXPECT_EQ(trk_start(&s, &bad, &bTc, &cTm, 0, &tcp), -1);
  bad = p;
  bad.alpha = 1.5;
  EXPECT_EQ(trk_start(&s, &bad, &bTc, &cTm, 0, &tcp), -1);
  kin_pose nanp = cTm;
  nanp.p.v[1] = NAN;
  EXPECT_EQ(trk_start(&s, &p, &bTc, &nanp, 0, &tcp), -1);
  ASSERT_EQ(trk_start(&s, &p, &bTc, &cTm, 1000, &tcp), 0);
  EXPECT_EQ(trk_sample(&s, &cTm, 1000), -1);  // not newer
  EXPECT_EQ(trk_sample(&s, &cTm, 500), -1);
  EXPECT_EQ(trk_sample(&s, &nanp, 2000), -1);
  EXPECT_EQ(trk_sample(&s, &cTm, 2000), TRK_TRACKING);
}

TEST(TrkLaw, BreathingPatientIsTrackedWithinAFractionOfAMillimetre) {
  Scene sc;
  // 5 mm at 0.2 Hz (issue 11's default) with 1 deg of roll, 20 ms latency
  LoopResult comp = runLoop(sc, 1, 0.020, 0.005, 0.2, 1.0 * M_PI / 180, 0.0);
  LoopResult raw = runLoop(sc, 0, 0.020, 0.005, 0.2, 1.0 * M_PI / 180, 0.0);
  std::printf("[ TRK ] compensated rms %.4f mm max %.4f mm %.4f deg; plain rms %.4f mm max %.4f mm\n",
              comp.rms_pos * 1e3, comp.max_pos * 1e3, comp.max_ori * 180 / M_PI,
              raw.rms_pos * 1e3, raw.max_pos * 1e3);
  EXPECT_EQ(comp.last, TRK_TRACKING);
  EXPECT_LT(comp.rms_pos, 0.3e-3);
  EXPECT_LT(comp.max_ori, 0.1 * M_PI / 180);
  // latency compensation helps: the plain law lags by the latency plus the
  // half frame, the extrapolation removes most of it
  EXPECT_LT(comp.rms_pos, 0.5 * raw.rms_pos);
  // with the camera's noise (0.25 mm RMS in 3D, the Vicra data sheet's figure) the
  // error stays within the aim
  LoopResult noisy = runLoop(sc, 1, 0.020, 0.005, 0.2, 0.0, 0.25e-3 / std::sqrt(3.0));
  std::printf("[ TRK ] with 0.25 mm noise: rms %.4f mm max %.4f mm\n", noisy.rms_pos * 1e3,
              noisy.max_pos * 1e3);
  EXPECT_EQ(noisy.last, TRK_TRACKING);
  EXPECT_LT(noisy.rms_pos, 0.3e-3);
}

TEST(TrkLaw, FarOrFastPatientStopsAndMissingSamplesHold) {
  Scene sc;
  trk_params p;
  trk_params_default(&p);
  kin_pose bTc = fromIso(sc.base_T_cam);
  kin_pose tcp = fromIso(sc.base_T_mp0 * sc.mp_T_tcp);
  auto cam = [&](const Eigen::Isometry3d &m) { return fromIso(sc.base_T_cam.inverse() * m); };
  const uint64_t ms = 1000000;
  // a slow drift beyond d_max (30 mm at 10 mm/s): stop, latched
  {
    trk_state s;
    kin_pose c0 = cam(sc.base_T_mp0);
    ASSERT_EQ(trk_start(&s, &p, &bTc, &c0, 0, &tcp), 0);
    int st = TRK_TRACKING;
    int k = 1;
    for (; k < 600 && st == TRK_TRACKING; k++) {
      kin_pose c = cam(Eigen::Translation3d(0.010 * k / 60.0, 0, 0) * sc.base_T_mp0);
      st = trk_sample(&s, &c, (uint64_t)k * 16666667);
    }
    EXPECT_EQ(st, TRK_STOP_DISTANCE);
    EXPECT_NEAR(0.010 * (k - 1) / 60.0, p.d_max, 0.0002);
    double tw[6];
    kin_pose des;
    // a sample back near the start does not release the latch
    kin_pose c = cam(sc.base_T_mp0);
    trk_sample(&s, &c, (uint64_t)(k + 1) * 16666667);
    EXPECT_EQ(trk_step(&s, (uint64_t)(k + 1) * 16666667 + ms, &tcp, tw, &des), TRK_STOP_DISTANCE);
    for (double x : tw) EXPECT_EQ(x, 0.0);
  }
  // a sudden 10 mm shift within one frame: 0.6 m/s > 50 mm/s: stop
  {
    trk_state s;
    kin_pose c0 = cam(sc.base_T_mp0);
    ASSERT_EQ(trk_start(&s, &p, &bTc, &c0, 0, &tcp), 0);
    kin_pose c1 = cam(Eigen::Translation3d(0, 0.010, 0) * sc.base_T_mp0);
    EXPECT_EQ(trk_sample(&s, &c1, 16666667), TRK_STOP_SPEED);
  }
  // no fresh sample for longer than hold_after: hold (zero twist), then resume
  {
    trk_state s;
    kin_pose c0 = cam(sc.base_T_mp0);
    ASSERT_EQ(trk_start(&s, &p, &bTc, &c0, 0, &tcp), 0);
    kin_pose c1 = cam(Eigen::Translation3d(0, 0, 0.001) * sc.base_T_mp0);
    ASSERT_EQ(trk_sample(&s, &c1, 100 * ms), TRK_TRACKING);
    double tw[6];
    kin_pose des;
    EXPECT_EQ(trk_step(&s, 150 * ms, &tcp, tw, &des), TRK_TRACKING);
    EXPECT_GT(std::abs(tw[2]), 0.0);
    EXPECT_EQ(trk_step(&s, 201 * ms, &tcp, tw, &des), TRK_HOLD);
    for (double x : tw) EXPECT_EQ(x, 0.0);
    ASSERT_EQ(trk_sample(&s, &c1, 210 * ms), TRK_TRACKING);
    EXPECT_EQ(trk_step(&s, 215 * ms, &tcp, tw, &des), TRK_TRACKING);
  }
}

TEST(TrkLaw, TwistIsClampedToTheTrkSpeedLimits) {
  Scene sc;
  trk_params p;
  trk_params_default(&p);
  trk_state s;
  kin_pose bTc = fromIso(sc.base_T_cam);
  kin_pose c0 = fromIso(sc.base_T_cam.inverse() * sc.base_T_mp0);
  // the tool 20 cm and 90 deg away from where the relation wants it
  Eigen::Isometry3d far = Eigen::Translation3d(0.2, 0, 0) * sc.base_T_mp0 * sc.mp_T_tcp *
                          Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY());
  kin_pose tcp0 = fromIso(sc.base_T_mp0 * sc.mp_T_tcp), tfar = fromIso(far);
  ASSERT_EQ(trk_start(&s, &p, &bTc, &c0, 0, &tcp0), 0);
  double tw[6];
  kin_pose des;
  ASSERT_EQ(trk_step(&s, 1000000, &tfar, tw, &des), TRK_TRACKING);
  EXPECT_NEAR(std::sqrt(tw[0] * tw[0] + tw[1] * tw[1] + tw[2] * tw[2]), p.v_max, 1e-12);
  EXPECT_NEAR(std::sqrt(tw[3] * tw[3] + tw[4] * tw[4] + tw[5] * tw[5]), p.w_max, 1e-12);
  // and it points toward the desired pose
  EXPECT_LT(tw[0], 0.0);
}

TEST(TrkLaw, FilterLearnsAConstantTwistAndExtrapolatesExactly) {
  // the patient moves with a constant twist (a screw motion); the filtered
  // twist converges to it and the pose extrapolated over the latency equals
  // the true pose (computed with Eigen) at that time
  Scene sc;
  trk_params p;
  trk_params_default(&p);
  p.v_patient_max = 1.0;
  p.d_max = 1.0;
  const Eigen::Vector3d v(0.004, -0.003, 0.002), w(0.02, 0.05, -0.03);
  auto truth = [&](double t) {
    Eigen::Isometry3d T = sc.base_T_mp0;
    T.linear() = Eigen::AngleAxisd(w.norm() * t, w.normalized()).toRotationMatrix() *
                 sc.base_T_mp0.linear();
    T.translation() += v * t;
    return T;
  };
  trk_state s;
  kin_pose bTc = fromIso(sc.base_T_cam);
  kin_pose tcp = fromIso(sc.base_T_mp0 * sc.mp_T_tcp);
  kin_pose c0 = fromIso(sc.base_T_cam.inverse() * truth(0));
  ASSERT_EQ(trk_start(&s, &p, &bTc, &c0, 0, &tcp), 0);
  for (int k = 1; k <= 300; k++) {
    double t = k / 60.0;
    kin_pose c = fromIso(sc.base_T_cam.inverse() * truth(t));
    ASSERT_EQ(trk_sample(&s, &c, (uint64_t)llround(t * 1e9)), TRK_TRACKING);
  }
  for (int i = 0; i < 3; i++) {
    EXPECT_NEAR(s.v_mp.v[i], v[i], 1e-9);
    EXPECT_NEAR(s.w_mp.v[i], w[i], 1e-9);
  }
  const double t_now = 300 / 60.0 + 0.02;
  kin_pose now;
  trk_patient_now(&s, (uint64_t)llround(t_now * 1e9), &now);
  Eigen::Isometry3d want = truth(t_now);
  EXPECT_LT((toIso(now).translation() - want.translation()).norm(), 1e-9);
  EXPECT_LT(angleOf(toEigen(now.R).transpose() * want.linear()), 1e-9);
}
