/*
 * ctl_params.c - defaults of the controller and safety parameters, their
 * plausibility check, and the helpers the controllers share.
 * See ctl_params.h for the contract; docs/controllers.md for the reasons.
 */
#include "control/ctl_params.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

#include "kin/kin_math.h"

#include "hal.h"

const char *ctl_error_str(int code)
{
    switch (code) {
    case CTL_OK: return "CTL_OK";
    case CTL_E_INVAL: return "CTL_E_INVAL";
    case CTL_E_NOT_FINITE: return "CTL_E_NOT_FINITE";
    case CTL_E_JOINT_LIMIT: return "CTL_E_JOINT_LIMIT";
    case CTL_E_VEL_LIMIT: return "CTL_E_VEL_LIMIT";
    case CTL_E_ACC_LIMIT: return "CTL_E_ACC_LIMIT";
    case CTL_E_NOT_ROTATION: return "CTL_E_NOT_ROTATION";
    case CTL_E_WORKSPACE: return "CTL_E_WORKSPACE";
    case CTL_E_PATH_LIMIT: return "CTL_E_PATH_LIMIT";
    case CTL_E_UNREACHABLE: return "CTL_E_UNREACHABLE";
    case CTL_E_KIN: return "CTL_E_KIN";
    default: return "CTL_E_?";
    }
}

const char *ctl_joint_name(int i)
{
    static const char *const names[CTL_NJ] = { "S1", "S2", "E1", "W1", "W2", "W3" };
    return (i >= 0 && i < CTL_NJ) ? names[i] : "?";
}

int ctl_reject(char *why, size_t why_len, int code, const char *fmt, ...)
{
    if (why && why_len > 0) {
        va_list ap;
        va_start(ap, fmt);
        /* vsnprintf formats into the caller's buffer only: no I/O. */
        int n = vsnprintf(why, why_len, fmt, ap);
        va_end(ap);
        if (n < 0)
            why[0] = '\0';
    }
    return code;
}

int ctl_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

void ctl_params_default(ctl_params *p)
{
    /* Data sheet range (pa10-6c.md, medium confidence): the one table in hal.h. */
    static const double lim_deg[CTL_NJ] = HAL_PA10_RANGE_DEG;
    /* Speeds well below the data sheet (S1/S2 57, E1 114, wrist 360 deg/s):
     * a surgical arm next to a patient and staff moves slowly, and a slow
     * arm can be stopped in a short distance: at 30 deg/s and 100 deg/s^2
     * a shoulder joint stops within 4.5 deg and 0.3 s. */
    static const double qd_deg[CTL_NJ] = { 30.0, 30.0, 30.0, 60.0, 60.0, 60.0 };
    static const double qdd_deg[CTL_NJ] = { 100.0, 100.0, 100.0, 200.0, 200.0, 200.0 };

    /* 200 Hz: the outer (admittance) loop rate of the thesis; with six
     * CiA 402 drives it leaves a classic 1 Mbit/s CAN bus under 50 % load
     * (architecture.md section 5). */
    p->dt = 0.005;
    pa10_kin_params_default(&p->kin);

    for (int i = 0; i < CTL_NJ; i++) {
        p->q_max[i] = lim_deg[i] * CTL_DEG;
        p->q_min[i] = -p->q_max[i];
        p->qd_max[i] = qd_deg[i] * CTL_DEG;
        p->qdd_max[i] = qdd_deg[i] * CTL_DEG;
        p->qddd_max[i] = 0.0;
        /* PTP runs at 80 % of the hard limits by default: the P feedback
         * on top of the feed-forward needs headroom below qd_max, or the
         * safety layer's clamp would distort the synchronised profile. */
        p->ptp_vmax[i] = 0.8 * p->qd_max[i];
        p->ptp_amax[i] = 0.8 * p->qdd_max[i];
    }
    p->q_margin = 2.0 * CTL_DEG;

    p->v_max_tcp = 0.25;
    p->w_max_tcp = 0.5;
    p->a_max_tcp = 0.5;
    p->alpha_max_tcp = 1.0;
    p->v_max_coop = 0.25;

    p->kp_ptp = 10.0;
    p->ptp_tol = 1e-3;

    /* LIN plans slower than the CVEL hard limit: at 0.1 m/s the arm joints
     * need about 0.2 rad/s at a typical reach of 0.5 m, well inside the
     * 30 deg/s (0.52 rad/s) limit, so ordinary lines pass the path check. */
    p->lin_v_max = 0.1;
    p->lin_a_max = 0.25;
    p->lin_w_max = 0.3;
    p->lin_alpha_max = 0.6;
    p->kp_lin = 10.0;
    p->ko_lin = 10.0;
    p->lin_tol_pos = 2e-4;
    p->lin_tol_ori = 0.05 * CTL_DEG;
    p->lin_check_samples = 200;
    p->lin_check_tol_pos = 1e-3;
    p->lin_check_tol_ori = 0.5 * CTL_DEG;
    p->ws_margin = 0.02;
    p->ws_floor_z = 0.0;

    p->cmd_timeout = 0.1;
    /* CVEL is commanded by a person (GUI, space mouse, master device): the
     * adjoint keeps the direction the person asked for near singularities
     * and only slows down, as the thesis does for guided motion (6.4).
     * LIN follows a planned path with feedback: DLS (lambda = 0 away from
     * singularities, so exact there) degrades gracefully, and the path
     * check rejects a line that it cannot follow. */
    p->ik_cvel = CTL_IK_ADJOINT;
    p->ik_lin = CTL_IK_DLS;
    kin_dls_params_default(&p->dls);
    kin_adjoint_params_default(&p->adj);
    /* (6.52) restricts the speed when ||qdot|| would exceed qdot_max at a
     * commanded ||x|| = v_max. The library's 1 rad/s at 0.25 m/s restricts
     * ordinary motions already (at the thesis's working pose {0,15,100,0,
     * -25,0} a lateral TCP motion needs 6 rad per m). Here: at the CVEL speed
     * limit the joint vector may be as fast as all joints at their limits
     * together (|qd_max| = 2.0 rad/s, 7.9 rad per m); faster is only needed
     * near a singularity, which is where the restriction belongs. */
    double qn = 0.0;
    for (int i = 0; i < CTL_NJ; i++)
        qn += p->qd_max[i] * p->qd_max[i];
    p->adj.v_max = p->v_max_tcp;
    p->adj.qdot_max = sqrt(qn);
    p->adj.dt = p->dt;
    /* In the loop (CVEL, LIN) the adjoint runs with memory: the numbers of
     * the guidance controller, for the same reason (ctl_params.h). */
    p->adj_wrist_band = CTL_ADJ_WRIST_BAND;
    p->adj_type_b_tol = CTL_ADJ_TYPE_B_TOL;
    p->adj_a_self = CTL_ADJ_A_SELF;

    p->meas_pos_tol = 0.0;
    p->meas_vel_factor = 1.2;
    p->track_err_max = 0.2;
    p->track_err_time = 0.1;
    trk_params_default(&p->trk);
    p->trk_hold_fault = 1.0;
}

