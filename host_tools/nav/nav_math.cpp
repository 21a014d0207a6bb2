// nav_math.cpp - the helpers of nav_reg.hpp (rotations, means, differences).
// Eigen's dynamic-size products draw a false -Wmaybe-uninitialized from GCC 12
// after inlining (nav_reg.hpp); for this file as a whole.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <cmath>

#include "nav_reg.hpp"

namespace navreg {

const char *navreg_strerror(int status) {
  switch (status) {
    case NAVREG_OK: return "ok";
    case NAVREG_EINVAL: return "invalid input";
    case NAVREG_ETOOFEW: return "too few poses or points";
    case NAVREG_EDEGENERATE: return "degenerate input";
    default: return "unknown status";
  }
}

double rotation_angle(const Eigen::Matrix3d &R) {
  // atan2 of |sin| and cos: accurate near 0 and near pi, unlike acos alone.
  const Eigen::Vector3d v(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double s = 0.5 * v.norm(), c = 0.5 * (R.trace() - 1.0);
  return std::atan2(s, c);
}

Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d &M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Eigen::Matrix3d quat_to_rot(double w, double x, double y, double z) {
  Eigen::Quaterniond q(w, x, y, z);
  q.normalize();
  return q.toRotationMatrix();
}

Pose pose_mean(const std::vector<Pose> &poses) {
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (const Pose &p : poses) {
    S += p.R;
    t += p.t;
  }
  if (!poses.empty()) t /= static_cast<double>(poses.size());
  return Pose(nearest_rotation(S), t);
}

void pose_diff(const Pose &a, const Pose &b, double *dpos, double *dang) {
  if (dpos) *dpos = (a.t - b.t).norm();
  if (dang) *dang = rotation_angle(a.R.transpose() * b.R);
}

}  // namespace navreg
