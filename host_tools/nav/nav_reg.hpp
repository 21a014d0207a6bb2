// nav_reg.hpp - registration for navigation (thesis 2.1.1, 4.5.6, Fig. 4.17):
// the robot to the camera (hand-eye, AX = XB) and the patient to the image
// (paired points). Host code, C++17 with Eigen; docs/navigation.md.
//
// Frames and names. T_a_b is the pose of frame b in frame a: it maps
// coordinates in b to coordinates in a (p_a = R p_b + t). SI units (m, rad).
//   base    the robot's base frame (the kinematics' frame 0)
//   flange  the flange frame (pa10_fk's T06, without the TCP offset)
//   cam     the camera (navigation) frame, in which the tracker reports
//   marker  the robot's rigid body (RB) on the flange
//   pmarker the patient's RB; image: the planning (image) frame
//
// Hand-eye. For each pose i the robot gives A_i = T_base_flange (forward
// kinematics) and the camera B_i = T_cam_marker. The unknowns are
// X = T_flange_marker and Y = T_base_cam, with A_i X = Y B_i for every i.
// The relative motions A_ij = A_i^-1 A_j, B_ij = B_i^-1 B_j satisfy
// A_ij X = X B_ij (the classic AX = XB). hand_eye_park_martin() solves the
// rotation in closed form as Park and Martin (1994) do (least squares on
// the rotations' logarithms: R_X = (M^T M)^-1/2 M^T, M = sum beta alpha^T),
// then t_X by linear least squares over all motions; hand_eye_tsai_lenz()
// is Tsai and Lenz (1989) (modified Rodrigues vectors), the cross-check.
// Y then follows as the mean of A_i X B_i^-1 (rotations: the chordal mean,
// the SVD projection of their sum). Every pair (i, j), i < j, is a motion.
//
// Paired points. Fiducials p_i in the image frame and the same points q_i
// measured in the patient RB's frame: T = T_pmarker_image minimises
// sum |R p_i + t - q_i|^2. paired_point_arun() is Arun, Huang and Blostein
// (1987) with Umeyama's (1991) reflection guard; paired_point_horn() is Horn's
// (1987) unit quaternion method, the cross-check. FRE = RMS of the residuals
// over the fiducials used; TRE of a point not used = |T p - q|.
//
// Contract: every function returns a NavRegStatus; on an error *out is not
// written and `why` (may be null) says what is wrong in a sentence. Inputs
// must be finite. Nothing here allocates in a real-time path (host only).
#pragma once

#include <string>
#include <vector>

// GCC 12 sees false "may be used uninitialized" inside Eigen's dynamic-size
// products (as tests/unit/test_fts_calib.cpp notes): Eigen's, not ours.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop

namespace navreg {

struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Pose() = default;
  Pose(const Eigen::Matrix3d &r, const Eigen::Vector3d &p) : R(r), t(p) {}
  Pose operator*(const Pose &o) const { return Pose(R * o.R, R * o.t + t); }
  Eigen::Vector3d operator*(const Eigen::Vector3d &p) const { return R * p + t; }
  Pose inverse() const { return Pose(R.transpose(), -(R.transpose() * t)); }
};

enum NavRegStatus {
  NAVREG_OK = 0,
  NAVREG_EINVAL = -1,      // a non-finite number, a rotation that is not one, mismatched sizes
  NAVREG_ETOOFEW = -2,     // too few poses / points
  NAVREG_EDEGENERATE = -3  // rotations about one axis only, too small motions, collinear points
};

const char *navreg_strerror(int status);

// Limits of what the solvers accept (defaults; docs/navigation.md).
struct HandEyeLimits {
  int min_poses = 3;                  // at least two independent motions
  double min_motion_rad = 0.0872665;  // 5 deg: smaller relative rotations are ignored
  // The motions' rotation axes must span 3-D: the smallest singular value of
  // the matrix of the (unit) axes over the largest, at least this.
  double min_axis_spread = 0.05;
};

struct HandEyeSolution {
  Pose X;                 // T_flange_marker
  Pose Y;                 // T_base_cam
  int poses = 0;          // poses used
  int motions = 0;        // relative motions used (pairs with a rotation above min_motion_rad)
  double axis_spread = 0; // the motions' axes: smallest / largest singular value
};

// Residuals of A_i X = Y B_i over a set of poses: E_i = (A_i X)^-1 (Y B_i),
// the marker as the robot predicts it against the camera's, in the marker
// frame. Position |t(E_i)|, angle of R(E_i).
struct Residuals {
  int n = 0;
  double rms_pos = 0, max_pos = 0;  // [m]
  double rms_ang = 0, max_ang = 0;  // [rad]
};

enum class HandEyeMethod { ParkMartin, TsaiLenz };

// A: T_base_flange per pose, B: T_cam_marker per pose (same size).
int hand_eye_solve(HandEyeMethod m, const std::vector<Pose> &A, const std::vector<Pose> &B,
                   const HandEyeLimits &lim, HandEyeSolution *out, std::string *why);
inline int hand_eye_park_martin(const std::vector<Pose> &A, const std::vector<Pose> &B,
                                const HandEyeLimits &lim, HandEyeSolution *out, std::string *why) {
  return hand_eye_solve(HandEyeMethod::ParkMartin, A, B, lim, out, why);
}
inline int hand_eye_tsai_lenz(const std::vector<Pose> &A, const std::vector<Pose> &B,
                              const HandEyeLimits &lim, HandEyeSolution *out, std::string *why) {
  return hand_eye_solve(HandEyeMethod::TsaiLenz, A, B, lim, out, why);
}
int hand_eye_residuals(const Pose &X, const Pose &Y, const std::vector<Pose> &A, const std::vector<Pose> &B,
                       Residuals *out, std::string *why);

struct PairedPointLimits {
  int min_points = 3;
  // RMS distance of the points from their best-fit line, at least this [m]
  // (below: collinear, the rotation about the line is undetermined).
  double min_line_rms = 1e-3;
};

struct PairedPointSolution {
  Pose T;          // T_pmarker_image (maps image coordinates into the RB's frame)
  int n = 0;
  double fre = 0;  // RMS residual over the fiducials [m]
  double max_residual = 0;  // [m]
  std::vector<double> residuals;  // per fiducial [m]
};

enum class PairedPointMethod { Arun, Horn };

// p: fiducials in the image frame, q: the same in the patient RB's frame.
int paired_point_solve(PairedPointMethod m, const std::vector<Eigen::Vector3d> &p,
                       const std::vector<Eigen::Vector3d> &q, const PairedPointLimits &lim,
                       PairedPointSolution *out, std::string *why);
// Target registration error of points not used: |T p_i - q_i| each.
int paired_point_tre(const Pose &T, const std::vector<Eigen::Vector3d> &p, const std::vector<Eigen::Vector3d> &q,
                     std::vector<double> *tre, std::string *why);

// ---- helpers --------------------------------------------------------------
// Angle of a rotation matrix [rad], 0..pi.
double rotation_angle(const Eigen::Matrix3d &R);
// The rotation nearest to M (Frobenius), det +1.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d &M);
// Rotation from a unit quaternion (w x y z; normalised here).
Eigen::Matrix3d quat_to_rot(double w, double x, double y, double z);
// Mean of poses: chordal rotation mean, arithmetic translation mean.
Pose pose_mean(const std::vector<Pose> &poses);
// Position and angle difference of two poses: |t_a - t_b|, angle(R_a^T R_b).
void pose_diff(const Pose &a, const Pose &b, double *dpos, double *dang);

}  // namespace navreg
