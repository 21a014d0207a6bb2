/*
 * lin.c - straight-line Cartesian trajectory, quaternion feedback and the
 * path check (thesis 4.5.4). See lin.h.
 */
#include "control/lin.h"

#include <math.h>
#include <string.h>

double lin_duration(const ctl_params *p, double L, double theta)
{
    /* peak of s' is 1.5 / T, peak of |s''| is 6 / T^2 */
    double T = 1.5 * L / p->lin_v_max;
    double t;
    if ((t = sqrt(6.0 * L / p->lin_a_max)) > T)
        T = t;
    if ((t = 1.5 * theta / p->lin_w_max) > T)
        T = t;
    if ((t = sqrt(6.0 * theta / p->lin_alpha_max)) > T)
        T = t;
    return T;
}

void lin_init(lin_state *s)
{
    memset(s, 0, sizeof *s);
    s->q0.w = s->q1.w = 1.0;
    kin_m3_identity(&s->R1);
    kin_adjoint_state_init(&s->adj);
    s->adj_kind = -1;
}

static void plan(lin_state *s, const ctl_params *p, const kin_pose *start,
                 const kin_pose *target, double t)
{
    s->p0 = start->p;
    s->p1 = target->p;
    s->R1 = target->R;
    kin_vec3 d;
    kin_v3_sub(&s->p1, &s->p0, &d);
    s->L = kin_v3_norm(&d);

    kin_rot_to_quat(&start->R, &s->q0);
    kin_rot_to_quat(&target->R, &s->q1);
    double dot = s->q0.w * s->q1.w + s->q0.x * s->q1.x + s->q0.y * s->q1.y + s->q0.z * s->q1.z;
    if (dot < 0.0) { /* the shorter arc, as kin_quat_slerp takes it */
        s->q1.w = -s->q1.w; s->q1.x = -s->q1.x; s->q1.y = -s->q1.y; s->q1.z = -s->q1.z;
    }
    /* dq = conj(q0) q1 is the rotation in the start frame; its w = dot >= 0,
     * so the angle is in [0, pi]. The axis in the base frame is R0 times
     * the body axis: R(s) = R0 Rot(a_body, s theta) = Rot(R0 a_body, s theta) R0. */
    kin_quat c, dq;
    kin_quat_conj(&s->q0, &c);
    kin_quat_mul(&c, &s->q1, &dq);
    double vn = sqrt(dq.x * dq.x + dq.y * dq.y + dq.z * dq.z);
    s->theta = 2.0 * atan2(vn, dq.w);
    if (vn > 0.0) {
        kin_vec3 ab = { { dq.x / vn, dq.y / vn, dq.z / vn } };
        kin_m3_mul_v(&start->R, &ab, &s->axis);
    } else {
        s->axis.v[0] = s->axis.v[1] = s->axis.v[2] = 0.0;
        s->theta = 0.0;
    }
    s->T = lin_duration(p, s->L, s->theta);
    s->t_plan = t;
    s->active = 1;
    s->done = 0;
}

/* s(tau) of the cubic; T = 0 (no motion) is s = 1. */
static double profile(double T, double tau, double *sdot)
{
    if (!(T > 0.0) || tau >= T) {
        if (sdot)
            *sdot = 0.0;
        return 1.0;
    }
    double u = tau > 0.0 ? tau / T : 0.0;
    if (sdot)
        *sdot = 6.0 * u * (1.0 - u) / T;
    return u * u * (3.0 - 2.0 * u);
}

static void ref_at(const lin_state *s, double sv, kin_vec3 *p_ref, kin_mat3 *R_ref)
{
    for (int i = 0; i < 3; i++)
        p_ref->v[i] = s->p0.v[i] + sv * (s->p1.v[i] - s->p0.v[i]);
    kin_quat qs;
    kin_quat_slerp(&s->q0, &s->q1, sv, &qs);
    kin_quat_to_rot(&qs, R_ref);
}

void lin_reference(const lin_state *s, double tau, kin_pose *ref, kin_vec6 *twist)
{
    double sdot;
    double sv = profile(s->T, tau, &sdot);
    ref_at(s, sv, &ref->p, &ref->R);
    for (int i = 0; i < 3; i++) {
        twist->v[i] = sdot * (s->p1.v[i] - s->p0.v[i]);
        twist->v[i + 3] = sdot * s->theta * s->axis.v[i];
    }
}

