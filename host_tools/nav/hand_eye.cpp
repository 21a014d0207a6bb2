// hand_eye.cpp - AX = XB: Park-Martin and Tsai-Lenz (nav_reg.hpp).
// Eigen's dynamic-size products draw a false -Wmaybe-uninitialized from GCC 12
// after inlining (nav_reg.hpp); for this file as a whole.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <cmath>
#include <cstdio>

#include "nav_reg.hpp"

namespace navreg {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d &v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

bool finite_pose(const Pose &p) { return p.R.allFinite() && p.t.allFinite(); }

bool is_rotation(const Eigen::Matrix3d &R) {
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0;
}

// The rotation's logarithm as a vector (axis * angle), for angles below pi.
Eigen::Vector3d rot_log(const Eigen::Matrix3d &R) {
  Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

std::string fmt(const char *f, double a, double b = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

int fail(std::string *why, int st, const std::string &msg) {
  if (why) *why = msg;
  return st;
}

struct Motion {
  Pose a, b;  // A_ij, B_ij
};

}  // namespace

int hand_eye_solve(HandEyeMethod method, const std::vector<Pose> &A, const std::vector<Pose> &B,
                   const HandEyeLimits &lim, HandEyeSolution *out, std::string *why) {
  if (A.size() != B.size())
    return fail(why, NAVREG_EINVAL, "the robot's and the camera's pose lists differ in length");
  for (size_t i = 0; i < A.size(); i++) {
    if (!finite_pose(A[i]) || !finite_pose(B[i]))
      return fail(why, NAVREG_EINVAL, fmt("pose %.0f: a number is not finite", static_cast<double>(i + 1)));
    if (!is_rotation(A[i].R) || !is_rotation(B[i].R))
      return fail(why, NAVREG_EINVAL, fmt("pose %.0f: a rotation matrix is not orthonormal", static_cast<double>(i + 1)));
  }
  const int n = static_cast<int>(A.size());
  if (n < lim.min_poses || n < 3)
    return fail(why, NAVREG_ETOOFEW,
                fmt("%.0f poses given, hand-eye calibration needs at least %.0f (two independent motions)",
                    n, std::max(lim.min_poses, 3)));

  // Every pair is a motion; those that hardly rotate carry no rotation
  // information and make (R_A - I) ill-conditioned: left out.
  std::vector<Motion> mot;
  for (int i = 0; i < n; i++)
    for (int j = i + 1; j < n; j++) {
      Motion m{A[i].inverse() * A[j], B[i].inverse() * B[j]};
      if (rotation_angle(m.a.R) >= lim.min_motion_rad) mot.push_back(m);
    }
  if (mot.size() < 2)
    return fail(why, NAVREG_EDEGENERATE,
                fmt("only %.0f motion(s) between the poses rotate by %.1f deg or more; at least two are needed",
                    static_cast<double>(mot.size()), lim.min_motion_rad * 180.0 / M_PI));

  // The spread of the rotation axes: rotations about one axis only leave the
  // rotation about it (and the translation along it) undetermined.
  Eigen::MatrixXd axes(static_cast<Eigen::Index>(mot.size()), 3);
  for (size_t k = 0; k < mot.size(); k++) axes.row(static_cast<Eigen::Index>(k)) = rot_log(mot[k].a.R).normalized();
  Eigen::JacobiSVD<Eigen::MatrixXd> asvd(axes);
  const double spread = asvd.singularValues()(1) / asvd.singularValues()(0);
  if (!(spread >= lim.min_axis_spread))
    return fail(why, NAVREG_EDEGENERATE,
                fmt("the motions rotate about one axis only (axis spread %.3g < %.3g): turn about a second axis",
                    spread, lim.min_axis_spread));

  Eigen::Matrix3d Rx;
  if (method == HandEyeMethod::ParkMartin) {
    // alpha_k = R_X beta_k for every motion: R_X = (M^T M)^-1/2 M^T with
    // M = sum beta alpha^T, computed as the polar factor (SVD, det +1).
    Eigen::Matrix3d Mt = Eigen::Matrix3d::Zero();
    for (const Motion &m : mot) Mt += rot_log(m.a.R) * rot_log(m.b.R).transpose();
    Rx = nearest_rotation(Mt);
  } else {
    // Tsai-Lenz: modified Rodrigues vectors P = 2 sin(theta/2) n;
    // skew(P_A + P_B) P' = P_B - P_A in least squares, P' = P_X / sqrt(4 - |P_X|^2).
    Eigen::MatrixXd C(3 * static_cast<Eigen::Index>(mot.size()), 3);
    Eigen::VectorXd d(3 * static_cast<Eigen::Index>(mot.size()));
    for (size_t k = 0; k < mot.size(); k++) {
      Eigen::AngleAxisd ea(mot[k].a.R), eb(mot[k].b.R);
      const Eigen::Vector3d pa = 2.0 * std::sin(0.5 * ea.angle()) * ea.axis();
      const Eigen::Vector3d pb = 2.0 * std::sin(0.5 * eb.angle()) * eb.axis();
      C.block<3, 3>(3 * static_cast<Eigen::Index>(k), 0) = skew(pa + pb);
      d.segment<3>(3 * static_cast<Eigen::Index>(k)) = pb - pa;
    }
    const Eigen::Vector3d pp = C.colPivHouseholderQr().solve(d);
    const Eigen::Vector3d px = 2.0 * pp / std::sqrt(1.0 + pp.squaredNorm());
    const double s2 = px.squaredNorm();
    Rx = (1.0 - 0.5 * s2) * Eigen::Matrix3d::Identity() +
         0.5 * (px * px.transpose() + std::sqrt(4.0 - s2) * skew(px));
    Rx = nearest_rotation(Rx);
  }

  // Translation: (R_A - I) t_X = R_X t_B - t_A, stacked over the motions.
  Eigen::MatrixXd C(3 * static_cast<Eigen::Index>(mot.size()), 3);
  Eigen::VectorXd d(3 * static_cast<Eigen::Index>(mot.size()));
  for (size_t k = 0; k < mot.size(); k++) {
    C.block<3, 3>(3 * static_cast<Eigen::Index>(k), 0) = mot[k].a.R - Eigen::Matrix3d::Identity();
    d.segment<3>(3 * static_cast<Eigen::Index>(k)) = Rx * mot[k].b.t - mot[k].a.t;
  }
  const Eigen::Vector3d tx = C.colPivHouseholderQr().solve(d);
  const Pose X(Rx, tx);

  // Y = A_i X B_i^-1 for each pose, averaged.
  std::vector<Pose> ys;
  for (int i = 0; i < n; i++) ys.push_back(A[static_cast<size_t>(i)] * X * B[static_cast<size_t>(i)].inverse());
  const Pose Y = pose_mean(ys);
  if (!finite_pose(X) || !finite_pose(Y)) return fail(why, NAVREG_EDEGENERATE, "the solution is not finite");

  out->X = X;
  out->Y = Y;
  out->poses = n;
  out->motions = static_cast<int>(mot.size());
  out->axis_spread = spread;
  return NAVREG_OK;
}

int hand_eye_residuals(const Pose &X, const Pose &Y, const std::vector<Pose> &A, const std::vector<Pose> &B,
                       Residuals *out, std::string *why) {
  if (A.size() != B.size())
    return fail(why, NAVREG_EINVAL, "the robot's and the camera's pose lists differ in length");
  Residuals r;
  double sp = 0, sa = 0;
  for (size_t i = 0; i < A.size(); i++) {
    const Pose E = (A[i] * X).inverse() * (Y * B[i]);
    const double dp = E.t.norm(), da = rotation_angle(E.R);
    if (!std::isfinite(dp) || !std::isfinite(da))
      return fail(why, NAVREG_EINVAL, fmt("pose %.0f: a number is not finite", static_cast<double>(i + 1)));
    sp += dp * dp;
    sa += da * da;
    r.max_pos = std::max(r.max_pos, dp);
    r.max_ang = std::max(r.max_ang, da);
  }
  r.n = static_cast<int>(A.size());
  if (r.n > 0) {
    r.rms_pos = std::sqrt(sp / r.n);
    r.rms_ang = std::sqrt(sa / r.n);
  }
  *out = r;
  return NAVREG_OK;
}

}  // namespace navreg
