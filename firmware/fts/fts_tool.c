/*
 * fts_tool.c - see fts_tool.h.
 */
#include "fts_tool.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/numlist.h"

void fts_tool_zero(fts_tool *t)
{
    memset(t, 0, sizeof(*t));
}

void fts_gravity_in_sensor(const kin_mat3 *base_R_ee, const kin_pose *ee_T_sensor,
                           const double g_base[3], double g_s[3])
{
    kin_vec3 gb = { { g_base[0], g_base[1], g_base[2] } }, ge, gs;
    kin_m3_mul_tv(base_R_ee, &gb, &ge);
    kin_m3_mul_tv(&ee_T_sensor->R, &ge, &gs);
    for (int i = 0; i < 3; i++)
        g_s[i] = gs.v[i];
}

void fts_tool_com_sensor(const fts_tool *t, const kin_pose *ee_T_sensor, double c_s[3])
{
    kin_vec3 ce = { { t->com[0], t->com[1], t->com[2] } }, d, cs;
    kin_v3_sub(&ce, &ee_T_sensor->p, &d);
    kin_m3_mul_tv(&ee_T_sensor->R, &d, &cs);
    for (int i = 0; i < 3; i++)
        c_s[i] = cs.v[i];
}

void fts_tool_load(double mass, const double c_s[3], const double g_s[3], double w[6])
{
    /* Heindl: the dead load is the weight m g at the centre of mass */
    kin_vec3 f = { { mass * g_s[0], mass * g_s[1], mass * g_s[2] } };
    kin_vec3 c = { { c_s[0], c_s[1], c_s[2] } }, m;
    kin_v3_cross(&c, &f, &m);
    for (int i = 0; i < 3; i++) {
        w[i] = f.v[i];
        w[i + 3] = m.v[i];
    }
}

/* ---- formatting ----------------------------------------------------------- */

int fts_tool_format(const fts_tool *t, const char *extra, char *buf, size_t len)
{
    if (!kin_all_finite(&t->mass, 1) || !kin_all_finite(t->com, 3) || !kin_all_finite(t->bias, 6))
        return FTS_TOOL_EINVAL;
    for (const char *c = t->name; *c; c++)
        if (*c == '\n' || *c == '\r' || *c == ';' || *c == '#')
            return FTS_TOOL_EINVAL;
    int n = snprintf(buf, len,
                     "; tool calibration (Heindl), written by modicas calibrate-tool; docs/fts.md\n"
                     "[tool]\n"
                     "name = %s\n"
                     "mass_kg = %.9g\n"
                     "com_mm = %.9g %.9g %.9g\n",
                     t->name, t->mass, t->com[0] * 1e3, t->com[1] * 1e3, t->com[2] * 1e3);
    if (n < 0 || (size_t)n >= len)
        return FTS_TOOL_ESPACE;
    size_t used = (size_t)n;
    if (t->has_bias) {
        n = snprintf(buf + used, len - used, "bias_n = %.9g %.9g %.9g\nbias_nm = %.9g %.9g %.9g\n",
                     t->bias[0], t->bias[1], t->bias[2], t->bias[3], t->bias[4], t->bias[5]);
        if (n < 0 || (size_t)n >= len - used)
            return FTS_TOOL_ESPACE;
        used += (size_t)n;
    }
    if (extra) {
        n = snprintf(buf + used, len - used, "%s", extra);
        if (n < 0 || (size_t)n >= len - used)
            return FTS_TOOL_ESPACE;
    }
    return FTS_TOOL_OK;
}

/* ---- parsing ----------------------------------------------------------------- */

typedef struct {
    fts_tool t;
    double C[6][6];
    unsigned seen;              /* bit per key */
    char msg[128];
    int status;
} parse_ctx;

enum { SEEN_MASS = 1, SEEN_COM = 2, SEEN_BIAS_N = 4, SEEN_BIAS_NM = 8 };

#define PFAIL(st, ...)                                                     \
    do {                                                                   \
        snprintf(pc->msg, sizeof(pc->msg), __VA_ARGS__);                   \
        pc->status = (st);                                                 \
        return 0;                                                          \
    } while (0)

