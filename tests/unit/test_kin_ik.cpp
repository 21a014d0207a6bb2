// Damped least squares and adjoint Jacobian inversion (firmware/kin/kin_ik.c)
// against Eigen: SVD form of the DLS, the exact inverse, and the direction
// property of the adjoint method at and near the wrist singularity.
#include <gtest/gtest.h>

#include "test_support.hpp"

using namespace modicas_test;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

namespace {

Vec6 randomUnitTwist(std::mt19937_64 &rng) {
  std::normal_distribution<double> n(0, 1);
  Vec6 u;
  for (int i = 0; i < 6; i++) u(i) = n(rng);
  return u.normalized();
}

// Angle between two vectors [rad]; 0 for parallel and same sense.
double angleBetween(const Vec6 &a, const Vec6 &b) {
  double c = a.dot(b) / (a.norm() * b.norm());
  return std::acos(std::clamp(c, -1.0, 1.0));
}

pa10_kin_params defaultParams() {
  pa10_kin_params kp;
  pa10_kin_params_default(&kp);
  pa10_kin_set_tcp(&kp, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
  return kp;
}

}  // namespace

TEST(KinDls, DampingFactorFollowsEquation634) {
  kin_dls_params p{0.01, 0.004};
  EXPECT_DOUBLE_EQ(kin_dls_lambda(&p, 0.0), 0.01);
  EXPECT_DOUBLE_EQ(kin_dls_lambda(&p, 0.002), 0.01 * 0.25);
  EXPECT_DOUBLE_EQ(kin_dls_lambda(&p, 0.004), 0.0);
  EXPECT_DOUBLE_EQ(kin_dls_lambda(&p, 1.0), 0.0);
}

TEST(KinDls, EqualsEigenSvdFormAtRandomPosesAndDampings) {
  // (6.31): J* = V S* U^T with S*_i = rho_i / (rho_i^2 + lambda).
  pa10_kin_params kp = defaultParams();
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> lam(0.0, 0.01);
  for (int k = 0; k < 2000; k++) {
    auto q = randomJoints(rng);
    pa10_fk fk = fkOf(kp, q);
    kin_mat6 J;
    pa10_jacobian(&fk, PA10_POINT_TCP, &J);
    double lambda = (k % 4 == 0) ? 1e-6 : lam(rng);
    Vec6 x = randomUnitTwist(rng) * 0.1;
    kin_vec6 xx = fromEigen6(x), qd;
    ASSERT_EQ(kin_dls_solve(&J, &xx, lambda, &qd), KIN_OK);
    Eigen::JacobiSVD<Mat6> svd(toEigen(J), Eigen::ComputeFullU | Eigen::ComputeFullV);
    Vec6 s = svd.singularValues();
    Vec6 sstar = s.array() / (s.array().square() + lambda);
    Vec6 ref = svd.matrixV() * sstar.asDiagonal() * svd.matrixU().transpose() * x;
    EXPECT_LT((toEigen(qd) - ref).norm(), 1e-9 * std::max(1.0, ref.norm())) << k;
  }
}

TEST(KinDls, ReducesToTheInverseAtZeroDamping) {
  pa10_kin_params kp = defaultParams();
  std::mt19937_64 rng(22);
  int n = 0;
  for (int k = 0; k < 2000; k++) {
    auto q = randomJoints(rng);
    pa10_fk fk = fkOf(kp, q);
    pa10_singularity sg;
    pa10_singularities(&kp, &fk, &sg);
    if (sg.manipulability < 1e-3) continue;
    kin_mat6 J;
    pa10_jacobian(&fk, PA10_POINT_TCP, &J);
    Vec6 x = randomUnitTwist(rng);
    kin_vec6 xx = fromEigen6(x), qd;
    ASSERT_EQ(kin_dls_solve(&J, &xx, 0.0, &qd), KIN_OK);
    Vec6 ref = toEigen(J).fullPivLu().solve(x);
    EXPECT_LT((toEigen(qd) - ref).norm(), 1e-8 * ref.norm());
    n++;
  }
  EXPECT_GT(n, 500);
}

TEST(KinDls, StaysFiniteAtTheSingularityAndRefusesBadInput) {
  pa10_kin_params kp = defaultParams();
  pa10_fk fk = fkOf(kp, deg({0, 10, 80, 0, 0, 0}));
  kin_dls_params dp;
  kin_dls_params_default(&dp);
  kin_vec6 x = {{0, 0.05, 0, 0, 0, 0}}, qd;
  double lambda = -1;
  ASSERT_EQ(pa10_ik_dls(&kp, &fk, PA10_POINT_TCP, &dp, &x, &qd, &lambda), KIN_OK);
  EXPECT_DOUBLE_EQ(lambda, dp.lambda0);  // w = 0 -> full damping
  EXPECT_TRUE(kin_all_finite(qd.v, 6));
  kin_mat6 J;
  pa10_jacobian(&fk, PA10_POINT_TCP, &J);
  EXPECT_EQ(kin_dls_solve(&J, &x, 0.0, &qd), KIN_ENOTPD);  // singular, undamped
  EXPECT_EQ(kin_dls_solve(&J, &x, -1.0, &qd), KIN_EINVAL);
  x.v[2] = NAN;
  EXPECT_EQ(kin_dls_solve(&J, &x, 0.1, &qd), KIN_EINVAL);
}

TEST(KinAdjoint, EqualsTheInverseAwayFromSingularities) {
  pa10_kin_params kp = defaultParams();
  kin_adjoint_params ap;
  kin_adjoint_params_default(&ap);
  ap.qdot_max = 1e6;  // restriction never active
  std::mt19937_64 rng(23);
  int n = 0;
  for (int k = 0; k < 2000; k++) {
    auto q = randomJoints(rng);
    pa10_fk fk = fkOf(kp, q);
    pa10_singularity sg;
    pa10_singularities(&kp, &fk, &sg);
    if (sg.manipulability < 1e-3) continue;
    kin_mat6 J;
    pa10_jacobian(&fk, PA10_POINT_TCP, &J);
    Vec6 x = randomUnitTwist(rng) * 0.1;
    kin_vec6 xx = fromEigen6(x), qd;
    kin_adjoint_info info;
    ASSERT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &xx, &qd, &info), KIN_OK);
    EXPECT_EQ(info.kind, ADJ_EXACT);
    EXPECT_EQ(info.sigma, info.det < 0 ? -1 : 1);
    Vec6 ref = toEigen(J).fullPivLu().solve(x);
    EXPECT_LT((toEigen(qd) - ref).norm(), 1e-9 * ref.norm());
    n++;
  }
  EXPECT_GT(n, 500);
}

