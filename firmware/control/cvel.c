/*
 * cvel.c - Cartesian velocity controller (thesis 4.5.2). See cvel.h.
 */
#include "control/cvel.h"

#include <math.h>
#include <string.h>

#include "control/safety.h"

static double norm3(const double *x)
{
    return sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
}

int cvel_check(const ctl_params *p, const cvel_cmd *cmd, char *why, size_t why_len)
{
    if (!p || !cmd)
        return ctl_reject(why, why_len, CTL_E_INVAL, "CVEL: missing argument");
    if (cmd->frame != CVEL_FRAME_BASE && cmd->frame != CVEL_FRAME_TCP)
        return ctl_reject(why, why_len, CTL_E_INVAL, "CVEL: unknown frame %d", (int)cmd->frame);
    if (!ctl_finite(cmd->twist, 6))
        return ctl_reject(why, why_len, CTL_E_NOT_FINITE, "CVEL: twist is not finite");
    double v = norm3(cmd->twist), w = norm3(cmd->twist + 3);
    if (v > p->v_max_tcp)
        return ctl_reject(why, why_len, CTL_E_VEL_LIMIT,
                          "CVEL: TCP speed %.4f m/s above its limit %.4f m/s", v, p->v_max_tcp);
    if (w > p->w_max_tcp)
        return ctl_reject(why, why_len, CTL_E_VEL_LIMIT,
                          "CVEL: angular speed %.2f deg/s above its limit %.2f deg/s",
                          w / CTL_DEG, p->w_max_tcp / CTL_DEG);
    return CTL_OK;
}

void cvel_start(cvel_state *s, const cvel_cmd *cmd)
{
    s->set = *cmd;
    memcpy(s->tw_last, cmd->twist, sizeof s->tw_last);
    s->t_set = 0.0;
    s->stale = 0;
    /* a new motion decides its escape afresh */
    kin_adjoint_state_init(&s->adj);
    s->adj_kind = -1;
}

void cvel_set(cvel_state *s, const cvel_cmd *cmd, double t)
{
    s->set = *cmd;
    s->t_set = t;
}

int cvel_is_stale(const cvel_state *s)
{
    return s->stale;
}

/* Ramps a twist toward zero, linear and angular parts together: the one
 * that needs longer at its limit (a_max_tcp or alpha_max_tcp) sets the
 * time, both scale by the same factor, so the twist keeps its direction. */
static void ramp_twist(const ctl_params *p, const double in[6], double out[6])
{
    double T = norm3(in) / p->a_max_tcp;
    double Tw = norm3(in + 3) / p->alpha_max_tcp;
    if (Tw > T)
        T = Tw;
    double k = (T > p->dt) ? 1.0 - p->dt / T : 0.0;
    for (int i = 0; i < 6; i++)
        out[i] = k * in[i];
}

int cvel_step(cvel_state *s, const ctl_params *p, const ctl_joint_state *js, double t,
              double qd_cmd[CTL_NJ], int *done)
{
    *done = 0;
    memset(qd_cmd, 0, CTL_NJ * sizeof qd_cmd[0]);
    pa10_fk fk;
    if (!isfinite(t) || pa10_fk_compute(&p->kin, js->q, &fk) != KIN_OK)
        return CTL_E_NOT_FINITE;

    double tw[6];
    if (t - s->t_set > p->cmd_timeout) {
        s->stale = 1;
        ramp_twist(p, s->tw_last, tw);
    } else {
        s->stale = 0;
        memcpy(tw, s->set.twist, sizeof tw);
    }
    memcpy(s->tw_last, tw, sizeof tw);

    /* Twist in the base frame: a TCP-frame twist is rotated by base_R_tcp. */
    kin_vec6 x;
    if (s->set.frame == CVEL_FRAME_TCP) {
        kin_vec3 v = { { tw[0], tw[1], tw[2] } }, w = { { tw[3], tw[4], tw[5] } }, vb, wb;
        kin_m3_mul_v(&fk.base_T_tcp.R, &v, &vb);
        kin_m3_mul_v(&fk.base_T_tcp.R, &w, &wb);
        for (int i = 0; i < 3; i++) {
            x.v[i] = vb.v[i];
            x.v[i + 3] = wb.v[i];
        }
    } else {
        memcpy(x.v, tw, sizeof x.v);
    }

    /* Fig. 4.13: SR inverse (thesis chapter 6), then the position limits.
     * The adjoint (6.40)/(6.52) runs with the memory s->adj, so that at the
     * wrist singularity the sign of the self-motion (6.65) does not follow
     * the sign of the measured s5 (6.59) from cycle to cycle. */
    kin_vec6 qd;
    kin_adjoint_info ai;
    int rc = ctl_ik_step(p, p->ik_cvel, &fk, &x, &qd, &s->adj, &ai);
    if (rc != CTL_OK)
        return rc;
    s->adj_kind = p->ik_cvel == CTL_IK_ADJOINT ? (int)ai.kind : -1;
    safety_joint_limit_brake(p, js->q, qd.v, qd_cmd);
    return CTL_OK;
}
