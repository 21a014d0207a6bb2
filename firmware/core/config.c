/*
 * config.c - defaults, the INI keys (one table), validation. See config.h.
 */
#include "nav/nav_check.h"
#include "config.h"

#include "nav/trk_law.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/numlist.h"
#include "nav/trk_law.h"
#include "hal.h"

#define DEG (M_PI / 180.0)

static const double limit_deg[HAL_NJ] = HAL_PA10_RANGE_DEG;

void config_defaults(modicas_config *c)
{
    memset(c, 0, sizeof(*c));
    c->rate_hz = 1000.0;
    c->clock = CLOCK_MODE_SIM;
    c->pace = 0.0;
    c->rt_priority = 80;
    c->rt_cpu = -1;
    c->can_bitrate = 1000000;
    c->can_data_bitrate = 0;
    c->can_restart_ms = 100;
    c->can_txqueuelen = 1000;
    c->max_time = 0.0;
    c->loop_fts = 1;
    c->loop_nav = 1;
    c->fts_divider = 1;
    c->nav_divider = 1;
    strcpy(c->hal, "mujoco");
    c->model[0] = '\0';
    strcpy(c->can_iface, "can0");
    /* A safe start pose for the plant: elbow bent, wrist away from s5 = 0. */
    const double q0_deg[6] = { 0, 30, 90, 0, 60, 0 };
    for (int i = 0; i < 6; i++)
        c->q0[i] = q0_deg[i] * DEG;
    c->seed = 1;
    c->fts_noise_sigma = 0.0;
    c->fts_bias_drift = 0.0;
    c->nav_rate_hz = 60.0;
    c->nav_noise_sigma = 0.25e-3; /* the Vicra/Vega data sheets' 0.25 mm 3D RMS */
    c->nav_latency = 0.0;
    for (int i = 0; i < 6; i++) {
        c->q_max[i] = limit_deg[i] * DEG;
        c->q_min[i] = -limit_deg[i] * DEG;
        /* well below the data sheet's 57/114/360 deg/s: a surgical arm */
        c->qd_max[i] = (i < 3 ? 30.0 : 60.0) * DEG;
        c->qdd_max[i] = (i < 3 ? 100.0 : 200.0) * DEG;
    }
    c->joint_margin = 2.0 * DEG;
    c->tcp_v_max = 0.25;
    c->tcp_w_max = 60.0 * DEG;
    c->tcp_a_max = 0.5;
    c->tcp_alpha_max = 120.0 * DEG;
    c->coop_v_max = 0.25;
    c->tcp[0] = c->tcp[1] = 0.0;
    c->tcp[2] = 0.10; /* the model's default tool tip, 100 mm along the flange axis */
    c->tool_mass = 0.15;
    c->sim_tool_mass = -1.0; /* the plant carries [tool] */
    c->tool_com[2] = 0.05;
    /* [fts]: docs/fts.md gives the reasons for each default */
    c->fts_calib_file[0] = '\0';
    c->fts_tool_file[0] = '\0';
    c->nav_registration_file[0] = '\0';
    c->fts_sensor[2] = 0.03; /* the plant's ft_site, 30 mm along the flange axis */
    c->fts_mean_samples = 1;
    c->fts_filter_order = 4;
    c->fts_cutoff_hz = 4.5;
    c->fts_tare_time = 0.2;
    c->fts_bias_tau = 5.0;
    c->fts_bias_gate_f = 1.0;
    c->fts_bias_gate_t = 0.1;
    c->fts_overload_f = 100.0;
    c->fts_overload_t = 10.0;
    c->fts_range_f = 500.0;
    c->fts_range_t = 50.0;
    c->fts_stale_time = 0.005;
    c->nav_timeout = 0.1;
    c->nav_mismatch_pos = 3e-3;
    c->nav_mismatch_ang = 1.5 * DEG;
    c->nav_mismatch_latency = 0.1;
    c->nav_mismatch_frames = 3;
    c->ik = IK_ADJOINT;
    c->cmd_timeout = 0.1;
    c->ptp_kp = 20.0;
    c->lin_kp_pos = 20.0;
    c->lin_kp_ori = 20.0;
    c->lin_v_max = 0.1;
    c->ptp_tol = 1e-3;
    c->lin_tol_pos = 2e-4;
    c->lin_tol_ori = 0.05 * DEG;
    c->hold_kp = 10.0;
    c->tracking_tol = 0.2;
    c->tracking_time = 0.25;
    {
        trk_params tp;
        trk_params_default(&tp);
        c->trk_kp_pos = tp.kp_pos;
        c->trk_kp_ori = tp.kp_ori;
        c->trk_v_max = tp.v_max;
        c->trk_w_max = tp.w_max;
        c->trk_d_max = tp.d_max;
        c->trk_v_patient_max = tp.v_patient_max;
        c->trk_hold_after = tp.hold_after;
        c->trk_extrap_max = tp.extrap_max;
        c->trk_alpha = tp.alpha;
        c->trk_beta = tp.beta;
        c->trk_compensate = tp.compensate;
        c->trk_hold_fault = 1.0;
    }
    c->overrun_limit = 10;
}

