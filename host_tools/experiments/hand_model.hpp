// hand_model.hpp - the simulated surgeon's hand of `make experiments`
// (issue 6 section 3, docs/experiments.md "The hand").
//
// A person pushes the handle back and forth along the fixture. The model is
// fixed and deterministic (the only random part is the FT sensor's noise,
// seeded): every control cycle it computes one wrench at the TCP in the base
// frame and hands it to the plant as HAL_HAND_WRENCH.
//
//   drive        along the fixture's free direction d (a line's l, the
//                spline's tangent at the TCP; for a rotation fixture a torque
//                about its axis). Magnitude from the wanted hand speed
//                v(t) = 35 + 15 sin(2 pi t / 4.1 s) mm/s (20..50 mm/s) through
//                the admittance gain: F = v / k_force (4..10 N); rotation:
//                omega = v / lever, tau = omega / k_torque.
//   off-fixture  30 % of the drive's magnitude, perpendicular to d, turning
//                in the plane normal to d with a period of 2.3 s (every
//                off-fixture direction is pushed). Rotation fixture: a force
//                of 0.3 * tau / lever turning in 3D (all forces are off the
//                fixture there).
//   torque       0.2 N m, its direction turning with a period of 5.3 s
//   disturbance  (rotation fixture: in the plane normal to the axis).
//   tremor       0.5 N sin(2 pi 10 Hz t) along (1, 1, 1)/sqrt(3).
//   sensor noise 0.05 N (1 sigma) white noise on each force channel of the
//                simulated FT sensor ([sim] fts_noise_n; torques 0.005 N m),
//                not part of this file: set in the configuration.
//   back/forth   the drive's sign follows a leg state: when the progress
//                along the fixture (metres along the line / the curve's arc
//                length, radians about the axis) passes the leg's end, the
//                sign reverses, slewing over 2 x 0.3 s like a hand that slows
//                down and pushes back. A leg that makes less than 1 mm
//                (1 mrad) progress in stuck_time (4 s; 6.5.2: 20 s, the adjoint's
//                null-space motion makes no Cartesian progress) also reverses (stuck at a
//                singularity). After the last leg the force ramps out over
//                0.3 s and the enabling switch is released.
//   start        switch pressed at t_on, force ramped in over 0.5 s.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace modicas_exp {

enum class Drive { Line, Rot, Path };

struct HandSetup {
  Drive drive = Drive::Line;
  Eigen::Vector3d dir{0, 1, 0};        // line direction / rotation axis (base)
  std::vector<Eigen::Vector3d> path;   // Path: dense polyline of the reference curve
  double lo = -0.1, hi = 0.1;          // leg ends of the progress [m or rad]
  int first_dir = +1;
  int legs = 4;                        // number of legs (2 back-and-forth strokes)
  double lever = 0.25;                 // Rot: the hand's lever arm [m]
  double k_force = 0.005;              // gvf_params defaults [m/(N s)]
  double k_torque = 0.1;               // [rad/(N m s)]
  double stuck_time = 4.0;             // a leg without progress for this long reverses [s]
};

struct HandConst {
  static constexpr double v_mean = 0.035, v_amp = 0.015, v_period = 4.1;  // [m/s], [s]
  static constexpr double off_frac = 0.30, off_period = 2.3;
  static constexpr double torque_dist = 0.2, torque_period = 5.3;        // [N m], [s]
  static constexpr double tremor_amp = 0.5, tremor_hz = 10.0;            // [N], [Hz]
  static constexpr double sensor_noise = 0.05;                           // [N] 1 sigma
  static constexpr double ramp_in = 0.5, reverse_slew = 0.3, ramp_out = 0.3;  // [s]
  static constexpr double stuck_progress = 1e-3;
};

class Hand {
 public:
  explicit Hand(const HandSetup &s) : s_(s) {
    if (s_.drive == Drive::Path) {
      arc_.assign(s_.path.size(), 0.0);
      for (size_t i = 1; i < s_.path.size(); i++)
        arc_[i] = arc_[i - 1] + (s_.path[i] - s_.path[i - 1]).norm();
    }
    sign_ = sigma_ = s_.first_dir;
  }

