// test_nav_reg.cpp - registration for navigation: hand-eye calibration
// (host_tools/nav/hand_eye.cpp: Park-Martin, Tsai-Lenz), paired-point
// registration (paired_point.cpp: Arun, Horn), the registration file
// (host_tools/nav/reg_file.cpp writes it, firmware/nav/nav_registration.c
// reads it) and its loading at start-up ([nav] registration).
//
// Oracles: the known truth of synthetic data (random X = T_flange_marker,
// Y = T_base_cam, robot poses A_i, the camera's B_i = Y^-1 A_i X; random
// T_pmarker_image and fiducials), Fitzpatrick's expected FRE for isotropic
// localisation noise (<FRE^2> = (1 - 2/N) FLE^2, FLE^2 = 3 sigma^2), and
// the two methods of each problem against each other.

#include <gtest/gtest.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "nav_reg.hpp"
#include "reg_file.hpp"

extern "C" {
#include "core/config.h"
#include "core/runtime.h"
#include "nav/nav_registration.h"
}

using navreg::Pose;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = M_PI / 180.0;

Matrix3d random_rotation(std::mt19937_64 &g) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(g), n(g), n(g), n(g));
  q.normalize();
  return q.toRotationMatrix();
}

Matrix3d small_rotation(std::mt19937_64 &g, double sigma_rad) {
  std::normal_distribution<double> n(0.0, sigma_rad);
  Vector3d w(n(g), n(g), n(g));
  if (w.norm() == 0) return Matrix3d::Identity();
  return Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
}

Vector3d random_vec(std::mt19937_64 &g, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Vector3d(u(g), u(g), u(g));
}

// A robot-like set of flange poses: positions in a 0.4 m box, orientations
// a random rotation up to ~40 deg from a common one (as calibrate-nav's
// poses, which keep the marker towards the camera).
struct Problem {
  Pose X, Y;
  std::vector<Pose> A, B;
};

Problem make_problem(std::mt19937_64 &g, int n, double noise_pos = 0, double noise_ang = 0) {
  Problem p;
  p.X = Pose(random_rotation(g), random_vec(g, 0.1));
  p.Y = Pose(random_rotation(g), random_vec(g, 1.5));
  const Matrix3d R0 = random_rotation(g);
  std::normal_distribution<double> nn(0.0, noise_pos);
  for (int i = 0; i < n; i++) {
    Pose a(R0 * small_rotation(g, 25 * kDeg), Vector3d(0.5, 0.0, 0.6) + random_vec(g, 0.2));
    Pose b = p.Y.inverse() * a * p.X;
    if (noise_pos > 0 || noise_ang > 0) {
      b.R = b.R * small_rotation(g, noise_ang);
      b.t += Vector3d(nn(g), nn(g), nn(g));
    }
    p.A.push_back(a);
    p.B.push_back(b);
  }
  return p;
}

double rot_err(const Matrix3d &a, const Matrix3d &b) { return navreg::rotation_angle(a.transpose() * b); }

}  // namespace

// ---- hand-eye ---------------------------------------------------------------------

TEST(NavHandEye, NoiseFreeIsExactForBothMethods) {
  std::mt19937_64 g(11);
  for (int trial = 0; trial < 20; trial++) {
    Problem p = make_problem(g, 3 + trial % 10);
    for (auto m : {navreg::HandEyeMethod::ParkMartin, navreg::HandEyeMethod::TsaiLenz}) {
      navreg::HandEyeSolution s;
      std::string why;
      ASSERT_EQ(navreg::hand_eye_solve(m, p.A, p.B, {}, &s, &why), navreg::NAVREG_OK) << why;
      EXPECT_LT(rot_err(s.X.R, p.X.R), 1e-9) << "trial " << trial;
      EXPECT_LT((s.X.t - p.X.t).norm(), 1e-9) << "trial " << trial;
      EXPECT_LT(rot_err(s.Y.R, p.Y.R), 1e-9) << "trial " << trial;
      EXPECT_LT((s.Y.t - p.Y.t).norm(), 1e-9) << "trial " << trial;
      navreg::Residuals r;
      ASSERT_EQ(navreg::hand_eye_residuals(s.X, s.Y, p.A, p.B, &r, &why), navreg::NAVREG_OK);
      EXPECT_LT(r.max_pos, 1e-9);
      EXPECT_LT(r.max_ang, 1e-9);
      EXPECT_EQ(s.poses, static_cast<int>(p.A.size()));
    }
  }
}

