/*
 * lin.c - straight-line Cartesian trajectory, quaternion feedback and the
 * path check (thesis 4.5.4). See lin.h.
 */
#include "control/lin.h"

#include "core/command.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* the command carries the table from the CPM to the cycle */
_Static_assert(CMD_LIN_KNOTS == LIN_KNOTS, "LIN_KNOTS and CMD_LIN_KNOTS differ");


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
                 const kin_pose *target, const lin_cmd *cmd, double t)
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
    s->T_plan = s->T;
    s->n_rate = 0;
    if (cmd && cmd->n_rate == LIN_KNOTS) {
        int ok = 1;
        for (int k = 0; k < LIN_KNOTS; k++)
            ok &= cmd->rate[k] >= LIN_RATE_MIN && cmd->rate[k] <= 1.0;
        if (ok) { /* a table out of range (not from lin_check) is ignored */
            memcpy(s->rate, cmd->rate, sizeof s->rate);
            s->n_rate = LIN_KNOTS;
            if (cmd->T > s->T)
                s->T_plan = cmd->T;
        }
    }
    s->t_plan = t;
    s->t_last = t;
    s->lag = 0.0;
    s->r_last = 1.0;
    s->active = 1;
    s->done = 0;
}

/* The time law's override r(s) (lin.h): the table, linear between knots. */
static double rate_at(const lin_state *s, double sv)
{
    if (s->n_rate != LIN_KNOTS)
        return 1.0;
    const double x = sv * (LIN_KNOTS - 1);
    if (!(x > 0.0))
        return s->rate[0];
    if (x >= LIN_KNOTS - 1)
        return s->rate[LIN_KNOTS - 1];
    const int k = (int)x;
    const double f = x - k;
    return s->rate[k] + f * (s->rate[k + 1] - s->rate[k]);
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
    const double tv = tau - s->lag; /* the virtual plan time */
    double sv = profile(s->T, tv, &sdot);
    sdot *= rate_at(s, sv);
    ref_at(s, sv, &ref->p, &ref->R);
    for (int i = 0; i < 3; i++) {
        twist->v[i] = sdot * (s->p1.v[i] - s->p0.v[i]);
        twist->v[i + 3] = sdot * s->theta * s->axis.v[i];
    }
}

/* LIN's speed of the self-motion (6.65): the adjoint's direction (W1 and
 * W3 only, toward q4*) at the adjoint's speed k_lim |x| of the NOMINAL rate
 * (|x| / r: a line slowed by the time law does not slow its self-motion),
 * at most 0.8 qd_max, changed by at most qdd_self h from the last command's
 * W1 speed (a continuous start, also when W1 turned the other way just
 * before), and braked to land on q4* (kin_brake_speed, as the adjoint
 * does). The TCP stands at every speed of it, so the scaling keeps the
 * line. */
static void self_motion_speed(const lin_state *s, const ctl_params *p, const pa10_fk *fk,
                              const kin_adjoint_state *adj, double h, double r, kin_vec6 *qd)
{
    const double w4 = qd->v[3];
    if (w4 == 0.0 || !adj || !adj->held)
        return;
    const double dir = w4 > 0.0 ? 1.0 : -1.0;
    /* type B begins eps_type_b (in W1's angle, at least) before q4*:
     * brake for that point, so W1 stands when type B takes over */
    kin_adjoint_params ap0;
    ctl_adjoint_loop_params(p, p->adj_wrist_band, p->adj_type_b_tol, p->adj_a_self, &ap0);
    double remaining = fabs(adj->q4_target - fk->q[3]) - ap0.eps_type_b;
    if (remaining < 0.0)
        remaining = 0.0;
    const kin_adjoint_params ap = ap0;
    double vmax = p->qd_max[3] < p->qd_max[5] ? p->qd_max[3] : p->qd_max[5];
    /* W3 turns at |qd6| = |qd4| / |c5|, about the same as W1 */
    const double c5 = fabs(fk->c[4]) > 0.5 ? fabs(fk->c[4]) : 0.5;
    /* the adjoint's own speed k_lim |x| at the nominal rate (the feed-
     * forward dominates |x|): a slowed line does not slow the self-motion */
    double w = fabs(w4) / (r > LIN_RATE_MIN ? r : LIN_RATE_MIN);
    if (LIN_PLAN_VEL * vmax * c5 < w)
        w = LIN_PLAN_VEL * vmax * c5;
    const double a = ap.qdd_self > 0.0 ? ap.qdd_self : p->qdd_max[3];
    const double wb = kin_brake_speed(remaining, a, h);
    if (wb < w)
        w = wb;
    if (remaining / h < w)
        w = remaining / h;
    const double w_prev = dir * s->qd_prev[3]; /* signed along the self-motion */
    if (w_prev + a * h < w)
        w = w_prev + a * h;
    const double f = w / fabs(w4);
    for (int i = 0; i < CTL_NJ; i++)
        qd->v[i] *= f;
}