/* The control law at plan time tau with a command held for h: the twist
 * (lin.h) and the joint velocities. adj: the adjoint's memory (the cycle's
 * s->adj, or the path check's own); its case goes to *adj_kind. */
static int law(const lin_state *s, const ctl_params *p, const pa10_fk *fk, double tau,
               double h, kin_adjoint_state *adj, int *adj_kind, kin_vec6 *qd)
{
    double s_now = profile(s->T, tau, NULL);
    double s_next = profile(s->T, tau + h, NULL);
    double ds = (s_next - s_now) / h;
    kin_vec3 p_ref, e_o;
    kin_mat3 R_ref;
    ref_at(s, s_now, &p_ref, &R_ref);
    kin_orientation_error_base(&R_ref, &fk->base_T_tcp.R, &e_o);
    kin_vec6 x;
    for (int i = 0; i < 3; i++) {
        x.v[i] = ds * (s->p1.v[i] - s->p0.v[i]) +
                 p->kp_lin * (p_ref.v[i] - fk->base_T_tcp.p.v[i]);
        x.v[i + 3] = ds * s->theta * s->axis.v[i] + p->ko_lin * e_o.v[i];
    }
    /* (6.40)/(6.52) with memory near the wrist singularity (ctl_ik_step):
     * the feedback keeps the twist non-zero in every cycle, and a W2 that
     * wobbles about s5 = 0 must not flip the self-motion (6.65) with the
     * sign of det J (6.59). */
    kin_adjoint_info ai;
    int rc = ctl_ik_step(p, p->ik_lin, fk, &x, qd, adj, &ai);
    if (rc == CTL_OK && adj_kind)
        *adj_kind = p->ik_lin == CTL_IK_ADJOINT ? (int)ai.kind : -1;
    return rc;
}

/* Position and orientation error of the TCP against the target. */
static void target_error(const lin_state *s, const pa10_fk *fk, double *e_pos, double *e_ori)
{
    kin_vec3 d, e_o;
    kin_v3_sub(&s->p1, &fk->base_T_tcp.p, &d);
    *e_pos = kin_v3_norm(&d);
    kin_orientation_error_base(&s->R1, &fk->base_T_tcp.R, &e_o);
    *e_ori = kin_v3_norm(&e_o);
}

void lin_start(lin_state *s, const ctl_params *p, const ctl_joint_state *js,
               const lin_cmd *cmd)
{
    /* a new motion decides its escape afresh; lin_set (in place) keeps it */
    kin_adjoint_state_init(&s->adj);
    s->adj_kind = -1;
    lin_set(s, p, js, cmd, 0.0);
}

void lin_set(lin_state *s, const ctl_params *p, const ctl_joint_state *js,
             const lin_cmd *cmd, double t)
{
    pa10_fk fk;
    if (pa10_fk_compute(&p->kin, js->q, &fk) == KIN_OK)
        plan(s, p, &fk.base_T_tcp, &cmd->target, t);
    else /* not finite: a safety fault; plan a standstill at the target */
        plan(s, p, &cmd->target, &cmd->target, t);
}

int lin_step(lin_state *s, const ctl_params *p, const ctl_joint_state *js, double t,
             double qd_cmd[CTL_NJ], int *done)
{
    *done = 0;
    memset(qd_cmd, 0, CTL_NJ * sizeof qd_cmd[0]);
    pa10_fk fk;
    if (!isfinite(t) || pa10_fk_compute(&p->kin, js->q, &fk) != KIN_OK)
        return CTL_E_NOT_FINITE;
    if (!s->active)
        return CTL_OK;
    const double tau = t - s->t_plan;
    kin_vec6 qd;
    int rc = law(s, p, &fk, tau, p->dt, &s->adj, &s->adj_kind, &qd);
    if (rc != CTL_OK)
        return rc;
    memcpy(qd_cmd, qd.v, CTL_NJ * sizeof qd_cmd[0]);
    double e_pos, e_ori;
    target_error(s, &fk, &e_pos, &e_ori);
    s->done = tau >= s->T && e_pos < p->lin_tol_pos && e_ori < p->lin_tol_ori;
    *done = s->done;
    return CTL_OK;
}