// With the camera's noise (0.25 mm per axis, 0.05 deg per axis on the
// marker pose: a Vega-like tracker) over 12 poses, 200 trials: the errors of
// X and Y are bounded, the residual RMS is of the noise's size, and held-out
// poses see residuals of the same size (no over-fitting).
TEST(NavHandEye, WithNoiseTheErrorsAreBoundedAndHeldOutPosesAgree) {
  std::mt19937_64 g(12);
  const double sp = 0.25e-3, sa = 0.05 * kDeg;
  for (auto m : {navreg::HandEyeMethod::ParkMartin, navreg::HandEyeMethod::TsaiLenz}) {
    double sx = 0, sy = 0, sxr = 0, res = 0, chk = 0, worst_x = 0;
    const int trials = 200;
    for (int k = 0; k < trials; k++) {
      Problem p = make_problem(g, 15, sp, sa);
      std::vector<Pose> A(p.A.begin(), p.A.begin() + 12), B(p.B.begin(), p.B.begin() + 12);
      std::vector<Pose> Ah(p.A.begin() + 12, p.A.end()), Bh(p.B.begin() + 12, p.B.end());
      navreg::HandEyeSolution s;
      std::string why;
      ASSERT_EQ(navreg::hand_eye_solve(m, A, B, {}, &s, &why), navreg::NAVREG_OK) << why;
      const double ex = (s.X.t - p.X.t).norm();
      sx += ex * ex;
      worst_x = std::max(worst_x, ex);
      sy += (s.Y.t - p.Y.t).squaredNorm();
      sxr += std::pow(rot_err(s.X.R, p.X.R), 2);
      navreg::Residuals r, h;
      ASSERT_EQ(navreg::hand_eye_residuals(s.X, s.Y, A, B, &r, &why), navreg::NAVREG_OK);
      ASSERT_EQ(navreg::hand_eye_residuals(s.X, s.Y, Ah, Bh, &h, &why), navreg::NAVREG_OK);
      res += r.rms_pos * r.rms_pos;
      chk += h.rms_pos * h.rms_pos;
    }
    const double rms_x = std::sqrt(sx / trials), rms_y = std::sqrt(sy / trials);
    const double rms_xr = std::sqrt(sxr / trials) / kDeg;
    const double rms_res = std::sqrt(res / trials), rms_chk = std::sqrt(chk / trials);
    std::printf("hand-eye %s, noise 0.25 mm / 0.05 deg, 12 poses: X %.3f mm (worst %.3f), %.4f deg; "
                "Y %.3f mm; residual %.3f mm, held-out %.3f mm\n",
                m == navreg::HandEyeMethod::ParkMartin ? "Park-Martin" : "Tsai-Lenz", rms_x * 1e3, worst_x * 1e3,
                rms_xr, rms_y * 1e3, rms_res * 1e3, rms_chk * 1e3);
    EXPECT_LT(rms_x, 1.0e-3);
    EXPECT_LT(worst_x, 3.0e-3);
    EXPECT_LT(rms_xr, 0.1);
    EXPECT_LT(rms_y, 2.0e-3);
    // The residual cannot be below the marker noise's own size, much
    // (sqrt(3) x 0.25 mm = 0.43 mm) and should not be far above it.
    EXPECT_GT(rms_res, 0.2e-3);
    EXPECT_LT(rms_res, 2.0e-3);
    EXPECT_LT(rms_chk, 2.5 * rms_res);
  }
}

TEST(NavHandEye, MoreDataReducesTheError) {
  std::mt19937_64 g(13);
  double e6 = 0, e30 = 0;
  for (int k = 0; k < 100; k++) {
    Problem p6 = make_problem(g, 6, 0.25e-3, 0.05 * kDeg), p30 = make_problem(g, 30, 0.25e-3, 0.05 * kDeg);
    navreg::HandEyeSolution s6, s30;
    ASSERT_EQ(navreg::hand_eye_park_martin(p6.A, p6.B, {}, &s6, nullptr), navreg::NAVREG_OK);
    ASSERT_EQ(navreg::hand_eye_park_martin(p30.A, p30.B, {}, &s30, nullptr), navreg::NAVREG_OK);
    e6 += (s6.X.t - p6.X.t).squaredNorm();
    e30 += (s30.X.t - p30.X.t).squaredNorm();
  }
  EXPECT_LT(e30, 0.6 * e6);
}

