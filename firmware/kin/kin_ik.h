/*
 * kin_ik.h - singularity-robust inverse differential kinematics of the
 * PA10-6C: damped least squares (thesis 6.3) and the adjoint Jacobian
 * (thesis 6.4).
 *
 * Both map a commanded twist x = [v; w] of a point (flange or TCP, base
 * frame, [m/s; rad/s]) to joint velocities [rad/s]. Neither forms an inverse:
 *   - DLS solves (J J^T + lambda I) y = x by Cholesky and returns J^T y (6.28).
 *   - The adjoint method uses adj(J), computed without dividing by det J, and
 *     chooses the speed b and the sign sigma of (6.40) so that J qdot stays
 *     parallel to x at and near the singularities.
 *
 * State diagram of the adjoint method for one call (no state between calls):
 *
 *   |x| == 0 ------------------------------------------------> ADJ_ZERO
 *   |f_wrist| > eps_wrist (regular pose):
 *        ||adj(J) u|| vmax <= qdmax |det J|  ------------------> ADJ_EXACT
 *        otherwise (restricted, (6.52) second line) -----------> ADJ_RESTRICTED
 *   |f_wrist| <= eps_wrist (at the wrist singularity):
 *        singular component of the wrist's task small ---------> ADJ_TYPE_B
 *              (factorised form (6.55)-(6.58), (6.66): exact motion)
 *        otherwise  -------------------------------------------> ADJ_TYPE_A
 *              (self-motion (6.65), sigma by the rule below)
 *   |f_arm| <= eps_arm_factor: the arm factor cannot be cancelled
 *        (the thesis treats only the wrist, 6.4.2); the call works as at a
 *        regular pose and (6.52) keeps the speed bounded.
 *
 * Sign sigma: sgn(det J) away from the singularity (6.59). At the wrist
 * singularity with type B, sigma = sgn(f_arm): the factor f_wrist has been
 * cancelled and what is left must be divided by f_arm. With type A the rule
 * of 6.4.5: compare the wrist's commanded angular velocity w' with the plane
 * orthogonal to the singular direction d = (-s4, c4, 0) (frame 3): sigma is
 * chosen so that the self-motion turns W1 the short way to where d is
 * orthogonal to w' (the component of w' along d shrinks to zero), and with
 * dt set the step stops there instead of overshooting.
 *
 * With memory (pa10_ik_adjoint_step, a kin_adjoint_state per controller):
 * the same cases, but the decisions that a closed loop cannot take afresh in
 * every cycle are kept from one cycle to the next (6.4.4: "special care must
 * be taken in order to preserve the correct joint velocity direction"):
 *
 *   |f_wrist| > band (eps_wrist; 2 eps_wrist while a decision is held):
 *        as above (6.59), and the memory is cleared.
 *   |f_wrist| <= band: the sign of s5 is not trusted (in a closed loop the
 *        drives' compliance under the hand's push moves W2 by ~2e-3 rad, so
 *        sgn(det J) of (6.59) would flip with every wobble of W2). Held: the
 *        W1 angle q4* where the commanded direction is of type B (the zero of
 *        the singular component that the self-motion turns to; chosen the
 *        short way when the self-motion starts, then followed as the command
 *        changes; given up only if the other zero becomes nearer by more
 *        than 60 deg):
 *        |g| small (entry eps_type_b, exit 4 eps_type_b) ---> ADJ_TYPE_B
 *              (6.58)/(6.66): W2 leaves the singularity on the side that
 *              belongs to q4*, whatever the measured sign of s5
 *        (6.53)/(6.54) with sigma = sgn(det J) turns W1 toward q4*
 *              (the measured s5 lies on that side) -> ADJ_EXACT / ADJ_RESTRICTED
 *              (J qdot parallel to x: the TCP follows the command)
 *        otherwise --------------------------------------------> ADJ_TYPE_A
 *              the self-motion (6.65) toward q4*, braked at qdd_self so
 *              that it lands there (no overshoot, no reversal)
 */
#ifndef MODICAS_KIN_IK_H
#define MODICAS_KIN_IK_H

#include "pa10_kin.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Damped least squares ------------------------------------------------ */

typedef struct {
    double lambda0;   /* damping at the singularity, (6.34) [m^2 mixed units] */
    double w_t;       /* manipulability threshold, (6.34) [m^3] */
} kin_dls_params;

/* Defaults: lambda0 = 1e-3, w_t = 4e-3 m^3 (about 1/10 of the
 * manipulability of the thesis's working pose {0,15,100,0,-25,0}). */
void kin_dls_params_default(kin_dls_params *p);

