// Fixed-size algebra (firmware/kin/kin_math.c) and quaternions / rpy
// (kin_quat.c) against Eigen.
#include <gtest/gtest.h>

#include "test_support.hpp"

extern "C" {
#include "kin/kin_math.h"
#include "kin/kin_quat.h"
}

using namespace modicas_test;

namespace {

Eigen::Matrix3d randomMat3(std::mt19937_64 &rng) {
  std::uniform_real_distribution<double> d(-2, 2);
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; i++) m.data()[i] = d(rng);
  return m;
}

Eigen::Matrix3d randomRotation(std::mt19937_64 &rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

}  // namespace

TEST(KinMath, Mat3ProductsDeterminantAdjugateMatchEigen) {
  std::mt19937_64 rng(1);
  for (int k = 0; k < 1000; k++) {
    Eigen::Matrix3d A = randomMat3(rng), B = randomMat3(rng);
    kin_mat3 a = fromEigen(A), b = fromEigen(B), r;
    kin_m3_mul(&a, &b, &r);
    EXPECT_LT((toEigen(r) - A * B).norm(), 1e-13);
    kin_m3_mul_tn(&a, &b, &r);
    EXPECT_LT((toEigen(r) - A.transpose() * B).norm(), 1e-13);
    kin_m3_mul_nt(&a, &b, &r);
    EXPECT_LT((toEigen(r) - A * B.transpose()).norm(), 1e-13);
    EXPECT_NEAR(kin_m3_det(&a), A.determinant(), 1e-12);
    kin_m3_adjugate(&a, &r);
    // adj(A) = det(A) A^-1 where A is invertible (it is, almost surely).
    EXPECT_LT((toEigen(r) - A.determinant() * A.inverse()).norm(), 1e-10);
  }
}

TEST(KinMath, Mat3AdjugateExactForSingularMatrix) {
  Eigen::Matrix3d A;
  A << 1, 2, 3, 2, 4, 6, 0, 1, 5;  // rank 2
  kin_mat3 a = fromEigen(A), adj;
  kin_m3_adjugate(&a, &adj);
  EXPECT_LT((A * toEigen(adj)).norm(), 1e-14);
  EXPECT_GT(toEigen(adj).norm(), 1.0);  // rank 2: adjugate is rank 1, not zero
}

TEST(KinMath, SkewIsCrossProduct) {
  kin_vec3 a = {{1.5, -2, 0.25}}, b = {{0.3, 0.7, -1.1}}, c1, c2;
  kin_mat3 S;
  kin_m3_skew(&a, &S);
  kin_m3_mul_v(&S, &b, &c1);
  kin_v3_cross(&a, &b, &c2);
  Eigen::Vector3d e = toEigen(a).cross(toEigen(b));
  EXPECT_LT((toEigen(c1) - e).norm(), 1e-15);
  EXPECT_LT((toEigen(c2) - e).norm(), 1e-15);
}

TEST(KinMath, CholeskySolveMatchesEigenLLT) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> d(-1, 1);
  for (int k = 0; k < 1000; k++) {
    Eigen::Matrix<double, 6, 6> M;
    for (int i = 0; i < 36; i++) M.data()[i] = d(rng);
    Eigen::Matrix<double, 6, 6> S = M * M.transpose() + 1e-3 * Eigen::Matrix<double, 6, 6>::Identity();
    Eigen::Matrix<double, 6, 1> b;
    for (int i = 0; i < 6; i++) b(i) = d(rng);
    kin_mat6 s = fromEigen(S);
    kin_vec6 bb = fromEigen6(b), y;
    ASSERT_EQ(kin_m6_cholesky_solve(&s, &bb, &y), KIN_OK);
    Eigen::Matrix<double, 6, 1> ye = S.llt().solve(b);
    EXPECT_LT((toEigen(y) - ye).norm() / ye.norm(), 1e-9);
    // aat_plus_lambda against Eigen
    kin_mat6 m = fromEigen(M), aat;
    kin_m6_aat_plus_lambda(&m, 0.5, &aat);
    EXPECT_LT((toEigen(aat) - (M * M.transpose() + 0.5 * Eigen::Matrix<double, 6, 6>::Identity())).norm(), 1e-13);
  }
}