TEST(NavHandEye, RefusesTooFewPoses) {
  std::mt19937_64 g(14);
  Problem p = make_problem(g, 2);
  navreg::HandEyeSolution s;
  s.poses = -7;
  std::string why;
  EXPECT_EQ(navreg::hand_eye_park_martin(p.A, p.B, {}, &s, &why), navreg::NAVREG_ETOOFEW);
  EXPECT_NE(why.find("at least 3"), std::string::npos) << why;
  EXPECT_EQ(s.poses, -7);  // untouched
}

TEST(NavHandEye, RefusesRotationsAboutOneAxisOnly) {
  std::mt19937_64 g(15);
  Problem p = make_problem(g, 8);
  // Every flange pose turned about the base z axis only (and moved).
  p.A.clear();
  p.B.clear();
  for (int i = 0; i < 8; i++) {
    Pose a(Eigen::AngleAxisd(i * 15 * kDeg, Vector3d::UnitZ()).toRotationMatrix(), random_vec(g, 0.2));
    p.A.push_back(a);
    p.B.push_back(p.Y.inverse() * a * p.X);
  }
  for (auto m : {navreg::HandEyeMethod::ParkMartin, navreg::HandEyeMethod::TsaiLenz}) {
    navreg::HandEyeSolution s;
    std::string why;
    EXPECT_EQ(navreg::hand_eye_solve(m, p.A, p.B, {}, &s, &why), navreg::NAVREG_EDEGENERATE);
    EXPECT_NE(why.find("one axis only"), std::string::npos) << why;
  }
}

TEST(NavHandEye, RefusesPosesThatDoNotRotate) {
  std::mt19937_64 g(16);
  Problem p = make_problem(g, 5);
  for (auto &a : p.A) a.R = p.A[0].R;  // translations only
  for (size_t i = 0; i < p.A.size(); i++) p.B[i] = p.Y.inverse() * p.A[i] * p.X;
  navreg::HandEyeSolution s;
  std::string why;
  EXPECT_EQ(navreg::hand_eye_park_martin(p.A, p.B, {}, &s, &why), navreg::NAVREG_EDEGENERATE);
  EXPECT_NE(why.find("rotate"), std::string::npos) << why;
}

TEST(NavHandEye, RefusesBadInput) {
  std::mt19937_64 g(17);
  Problem p = make_problem(g, 5);
  navreg::HandEyeSolution s;
  std::string why;
  std::vector<Pose> B4(p.B.begin(), p.B.begin() + 4);
  EXPECT_EQ(navreg::hand_eye_park_martin(p.A, B4, {}, &s, &why), navreg::NAVREG_EINVAL);
  Problem q = p;
  q.B[2].t.x() = NAN;
  EXPECT_EQ(navreg::hand_eye_park_martin(q.A, q.B, {}, &s, &why), navreg::NAVREG_EINVAL);
  EXPECT_NE(why.find("pose 3"), std::string::npos) << why;
  q = p;
  q.A[1].R(0, 0) += 0.01;
  EXPECT_EQ(navreg::hand_eye_park_martin(q.A, q.B, {}, &s, &why), navreg::NAVREG_EINVAL);
  EXPECT_NE(why.find("orthonormal"), std::string::npos) << why;
}

// ---- paired points ------------------------------------------------------------------

namespace {

std::vector<Vector3d> fiducials(std::mt19937_64 &g, int n) {
  std::vector<Vector3d> p;
  for (int i = 0; i < n; i++) p.push_back(random_vec(g, 0.08));
  return p;
}

}  // namespace

TEST(NavPairedPoint, NoiseFreeIsExactForBothMethods) {
  std::mt19937_64 g(21);
  for (int trial = 0; trial < 50; trial++) {
    const Pose T(random_rotation(g), random_vec(g, 0.5));
    auto p = fiducials(g, 3 + trial % 8);
    std::vector<Vector3d> q;
    for (auto &v : p) q.push_back(T * v);
    for (auto m : {navreg::PairedPointMethod::Arun, navreg::PairedPointMethod::Horn}) {
      navreg::PairedPointSolution s;
      std::string why;
      ASSERT_EQ(navreg::paired_point_solve(m, p, q, {}, &s, &why), navreg::NAVREG_OK) << why;
      EXPECT_LT(rot_err(s.T.R, T.R), 1e-9);
      EXPECT_LT((s.T.t - T.t).norm(), 1e-9);
      EXPECT_LT(s.fre, 1e-9);
      EXPECT_NEAR(s.T.R.determinant(), 1.0, 1e-12);
    }
  }
}

