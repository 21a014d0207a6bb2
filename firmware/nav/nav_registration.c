/*
 * nav_registration.c - see nav_registration.h.
 */
#include "nav_registration.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/numlist.h"

void nav_registration_clear(nav_registration *r)
{
    memset(r, 0, sizeof(*r));
    for (int i = 0; i < 3; i++) {
        r->base_T_cam.R.m[i][i] = 1.0;
        r->flange_T_marker.R.m[i][i] = 1.0;
        r->marker_T_image.R.m[i][i] = 1.0;
    }
    r->robot_residual_mm = NAN;
    r->robot_residual_deg = NAN;
    r->patient_fre_mm = NAN;
}

typedef struct {
    nav_registration r;
    unsigned seen;
    char msg[160];
    int status;
} parse_ctx;

enum {
    SEEN_BASE_CAM = 1u << 0,
    SEEN_FLANGE_MARKER = 1u << 1,
    SEEN_MARKER_IMAGE = 1u << 2,
    SEEN_ROBOT = 1u << 3,
    SEEN_PATIENT = 1u << 4
};

#define PFAIL(st, ...)                                                     \
    do {                                                                   \
        snprintf(pc->msg, sizeof(pc->msg), __VA_ARGS__);                   \
        pc->status = (st);                                                 \
        return 0;                                                          \
    } while (0)

/* 12 numbers -> a pose; the rotation checked and re-orthonormalised. */
static int parse_pose(parse_ctx *pc, const char *sec, const char *key, const char *value, kin_pose *T)
{
    double v[12];
    if (numlist_parse(value, 12, v) != NUMLIST_OK)
        PFAIL(NAV_REG_EPARSE, "[%s] %s: expected 12 numbers (row-major 3x4 [R | t], m)", sec, key);
    kin_mat3 R;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            R.m[i][j] = v[4 * i + j];
        T->p.v[i] = v[4 * i + 3];
        if (fabs(T->p.v[i]) > NAV_REG_MAX_TRANSLATION)
            PFAIL(NAV_REG_EINVAL, "[%s] %s: translation %g m beyond %g m", sec, key, T->p.v[i],
                  NAV_REG_MAX_TRANSLATION);
    }
    double dev = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double s = 0.0;
            for (int k = 0; k < 3; k++)
                s += R.m[k][i] * R.m[k][j];
            dev = fmax(dev, fabs(s - (i == j ? 1.0 : 0.0)));
        }
    double det = R.m[0][0] * (R.m[1][1] * R.m[2][2] - R.m[1][2] * R.m[2][1]) -
                 R.m[0][1] * (R.m[1][0] * R.m[2][2] - R.m[1][2] * R.m[2][0]) +
                 R.m[0][2] * (R.m[1][0] * R.m[2][1] - R.m[1][1] * R.m[2][0]);
    if (!(dev <= 1e-6) || !(det > 0.0))
        PFAIL(NAV_REG_EINVAL, "[%s] %s: not a rotation (|R^T R - I| = %.3g, det %.6g)", sec, key, dev, det);
    /* Gram-Schmidt on the rows: orthonormal to double precision. */
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < i; k++) {
            double d = 0.0;
            for (int j = 0; j < 3; j++)
                d += R.m[i][j] * R.m[k][j];
            for (int j = 0; j < 3; j++)
                R.m[i][j] -= d * R.m[k][j];
        }
        double n = sqrt(R.m[i][0] * R.m[i][0] + R.m[i][1] * R.m[i][1] + R.m[i][2] * R.m[i][2]);
        for (int j = 0; j < 3; j++)
            R.m[i][j] /= n;
    }
    T->R = R;
    return 1;
}

static int parse_text(parse_ctx *pc, const char *sec, const char *key, const char *value, char *dst,
                      size_t len)
{
    if (strlen(value) >= len)
        PFAIL(NAV_REG_EINVAL, "[%s] %s: longer than %zu characters", sec, key, len - 1);
    strcpy(dst, value);
    return 1;
}

static int parse_count(parse_ctx *pc, const char *sec, const char *key, const char *value, int *dst)
{
    double v;
    if (numlist_parse(value, 1, &v) != NUMLIST_OK || v != floor(v) || v < 0.0 || v > 1e6)
        PFAIL(NAV_REG_EPARSE, "[%s] %s: expected a count, got '%s'", sec, key, value);
    *dst = (int)v;
    return 1;
}

static int parse_nonneg(parse_ctx *pc, const char *sec, const char *key, const char *value, double *dst)
{
    if (numlist_parse(value, 1, dst) != NUMLIST_OK || !(*dst >= 0.0))
        PFAIL(NAV_REG_EPARSE, "[%s] %s: expected a number >= 0, got '%s'", sec, key, value);
    return 1;
}

