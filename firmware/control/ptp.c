/*
 * ptp.c - synchronous trapezoidal point-to-point profile and P position loop
 * (thesis 4.5.3). See ptp.h for the profile, the synchronisation and the
 * re-planning rule.
 */
#include "control/ptp.h"

#include <math.h>
#include <string.h>

int ptp_check(const ctl_params *p, const double q[CTL_NJ], const double vmax[CTL_NJ],
              const double amax[CTL_NJ], ptp_cmd *cmd, char *why, size_t why_len)
{
    if (!p || !q || !cmd)
        return ctl_reject(why, why_len, CTL_E_INVAL, "PTP: missing argument");
    if ((vmax == NULL) != (amax == NULL))
        return ctl_reject(why, why_len, CTL_E_INVAL, "PTP: give both vmax and amax, or neither");
    for (int i = 0; i < CTL_NJ; i++) {
        const char *n = ctl_joint_name(i);
        if (!isfinite(q[i]))
            return ctl_reject(why, why_len, CTL_E_NOT_FINITE, "PTP: joint %s target is not finite", n);
        if (vmax && (!isfinite(vmax[i]) || !isfinite(amax[i])))
            return ctl_reject(why, why_len, CTL_E_NOT_FINITE, "PTP: joint %s vmax/amax is not finite", n);
    }
    for (int i = 0; i < CTL_NJ; i++) {
        const double lo = p->q_min[i] + p->q_margin, hi = p->q_max[i] - p->q_margin;
        if (q[i] < lo || q[i] > hi)
            return ctl_reject(why, why_len, CTL_E_JOINT_LIMIT,
                              "PTP: joint %s target %.3f deg outside [%.3f, %.3f] deg",
                              ctl_joint_name(i), q[i] / CTL_DEG, lo / CTL_DEG, hi / CTL_DEG);
    }
    if (vmax) {
        for (int i = 0; i < CTL_NJ; i++) {
            const char *n = ctl_joint_name(i);
            if (!(vmax[i] > 0.0) || vmax[i] > p->qd_max[i])
                return ctl_reject(why, why_len, CTL_E_VEL_LIMIT,
                                  "PTP: joint %s vmax %.3f deg/s not in (0, %.3f] deg/s", n,
                                  vmax[i] / CTL_DEG, p->qd_max[i] / CTL_DEG);
            if (!(amax[i] > 0.0) || amax[i] > p->qdd_max[i])
                return ctl_reject(why, why_len, CTL_E_ACC_LIMIT,
                                  "PTP: joint %s amax %.3f deg/s^2 not in (0, %.3f] deg/s^2", n,
                                  amax[i] / CTL_DEG, p->qdd_max[i] / CTL_DEG);
        }
    }
    memcpy(cmd->q, q, sizeof cmd->q);
    if (vmax) {
        memcpy(cmd->vmax, vmax, sizeof cmd->vmax);
        memcpy(cmd->amax, amax, sizeof cmd->amax);
        cmd->has_limits = 1;
    } else {
        memset(cmd->vmax, 0, sizeof cmd->vmax);
        memset(cmd->amax, 0, sizeof cmd->amax);
        cmd->has_limits = 0;
    }
    return CTL_OK;
}

void ptp_init(ptp_state *s, const ctl_params *p)
{
    memset(s, 0, sizeof *s);
    memcpy(s->vmax, p->ptp_vmax, sizeof s->vmax);
    memcpy(s->amax, p->ptp_amax, sizeof s->amax);
}

static double sgn(double x)
{
    return x < 0.0 ? -1.0 : 1.0;
}

/* Minimal time of a rest-to-rest trapezoid over |d| with limits v, a. */
static double min_time(double d, double v, double a)
{
    d = fabs(d);
    if (d == 0.0)
        return 0.0;
    if (d >= v * v / a)
        return d / v + v / a;
    return 2.0 * sqrt(d / a);
}

/* Plans from position q0 and velocity v0; a_stop: deceleration of phase 1.
 * s->vmax, s->amax, s->q_target are already the new ones. */
static void plan(ptp_state *s, const double q0[CTL_NJ], const double v0[CTL_NJ],
                 const double a_stop[CTL_NJ], double t)
{
    s->T1 = 0.0;
    for (int i = 0; i < CTL_NJ; i++) {
        s->q0[i] = q0[i];
        s->v0[i] = v0[i];
        s->a1[i] = a_stop[i];
        double t1 = fabs(v0[i]) / a_stop[i];
        if (t1 > s->T1)
            s->T1 = t1;
        /* where joint i comes to rest */
        s->q1[i] = q0[i] + v0[i] * t1 * 0.5;
        s->d2[i] = s->q_target[i] - s->q1[i];
    }
    s->T2 = 0.0;
    for (int i = 0; i < CTL_NJ; i++) {
        double ti = min_time(s->d2[i], s->vmax[i], s->amax[i]);
        if (ti > s->T2)
            s->T2 = ti;
    }
    for (int i = 0; i < CTL_NJ; i++) {
        double d = fabs(s->d2[i]), a = s->amax[i];
        s->a2[i] = a;
        if (d == 0.0) {
            s->vc[i] = 0.0;
            continue;
        }
        /* smaller root of v^2 / a - v T + d = 0, in the form without
         * cancellation; the discriminant is >= 0 up to rounding because
         * T2 >= T_i. */
        double disc = s->T2 * s->T2 - 4.0 * d / a;
        s->vc[i] = 2.0 * d / (s->T2 + sqrt(disc > 0.0 ? disc : 0.0));
    }
    s->t_plan = t;
    s->active = 1;
    s->done = 0;
}