  // One cycle. t [s], TCP pose (base). Returns false once the hand is done
  // (switch released). w: wrench at the TCP, base frame.
  bool step(double t, double dt, const Eigen::Vector3d &p, const Eigen::Matrix3d &R,
            double w[6], bool *pressed) {
    using C = HandConst;
    if (!started_) {
      started_ = true;
      t0_ = t;
      p_prev_ = p;
      R_prev_ = R;
      leg_t_ = t;
      leg_p0_ = 0;
    }
    // progress along the fixture
    Eigen::Vector3d d = s_.dir;
    if (s_.drive == Drive::Line) {
      prog_ += (p - p_prev_).dot(s_.dir);
    } else if (s_.drive == Drive::Rot) {
      Eigen::AngleAxisd aa(R * R_prev_.transpose());
      prog_ += aa.angle() * aa.axis().dot(s_.dir);
    } else {
      prog_ = closest(p, &d);
    }
    p_prev_ = p;
    R_prev_ = R;

    // legs
    if (!ending_) {
      bool reached = sign_ > 0 ? prog_ >= s_.hi : prog_ <= s_.lo;
      bool stuck = t - leg_t_ > s_.stuck_time && std::fabs(prog_ - leg_p0_) < C::stuck_progress;
      if (std::fabs(prog_ - leg_p0_) >= C::stuck_progress) {
        leg_p0_ = prog_;
        leg_t_ = t;
      }
      if (reached || stuck) {
        legs_done_++;
        if (stuck) stuck_count_++;
        leg_t_ = t;
        leg_p0_ = prog_;
        if (legs_done_ >= s_.legs) {
          ending_ = true;
          t_end_ = t;
        } else {
          sign_ = -sign_;
        }
      }
    }
    double slew = dt / C::reverse_slew;
    sigma_ += std::clamp(sign_ - sigma_, -slew, slew);

    double te = t - t0_;
    double gain = std::min(1.0, te / C::ramp_in);
    if (ending_) gain *= std::max(0.0, 1.0 - (t - t_end_) / C::ramp_out);
    double v = C::v_mean + C::v_amp * std::sin(2 * M_PI * te / C::v_period);
    Eigen::Vector3d F = Eigen::Vector3d::Zero(), T = Eigen::Vector3d::Zero();
    double a_off = 2 * M_PI * te / C::off_period, a_tq = 2 * M_PI * te / C::torque_period;
    if (s_.drive == Drive::Rot) {
      double tau = v / s_.lever / s_.k_torque;
      T = gain * sigma_ * tau * d;
      double f_off = C::off_frac * tau / s_.lever;
      Eigen::Vector3d u(std::cos(a_off) * std::cos(0.5 * a_off), std::sin(a_off) * std::cos(0.5 * a_off),
                        std::sin(0.5 * a_off));
      F = gain * f_off * u;
      Eigen::Vector3d e1, e2;
      basis(d, &e1, &e2);
      T += gain * C::torque_dist * (std::cos(a_tq) * e1 + std::sin(a_tq) * e2);
    } else {
      double f = v / s_.k_force;
      Eigen::Vector3d e1, e2;
      basis(d, &e1, &e2);
      F = gain * (sigma_ * f * d + C::off_frac * f * (std::cos(a_off) * e1 + std::sin(a_off) * e2));
      Eigen::Vector3d u(std::cos(a_tq) * std::cos(0.5 * a_tq), std::sin(a_tq) * std::cos(0.5 * a_tq),
                        std::sin(0.5 * a_tq));
      T = gain * C::torque_dist * u;
    }
    F += gain * C::tremor_amp * std::sin(2 * M_PI * C::tremor_hz * te) *
         Eigen::Vector3d(1, 1, 1).normalized();
    for (int i = 0; i < 3; i++) {
      w[i] = F[i];
      w[3 + i] = T[i];
    }
    bool done = ending_ && t - t_end_ > C::ramp_out;
    *pressed = !done;
    return !done;
  }

  double progress() const { return prog_; }
  double drive_sign() const { return sigma_; }
  int legs_done() const { return legs_done_; }
  int stuck_count() const { return stuck_count_; }

 private:
  static void basis(const Eigen::Vector3d &d, Eigen::Vector3d *e1, Eigen::Vector3d *e2) {
    Eigen::Vector3d ref = std::fabs(d.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    *e1 = d.cross(ref).normalized();
    *e2 = d.cross(*e1).normalized();
  }
  // arc length of the closest point of the polyline, and the tangent there
  double closest(const Eigen::Vector3d &p, Eigen::Vector3d *tan) const {
    double best = 1e300, s = 0;
    for (size_t i = 0; i + 1 < s_.path.size(); i++) {
      Eigen::Vector3d a = s_.path[i], b = s_.path[i + 1], ab = b - a;
      double L2 = ab.squaredNorm();
      double u = L2 > 0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
      double dd = (a + u * ab - p).squaredNorm();
      if (dd < best) {
        best = dd;
        s = arc_[i] + u * std::sqrt(L2);
        *tan = ab.normalized();
      }
    }
    return s;
  }

  HandSetup s_;
  std::vector<double> arc_;
  bool started_ = false, ending_ = false;
  double t0_ = 0, t_end_ = 0, prog_ = 0, leg_t_ = 0, leg_p0_ = 0;
  double sign_ = 1, sigma_ = 1;
  int legs_done_ = 0, stuck_count_ = 0;
  Eigen::Vector3d p_prev_;
  Eigen::Matrix3d R_prev_;
};

}  // namespace modicas_exp