int ctl_params_check(const ctl_params *p, char *why, size_t why_len)
{
    if (!p)
        return ctl_reject(why, why_len, CTL_E_INVAL, "no parameters");
    if (!kin_positive(p->dt))
        return ctl_reject(why, why_len, CTL_E_INVAL, "dt must be > 0");
    if (!kin_nonneg(p->q_margin))
        return ctl_reject(why, why_len, CTL_E_INVAL, "q_margin must be >= 0");
    for (int i = 0; i < CTL_NJ; i++) {
        const char *n = ctl_joint_name(i);
        if (!isfinite(p->q_min[i]) || !isfinite(p->q_max[i]) ||
            p->q_max[i] - p->q_min[i] <= 2.0 * p->q_margin)
            return ctl_reject(why, why_len, CTL_E_INVAL,
                              "joint %s: limits must leave room inside the margin", n);
        if (!kin_positive(p->qd_max[i]) || !kin_positive(p->qdd_max[i]) || !kin_nonneg(p->qddd_max[i]))
            return ctl_reject(why, why_len, CTL_E_INVAL,
                              "joint %s: qd_max, qdd_max must be > 0, qddd_max >= 0", n);
        if (!kin_positive(p->ptp_vmax[i]) || p->ptp_vmax[i] > p->qd_max[i] ||
            !kin_positive(p->ptp_amax[i]) || p->ptp_amax[i] > p->qdd_max[i])
            return ctl_reject(why, why_len, CTL_E_INVAL,
                              "joint %s: PTP defaults must be in (0, hard limit]", n);
    }
    if (!kin_positive(p->v_max_tcp) || !kin_positive(p->w_max_tcp) || !kin_positive(p->a_max_tcp) ||
        !kin_positive(p->alpha_max_tcp) || !kin_positive(p->v_max_coop))
        return ctl_reject(why, why_len, CTL_E_INVAL, "TCP limits must be > 0");
    if (!kin_positive(p->lin_v_max) || p->lin_v_max > p->v_max_tcp || !kin_positive(p->lin_a_max) ||
        !kin_positive(p->lin_w_max) || p->lin_w_max > p->w_max_tcp || !kin_positive(p->lin_alpha_max))
        return ctl_reject(why, why_len, CTL_E_INVAL,
                          "LIN limits must be > 0 and within the TCP limits");
    if (!kin_nonneg(p->kp_ptp) || !kin_nonneg(p->kp_lin) || !kin_nonneg(p->ko_lin) ||
        p->kp_ptp * p->dt >= 1.0 || p->kp_lin * p->dt >= 1.0 || p->ko_lin * p->dt >= 1.0)
        return ctl_reject(why, why_len, CTL_E_INVAL,
                          "gains must be >= 0 and gain * dt < 1 (discrete stability)");
    if (!kin_positive(p->ptp_tol) || !kin_positive(p->lin_tol_pos) || !kin_positive(p->lin_tol_ori) ||
        !kin_positive(p->lin_check_tol_pos) || !kin_positive(p->lin_check_tol_ori))
        return ctl_reject(why, why_len, CTL_E_INVAL, "tolerances must be > 0");
    if (p->lin_check_samples < 2 || p->lin_check_samples > 100000)
        return ctl_reject(why, why_len, CTL_E_INVAL, "lin_check_samples must be in [2, 100000]");
    if (!kin_nonneg(p->ws_margin) || !isfinite(p->ws_floor_z))
        return ctl_reject(why, why_len, CTL_E_INVAL, "bad workspace parameters");
    if (!kin_positive(p->cmd_timeout))
        return ctl_reject(why, why_len, CTL_E_INVAL, "cmd_timeout must be > 0");
    if ((p->ik_cvel != CTL_IK_DLS && p->ik_cvel != CTL_IK_ADJOINT) ||
        (p->ik_lin != CTL_IK_DLS && p->ik_lin != CTL_IK_ADJOINT))
        return ctl_reject(why, why_len, CTL_E_INVAL, "unknown inverse kinematics method");
    if (!kin_nonneg(p->adj_wrist_band) || p->adj_wrist_band > 0.1 ||
        !kin_nonneg(p->adj_type_b_tol) || p->adj_type_b_tol > 0.1 || !kin_positive(p->adj_a_self))
        return ctl_reject(why, why_len, CTL_E_INVAL,
                          "adj_wrist_band, adj_type_b_tol must be in [0, 0.1], adj_a_self > 0");
    if (!kin_nonneg(p->meas_pos_tol) || !(isfinite(p->meas_vel_factor) && p->meas_vel_factor >= 1.0) ||
        !kin_positive(p->track_err_max) || !kin_nonneg(p->track_err_time))
        return ctl_reject(why, why_len, CTL_E_INVAL, "bad measured-state check parameters");
    return CTL_OK;
}