/* ctl_ik_step with LIN's own wrist band: the adjoint's self-motion (6.65)
 * is an exact null motion only at s5 = 0; at |s5| = band it turns the TCP
 * by band times W1's turn. LIN has no hand pushing the wrist, so it can
 * wait closer to the singularity than the guidance (the time law slows
 * the approach): min(adj_wrist_band, LIN_WRIST_BAND). */
static int ik(const ctl_params *p, const pa10_fk *fk, const kin_vec6 *x, kin_vec6 *qd,
              kin_adjoint_state *adj, kin_adjoint_info *ai)
{
    if (p->ik_lin != CTL_IK_ADJOINT)
        return ctl_ik_step(p, p->ik_lin, fk, x, qd, adj, ai);
    kin_adjoint_params ap;
    const double band = p->adj_wrist_band < LIN_WRIST_BAND ? p->adj_wrist_band : LIN_WRIST_BAND;
    ctl_adjoint_loop_params(p, band, p->adj_type_b_tol, p->adj_a_self, &ap);
    /* (6.52) bounds ||qdot|| by k_lim |x| (7.9 rad per m of the command):
     * for the guidance a bound relative to the hand's push, but along a
     * planned line it makes the TCP crawl behind its reference where the
     * wrist must turn fast (near W2 = 0 a line needs up to ~300 rad of W1
     * per m), however slow the time law makes the reference. The time law
     * keeps every joint within LIN_PLAN_VEL qd_max there; (6.52) stays as
     * a backstop at the larger of k_lim |x| and what W1 and W3 together
     * may do at that fraction of their limits, LIN_PLAN_VEL sqrt(2)
     * min(qd_max W1, W3) (the direction kept: the TCP lags, on the line). */
    {
        const double v = kin_v6_norm(x);
        const double ww = p->qd_max[3] < p->qd_max[5] ? p->qd_max[3] : p->qd_max[5];
        const double qn = LIN_PLAN_VEL * sqrt(2.0) * ww;
        if (v > 0.0 && ap.v_max > 0.0 && qn > ap.qdot_max / ap.v_max * v) {
            ap.qdot_max = qn;
            ap.v_max = v;
        }
    }
    return pa10_ik_adjoint_step(&p->kin, fk, PA10_POINT_TCP, &ap, x, qd, ai, adj) == KIN_OK
               ? CTL_OK
               : CTL_E_KIN;
}

/* The command changes by at most qdd_max h per joint from the last one:
 * the change is scaled as a whole (its direction kept). Inside the wrist's
 * band the adjoint switches between its cases (regular, type A, type B),
 * and each switch is a step of W1/W3 or W2 proportional to the speed; the
 * scaled step is what the arm can do, and the feedback takes up the rest
 * in the next cycles. The path check bounds what this costs (lin.h). */
static void limit_acceleration(const lin_state *s, const ctl_params *p, double h, kin_vec6 *qd)
{
    double c = 1.0;
    for (int i = 0; i < CTL_NJ; i++) {
        const double d = fabs(qd->v[i] - s->qd_prev[i]);
        /* a hair inside, so that rounding never trips the safety layer's
         * exact comparison of the same limit */
        const double lim = p->qdd_max[i] * h * (1.0 - 1e-9);
        if (d * c > lim)
            c = lim / d;
    }
    if (c < 1.0)
        for (int i = 0; i < CTL_NJ; i++)
            qd->v[i] = s->qd_prev[i] + c * (qd->v[i] - s->qd_prev[i]);
}

/* The control law at plan time tau with a command held for h: the twist
 * (lin.h) and the joint velocities. adj: the adjoint's memory (the cycle's
 * s->adj, or the path check's own); its case goes to *adj_kind. */
