/*
 * kin_quat.h - unit quaternions, roll-pitch-yaw, poses and the orientation
 * error of the thesis (appendix A; (5.8)-(5.13)).
 *
 * Conventions:
 *   - kin_quat is {w, x, y, z} = {eta, epsilon} of (A.1); unit norm.
 *   - Rotation matrices are row-major, R maps frame coordinates to base
 *     coordinates (base_R_frame).
 *   - Roll-pitch-yaw as in the PA10 data sheet: R = Rz(yaw) Ry(pitch) Rx(roll),
 *     angles in radians.
 *   - A pose (5.8) is {R, p}; base_T_a composed with a_T_b gives base_T_b.
 *
 * Rotation matrix to quaternion: (A.8) divides by 4*eta and leaves the sign of
 * eta open; here Shepperd's method picks the largest of the four diagonal
 * combinations as the pivot (never a division by a small number) and the sign
 * is fixed deterministically: w > 0, or if w == 0 the first non-zero of
 * x, y, z is positive. So the same matrix always gives the same quaternion.
 */
#ifndef MODICAS_KIN_QUAT_H
#define MODICAS_KIN_QUAT_H

#include "kin_math.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct { double w, x, y, z; } kin_quat;
typedef struct { kin_mat3 R; kin_vec3 p; } kin_pose;

/* Product a*b as in (A.5); R(a*b) = R(a) R(b) (A.4). Aliasing allowed. */
void kin_quat_mul(const kin_quat *a, const kin_quat *b, kin_quat *out);
/* Conjugate (A.2). Aliasing allowed. */
void kin_quat_conj(const kin_quat *a, kin_quat *out);
/* Normalise; returns KIN_EINVAL for a zero or non-finite quaternion. */
int kin_quat_normalize(const kin_quat *a, kin_quat *out);
/* Unit quaternion to rotation matrix (A.7). */
void kin_quat_to_rot(const kin_quat *q, kin_mat3 *R);
/* Rotation matrix to unit quaternion, Shepperd's method, sign as above. */
void kin_rot_to_quat(const kin_mat3 *R, kin_quat *q);
/* Spherical linear interpolation along the shorter arc, t in [0, 1]. */
void kin_quat_slerp(const kin_quat *a, const kin_quat *b, double t, kin_quat *out);

/* Rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion.
 * Uses atan2 on the vector norm, accurate for tiny and for near-pi angles. */
void kin_quat_to_rotvec(const kin_quat *q, kin_vec3 *rv);
/* Rotation about a unit axis by an angle (Rodrigues). */
void kin_rot_axis_angle(const kin_vec3 *axis, double angle, kin_mat3 *R);

/* R = Rz(yaw) Ry(pitch) Rx(roll) and back. At the gimbal lock
 * (|pitch| = pi/2) roll is set to 0 and yaw carries the whole rotation. */
void kin_rpy_to_rot(double roll, double pitch, double yaw, kin_mat3 *R);
void kin_rot_to_rpy(const kin_mat3 *R, double *roll, double *pitch, double *yaw);

/* Poses */
void kin_pose_identity(kin_pose *T);
/* out = a * b. */
void kin_pose_mul(const kin_pose *a, const kin_pose *b, kin_pose *out);
/* Apply a pose to a point: out = R p + t. */
void kin_pose_apply(const kin_pose *T, const kin_vec3 *p, kin_vec3 *out);
/* Pose from position and roll-pitch-yaw (radians). */
void kin_pose_from_xyz_rpy(double x, double y, double z, double roll,
                           double pitch, double yaw, kin_pose *T);

/*
 * Orientation error, (5.11)-(5.13).
 *
 * kin_orientation_error_thesis: the thesis's quantity. R_ERR = R_TAR^T R_TCP
 * (5.11), phi_ERR = conj(phi_TAR) phi_TCP (5.12), e_r = angle * axis (5.13):
 * the rotation that takes the target to the TCP, expressed in the target
 * frame. Note: (5.13) writes phi = [cos(phi) eps' sin(phi)], i.e. half the
 * rotation angle; here the angle is the full rotation angle, so |e_r| is the
 * angle a person would measure (radians).
 *
 * kin_orientation_error_base: the same error as a correction in the base
 * frame, with the sign of (5.10): the rotation vector that takes the TCP
 * orientation to the target, e_r = rotvec(R_TAR R_TCP^T). It equals
 * -R_TAR * kin_orientation_error_thesis(). This is the form the controllers
 * use, because e_p = p_TAR - p_TCP (5.10) also points from TCP to target.
 */
void kin_orientation_error_thesis(const kin_mat3 *R_tar, const kin_mat3 *R_tcp,
                                  kin_vec3 *e_r);
void kin_orientation_error_base(const kin_mat3 *R_tar, const kin_mat3 *R_tcp,
                                kin_vec3 *e_r);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_KIN_QUAT_H */
