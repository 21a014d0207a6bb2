/*
 * lin.h - Cartesian position controller, LIN (thesis 4.5.4, Fig. 4.15).
 *
 * The TCP moves on a straight line from its current pose to a target pose;
 * the orientation turns about one fixed axis (quaternion slerp [89]); both
 * follow the same minimal-time cubic polynomial [65]
 *     s(t) = 3 u^2 - 2 u^3,  u = t / T,   s' = 6 u (1 - u) / T,  s'' = 6 (1 - 2u) / T^2,
 * so the peak speed is 1.5 L / T (at u = 1/2) and the peak acceleration
 * 6 L / T^2 (at the ends). T is the smallest time with
 *     1.5 L / T <= lin_v_max,  6 L / T^2 <= lin_a_max,
 *     1.5 theta / T <= lin_w_max,  6 theta / T^2 <= lin_alpha_max,
 * L = |p1 - p0| [m], theta the rotation angle [rad] (shorter arc).
 *
 * Reference: p_ref = p0 + s (p1 - p0), R_ref = R(slerp(q0, q1, s)); the
 * reference twist is s' [p1 - p0; theta a] with a the rotation axis in
 * the base frame (slerp turns about a fixed axis).
 *
 * Control law, the quaternion feedback of [40] (Caccavale/Siciliano): the
 * twist command
 *     x = [ v_ff + kp_lin (p_ref - p) ;  w_ff + ko_lin e_o ],
 *     e_o = kin_orientation_error_base(R_ref, R)   (rotation vector from the
 *           measured TCP orientation to the reference, base frame, (5.10)-(5.13)),
 * then joint velocities by the SR inverse p->ik_lin (thesis chapter 6; the
 * adjoint with memory, ctl_ik_step, as in CVEL: cvel.h). As in
 * PTP the feed-forward is the secant over the coming cycle (the drive holds
 * the command for dt): v_ff = (p_ref(t + dt) - p_ref(t)) / dt, w_ff likewise.
 *
 * Time law (issue 13 §2, docs/controllers.md "The time law"): the cubic
 * runs in a virtual plan time that advances by r(s) dt per cycle, r from the
 * check's table (lin_cmd.rate, LIN_KNOTS knots over s); it stands still
 * while the adjoint's self-motion (6.65) turns the wrist (at most
 * LIN_PLAN_VEL qd_max of W1/W3); the command's change per cycle is limited
 * to qdd_max dt; LIN's restriction (6.52) of the adjoint is the larger of
 * k_lim |x| and LIN_PLAN_VEL sqrt(2) min(qd_max W1, W3). With r = 1 (no
 * table, or a line that needs none) the reference is the cubic above bit
 * for bit.
 *
 * The check (outside the cycle) is the expensive part: besides finiteness,
 * an orthonormal rotation (1e-6, det +1) and the workspace (wrist centre
 * within l2 + l3 - ws_margin of the shoulder; TCP z >= ws_floor_z, enough
 * for the whole line because z is linear along it), it plans the table:
 *   1. the path's geometry: the law run once along the line on an ideal
 *      arm with nothing limited records dq/ds per bin of s (4 per knot
 *      interval) and the closest approach to the shoulder and elbow
 *      singularities; a line passing within LIN_SING_SHOULDER /
 *      LIN_SING_ARM of them is refused (CTL_E_UNREACHABLE, "passes the
 *      shoulder singularity"), one whose joint path leaves a joint's range
 *      too (CTL_E_PATH_LIMIT): neither gets better by going slower;
 *   2. the time-optimal path speed within LIN_PLAN_VEL qd_max and
 *      LIN_PLAN_ACC qdd_max (a backward and a forward pass over the bins),
 *      r = min(1, sdot / sdot_nominal), the knots fitted below it;
 *   3. a SIMULATION of the controller with that table on an ideal arm
 *      (q += qd h) from the current measured q, steps of h = min(dt, T / n),
 *      n = lin_check_samples, which rejects
 *   - a joint leaving [q_min + q_margin, q_max - q_margin]  CTL_E_PATH_LIMIT
 *   - a joint speed above qd_max                             CTL_E_VEL_LIMIT
 *   - a joint acceleration above qdd_max                     CTL_E_ACC_LIMIT
 *   - a final pose error above lin_check_tol_pos/_ori         CTL_E_UNREACHABLE
 * naming the joint and the path position s. A speed or acceleration limit
 * or a deviation above LIN_DEV_POS / LIN_DEV_ORI there lowers the knots
 * around it and simulates again (up to LIN_PLAN_ITER times), refusing only
 * at LIN_RATE_MIN. The simulation runs the same law with its own adjoint
 * memory from the reset state, as lin_start leaves it. Cost: two runs
 * along the line, n forward kinematics and inverses each, about 1-3 us
 * each: a few milliseconds (docs/controllers.md, build/bench/lin.json).
 * The check is only valid for the q it was given: the state manager starts
 * LIN through the Init (hold) sub-state, so the arm rests where it was
 * checked. lin_start() plans again from the measured pose at start.
 *
 * State diagram:
 *
 *   lin_init() --> IDLE --lin_start()/lin_set()--> MOVING --(tau >= T and
 *         |p1 - p| < lin_tol_pos and |e_o(R1, R)| < lin_tol_ori)--> DONE
 *                                    ^                               |
 *                                    +--------- lin_set() -----------+
 *   MOVING: follows the reference; DONE: holds the target, done = 1.
 *   lin_set() while moving plans from the MEASURED pose with zero reference
 *   velocity (a Cartesian re-plan from a moving reference would need a
 *   non-rest polynomial); the velocity step this causes is turned into a
 *   ramp by the safety layer's acceleration limit. The host normally waits
 *   for TSK-DONE before the next LIN.
 */