static int law(const lin_state *s, const ctl_params *p, const pa10_fk *fk, double tau,
               double h, kin_adjoint_state *adj, int *adj_kind, kin_vec6 *qd, double *rate)
{
    /* tau is the virtual plan time: it advances by r(s) per unit of real
     * time, so the reference moves along the cubic at r times its speed */
    double s_now = profile(s->T, tau, NULL);
    const double r = rate_at(s, s_now);
    *rate = r;
    double s_next = profile(s->T, tau + h * r, NULL);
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
    const kin_adjoint_state adj_before = *adj;
    int rc = ik(p, fk, &x, qd, adj, &ai);
    int kind = p->ik_lin == CTL_IK_ADJOINT ? (int)ai.kind : -1;
    if (rc == CTL_OK && kind == ADJ_TYPE_A && ds > 0.0) {
        /* The self-motion aims at q4*, where the wrist's task becomes type B
         * (6.58). At |s5| > 0 inside the band it turns the TCP a little,
         * the orientation feedback then turns the task and moves q4*, which
         * the faster self-motion below would chase. So the self-motion is
         * planned from the line's own direction (the feed-forward alone):
         * q4* stays where the line puts it, and the feedback resumes as
         * soon as the wrist is of type B. */
        kin_vec6 xf;
        for (int i = 0; i < 3; i++) {
            xf.v[i] = ds * (s->p1.v[i] - s->p0.v[i]);
            xf.v[i + 3] = ds * s->theta * s->axis.v[i];
        }
        *adj = adj_before;
        rc = ik(p, fk, &xf, qd, adj, &ai);
        kind = (int)ai.kind;
    }
    if (rc == CTL_OK && adj_kind)
        *adj_kind = kind;
    /* The adjoint's self-motion (6.65) turns W1 and W3 with the TCP
     * standing: the reference waits for it (it advances by 0), so the
     * feedback does not wind up meanwhile; the self-motion's speed is that
     * of the feed-forward, k_lim |x| (6.54), i.e. r times the nominal. */
    if (rc == CTL_OK && kind == ADJ_TYPE_A) {
        self_motion_speed(s, p, fk, adj, h, r, qd);
        *rate = 0.0;
    }
    if (rc == CTL_OK)
        limit_acceleration(s, p, h, qd);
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
    memset(s->qd_prev, 0, sizeof s->qd_prev); /* from rest (the hold sub-state) */
    lin_set(s, p, js, cmd, 0.0);
}

