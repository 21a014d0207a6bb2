/*
 * pa10_kin.h - forward kinematics, Jacobians and singularities of the
 * Mitsubishi PA10-6C (thesis chapter 6.1, equations (6.1)-(6.24), (6.33)).
 *
 * Conventions (Featherstone, as in the thesis and the data sheet):
 *   - Lengths l1 (base to shoulder), l2 (upper arm), l3 (forearm to wrist
 *     centre), l6 (wrist centre to flange); l4 = l5 = 0.
 *   - S1 turns about Z0; S2, E1 and W2 about -X of the preceding frame; W1 and
 *     W3 about Z of the preceding frame. All zeros: arm straight up, flange at
 *     (0, 0, l1 + l2 + l3 + l6). At S1 = 0 the arm reaches along +Y.
 *   - Joint angles in radians, lengths in metres.
 *   - Twists and Jacobian rows are ordered [v; w] (linear, then angular), in
 *     the base frame unless a name says otherwise. The thesis's (6.23) prints
 *     the wrist-frame Jacobian with the angular rows first; the determinant
 *     sign given in (6.24), det J = -dh l2 l3 s3 s5, holds for rows [v; w].
 *
 * Usage: pa10_fk() once per cycle, then any of the functions that take the
 * pa10_fk result (they reuse its sines, cosines and frames).
 *
 * All functions are pure: no globals, no allocation, no I/O.
 */
#ifndef MODICAS_PA10_KIN_H
#define MODICAS_PA10_KIN_H

#include "kin_math.h"
#include "kin_quat.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PA10_NJ 6

/* Kinematic parameters; the defaults are the data sheet's (pa10-6c.md). */
typedef struct {
    double l1, l2, l3, l6;   /* [m] */
    kin_pose ee_T_tcp;       /* tool transform, flange to TCP (5.9) */
    /* Thresholds for classifying a pose as singular (see pa10_singularity). */
    double eps_arm;          /* [rad] distance of E1 from 0 or pi */
    double eps_wrist;        /* [rad] distance of W2 from 0 or pi */
    double eps_shoulder;     /* [m]   horizontal distance of the wrist centre from Z1 */
} pa10_kin_params;

/* Fills the data sheet's lengths, an identity tool and thresholds of
 * 1e-6 rad / 1e-6 rad / 1e-6 m (a pose is "singular" only when it is within
 * rounding of the singular set; use the distances for anything softer). */
void pa10_kin_params_default(pa10_kin_params *kp);

/* Sets ee_T_tcp from a position [m] and roll-pitch-yaw [rad]. */
void pa10_kin_set_tcp(pa10_kin_params *kp, double x, double y, double z,
                      double roll, double pitch, double yaw);

/* Result of the forward kinematics, with the intermediate terms the
 * Jacobians reuse. */
typedef struct {
    double q[PA10_NJ];
    double s[PA10_NJ], c[PA10_NJ];   /* sin, cos of each joint */
    double s23, c23;                 /* sin, cos of q2 + q3 */
    double dh, dv;                   /* (6.5) [m] */
    kin_mat3 R3;                     /* base_R_3, the wrist frame (6.3) */
    kin_mat3 R36;                    /* 3_R_6, the wrist rotation (6.1) */
    kin_vec3 p_sh;                   /* shoulder (origin of frames 1, 2) [m] */
    kin_vec3 p_el;                   /* elbow (origin of frame 3's joint) [m] */
    kin_vec3 p_wr;                   /* wrist centre (6.8) [m] */
    kin_pose base_T_ee;              /* flange (6.10) */
    kin_pose base_T_tcp;             /* TCP (5.9) */
} pa10_fk;

/* Forward kinematics (6.1)-(6.10) and (5.9).
 * Returns KIN_OK, or KIN_EINVAL if a joint angle is not finite. */
int pa10_fk_compute(const pa10_kin_params *kp, const double q[PA10_NJ], pa10_fk *out);

typedef enum { PA10_POINT_FLANGE = 0, PA10_POINT_TCP = 1 } pa10_point;

/* Geometric Jacobian (6.19), rows [v; w] in the base frame, for the flange
 * or the TCP: xdot = J qdot with v the velocity of that point. */
void pa10_jacobian(const pa10_fk *fk, pa10_point point, kin_mat6 *J);

/*
 * The wrist-frame Jacobian (6.21)-(6.23): the Jacobian of the wrist centre,
 * expressed in frame 3 (base_R_3), rows [v; w]:
 *
 *        3J = [ A  0 ]     A = J21 of the thesis (arm, joints 1-3, linear)
 *             [ B  C ]     C = J12 of the thesis (wrist, joints 4-6, (6.60))
 *
 * det 3J = det A * det C (6.22); det A = f_arm = dh l2 l3 s3 and
 * det C = f_wrist = -s5, so det J = -dh l2 l3 s3 s5 (6.24). The factors are
 * evaluated in closed form, not from A and C.
 */
typedef struct {
    kin_mat3 A, B, C;
    double f_arm;     /* dh * l2 * l3 * s3   [m^3] */
    double f_wrist;   /* -s5                 [1]   */
    double det;       /* f_arm * f_wrist = det J for any point, rows [v; w] [m^3] */
    kin_vec3 r3;      /* TCP (or flange) minus wrist centre, in frame 3 [m] */
} pa10_wrist_jac;

void pa10_wrist_jacobian(const pa10_kin_params *kp, const pa10_fk *fk,
                         pa10_point point, pa10_wrist_jac *wj);

/* det J (6.24) [m^3]; the same for flange and TCP. */
double pa10_det_jacobian(const pa10_kin_params *kp, const pa10_fk *fk);

/*
 * The exact adjugate of the Jacobian of the given point (base frame, rows
 * [v; w]): J adj(J) = det(J) I. Computed from the block form without any
 * division (adj of a block-triangular matrix, adj of the shift to the point,
 * adj of the rotation), so it is exact at singular poses.
 */
void pa10_adjugate(const pa10_kin_params *kp, const pa10_fk *fk, pa10_point point,
                   kin_mat6 *adjJ);

/* The three singularities of 6.1.3 with a distance measure for each. */
typedef struct {
    double det;             /* (6.24) [m^3] */
    double manipulability;  /* (6.33) w = sqrt(det(J J^T)) = |det J| [m^3] */
    double dist_arm;        /* [rad] angle of E1 from the nearest of 0, pi */
    double dist_wrist;      /* [rad] angle of W2 from the nearest of 0, pi */
    double dist_shoulder;   /* [m] |dh|, wrist centre from the Z1 axis */
    int arm;                /* 1 if dist_arm <= eps_arm (arm extended, s3 = 0) */
    int wrist;              /* 1 if dist_wrist <= eps_wrist (s5 = 0) */
    int shoulder;           /* 1 if dist_shoulder <= eps_shoulder (dh = 0) */
} pa10_singularity;

void pa10_singularities(const pa10_kin_params *kp, const pa10_fk *fk,
                        pa10_singularity *out);

/* Velocity of a point moved along a twist: shift a twist [v; w] given at
 * point a to point b = a + r (base frame): v_b = v_a + w x r. */
void kin_twist_shift(const kin_vec6 *tw_a, const kin_vec3 *r, kin_vec6 *tw_b);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_PA10_KIN_H */