/* ---- the check ---------------------------------------------------------- */

static int check_rotation(const kin_mat3 *R, char *why, size_t why_len)
{
    double worst = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double d = 0.0;
            for (int k = 0; k < 3; k++)
                d += R->m[k][i] * R->m[k][j];
            d -= (i == j) ? 1.0 : 0.0;
            if (fabs(d) > worst)
                worst = fabs(d);
        }
    double det = kin_m3_det(R);
    if (worst > 1e-6 || fabs(det - 1.0) > 1e-6)
        return ctl_reject(why, why_len, CTL_E_NOT_ROTATION,
                          "LIN: target is not a rotation (|R^T R - I| = %.2e, det = %.6f)",
                          worst, det);
    return CTL_OK;
}

static int check_workspace(const ctl_params *p, const kin_pose *T, char *why, size_t why_len)
{
    if (T->p.v[2] < p->ws_floor_z)
        return ctl_reject(why, why_len, CTL_E_WORKSPACE,
                          "LIN: target z = %.4f m below the floor %.4f m", T->p.v[2],
                          p->ws_floor_z);
    /* Wrist centre of the target: flange = TCP * inv(ee_T_tcp), then l6
     * back along the flange's z axis (the W3 axis). */
    const kin_pose *et = &p->kin.ee_T_tcp;
    kin_mat3 R_ee;
    kin_m3_mul_nt(&T->R, &et->R, &R_ee);
    kin_vec3 off, p_ee, p_wc;
    kin_m3_mul_v(&R_ee, &et->p, &off);
    kin_v3_sub(&T->p, &off, &p_ee);
    for (int i = 0; i < 3; i++)
        p_wc.v[i] = p_ee.v[i] - p->kin.l6 * R_ee.m[i][2];
    kin_vec3 sh = { { 0.0, 0.0, p->kin.l1 } }, d;
    kin_v3_sub(&p_wc, &sh, &d);
    double r = kin_v3_norm(&d), rmax = p->kin.l2 + p->kin.l3 - p->ws_margin;
    if (r > rmax)
        return ctl_reject(why, why_len, CTL_E_WORKSPACE,
                          "LIN: wrist centre %.4f m from the shoulder, reach is %.4f m", r, rmax);
    return CTL_OK;
}