/* ---- the key table ---------------------------------------------------------- */

typedef enum { K_DOUBLE, K_INT, K_U64, K_STRING, K_CLOCK, K_IK, K_BOOL } key_type;

typedef struct {
    const char *section;
    const char *key;
    key_type type;
    size_t offset;
    int count;          /* values on the line (arrays) */
    double scale;       /* file value * scale = SI value */
    double min, max;    /* allowed range in file units (inclusive) */
    size_t size;        /* K_STRING buffer size */
} key_desc;

#define OFF(f) offsetof(modicas_config, f)
#define D(sec, k, f, n, sc, lo, hi) { sec, k, K_DOUBLE, OFF(f), n, sc, lo, hi, 0 }

static const key_desc keys[] = {
    D("executive", "rate_hz", rate_hz, 1, 1.0, 10.0, 10000.0),
    { "executive", "clock", K_CLOCK, OFF(clock), 1, 1, 0, 0, 0 },
    D("executive", "pace", pace, 1, 1.0, 0.0, 100.0),
    { "executive", "rt_priority", K_INT, OFF(rt_priority), 1, 1, 1, 99, 0 },
    { "executive", "rt_cpu", K_INT, OFF(rt_cpu), 1, 1, -1, 1023, 0 },
    { "executive", "service_cpus", K_STRING, OFF(service_cpus), 1, 1, 0, 0, CFG_HAL_NAME_LEN },
    D("executive", "max_time_s", max_time, 1, 1.0, 0.0, 1e7),
    { "loops", "hpl_fts", K_BOOL, OFF(loop_fts), 1, 1, 0, 1, 0 },
    { "loops", "hpl_nav", K_BOOL, OFF(loop_nav), 1, 1, 0, 1, 0 },
    { "loops", "hpl_fts_divider", K_INT, OFF(fts_divider), 1, 1, 1, 1000, 0 },
    { "loops", "hpl_nav_divider", K_INT, OFF(nav_divider), 1, 1, 1, 1000, 0 },
    { "hal", "instance", K_STRING, OFF(hal), 1, 1, 0, 0, CFG_HAL_NAME_LEN },
    { "hal", "model", K_STRING, OFF(model), 1, 1, 0, 0, CFG_PATH_LEN },
    { "hal", "can", K_STRING, OFF(can_iface), 1, 1, 0, 0, CFG_HAL_NAME_LEN },
    { "hal", "nav", K_STRING, OFF(nav), 1, 1, 0, 0, CFG_HAL_NAME_LEN },
    { "hal", "ndi", K_STRING, OFF(nav_addr), 1, 1, 0, 0, CFG_PATH_LEN },
    { "hal", "nav_tool_robot", K_STRING, OFF(nav_tool[0]), 1, 1, 0, 0, CFG_PATH_LEN },
    { "hal", "nav_tool_patient", K_STRING, OFF(nav_tool[1]), 1, 1, 0, 0, CFG_PATH_LEN },
    { "hal", "nav_tool_pointer", K_STRING, OFF(nav_tool[2]), 1, 1, 0, 0, CFG_PATH_LEN },
    { "hal", "nav_truth_udp", K_STRING, OFF(nav_truth_udp), 1, 1, 0, 0, CFG_HAL_NAME_LEN },
    { "hal", "can_bitrate", K_INT, OFF(can_bitrate), 1, 1, 10000, 1000000, 0 },
    { "hal", "can_data_bitrate", K_INT, OFF(can_data_bitrate), 1, 1, 0, 12000000, 0 },
    { "hal", "can_restart_ms", K_INT, OFF(can_restart_ms), 1, 1, 0, 60000, 0 },
    { "hal", "can_txqueuelen", K_INT, OFF(can_txqueuelen), 1, 1, 10, 100000, 0 },
    D("hal", "q0_deg", q0, 6, DEG, -360.0, 360.0),
    { "hal", "seed", K_U64, OFF(seed), 1, 1, 0, 0, 0 },
    D("sim", "fts_noise_n", fts_noise_sigma, 1, 1.0, 0.0, 100.0),
    D("sim", "fts_bias_drift_n_sqrt_s", fts_bias_drift, 1, 1.0, 0.0, 100.0),
    D("sim", "nav_rate_hz", nav_rate_hz, 1, 1.0, 1.0, 1000.0),
    D("sim", "nav_noise_mm", nav_noise_sigma, 1, 1e-3, 0.0, 100.0),
    D("sim", "nav_latency_ms", nav_latency, 1, 1e-3, 0.0, 1000.0),
    D("sim", "tool_mass_kg", sim_tool_mass, 1, 1.0, 0.0, 20.0),
    D("sim", "tool_com_mm", sim_tool_com, 3, 1e-3, -1000.0, 1000.0),
    D("limits", "q_min_deg", q_min, 6, DEG, -360.0, 360.0),
    D("limits", "q_max_deg", q_max, 6, DEG, -360.0, 360.0),
    D("limits", "joint_margin_deg", joint_margin, 1, DEG, 0.0, 30.0),
    D("limits", "qd_max_deg_s", qd_max, 6, DEG, 0.1, 360.0),
    D("limits", "qdd_max_deg_s2", qdd_max, 6, DEG, 1.0, 5000.0),
    D("limits", "tcp_v_max_mm_s", tcp_v_max, 1, 1e-3, 1.0, 1000.0),
    D("limits", "tcp_w_max_deg_s", tcp_w_max, 1, DEG, 1.0, 360.0),
    D("limits", "tcp_a_max_mm_s2", tcp_a_max, 1, 1e-3, 1.0, 10000.0),
    D("limits", "tcp_alpha_max_deg_s2", tcp_alpha_max, 1, DEG, 1.0, 3600.0),
    D("limits", "coop_v_max_mm_s", coop_v_max, 1, 1e-3, 1.0, 250.0),
    D("tool", "tcp_mm", tcp, 3, 1e-3, -1000.0, 1000.0),
    { "tool", "tcp_rpy_deg", K_DOUBLE, OFF(tcp) + 3 * sizeof(double), 3, DEG, -360.0, 360.0, 0 },
    D("tool", "mass_kg", tool_mass, 1, 1.0, 0.0, 20.0),
    D("tool", "com_mm", tool_com, 3, 1e-3, -1000.0, 1000.0),
    { "fts", "calibration_file", K_STRING, OFF(fts_calib_file), 1, 1, 0, 0, CFG_PATH_LEN },
    { "fts", "tool_file", K_STRING, OFF(fts_tool_file), 1, 1, 0, 0, CFG_PATH_LEN },
    D("fts", "sensor_mm", fts_sensor, 3, 1e-3, -1000.0, 1000.0),
    { "fts", "sensor_rpy_deg", K_DOUBLE, OFF(fts_sensor) + 3 * sizeof(double), 3, DEG, -360.0, 360.0, 0 },
    { "fts", "mean_samples", K_INT, OFF(fts_mean_samples), 1, 1, 1, 16, 0 },
    { "fts", "filter_order", K_INT, OFF(fts_filter_order), 1, 1, 1, 4, 0 },
    D("fts", "cutoff_hz", fts_cutoff_hz, 1, 1.0, 0.0, 200.0),
    D("fts", "tare_s", fts_tare_time, 1, 1.0, 0.0, 10.0),
    D("fts", "bias_tau_s", fts_bias_tau, 1, 1.0, 0.0, 3600.0),
    D("fts", "bias_gate_n", fts_bias_gate_f, 1, 1.0, 0.01, 100.0),
    D("fts", "bias_gate_nm", fts_bias_gate_t, 1, 1.0, 0.001, 10.0),
    D("fts", "overload_n", fts_overload_f, 1, 1.0, 1.0, 5000.0),
    D("fts", "overload_nm", fts_overload_t, 1, 1.0, 0.1, 500.0),
    D("fts", "range_n", fts_range_f, 1, 1.0, 1.0, 10000.0),
    D("fts", "range_nm", fts_range_t, 1, 1.0, 0.1, 1000.0),
    D("fts", "stale_ms", fts_stale_time, 1, 1e-3, 0.0, 1000.0),
    D("loops", "hpl_nav_timeout_ms", nav_timeout, 1, 1e-3, 0.0, 10000.0),
    { "nav", "registration", K_STRING, OFF(nav_registration_file), 1, 1, 0, 0, CFG_PATH_LEN },
    D("nav", "mismatch_mm", nav_mismatch_pos, 1, 1e-3, 0.0, 1000.0),
    D("nav", "mismatch_deg", nav_mismatch_ang, 1, DEG, 0.0, 180.0),
    D("nav", "mismatch_latency_ms", nav_mismatch_latency, 1, 1e-3, 1.0, 250.0),
    { "nav", "mismatch_frames", K_INT, OFF(nav_mismatch_frames), 1, 1, 1, 1000, 0 },
    { "control", "ik", K_IK, OFF(ik), 1, 1, 0, 0, 0 },
    D("trk", "kp_pos", trk_kp_pos, 1, 1.0, 0.1, 200.0),
    D("trk", "kp_ori", trk_kp_ori, 1, 1.0, 0.1, 200.0),
    D("trk", "v_max_mm_s", trk_v_max, 1, 1e-3, 1.0, 250.0),
    D("trk", "w_max_deg_s", trk_w_max, 1, DEG, 1.0, 90.0),
    D("trk", "d_max_mm", trk_d_max, 1, 1e-3, 1.0, 200.0),
    D("trk", "patient_v_max_mm_s", trk_v_patient_max, 1, 1e-3, 1.0, 500.0),
    D("trk", "hold_after_ms", trk_hold_after, 1, 1e-3, 1.0, 1000.0),
    D("trk", "extrapolate_max_ms", trk_extrap_max, 1, 1e-3, 0.0, 500.0),
    D("trk", "filter_alpha", trk_alpha, 1, 1.0, 0.01, 1.0),
    D("trk", "filter_beta", trk_beta, 1, 1.0, 0.001, 1.9),
    { "trk", "compensate", K_BOOL, OFF(trk_compensate), 1, 1, 0, 1, 0 },
    D("trk", "hold_fault_s", trk_hold_fault, 1, 1.0, 0.05, 60.0),
    D("control", "cmd_timeout_s", cmd_timeout, 1, 1.0, 0.001, 10.0),
    D("control", "ptp_kp", ptp_kp, 1, 1.0, 0.0, 1000.0),
    D("control", "lin_kp_pos", lin_kp_pos, 1, 1.0, 0.0, 1000.0),
    D("control", "lin_kp_ori", lin_kp_ori, 1, 1.0, 0.0, 1000.0),
    D("control", "lin_v_max_mm_s", lin_v_max, 1, 1e-3, 1.0, 1000.0),
    D("control", "ptp_tol_deg", ptp_tol, 1, DEG, 1e-4, 10.0),
    D("control", "lin_tol_mm", lin_tol_pos, 1, 1e-3, 1e-3, 100.0),
    D("control", "lin_tol_deg", lin_tol_ori, 1, DEG, 1e-4, 10.0),
    D("control", "hold_kp", hold_kp, 1, 1.0, 0.0, 1000.0),
    D("safety", "tracking_tol_deg_s", tracking_tol, 1, DEG, 0.1, 1000.0),
    D("safety", "tracking_time_s", tracking_time, 1, 1.0, 0.001, 10.0),
    D("safety", "overrun_limit", overrun_limit, 1, 1.0, 1.0, 1e6),
};

