/*
 * ptp.h - joint position controller, PTP (thesis 4.5.3, Fig. 4.14).
 *
 * A synchronous minimal-time point-to-point trajectory in joint space with
 * trapezoidal velocity profiles [65], followed by a P position loop with
 * velocity feed-forward.
 *
 * Profile (rest to rest). Joint i has distance D_i, limits vmax_i, amax_i.
 * Its own minimal time is
 *     T_i = |D_i| / vmax_i + vmax_i / amax_i     if |D_i| >= vmax_i^2 / amax_i
 *     T_i = 2 sqrt(|D_i| / amax_i)               otherwise (triangle).
 * The slowest joint governs: T = max_i T_i. Synchronisation: every joint
 * keeps its own amax_i and gets the cruise speed with which its trapezoid
 * lasts exactly T: |D| = v (T - v / a), the smaller root
 *     v_i = 2 |D_i| / (T + sqrt(T^2 - 4 |D_i| / amax_i))    (<= vmax_i as T >= T_i),
 * accelerating for v_i / amax_i. So all joints start together, use at most
 * their vmax/amax, and arrive together at T. (The alternative, one common
 * normalised profile s(t) for all joints, gives a straight line in joint
 * space but is slower than max_i T_i when one joint is velocity- and another
 * acceleration-bound.)
 *
 * Start and re-plan with a moving arm. A plan has two phases:
 *   phase 1: from the start velocity v0, each joint brakes to rest at its
 *            amax (T1_i = |v0_i| / a_i); phase 1 ends at T1 = max_i T1_i;
 *   phase 2: the synchronous rest-to-rest profile above, from where phase 1
 *            stopped, to the target.
 * ptp_start() starts from the measured q at rest (phase 1 empty): the
 * state manager enters PTP through INIT/HOLD, where the commanded velocity
 * is zero, so a measured velocity at that moment is a disturbance (the sag
 * after a brake release, noise) for the P loop to correct, not a motion to
 * continue; seeding the plan with it would let the disturbed joints'
 * reference move before the others' and break the synchronous start.
 * (Entering PTP straight from a moving mode therefore makes the command
 * step toward the new reference; the safety layer's acceleration limit
 * turns that into a ramp.) ptp_set() (a new target while PTP runs) starts
 * from the current REFERENCE position and velocity, so the reference stays
 * continuous and its acceleration never exceeds amax: no velocity jump.
 * Phase 1 of a re-plan uses the limits of the profile being left: that
 * profile was planned to stop within its own segment at those limits, so
 * the stop cannot carry a joint beyond the old target (inside the joint
 * limits). The known cost: a new target in the same direction still stops
 * the arm first; a time-optimal profile from a non-zero velocity
 * (Reflexxes/Ruckig style) would not, at much more code.
 *
 * Control law: qd_cmd = qd_ff + kp_ptp (q_ref(tau) - q), tau = t - t_plan,
 * with the feed-forward taken as the secant over the coming cycle,
 * qd_ff = (q_ref(tau + dt) - q_ref(tau)) / dt: the drive holds the command
 * for one period, so this is the velocity that lands exactly on the
 * reference at the next cycle (the tangent qd_ref(tau) would lag by up to
 * amax dt^2 / 2 per cycle in the acceleration phases). The secant is never
 * above vmax, and consecutive secants differ by at most amax dt.
 *
 * Limits. ptp(q) uses the limits in force (the last ptp(q, vmax, amax), or
 * p->ptp_vmax/ptp_amax after ptp_init). ptp(q, vmax, amax) takes per-joint
 * arrays [rad/s], [rad/s^2]; the check rejects any above the hard limits
 * (qd_max, qdd_max) rather than clipping, so the host learns what happened.
 *
 * State diagram:
 *
 *   ptp_init() --> IDLE --ptp_start()--> MOVING --(tau >= T1+T2 and every
 *                                          ^   |   |q - q_target| < ptp_tol)--> DONE
 *                                          |   +--ptp_set()--+                   |
 *                                          +----------------------ptp_set()------+
 *   MOVING: follows the reference; done = 0.
 *   DONE:   holds the target with the P loop; done = 1 (TSK-DONE) on every
 *           step while the condition holds.
 *
 * Cost: planning O(6) with one sqrt per joint (inside the cycle); a step is
 * two reference evaluations, O(6).
 */