void lin_set(lin_state *s, const ctl_params *p, const ctl_joint_state *js,
             const lin_cmd *cmd, double t)
{
    pa10_fk fk;
    if (pa10_fk_compute(&p->kin, js->q, &fk) == KIN_OK)
        plan(s, p, &fk.base_T_tcp, &cmd->target, cmd, t);
    else /* not finite: a safety fault; plan a standstill at the target */
        plan(s, p, &cmd->target, &cmd->target, NULL, t);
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
    /* the virtual plan time: real time minus what the rates below 1 held
     * back (exactly t - t_plan while r = 1) */
    if (t > s->t_last) {
        s->lag += (t - s->t_last) * (1.0 - s->r_last);
        s->t_last = t;
    }
    const double tau = t - s->t_plan - s->lag;
    kin_vec6 qd;
    int rc = law(s, p, &fk, tau, p->dt, &s->adj, &s->adj_kind, &qd, &s->r_last);
    if (rc != CTL_OK)
        return rc;
    memcpy(qd_cmd, qd.v, CTL_NJ * sizeof qd_cmd[0]);
    memcpy(s->qd_prev, qd.v, sizeof s->qd_prev);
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

/* One simulation's verdict: where it failed (reference path position sv)
 * and the closest approach to the arm's other singularities on the way. */
typedef struct {
    int rc;             /* CTL_OK or the CTL_E_* of the first violation */
    double sv;          /* reference path position s of the violation */
    double T;           /* real time until the reference reached the end [s] */
    double min_shoulder, min_arm; /* [m], [rad] along the simulated path */
    double max_off, max_ori;      /* off the line [m], off the slerp [rad] */
    int deviates;       /* the violation is a deviation (slowing may help) */
    double need;        /* the factor the rate there should take (speed limit) */
} sim_result;

/* Simulates the controller on an ideal arm along the whole line with the
 * rate table in s (plan() done), steps of h; the first violation ends it,
 * its reason in why. */
static void simulate(const lin_state *s0, const ctl_params *p, const ctl_joint_state *js,
                     double h, sim_result *res, char *why, size_t why_len)
{
    lin_state s = *s0; /* its own adjoint memory, from the reset state */
    kin_adjoint_state_init(&s.adj);
    pa10_fk fk;
    pa10_singularity sg;
    double q[CTL_NJ], qd_prev[CTL_NJ] = { 0 };
    memcpy(q, js->q, sizeof q);
    res->rc = CTL_OK;
    res->sv = 0.0;
    res->T = 0.0;
    res->min_shoulder = INFINITY;
    res->min_arm = INFINITY;
    res->max_off = 0.0;
    res->max_ori = 0.0;
    res->deviates = 0;
    res->need = 0.7;
    /* the slowest reference the table allows, with room for rounding */
    /* (and the self-motions: W1 turns at most pi in all) */
    const double t_max = (s.T > 0.0 ? s.T / LIN_RATE_MIN : 0.0) + 2.0 * h +
                         2.0 * M_PI / p->qd_max[3] + 2.0;
    const long n_max = (long)ceil(t_max / h) + 2;
    double tau = 0.0, t = 0.0, lag = 0.0;
    long k = 0;
    for (; tau < s.T && k < n_max; k++) {
        if (pa10_fk_compute(&p->kin, q, &fk) != KIN_OK) {
            res->rc = ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                                 "LIN: path diverges at t = %.3f s", t);
            return;
        }
        pa10_singularities(&p->kin, &fk, &sg);
        if (sg.dist_shoulder < res->min_shoulder)
            res->min_shoulder = sg.dist_shoulder;
        if (sg.dist_arm < res->min_arm)
            res->min_arm = sg.dist_arm;
        const double sv = profile(s.T, tau, NULL);
        res->sv = sv;
        /* off the line and off the slerp (the lag along the line is the
         * time law's, not a deviation) */
        {
            kin_vec3 d, p_ref, e_o;
            kin_mat3 R_ref;
            kin_v3_sub(&fk.base_T_tcp.p, &s.p0, &d);
            double along = 0.0;
            if (s.L > 0.0)
                for (int i = 0; i < 3; i++)
                    along += d.v[i] * (s.p1.v[i] - s.p0.v[i]) / s.L;
            double off2 = 0.0;
            for (int i = 0; i < 3; i++) {
                const double o = d.v[i] - (s.L > 0.0 ? along * (s.p1.v[i] - s.p0.v[i]) / s.L : 0.0);
                off2 += o * o;
            }
            ref_at(&s, sv, &p_ref, &R_ref);
            kin_orientation_error_base(&R_ref, &fk.base_T_tcp.R, &e_o);
            const double off = sqrt(off2), eo = kin_v3_norm(&e_o);
            if (off > res->max_off)
                res->max_off = off;
            if (eo > res->max_ori)
                res->max_ori = eo;
            if (off > LIN_DEV_POS || eo > LIN_DEV_ORI) {
                res->rc = ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                                     "LIN: the TCP would leave the line by %.3f mm, %.3f deg "
                                     "(at most %.3f mm, %.3f deg) at s = %.3f (t = %.3f s)",
                                     off * 1e3, eo / CTL_DEG, LIN_DEV_POS * 1e3,
                                     LIN_DEV_ORI / CTL_DEG, sv, t);
                res->deviates = 1;
                return;
            }
        }
        kin_vec6 qd;
        double r;
        if (law(&s, p, &fk, tau, h, &s.adj, NULL, &qd, &r) != CTL_OK) {
            res->rc = ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                                 "LIN: inverse kinematics failed at t = %.3f s (s = %.3f)", t,
                                 sv);
            return;
        }
        for (int i = 0; i < CTL_NJ; i++) {
            const char *nm = ctl_joint_name(i);
            if (fabs(qd.v[i]) > p->qd_max[i]) {
                res->need = 0.95 * p->qd_max[i] / fabs(qd.v[i]);
                res->rc = ctl_reject(why, why_len, CTL_E_VEL_LIMIT,
                                     "LIN: joint %s needs %.2f deg/s > %.2f deg/s at s = %.3f "
                                     "of the line (t = %.3f s, rate %.2f)",
                                     nm, qd.v[i] / CTL_DEG, p->qd_max[i] / CTL_DEG, sv, t, r);
                return;
            }
            /* from the second sample on: the first difference is the start
             * from rest, which the safety layer's ramp owns */
            const double acc_lim = p->qdd_max[i] * h * (1.0 + 1e-9);
            if (k > 0 && fabs(qd.v[i] - qd_prev[i]) > acc_lim) {
                res->rc = ctl_reject(why, why_len, CTL_E_ACC_LIMIT,
                                     "LIN: joint %s needs %.1f deg/s^2 > %.1f deg/s^2 at s = %.3f "
                                     "of the line (t = %.3f s, rate %.2f)",
                                     nm, fabs(qd.v[i] - qd_prev[i]) / h / CTL_DEG,
                                     p->qdd_max[i] / CTL_DEG, sv, t, r);
                return;
            }
            qd_prev[i] = qd.v[i];
            q[i] += qd.v[i] * h;
            const double lo = p->q_min[i] + p->q_margin, hi = p->q_max[i] - p->q_margin;
            if (q[i] > hi || q[i] < lo) {
                res->rc = ctl_reject(why, why_len, CTL_E_PATH_LIMIT,
                                     "LIN: joint %s would reach %.2f deg, outside [%.2f, %.2f] "
                                     "deg, at s = %.3f of the line (t = %.3f s)",
                                     nm, q[i] / CTL_DEG, lo / CTL_DEG, hi / CTL_DEG, sv, t + h);
                return;
            }
        }
        memcpy(s.qd_prev, qd.v, sizeof s.qd_prev);
        tau += h * r;
        lag += h * (1.0 - r);
        t += h;
    }
    /* the planned duration as the cycle counts it: the cubic's plus what
     * the rates held back (exactly s.T when r = 1 throughout) */
    res->T = s.T + lag;
    if (pa10_fk_compute(&p->kin, q, &fk) != KIN_OK) {
        res->rc = ctl_reject(why, why_len, CTL_E_UNREACHABLE, "LIN: path diverges");
        return;
    }
    double e_pos, e_ori;
    target_error(&s, &fk, &e_pos, &e_ori);
    res->sv = 1.0;
    if (tau < s.T || e_pos > p->lin_check_tol_pos || e_ori > p->lin_check_tol_ori)
        res->rc = ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                             "LIN: path cannot be followed: final error %.2f mm, %.3f deg "
                             "(tolerance %.2f mm, %.3f deg)",
                             e_pos * 1e3, e_ori / CTL_DEG, p->lin_check_tol_pos * 1e3,
                             p->lin_check_tol_ori / CTL_DEG);
}