static int tool_key(void *user, const char *section, const char *key, const char *value)
{
    parse_ctx *pc = user;
    if (strcasecmp(section, "tool") != 0)
        PFAIL(FTS_TOOL_EPARSE, "[%s] %s: unknown section (expected [tool])", section, key);
    if (strcasecmp(key, "name") == 0) {
        if (strlen(value) >= FTS_TOOL_NAME_LEN)
            PFAIL(FTS_TOOL_EINVAL, "[tool] name: longer than %d characters", FTS_TOOL_NAME_LEN - 1);
        strcpy(pc->t.name, value);
    } else if (strcasecmp(key, "mass_kg") == 0) {
        if (numlist_parse(value, 1, &pc->t.mass) != NUMLIST_OK)
            PFAIL(FTS_TOOL_EPARSE, "[tool] mass_kg: expected a number, got '%s'", value);
        if (pc->t.mass < 0.0 || pc->t.mass > FTS_TOOL_MASS_MAX)
            PFAIL(FTS_TOOL_EINVAL, "[tool] mass_kg: %g outside [0, %g]", pc->t.mass, FTS_TOOL_MASS_MAX);
        pc->seen |= SEEN_MASS;
    } else if (strcasecmp(key, "com_mm") == 0) {
        if (numlist_parse(value, 3, pc->t.com) != NUMLIST_OK)
            PFAIL(FTS_TOOL_EPARSE, "[tool] com_mm: expected 3 numbers, got '%s'", value);
        for (int i = 0; i < 3; i++)
            pc->t.com[i] *= 1e-3;
        pc->seen |= SEEN_COM;
    } else if (strcasecmp(key, "bias_n") == 0) {
        if (numlist_parse(value, 3, pc->t.bias) != NUMLIST_OK)
            PFAIL(FTS_TOOL_EPARSE, "[tool] bias_n: expected 3 numbers, got '%s'", value);
        pc->seen |= SEEN_BIAS_N;
    } else if (strcasecmp(key, "bias_nm") == 0) {
        if (numlist_parse(value, 3, pc->t.bias + 3) != NUMLIST_OK)
            PFAIL(FTS_TOOL_EPARSE, "[tool] bias_nm: expected 3 numbers, got '%s'", value);
        pc->seen |= SEEN_BIAS_NM;
    } else if (strcasecmp(key, "residual_n") == 0 || strcasecmp(key, "residual_nm") == 0 ||
               strcasecmp(key, "samples") == 0 || strcasecmp(key, "poses") == 0 ||
               strcasecmp(key, "sd_mass_kg") == 0 || strcasecmp(key, "sd_com_mm") == 0) {
        /* the estimate's quality, for people: not used by the firmware */
    } else {
        PFAIL(FTS_TOOL_EPARSE, "[tool] %s: unknown key", key);
    }
    return 1;
}

static int finish(int rc, parse_ctx *pc, const char *name, char *err, size_t errlen)
{
    if (rc == 0)
        return FTS_TOOL_OK;
    if (rc > 0 && pc->status != FTS_TOOL_OK) {
        snprintf(err, errlen, "%s:%d: %s", name, rc, pc->msg);
        return pc->status;
    }
    snprintf(err, errlen, "%s:%d: syntax error", name, rc);
    return FTS_TOOL_EPARSE;
}

int fts_tool_parse(const char *text, const char *name, fts_tool *t, char *err, size_t errlen)
{
    parse_ctx pc;
    memset(&pc, 0, sizeof(pc));
    int rc = finish(ini_parse_string(text, tool_key, &pc), &pc, name, err, errlen);
    if (rc != FTS_TOOL_OK)
        return rc;
    if ((pc.seen & (SEEN_MASS | SEEN_COM)) != (SEEN_MASS | SEEN_COM)) {
        snprintf(err, errlen, "%s: [tool] needs mass_kg and com_mm", name);
        return FTS_TOOL_EPARSE;
    }
    int nb = (pc.seen & SEEN_BIAS_N) != 0, nm = (pc.seen & SEEN_BIAS_NM) != 0;
    if (nb != nm) {
        snprintf(err, errlen, "%s: [tool] bias_n and bias_nm go together", name);
        return FTS_TOOL_EPARSE;
    }
    pc.t.has_bias = nb;
    *t = pc.t;
    return FTS_TOOL_OK;
}

