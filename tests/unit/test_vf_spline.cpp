// Reference trajectory (firmware/vf/vf_spline.c): the Catmull-Rom curve (B.6)
// against an independent Eigen evaluation, the arc-length parameterisation
// (B.2) against a dense polyline, the closest point (appendix C) against a
// dense brute-force search, the tangent (5.29).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "test_support.hpp"

extern "C" {
#include "vf/vf_spline.h"
}

using namespace modicas_test;
using Eigen::Matrix4d;
using Eigen::Vector3d;
using Eigen::Vector4d;

namespace {

Vector3d ev(const kin_vec3 &v) { return {v.v[0], v.v[1], v.v[2]}; }

// The oracle: (B.6) with tension 1/2 in matrix form, reflected end points.
struct Oracle {
  std::vector<Vector3d> P;
  Vector3d ctrl(int i) const {
    int n = (int)P.size();
    if (i < 0) return 2 * P[0] - P[1];
    if (i >= n) return 2 * P[n - 1] - P[n - 2];
    return P[i];
  }
  Vector3d at(double u, Vector3d *d = nullptr) const {
    int n = (int)P.size();
    u = std::clamp(u, 0.0, (double)(n - 1));
    int i = std::min((int)std::floor(u), n - 2);
    double t = u - i;
    Matrix4d M;
    M << -1, 3, -3, 1, 2, -5, 4, -1, -1, 0, 1, 0, 0, 2, 0, 0;
    M *= 0.5;
    Eigen::Matrix<double, 4, 3> G;
    for (int k = 0; k < 4; k++) G.row(k) = ctrl(i - 1 + k).transpose();
    Vector4d T(t * t * t, t * t, t, 1), dT(3 * t * t, 2 * t, 1, 0);
    if (d) *d = (dT.transpose() * M * G).transpose();
    return (T.transpose() * M * G).transpose();
  }
  // dense polyline: (u, cumulative length, point)
  void dense(int per_seg, std::vector<double> &us, std::vector<double> &len,
             std::vector<Vector3d> &pts) const {
    int n = (int)P.size();
    int N = per_seg * (n - 1);
    us.resize(N + 1);
    len.resize(N + 1);
    pts.resize(N + 1);
    for (int j = 0; j <= N; j++) {
      us[j] = (double)j / per_seg;
      pts[j] = at(us[j]);
      len[j] = j == 0 ? 0.0 : len[j - 1] + (pts[j] - pts[j - 1]).norm();
    }
  }
};

std::vector<Vector3d> sinusZX(int n) {  // the thesis's 5.9.3 sinus in the ZX plane
  std::vector<Vector3d> P;
  for (int i = 0; i < n; i++) {
    double x = 0.45 + 0.2 * i / (n - 1);
    P.emplace_back(x, 0.05, 0.5 + 0.03 * std::sin(2 * M_PI * (x - 0.45) / 0.1));
  }
  return P;
}

std::vector<Vector3d> circleXY(int n, double r, double span) {
  std::vector<Vector3d> P;
  for (int i = 0; i < n; i++) {
    double a = span * i / (n - 1);
    P.emplace_back(0.5 + r * std::cos(a), r * std::sin(a), 0.45);
  }
  return P;
}

std::unique_ptr<vf_spline> build(const std::vector<Vector3d> &P) {
  std::vector<std::array<double, 3>> raw;
  for (auto &p : P) raw.push_back({p(0), p(1), p(2)});
  auto s = std::make_unique<vf_spline>();
  if (vf_spline_init(s.get(), reinterpret_cast<const double(*)[3]>(raw.data()), (int)raw.size()) !=
      KIN_OK)
    return nullptr;
  return s;
}

}  // namespace