TEST(KinAdjoint, DirectionExactAndSpeedBoundedNearTheWristSingularity) {
  // Poses with s5 from 1e-1 down to 1e-8 and random directions: J qdot is
  // parallel to u and points the same way; ||qdot|| <= qdmax v / vmax (6.52).
  pa10_kin_params kp = defaultParams();
  kin_adjoint_params ap;
  kin_adjoint_params_default(&ap);
  std::mt19937_64 rng(24);
  int restricted = 0;
  for (int k = 0; k < 3000; k++) {
    auto q = randomJoints(rng);
    double s5 = std::pow(10.0, -1.0 - 7.0 * (k % 100) / 99.0) * ((k & 1) ? 1 : -1);
    q[4] = std::asin(s5);
    pa10_fk fk = fkOf(kp, q);
    pa10_singularity sg;
    pa10_singularities(&kp, &fk, &sg);
    if (sg.dist_arm < 0.05 || sg.dist_shoulder < 0.02) continue;  // wrist only
    kin_mat6 J;
    pa10_jacobian(&fk, PA10_POINT_TCP, &J);
    double v = 0.2 * ap.v_max;
    Vec6 u = randomUnitTwist(rng);
    kin_vec6 xx = fromEigen6(u * v), qd;
    kin_adjoint_info info;
    ASSERT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &xx, &qd, &info), KIN_OK);
    Vec6 qde = toEigen(qd);
    EXPECT_LE(qde.norm(), ap.qdot_max * v / ap.v_max * (1 + 1e-12));
    Vec6 xr = toEigen(J) * qde;
    ASSERT_GT(xr.norm(), 0.0);
    EXPECT_LT(angleBetween(xr, u), 1e-6) << "s5=" << s5 << " case " << info.kind;
    if (info.kind == ADJ_RESTRICTED) restricted++;
  }
  EXPECT_GT(restricted, 100);  // the restriction was really exercised
}

