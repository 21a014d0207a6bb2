/*
 * vf_error.h - the deviation error of the TCP from the reference target,
 * split into the error along the non-preferred directions and the distance
 * along the preferred ones (thesis 5.4, 5.5: (5.8)-(5.15)).
 *
 *   (5.10) e_p = p_TAR - p_TCP
 *   (5.11)-(5.13) e_r: the rotation from the TCP's orientation to the
 *          target's, as a rotation vector (axis * angle) from quaternions
 *          (kin_quat.h; base frame, the sign of (5.10), the full angle)
 *   (5.14) e_V     = P_V [e_p; e_r]    error, to be compensated
 *   (5.15) delta_U = P_U [e_p; e_r]    distance inside U, for the boundaries
 *
 * Position: exactly (5.14)/(5.15) with the block's basis.
 *
 * Orientation, departure: projecting the rotation vector (5.14) is only
 * right for small rotations. A fixture "rotate around alpha" is used for
 * large rotations (5.9.2.2 turns the tool 360 deg back and forth); there
 * the perpendicular part of rotvec(R_TAR R_TCP^T) shrinks like
 * (theta/2) cot(theta/2) and vanishes at theta = 180 deg, so the error
 * would not be seen and the tool could tilt freely. Here the split uses the
 * swing-twist decomposition of the correction quaternion
 * q_c = q_TAR conj(q_TCP) (rotation TCP -> target, base frame):
 *   k = 0  e_V = rotvec(q_c), delta_U = 0            (= (5.14))
 *   k = 3  e_V = 0, delta_U = rotvec(q_c)
 *   k = 1  q_c = q_tw(alpha) q_sw: delta_U = twist angle * alpha,
 *          e_V = rotvec(q_sw), perpendicular to alpha; q_sw is the
 *          correction from R_TCP to the nearest orientation the fixture
 *          allows, Rot(alpha, .) R_TAR (exactly the nearest one).
 *   k = 2  beta = alpha1 x alpha2 (normal of the allowed plane of axes),
 *          q_c = q_sw q_tw(beta): e_V = twist angle * beta (along V),
 *          delta_U = rotvec(q_sw), in the plane of alpha1, alpha2.
 * For small errors both agree with (5.14)/(5.15) to first order (the unit
 * tests check it). The twist angle is in [-pi, pi]; a 180 deg swing (twist
 * undefined) gives twist 0, deterministically.
 *
 * Pure; inputs first, outputs last; no aliasing.
 */
#ifndef MODICAS_VF_ERROR_H
#define MODICAS_VF_ERROR_H

#include "kin/kin_quat.h"
#include "vf/vf_space.h"

#ifdef __cplusplus
extern "C" {
#endif

/* (5.10): e_p = p_tar - p_tcp. */
void vf_error_position(const kin_vec3 *p_tar, const kin_vec3 *p_tcp, kin_vec3 *e_p);

/* (5.14), (5.15) for one block: delta_u = P_U e, e_v = P_V e. */
void vf_error_split(const vf_basis *U, const kin_vec3 *e, kin_vec3 *delta_u, kin_vec3 *e_v);

/* Orientation error (5.11)-(5.13) and its split, as described above.
 * e_r (may be NULL): the whole error, rotvec(R_tar R_tcp^T). */
void vf_error_orientation(const vf_basis *U, const kin_mat3 *R_tar, const kin_mat3 *R_tcp,
                          kin_vec3 *e_r, kin_vec3 *delta_u, kin_vec3 *e_v);

/* Swing-twist: q = q_tw q_sw (twist_first = 1) or q = q_sw q_tw (0), q_tw
 * a rotation about the unit axis, q_sw about an axis perpendicular to it.
 * Returns the twist angle [rad] in [-pi, pi]. */
double vf_swing_twist(const kin_quat *q, const kin_vec3 *axis, int twist_first, kin_quat *q_tw,
                      kin_quat *q_sw);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_VF_ERROR_H */