static int on_key(void *user, const char *section, const char *key, const char *value)
{
    parse_ctx *pc = user;
    nav_registration *r = &pc->r;
    double ignored;
    int ignored_i;
    char date[NAV_REG_DATE_LEN];
    if (strcasecmp(section, "robot") == 0) {
        pc->seen |= SEEN_ROBOT;
        if (strcasecmp(key, "T_base_cam") == 0) {
            pc->seen |= SEEN_BASE_CAM;
            return parse_pose(pc, "robot", key, value, &r->base_T_cam);
        }
        if (strcasecmp(key, "T_flange_marker") == 0) {
            pc->seen |= SEEN_FLANGE_MARKER;
            return parse_pose(pc, "robot", key, value, &r->flange_T_marker);
        }
        if (strcasecmp(key, "method") == 0)
            return parse_text(pc, "robot", key, value, r->robot_method, sizeof(r->robot_method));
        if (strcasecmp(key, "poses") == 0)
            return parse_count(pc, "robot", key, value, &r->robot_poses);
        if (strcasecmp(key, "residual_mm") == 0)
            return parse_nonneg(pc, "robot", key, value, &r->robot_residual_mm);
        if (strcasecmp(key, "residual_deg") == 0)
            return parse_nonneg(pc, "robot", key, value, &r->robot_residual_deg);
        if (strcasecmp(key, "check_poses") == 0)
            return parse_count(pc, "robot", key, value, &ignored_i);
        if (strcasecmp(key, "check_mm") == 0 || strcasecmp(key, "check_deg") == 0 ||
            strcasecmp(key, "cross_check_mm") == 0 || strcasecmp(key, "cross_check_deg") == 0)
            return parse_nonneg(pc, "robot", key, value, &ignored);
        if (strcasecmp(key, "date") == 0)
            return parse_text(pc, "robot", key, value, date, sizeof(date));
        PFAIL(NAV_REG_EPARSE, "[robot] %s: unknown key", key);
    }
    if (strcasecmp(section, "patient") == 0) {
        pc->seen |= SEEN_PATIENT;
        if (strcasecmp(key, "T_marker_image") == 0) {
            pc->seen |= SEEN_MARKER_IMAGE;
            return parse_pose(pc, "patient", key, value, &r->marker_T_image);
        }
        if (strcasecmp(key, "method") == 0)
            return parse_text(pc, "patient", key, value, r->patient_method, sizeof(r->patient_method));
        if (strcasecmp(key, "fiducials") == 0)
            return parse_count(pc, "patient", key, value, &r->patient_fiducials);
        if (strcasecmp(key, "fre_mm") == 0)
            return parse_nonneg(pc, "patient", key, value, &r->patient_fre_mm);
        if (strcasecmp(key, "max_mm") == 0)
            return parse_nonneg(pc, "patient", key, value, &ignored);
        if (strcasecmp(key, "date") == 0)
            return parse_text(pc, "patient", key, value, date, sizeof(date));
        PFAIL(NAV_REG_EPARSE, "[patient] %s: unknown key", key);
    }
    PFAIL(NAV_REG_EPARSE, "[%s] %s: unknown section (expected [robot] or [patient])", section, key);
}

int nav_registration_parse(const char *text, const char *name, nav_registration *r, char *err,
                           size_t errlen)
{
    parse_ctx pc;
    memset(&pc, 0, sizeof(pc));
    nav_registration_clear(&pc.r);
    int rc = ini_parse_string(text, on_key, &pc);
    if (rc > 0 && pc.status != NAV_REG_OK) {
        snprintf(err, errlen, "%s:%d: %s", name, rc, pc.msg);
        return pc.status;
    }
    if (rc != 0) {
        snprintf(err, errlen, "%s:%d: syntax error", name, rc);
        return NAV_REG_EPARSE;
    }
    if (!(pc.seen & (SEEN_ROBOT | SEEN_PATIENT))) {
        snprintf(err, errlen, "%s: registers nothing (no [robot] or [patient] section)", name);
        return NAV_REG_EPARSE;
    }
    if ((pc.seen & SEEN_ROBOT) && (pc.seen & (SEEN_BASE_CAM | SEEN_FLANGE_MARKER)) !=
                                      (SEEN_BASE_CAM | SEEN_FLANGE_MARKER)) {
        snprintf(err, errlen, "%s: [robot] needs T_base_cam and T_flange_marker", name);
        return NAV_REG_EPARSE;
    }
    if ((pc.seen & SEEN_PATIENT) && !(pc.seen & SEEN_MARKER_IMAGE)) {
        snprintf(err, errlen, "%s: [patient] needs T_marker_image", name);
        return NAV_REG_EPARSE;
    }
    pc.r.has_robot = (pc.seen & SEEN_ROBOT) != 0;
    pc.r.has_patient = (pc.seen & SEEN_PATIENT) != 0;
    *r = pc.r;
    return NAV_REG_OK;
}

int nav_registration_load_file(const char *path, nav_registration *r, char *err, size_t errlen)
{
    char text[NAV_REG_FILE_MAX];
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return NAV_REG_EIO;
    }
    size_t n = fread(text, 1, sizeof(text) - 1, f);
    int bad = ferror(f), more = !feof(f) && fgetc(f) != EOF;
    fclose(f);
    if (bad) {
        snprintf(err, errlen, "%s: read error", path);
        return NAV_REG_EIO;
    }
    if (more) {
        snprintf(err, errlen, "%s: longer than %zu bytes", path, sizeof(text) - 1);
        return NAV_REG_EIO;
    }
    text[n] = '\0';
    return nav_registration_parse(text, path, r, err, errlen);
}