TEST(KinAdjoint, TypeBAtTheSingularityMovesExactly) {
  // At s5 = 0 a direction without a component along the singular direction
  // (here: the escape direction orthogonal to it) is reproduced exactly,
  // J qdot = x (6.58), (6.66).
  pa10_kin_params kp = defaultParams();
  kin_adjoint_params ap;
  kin_adjoint_params_default(&ap);
  ap.qdot_max = 1e3;
  pa10_fk fk = fkOf(kp, deg({20, 10, 80, 35, 0, -15}));
  kin_mat6 J, adj;
  pa10_jacobian(&fk, PA10_POINT_TCP, &J);
  pa10_adjugate(&kp, &fk, PA10_POINT_TCP, &adj);
  // Feasible directions are the range of J: take J times random joint rates.
  std::mt19937_64 rng(25);
  for (int k = 0; k < 200; k++) {
    Vec6 qr = randomUnitTwist(rng);
    Vec6 x = toEigen(J) * qr;
    x *= 0.05 / x.norm();
    kin_vec6 xx = fromEigen6(x), qd;
    kin_adjoint_info info;
    ASSERT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &xx, &qd, &info), KIN_OK);
    EXPECT_EQ(info.kind, ADJ_TYPE_B);
    EXPECT_LT((toEigen(adj) * x).norm(), 1e-12);  // it is a type-B relation
    EXPECT_LT((toEigen(J) * toEigen(qd) - x).norm(), 1e-12);
  }
}

// The direction the arm cannot take at a pose: the left null vector of J
// (last column of U in Eigen's SVD), as a unit twist.
static Vec6 singularDirection(const kin_mat6 &J) {
  Eigen::JacobiSVD<Mat6> svd(toEigen(J), Eigen::ComputeFullU);
  return svd.matrixU().col(5);
}

TEST(KinAdjoint, TypeAAtTheSingularityIsSelfMotionThatTurnsTheSingularDirectionAway) {
  // At s5 = 0 with a command that has a component along the singular
  // direction: J qdot = 0 (the TCP does not move), only W1 and W3 turn, W2
  // stays at 0, and a short walk along the self-motion reaches a pose where
  // the same command is of type B (adj(J) u = 0, checked with Eigen).
  pa10_kin_params kp = defaultParams();
  kin_adjoint_params ap;
  kin_adjoint_params_default(&ap);
  ap.dt = 0.001;  // the walk below integrates with this step
  for (auto qstart : {deg({0, 10, 80, 0, 0, 0}), deg({-30, 25, 60, 40, 0, 10})}) {
    auto q = qstart;
    pa10_fk fk0 = fkOf(kp, q);
    kin_mat6 J0;
    pa10_jacobian(&fk0, PA10_POINT_TCP, &J0);
    Vec6 y = singularDirection(J0);
    Vec6 x;
    x << 0.6, -0.2, 0.3, 0.1, 0.2, -0.1;          // something feasible ...
    x = (x.normalized() + 2.0 * y).normalized() * 0.02;  // ... plus the singular direction
    Eigen::Vector3d p0 = toEigen(fk0.base_T_tcp.p);
    const double dt = 0.001;
    bool reached_b = false;
    for (int steps = 0; steps < 100000 && !reached_b; steps++) {
      pa10_fk fk = fkOf(kp, q);
      kin_vec6 xx = fromEigen6(x), qd;
      kin_adjoint_info info;
      ASSERT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &xx, &qd, &info), KIN_OK);
      if (info.kind == ADJ_TYPE_B) {
        kin_mat6 adj;
        pa10_adjugate(&kp, &fk, PA10_POINT_TCP, &adj);
        EXPECT_LT((toEigen(adj) * x).norm(), 1e-6 * toEigen(adj).norm() * x.norm());
        reached_b = true;
        break;
      }
      ASSERT_EQ(info.kind, ADJ_TYPE_A) << steps;
      kin_mat6 J;
      pa10_jacobian(&fk, PA10_POINT_TCP, &J);
      EXPECT_LT((toEigen(J) * toEigen(qd)).norm(), 1e-12);
      EXPECT_EQ(qd.v[0], 0.0);
      EXPECT_EQ(qd.v[1], 0.0);
      EXPECT_EQ(qd.v[2], 0.0);
      EXPECT_EQ(qd.v[4], 0.0);  // W2 stays singular during the self-motion
      EXPECT_LE(toEigen(qd).norm(), ap.qdot_max * x.norm() / ap.v_max * (1 + 1e-12));
      for (int i = 0; i < 6; i++) q[i] += qd.v[i] * dt;
    }
    EXPECT_TRUE(reached_b);
    EXPECT_LE(std::fabs(q[3] - qstart[3]), M_PI / 2 + 0.01);  // the short way round
    pa10_fk fk = fkOf(kp, q);
    EXPECT_LT((toEigen(fk.base_T_tcp.p) - p0).norm(), 1e-12);  // the TCP never moved
  }
}

