/*
 * hpl_fts.c - see hpl_fts.h.
 */
#include "hpl_fts.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "kin/kin_math.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

void hpl_fts_params_default(hpl_fts_params *p, double period)
{
    memset(p, 0, sizeof(*p));
    p->period = period;
    for (int i = 0; i < 6; i++)
        p->calib[i][i] = 1.0;
    kin_pose_identity(&p->ee_T_sensor);
    p->ee_T_sensor.p.v[2] = 0.03; /* the plant's ft_site: 30 mm along the flange z */
    fts_tool_zero(&p->tool);
    p->g_base[2] = -9.81;
    p->mean_samples = 1;
    p->filter_order = 4;
    p->cutoff_hz = 4.5;
    p->tare_s = 0.2;
    p->bias_tau_s = 5.0;
    p->bias_gate_f = 1.0;
    p->bias_gate_t = 0.1;
    p->still_v = 0.002;
    p->still_w = 0.02;
    p->overload_f = 100.0;
    p->overload_t = 10.0;
    p->range_f = 500.0;
    p->range_t = 50.0;
    p->stale_s = 0.005;
}

/* 1 if R is a rotation (orthonormal to 1e-6, det +1). */
static int is_rotation(const kin_mat3 *R)
{
    kin_mat3 RRt;
    kin_m3_mul_nt(R, R, &RRt);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            if (fabs(RRt.m[i][j] - (i == j)) > 1e-6)
                return 0;
    return kin_m3_det(R) > 0.0;
}

#define BAD(...)                                                           \
    do {                                                                   \
        if (why)                                                           \
            snprintf(why, len, __VA_ARGS__);                               \
        return HPL_FTS_E_PARAM;                                            \
    } while (0)

int hpl_fts_params_check(const hpl_fts_params *p, char *why, size_t len)
{
    if (!kin_positive(p->period))
        BAD("loop period must be positive");
    if (!kin_all_finite(&p->calib[0][0], 36))
        BAD("calibration matrix not finite");
    if (!kin_all_finite(p->ee_T_sensor.p.v, 3) || !kin_all_finite(&p->ee_T_sensor.R.m[0][0], 9) ||
        !is_rotation(&p->ee_T_sensor.R))
        BAD("sensor pose: not finite or not a rotation");
    if (!kin_all_finite(p->g_base, 3))
        BAD("gravity not finite");
    if (!kin_nonneg(p->tool.mass) || p->tool.mass > FTS_TOOL_MASS_MAX || !kin_all_finite(p->tool.com, 3) ||
        !kin_all_finite(p->tool.bias, 6))
        BAD("tool: mass outside [0, %g] kg or values not finite", FTS_TOOL_MASS_MAX);
    if (p->mean_samples < 1 || p->mean_samples > FTS_MEAN_MAX)
        BAD("mean_samples outside 1..%d", FTS_MEAN_MAX);
    fts_lowpass_design_t d;
    if (fts_lowpass_design(&d, p->filter_order, p->cutoff_hz, 1.0 / p->period) != FTS_FILTER_OK)
        BAD("low-pass: order %d outside 1..4 or cut-off %g Hz not in [0, %g) Hz", p->filter_order,
            p->cutoff_hz, 0.45 / p->period);
    if (!kin_nonneg(p->tare_s) || !kin_nonneg(p->bias_tau_s) || !kin_positive(p->bias_gate_f) ||
        !kin_positive(p->bias_gate_t))
        BAD("tare_s, bias_tau_s must be >= 0, the bias gates > 0");
    /* the tracker's gain period / tau must stay a small fraction */
    if (p->bias_tau_s > 0.0 && p->bias_tau_s < 10.0 * p->period)
        BAD("bias_tau_s must be 0 or at least 10 loop periods");
    if (!kin_nonneg(p->still_v) || !kin_nonneg(p->still_w))
        BAD("still thresholds must be >= 0");
    if (!kin_positive(p->overload_f) || !kin_positive(p->overload_t) || !kin_positive(p->range_f) ||
        !kin_positive(p->range_t))
        BAD("overload and range limits must be positive");
    if (!kin_nonneg(p->stale_s))
        BAD("stale time must be >= 0");
    return HPL_FTS_OK;
}