/* Lowers the rate table around path position sv: the knots next to it by
 * the factor need (clipped to [0.1, 0.7]; a speed limit says how much it
 * needs), the next ones about half as much, two more by 10 % (the
 * reference slows before it and speeds up after it gradually), never below
 * LIN_RATE_MIN. Returns 0 if the knots next to sv were already at the
 * floor. */
static int lower_rate(lin_state *s, double sv, double need)
{
    const double x = sv * (LIN_KNOTS - 1);
    int lowered = 0;
    if (!(need < 0.7))
        need = 0.7;
    if (need < 0.1)
        need = 0.1;
    for (int k = 0; k < LIN_KNOTS; k++) {
        const double d = fabs(k - x);
        const double f = d <= 1.0 ? need : d <= 2.0 ? 0.5 * (1.0 + need) * 0.9
                       : d <= 4.0 ? 0.9 : 1.0;
        if (f == 1.0)
            continue;
        double r = s->rate[k] * f;
        if (r < LIN_RATE_MIN)
            r = LIN_RATE_MIN;
        if (d <= 1.0 && r < s->rate[k])
            lowered = 1;
        s->rate[k] = r;
    }
    return lowered;
}

/* ---- the time law's plan: a time-optimal rate along s ------------------ */

/* s of the cubic -> its u = tau / T (the inverse of 3 u^2 - 2 u^3). */
static double cubic_u(double sv)
{
    if (!(sv > 0.0))
        return 0.0;
    if (sv >= 1.0)
        return 1.0;
    return 0.5 - sin(asin(1.0 - 2.0 * sv) / 3.0);
}

/* The path's geometry, what the plan needs: per bin of s, the joints'
 * path derivative dq/ds (the mean over the bin, signed and absolute),
 * measured by running the law along the whole line on an ideal arm with
 * nothing limited (the joints' speed and acceleration, the adjoint's
 * restriction (6.52)): the joint path the line takes, which does not
 * depend on the speed. The self-motion's cycles (type A, the TCP
 * standing) are left out: their time is the self-motion's own (lin.h).
 * Also the closest approach to the shoulder and elbow singularities.
 * Returns CTL_OK, or CTL_E_UNREACHABLE / CTL_E_PATH_LIMIT (in why) if even
 * the unlimited law cannot follow the line. */