TEST(KinMath, CholeskyRefusesSingularIndefiniteAndNaN) {
  kin_mat6 s{};
  kin_vec6 b = {{1, 1, 1, 1, 1, 1}}, y = {{7, 7, 7, 7, 7, 7}};
  EXPECT_EQ(kin_m6_cholesky_solve(&s, &b, &y), KIN_ENOTPD);  // zero matrix
  for (int i = 0; i < 6; i++) s.m[i][i] = 1.0;
  s.m[3][3] = -1.0;
  EXPECT_EQ(kin_m6_cholesky_solve(&s, &b, &y), KIN_ENOTPD);  // indefinite
  s.m[3][3] = NAN;
  EXPECT_EQ(kin_m6_cholesky_solve(&s, &b, &y), KIN_ENOTPD);
  EXPECT_EQ(y.v[0], 7.0);  // untouched on failure
}

TEST(KinQuat, RotToQuatRoundTripAndMatchesEigenUpToSign) {
  std::mt19937_64 rng(3);
  for (int k = 0; k < 5000; k++) {
    Eigen::Matrix3d R = randomRotation(rng);
    kin_mat3 r = fromEigen(R), back;
    kin_quat q;
    kin_rot_to_quat(&r, &q);
    EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0, 1e-14);
    EXPECT_GE(q.w, 0.0);  // deterministic sign
    Eigen::Quaterniond qe(R);
    double s = (qe.w() < 0) ? -1 : 1;
    EXPECT_NEAR(q.w, s * qe.w(), 1e-12);
    EXPECT_NEAR(q.x, s * qe.x(), 1e-12);
    EXPECT_NEAR(q.y, s * qe.y(), 1e-12);
    EXPECT_NEAR(q.z, s * qe.z(), 1e-12);
    kin_quat_to_rot(&q, &back);
    EXPECT_LT((toEigen(back) - R).norm(), 1e-13);
  }
}

TEST(KinQuat, RobustNearHalfTurn) {
  // (A.8) divides by 4 eta, which is 0 for a half turn; Shepperd must not.
  for (double eps : {0.0, 1e-12, 1e-8}) {
    Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI - eps, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    kin_mat3 r = fromEigen(R), back;
    kin_quat q;
    kin_rot_to_quat(&r, &q);
    kin_quat_to_rot(&q, &back);
    EXPECT_LT((toEigen(back) - R).norm(), 1e-13) << eps;
    EXPECT_GE(q.w, 0.0);
  }
  // Exactly a half turn about x: w == 0, sign fixed by x > 0.
  kin_mat3 r = {{{1, 0, 0}, {0, -1, 0}, {0, 0, -1}}};
  kin_quat q;
  kin_rot_to_quat(&r, &q);
  EXPECT_EQ(q.w, 0.0);
  EXPECT_NEAR(q.x, 1.0, 1e-15);
}

TEST(KinQuat, ProductIsRotationProduct) {
  std::mt19937_64 rng(4);
  for (int k = 0; k < 1000; k++) {
    Eigen::Matrix3d A = randomRotation(rng), B = randomRotation(rng);
    kin_mat3 a = fromEigen(A), b = fromEigen(B), ab;
    kin_quat qa, qb, qab;
    kin_rot_to_quat(&a, &qa);
    kin_rot_to_quat(&b, &qb);
    kin_quat_mul(&qa, &qb, &qab);  // (A.4)
    kin_quat_to_rot(&qab, &ab);
    EXPECT_LT((toEigen(ab) - A * B).norm(), 1e-13);
  }
}

