// test_support.hpp - shared helpers for the unit tests: conversions between
// the firmware's fixed-size structs and Eigen (the independent oracle),
// random joint vectors within the PA10-6C's limits, degrees.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <random>

extern "C" {
#include "kin/kin_ik.h"
#include "kin/pa10_kin.h"
}

namespace modicas_test {

constexpr double kDeg = M_PI / 180.0;

// Joint limits of the data sheet (pa10-6c.md), degrees.
constexpr std::array<double, 6> kLimitDeg = {177, 91, 137, 255, 165, 255};

inline Eigen::Matrix<double, 6, 6> toEigen(const kin_mat6 &m) {
  Eigen::Matrix<double, 6, 6> r;
  for (int i = 0; i < 6; i++)
    for (int j = 0; j < 6; j++) r(i, j) = m.m[i][j];
  return r;
}
inline Eigen::Matrix3d toEigen(const kin_mat3 &m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) r(i, j) = m.m[i][j];
  return r;
}
inline Eigen::Vector3d toEigen(const kin_vec3 &v) { return {v.v[0], v.v[1], v.v[2]}; }
inline Eigen::Matrix<double, 6, 1> toEigen(const kin_vec6 &v) {
  Eigen::Matrix<double, 6, 1> r;
  for (int i = 0; i < 6; i++) r(i) = v.v[i];
  return r;
}
inline kin_mat6 fromEigen(const Eigen::Matrix<double, 6, 6> &m) {
  kin_mat6 r;
  for (int i = 0; i < 6; i++)
    for (int j = 0; j < 6; j++) r.m[i][j] = m(i, j);
  return r;
}
inline kin_mat3 fromEigen(const Eigen::Matrix3d &m) {
  kin_mat3 r;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) r.m[i][j] = m(i, j);
  return r;
}
inline kin_vec6 fromEigen6(const Eigen::Matrix<double, 6, 1> &v) {
  kin_vec6 r;
  for (int i = 0; i < 6; i++) r.v[i] = v(i);
  return r;
}

// Uniform random joint vector within the limits [rad].
inline std::array<double, 6> randomJoints(std::mt19937_64 &rng) {
  std::array<double, 6> q{};
  for (int i = 0; i < 6; i++) {
    std::uniform_real_distribution<double> d(-kLimitDeg[i] * kDeg, kLimitDeg[i] * kDeg);
    q[i] = d(rng);
  }
  return q;
}

inline std::array<double, 6> deg(std::array<double, 6> qd) {
  for (auto &x : qd) x *= kDeg;
  return qd;
}

inline pa10_fk fkOf(const pa10_kin_params &kp, const std::array<double, 6> &q) {
  pa10_fk fk;
  if (pa10_fk_compute(&kp, q.data(), &fk) != KIN_OK) std::abort();
  return fk;
}

}  // namespace modicas_test