#define LIN_BINS (4 * (LIN_KNOTS - 1))
typedef struct {
    double g[LIN_BINS][CTL_NJ];  /* sum |dq_i| in the bin [rad] */
    double gs[LIN_BINS][CTL_NJ]; /* sum dq_i in the bin [rad] */
    double ds[LIN_BINS];         /* the progress s made in the bin */
    double min_shoulder, min_arm;
    double self_s;               /* time of the self-motion's cycles [s] */
} lin_geometry;

static int path_geometry(const lin_state *s0, const ctl_params *p, const ctl_joint_state *js,
                         double h, lin_geometry *g, char *why, size_t why_len)
{
    ctl_params pg = *p; /* nothing limited but the self-motion's speed */
    pg.adj.qdot_max = 1e9;
    for (int i = 0; i < CTL_NJ; i++)
        pg.qdd_max[i] = 1e9;
    lin_state s = *s0;
    s.n_rate = 0; /* r = 1 */
    kin_adjoint_state_init(&s.adj);
    memset(g, 0, sizeof *g);
    g->min_shoulder = INFINITY;
    g->min_arm = INFINITY;
    double q[CTL_NJ];
    memcpy(q, js->q, sizeof q);
    const double n_max = (s.T + 2.0 * M_PI / (0.5 * p->qd_max[3]) + 4.0) / h + 2.0;
    double tau = 0.0, s_act = 0.0;
    pa10_fk fk;
    pa10_singularity sg;
    for (long k = 0; tau < s.T && k < (long)n_max; k++) {
        if (pa10_fk_compute(&p->kin, q, &fk) != KIN_OK)
            return ctl_reject(why, why_len, CTL_E_UNREACHABLE, "LIN: path diverges");
        pa10_singularities(&p->kin, &fk, &sg);
        if (sg.dist_shoulder < g->min_shoulder)
            g->min_shoulder = sg.dist_shoulder;
        if (sg.dist_arm < g->min_arm)
            g->min_arm = sg.dist_arm;
        kin_vec6 qd;
        double r;
        if (law(&s, &pg, &fk, tau, h, &s.adj, NULL, &qd, &r) != CTL_OK)
            return ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                              "LIN: inverse kinematics failed at s = %.3f", s_act);
        for (int i = 0; i < CTL_NJ; i++) {
            q[i] += qd.v[i] * h;
            const double lo = p->q_min[i] + p->q_margin, hi = p->q_max[i] - p->q_margin;
            if (q[i] > hi || q[i] < lo)
                return ctl_reject(why, why_len, CTL_E_PATH_LIMIT,
                                  "LIN: joint %s would reach %.2f deg, outside [%.2f, %.2f] "
                                  "deg, at s = %.3f of the line",
                                  ctl_joint_name(i), q[i] / CTL_DEG, lo / CTL_DEG, hi / CTL_DEG,
                                  s_act);
        }
        memcpy(s.qd_prev, qd.v, sizeof s.qd_prev);
        /* the TCP's progress along the line after the step */
        double s_new = s_act;
        if (pa10_fk_compute(&p->kin, q, &fk) == KIN_OK && s.L > 0.0) {
            kin_vec3 d;
            kin_v3_sub(&fk.base_T_tcp.p, &s.p0, &d);
            double along = 0.0;
            for (int i = 0; i < 3; i++)
                along += d.v[i] * (s.p1.v[i] - s.p0.v[i]) / s.L;
            s_new = along / s.L;
        } else if (s.L == 0.0) {
            s_new = profile(s.T, tau + h * r, NULL);
        }
        if (r == 0.0) {
            g->self_s += h;
        } else {
            const double sm = 0.5 * (s_act + s_new);
            int b = (int)floor(sm * LIN_BINS);
            b = b < 0 ? 0 : b > LIN_BINS - 1 ? LIN_BINS - 1 : b;
            for (int i = 0; i < CTL_NJ; i++) {
                g->g[b][i] += fabs(qd.v[i]) * h;
                g->gs[b][i] += qd.v[i] * h;
            }
            g->ds[b] += s_new - s_act;
        }
        s_act = s_new;
        tau += h * r;
    }
    return CTL_OK;
}


/* The rate table from the geometry: the time-optimal path speed sdot(s)
 * within the joints' limits (a forward-backward pass over the bins in
 * u = sdot^2, as in TOPP by numerical integration [Pham 2014]):
 *     |dq_i/ds| sdot              <= LIN_PLAN_VEL qd_max_i
 *     |d2q_i/ds2| sdot^2          <= LIN_PLAN_ACC qdd_max_i
 *     |dq_i/ds| |sddot|           <= LIN_PLAN_ACC qdd_max_i
 * then r(s) = min(1, sdot(s) / sdot_nom(s)) (sdot_nom the cubic's), each
 * knot the least r over its two neighbouring intervals (so the linear
 * interpolation in between stays below it), never below LIN_RATE_MIN. */