TEST(KinQuat, RpyConventionAndRoundTrip) {
  // R = Rz(yaw) Ry(pitch) Rx(roll), the data sheet's convention.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> a(-M_PI, M_PI), p(-M_PI / 2 + 1e-3, M_PI / 2 - 1e-3);
  for (int k = 0; k < 2000; k++) {
    double r = a(rng), pi = p(rng), y = a(rng);
    Eigen::Matrix3d Re = (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(pi, Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX())).toRotationMatrix();
    kin_mat3 R;
    kin_rpy_to_rot(r, pi, y, &R);
    EXPECT_LT((toEigen(R) - Re).norm(), 1e-14);
    double r2, p2, y2;
    kin_rot_to_rpy(&R, &r2, &p2, &y2);
    EXPECT_NEAR(r2, r, 1e-9);
    EXPECT_NEAR(p2, pi, 1e-9);
    EXPECT_NEAR(y2, y, 1e-9);
  }
  // Gimbal lock: the matrix is reproduced even though the angles are not unique.
  for (double pitch : {M_PI / 2, -M_PI / 2}) {
    kin_mat3 R, R2;
    kin_rpy_to_rot(0.3, pitch, -0.7, &R);
    double r2, p2, y2;
    kin_rot_to_rpy(&R, &r2, &p2, &y2);
    kin_rpy_to_rot(r2, p2, y2, &R2);
    EXPECT_LT((toEigen(R2) - toEigen(R)).norm(), 1e-12);
  }
  // The thesis's target orientation rpy (-90, 0, -90).
  kin_mat3 R;
  kin_rpy_to_rot(-M_PI / 2, 0, -M_PI / 2, &R);
  Eigen::Matrix3d expect;
  expect << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  EXPECT_LT((toEigen(R) - expect).norm(), 1e-15);
}

TEST(KinQuat, OrientationErrorMatchesAngleAxisOfRelativeRotation) {
  std::mt19937_64 rng(6);
  for (int k = 0; k < 2000; k++) {
    Eigen::Matrix3d Rt = randomRotation(rng), Rc = randomRotation(rng);
    kin_mat3 rt = fromEigen(Rt), rc = fromEigen(Rc);
    kin_vec3 eth, eb;
    kin_orientation_error_thesis(&rt, &rc, &eth);
    kin_orientation_error_base(&rt, &rc, &eb);
    Eigen::AngleAxisd aa(Rt.transpose() * Rc);  // (5.11)
    Eigen::Vector3d rv = aa.angle() * aa.axis();
    if (aa.angle() > M_PI - 1e-6) continue;  // axis sign ambiguous at pi
    EXPECT_LT((toEigen(eth) - rv).norm(), 1e-9);
    // base form: rotating the TCP by exp(e_b) gives the target.
    Eigen::Vector3d e = toEigen(eb);
    Eigen::Matrix3d corr = e.norm() > 0 ? Eigen::AngleAxisd(e.norm(), e.normalized()).toRotationMatrix()
                                        : Eigen::Matrix3d::Identity();
    EXPECT_LT((corr * Rc - Rt).norm(), 1e-9);
  }
}

TEST(KinQuat, SlerpEndpointsAndMidpoint) {
  kin_quat a = {1, 0, 0, 0};
  kin_quat b = {std::cos(0.5), std::sin(0.5), 0, 0};  // 1 rad about x
  kin_quat m;
  kin_quat_slerp(&a, &b, 0.5, &m);
  EXPECT_NEAR(m.w, std::cos(0.25), 1e-14);
  EXPECT_NEAR(m.x, std::sin(0.25), 1e-14);
  kin_quat nb = {-b.w, -b.x, -b.y, -b.z};  // same rotation, other sign
  kin_quat_slerp(&a, &nb, 0.5, &m);
  EXPECT_NEAR(std::fabs(m.w), std::cos(0.25), 1e-14);
}
