/*
 * safety.c - the safety layer: measured-state checks, joint-limit braking,
 * speed, TCP speed, jerk and acceleration limits, the fault latch and the
 * ramp to zero. See safety.h for the order and the state diagram.
 */
#include "control/safety.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "kin/kin_math.h"

void safety_init(safety_state *s, const double qd_start[CTL_NJ])
{
    memset(s, 0, sizeof *s);
    if (qd_start && ctl_finite(qd_start, CTL_NJ))
        memcpy(s->qd_prev, qd_start, sizeof s->qd_prev);
}

void safety_reset(safety_state *s)
{
    s->latched = 0;
    s->stopped = 0;
    s->track_time = 0.0;
}

void safety_set_tcp_limit(safety_state *s, double v_max)
{
    s->tcp_v_limit = (isfinite(v_max) && v_max > 0.0) ? v_max : 0.0;
}

uint32_t safety_faults(uint32_t flags)
{
    return flags & SAFETY_FAULT_MASK;
}

int safety_is_fault(uint32_t flags)
{
    return safety_faults(flags) != 0;
}

int safety_stopped(const safety_state *s)
{
    return s->stopped;
}

size_t safety_flags_str(uint32_t flags, char *buf, size_t len)
{
    static const struct { uint32_t bit; const char *name; } names[] = {
        { SAFETY_NONFINITE, "SAFETY_NONFINITE" },
        { SAFETY_POS_LIMIT, "SAFETY_POS_LIMIT" },
        { SAFETY_VEL_CLAMP, "SAFETY_VEL_CLAMP" },
        { SAFETY_ACC_CLAMP, "SAFETY_ACC_CLAMP" },
        { SAFETY_JERK_CLAMP, "SAFETY_JERK_CLAMP" },
        { SAFETY_TCP_SPEED, "SAFETY_TCP_SPEED" },
        { SAFETY_MEAS_NONFINITE, "SAFETY_MEAS_NONFINITE" },
        { SAFETY_MEAS_POS, "SAFETY_MEAS_POS" },
        { SAFETY_MEAS_VEL, "SAFETY_MEAS_VEL" },
        { SAFETY_TRACKING, "SAFETY_TRACKING" },
    };
    size_t need = 0;
    if (buf && len > 0)
        buf[0] = '\0';
    uint32_t known = 0;
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        known |= names[k].bit;
        if (!(flags & names[k].bit))
            continue;
        const char *sep = need ? "|" : "";
        int n = snprintf(buf && len > need ? buf + need : NULL,
                         buf && len > need ? len - need : 0, "%s%s", sep, names[k].name);
        if (n > 0)
            need += (size_t)n;
    }
    if (flags & ~known) {
        int n = snprintf(buf && len > need ? buf + need : NULL,
                         buf && len > need ? len - need : 0, "%s0x%x", need ? "|" : "",
                         (unsigned)(flags & ~known));
        if (n > 0)
            need += (size_t)n;
    }
    if (need == 0) {
        int n = snprintf(buf, buf ? len : 0, "none");
        need = n > 0 ? (size_t)n : 0;
    }
    return need;
}

int safety_ramp_to_zero(const ctl_params *p, const double qd_prev[CTL_NJ],
                        double qd_out[CTL_NJ])
{
    /* T: time the slowest joint needs at qdd_max. Every joint is scaled by
     * the same factor (1 - dt / T), so joint i decelerates at
     * |qd_i| / T <= qdd_max_i and all reach zero in the same cycle. */
    double T = 0.0;
    for (int i = 0; i < CTL_NJ; i++) {
        double v = isfinite(qd_prev[i]) ? fabs(qd_prev[i]) : 0.0;
        double ti = v / p->qdd_max[i];
        if (ti > T)
            T = ti;
    }
    double k = (T > p->dt) ? 1.0 - p->dt / T : 0.0;
    int zero = 1;
    for (int i = 0; i < CTL_NJ; i++) {
        double v = isfinite(qd_prev[i]) ? qd_prev[i] : 0.0;
        qd_out[i] = k * v;
        if (qd_out[i] != 0.0)
            zero = 0;
    }
    return zero;
}

/* The joints brake by the discrete envelope kin_brake_speed() (kin/kin_math.h). */

unsigned safety_joint_limit_brake(const ctl_params *p, const double q[CTL_NJ],
                                  const double qd_in[CTL_NJ], double qd_out[CTL_NJ])
{
    unsigned braked = 0;
    for (int i = 0; i < CTL_NJ; i++) {
        double v = qd_in[i];
        if (!isfinite(q[i])) {
            qd_out[i] = 0.0;
            if (v != 0.0)
                braked |= 1u << i;
            continue;
        }
        if (v > 0.0) {
            double vmax = kin_brake_speed(p->q_max[i] - p->q_margin - q[i], p->qdd_max[i], p->dt);
            if (v > vmax) {
                v = vmax;
                braked |= 1u << i;
            }
        } else if (v < 0.0) {
            double vmax = kin_brake_speed(q[i] - (p->q_min[i] + p->q_margin), p->qdd_max[i], p->dt);
            if (-v > vmax) {
                v = -vmax;
                braked |= 1u << i;
            }
        }
        qd_out[i] = v;
    }
    return braked;
}