// Integrate a constant commanded twist from a start pose with one of the two
// inverses and measure how far the TCP leaves the ideal screw path
// p = p0 + v tau, R = exp(w tau) R0 (tau from the progress along v).
struct PathDeviation {
  double max_pos = 0, max_ori = 0, progress = 0;
};
static PathDeviation followTwist(const pa10_kin_params &kp, std::array<double, 6> q, const Vec6 &x,
                                 bool adjoint, double travel, double duration = 100.0) {
  const double dt = 0.002;
  kin_adjoint_params ap;
  kin_adjoint_params_default(&ap);
  ap.dt = dt;
  kin_dls_params dp;
  kin_dls_params_default(&dp);
  pa10_fk fk0 = fkOf(kp, q);
  Eigen::Vector3d p0 = toEigen(fk0.base_T_tcp.p);
  Eigen::Matrix3d R0 = toEigen(fk0.base_T_tcp.R);
  Eigen::Vector3d v = x.head<3>(), w = x.tail<3>();
  PathDeviation d;
  for (int s = 0; s * dt < duration; s++) {
    pa10_fk fk = fkOf(kp, q);
    Eigen::Vector3d p = toEigen(fk.base_T_tcp.p);
    Eigen::Matrix3d R = toEigen(fk.base_T_tcp.R);
    double tau = (p - p0).dot(v) / v.squaredNorm();
    d.progress = tau * v.norm();
    Eigen::Vector3d e = p - (p0 + v * tau);
    Eigen::Matrix3d Rideal = (w.norm() * tau != 0.0)
        ? Eigen::AngleAxisd(w.norm() * tau, w.normalized()).toRotationMatrix() * R0 : R0;
    Eigen::AngleAxisd ea(R * Rideal.transpose());
    d.max_pos = std::max(d.max_pos, e.norm());
    d.max_ori = std::max(d.max_ori, ea.angle());
    if (d.progress > travel) break;
    kin_vec6 xx = fromEigen6(x), qd;
    int rc = adjoint ? pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &xx, &qd, nullptr)
                     : pa10_ik_dls(&kp, &fk, PA10_POINT_TCP, &dp, &xx, &qd, nullptr);
    if (rc != KIN_OK) std::abort();
    for (int i = 0; i < 6; i++) q[i] += qd.v[i] * dt;
  }
  return d;
}

