/*
 * vf_fixture.h - the fixture classes of thesis 5.8, evaluated at the TCP
 * pose each cycle: preferred directions, deviation error, distance inside U
 * and the boundary constraints of each block (position, orientation).
 *
 * Per translational class (position block; e_p = p_TAR - p_TCP (5.10)):
 *   FIXED   U = {}:          e_V = e_p, delta_U = 0 (5.8.1, 5.8.3, 5.8.5)
 *   FREE    U = R^3:         e_V = 0
 *   LINE    U = {l1}:        (5.14)/(5.15); VF_F_BOUND_U: the planes
 *                            delta_U . l1 = +-r_U (5.16) (5.8.2)
 *   PLANE   U = {l1, l2}:    VF_F_BOUND_U: circle |delta_U| <= r_U (a
 *                            cylinder about the plane's normal), or with
 *                            VF_F_SQUARE the parallelogram |a_i| <= r_U,i in
 *                            the oblique coordinates delta_U = a_1 l1 + a_2 l2
 *                            (the dual basis gives the edge normals) (5.8.4)
 *   TUBE    LINE + a wall at radius r_V (5.17), (5.8.6.1)
 *   CONE    apex p_TAR, l1 points toward the apex: inside iff
 *           |e_Vp| <= |delta_Up| tan(phi) and delta_Up . l1 >= 0 (5.24);
 *           constraints: the apex as a point (VF_G_APEX: within mu_E of
 *           it, every velocity but the way out inside the cone, the apex's
 *           tangent cone K, fades as (5.23); the role of (5.25)'s
 *           S^l = {e_p} with (5.23)), the cone surface (true distance) and
 *           the plane through the apex normal to l1 (braking only: the hard
 *           stop at the apex) (5.8.6.2)
 *   SPLINE  p_TAR = P(s^) (5.27), U = {l_tan} (5.29), e_p (5.30); the ends
 *           s = 0 and s = L are U boundaries measured along the curve
 *           (sigma = s^ + l_tan . (p_TCP - P(s^)), so beyond an end the
 *           distance keeps growing); VF_F_BOUND_V: a tube around the curve.
 * Volumes (TUBE, CONE, SPLINE with VF_F_BOUND_V): inside the wall the
 * admittance is free (c~_V = 1, (5.17)), so the block's admittance basis is
 * R^3, and the error to compensate is only the penetration beyond the wall
 * (zero inside): compensation never pulls the tool toward the axis of a
 * volume in which it may move freely. (The thesis does not say what e_V of
 * a volume is; its (5.14) would keep pulling to the axis.)
 *
 * Per rotational class (orientation block; vf_error.h's split):
 *   FIXED {}, FREE R^3, AXIS {alpha1} (VF_F_BOUND_UR: |twist| <= r_ur),
 *   TWO_AXES {alpha1, alpha2} (VF_F_BOUND_UR: swing angle <= r_ur).
 *
 * Frames (5.9.2.2): units given in BASE, TARGET (R_TAR u) or TCP
 * (R_TCP u, every cycle). The target is resolved once by vf_fixture_init
 * (VF_F_TARGET_AT_TCP: the TCP pose then).
 *
 * State: only the spline's tracked s^ (the hint of the next search).
 *
 *   vf_fixture_init() --> READY --vf_fixture_eval()--> READY (s^ updated)
 *
 * Costs: a cycle's evaluation is O(1) except the spline search (a few us).
 * vf_fixture_init builds a spline's arc-length table (about 130 us for 32
 * points).
 */
#ifndef MODICAS_VF_FIXTURE_H
#define MODICAS_VF_FIXTURE_H

#include "vf/vf_bound.h"
#include "vf/vf_error.h"
#include "vf/vf_space.h"
#include "vf/vf_spec.h"
#include "vf/vf_spline.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    vf_basis U;           /* preferred directions, base frame (5.1) */
    vf_basis U_admit;     /* the admittance's basis: U, or R^3 for a volume */
    kin_vec3 delta_u;     /* (5.15) */
    kin_vec3 e_v;         /* (5.14): the error to compensate (volume: penetration) */
    int volume;
    int n_con;
    vf_constraint con[VF_MAX_CON];
    double bound_dist;    /* smallest d of the block's boundaries; INFINITY if none */
} vf_block;

typedef struct {
    vf_block pos, ori;
    kin_pose target;      /* the current T_TAR (spline: P(s^) with R_TAR) */
    kin_vec3 e_p, e_r;    /* the whole errors (5.10), (5.13) */
    double s_hat;         /* spline: arc length of the target [m]; else 0 */
    double sigma;         /* spline: along-curve coordinate of the TCP [m] */
    kin_vec3 tangent;     /* spline: (5.29) */
} vf_eval;

typedef struct {
    vf_spec spec;
    kin_pose target;      /* resolved T_TAR */
    vf_spline spline;     /* trans == SPLINE only */
    double s_hat;         /* last closest point, -1: none yet */
    double hyst;          /* spline search hysteresis [m] */
} vf_fixture;

/* Resolves the target (tcp: the measured TCP pose, used with
 * VF_F_TARGET_AT_TCP) and builds a spline. hyst: vf_spline_closest's
 * hysteresis [m]. KIN_OK, or KIN_EINVAL (unknown class, bad units or
 * spline: a spec that vf_spec_check would refuse). */
int vf_fixture_init(vf_fixture *f, const vf_spec *spec, const kin_pose *tcp, double hyst);

/* One cycle's geometry at the TCP pose. KIN_OK or KIN_EINVAL (units that
 * do not form a basis, which a checked spec cannot produce). */
int vf_fixture_eval(vf_fixture *f, const kin_pose *tcp, vf_eval *ev);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_VF_FIXTURE_H */