static void plan_rate(const lin_state *s, const ctl_params *p, const lin_geometry *g,
                      double rate[LIN_KNOTS])
{
    const double dsb = 1.0 / LIN_BINS;
    double slope[LIN_BINS][CTL_NJ], sgn[LIN_BINS][CTL_NJ];
    for (int b = 0; b < LIN_BINS; b++) {
        /* a bin the TCP (nearly) did not pass: its neighbour's or none */
        const double ds = g->ds[b] > 0.05 * dsb ? g->ds[b] : 0.0;
        for (int i = 0; i < CTL_NJ; i++) {
            slope[b][i] = ds > 0.0 ? g->g[b][i] / ds : (b > 0 ? slope[b - 1][i] : 0.0);
            sgn[b][i] = ds > 0.0 ? g->gs[b][i] / ds : (b > 0 ? sgn[b - 1][i] : 0.0);
        }
    }
    double V[LIN_BINS + 1], A[LIN_BINS];
    for (int b = 0; b < LIN_BINS; b++) {
        double v2 = INFINITY, a = INFINITY;
        for (int i = 0; i < CTL_NJ; i++) {
            /* the bin and its neighbours: the peak lies in one of them */
            double d1 = slope[b][i];
            if (b > 0 && slope[b - 1][i] > d1)
                d1 = slope[b - 1][i];
            if (b + 1 < LIN_BINS && slope[b + 1][i] > d1)
                d1 = slope[b + 1][i];
            const int b0 = b > 0 ? b - 1 : b, b1 = b + 1 < LIN_BINS ? b + 1 : b;
            const double d2 = b1 > b0 ? fabs(sgn[b1][i] - sgn[b0][i]) / ((b1 - b0) * dsb) : 0.0;
            if (d1 > 0.0) {
                const double vl = LIN_PLAN_VEL * p->qd_max[i] / d1;
                if (vl * vl < v2)
                    v2 = vl * vl;
                if (LIN_PLAN_ACC * p->qdd_max[i] / d1 < a)
                    a = LIN_PLAN_ACC * p->qdd_max[i] / d1;
            }
            if (d2 > 0.0 && LIN_PLAN_ACC * p->qdd_max[i] / d2 < v2)
                v2 = LIN_PLAN_ACC * p->qdd_max[i] / d2;
        }
        V[b] = v2;
        A[b] = a;
    }
    /* u at the bin edges: an edge has the smaller limit of its two bins */
    double u[LIN_BINS + 1];
    for (int e = 0; e <= LIN_BINS; e++) {
        double v2 = e < LIN_BINS ? V[e] : V[LIN_BINS - 1];
        if (e > 0 && V[e - 1] < v2)
            v2 = V[e - 1];
        u[e] = v2;
    }
    for (int e = LIN_BINS - 1; e >= 0; e--) /* backward: braking */
        if (u[e + 1] + 2.0 * A[e] * dsb < u[e])
            u[e] = u[e + 1] + 2.0 * A[e] * dsb;
    for (int e = 0; e < LIN_BINS; e++) /* forward: accelerating */
        if (u[e] + 2.0 * A[e] * dsb < u[e + 1])
            u[e + 1] = u[e] + 2.0 * A[e] * dsb;
    double re[LIN_BINS + 1];
    for (int e = 0; e <= LIN_BINS; e++) {
        const double uu = cubic_u((double)e / LIN_BINS);
        const double sn = s->T > 0.0 ? 6.0 * uu * (1.0 - uu) / s->T : 0.0;
        double r = 1.0;
        if (sn > 0.0 && isfinite(u[e]) && sqrt(u[e]) < sn)
            r = sqrt(u[e]) / sn;
        re[e] = r;
    }
    /* the knots: r at the knot, then each interval's linear interpolation
     * brought below r at the bin edges inside it (both ends lowered by the
     * same factor), twice over (lowering an end touches its other
     * interval) */
    const int per = LIN_BINS / (LIN_KNOTS - 1);
    for (int k = 0; k < LIN_KNOTS; k++)
        rate[k] = re[k * per];
    for (int pass = 0; pass < 2; pass++)
        for (int k = 0; k + 1 < LIN_KNOTS; k++)
            for (int j = 1; j < per; j++) {
                const double f = (double)j / per;
                const double ri = (1.0 - f) * rate[k] + f * rate[k + 1];
                if (ri > re[k * per + j]) {
                    const double c = re[k * per + j] / ri;
                    rate[k] *= c;
                    rate[k + 1] *= c;
                }
            }
    for (int k = 0; k < LIN_KNOTS; k++)
        if (rate[k] < LIN_RATE_MIN)
            rate[k] = LIN_RATE_MIN;
}

