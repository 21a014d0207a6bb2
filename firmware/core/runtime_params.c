/*
 * runtime_params.c - see runtime_params.h.
 */
#include "runtime_params.h"

#include <string.h>

void runtime_kin_from_config(const modicas_config *cfg, pa10_kin_params *kin)
{
    pa10_kin_params_default(kin);
    pa10_kin_set_tcp(kin, cfg->tcp[0], cfg->tcp[1], cfg->tcp[2], cfg->tcp[3], cfg->tcp[4],
                     cfg->tcp[5]);
}

void runtime_ctl_from_config(const modicas_config *cfg, const pa10_kin_params *kin,
                             double dt, ctl_params *p)
{
    ctl_params_default(p);
    p->dt = dt;
    p->kin = *kin;
    for (int i = 0; i < 6; i++) {
        p->q_min[i] = cfg->q_min[i];
        p->q_max[i] = cfg->q_max[i];
        p->qd_max[i] = cfg->qd_max[i];
        p->qdd_max[i] = cfg->qdd_max[i];
        /* the default profile must stay within the configured hard limits */
        if (p->ptp_vmax[i] > p->qd_max[i])
            p->ptp_vmax[i] = p->qd_max[i];
        if (p->ptp_amax[i] > p->qdd_max[i])
            p->ptp_amax[i] = p->qdd_max[i];
    }
    p->q_margin = cfg->joint_margin;
    p->v_max_tcp = cfg->tcp_v_max;
    p->w_max_tcp = cfg->tcp_w_max;
    p->a_max_tcp = cfg->tcp_a_max;
    p->alpha_max_tcp = cfg->tcp_alpha_max;
    p->v_max_coop = cfg->coop_v_max;
    p->lin_v_max = cfg->lin_v_max;
    if (p->lin_v_max > p->v_max_tcp)
        p->lin_v_max = p->v_max_tcp;
    if (p->lin_w_max > p->w_max_tcp)
        p->lin_w_max = p->w_max_tcp;
    if (p->lin_a_max > p->a_max_tcp)
        p->lin_a_max = p->a_max_tcp;
    if (p->lin_alpha_max > p->alpha_max_tcp)
        p->lin_alpha_max = p->alpha_max_tcp;
    p->kp_ptp = cfg->ptp_kp;
    p->ptp_tol = cfg->ptp_tol;
    p->kp_lin = cfg->lin_kp_pos;
    p->ko_lin = cfg->lin_kp_ori;
    p->lin_tol_pos = cfg->lin_tol_pos;
    p->lin_tol_ori = cfg->lin_tol_ori;
    p->cmd_timeout = cfg->cmd_timeout;
    p->ik_cvel = p->ik_lin = cfg->ik == IK_ADJOINT ? CTL_IK_ADJOINT : CTL_IK_DLS;
    p->adj.dt = dt;
    p->track_err_max = cfg->tracking_tol;
    p->track_err_time = cfg->tracking_time;
    p->trk.kp_pos = cfg->trk_kp_pos;
    p->trk.kp_ori = cfg->trk_kp_ori;
    p->trk.v_max = cfg->trk_v_max;
    p->trk.w_max = cfg->trk_w_max;
    p->trk.d_max = cfg->trk_d_max;
    p->trk.v_patient_max = cfg->trk_v_patient_max;
    p->trk.hold_after = cfg->trk_hold_after;
    p->trk.extrap_max = cfg->trk_extrap_max;
    p->trk.alpha = cfg->trk_alpha;
    p->trk.beta = cfg->trk_beta;
    p->trk.compensate = (uint8_t)(cfg->trk_compensate != 0);
    p->trk_hold_fault = cfg->trk_hold_fault;
}