/* (6.34): lambda0 (1 - w/w_t)^2 for w < w_t, else 0. */
double kin_dls_lambda(const kin_dls_params *p, double w);

/* qdot = J^T (J J^T + lambda I)^-1 x (6.28) by Cholesky.
 * Returns KIN_OK, KIN_EINVAL (non-finite input, lambda < 0),
 * KIN_ENOTPD (J J^T + lambda I not positive definite: lambda = 0 at a
 * singular J). qdot is untouched on error. */
int kin_dls_solve(const kin_mat6 *J, const kin_vec6 *x, double lambda, kin_vec6 *qdot);

/* One DLS step for the PA10: J of the point, lambda from (6.34) with
 * w = |det J|, then kin_dls_solve. lambda_out may be NULL. */
int pa10_ik_dls(const pa10_kin_params *kp, const pa10_fk *fk, pa10_point point,
                const kin_dls_params *dp, const kin_vec6 *x, kin_vec6 *qdot,
                double *lambda_out);

/* ---- Adjoint Jacobian ---------------------------------------------------- */

typedef struct {
    double qdot_max;        /* theta_dot_max of (6.52), bound on ||qdot|| at v = v_max [rad/s] */
    double v_max;           /* v_max of (6.52), the largest commanded ||x|| [m/s, rad/s mixed] */
    double eps_wrist;       /* |s5| at or below which the wrist counts as singular */
    double eps_type_b;      /* relative size of the singular component below
                               which the relation is of type B */
    double dt;              /* the cycle period [s] the result will be applied
                               for; the type-A self-motion is clipped so that
                               it does not overshoot the pose where the relation
                               becomes type B. 0: no clipping. */
    double qdd_self;        /* with memory (pa10_ik_adjoint_step) and dt > 0:
                               the type-A self-motion brakes at this W1
                               deceleration [rad/s^2] to land on q4*; 0: only
                               the one-cycle clip */
} kin_adjoint_params;

/* Defaults: qdot_max = 1.0 rad/s at v_max = 0.25, eps_wrist = 1e-9,
  * eps_type_b = 1e-6, dt = 0 (set dt to the control period), qdd_self = 0. */
void kin_adjoint_params_default(kin_adjoint_params *p);

/* What pa10_ik_adjoint_step keeps between cycles (see the diagram above).
 * Plain data, no allocation; zero (kin_adjoint_state_init) is "nothing held". */
typedef struct {
    int held;            /* 1: q4_target is held (the wrist is in the band) */
    int type_b;          /* the last call in the band was of type B */
    double q4_target;    /* q4* [rad]: W1 angle where the command is of type B */
} kin_adjoint_state;

void kin_adjoint_state_init(kin_adjoint_state *s);

typedef enum {
    ADJ_ZERO = 0,        /* x = 0: qdot = 0 */
    ADJ_EXACT,           /* qdot = J^-1 x (6.53) */
    ADJ_RESTRICTED,      /* (6.54): direction exact, speed restricted */
    ADJ_TYPE_A,          /* at the wrist singularity, self-motion (6.65) */
    ADJ_TYPE_B           /* at the wrist singularity, factorised (6.58)/(6.66) */
} kin_adjoint_case;

typedef struct {
    kin_adjoint_case kind;
    double det;          /* det J [m^3] */
    double b;            /* the speed variable of (6.40) */
    int sigma;           /* the sign variable, +1 or -1 */
    double n_norm;       /* ||adj(J) u|| (or of the factorised vector for type B) */
} kin_adjoint_info;

/*
 * qdot = sigma b adj(J) u (6.40) with x = v u, v = ||x||, b from (6.52), or
 * the factorised forms at the wrist singularity. ||qdot|| <= qdot_max v / v_max
 * whenever the restriction applies. info may be NULL.
 * Returns KIN_OK or KIN_EINVAL (non-finite input, bad parameters).
 */
int pa10_ik_adjoint(const pa10_kin_params *kp, const pa10_fk *fk, pa10_point point,
                    const kin_adjoint_params *ap, const kin_vec6 *x, kin_vec6 *qdot,
                    kin_adjoint_info *info);

/*
 * The same for a controller that calls it every cycle, with the memory st
 * (NULL: exactly pa10_ik_adjoint). Deterministic: the result depends on the
 * arguments and *st only. st is updated only on KIN_OK.
 */
int pa10_ik_adjoint_step(const pa10_kin_params *kp, const pa10_fk *fk, pa10_point point,
                         const kin_adjoint_params *ap, const kin_vec6 *x, kin_vec6 *qdot,
                         kin_adjoint_info *info, kin_adjoint_state *st);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_KIN_IK_H */