static int calib_key(void *user, const char *section, const char *key, const char *value)
{
    parse_ctx *pc = user;
    if (strcasecmp(section, "sensor") != 0)
        PFAIL(FTS_TOOL_EPARSE, "[%s] %s: unknown section (expected [sensor])", section, key);
    int r = 0;
    if (strncasecmp(key, "row", 3) != 0 || key[3] < '1' || key[3] > '6' || key[4] != '\0')
        PFAIL(FTS_TOOL_EPARSE, "[sensor] %s: unknown key (row1 .. row6)", key);
    r = key[3] - '1';
    if (numlist_parse(value, 6, pc->C[r]) != NUMLIST_OK)
        PFAIL(FTS_TOOL_EPARSE, "[sensor] %s: expected 6 numbers, got '%s'", key, value);
    pc->seen |= 1u << r;
    return 1;
}

/* |det| of a 6x6 matrix by Gaussian elimination with partial pivoting. */
static double abs_det6(const double C[6][6])
{
    double a[6][6], det = 1.0;
    memcpy(a, C, sizeof(a));
    for (int k = 0; k < 6; k++) {
        int p = k;
        for (int i = k + 1; i < 6; i++)
            if (fabs(a[i][k]) > fabs(a[p][k]))
                p = i;
        if (a[p][k] == 0.0)
            return 0.0;
        if (p != k)
            for (int j = 0; j < 6; j++) {
                double tmp = a[k][j];
                a[k][j] = a[p][j];
                a[p][j] = tmp;
            }
        det *= a[k][k];
        for (int i = k + 1; i < 6; i++) {
            double f = a[i][k] / a[k][k];
            for (int j = k; j < 6; j++)
                a[i][j] -= f * a[k][j];
        }
    }
    return fabs(det);
}

int fts_calib_parse(const char *text, const char *name, double C[6][6], char *err, size_t errlen)
{
    parse_ctx pc;
    memset(&pc, 0, sizeof(pc));
    int rc = finish(ini_parse_string(text, calib_key, &pc), &pc, name, err, errlen);
    if (rc != FTS_TOOL_OK)
        return rc;
    if (pc.seen != 0x3Fu) {
        snprintf(err, errlen, "%s: [sensor] needs row1 .. row6", name);
        return FTS_TOOL_EPARSE;
    }
    if (abs_det6(pc.C) < 1e-12) {
        snprintf(err, errlen, "%s: [sensor] the calibration matrix is singular", name);
        return FTS_TOOL_EINVAL;
    }
    memcpy(C, pc.C, sizeof(pc.C));
    return FTS_TOOL_OK;
}

/* Start-up only: the whole file into buf (NUL-terminated). */
static int read_file(const char *path, char *buf, size_t len, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return FTS_TOOL_EIO;
    }
    size_t n = fread(buf, 1, len - 1, f);
    int bad = ferror(f), more = !feof(f) && fgetc(f) != EOF;
    fclose(f);
    if (bad) {
        snprintf(err, errlen, "%s: read error", path);
        return FTS_TOOL_EIO;
    }
    if (more) {
        snprintf(err, errlen, "%s: longer than %zu bytes", path, len - 1);
        return FTS_TOOL_EIO;
    }
    buf[n] = '\0';
    return FTS_TOOL_OK;
}

int fts_tool_load_file(const char *path, fts_tool *t, char *err, size_t errlen)
{
    char text[FTS_FILE_MAX];
    int rc = read_file(path, text, sizeof(text), err, errlen);
    return rc != FTS_TOOL_OK ? rc : fts_tool_parse(text, path, t, err, errlen);
}

int fts_calib_load_file(const char *path, double C[6][6], char *err, size_t errlen)
{
    char text[FTS_FILE_MAX];
    int rc = read_file(path, text, sizeof(text), err, errlen);
    return rc != FTS_TOOL_OK ? rc : fts_calib_parse(text, path, C, err, errlen);
}