#undef BAD

static int setup(hpl_fts *f, const hpl_fts_params *p)
{
    fts_lowpass_design_t d;
    if (hpl_fts_params_check(p, NULL, 0) != HPL_FTS_OK ||
        fts_lowpass_design(&d, p->filter_order, p->cutoff_hz, 1.0 / p->period) != FTS_FILTER_OK)
        return HPL_FTS_E_PARAM;
    memset(f, 0, sizeof(*f));
    f->p = *p;
    fts_lowpass_init(&f->lp, &d);
    (void)fts_mean_init(&f->mean, p->mean_samples);
    /* at least two cycles: one late sample is jitter, not a fault */
    int lim = (int)ceil(p->stale_s / p->period - 1e-9);
    f->stale_limit = lim < 2 ? 2 : lim;
    fts_tool_com_sensor(&p->tool, &p->ee_T_sensor, f->com_s);
    return HPL_FTS_OK;
}

int hpl_fts_init(hpl_fts *f, const hpl_fts_params *p)
{
    int rc = setup(f, p);
    if (rc != HPL_FTS_OK) {
        hpl_fts_params d;
        hpl_fts_params_default(&d, kin_positive(p->period) ? p->period : 0.001);
        (void)setup(f, &d);
    }
    hpl_fts_restart(f);
    return rc;
}

void hpl_fts_restart(hpl_fts *f)
{
    fts_lowpass_reset(&f->lp);
    fts_mean_reset(&f->mean);
    memset(&f->out, 0, sizeof(f->out));
    memset(f->tare_acc, 0, sizeof(f->tare_acc));
    f->tare_n = 0;
    f->have_prev = 0;
    f->have_sample = 0;
    f->last_seq = 0;
    f->samples = 0;
    if (f->p.tool.has_bias)
        memcpy(f->out.bias, f->p.tool.bias, sizeof(f->out.bias));
    f->out.tared = f->p.tare_s <= 0.0;
}

int hpl_fts_set_tool(hpl_fts *f, double mass, const double com_ee[3])
{
    int keep_mass = isnan(mass), keep_com = !com_ee || isnan(com_ee[0]);
    if ((!keep_mass && (!kin_nonneg(mass) || mass > FTS_TOOL_MASS_MAX)) ||
        (!keep_com && !kin_all_finite(com_ee, 3)))
        return HPL_FTS_E_PARAM;
    if (!keep_mass)
        f->p.tool.mass = mass;
    if (!keep_com)
        memcpy(f->p.tool.com, com_ee, sizeof(f->p.tool.com));
    fts_tool_com_sensor(&f->p.tool, &f->p.ee_T_sensor, f->com_s);
    return HPL_FTS_OK;
}

static int fail(hpl_fts *f, int fault, double value, int channel)
{
    f->out.fault = fault;
    f->out.fault_value = value;
    f->out.fault_channel = channel;
    f->out.valid = 0;
    return fault;
}

static double norm3(const double *v)
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* Did the flange move less than still_v, still_w since the last cycle?
 * The rotation angle from the skew part of prev^T R (|.| = sin angle). */
static int arm_still(hpl_fts *f, const kin_pose *ee)
{
    int still = 1;
    if (f->have_prev) {
        kin_vec3 dp;
        kin_v3_sub(&ee->p, &f->prev_ee.p, &dp);
        kin_mat3 Rr;
        kin_m3_mul_tn(&f->prev_ee.R, &ee->R, &Rr);
        double sx = 0.5 * (Rr.m[2][1] - Rr.m[1][2]), sy = 0.5 * (Rr.m[0][2] - Rr.m[2][0]),
               sz = 0.5 * (Rr.m[1][0] - Rr.m[0][1]);
        double ang = asin(fmin(1.0, sqrt(sx * sx + sy * sy + sz * sz)));
        if (Rr.m[0][0] + Rr.m[1][1] + Rr.m[2][2] < 1.0) /* beyond 90 deg */
            ang = M_PI - ang;
        still = kin_v3_norm(&dp) <= f->p.still_v * f->p.period && ang <= f->p.still_w * f->p.period;
    }
    f->prev_ee = *ee;
    f->have_prev = 1;
    return still;
}