TEST(VfSpline, CatmullRomMatchesTheMatrixForm) {
  Oracle o{sinusZX(17)};
  auto s = build(o.P);
  ASSERT_TRUE(s);
  for (int i = 0; i <= 1600; i++) {
    double u = 16.0 * i / 1600;
    kin_vec3 q, dq;
    vf_spline_eval_u(s.get(), u, &q, &dq);
    Vector3d d;
    Vector3d r = o.at(u, &d);
    EXPECT_LT((ev(q) - r).norm(), 1e-14);
    EXPECT_LT((ev(dq) - d).norm(), 1e-13);
  }
  // it interpolates the control points (B.2) and is C1 at the knots (B.3)
  for (int i = 0; i < 17; i++) {
    kin_vec3 q;
    vf_spline_eval_u(s.get(), i, &q, nullptr);
    EXPECT_LT((ev(q) - o.P[i]).norm(), 1e-15);
  }
  for (int i = 1; i < 16; i++) {
    Vector3d dl, dr;
    o.at(i - 1e-9, &dl);
    o.at(i + 1e-9, &dr);
    EXPECT_LT((dl - dr).norm(), 1e-7);
    EXPECT_LT((dr - 0.5 * (o.P[i + 1] - o.P[i - 1])).norm(), 1e-7);  // tension 1/2
  }
}

TEST(VfSpline, ArcLengthParameterisation) {
  for (auto P : {sinusZX(17), circleXY(12, 0.08, 1.5 * M_PI), circleXY(2, 0.1, 1.0)}) {
    Oracle o{P};
    auto s = build(P);
    ASSERT_TRUE(s);
    std::vector<double> us, len;
    std::vector<Vector3d> pts;
    o.dense(4000, us, len, pts);
    double L = len.back();
    EXPECT_NEAR(s->L, L, 1e-8 * L + 1e-10);  // (B.8)
    EXPECT_NEAR(vf_spline_arc_u(s.get(), (double)(P.size() - 1)), s->L, 1e-12);
    // the knots are equally spaced in arc length (B.2 steps 2-3)
    for (int k = 0; k <= s->m; k++) {
      double sk = vf_spline_arc_u(s.get(), s->u[k]);
      EXPECT_NEAR(sk, k * s->h, 1e-11);
    }
    // P(s) is on the curve and s is arc length between the knots too
    double worst = 0.0;
    for (int i = 0; i <= 3000; i++) {
      double sv = s->L * i / 3000;
      double u = vf_spline_u_of_s(s.get(), sv, nullptr);
      worst = std::max(worst, std::abs(vf_spline_arc_u(s.get(), u) - sv));
    }
    EXPECT_LT(worst, 2e-5 * s->L);  // a few micrometres on a 0.3 m path
    // monotone
    double prev = -1;
    for (int i = 0; i <= 5000; i++) {
      double u = vf_spline_u_of_s(s.get(), s->L * i / 5000, nullptr);
      EXPECT_GE(u, prev);
      prev = u;
    }
    // unit tangent (5.29) parallel to dQ/du
    for (int i = 0; i <= 100; i++) {
      kin_vec3 p, t;
      vf_spline_eval_s(s.get(), s->L * i / 100, &p, &t);
      double u = vf_spline_u_of_s(s.get(), s->L * i / 100, nullptr);
      Vector3d d;
      Vector3d r = o.at(u, &d);
      EXPECT_LT((ev(p) - r).norm(), 1e-14);
      EXPECT_NEAR(ev(t).norm(), 1.0, 1e-14);
      EXPECT_LT((ev(t) - d.normalized()).norm(), 1e-12);
    }
  }
}

