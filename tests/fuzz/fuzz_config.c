/*
 * fuzz_config.c - libFuzzer harness for the INI configuration loader
 * (firmware/core/config.c: config_load_string, the libinih
 * ini_parse_string path; config_load reads a file through the same key
 * handler and validation). Built with clang, ASan and UBSan (mk/fuzz.mk);
 * seeds: config/modicasd.ini and variants (tests/fuzz/config/corpus),
 * regressions in tests/fuzz/config/regress.
 *
 * The input is the text of an INI file (up to the first NUL), loaded over
 * the defaults. Besides not crashing:
 *   - a refused file is reported as "fuzz.ini..." and leaves the
 *     configuration exactly as it was;
 *   - an accepted one passes config_validate, holds only finite numbers,
 *     terminated strings, valid enums, and the limits config/modicasd.ini
 *     documents (checked here from the documented ranges, in SI units);
 *   - loading is deterministic (twice from the defaults: the same bytes).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/config.h"

#define CHECK(x)                                                               \
    do {                                                                       \
        if (!(x)) {                                                            \
            fprintf(stderr, "fuzz_config: %s:%d: check failed: %s\n", __FILE__, \
                    __LINE__, #x);                                             \
            abort();                                                           \
        }                                                                      \
    } while (0)

#define MAX_TEXT 16384
#define DEG (M_PI / 180.0)

static char text[MAX_TEXT + 1];

static int terminated(const char *s, size_t size)
{
    return memchr(s, '\0', size) != NULL;
}

static int in(double v, double lo, double hi)
{
    return isfinite(v) && v >= lo && v <= hi;
}

/* The documented ranges (config/modicasd.ini), in SI units, with a relative
 * slack of 1e-12 for the unit conversion. */
static int in_si(double v, double lo, double hi)
{
    double s = 1e-12 * (fabs(lo) > fabs(hi) ? fabs(lo) : fabs(hi));
    return in(v, lo - s, hi + s);
}