/* Drift compensation (thesis Fig. 5.2), on the residual r = reading - dead
 * load = bias + hand + noise, only when nobody holds the handle and the arm
 * stands: first the tare (the mean of tare_s of such samples), then a slow
 * first-order tracker whose gate ignores a hand resting on the handle. */
static void drift_update(hpl_fts *f, const double r[6], int quiet)
{
    hpl_fts_output *o = &f->out;
    if (!quiet)
        return;
    if (!o->tared) {
        for (int i = 0; i < 6; i++)
            f->tare_acc[i] += r[i];
        f->tare_n++;
        if (f->tare_n * f->p.period >= f->p.tare_s - 1e-12) {
            for (int i = 0; i < 6; i++)
                o->bias[i] = f->tare_acc[i] / f->tare_n;
            o->tared = 1;
        }
        return;
    }
    if (f->p.bias_tau_s <= 0.0)
        return;
    double d[6];
    for (int i = 0; i < 6; i++)
        d[i] = r[i] - o->bias[i];
    if (norm3(d) > f->p.bias_gate_f || norm3(d + 3) > f->p.bias_gate_t)
        return;
    double a = f->p.period / f->p.bias_tau_s;
    for (int i = 0; i < 6; i++)
        o->bias[i] += a * d[i];
}

int hpl_fts_exec(hpl_fts *f, hal_instance *hal, const pa10_kin_params *kp, const pa10_fk *fk)
{
    hpl_fts_output *o = &f->out;
    if (o->fault != HPL_FTS_OK)
        return o->fault;

    /* 1. acquisition and the sensor's own faults */
    hal_fts_sample s;
    memset(&s, 0, sizeof(s));
    int rc = hal_fts_read(hal, &s);
    if (rc != HAL_OK && rc != HAL_ENODATA)
        return fail(f, HPL_FTS_E_HAL, rc, 0);
    int fresh = rc == HAL_OK && (!f->have_sample || s.seq != f->last_seq) &&
                (s.status & HAL_FTS_VALID);
    if (!fresh) {
        /* keep the last outputs for a few cycles: one late sample is not a fault */
        if (++o->stale_cycles >= f->stale_limit)
            return fail(f, HPL_FTS_E_STALE, o->stale_cycles * f->p.period, 0);
        return HPL_FTS_OK;
    }
    for (int i = 0; i < 6; i++)
        if (!isfinite(s.raw[i]))
            return fail(f, HPL_FTS_E_NONFINITE, s.raw[i], i);
    if (s.status & HAL_FTS_SATURATED)
        return fail(f, HPL_FTS_E_SATURATED, norm3(s.raw), 0);
    o->stale_cycles = 0;
    f->last_seq = s.seq;
    f->have_sample = 1;
    f->samples++;
    o->seq = s.seq;
    o->stamp_ns = s.stamp_ns;
    o->switches = s.switches & HPL_FTS_SWITCH_MASK;
    o->enabled = o->switches != 0;

    /* 2. voltage-to-force transformation */
    double w[6];
    for (int i = 0; i < 6; i++) {
        double acc = 0.0;
        for (int j = 0; j < 6; j++)
            acc += f->p.calib[i][j] * s.raw[j];
        w[i] = acc;
    }
    if (norm3(w) > f->p.range_f)
        return fail(f, HPL_FTS_E_RANGE, norm3(w), 0);
    if (norm3(w + 3) > f->p.range_t)
        return fail(f, HPL_FTS_E_RANGE, norm3(w + 3), 3);

    /* 3. mean value */
    fts_mean_step(&f->mean, w, o->wrench_sensor);

    /* 4. gravity compensation: the dead load for this orientation */
    double g_s[3], load[6], r[6];
    fts_gravity_in_sensor(&fk->base_T_ee.R, &f->p.ee_T_sensor, f->p.g_base, g_s);
    fts_tool_load(f->p.tool.mass, f->com_s, g_s, load);
    for (int i = 0; i < 6; i++)
        r[i] = o->wrench_sensor[i] - load[i];

    /* 5. drift compensation */
    o->still = (uint8_t)arm_still(f, &fk->base_T_ee);
    drift_update(f, r, !o->enabled && o->still);
    double hs[6];
    for (int i = 0; i < 6; i++)
        hs[i] = r[i] - o->bias[i];

    /* 6. the hand's wrench at the TCP in base axes: the moment moves from
     * the sensor origin to the TCP, m_tcp = m_s - r x f with r the TCP
     * relative to the sensor origin (sensor axes) */
    kin_mat3 base_R_s;
    kin_m3_mul(&fk->base_T_ee.R, &f->p.ee_T_sensor.R, &base_R_s);
    kin_vec3 d, rs, fs = { { hs[0], hs[1], hs[2] } }, ms = { { hs[3], hs[4], hs[5] } }, rxf, mt, fb, mb;
    kin_v3_sub(&kp->ee_T_tcp.p, &f->p.ee_T_sensor.p, &d);
    kin_m3_mul_tv(&f->p.ee_T_sensor.R, &d, &rs);
    kin_v3_cross(&rs, &fs, &rxf);
    kin_v3_sub(&ms, &rxf, &mt);
    kin_m3_mul_v(&base_R_s, &fs, &fb);
    kin_m3_mul_v(&base_R_s, &mt, &mb);
    for (int i = 0; i < 3; i++) {
        o->wrench_base_unfiltered[i] = fb.v[i];
        o->wrench_base_unfiltered[i + 3] = mb.v[i];
    }
    o->overload = norm3(o->wrench_base_unfiltered) > f->p.overload_f ||
                  norm3(o->wrench_base_unfiltered + 3) > f->p.overload_t;

    /* 7. tremor filter, 8. TCP axes */
    fts_lowpass_step(&f->lp, o->wrench_base_unfiltered, o->wrench_base);
    kin_vec3 F = { { o->wrench_base[0], o->wrench_base[1], o->wrench_base[2] } };
    kin_vec3 M = { { o->wrench_base[3], o->wrench_base[4], o->wrench_base[5] } }, Ft, Mt;
    kin_m3_mul_tv(&fk->base_T_tcp.R, &F, &Ft);
    kin_m3_mul_tv(&fk->base_T_tcp.R, &M, &Mt);
    for (int i = 0; i < 3; i++) {
        o->wrench_tcp[i] = Ft.v[i];
        o->wrench_tcp[i + 3] = Mt.v[i];
    }
    o->valid = o->tared;
    return HPL_FTS_OK;
}