#ifndef MODICAS_LIN_H
#define MODICAS_LIN_H

#include <stddef.h>

#include "control/ctl_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The time law's override table: LIN_KNOTS values of the path rate r(s) at
 * s = k / (LIN_KNOTS - 1), linear in between; the check never lowers a
 * knot below LIN_RATE_MIN (a line that needs less is refused). */
#define LIN_KNOTS 64
#define LIN_RATE_MIN 0.005
/* The fractions of qd_max and qdd_max the plan gives the path's own
 * motion (lin_check's time-optimal rate, "The time law" in
 * docs/controllers.md): the rest is the feedback's, the table's
 * interpolation's and the geometry's sampling (a bin's mean slope is
 * below its peak). The self-motion turns W1 and W3 at LIN_PLAN_VEL qd_max. */
#define LIN_PLAN_VEL 0.8
#define LIN_PLAN_ACC 0.4
/* How often the check may lower the table and simulate again. */
#define LIN_PLAN_ITER 80
/* A refused line whose simulation came this close to the shoulder [m] or
 * elbow [rad] singularity is refused as passing it. */
#define LIN_SING_SHOULDER 0.01
#define LIN_SING_ARM 0.02
/* The largest deviation the path check accepts on the ideal arm: off the
 * line [m] and off the slerp [rad] at the reference's path position. */
#define LIN_DEV_POS 0.3e-3
/* LIN's wrist band of the adjoint with memory [|s5|] (lin.c, ik()). */
#define LIN_WRIST_BAND 1e-3
#define LIN_DEV_ORI (0.15 * 0.017453292519943295)

/* An accepted LIN command (filled by lin_check). */
typedef struct {
    kin_pose target;    /* base_T_tcp at the end [m, rotation matrix] */
    double T;           /* duration planned by the check [s]: the time the
                           reference takes with the rate table below */
    int n_rate;         /* LIN_KNOTS (filled by lin_check) or 0: r = 1 */
    double rate[LIN_KNOTS]; /* the path rate r(s) in [LIN_RATE_MIN, 1] */
} lin_cmd;

typedef struct {
    kin_vec3 p0, p1;    /* start and target position [m] */
    kin_quat q0, q1;    /* start and target orientation, q1 on q0's hemisphere */
    kin_mat3 R1;        /* target rotation */
    kin_vec3 axis;      /* rotation axis in the base frame (unit; 0 if theta = 0) */
    double L;           /* path length [m] */
    double theta;       /* rotation angle [rad], in [0, pi] */
    double T;           /* duration of the nominal cubic [s] */
    double T_plan;      /* duration with the rate table (= T without one) [s] */
    double t_plan;      /* controller time where the plan starts [s] */
    double t_last;      /* controller time of the last lin_step [s] */
    double lag;         /* real minus virtual plan time [s]: sum of (1 - r) dt */
    double r_last;      /* the rate of the last lin_step (0 in a self-motion) */
    double qd_prev[CTL_NJ]; /* the last step's joint velocities [rad/s] */
    int n_rate;         /* as lin_cmd */
    double rate[LIN_KNOTS];
    int active;
    int done;
    kin_adjoint_state adj; /* the adjoint's held type-A/B decision at the wrist
                              singularity (kin_ik.h, ctl_ik_step); reset by
                              lin_init and lin_start, kept across lin_set */
    int adj_kind;          /* kin_adjoint_case of the last step; -1 with DLS */
} lin_state;

/* Target as a pose. CTL_OK (cmd filled) or CTL_E_INVAL, CTL_E_NOT_FINITE,
 * CTL_E_NOT_ROTATION, CTL_E_WORKSPACE, CTL_E_PATH_LIMIT, CTL_E_VEL_LIMIT,
 * CTL_E_ACC_LIMIT, CTL_E_UNREACHABLE (+ why). js: the measured state the
 * line will start from. */
int lin_check(const ctl_params *p, const ctl_joint_state *js, const kin_pose *target,
              lin_cmd *cmd, char *why, size_t why_len);

/* Target as position [m] and roll-pitch-yaw [rad], R = Rz(yaw) Ry(pitch)
 * Rx(roll) (kin_rpy_to_rot); otherwise as lin_check. */
int lin_check_rpy(const ctl_params *p, const ctl_joint_state *js, const double pos[3],
                  double roll, double pitch, double yaw, lin_cmd *cmd, char *why,
                  size_t why_len);

void lin_init(lin_state *s);

/* Enter LIN at controller time 0: plan from the measured pose. */
void lin_start(lin_state *s, const ctl_params *p, const ctl_joint_state *js,
               const lin_cmd *cmd);

/* New target at controller time t: plan from the measured pose. */
void lin_set(lin_state *s, const ctl_params *p, const ctl_joint_state *js,
             const lin_cmd *cmd, double t);

/* One cycle. CTL_OK, CTL_E_NOT_FINITE (measured state), CTL_E_KIN (inverse
 * refused); on error qd_cmd = 0. IDLE: qd_cmd = 0, done = 0. */
int lin_step(lin_state *s, const ctl_params *p, const ctl_joint_state *js, double t,
             double qd_cmd[CTL_NJ], int *done);

/* The reference at plan time tau [s]: pose and twist [v; w] (base frame). */
void lin_reference(const lin_state *s, double tau, kin_pose *ref, kin_vec6 *twist);

/* Minimal duration (the rule above) for a line of length L [m] and rotation
 * theta [rad]. */
double lin_duration(const ctl_params *p, double L, double theta);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_LIN_H */
