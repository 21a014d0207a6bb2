/*
 * vf_law.h - the admittance law of the guidance virtual fixtures and its
 * error compensation (thesis 5.3, 5.6, 5.7, 5.10):
 *
 *   (5.6)  x = c_U (P_U + c_V P_V) gamma              anisotropic admittance
 *   (5.7)  c_U, c_V as 6x6 diagonal matrices C_U, C_V (per Cartesian component)
 *   (5.18) the same with the boundary-conditioned coefficients (vf_bound.h)
 *   (5.19) D_e = (1 - k_d) P_U gamma + k_d |gamma| e_V   manual compensation:
 *   (5.20) x = c_U (P_Ue + c_V P_Ve) gamma_e             the fixture is redefined
 *   (5.21) gamma_e = P_U gamma if e_V . gamma < 0        along D_e; forces that
 *                    gamma     otherwise                 would increase the error
 *                                                        are filtered out
 *   (5.22) x = c_U (P_U + c_V P_V) gamma + k_V e_V       autonomous compensation
 *   5.10   manual above an error threshold, autonomous only below it.
 *
 * Units. The thesis's c in [0, 1] is dimensionless and gamma is a wrench, so
 * (5.6) as printed maps N to m/s with an implicit gain. Here the gain is
 * explicit: x = K C_U (...) gamma with K = diag(k_f I, k_t I), k_f
 * [m/(N s)], k_t [rad/(N m s)] (gvf_params). D is block diagonal (5.2), so
 * every operator here works on the linear block (forces, m/s) and the
 * angular block (torques, rad/s) separately: one "block" = 3 components.
 *
 * Departure (per-block compensation): (5.19) writes D_e as one 6-vector,
 * which adds N to N m and m to rad. We apply (5.19)-(5.21) to each block
 * with its own wrench part (force for position, torque for orientation) and
 * a reference length (angle) that makes k_d |gamma| e_V / ref a wrench:
 * ref = 1 m (1 rad) is the thesis's formula numerically. This is also what
 * the thesis's experiments show (5.9.2, 5.10: "translational and rotational
 * movements are not directly coupled"; manual compensation corrects the
 * orientation only when the hand applies torques).
 *
 * Pure functions: no globals, no heap, no I/O. Aliasing not allowed unless
 * stated.
 */
#ifndef MODICAS_VF_LAW_H
#define MODICAS_VF_LAW_H

#include "vf/vf_space.h"
#include "vf/vf_spec.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Which compensation acts in a block this cycle (telemetry, 5.10). */
typedef enum {
    VF_ACTIVE_NONE = 0,
    VF_ACTIVE_MANUAL = 1,       /* (5.19)-(5.21) */
    VF_ACTIVE_AUTONOMOUS = 2    /* (5.22) */
} vf_active;

/* One block of (5.6)/(5.7)/(5.18): x = gain * C_U (P_U g + C_V P_V g), with
 * C_U = diag(c_u), C_V = diag(c_v) in base coordinates. */
void vf_admit_block(const vf_basis *U, const double c_u[3], const double c_v[3], double gain,
                    const kin_vec3 *g, kin_vec3 *x);

/* The 6-D form of (5.6)/(5.7): x = K C_U (P_U + C_V P_V) gamma,
 * K = diag(k_f, k_f, k_f, k_t, k_t, k_t). */
void vf_admittance(const vf_space *s, const double c_u[6], const double c_v[6], double k_f,
                   double k_t, const kin_vec6 *gamma, kin_vec6 *x);

/* (5.21): the forces that point against the error are cut to their
 * preferred part. */
void vf_manual_filter(const vf_basis *U, const kin_vec3 *e_v, const kin_vec3 *g, kin_vec3 *g_e);

/* (5.19): D_e = (1 - k_d) P_U g + k_d |g| e_V / ref (one block). */
void vf_manual_direction(const vf_basis *U, const kin_vec3 *e_v, const kin_vec3 *g, double k_d,
                         double ref, kin_vec3 *d_e);

/* (5.20) with (5.21), one block: the fixture redefined along D_e,
 * x = gain C_U (P_Ue + C_V P_Ve) g_e; D_e = 0 gives P_Ue = 0. */
void vf_manual_block(const vf_basis *U, const kin_vec3 *e_v, double k_d, double ref,
                     const double c_u[3], const double c_v[3], double gain, const kin_vec3 *g,
                     kin_vec3 *x);

/* The added term of (5.22): x = k_v e_V. */
void vf_autonomous_term(const kin_vec3 *e_v, double k_v, kin_vec3 *x);

/*
 * 5.10: which compensation a block uses this cycle.
 *   VF_COMP_NONE   -> NONE
 *   VF_COMP_MANUAL -> MANUAL
 *   VF_COMP_AUTO   -> AUTONOMOUS if |e_V| <= e_thr and auto_allowed, else MANUAL:
 *                     the robot only keeps the TCP in the fixture, it never
 *                     brings it there on its own (a fixture defined far away
 *                     by mistake does not make the arm move by itself).
 * auto_allowed = 0 for the reference target (5.8.1: autonomous compensation
 * "cannot be applied to this purpose due to safety reasons").
 */
vf_active vf_select_comp(vf_comp requested, double e_norm, double e_thr, int auto_allowed);

/* Dead band: g (1 - db / |g|) for |g| > db, else 0 (continuous). db >= 0.
 * Aliasing allowed. */
void vf_deadband(const kin_vec3 *g, double db, kin_vec3 *out);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_VF_LAW_H */