typedef struct {
    modicas_config cfg;
    const char *name;
    char *err;
    size_t errlen;
    int failed;
} load_ctx;

static int handle_key(void *user, const char *section, const char *name, const char *value)
{
    load_ctx *lc = user;
    const key_desc *k = NULL;
    for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++)
        if (strcmp(keys[i].section, section) == 0 && strcmp(keys[i].key, name) == 0) {
            k = &keys[i];
            break;
        }
#define FAIL(...)                                                              \
    do {                                                                       \
        char msg_[160];                                                        \
        snprintf(msg_, sizeof(msg_), __VA_ARGS__);                             \
        snprintf(lc->err, lc->errlen, "[%s] %s: %s", section, name, msg_);     \
        lc->failed = 1;                                                        \
        return 0;                                                              \
    } while (0)
    if (!k)
        FAIL("unknown key");
    unsigned char *base = (unsigned char *)&lc->cfg + k->offset;
    switch (k->type) {
    case K_DOUBLE: {
        double v[6];
        if (numlist_parse(value, k->count, v) != NUMLIST_OK)
            FAIL("expected %d number%s, got '%s'", k->count, k->count > 1 ? "s" : "", value);
        for (int i = 0; i < k->count; i++) {
            if (v[i] < k->min || v[i] > k->max)
                FAIL("%g is outside [%g, %g]", v[i], k->min, k->max);
            ((double *)base)[i] = v[i] * k->scale;
        }
        break;
    }
    case K_INT:
    case K_BOOL: {
        char *end;
        errno = 0;
        long v = strtol(value, &end, 10);
        if (end == value || *end != '\0' || errno == ERANGE)
            FAIL("expected an integer, got '%s'", value);
        if (v < (long)k->min || v > (long)k->max)
            FAIL("%ld is outside [%g, %g]", v, k->min, k->max);
        *(int *)base = (int)v;
        break;
    }
    case K_U64: {
        char *end;
        errno = 0;
        unsigned long long v = strtoull(value, &end, 10);
        if (end == value || *end != '\0' || errno == ERANGE || value[0] == '-')
            FAIL("expected a non-negative integer, got '%s'", value);
        *(uint64_t *)base = (uint64_t)v;
        break;
    }
    case K_STRING:
        if (strlen(value) >= k->size)
            FAIL("longer than %zu characters", k->size - 1);
        strcpy((char *)base, value);
        break;
    case K_CLOCK:
        if (strcasecmp(value, "sim") == 0)
            *(clock_mode *)base = CLOCK_MODE_SIM;
        else if (strcasecmp(value, "realtime") == 0)
            *(clock_mode *)base = CLOCK_MODE_REALTIME;
        else
            FAIL("expected 'sim' or 'realtime', got '%s'", value);
        break;
    case K_IK:
        if (strcasecmp(value, "dls") == 0)
            *(ik_method *)base = IK_DLS;
        else if (strcasecmp(value, "adjoint") == 0)
            *(ik_method *)base = IK_ADJOINT;
        else
            FAIL("expected 'dls' or 'adjoint', got '%s'", value);
        break;
    }
