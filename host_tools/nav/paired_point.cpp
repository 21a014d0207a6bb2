// paired_point.cpp - paired-point registration: Arun (SVD) and Horn
// (unit quaternions), FRE and TRE (nav_reg.hpp).
// Eigen's dynamic-size products draw a false -Wmaybe-uninitialized from GCC 12
// after inlining (nav_reg.hpp); for this file as a whole.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <cmath>
#include <cstdio>

#include "nav_reg.hpp"

namespace navreg {

namespace {

int fail(std::string *why, int st, const std::string &msg) {
  if (why) *why = msg;
  return st;
}

// RMS distance of the points from their best-fit line [m].
double line_rms(const std::vector<Eigen::Vector3d> &p) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto &v : p) c += v;
  c /= static_cast<double>(p.size());
  Eigen::MatrixXd M(static_cast<Eigen::Index>(p.size()), 3);
  for (size_t i = 0; i < p.size(); i++) M.row(static_cast<Eigen::Index>(i)) = (p[i] - c).transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M);
  const auto &s = svd.singularValues();
  return std::sqrt((s(1) * s(1) + s(2) * s(2)) / static_cast<double>(p.size()));
}

}  // namespace

int paired_point_solve(PairedPointMethod method, const std::vector<Eigen::Vector3d> &p,
                       const std::vector<Eigen::Vector3d> &q, const PairedPointLimits &lim,
                       PairedPointSolution *out, std::string *why) {
  char b[256];
  if (p.size() != q.size()) return fail(why, NAVREG_EINVAL, "the two point lists differ in length");
  for (size_t i = 0; i < p.size(); i++)
    if (!p[i].allFinite() || !q[i].allFinite()) {
      std::snprintf(b, sizeof b, "point %zu: a coordinate is not finite", i + 1);
      return fail(why, NAVREG_EINVAL, b);
    }
  const int n = static_cast<int>(p.size());
  if (n < std::max(lim.min_points, 3)) {
    std::snprintf(b, sizeof b, "%d fiducials given, paired-point registration needs at least %d (not collinear)", n,
                  std::max(lim.min_points, 3));
    return fail(why, NAVREG_ETOOFEW, b);
  }
  const double lp = line_rms(p), lq = line_rms(q);
  if (!(lp >= lim.min_line_rms) || !(lq >= lim.min_line_rms)) {
    std::snprintf(b, sizeof b,
                  "the fiducials are (nearly) collinear: %.3g mm RMS from a line in the %s, at least %.3g mm needed",
                  1e3 * std::min(lp, lq), lp < lq ? "image frame" : "measured points", 1e3 * lim.min_line_rms);
    return fail(why, NAVREG_EDEGENERATE, b);
  }
  Eigen::Vector3d pc = Eigen::Vector3d::Zero(), qc = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; i++) {
    pc += p[static_cast<size_t>(i)];
    qc += q[static_cast<size_t>(i)];
  }
  pc /= n;
  qc /= n;
  // H = sum p' q'^T (centred)
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; i++) H += (p[static_cast<size_t>(i)] - pc) * (q[static_cast<size_t>(i)] - qc).transpose();

  Eigen::Matrix3d R;
  if (method == PairedPointMethod::Arun) {
    // Arun: H = U S V^T, R = V U^T; Umeyama's guard against a reflection.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    R = svd.matrixV() * D * svd.matrixU().transpose();
  } else {
    // Horn: the unit quaternion is the eigenvector of N's largest eigenvalue.
    const double Sxx = H(0, 0), Sxy = H(0, 1), Sxz = H(0, 2), Syx = H(1, 0), Syy = H(1, 1), Syz = H(1, 2),
                 Szx = H(2, 0), Szy = H(2, 1), Szz = H(2, 2);
    Eigen::Matrix4d N;
    N << Sxx + Syy + Szz, Syz - Szy, Szx - Sxz, Sxy - Syx,  //
        Syz - Szy, Sxx - Syy - Szz, Sxy + Syx, Szx + Sxz,   //
        Szx - Sxz, Sxy + Syx, -Sxx + Syy - Szz, Syz + Szy,  //
        Sxy - Syx, Szx + Sxz, Syz + Szy, -Sxx - Syy + Szz;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(N);
    const Eigen::Vector4d e = es.eigenvectors().col(3);  // ascending order: the largest is last
    R = quat_to_rot(e(0), e(1), e(2), e(3));
  }
  const Eigen::Vector3d t = qc - R * pc;
  PairedPointSolution s;
  s.T = Pose(R, t);
  s.n = n;
  double ss = 0;
  for (int i = 0; i < n; i++) {
    const double r = (s.T * p[static_cast<size_t>(i)] - q[static_cast<size_t>(i)]).norm();
    s.residuals.push_back(r);
    ss += r * r;
    s.max_residual = std::max(s.max_residual, r);
  }
  s.fre = std::sqrt(ss / n);
  if (!s.T.R.allFinite() || !s.T.t.allFinite()) return fail(why, NAVREG_EDEGENERATE, "the solution is not finite");
  *out = s;
  return NAVREG_OK;
}

int paired_point_tre(const Pose &T, const std::vector<Eigen::Vector3d> &p, const std::vector<Eigen::Vector3d> &q,
                     std::vector<double> *tre, std::string *why) {
  if (p.size() != q.size()) return fail(why, NAVREG_EINVAL, "the two point lists differ in length");
  std::vector<double> r;
  for (size_t i = 0; i < p.size(); i++) {
    if (!p[i].allFinite() || !q[i].allFinite()) return fail(why, NAVREG_EINVAL, "a coordinate is not finite");
    r.push_back((T * p[i] - q[i]).norm());
  }
  *tre = r;
  return NAVREG_OK;
}

}  // namespace navreg