// Isotropic localisation noise sigma per axis: the mean of FRE^2 over many
// trials is (1 - 2/N) 3 sigma^2 (Fitzpatrick, West, Maurer 1998), within the
// sampling error; Arun and Horn reach the same optimum to rounding; the TRE
// at the fiducials' centroid is smaller than at a far target.
TEST(NavPairedPoint, WithNoiseFreMatchesTheoryAndTheMethodsAgree) {
  std::mt19937_64 g(22);
  const double sigma = 0.25e-3;
  const int N = 6, trials = 4000;
  std::normal_distribution<double> nn(0.0, sigma);
  double sum_fre2 = 0, worst_diff = 0, tre_near = 0, tre_far = 0;
  for (int k = 0; k < trials; k++) {
    const Pose T(random_rotation(g), random_vec(g, 0.5));
    auto p = fiducials(g, N);
    std::vector<Vector3d> q;
    for (auto &v : p) q.push_back(T * v + Vector3d(nn(g), nn(g), nn(g)));
    navreg::PairedPointSolution a, h;
    std::string why;
    ASSERT_EQ(navreg::paired_point_solve(navreg::PairedPointMethod::Arun, p, q, {}, &a, &why), navreg::NAVREG_OK);
    ASSERT_EQ(navreg::paired_point_solve(navreg::PairedPointMethod::Horn, p, q, {}, &h, &why), navreg::NAVREG_OK);
    sum_fre2 += a.fre * a.fre;
    worst_diff = std::max({worst_diff, rot_err(a.T.R, h.T.R), (a.T.t - h.T.t).norm()});
    Vector3d c = Vector3d::Zero();
    for (auto &v : p) c += v;
    c /= N;
    const Vector3d far = c + Vector3d(0.3, 0.0, 0.0);
    std::vector<double> tre;
    ASSERT_EQ(navreg::paired_point_tre(a.T, {c, far}, {T * c, T * far}, &tre, &why), navreg::NAVREG_OK);
    tre_near += tre[0] * tre[0];
    tre_far += tre[1] * tre[1];
  }
  const double mean = sum_fre2 / trials, expect = (1.0 - 2.0 / N) * 3.0 * sigma * sigma;
  std::printf("paired points N=%d sigma=0.25 mm: RMS FRE %.4f mm (theory %.4f), TRE centroid %.4f mm, "
              "300 mm away %.4f mm; Arun-Horn %.2g\n",
              N, std::sqrt(mean) * 1e3, std::sqrt(expect) * 1e3, std::sqrt(tre_near / trials) * 1e3,
              std::sqrt(tre_far / trials) * 1e3, worst_diff);
  // FRE^2 * N / sigma^2 is chi^2 with 3N - 6 = 12 degrees of freedom: its
  // mean over 4000 trials has a relative standard error of sqrt(2/12/4000) = 0.65 %.
  EXPECT_NEAR(mean / expect, 1.0, 0.04);
  EXPECT_LT(worst_diff, 1e-9);
  EXPECT_LT(tre_near, tre_far);
  // At the centroid the TRE is the FLE over sqrt(N): 3 sigma^2 / N.
  EXPECT_NEAR(tre_near / trials / (3.0 * sigma * sigma / N), 1.0, 0.06);
}

