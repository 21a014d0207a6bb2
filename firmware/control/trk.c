/*
 * trk.c - the patient-tracking controller (trk.h; thesis 4.5.6, Fig. 4.18).
 */
#include "control/trk.h"

#include <math.h>
#include <string.h>

void trk_ctl_init(trk_ctl *t, const trk_params *lp, double hold_fault_after)
{
    memset(t, 0, sizeof *t);
    t->law_params = *lp;
    t->hold_fault_after = hold_fault_after;
    t->status = TRK_HOLD;
}

trk_ctl_result trk_ctl_start(trk_ctl *t, const trk_input *in, const pa10_fk *fk)
{
    t->reason = NULL;
    if (!in->registered) {
        t->reason = "TRK: no registration of the camera to the robot ([nav] registration)";
        return TRK_CTL_NOT_READY;
    }
    if (!in->running) {
        t->reason = "TRK: HPL-NAV is not running";
        return TRK_CTL_NOT_READY;
    }
    if (!in->valid || in->seq == 0) {
        t->reason = "TRK: the patient's marker is not in view";
        return TRK_CTL_NOT_READY;
    }
    if (trk_start(&t->law, &t->law_params, &in->base_T_cam, &in->cam_T_mp, in->stamp_ns,
                  &fk->base_T_tcp) != 0) {
        t->reason = "TRK: the sample or the parameters are not usable";
        return TRK_CTL_NOT_READY;
    }
    memset(&t->adj, 0, sizeof t->adj);
    t->last_seq = in->seq;
    t->holding = 0;
    t->status = TRK_TRACKING;
    t->e_pos = t->e_ori = 0.0;
    return TRK_CTL_OK;
}

static const char *stop_reason(trk_status s)
{
    switch (s) {
    case TRK_STOP_DISTANCE:
        return "TRK: the patient moved farther than the allowed distance from where tracking started";
    case TRK_STOP_SPEED:
        return "TRK: the patient moved faster than the allowed speed";
    default:
        return "TRK: stopped";
    }
}

trk_ctl_result trk_ctl_step(trk_ctl *t, const ctl_params *p, const trk_input *in,
                            const pa10_fk *fk, double qd[6])
{
    memset(qd, 0, 6 * sizeof(double));
    if (in->seq != t->last_seq) {
        t->last_seq = in->seq;
        if (in->valid)
            trk_sample(&t->law, &in->cam_T_mp, in->stamp_ns);
    }
    double tw[6];
    kin_pose des;
    t->status = trk_step(&t->law, in->now_ns, &fk->base_T_tcp, tw, &des);
    kin_vec3 ep;
    kin_v3_sub(&des.p, &fk->base_T_tcp.p, &ep);
    kin_vec3 er;
    kin_orientation_error_base(&des.R, &fk->base_T_tcp.R, &er);
    t->e_pos = kin_v3_norm(&ep);
    t->e_ori = kin_v3_norm(&er);
    if (t->status == TRK_STOP_DISTANCE || t->status == TRK_STOP_SPEED) {
        t->reason = stop_reason(t->status);
        return TRK_CTL_STOPPED;
    }
    if (t->status == TRK_HOLD) {
        if (!t->holding) {
            t->holding = 1;
            t->hold_since_ns = in->now_ns;
        } else if ((double)(in->now_ns - t->hold_since_ns) * 1e-9 > t->hold_fault_after) {
            t->reason = "TRK: the patient's marker was not seen for longer than the hold timeout";
            return TRK_CTL_FAULT;
        }
        memset(&t->adj, 0, sizeof t->adj);
        return TRK_CTL_OK;          /* qd = 0: hold */
    }
    t->holding = 0;
    kin_vec6 x, q;
    memcpy(x.v, tw, sizeof tw);
    if (ctl_ik_step(p, p->ik_cvel, fk, &x, &q, &t->adj, NULL) != CTL_OK ||
        !ctl_finite(q.v, 6)) {
        t->reason = "TRK: the inverse kinematics refused the pose";
        return TRK_CTL_STOPPED;
    }
    memcpy(qd, q.v, sizeof q.v);
    return TRK_CTL_OK;
}