#ifndef MODICAS_PTP_H
#define MODICAS_PTP_H

#include <stddef.h>

#include "control/ctl_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* An accepted PTP command (filled by ptp_check). */
typedef struct {
    double q[CTL_NJ];       /* target [rad] */
    double vmax[CTL_NJ];    /* [rad/s], used if has_limits */
    double amax[CTL_NJ];    /* [rad/s^2], used if has_limits */
    int has_limits;         /* 0: ptp(q), keep the limits in force */
} ptp_cmd;

typedef struct {
    double vmax[CTL_NJ], amax[CTL_NJ];   /* limits in force [rad/s], [rad/s^2] */
    double q_target[CTL_NJ];             /* [rad] */
    /* phase 1: brake from the start velocity */
    double q0[CTL_NJ], v0[CTL_NJ];       /* start [rad], [rad/s] */
    double a1[CTL_NJ];                   /* deceleration magnitude [rad/s^2] */
    double T1;                           /* [s] */
    /* phase 2: synchronous rest-to-rest trapezoid */
    double q1[CTL_NJ];                   /* start of phase 2 [rad] */
    double d2[CTL_NJ];                   /* signed distance [rad] */
    double vc[CTL_NJ];                   /* cruise speed magnitude [rad/s] */
    double a2[CTL_NJ];                   /* acceleration magnitude [rad/s^2] */
    double T2;                           /* [s] */
    double t_plan;                       /* controller time where the plan starts [s] */
    int active;                          /* a plan exists (MOVING or DONE) */
    int done;                            /* last step reported done */
} ptp_state;

/* Target finite and within [q_min + q_margin, q_max - q_margin]; vmax and
 * amax either both NULL (ptp(q)) or both given, finite, > 0 and <= qd_max /
 * qdd_max. On CTL_OK fills cmd. CTL_E_INVAL, CTL_E_NOT_FINITE,
 * CTL_E_JOINT_LIMIT, CTL_E_VEL_LIMIT, CTL_E_ACC_LIMIT (+ why). */
int ptp_check(const ctl_params *p, const double q[CTL_NJ], const double vmax[CTL_NJ],
              const double amax[CTL_NJ], ptp_cmd *cmd, char *why, size_t why_len);

/* IDLE, limits = p->ptp_vmax / ptp_amax. */
void ptp_init(ptp_state *s, const ctl_params *p);

/* Enter PTP at controller time 0: plan from the measured q, at rest
 * (js->qd is not used, see above). */
void ptp_start(ptp_state *s, const ctl_params *p, const ctl_joint_state *js,
               const ptp_cmd *cmd);

/* New target at controller time t: plan from the reference at t (from the
 * measured state if IDLE). */
void ptp_set(ptp_state *s, const ctl_params *p, const ctl_joint_state *js,
             const ptp_cmd *cmd, double t);

/* One cycle. CTL_OK, or CTL_E_NOT_FINITE (measured state; qd_cmd = 0).
 * IDLE: qd_cmd = 0, done = 0. */
int ptp_step(ptp_state *s, const ctl_params *p, const ctl_joint_state *js, double t,
             double qd_cmd[CTL_NJ], int *done);

/* The reference at plan time tau = t - t_plan [s] (for tests, telemetry). */
void ptp_reference(const ptp_state *s, double tau, double q_ref[CTL_NJ],
                   double qd_ref[CTL_NJ]);

/* Planned duration T1 + T2 [s] of the current plan. */
double ptp_duration(const ptp_state *s);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_PTP_H */