TEST(NavPairedPoint, RefusesTooFewAndCollinearPoints) {
  std::mt19937_64 g(23);
  const Pose T(random_rotation(g), random_vec(g, 0.5));
  navreg::PairedPointSolution s;
  s.n = -3;
  std::string why;
  std::vector<Vector3d> p2 = {Vector3d(0, 0, 0), Vector3d(0.1, 0, 0)};
  std::vector<Vector3d> q2 = {T * p2[0], T * p2[1]};
  EXPECT_EQ(navreg::paired_point_solve(navreg::PairedPointMethod::Arun, p2, q2, {}, &s, &why),
            navreg::NAVREG_ETOOFEW);
  EXPECT_NE(why.find("at least 3"), std::string::npos) << why;
  // Four points on a line (to 0.1 mm): the rotation about it is free.
  std::vector<Vector3d> p, q;
  for (int i = 0; i < 4; i++) {
    p.push_back(Vector3d(0.03 * i, 0.02 * i, (i == 2 ? 1e-4 : 0.0)));
    q.push_back(T * p.back());
  }
  for (auto m : {navreg::PairedPointMethod::Arun, navreg::PairedPointMethod::Horn}) {
    EXPECT_EQ(navreg::paired_point_solve(m, p, q, {}, &s, &why), navreg::NAVREG_EDEGENERATE);
    EXPECT_NE(why.find("collinear"), std::string::npos) << why;
  }
  EXPECT_EQ(s.n, -3);
  std::vector<Vector3d> q3(q.begin(), q.begin() + 3);
  EXPECT_EQ(navreg::paired_point_solve(navreg::PairedPointMethod::Arun, p, q3, {}, &s, &why), navreg::NAVREG_EINVAL);
  q[1].y() = INFINITY;
  EXPECT_EQ(navreg::paired_point_solve(navreg::PairedPointMethod::Arun, p, q, {}, &s, &why), navreg::NAVREG_EINVAL);
}

// A reflection of the points (a mirrored image set) is fitted by a proper
// rotation, never by det -1 (Umeyama's guard; Horn's quaternion has it by
// construction).
TEST(NavPairedPoint, NeverReturnsAReflection) {
  std::mt19937_64 g(24);
  auto p = fiducials(g, 5);
  std::vector<Vector3d> q;
  for (auto &v : p) q.push_back(Vector3d(-v.x(), v.y(), v.z()));
  for (auto m : {navreg::PairedPointMethod::Arun, navreg::PairedPointMethod::Horn}) {
    navreg::PairedPointSolution s;
    ASSERT_EQ(navreg::paired_point_solve(m, p, q, {}, &s, nullptr), navreg::NAVREG_OK);
    EXPECT_NEAR(s.T.R.determinant(), 1.0, 1e-12);
    EXPECT_GT(s.fre, 1e-3);  // a mirror image cannot fit
  }
}

// ---- the registration file ---------------------------------------------------------------

namespace {

void expect_pose_eq(const kin_pose &k, const Pose &p, double tol) {
  for (int i = 0; i < 3; i++) {
    EXPECT_NEAR(k.p.v[i], p.t(i), tol);
    for (int j = 0; j < 3; j++) EXPECT_NEAR(k.R.m[i][j], p.R(i, j), tol);
  }
}

std::string robot_text(std::mt19937_64 &g, navreg::RobotRegistration *out = nullptr) {
  navreg::RobotRegistration r;
  r.base_T_cam = Pose(random_rotation(g), random_vec(g, 2.0));
  r.flange_T_marker = Pose(random_rotation(g), random_vec(g, 0.1));
  r.poses = 12;
  r.residual_mm = 0.31;
  r.residual_deg = 0.04;
  r.check_poses = 3;
  r.check_mm = 0.35;
  r.check_deg = 0.05;
  r.date = "2026-12-16T21:00:00Z";
  if (out) *out = r;
  return navreg::format_robot_section(r);
}

}  // namespace