TEST(KinAdjoint, EscapesTheWristSingularityAlongTheSingularDirectionWithoutDeviation) {
  // Thesis 6.5.2: from {0,10,80,0,0,0} (s5 = 0), command a motion along the
  // direction the arm cannot take there. The adjoint first turns the wrist in
  // its null space, then leaves along the commanded screw: the TCP stays on
  // it (under 0.05 mm / 0.05 deg over 30 mm). DLS, at the same command,
  // leaves the path measurably more.
  pa10_kin_params kp = defaultParams();
  auto q0 = deg({0, 10, 80, 0, 0, 0});
  pa10_fk fk0 = fkOf(kp, q0);
  kin_mat6 J0;
  pa10_jacobian(&fk0, PA10_POINT_TCP, &J0);
  Vec6 y = singularDirection(J0);
  if (y.head<3>().dot(Eigen::Vector3d(1, 1, 1)) < 0) y = -y;
  Vec6 x = y / y.head<3>().norm() * 0.02;  // 20 mm/s of TCP speed
  PathDeviation a = followTwist(kp, q0, x, true, 0.03);
  PathDeviation d = followTwist(kp, q0, x, false, 0.03, 60.0);
  EXPECT_GT(a.progress, 0.03);
  EXPECT_LT(a.max_pos, 5e-5);
  EXPECT_LT(a.max_ori / kDeg, 0.05);
  // DLS cannot leave along it at all: J^T y = 0 there, so it never starts.
  EXPECT_LT(d.progress, 1e-3);
  // A feasible (type-B) direction at the singularity, +Y of the thesis's
  // experiment: both leave the singularity, the adjoint exactly.
  Vec6 ypos;
  ypos << 0, 0.02, 0, 0, 0, 0;
  PathDeviation a2 = followTwist(kp, q0, ypos, true, 0.03);
  EXPECT_GT(a2.progress, 0.03);
  EXPECT_LT(a2.max_pos, 5e-5);
  EXPECT_LT(a2.max_ori / kDeg, 0.05);
}

TEST(KinAdjoint, PassesNearTheWristSingularityOnThePathWhereDlsDeviates) {
  // Thesis 6.5.3: from {0,11,81,0,-2,0} (2 deg from the wrist singularity)
  // command the near-singular direction. The adjoint slows down but keeps
  // the direction; DLS keeps its speed and leaves the path.
  pa10_kin_params kp = defaultParams();
  auto q0 = deg({0, 11, 81, 0, -2, 0});
  pa10_fk fk0 = fkOf(kp, q0);
  kin_mat6 J0;
  pa10_jacobian(&fk0, PA10_POINT_TCP, &J0);
  Vec6 y = singularDirection(J0);
  Vec6 x = y / y.head<3>().norm() * 0.02;
  PathDeviation a = followTwist(kp, q0, x, true, 0.01, 20.0);
  PathDeviation d = followTwist(kp, q0, x, false, 0.01, 20.0);
  EXPECT_GT(a.progress, 0.002);
  EXPECT_LT(a.max_pos, 1e-4);
  EXPECT_GT(d.max_pos + 0.1 * d.max_ori, 10 * (a.max_pos + 0.1 * a.max_ori))
      << "dls " << d.max_pos << " m " << d.max_ori << " rad, adjoint " << a.max_pos << " m " << a.max_ori;
  std::printf("near-singular pass: adjoint %.4f mm %.4f deg (progress %.1f mm); dls %.4f mm %.4f deg (progress %.1f mm)\n",
              a.max_pos * 1e3, a.max_ori / kDeg, a.progress * 1e3, d.max_pos * 1e3, d.max_ori / kDeg, d.progress * 1e3);
}

TEST(KinAdjoint, ZeroCommandAndBadInput) {
  pa10_kin_params kp = defaultParams();
  kin_adjoint_params ap;
  kin_adjoint_params_default(&ap);
  pa10_fk fk = fkOf(kp, deg({0, 15, 100, 0, -25, 0}));
  kin_vec6 x = {{0, 0, 0, 0, 0, 0}}, qd = {{9, 9, 9, 9, 9, 9}};
  kin_adjoint_info info;
  ASSERT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info), KIN_OK);
  EXPECT_EQ(info.kind, ADJ_ZERO);
  for (double v : qd.v) EXPECT_EQ(v, 0.0);
  x.v[0] = NAN;
  qd.v[0] = 5;
  EXPECT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info), KIN_EINVAL);
  EXPECT_EQ(qd.v[0], 5.0);
  x.v[0] = 0.1;
  ap.v_max = 0;
  EXPECT_EQ(pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info), KIN_EINVAL);
}
