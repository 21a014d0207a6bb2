/*
 * jvel.h - joint velocity controller, JVEL (thesis 4.5.1, Fig. 4.12).
 *
 * Forwards a joint velocity set point [rad/s] to the drives after checking
 * velocity limits (jvel_check) and position limits (every cycle: a joint
 * moving toward its limit is braked so that it stops at q_max - q_margin,
 * see safety_joint_limit_brake). The set point comes from the GUI, a space
 * mouse, a joystick: a host that stops sending must not leave the arm
 * moving, so a set point older than p->cmd_timeout ramps to zero.
 *
 * State diagram (t: controller time, t_set: time of the last set point):
 *
 *   jvel_start(qd) --> FRESH --(t - t_set > cmd_timeout)--> STALE
 *                        ^                                    |
 *                        +-------- jvel_set(qd, t) -----------+
 *   FRESH: output = set point, joint-limit braked.
 *   STALE: output = last output ramped to zero (safety_ramp_to_zero: all
 *          joints together at up to qdd_max), joint-limit braked; once zero
 *          it stays zero. jvel_is_stale() reports it.
 *
 * Contract (ctl_params.h): check outside the cycle, start/set and step
 * inside. done is always 0 (a velocity mode never finishes).
 * Cost of a step: O(6).
 */
#ifndef MODICAS_JVEL_H
#define MODICAS_JVEL_H

#include <stddef.h>

#include "control/ctl_params.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double qd_set[CTL_NJ];    /* accepted set point [rad/s] */
    double t_set;             /* controller time of the set point [s] */
    double qd_last[CTL_NJ];   /* last output [rad/s]: where a timeout ramp starts */
    int stale;                /* 1 while the set point is older than cmd_timeout */
} jvel_state;

/* Set point plausibility: finite, |qd_i| <= qd_max_i.
 * CTL_OK, CTL_E_NOT_FINITE, CTL_E_VEL_LIMIT (+ why). */
int jvel_check(const ctl_params *p, const double qd[CTL_NJ], char *why, size_t why_len);

/* Enter JVEL with an accepted set point, at controller time 0. */
void jvel_start(jvel_state *s, const double qd[CTL_NJ]);

/* A new accepted set point at controller time t [s]; refreshes the timeout. */
void jvel_set(jvel_state *s, const double qd[CTL_NJ], double t);

/* One cycle. CTL_OK, or CTL_E_NOT_FINITE if the measured state is not
 * finite (qd_cmd = 0). done := 0. */
int jvel_step(jvel_state *s, const ctl_params *p, const ctl_joint_state *js, double t,
              double qd_cmd[CTL_NJ], int *done);

int jvel_is_stale(const jvel_state *s);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_JVEL_H */
