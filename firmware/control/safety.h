/*
 * safety.h - the safety layer of TCL-ROB (architecture.md section 2, step 7):
 * the same filter for every mode, applied to every joint velocity command
 * after the controller and before the HAL write. docs/safety.md lists each
 * check, what fires it and the reaction.
 *
 * One call per cycle, safety_filter(), in this order:
 *
 *   1. checks of the measured state          -> MEAS_NONFINITE, MEAS_POS,
 *                                               MEAS_VEL, TRACKING (faults)
 *   2. command finite?  no: command := 0     -> NONFINITE (fault)
 *   3. faults are latched (sticky until safety_reset()); while latched the
 *      controller's command is ignored and the output ramps to zero
 *      (safety_ramp_to_zero), still braked at the joint limits
 *   4. joint-limit braking (safety_joint_limit_brake)        -> POS_LIMIT
 *   5. joint speed: scale the whole vector down uniformly    -> VEL_CLAMP
 *   6. TCP speed, when enabled (cooperative modes): scale    -> TCP_SPEED
 *   7. jerk, when qddd_max > 0: rate-limit the acceleration  -> JERK_CLAMP
 *   8. acceleration: rate-limit each joint's change to
 *      qdd_max * dt per cycle (no discontinuities)          -> ACC_CLAMP
 *   9. joint-limit braking again: only when the drive has not followed
 *      (the plant lags behind the command) can 8 leave a joint faster than
 *      its braking envelope; then the position limit wins over the
 *      acceleration limit, because a joint past its limit is worse than
 *      a hard stop                                          -> POS_LIMIT
 *
 * Classification: faults (SAFETY_FAULT_MASK) mean "the arm cannot be trusted
 * to continue": the state machine goes to wait; the filter itself ramps to
 * zero, and when safety_stopped() says so the caller applies the brakes.
 * The other flags only report that a limit shaped the command.
 *
 * State diagram:
 *
 *     safety_init() --> RUNNING --(fault flag in a cycle)--> LATCHED
 *                          ^                                   |
 *                          +------- safety_reset() ------------+
 *     RUNNING: output = filtered controller command.
 *     LATCHED: output = ramp to zero of the last output (joint-limit
 *              braked); safety_stopped() becomes 1 when it reaches zero.
 *     The latch is sticky because a fault (a drive not following, a joint
 *     beyond its range) does not cure itself; an operator clears it
 *     (the "clear alarm" of the PA10 drive).
 *
 * No globals, no heap, no I/O. Cost: O(6) per cycle; with the TCP speed
 * limit enabled one forward kinematics and one Jacobian (about 1 us).
 */
#ifndef MODICAS_SAFETY_H
#define MODICAS_SAFETY_H

#include <stddef.h>
#include <stdint.h>

#include "control/ctl_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The bits and their meanings: proto/telemetry_bits.def. */
enum safety_flags {
#define MODICAS_SAFETY_BIT(name, bit, text) SAFETY_##name = 1u << (bit),
#include "telemetry_bits.def"
};

#define SAFETY_FAULT_MASK                                                          \
    ((uint32_t)(SAFETY_NONFINITE | SAFETY_MEAS_NONFINITE | SAFETY_MEAS_POS |      \
                SAFETY_MEAS_VEL | SAFETY_TRACKING))
#define SAFETY_LIMIT_MASK                                                          \
    ((uint32_t)(SAFETY_POS_LIMIT | SAFETY_VEL_CLAMP | SAFETY_ACC_CLAMP |          \
                SAFETY_JERK_CLAMP | SAFETY_TCP_SPEED))

typedef struct {
    double qd_prev[CTL_NJ];    /* last output [rad/s] */
    double qdd_prev[CTL_NJ];   /* last output change / dt [rad/s^2] (jerk limit) */
    double track_time;         /* how long the tracking error has been too large [s] */
    double tcp_v_limit;        /* TCP speed limit [m/s]; 0 = off */
    uint32_t latched;          /* sticky faults */
    int stopped;               /* latched and the output has reached zero */
} safety_state;

/* Start: last output := qd_start (NULL: zeros; pass the measured velocity
 * for a bumpless start), no faults, TCP limit off. */
void safety_init(safety_state *s, const double qd_start[CTL_NJ]);

/* Clears the latched faults (operator's "clear alarm") and the tracking
 * timer; the last output is kept (so the acceleration limit still holds). */
void safety_reset(safety_state *s);

/* TCP speed limit [m/s] for the following cycles; 0 switches it off.
 * The state manager sets p->v_max_coop on entering a cooperative mode. */
void safety_set_tcp_limit(safety_state *s, double v_max);

/* The filter; see the order above. qd_in may alias qd_out. flags (may be
 * NULL) receives this cycle's flags; faults are also OR-ed into s->latched.
 * Cannot fail: the output is always finite and written. */
void safety_filter(safety_state *s, const ctl_params *p, const ctl_joint_state *js,
                   const double qd_in[CTL_NJ], double qd_out[CTL_NJ], uint32_t *flags);

/* Faults among flags (0 if none). */
uint32_t safety_faults(uint32_t flags);
/* 1 if flags contain a fault. */
int safety_is_fault(uint32_t flags);
/* 1 when faults are latched and the output has reached zero: apply brakes. */
int safety_stopped(const safety_state *s);

/* The active flags as "SAFETY_VEL_CLAMP|SAFETY_ACC_CLAMP", or "none".
 * Writes at most len bytes (terminated); returns the length the full string
 * needs (as snprintf), so a return >= len means it was cut. */
size_t safety_flags_str(uint32_t flags, char *buf, size_t len);

/*
 * Ramp to zero: every joint decelerates toward zero, all together, so that
 * they stop at the same time T = max_i |qd_i| / qdd_max_i (the slowest
 * joint at qdd_max, the others slower): the velocity vector keeps its
 * direction, so the TCP keeps (to first order) the line it was on instead of
 * swerving. Returns 1 when qd_out is all zero. qd_prev may alias qd_out.
 */
int safety_ramp_to_zero(const ctl_params *p, const double qd_prev[CTL_NJ],
                        double qd_out[CTL_NJ]);

/*
 * Joint-limit braking, used by JVEL, CVEL and the safety filter: a joint
 * moving toward its limit may move at most at the speed from which it can
 * still stop, decelerating at qdd_max, before q_max - q_margin (q_min +
 * q_margin). In discrete time with a command held for dt, the fastest stop
 * from v = (n + f) a dt (n integer, f in [0, 1)) covers
 *     D(v) = a dt^2 ((n + 1) f + n (n + 1) / 2),
 * and v_allowed = D^-1(d), d the distance to the braking point (0 for
 * d <= 0). For large d this is the continuous sqrt(2 a d) less about
 * a dt / 2. On the envelope the speed drops by exactly a dt per cycle and
 * the last step lands on the braking point, so an ideal plant never passes
 * it and braking never needs more than qdd_max (sqrt(2 a d) would overshoot
 * by up to a dt^2; capping it at d / dt would need more than qdd_max in the
 * last cycles). Motion away from a limit is never restricted.
 * q non-finite: the joint is stopped.
 * Returns a bit mask of the braked joints (bit i = joint i).
 * qd_in may alias qd_out.
 */
unsigned safety_joint_limit_brake(const ctl_params *p, const double q[CTL_NJ],
                                  const double qd_in[CTL_NJ], double qd_out[CTL_NJ]);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_SAFETY_H */