TEST(NavRegFile, WrittenByTheHostReadByTheFirmware) {
  std::mt19937_64 g(31);
  navreg::RobotRegistration rr;
  std::string text = robot_text(g, &rr);
  navreg::PatientRegistration pr;
  pr.marker_T_image = Pose(random_rotation(g), random_vec(g, 0.2));
  pr.fiducials = 4;
  pr.fre_mm = 0.27;
  text = navreg::replace_section(text, "patient", navreg::format_patient_section(pr));
  nav_registration r;
  char err[256] = "";
  ASSERT_EQ(nav_registration_parse(text.c_str(), "reg.ini", &r, err, sizeof err), NAV_REG_OK) << err << "\n" << text;
  EXPECT_TRUE(r.has_robot);
  EXPECT_TRUE(r.has_patient);
  expect_pose_eq(r.base_T_cam, rr.base_T_cam, 1e-9);
  expect_pose_eq(r.flange_T_marker, rr.flange_T_marker, 1e-9);
  expect_pose_eq(r.marker_T_image, pr.marker_T_image, 1e-9);
  // libinih reads at most 200 characters a line (Debian's build): every line shorter.
  std::istringstream lines(text);
  for (std::string l; std::getline(lines, l);) EXPECT_LT(l.size(), 200u) << l;
  EXPECT_STREQ(r.robot_method, "park-martin");
  EXPECT_STREQ(r.patient_method, "arun");
  EXPECT_EQ(r.robot_poses, 12);
  EXPECT_EQ(r.patient_fiducials, 4);
  EXPECT_DOUBLE_EQ(r.robot_residual_mm, 0.31);
  EXPECT_DOUBLE_EQ(r.patient_fre_mm, 0.27);

  // register-patient again: the [patient] section replaced, [robot] kept.
  pr.fre_mm = 0.5;
  pr.marker_T_image.t.x() += 0.01;
  const std::string again = navreg::replace_section(text, "patient", navreg::format_patient_section(pr));
  nav_registration r2;
  ASSERT_EQ(nav_registration_parse(again.c_str(), "reg.ini", &r2, err, sizeof err), NAV_REG_OK) << err;
  expect_pose_eq(r2.base_T_cam, rr.base_T_cam, 1e-9);
  expect_pose_eq(r2.marker_T_image, pr.marker_T_image, 1e-9);
  EXPECT_DOUBLE_EQ(r2.patient_fre_mm, 0.5);
  EXPECT_EQ(again.find("[patient]"), again.rfind("[patient]"));  // one section only
}

TEST(NavRegFile, EitherSectionAlone) {
  std::mt19937_64 g(32);
  nav_registration r;
  char err[256] = "";
  ASSERT_EQ(nav_registration_parse(robot_text(g).c_str(), "r.ini", &r, err, sizeof err), NAV_REG_OK) << err;
  EXPECT_TRUE(r.has_robot);
  EXPECT_FALSE(r.has_patient);
  EXPECT_TRUE(std::isnan(r.patient_fre_mm));
  ASSERT_EQ(nav_registration_parse("[patient]\nT_marker_image = 0 -1 0 0.1  1 0 0 0.2  0 0 1 0.3\n", "p.ini", &r,
                                   err, sizeof err),
            NAV_REG_OK)
      << err;
  EXPECT_FALSE(r.has_robot);
  EXPECT_TRUE(r.has_patient);
  EXPECT_DOUBLE_EQ(r.marker_T_image.R.m[0][1], -1.0);
  EXPECT_DOUBLE_EQ(r.marker_T_image.p.v[2], 0.3);
  EXPECT_DOUBLE_EQ(r.base_T_cam.R.m[0][0], 1.0);  // cleared: identity
}

TEST(NavRegFile, RefusesBadFilesWithAReason) {
  const char *I = "1 0 0 0  0 1 0 0  0 0 1 0";
  struct Case {
    std::string text, words;
    int status;
  } cases[] = {
      {"", "registers nothing", NAV_REG_EPARSE},
      {"; only a comment\n", "registers nothing", NAV_REG_EPARSE},
      {std::string("[robot]\nT_base_cam = ") + I + "\n", "needs T_base_cam and T_flange_marker", NAV_REG_EPARSE},
      {"[patient]\nfre_mm = 0.3\n", "needs T_marker_image", NAV_REG_EPARSE},
      {"[patient]\nT_marker_image = 1 0 0 0 0 1 0 0 0 0 1\n", "reg.ini:2: [patient] T_marker_image: expected 12",
       NAV_REG_EPARSE},
      {"[patient]\nT_marker_image = 1 0 0 0 0 1 0 0 0 0 1 0 7\n", "expected 12", NAV_REG_EPARSE},
      {"[patient]\nT_marker_image = 1 0 0 0 0 1 0 0 0 0 -1 0\n", "not a rotation", NAV_REG_EINVAL},
      {"[patient]\nT_marker_image = 1.01 0 0 0 0 1 0 0 0 0 1 0\n", "not a rotation", NAV_REG_EINVAL},
      {"[patient]\nT_marker_image = 1 0 0 11 0 1 0 0 0 0 1 0\n", "beyond 10 m", NAV_REG_EINVAL},
      {"[patient]\nT_marker_image = 1 0 0 nan 0 1 0 0 0 0 1 0\n", "expected 12", NAV_REG_EPARSE},
      {std::string("[patient]\nT_marker_image = ") + I + "\nfre = 1\n", "[patient] fre: unknown key",
       NAV_REG_EPARSE},
      {std::string("[patient]\nT_marker_image = ") + I + "\nfre_mm = -1\n", "fre_mm", NAV_REG_EPARSE},
      {std::string("[patient]\nT_marker_image = ") + I + "\nfiducials = 2.5\n", "expected a count",
       NAV_REG_EPARSE},
      {std::string("[camera]\nT = ") + I + "\n", "unknown section", NAV_REG_EPARSE},
      {"[patient\nT_marker_image = 1\n", "reg.ini:1: ", NAV_REG_EPARSE},
  };
  for (const Case &c : cases) {
    nav_registration r;
    r.has_robot = 77;
    char err[256] = "";
    EXPECT_EQ(nav_registration_parse(c.text.c_str(), "reg.ini", &r, err, sizeof err), c.status) << c.text;
    EXPECT_NE(std::string(err).find(c.words), std::string::npos) << c.text << " -> " << err;
    EXPECT_EQ(r.has_robot, 77) << c.text;  // untouched
  }
  nav_registration r;
  char err[256] = "";
  EXPECT_EQ(nav_registration_load_file("/nonexistent/reg.ini", &r, err, sizeof err), NAV_REG_EIO);
  EXPECT_NE(std::string(err).find("/nonexistent/reg.ini: cannot open"), std::string::npos) << err;
}