#undef FAIL
    return 1;
}

static int finish_load(modicas_config *c, load_ctx *lc, int rc, char *err, size_t errlen)
{
    if (rc == -1) {
        snprintf(err, errlen, "%s: cannot open: %s", lc->name, strerror(errno));
        return -1;
    }
    if (rc == -2) {
        snprintf(err, errlen, "%s: out of memory while parsing", lc->name);
        return -1;
    }
    if (rc > 0) {
        char inner[256];
        if (lc->failed)
            snprintf(inner, sizeof(inner), "%s", lc->err);
        else
            snprintf(inner, sizeof(inner), "syntax error");
        snprintf(err, errlen, "%s:%d: %s", lc->name, rc, inner);
        return -1;
    }
    char verr[256];
    if (config_validate(&lc->cfg, verr, sizeof(verr)) != 0) {
        snprintf(err, errlen, "%s: %s", lc->name, verr);
        return -1;
    }
    *c = lc->cfg;
    return 0;
}

int config_load(modicas_config *c, const char *path, char *err, size_t errlen)
{
    static char inner_err[256]; /* start-up only, never in the cycle */
    load_ctx lc = { *c, path, inner_err, sizeof(inner_err), 0 };
    int rc = ini_parse(path, handle_key, &lc);
    return finish_load(c, &lc, rc, err, errlen);
}