TEST(VfSpline, ClosestPointMatchesDenseBruteForce) {
  std::mt19937_64 rng(2024);
  double worst_pos = 0.0, worst_dist = 0.0;
  for (auto P : {sinusZX(17), circleXY(12, 0.08, 1.5 * M_PI), circleXY(32, 0.05, 1.9 * M_PI)}) {
    Oracle o{P};
    auto s = build(P);
    ASSERT_TRUE(s);
    std::vector<double> us, len;
    std::vector<Vector3d> pts;
    o.dense(1000, us, len, pts);
    Vector3d lo = pts[0], hi = pts[0];
    for (auto &p : pts) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    std::uniform_real_distribution<double> ux(lo(0) - 0.02, hi(0) + 0.02),
        uy(lo(1) - 0.02, hi(1) + 0.02), uz(lo(2) - 0.02, hi(2) + 0.02);
    for (int trial = 0; trial < 100; trial++) {
      Vector3d q(ux(rng), uy(rng), uz(rng));
      // brute force: the best dense sample, then golden section on the
      // neighbouring interval of the oracle curve
      size_t jb = 0;
      for (size_t j = 1; j < pts.size(); j++)
        if ((pts[j] - q).squaredNorm() < (pts[jb] - q).squaredNorm()) jb = j;
      double a = us[jb > 0 ? jb - 1 : 0], b = us[std::min(jb + 1, us.size() - 1)];
      for (int it = 0; it < 200; it++) {
        double m1 = a + 0.381966 * (b - a), m2 = b - 0.381966 * (b - a);
        if ((o.at(m1) - q).squaredNorm() < (o.at(m2) - q).squaredNorm())
          b = m2;
        else
          a = m1;
      }
      Vector3d pb = o.at(0.5 * (a + b));
      kin_vec3 qk = {{q(0), q(1), q(2)}};
      vf_spline_hit hit;
      vf_spline_closest(s.get(), &qk, -1.0, 0.0, &hit);
      double dist_b = (pb - q).norm();
      worst_dist = std::max(worst_dist, std::abs(hit.dist - dist_b));
      // where the nearest point is unique (not equidistant branches)
      if (std::abs(hit.dist - dist_b) < 1e-9) worst_pos = std::max(worst_pos, (ev(hit.p) - pb).norm());
      EXPECT_LE(hit.dist, dist_b + 1e-9);
      // (5.30) and (5.29): the error is orthogonal to the tangent inside the curve
      if (hit.s > 1e-6 && hit.s < s->L - 1e-6) {
        EXPECT_LT(std::abs(ev(hit.tangent).dot(ev(hit.p) - q)), 1e-6);
      }
    }
  }
  EXPECT_LT(worst_pos, 1e-6);
  EXPECT_LT(worst_dist, 1e-9);
  std::printf("[ VfSpline ] closest point vs brute force: max position diff %.3g m, max distance diff %.3g m\n",
              worst_pos, worst_dist);
}

TEST(VfSpline, TrackingKeepsItsBranch) {
  // a hairpin: two parallel branches 10 mm apart
  std::vector<Vector3d> P = {{0.4, 0, 0.5}, {0.5, 0, 0.5}, {0.55, 0.005, 0.5},
                             {0.5, 0.01, 0.5}, {0.4, 0.01, 0.5}};
  auto s = build(P);
  ASSERT_TRUE(s);
  kin_vec3 q = {{0.45, 0.0045, 0.5}};  // just on the first branch's side
  vf_spline_hit h0, h1, h2;
  vf_spline_closest(s.get(), &q, -1.0, 0.0, &h0);
  EXPECT_LT(h0.p.v[1], 0.002);
  kin_vec3 q2 = {{0.45, 0.0055, 0.5}};  // crossed the middle by 1 mm
  vf_spline_closest(s.get(), &q2, h0.s, 0.002, &h1);
  EXPECT_LT(h1.p.v[1], 0.002);  // still on the first branch (hysteresis)
  vf_spline_closest(s.get(), &q2, -1.0, 0.0, &h2);
  EXPECT_GT(h2.p.v[1], 0.008);  // the global search takes the other one
}

TEST(VfSpline, RefusesBadInput) {
  vf_spline s;
  double one[1][3] = {{0, 0, 0}};
  EXPECT_EQ(vf_spline_init(&s, one, 1), KIN_EINVAL);
  double dup[3][3] = {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(vf_spline_init(&s, dup, 3), KIN_EINVAL);
  double cusp[3][3] = {{0, 0, 0}, {0.1, 0, 0}, {0, 0, 0}};  // tangent at P1 = 0
  EXPECT_EQ(vf_spline_init(&s, cusp, 3), KIN_EINVAL);
  double nan[2][3] = {{0, 0, 0}, {NAN, 0, 0}};
  EXPECT_EQ(vf_spline_init(&s, nan, 2), KIN_EINVAL);
}