/* Measured-state checks: returns fault flags. */
static uint32_t check_measured(safety_state *s, const ctl_params *p, const ctl_joint_state *js)
{
    if (!ctl_finite(js->q, CTL_NJ) || !ctl_finite(js->qd, CTL_NJ))
        return SAFETY_MEAS_NONFINITE;
    uint32_t f = 0;
    int track_bad = 0;
    for (int i = 0; i < CTL_NJ; i++) {
        if (js->q[i] > p->q_max[i] + p->meas_pos_tol || js->q[i] < p->q_min[i] - p->meas_pos_tol)
            f |= SAFETY_MEAS_POS;
        if (fabs(js->qd[i]) > p->meas_vel_factor * p->qd_max[i])
            f |= SAFETY_MEAS_VEL;
        if (fabs(js->qd[i] - s->qd_prev[i]) > p->track_err_max)
            track_bad = 1;
    }
    /* A drive lags behind its command for a moment whenever the command
     * changes; only a lasting difference means it does not follow. */
    if (track_bad) {
        s->track_time += p->dt;
        if (s->track_time >= p->track_err_time)
            f |= SAFETY_TRACKING;
    } else {
        s->track_time = 0.0;
    }
    return f;
}

/* Scales v so that the TCP's linear speed stays below the limit. */
static int tcp_speed_limit(const ctl_params *p, const double q[CTL_NJ], double vlim,
                           double v[CTL_NJ])
{
    pa10_fk fk;
    if (pa10_fk_compute(&p->kin, q, &fk) != KIN_OK)
        return 0;
    kin_mat6 J;
    pa10_jacobian(&fk, PA10_POINT_TCP, &J);
    double sq = 0.0;
    for (int r = 0; r < 3; r++) {
        double x = 0.0;
        for (int c = 0; c < CTL_NJ; c++)
            x += J.m[r][c] * v[c];
        sq += x * x;
    }
    double speed = sqrt(sq);
    if (speed <= vlim)
        return 0;
    double k = vlim / speed;
    for (int i = 0; i < CTL_NJ; i++)
        v[i] *= k;
    return 1;
}

void safety_filter(safety_state *s, const ctl_params *p, const ctl_joint_state *js,
                   const double qd_in[CTL_NJ], double qd_out[CTL_NJ], uint32_t *flags)
{
    uint32_t f = check_measured(s, p, js);
    const int q_ok = ctl_finite(js->q, CTL_NJ);
    double v[CTL_NJ];

    if (ctl_finite(qd_in, CTL_NJ)) {
        memcpy(v, qd_in, sizeof v);
    } else {
        /* Zero, not the last value: a controller that produced NaN has lost
         * its state. The acceleration limit below turns the zero into a
         * ramp, and the latch keeps it at zero. */
        memset(v, 0, sizeof v);
        f |= SAFETY_NONFINITE;
    }
    s->latched |= safety_faults(f);

    if (s->latched) {
        s->stopped = safety_ramp_to_zero(p, s->qd_prev, v);
        if (q_ok && safety_joint_limit_brake(p, js->q, v, v))
            f |= SAFETY_POS_LIMIT;
    } else {
        /* 4. position limits */
        if (q_ok && safety_joint_limit_brake(p, js->q, v, v))
            f |= SAFETY_POS_LIMIT;

        /* 5. joint speed: one factor for all joints keeps the direction of
         * the joint motion (and so the TCP's path, to first order). */
        double k = 1.0;
        for (int i = 0; i < CTL_NJ; i++) {
            double a = fabs(v[i]);
            if (a > p->qd_max[i] && p->qd_max[i] / a < k)
                k = p->qd_max[i] / a;
        }
        if (k < 1.0) {
            for (int i = 0; i < CTL_NJ; i++)
                v[i] *= k;
            f |= SAFETY_VEL_CLAMP;
        }

        /* 6. TCP speed (cooperative modes) */
        if (s->tcp_v_limit > 0.0 && q_ok && tcp_speed_limit(p, js->q, s->tcp_v_limit, v))
            f |= SAFETY_TCP_SPEED;

        /* 7., 8. jerk and acceleration, per joint. Per joint and not as a
         * common factor: a joint that brakes at its limit needs its full
         * deceleration, which a common factor would take from it. */
        for (int i = 0; i < CTL_NJ; i++) {
            const double dv_in = v[i] - s->qd_prev[i];
            double dv = dv_in;
            if (p->qddd_max[i] > 0.0) {
                double jd = p->qddd_max[i] * p->dt * p->dt;
                double dv0 = s->qdd_prev[i] * p->dt;
                if (dv > dv0 + jd) {
                    dv = dv0 + jd;
                    f |= SAFETY_JERK_CLAMP;
                } else if (dv < dv0 - jd) {
                    dv = dv0 - jd;
                    f |= SAFETY_JERK_CLAMP;
                }
            }
            double ad = p->qdd_max[i] * p->dt;
            if (dv > ad) {
                dv = ad;
                f |= SAFETY_ACC_CLAMP;
            } else if (dv < -ad) {
                dv = -ad;
                f |= SAFETY_ACC_CLAMP;
            }
            /* untouched unless clipped: prev + (v - prev) need not be v */
            if (dv != dv_in)
                v[i] = s->qd_prev[i] + dv;
            /* The jerk window can carry a joint past its target (a simple
             * second-order rate limiter overshoots); never past qd_max. */
            if (fabs(v[i]) > p->qd_max[i]) {
                v[i] = v[i] > 0.0 ? p->qd_max[i] : -p->qd_max[i];
                f |= SAFETY_VEL_CLAMP;
            }
        }

        /* 9. position wins over acceleration (see safety.h) */
        if (q_ok && safety_joint_limit_brake(p, js->q, v, v))
            f |= SAFETY_POS_LIMIT;
    }

    for (int i = 0; i < CTL_NJ; i++) {
        s->qdd_prev[i] = (v[i] - s->qd_prev[i]) / p->dt;
        s->qd_prev[i] = v[i];
        qd_out[i] = v[i];
    }
    if (flags)
        *flags = f;
}