int config_load_string(modicas_config *c, const char *text, const char *name,
                       char *err, size_t errlen)
{
    char inner_err[256];
    load_ctx lc = { *c, name, inner_err, sizeof(inner_err), 0 };
    int rc = ini_parse_string(text, handle_key, &lc);
    return finish_load(c, &lc, rc, err, errlen);
}

int config_validate(const modicas_config *c, char *err, size_t errlen)
{
    for (int i = 0; i < 6; i++) {
        if (!(c->q_min[i] < c->q_max[i])) {
            snprintf(err, errlen, "[limits] joint %d: q_min_deg must be below q_max_deg", i + 1);
            return -1;
        }
        if (c->q_max[i] - c->q_min[i] <= 2 * c->joint_margin) {
            snprintf(err, errlen, "[limits] joint %d: range not larger than twice joint_margin_deg", i + 1);
            return -1;
        }
        if (c->q0[i] < c->q_min[i] + c->joint_margin || c->q0[i] > c->q_max[i] - c->joint_margin) {
            snprintf(err, errlen, "[hal] q0_deg: joint %d outside its limits (minus the margin)", i + 1);
            return -1;
        }
    }
    if (c->can_data_bitrate != 0 && c->can_data_bitrate < c->can_bitrate) {
        snprintf(err, errlen, "[hal] can_data_bitrate must be 0 (classic CAN) or at least can_bitrate");
        return -1;
    }
    for (const char *p = c->service_cpus; *p; p++) {
        if (!((*p >= '0' && *p <= '9') || *p == ' ' || *p == ',' || *p == '-')) {
            snprintf(err, errlen, "[executive] service_cpus: '%s' is not a CPU list "
                                  "(numbers and ranges, e.g. \"0 2-3\")", c->service_cpus);
            return -1;
        }
    }
    double period = 1.0 / c->rate_hz;
    if (c->cmd_timeout < 2 * period) {
        snprintf(err, errlen, "[control] cmd_timeout_s must be at least two control periods (%g s)", 2 * period);
        return -1;
    }
    double nav_period = c->nav_divider * period;
    if (c->nav_timeout > 0.0 &&
        c->nav_timeout < c->nav_latency + 2.0 / c->nav_rate_hz + 2.0 * nav_period) {
        snprintf(err, errlen,
                 "[loops] hpl_nav_timeout_ms must be 0 (off) or above the camera's latency plus two "
                 "frames and two loop periods (%g ms)",
                 1e3 * (c->nav_latency + 2.0 / c->nav_rate_hz + 2.0 * nav_period));
        return -1;
    }
    /* the redundancy check's (stamp, q) ring (nav/nav_check.h) must span the latency limit */
    if (c->nav_mismatch_latency > (NAV_CHECK_RING - 2) * period) {
        snprintf(err, errlen, "[nav] mismatch_latency_ms must be at most %g ms at this rate (the joint history)",
                 1e3 * (NAV_CHECK_RING - 2) * period);
        return -1;
    }
    double fts_rate = c->rate_hz / c->fts_divider;
    if (c->fts_cutoff_hz >= 0.45 * fts_rate) {
        snprintf(err, errlen, "[fts] cutoff_hz must be below 0.45 x the HPL-FTS rate (%g Hz)", 0.45 * fts_rate);
        return -1;
    }
    if (c->fts_bias_tau > 0.0 && c->fts_bias_tau < 10.0 / fts_rate) {
        snprintf(err, errlen, "[fts] bias_tau_s must be 0 or at least 10 HPL-FTS periods (%g s)", 10.0 / fts_rate);
        return -1;
    }
    if (c->coop_v_max > c->tcp_v_max) {
        snprintf(err, errlen, "[limits] coop_v_max_mm_s must not exceed tcp_v_max_mm_s");
        return -1;
    }
    return 0;
}