/* The path check: plans the time law (lin.h) from the path's geometry and
 * verifies it by simulation. */
static int check_path(const ctl_params *p, const ctl_joint_state *js, const kin_pose *target,
                      lin_cmd *cmd, char *why, size_t why_len)
{
    pa10_fk fk;
    if (pa10_fk_compute(&p->kin, js->q, &fk) != KIN_OK)
        return ctl_reject(why, why_len, CTL_E_NOT_FINITE, "LIN: measured joint state is not finite");
    lin_state s;
    lin_init(&s);
    plan(&s, p, &fk.base_T_tcp, target, NULL, 0.0);
    s.n_rate = LIN_KNOTS;
    for (int k = 0; k < LIN_KNOTS; k++)
        s.rate[k] = 1.0;

    /* the nominal step: at least lin_check_samples steps over the cubic,
     * never longer than the control period */
    double h = p->dt;
    if (s.T > 0.0 && s.T / p->lin_check_samples < h)
        h = s.T / p->lin_check_samples;

    /* The geometry (at the nominal speed, nothing limited), the shoulder's
     * and elbow's singularities (the adjoint escapes only the wrist's,
     * 6.4.2: a line through them is refused, however slow), then the
     * time-optimal table, verified by a simulation of the law with every
     * limit; where that still fails the knots around it are lowered. */
    sim_result res;
    {
        lin_geometry geo;
        double hg = s.T > 0.0 && s.T / 2000.0 < h ? s.T / 2000.0 : h;
        int rc = path_geometry(&s, p, js, hg, &geo, why, why_len);
        if (geo.min_shoulder < LIN_SING_SHOULDER)
            return ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                              "LIN: the line passes the shoulder singularity (wrist centre "
                              "%.1f mm from the S1 axis)", geo.min_shoulder * 1e3);
        if (geo.min_arm < LIN_SING_ARM)
            return ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                              "LIN: the line passes the elbow singularity (E1 %.2f deg from "
                              "stretched)", geo.min_arm / CTL_DEG);
        /* the joint path does not depend on the speed: a joint that leaves
         * its range on it leaves it at every rate */
        if (rc == CTL_E_PATH_LIMIT)
            return rc;
        if (rc == CTL_OK)
            plan_rate(&s, p, &geo, s.rate);
    }
    for (int it = 0;; it++) {
        simulate(&s, p, js, h, &res, why, why_len);
        if (res.rc == CTL_OK)
            break;
        /* a joint limit on the way or a target the inverse cannot reach
         * do not get better by going slower */
        const int slower = (res.rc == CTL_E_VEL_LIMIT || res.rc == CTL_E_ACC_LIMIT ||
                            res.deviates) && it + 1 < LIN_PLAN_ITER;
        if (!slower || !lower_rate(&s, res.sv, res.need)) {
            /* name the singularity the line runs into, if it does */
            if (res.rc != CTL_E_PATH_LIMIT && res.min_shoulder < LIN_SING_SHOULDER)
                return ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                                  "LIN: the line passes the shoulder singularity (wrist centre "
                                  "%.1f mm from the S1 axis)", res.min_shoulder * 1e3);
            if (res.rc != CTL_E_PATH_LIMIT && res.min_arm < LIN_SING_ARM)
                return ctl_reject(why, why_len, CTL_E_UNREACHABLE,
                                  "LIN: the line passes the elbow singularity (E1 %.2f deg from "
                                  "stretched)", res.min_arm / CTL_DEG);
            return res.rc;
        }
    }
    if (why && why_len > 0)
        why[0] = '\0';
    cmd->T = res.T;
    cmd->n_rate = LIN_KNOTS;
    memcpy(cmd->rate, s.rate, sizeof cmd->rate);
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
    lin_cmd c;
    memset(&c, 0, sizeof c);
    rc = check_path(p, js, target, &c, why, why_len);
    if (rc != CTL_OK)
        return rc;
    c.target = *target;
    *cmd = c;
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