const char *hpl_fts_strerror(int fault)
{
    switch (fault) {
    case HPL_FTS_OK: return "";
    case HPL_FTS_E_STALE: return "force/torque sensor: no new sample";
    case HPL_FTS_E_NONFINITE: return "force/torque sensor: value not finite";
    case HPL_FTS_E_SATURATED: return "force/torque sensor: saturated";
    case HPL_FTS_E_HAL: return "force/torque sensor: read failed";
    case HPL_FTS_E_RANGE: return "force/torque sensor: beyond its measuring range";
    case HPL_FTS_E_PARAM: return "force/torque sensor: invalid parameters";
    default: return "force/torque sensor: unknown fault";
    }
}

int hpl_fts_describe(const hpl_fts *f, char *buf, size_t len)
{
    const hpl_fts_output *o = &f->out;
    const char *what = hpl_fts_strerror(o->fault);
    switch (o->fault) {
    case HPL_FTS_OK: return snprintf(buf, len, "%s", what);
    case HPL_FTS_E_STALE: return snprintf(buf, len, "%s for %.0f ms", what, o->fault_value * 1e3);
    case HPL_FTS_E_NONFINITE: return snprintf(buf, len, "%s (raw channel %d)", what, o->fault_channel);
    case HPL_FTS_E_SATURATED: return snprintf(buf, len, "%s (|raw F| = %.1f)", what, o->fault_value);
    case HPL_FTS_E_HAL: return snprintf(buf, len, "%s (HAL status %d)", what, (int)o->fault_value);
    case HPL_FTS_E_RANGE:
        if (o->fault_channel == 0)
            return snprintf(buf, len, "%s (|F| = %.1f N > %.1f N)", what, o->fault_value, f->p.range_f);
        return snprintf(buf, len, "%s (|M| = %.2f N m > %.2f N m)", what, o->fault_value, f->p.range_t);
    default: return snprintf(buf, len, "%s", what);
    }
}