// The file's rotations are re-orthonormalised: a rotation written with 9
// digits (1e-9 off) comes back orthonormal to double precision.
TEST(NavRegFile, RotationsComeBackOrthonormal) {
  std::mt19937_64 g(33);
  const Matrix3d R = random_rotation(g);
  char line[512];
  std::snprintf(line, sizeof line, "[patient]\nT_marker_image = %.9f %.9f %.9f 0 %.9f %.9f %.9f 0 %.9f %.9f %.9f 0\n",
                R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
  nav_registration r;
  char err[256] = "";
  ASSERT_EQ(nav_registration_parse(line, "p.ini", &r, err, sizeof err), NAV_REG_OK) << err;
  Matrix3d P;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) P(i, j) = r.marker_T_image.R.m[i][j];
  EXPECT_LT((P.transpose() * P - Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_LT(rot_err(P, R), 1e-8);
}

// [nav] registration in modicasd's configuration: read at start-up into the
// runtime (the struct TRK will use); a bad file stops the start-up with the
// file's reason.
TEST(NavRegFile, LoadedAtStartUpOrStartUpFails) {
  std::mt19937_64 g(34);
  navreg::RobotRegistration rr;
  const std::string good = testing::TempDir() + "nav_reg_good.ini", bad = testing::TempDir() + "nav_reg_bad.ini";
  std::string why;
  ASSERT_EQ(navreg::write_text_file(good, robot_text(g, &rr), &why), 0) << why;
  ASSERT_EQ(navreg::write_text_file(bad, "[robot]\nT_base_cam = 1 2 3\n", &why), 0) << why;

  modicas_config c;
  config_defaults(&c);
  char err[512] = "";
  const std::string ini = "[hal]\ninstance = ideal\n[nav]\nregistration = " + good + "\n";
  ASSERT_EQ(config_load_string(&c, ini.c_str(), "t.ini", err, sizeof err), 0) << err;
  EXPECT_EQ(std::string(c.nav_registration_file), good);

  std::unique_ptr<modicas_runtime> rt(new modicas_runtime());
  ASSERT_EQ(runtime_open(rt.get(), &c, err, sizeof err), 0) << err;
  EXPECT_TRUE(rt->nav_reg.has_robot);
  EXPECT_FALSE(rt->nav_reg.has_patient);
  expect_pose_eq(rt->nav_reg.base_T_cam, rr.base_T_cam, 1e-9);
  expect_pose_eq(rt->nav_reg.flange_T_marker, rr.flange_T_marker, 1e-9);
  runtime_close(rt.get());

  std::snprintf(c.nav_registration_file, sizeof c.nav_registration_file, "%s", bad.c_str());
  rt.reset(new modicas_runtime());
  EXPECT_NE(runtime_open(rt.get(), &c, err, sizeof err), 0);
  EXPECT_NE(std::string(err).find("[nav] registration: " + bad + ":2: [robot] T_base_cam: expected 12"),
            std::string::npos)
      << err;
  runtime_close(rt.get());
  std::remove(good.c_str());
  std::remove(bad.c_str());
}