static void check_accepted(const modicas_config *c)
{
    char err[300];
    CHECK(config_validate(c, err, sizeof err) == 0);
    CHECK(in(c->rate_hz, 10.0, 10000.0));
    CHECK(c->clock == CLOCK_MODE_SIM || c->clock == CLOCK_MODE_REALTIME);
    CHECK(in(c->pace, 0.0, 100.0));
    CHECK(c->rt_priority >= 1 && c->rt_priority <= 99);
    CHECK(c->rt_cpu >= -1 && c->rt_cpu <= 1023);
    CHECK(in(c->max_time, 0.0, 1e7));
    CHECK((c->loop_fts == 0 || c->loop_fts == 1) && (c->loop_nav == 0 || c->loop_nav == 1));
    CHECK(c->fts_divider >= 1 && c->fts_divider <= 1000);
    CHECK(c->nav_divider >= 1 && c->nav_divider <= 1000);
    CHECK(terminated(c->hal, sizeof c->hal) && terminated(c->model, sizeof c->model));
    CHECK(terminated(c->can_iface, sizeof c->can_iface));
    CHECK(terminated(c->fts_calib_file, sizeof c->fts_calib_file));
    CHECK(terminated(c->fts_tool_file, sizeof c->fts_tool_file));
    CHECK(terminated(c->nav_registration_file, sizeof c->nav_registration_file));
    for (int i = 0; i < 6; i++) {
        CHECK(in_si(c->q_min[i], -2 * M_PI, 2 * M_PI) && in_si(c->q_max[i], -2 * M_PI, 2 * M_PI));
        CHECK(c->q_min[i] < c->q_max[i]);
        CHECK(c->q0[i] >= c->q_min[i] && c->q0[i] <= c->q_max[i]);
        CHECK(in_si(c->qd_max[i], 0.1 * DEG, 360.0 * DEG));
        CHECK(in_si(c->qdd_max[i], 1.0 * DEG, 5000.0 * DEG));
        CHECK(in_si(c->tcp[i], i < 3 ? -1.0 : -2 * M_PI, i < 3 ? 1.0 : 2 * M_PI));
        CHECK(in_si(c->fts_sensor[i], i < 3 ? -1.0 : -2 * M_PI, i < 3 ? 1.0 : 2 * M_PI));
    }
    CHECK(in_si(c->joint_margin, 0.0, 30.0 * DEG));
    CHECK(in_si(c->tcp_v_max, 1e-3, 1.0) && in_si(c->tcp_a_max, 1e-3, 10.0));
    CHECK(in_si(c->tcp_w_max, DEG, 2 * M_PI) && in_si(c->tcp_alpha_max, DEG, 20 * M_PI));
    CHECK(in_si(c->coop_v_max, 1e-3, 0.25) && c->coop_v_max <= c->tcp_v_max);
    CHECK(in(c->tool_mass, 0.0, 20.0));
    CHECK(c->sim_tool_mass == -1.0 || in(c->sim_tool_mass, 0.0, 20.0));
    for (int i = 0; i < 3; i++)
        CHECK(in_si(c->tool_com[i], -1.0, 1.0) && in_si(c->sim_tool_com[i], -1.0, 1.0));
    CHECK(in_si(c->fts_noise_sigma, 0.0, 100.0) && in_si(c->fts_bias_drift, 0.0, 100.0));
    CHECK(in_si(c->nav_rate_hz, 1.0, 1000.0) && in_si(c->nav_noise_sigma, 0.0, 0.1));
    CHECK(in_si(c->nav_latency, 0.0, 1.0));
    CHECK(c->fts_mean_samples >= 1 && c->fts_mean_samples <= 16);
    CHECK(c->fts_filter_order >= 1 && c->fts_filter_order <= 4);
    /* the tremor filter is below Nyquist of its loop (with the margin the docs give) */
    CHECK(in(c->fts_cutoff_hz, 0.0, 200.0) && c->fts_cutoff_hz < 0.45 * c->rate_hz / c->fts_divider);
    CHECK(in(c->fts_tare_time, 0.0, 10.0) && in(c->fts_bias_tau, 0.0, 3600.0));
    CHECK(in(c->fts_bias_gate_f, 0.01, 100.0) && in(c->fts_bias_gate_t, 0.001, 10.0));
    CHECK(in(c->fts_overload_f, 1.0, 5000.0) && in(c->fts_overload_t, 0.1, 500.0));
    CHECK(in(c->fts_range_f, 1.0, 10000.0) && in(c->fts_range_t, 0.1, 1000.0));
    CHECK(in_si(c->fts_stale_time, 0.0, 1.0));
    CHECK(c->ik == IK_DLS || c->ik == IK_ADJOINT);
    /* a set point lives at least two control periods */
    CHECK(in(c->cmd_timeout, 0.001, 10.0) && c->cmd_timeout >= 2.0 / c->rate_hz);
    CHECK(in(c->ptp_kp, 0.0, 1000.0) && in(c->lin_kp_pos, 0.0, 1000.0));
    CHECK(in(c->lin_kp_ori, 0.0, 1000.0) && in(c->hold_kp, 0.0, 1000.0));
    CHECK(in_si(c->ptp_tol, 1e-4 * DEG, 10.0 * DEG) && in_si(c->lin_tol_pos, 1e-6, 0.1));
    CHECK(in_si(c->lin_tol_ori, 1e-4 * DEG, 10.0 * DEG));
    CHECK(in_si(c->tracking_tol, 0.1 * DEG, 1000.0 * DEG) && in(c->tracking_time, 0.001, 10.0));
    CHECK(in(c->overrun_limit, 1.0, 1e6));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > MAX_TEXT)
        return 0;
    memcpy(text, data, size);
    text[size] = '\0';
    modicas_config def, c, c2;
    config_defaults(&def);
    char err[300];
    err[0] = '\0';
    c = def;
    int rc = config_load_string(&c, text, "fuzz.ini", err, sizeof err);
    if (rc != 0) {
        CHECK(rc == -1);
        CHECK(strncmp(err, "fuzz.ini", 8) == 0 && strlen(err) > 9);
        CHECK(memcmp(&c, &def, sizeof c) == 0);
        return 0;
    }
    check_accepted(&c);
    c2 = def;
    CHECK(config_load_string(&c2, text, "fuzz.ini", err, sizeof err) == 0);
    CHECK(memcmp(&c, &c2, sizeof c) == 0);
    return 0;
}

/* The defaults themselves are a valid configuration. */
int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    modicas_config d;
    config_defaults(&d);
    check_accepted(&d);
    return 0;
}