void ctl_adjoint_loop_params(const ctl_params *p, double wrist_band, double type_b_tol,
                             double a_self, kin_adjoint_params *ap)
{
    *ap = p->adj;
    ap->dt = p->dt; /* one period is what the result is applied for */
    if (wrist_band > ap->eps_wrist)
        ap->eps_wrist = wrist_band;
    if (type_b_tol > ap->eps_type_b)
        ap->eps_type_b = type_b_tol;
    /* the self-motion brakes within what W1 and W3 can do */
    ap->qdd_self = a_self;
    if (p->qdd_max[3] < ap->qdd_self)
        ap->qdd_self = p->qdd_max[3];
    if (p->qdd_max[5] < ap->qdd_self)
        ap->qdd_self = p->qdd_max[5];
}

int ctl_ik_step(const ctl_params *p, ctl_ik_method method, const pa10_fk *fk,
                const kin_vec6 *x, kin_vec6 *qd, kin_adjoint_state *st,
                kin_adjoint_info *info)
{
    int rc;
    if (method == CTL_IK_ADJOINT) {
        kin_adjoint_params ap;
        if (st) {
            /* (6.40)/(6.52) with the memory of kin_ik.h: inside the band the
             * escape (type A (6.65) toward q4*, then type B (6.58)/(6.66))
             * keeps the direction chosen when it began. */
            ctl_adjoint_loop_params(p, p->adj_wrist_band, p->adj_type_b_tol, p->adj_a_self,
                                    &ap);
        } else {
            ap = p->adj;
            ap.dt = p->dt; /* one period is what the result is applied for */
        }
        rc = pa10_ik_adjoint_step(&p->kin, fk, PA10_POINT_TCP, &ap, x, qd, info, st);
    } else {
        rc = pa10_ik_dls(&p->kin, fk, PA10_POINT_TCP, &p->dls, x, qd, NULL);
        if (rc == KIN_OK) {
            if (st)
                kin_adjoint_state_init(st);
            if (info) {
                const kin_adjoint_info none = { ADJ_ZERO, 0.0, 0.0, 1, 0.0 };
                *info = none;
            }
        }
    }
    return rc == KIN_OK ? CTL_OK : CTL_E_KIN;
}

int ctl_ik(const ctl_params *p, ctl_ik_method method, const pa10_fk *fk,
           const kin_vec6 *x, kin_vec6 *qd)
{
    return ctl_ik_step(p, method, fk, x, qd, NULL, NULL);
}
