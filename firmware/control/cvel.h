/*
 * cvel.h - Cartesian velocity controller, CVEL (thesis 4.5.2, Fig. 4.13).
 *
 * A twist [v; w] of the TCP [m/s; rad/s], given in the base frame or in
 * the TCP frame, becomes joint velocities through the singularity-robust
 * inverse chosen by p->ik_cvel (adjoint by default, DLS selectable; thesis
 * chapter 6), so that the arm passes singular poses without violent joint
 * motion. A TCP-frame twist is rotated into the base frame each cycle with
 * the measured orientation, so it stays fixed to the tool as the tool turns.
 * As in JVEL, a set point older than p->cmd_timeout ramps to zero (here the
 * twist ramps, at a_max_tcp / alpha_max_tcp, linear and angular parts
 * together) and joints moving toward a limit are braked before it.
 *
 * State diagram: as JVEL (jvel.h):
 *
 *   cvel_start(cmd) --> FRESH --(t - t_set > cmd_timeout)--> STALE
 *                         ^                                    |
 *                         +-------- cvel_set(cmd, t) ----------+
 *   FRESH: twist = set point.  STALE: twist = last twist ramped to zero.
 *
 * With the adjoint the inverse runs with memory (ctl_ik_step, kin_ik.h
 * pa10_ik_adjoint_step): inside p->adj_wrist_band around the wrist
 * singularity the escape (type-A self-motion (6.65) toward the W1 angle
 * where the command becomes type B, then type B (6.58)/(6.66)) keeps the
 * direction chosen when it began; without it, W2 rocking by 1e-7 rad under
 * the self-motion's own reaction flipped sgn(det J) (6.59) and W1/W3
 * reversed every few hundred ms (docs/controllers.md, CVEL).
 *
 * done is always 0. Cost of a step: one forward kinematics, one Jacobian or
 * adjugate and a 6x6 solve (a few microseconds).
 */
#ifndef MODICAS_CVEL_H
#define MODICAS_CVEL_H

#include <stddef.h>

#include "control/ctl_params.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    CVEL_FRAME_BASE = 0,   /* twist of the TCP in base coordinates */
    CVEL_FRAME_TCP = 1     /* twist of the TCP in TCP coordinates */
} cvel_frame;

typedef struct {
    double twist[6];       /* [vx vy vz wx wy wz] [m/s, rad/s] */
    cvel_frame frame;
} cvel_cmd;

typedef struct {
    cvel_cmd set;          /* accepted set point */
    double t_set;          /* controller time of the set point [s] */
    double tw_last[6];     /* last twist used, in set.frame: where a ramp starts */
    int stale;
    kin_adjoint_state adj; /* the adjoint's held type-A/B decision at the wrist
                              singularity (kin_ik.h, ctl_ik_step); reset by
                              cvel_start, kept across cvel_set */
    int adj_kind;          /* kin_adjoint_case of the last step; -1 with DLS */
} cvel_state;

/* Finite, known frame, |v| <= v_max_tcp, |w| <= w_max_tcp.
 * CTL_OK, CTL_E_INVAL, CTL_E_NOT_FINITE, CTL_E_VEL_LIMIT (+ why). */
int cvel_check(const ctl_params *p, const cvel_cmd *cmd, char *why, size_t why_len);

void cvel_start(cvel_state *s, const cvel_cmd *cmd);
void cvel_set(cvel_state *s, const cvel_cmd *cmd, double t);

/* One cycle. CTL_OK; CTL_E_NOT_FINITE (measured state), CTL_E_KIN
 * (inverse refused): qd_cmd = 0. done := 0. */
int cvel_step(cvel_state *s, const ctl_params *p, const ctl_joint_state *js, double t,
              double qd_cmd[CTL_NJ], int *done);

int cvel_is_stale(const cvel_state *s);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_CVEL_H */