/* Simulates the controller on an ideal arm along the whole line. */
static int check_path(const ctl_params *p, const ctl_joint_state *js, const kin_pose *target,
                      double *T_out, char *why, size_t why_len)
{
    pa10_fk fk;
    if (pa10_fk_compute(&p->kin, js->q, &fk) != KIN_OK)
        return ctl_reject(why, why_len, CTL_E_NOT_FINITE, "LIN: measured joint state is not finite");
    lin_state s;
    lin_init(&s);
    plan(&s, p, &fk.base_T_tcp, target, 0.0);
    *T_out = s.T;

    int n = p->lin_check_samples;
    double steps = ceil(s.T / p->dt);
    if (steps > n)
        n = (int)steps;
    const double h = (s.T > 0.0) ? s.T / n : p->dt;

    double q[CTL_NJ], qd_prev[CTL_NJ] = { 0 };
    memcpy(q, js->q, sizeof q);
    for (int k = 0; k < n; k++) {
        const double tau = k * h;
        if (pa10_fk_compute(&p->kin, q, &fk) != KIN_OK)
            return ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                              "LIN: path diverges at sample %d of %d", k, n);
        kin_vec6 qd;
        if (law(&s, p, &fk, tau, h, &s.adj, NULL, &qd) != CTL_OK)
            return ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                              "LIN: inverse kinematics failed at sample %d of %d (t = %.3f s)",
                              k, n, tau);
        for (int i = 0; i < CTL_NJ; i++) {
            const char *nm = ctl_joint_name(i);
            if (fabs(qd.v[i]) > p->qd_max[i])
                return ctl_reject(why, why_len, CTL_E_VEL_LIMIT,
                                  "LIN: joint %s needs %.2f deg/s > %.2f deg/s at sample %d "
                                  "of %d (t = %.3f s of %.3f s)",
                                  nm, qd.v[i] / CTL_DEG, p->qd_max[i] / CTL_DEG, k, n, tau, s.T);
            /* from the second sample on: the first difference is the start
             * from rest, which the safety layer's ramp owns */
            if (k > 0 && fabs(qd.v[i] - qd_prev[i]) > p->qdd_max[i] * h * (1.0 + 1e-9))
                return ctl_reject(why, why_len, CTL_E_ACC_LIMIT,
                                  "LIN: joint %s needs %.1f deg/s^2 > %.1f deg/s^2 at sample %d "
                                  "of %d (t = %.3f s of %.3f s)",
                                  nm, fabs(qd.v[i] - qd_prev[i]) / h / CTL_DEG,
                                  p->qdd_max[i] / CTL_DEG, k, n, tau, s.T);
            qd_prev[i] = qd.v[i];
            q[i] += qd.v[i] * h;
            const double lo = p->q_min[i] + p->q_margin, hi = p->q_max[i] - p->q_margin;
            if (q[i] > hi || q[i] < lo)
                return ctl_reject(why, why_len, CTL_E_PATH_LIMIT,
                                  "LIN: joint %s would reach %.2f deg, outside [%.2f, %.2f] deg, "
                                  "at sample %d of %d (t = %.3f s of %.3f s)",
                                  nm, q[i] / CTL_DEG, lo / CTL_DEG, hi / CTL_DEG, k + 1, n,
                                  tau + h, s.T);
        }
    }
    if (pa10_fk_compute(&p->kin, q, &fk) != KIN_OK)
        return ctl_reject(why, why_len, CTL_E_UNREACHABLE, "LIN: path diverges");
    double e_pos, e_ori;
    target_error(&s, &fk, &e_pos, &e_ori);
    if (e_pos > p->lin_check_tol_pos || e_ori > p->lin_check_tol_ori)
        return ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                          "LIN: path cannot be followed: final error %.2f mm, %.3f deg "
                          "(tolerance %.2f mm, %.3f deg)",
                          e_pos * 1e3, e_ori / CTL_DEG, p->lin_check_tol_pos * 1e3,
                          p->lin_check_tol_ori / CTL_DEG);
    return CTL_OK;
}

int lin_check(const ctl_params *p, const ctl_joint_state *js, const kin_pose *target,
              lin_cmd *cmd, char *why, size_t why_len)
{
    if (!p || !js || !target || !cmd)
        return ctl_reject(why, why_len, CTL_E_INVAL, "LIN: missing argument");
    if (!ctl_finite(target->p.v, 3) || !ctl_finite(&target->R.m[0][0], 9))
        return ctl_reject(why, why_len, CTL_E_NOT_FINITE, "LIN: target is not finite");
    if (!ctl_finite(js->q, CTL_NJ))
        return ctl_reject(why, why_len, CTL_E_NOT_FINITE, "LIN: measured joint state is not finite");
    int rc = check_rotation(&target->R, why, why_len);
    if (rc != CTL_OK)
        return rc;
    rc = check_workspace(p, target, why, why_len);
    if (rc != CTL_OK)
        return rc;
    double T = 0.0;
    rc = check_path(p, js, target, &T, why, why_len);
    if (rc != CTL_OK)
        return rc;
    cmd->target = *target;
    cmd->T = T;
    return CTL_OK;
}

int lin_check_rpy(const ctl_params *p, const ctl_joint_state *js, const double pos[3],
                  double roll, double pitch, double yaw, lin_cmd *cmd, char *why,
                  size_t why_len)
{
    if (!pos)
        return ctl_reject(why, why_len, CTL_E_INVAL, "LIN: missing argument");
    if (!isfinite(roll) || !isfinite(pitch) || !isfinite(yaw))
        return ctl_reject(why, why_len, CTL_E_NOT_FINITE, "LIN: roll-pitch-yaw is not finite");
    kin_pose T;
    kin_rpy_to_rot(roll, pitch, yaw, &T.R);
    for (int i = 0; i < 3; i++)
        T.p.v[i] = pos[i];
    return lin_check(p, js, &T, cmd, why, why_len);
}