static void resolve_limits(ptp_state *s, const ptp_cmd *cmd)
{
    if (cmd->has_limits) {
        memcpy(s->vmax, cmd->vmax, sizeof s->vmax);
        memcpy(s->amax, cmd->amax, sizeof s->amax);
    }
    memcpy(s->q_target, cmd->q, sizeof s->q_target);
}

void ptp_start(ptp_state *s, const ctl_params *p, const ctl_joint_state *js,
               const ptp_cmd *cmd)
{
    (void)p;
    resolve_limits(s, cmd);
    double q0[CTL_NJ], v0[CTL_NJ] = { 0 };
    for (int i = 0; i < CTL_NJ; i++) {
        /* A non-finite measurement is a safety fault anyway; plan from the
         * target so that the plan itself stays finite. */
        q0[i] = isfinite(js->q[i]) ? js->q[i] : cmd->q[i];
    }
    /* from rest: the measured velocity is a disturbance here (ptp.h) */
    plan(s, q0, v0, s->amax, 0.0);
}

void ptp_set(ptp_state *s, const ctl_params *p, const ctl_joint_state *js,
             const ptp_cmd *cmd, double t)
{
    if (!s->active) {
        ptp_start(s, p, js, cmd);
        s->t_plan = t;
        return;
    }
    double q0[CTL_NJ], v0[CTL_NJ], a_old[CTL_NJ];
    ptp_reference(s, t - s->t_plan, q0, v0);
    memcpy(a_old, s->amax, sizeof a_old);
    resolve_limits(s, cmd);
    plan(s, q0, v0, a_old, t);
}

double ptp_duration(const ptp_state *s)
{
    return s->T1 + s->T2;
}

void ptp_reference(const ptp_state *s, double tau, double q_ref[CTL_NJ],
                   double qd_ref[CTL_NJ])
{
    if (!(tau > 0.0))
        tau = 0.0;
    for (int i = 0; i < CTL_NJ; i++) {
        if (!s->active) {
            q_ref[i] = s->q_target[i];
            qd_ref[i] = 0.0;
            continue;
        }
        if (tau < s->T1) {
            /* phase 1: brake at a1 until rest, then wait for the others */
            double v0 = s->v0[i], a = s->a1[i] * -sgn(v0);
            double t1 = fabs(v0) / s->a1[i];
            double tt = tau < t1 ? tau : t1;
            q_ref[i] = s->q0[i] + v0 * tt + 0.5 * a * tt * tt;
            qd_ref[i] = tau < t1 ? v0 + a * tau : 0.0;
            continue;
        }
        double u = tau - s->T1, T = s->T2;
        double d = s->d2[i], sg = sgn(d), v = s->vc[i], a = s->a2[i];
        if (u >= T || d == 0.0) {
            q_ref[i] = s->q_target[i];
            qd_ref[i] = 0.0;
            continue;
        }
        double ta = v / a;
        if (ta > 0.5 * T)
            ta = 0.5 * T;
        if (u < ta) {
            q_ref[i] = s->q1[i] + sg * 0.5 * a * u * u;
            qd_ref[i] = sg * a * u;
        } else if (u <= T - ta) {
            q_ref[i] = s->q1[i] + sg * (0.5 * a * ta * ta + v * (u - ta));
            qd_ref[i] = sg * v;
        } else {
            /* written from the end, so the profile lands on the target */
            double r = T - u;
            q_ref[i] = s->q_target[i] - sg * 0.5 * a * r * r;
            qd_ref[i] = sg * a * r;
        }
    }
}

int ptp_step(ptp_state *s, const ctl_params *p, const ctl_joint_state *js, double t,
             double qd_cmd[CTL_NJ], int *done)
{
    *done = 0;
    memset(qd_cmd, 0, CTL_NJ * sizeof qd_cmd[0]);
    if (!ctl_finite(js->q, CTL_NJ) || !isfinite(t))
        return CTL_E_NOT_FINITE;
    if (!s->active)
        return CTL_OK;
    const double tau = t - s->t_plan;
    double q_ref[CTL_NJ], qd_ref[CTL_NJ], q_next[CTL_NJ], qd_next[CTL_NJ];
    ptp_reference(s, tau, q_ref, qd_ref);
    ptp_reference(s, tau + p->dt, q_next, qd_next);
    int within = 1;
    for (int i = 0; i < CTL_NJ; i++) {
        /* secant feed-forward over the coming cycle (see ptp.h), plus P */
        double ff = (q_next[i] - q_ref[i]) / p->dt;
        qd_cmd[i] = ff + p->kp_ptp * (q_ref[i] - js->q[i]);
        if (!(fabs(js->q[i] - s->q_target[i]) < p->ptp_tol))
            within = 0;
    }
    s->done = within && tau >= ptp_duration(s);
    *done = s->done;
    return CTL_OK;
}
