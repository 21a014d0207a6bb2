/*
 * proto_text.c - see proto_text.h. The parser moved here from
 * firmware/core/scenario.c (issue 12); the fixture class builders are the
 * firmware's vf_spec_* helpers (firmware/vf/vf_spec.c) on the wire struct,
 * statement for statement, so that both give the same bits
 * (ProtoText.* in tests/unit/test_proto_wire.cpp checks it).
 */
#include "proto_text.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define DEG (M_PI / 180.0)

/* ---- a pose, R = Rz(yaw) Ry(pitch) Rx(roll) (kin_rpy_to_rot's formula) ---- */

typedef struct {
    double R[3][3];
    double p[3];
} pose;

static void rpy_to_rot(double roll, double pitch, double yaw, double R[3][3])
{
    const double cr = cos(roll), sr = sin(roll);
    const double cp = cos(pitch), sp = sin(pitch);
    const double cy = cos(yaw), sy = sin(yaw);
    R[0][0] = cy * cp;
    R[0][1] = cy * sp * sr - sy * cr;
    R[0][2] = cy * sp * cr + sy * sr;
    R[1][0] = sy * cp;
    R[1][1] = sy * sp * sr + cy * cr;
    R[1][2] = sy * sp * cr - cy * sr;
    R[2][0] = -sp;
    R[2][1] = cp * sr;
    R[2][2] = cp * cr;
}

static void pose_from_xyz_rpy(double x, double y, double z, double roll, double pitch,
                              double yaw, pose *T)
{
    rpy_to_rot(roll, pitch, yaw, T->R);
    T->p[0] = x;
    T->p[1] = y;
    T->p[2] = z;
}

/* ---- the fixture classes of 5.8 (vf_spec.c's helpers) ----------------------- */

static void fx_default(proto_fixture *s)
{
    memset(s, 0, sizeof *s);
    s->trans = PROTO_VF_T_FIXED;
    s->rot = PROTO_VF_R_FIXED;
    s->frame = PROTO_VF_FRAME_BASE;
    s->comp = PROTO_VF_COMP_AUTO;
    s->ik = PROTO_VF_IK_AUTO;
    s->n_exp = 1;
    for (int i = 0; i < 3; i++)
        s->target_R[4 * i] = 1.0;
    for (int i = 0; i < 6; i++) {
        s->c_u[i] = 1.0;
        s->c_v[i] = 0.0;
    }
    s->mu_e[0] = 1e-3;
    s->mu_e[1] = 1.0 * DEG;
    s->k_d = 0.9;          /* 5.9.2.1 */
    s->k_v[0] = 30.0;      /* (5.22); why these values: vf_spec_default() */
    s->k_v[1] = 10.0;
    s->e_thr[0] = 2e-3;
    s->e_thr[1] = 2.0 * DEG;
}

static void fx_set_target(proto_fixture *s, const pose *T)
{
    for (int i = 0; i < 3; i++) {
        s->target_p[i] = T->p[i];
        for (int j = 0; j < 3; j++)
            s->target_R[3 * i + j] = T->R[i][j];
    }
}

static void set3(double dst[3], const double src[3])
{
    dst[0] = src[0];
    dst[1] = src[1];
    dst[2] = src[2];
}

static void fx_target(proto_fixture *s, const pose *T)
{
    fx_default(s);
    fx_set_target(s, T);
    s->comp = PROTO_VF_COMP_MANUAL; /* 5.8.1: no autonomous compensation */
}

static void fx_axis(proto_fixture *s, const pose *T, const double l[3], double r_u, double mu_u)
{
    fx_default(s);
    fx_set_target(s, T);
    s->trans = PROTO_VF_T_LINE;
    set3(s->l[0], l);
    if (r_u > 0.0) {
        s->flags |= PROTO_VF_F_BOUND_U;
        s->r_u[0] = r_u;
        s->mu_u = mu_u;
    }
}

static void fx_rot_axis(proto_fixture *s, const pose *T, const double a[3], double r_ur,
                        double mu_ur)
{
    fx_default(s);
    fx_set_target(s, T);
    s->rot = PROTO_VF_R_AXIS;
    set3(s->a[0], a);
    if (r_ur > 0.0) {
        s->flags |= PROTO_VF_F_BOUND_UR;
        s->r_ur = r_ur;
        s->mu_ur = mu_ur;
    }
}

static void fx_plane_circle(proto_fixture *s, const pose *T, const double l1[3],
                            const double l2[3], double r, double mu)
{
    fx_default(s);
    fx_set_target(s, T);
    s->trans = PROTO_VF_T_PLANE;
    set3(s->l[0], l1);
    set3(s->l[1], l2);
    if (r > 0.0) {
        s->flags |= PROTO_VF_F_BOUND_U;
        s->r_u[0] = r;
        s->mu_u = mu;
    }
}

static void fx_plane_square(proto_fixture *s, const pose *T, const double l1[3],
                            const double l2[3], double r1, double r2, double mu)
{
    fx_plane_circle(s, T, l1, l2, r1, mu);
    s->flags |= PROTO_VF_F_BOUND_U | PROTO_VF_F_SQUARE;
    s->r_u[0] = r1;
    s->r_u[1] = r2;
    s->mu_u = mu;
}

static void fx_rot_two_axes(proto_fixture *s, const pose *T, const double a1[3],
                            const double a2[3], double r, double mu)
{
    fx_default(s);
    fx_set_target(s, T);
    s->rot = PROTO_VF_R_TWO_AXES;
    set3(s->a[0], a1);
    set3(s->a[1], a2);
    if (r > 0.0) {
        s->flags |= PROTO_VF_F_BOUND_UR;
        s->r_ur = r;
        s->mu_ur = mu;
    }
}

static void fx_tube(proto_fixture *s, const pose *T, const double l[3], double r_v, double mu_v,
                    double r_u, double mu_u)
{
    fx_axis(s, T, l, r_u, mu_u);
    s->trans = PROTO_VF_T_TUBE;
    s->r_v = r_v;
    s->mu_v = mu_v;
}

static void fx_cone(proto_fixture *s, const pose *T, const double l[3], double phi, double mu_v)
{
    fx_default(s);
    fx_set_target(s, T);
    s->trans = PROTO_VF_T_CONE;
    set3(s->l[0], l);
    s->cone_phi = phi;
    s->mu_v = mu_v;
}

static void fx_spline(proto_fixture *s, double R[3][3], const double (*pts)[3], int n,
                      double mu_u)
{
    fx_default(s);
    pose T;
    memcpy(T.R, R, sizeof T.R);
    T.p[0] = T.p[1] = T.p[2] = 0.0;
    if (n > 0 && n <= PROTO_VF_SPLINE_MAX_PTS)
        set3(T.p, pts[0]);
    fx_set_target(s, &T);
    s->trans = PROTO_VF_T_SPLINE;
    if (n < 0)
        n = 0;
    if (n > PROTO_VF_SPLINE_MAX_PTS)
        n = PROTO_VF_SPLINE_MAX_PTS;
    s->n_pts = (uint8_t)n;
    for (int i = 0; i < n; i++)
        set3(s->pts[i], pts[i]);
    s->mu_u = mu_u;
}

static void fx_free(proto_fixture *s)
{
    fx_default(s);
    s->trans = PROTO_VF_T_FREE;
    s->rot = PROTO_VF_R_FREE;
    s->comp = PROTO_VF_COMP_NONE;
}

/* ---- the command syntax ----------------------------------------------------------- */


typedef struct {
    char *const *tok;
    int n;
} tokens;

int proto_text_split(char *line, char **words, int max)
{
    int n = 0;
    char *save = NULL;
    for (char *p = strtok_r(line, " \t\r\n", &save); p && n < max;
         p = strtok_r(NULL, " \t\r\n", &save))
        words[n++] = p;
    return n;
}

/* A finite number; NaN/Inf and trailing junk are errors. */
int proto_text_number(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE)
        return -1;
    *out = v; /* NaN/Inf are passed on: plausibility reports them as NOT_FINITE */
    return 0;
}

/* At most `max` comma-separated numbers "V1,V2,..."; how many in *n. */
static int num_items(const char *s, double *out, int max, int *n)
{
    char buf[256];
    snprintf(buf, sizeof(buf), "%s", s);
    *n = 0;
    char *save = NULL;
    for (char *p = strtok_r(buf, ",", &save); p; p = strtok_r(NULL, ",", &save)) {
        if (*n >= max || proto_text_number(p, &out[*n]) != 0)
            return -1;
        (*n)++;
    }
    return 0;
}

/* "V" or "V1,V2,...,V6" */
static int num_list6(const char *s, double out[6])
{
    int n;
    if (num_items(s, out, 6, &n) != 0 || (n != 1 && n != 6))
        return -1;
    for (int i = n; i < 6; i++)
        out[i] = out[0];
    return 0;
}

/* Exactly `count` comma-separated numbers. */
static int num_list(const char *s, double *out, int count)
{
    int n;
    return num_items(s, out, count, &n) == 0 && n == count ? 0 : -1;
}

/* An option token after the positionals: `wait` (sets c->wait; returns 1)
 * or KEY=VALUE (split in place into *k and *v; returns 0); else -1. */
static int opt_token(char *tok, proto_command *c, const char **k, const char **v)
{
    if (strcasecmp(tok, "wait") == 0) {
        c->wait = 1;
        return 1;
    }
    char *eq = strchr(tok, '=');
    if (!eq)
        return -1;
    *eq = '\0';
    *k = tok;
    *v = eq + 1;
    return 0;
}

#define ERR(...) do { snprintf(err, errlen, __VA_ARGS__); return -1; } while (0)

static int need_nums(const tokens *t, int first, int count, double *out, char *err,
                     size_t errlen, const char *what)
{
    if (t->n - first < count)
        ERR("%s needs %d numbers, got %d", what, count, t->n - first);
    for (int i = 0; i < count; i++)
        if (proto_text_number(t->tok[first + i], &out[i]) != 0)
            ERR("%s: '%s' is not a number", what, t->tok[first + i]);
    return 0;
}

/* Trailing options key=value and the `wait` flag, after the positionals. */
static int parse_opts(tokens *t, int first, proto_command *c, char *err, size_t errlen)
{
    for (int i = first; i < t->n; i++) {
        const char *k, *v;
        int o = opt_token(t->tok[i], c, &k, &v);
        if (o == 1)
            continue;
        if (o != 0)
            ERR("unexpected argument '%s'", t->tok[i]);
        if (c->kind == PROTO_CMD_PTP && strcasecmp(k, "vmax") == 0) {
            if (num_list6(v, c->u.ptp.vmax) != 0)
                ERR("vmax: expected one value or six, comma-separated [deg/s]");
            for (int j = 0; j < 6; j++)
                c->u.ptp.vmax[j] *= DEG;
            c->u.ptp.has_profile |= 1;
        } else if (c->kind == PROTO_CMD_PTP && strcasecmp(k, "amax") == 0) {
            if (num_list6(v, c->u.ptp.amax) != 0)
                ERR("amax: expected one value or six, comma-separated [deg/s^2]");
            for (int j = 0; j < 6; j++)
                c->u.ptp.amax[j] *= DEG;
            c->u.ptp.has_profile |= 2;
        } else if (c->kind == PROTO_CMD_CVEL && strcasecmp(k, "frame") == 0) {
            if (strcasecmp(v, "base") == 0)
                c->u.cvel.frame = PROTO_FRAME_BASE;
            else if (strcasecmp(v, "tcp") == 0)
                c->u.cvel.frame = PROTO_FRAME_TCP;
            else
                ERR("frame: expected base or tcp");
        } else if (c->kind == PROTO_CMD_INIT && strcasecmp(k, "tcp") == 0) {
            if (num_list(v, c->u.config.tcp, 6) != 0)
                ERR("tcp: expected X,Y,Z,ROLL,PITCH,YAW [mm, deg]");
            for (int j = 0; j < 3; j++) {
                c->u.config.tcp[j] *= 1e-3;
                c->u.config.tcp[j + 3] *= DEG;
            }
        } else if (c->kind == PROTO_CMD_INIT && strcasecmp(k, "mass") == 0) {
            if (proto_text_number(v, &c->u.config.tool_mass) != 0)
                ERR("mass: expected a number [kg]");
        } else if (c->kind == PROTO_CMD_INIT && strcasecmp(k, "com") == 0) {
            if (num_list(v, c->u.config.tool_com, 3) != 0)
                ERR("com: expected X,Y,Z [mm]");
            for (int j = 0; j < 3; j++)
                c->u.config.tool_com[j] *= 1e-3;
        } else {
            ERR("unknown option '%s' for %s", k, proto_cmd_name(c->kind));
        }
    }
    if (c->kind == PROTO_CMD_PTP && c->u.ptp.has_profile && c->u.ptp.has_profile != 3)
        ERR("PTP: give both vmax= and amax= (the profile instance) or neither");
    return 0;
}

/* ---- GVF: the fixture classes of 5.8 at this edge (mm, deg) ---------------- */

static int unit3(const char *v, double out[3])
{
    if (num_list(v, out, 3) != 0)
        return -1;
    double n = sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
    if (!(n > 0.0) || !isfinite(n))
        return -1;
    for (int i = 0; i < 3; i++)
        out[i] /= n; /* directions are normalised here, at the edge */
    return 0;
}

static int parse_gvf(tokens *t, proto_command *c, char *err, size_t errlen)
{
    if (t->n < 2)
        ERR("GVF needs a class: target, axis, rotaxis, plane, square, rot2, tube, cone, spline, free");
    const char *cls = t->tok[1];
    /* collect the options first: the class helpers need them */
    double l[3] = { 0, 0, 1 }, l2[3] = { 1, 0, 0 }, a[3] = { 0, 0, 1 }, a2[3] = { 1, 0, 0 };
    double r = 0, r2 = 0, mu = 0, rv = 0, muv = 0, phi = 0, rur = 0, muur = 0;
    double at[6] = { 0 };
    int at_tcp = 1, have_mu = 0, have_muur = 0, have_muv = 0;
    int frame = -1, comp = -1, ik = -1;
    double kd = NAN, kv[2] = { NAN, NAN }, thr[2] = { NAN, NAN }, cu[6], cv[6];
    int have_cu = 0, have_cv = 0;
    double pts[PROTO_VF_SPLINE_MAX_PTS][3];
    int npts = 0;
    for (int i = 2; i < t->n; i++) {
        const char *k, *v;
        int o = opt_token(t->tok[i], c, &k, &v);
        if (o == 1)
            continue;
        if (o != 0)
            ERR("GVF: unexpected argument '%s'", t->tok[i]);
        double x;
        if (strcasecmp(k, "at") == 0) {
            if (strcasecmp(v, "tcp") == 0) {
                at_tcp = 1;
            } else if (num_list(v, at, 6) == 0) {
                at_tcp = 0;
            } else {
                ERR("GVF at: expected tcp or X,Y,Z,ROLL,PITCH,YAW [mm, deg]");
            }
        } else if (strcasecmp(k, "l") == 0) {
            if (unit3(v, l) != 0) ERR("GVF l: expected a non-zero direction X,Y,Z");
        } else if (strcasecmp(k, "l2") == 0) {
            if (unit3(v, l2) != 0) ERR("GVF l2: expected a non-zero direction X,Y,Z");
        } else if (strcasecmp(k, "a") == 0) {
            if (unit3(v, a) != 0) ERR("GVF a: expected a non-zero axis X,Y,Z");
        } else if (strcasecmp(k, "a2") == 0) {
            if (unit3(v, a2) != 0) ERR("GVF a2: expected a non-zero axis X,Y,Z");
        } else if (strcasecmp(k, "pts") == 0) {
            char buf[1024];
            snprintf(buf, sizeof(buf), "%s", v);
            char *save = NULL;
            for (char *p = strtok_r(buf, ";", &save); p; p = strtok_r(NULL, ";", &save)) {
                if (npts >= PROTO_VF_SPLINE_MAX_PTS)
                    ERR("GVF pts: at most %d points", PROTO_VF_SPLINE_MAX_PTS);
                if (num_list(p, pts[npts], 3) != 0)
                    ERR("GVF pts: expected X,Y,Z;X,Y,Z;... [mm]");
                for (int j = 0; j < 3; j++)
                    pts[npts][j] *= 1e-3;
                npts++;
            }
        } else if (strcasecmp(k, "frame") == 0) {
            if (strcasecmp(v, "base") == 0) frame = PROTO_VF_FRAME_BASE;
            else if (strcasecmp(v, "target") == 0) frame = PROTO_VF_FRAME_TARGET;
            else if (strcasecmp(v, "tcp") == 0) frame = PROTO_VF_FRAME_TCP;
            else ERR("GVF frame: expected base, target or tcp");
        } else if (strcasecmp(k, "comp") == 0) {
            if (strcasecmp(v, "none") == 0) comp = PROTO_VF_COMP_NONE;
            else if (strcasecmp(v, "manual") == 0) comp = PROTO_VF_COMP_MANUAL;
            else if (strcasecmp(v, "auto") == 0) comp = PROTO_VF_COMP_AUTO;
            else ERR("GVF comp: expected none, manual or auto");
        } else if (strcasecmp(k, "ik") == 0) {
            if (strcasecmp(v, "auto") == 0) ik = PROTO_VF_IK_AUTO;
            else if (strcasecmp(v, "dls") == 0) ik = PROTO_VF_IK_DLS;
            else if (strcasecmp(v, "adjoint") == 0) ik = PROTO_VF_IK_ADJOINT;
            else ERR("GVF ik: expected auto, dls or adjoint");
        } else if (strcasecmp(k, "kv") == 0) {
            if (num_list(v, kv, 2) != 0) ERR("GVF kv: expected POS,ORI [1/s]");
        } else if (strcasecmp(k, "thr") == 0) {
            if (num_list(v, thr, 2) != 0) ERR("GVF thr: expected MM,DEG");
            thr[0] *= 1e-3;
            thr[1] *= DEG;
        } else if (strcasecmp(k, "cu") == 0) {
            if (num_list6(v, cu) != 0) ERR("GVF cu: expected one value or six");
            have_cu = 1;
        } else if (strcasecmp(k, "cv") == 0) {
            if (num_list6(v, cv) != 0) ERR("GVF cv: expected one value or six");
            have_cv = 1;
        } else if (proto_text_number(v, &x) != 0) {
            ERR("GVF %s: '%s' is not a number", k, v);
        } else if (strcasecmp(k, "r") == 0) r = x * 1e-3;
        else if (strcasecmp(k, "r2") == 0) r2 = x * 1e-3;
        else if (strcasecmp(k, "mu") == 0) { mu = x * 1e-3; have_mu = 1; }
        else if (strcasecmp(k, "rv") == 0) rv = x * 1e-3;
        else if (strcasecmp(k, "muv") == 0) { muv = x * 1e-3; have_muv = 1; }
        else if (strcasecmp(k, "phi") == 0) phi = x * DEG;
        else if (strcasecmp(k, "rur") == 0) rur = x * DEG;
        else if (strcasecmp(k, "muur") == 0) { muur = x * DEG; have_muur = 1; }
        else if (strcasecmp(k, "kd") == 0) kd = x;
        else ERR("GVF: unknown option '%s'", k);
    }
    /* transition widths default to a fifth of their boundary */
    if (!have_mu) mu = 0.2 * r;
    if (!have_muur) muur = 0.2 * rur;
    if (!have_muv) muv = 0.2 * rv;
    pose T;
    pose_from_xyz_rpy(at[0] * 1e-3, at[1] * 1e-3, at[2] * 1e-3, at[3] * DEG, at[4] * DEG,
                      at[5] * DEG, &T);
    proto_fixture *s = &c->u.gvf;
    fx_default(s);
    if (strcasecmp(cls, "target") == 0) fx_target(s, &T);
    else if (strcasecmp(cls, "axis") == 0) fx_axis(s, &T, l, r, mu);
    else if (strcasecmp(cls, "rotaxis") == 0) fx_rot_axis(s, &T, a, rur, muur);
    else if (strcasecmp(cls, "plane") == 0) fx_plane_circle(s, &T, l, l2, r, mu);
    else if (strcasecmp(cls, "square") == 0) fx_plane_square(s, &T, l, l2, r, r2, mu);
    else if (strcasecmp(cls, "rot2") == 0) fx_rot_two_axes(s, &T, a, a2, rur, muur);
    else if (strcasecmp(cls, "tube") == 0) fx_tube(s, &T, l, rv, muv, r, mu);
    else if (strcasecmp(cls, "cone") == 0) fx_cone(s, &T, l, phi, muv);
    else if (strcasecmp(cls, "spline") == 0) {
        if (npts < 2)
            ERR("GVF spline: needs pts= with at least 2 points");
        fx_spline(s, T.R, (const double(*)[3])pts, npts, mu);
        at_tcp = 0; /* the curve is the reference; its orientation comes from at= */
    } else if (strcasecmp(cls, "free") == 0) fx_free(s);
    else ERR("GVF: unknown class '%s'", cls);
    if (at_tcp)
        s->flags |= PROTO_VF_F_TARGET_AT_TCP;
    if (frame >= 0) s->frame = (uint8_t)frame;
    if (comp >= 0) s->comp = (uint8_t)comp;
    if (ik >= 0) s->ik = (uint8_t)ik;
    if (!isnan(kd)) s->k_d = kd;
    if (!isnan(kv[0])) { s->k_v[0] = kv[0]; s->k_v[1] = kv[1]; }
    if (!isnan(thr[0])) { s->e_thr[0] = thr[0]; s->e_thr[1] = thr[1]; }
    if (have_cu) memcpy(s->c_u, cu, sizeof(cu));
    if (have_cv) memcpy(s->c_v, cv, sizeof(cv));
    c->instance = s->trans;
    return 0;
}

/* HAND off | HAND wrench FX FY FZ MX MY MZ | HAND switch 0|1, from token
 * `first` (the mode); *next: the first token after it. */
static int parse_hand(const tokens *t, int first, proto_text_hand *h, int *next, char *err,
                      size_t errlen)
{
    memset(h, 0, sizeof(*h));
    if (t->n <= first)
        ERR("HAND needs off, wrench or switch");
    const char *mode = t->tok[first];
    if (strcasecmp(mode, "off") == 0) {
        h->wrench_on = 0;
        *next = first + 1;
    } else if (strcasecmp(mode, "wrench") == 0) {
        h->wrench_on = 1;
        h->switch_pressed = 1;
        if (need_nums(t, first + 1, 6, h->wrench, err, errlen, "HAND wrench") != 0)
            return -1;
        for (int i = 0; i < 6; i++)
            if (!isfinite(h->wrench[i]))
                ERR("HAND wrench: values must be finite");
        *next = first + 7;
    } else if (strcasecmp(mode, "switch") == 0) {
        double v;
        if (need_nums(t, first + 1, 1, &v, err, errlen, "HAND switch") != 0)
            return -1;
        h->wrench_on = 0;
        if (v != 0.0 && v != 1.0)
            ERR("HAND switch: expected 0 or 1, got '%s'", t->tok[first + 1]);
        h->switch_pressed = v != 0.0;
        *next = first + 2;
    } else {
        ERR("HAND: unknown mode '%s'", mode);
    }
    return 0;
}

/* The simulated patient: still | breathe [A_MM [F_HZ]] | drift VX VY VZ |
 * shift DX DY DZ | pose X Y Z R P Y (mm, mm/s, Hz, deg), from token
 * `first`; SI out. */
static int parse_patient(const tokens *t, int first, proto_text_patient *p, int *next, char *err,
                         size_t errlen)
{
    memset(p, 0, sizeof(*p));
    if (t->n <= first)
        ERR("PATIENT needs still, breathe, drift, shift or pose");
    const char *mode = t->tok[first];
    double v[6];
    if (strcasecmp(mode, "still") == 0) {
        p->op = 0;
        *next = first + 1;
    } else if (strcasecmp(mode, "breathe") == 0) {
        p->op = 1;
        p->v[0] = 5e-3; /* the defaults: 5 mm at 0.2 Hz */
        p->v[1] = 0.2;
        int k = 0;
        while (k < 2 && first + 1 + k < t->n && proto_text_number(t->tok[first + 1 + k], &v[k]) == 0)
            k++;
        if (k >= 1)
            p->v[0] = v[0] * 1e-3;
        if (k >= 2)
            p->v[1] = v[1];
        *next = first + 1 + k;
    } else if (strcasecmp(mode, "drift") == 0 || strcasecmp(mode, "shift") == 0) {
        p->op = strcasecmp(mode, "drift") == 0 ? 2 : 3;
        if (need_nums(t, first + 1, 3, v, err, errlen, p->op == 2 ? "PATIENT drift" : "PATIENT shift") != 0)
            return -1;
        for (int i = 0; i < 3; i++)
            p->v[i] = v[i] * 1e-3;
        *next = first + 4;
    } else if (strcasecmp(mode, "pose") == 0) {
        p->op = 4;
        if (need_nums(t, first + 1, 6, v, err, errlen, "PATIENT pose") != 0)
            return -1;
        for (int i = 0; i < 3; i++) {
            p->v[i] = v[i] * 1e-3;
            p->v[3 + i] = v[3 + i] * DEG;
        }
        *next = first + 7;
    } else {
        ERR("PATIENT: unknown motion '%s' (still, breathe, drift, shift, pose)", mode);
    }
    for (int i = 0; i < 6; i++)
        if (!isfinite(p->v[i]))
            ERR("PATIENT: values must be finite");
    return 0;
}

/* The pointer's tip: X Y Z ROLL PITCH YAW (mm, deg), from token `first`. */
static int parse_pointer(const tokens *t, int first, double out[6], int *next, char *err,
                         size_t errlen)
{
    double v[6];
    if (need_nums(t, first, 6, v, err, errlen, "POINTER") != 0)
        return -1;
    for (int i = 0; i < 3; i++) {
        out[i] = v[i] * 1e-3;
        out[3 + i] = v[3 + i] * DEG;
    }
    for (int i = 0; i < 6; i++)
        if (!isfinite(out[i]))
            ERR("POINTER: values must be finite");
    *next = first + 6;
    return 0;
}

static int parse_cmd_tokens(tokens *t, proto_command *c, char *err, size_t errlen)
{
    memset(c, 0, sizeof(*c));
    if (t->n == 0)
        ERR("empty command");
    const char *name = t->tok[0];
    double v[12];
    int next = 1;
    if (strcasecmp(name, "INIT") == 0) {
        c->kind = PROTO_CMD_INIT;
        for (int i = 0; i < 6; i++)
            c->u.config.tcp[i] = NAN;
        c->u.config.tool_mass = NAN;
        for (int i = 0; i < 3; i++)
            c->u.config.tool_com[i] = NAN;
    } else if (strcasecmp(name, "START") == 0) {
        c->kind = PROTO_CMD_START;
    } else if (strcasecmp(name, "STOP") == 0) {
        c->kind = PROTO_CMD_STOP;
    } else if (strcasecmp(name, "ABORT") == 0) {
        c->kind = PROTO_CMD_ABORT;
    } else if (strcasecmp(name, "EXIT") == 0) {
        c->kind = PROTO_CMD_EXIT;
    } else if (strcasecmp(name, "RESET") == 0) {
        c->kind = PROTO_CMD_RESET;
    } else if (strcasecmp(name, "UNLOCK") == 0) {
        c->kind = PROTO_CMD_UNLOCK;
        if (t->n >= 2 && strcasecmp(t->tok[1], "lock") == 0) {
            next = 2; /* all zero: apply */
        } else if (t->n >= 7 && isdigit((unsigned char)t->tok[1][0])) {
            for (int i = 0; i < 6; i++) {
                if (strcmp(t->tok[1 + i], "0") != 0 && strcmp(t->tok[1 + i], "1") != 0)
                    ERR("UNLOCK: per-joint values must be 0 (apply) or 1 (release)");
                c->u.unlock.release[i] = (uint8_t)(t->tok[1 + i][0] - '0');
            }
            next = 7;
        } else {
            memset(c->u.unlock.release, 1, 6);
        }
    } else if (strcasecmp(name, "PTP") == 0) {
        c->kind = PROTO_CMD_PTP;
        if (need_nums(t, 1, 6, v, err, errlen, "PTP") != 0)
            return -1;
        for (int i = 0; i < 6; i++)
            c->u.ptp.q[i] = v[i] * DEG;
        next = 7;
    } else if (strcasecmp(name, "LIN") == 0) {
        c->kind = PROTO_CMD_LIN;
        c->instance = 1; /* roll-pitch-yaw instance */
        if (need_nums(t, 1, 6, v, err, errlen, "LIN") != 0)
            return -1;
        for (int i = 0; i < 3; i++)
            c->u.lin.p[i] = v[i] * 1e-3;
        for (int i = 0; i < 3; i++)
            c->u.lin.rpy[i] = v[3 + i] * DEG;
        next = 7;
    } else if (strcasecmp(name, "LINR") == 0) {
        c->kind = PROTO_CMD_LIN;
        c->instance = 0; /* rotation-matrix instance */
        if (need_nums(t, 1, 12, v, err, errlen, "LINR") != 0)
            return -1;
        for (int i = 0; i < 3; i++)
            c->u.lin.p[i] = v[i] * 1e-3;
        memcpy(c->u.lin.R, v + 3, sizeof(c->u.lin.R));
        next = 13;
    } else if (strcasecmp(name, "JVEL") == 0) {
        c->kind = PROTO_CMD_JVEL;
        if (need_nums(t, 1, 6, v, err, errlen, "JVEL") != 0)
            return -1;
        for (int i = 0; i < 6; i++)
            c->u.jvel.qd[i] = v[i] * DEG;
        next = 7;
    } else if (strcasecmp(name, "CVEL") == 0) {
        c->kind = PROTO_CMD_CVEL;
        if (need_nums(t, 1, 6, v, err, errlen, "CVEL") != 0)
            return -1;
        for (int i = 0; i < 3; i++) {
            c->u.cvel.twist[i] = v[i] * 1e-3;
            c->u.cvel.twist[i + 3] = v[i + 3] * DEG;
        }
        next = 7;
    } else if (strcasecmp(name, "GET") == 0) {
        c->kind = PROTO_CMD_GET;
        if (t->n < 2)
            ERR("GET needs a variable: joints, tcp, state, wrench, timing");
        const char *var = t->tok[1];
        if (strcasecmp(var, "joints") == 0) c->u.get.var = PROTO_VAR_JOINTS;
        else if (strcasecmp(var, "tcp") == 0) c->u.get.var = PROTO_VAR_TCP;
        else if (strcasecmp(var, "state") == 0) c->u.get.var = PROTO_VAR_STATE;
        else if (strcasecmp(var, "wrench") == 0) c->u.get.var = PROTO_VAR_WRENCH;
        else if (strcasecmp(var, "timing") == 0) c->u.get.var = PROTO_VAR_TIMING;
        else ERR("GET: unknown variable '%s'", var);
        c->instance = c->u.get.var;
        next = 2;
    } else if (strcasecmp(name, "SET") == 0) {
        c->kind = PROTO_CMD_SET;
        if (t->n < 2)
            ERR("SET needs a variable: ik, tcp, tool, hand, patient, pointer");
        const char *var = t->tok[1];
        if (strcasecmp(var, "ik") == 0) {
            c->u.set.var = PROTO_VAR_IK;
            if (t->n < 3)
                ERR("SET ik needs dls or adjoint");
            if (strcasecmp(t->tok[2], "dls") == 0) c->u.set.v[0] = 0;
            else if (strcasecmp(t->tok[2], "adjoint") == 0) c->u.set.v[0] = 1;
            else ERR("SET ik: expected dls or adjoint");
            next = 3;
        } else if (strcasecmp(var, "tcp") == 0) {
            c->u.set.var = PROTO_VAR_TCP;
            if (need_nums(t, 2, 6, v, err, errlen, "SET tcp") != 0)
                return -1;
            for (int i = 0; i < 3; i++) {
                c->u.set.v[i] = v[i] * 1e-3;
                c->u.set.v[i + 3] = v[i + 3] * DEG;
            }
            next = 8;
        } else if (strcasecmp(var, "tool") == 0) {
            c->u.set.var = PROTO_VAR_TOOL;
            if (need_nums(t, 2, 4, v, err, errlen, "SET tool") != 0)
                return -1;
            c->u.set.v[0] = v[0];
            for (int i = 0; i < 3; i++)
                c->u.set.v[1 + i] = v[1 + i] * 1e-3;
            next = 6;
        } else if (strcasecmp(var, "hand") == 0) {
            /* the simulated surgeon, the syntax of a HAND line */
            proto_text_hand h;
            memset(&h, 0, sizeof(h));
            if (parse_hand(t, 2, &h, &next, err, errlen) != 0)
                return -1;
            c->u.set.var = PROTO_VAR_HAND;
            c->u.set.v[0] = h.wrench_on ? 1.0 : 0.0;
            for (int i = 0; i < 6; i++)
                c->u.set.v[1 + i] = h.wrench[i];
            c->u.set.v[7] = h.switch_pressed;
        } else if (strcasecmp(var, "patient") == 0) {
            /* the simulated patient, the syntax of a PATIENT line */
            proto_text_patient p;
            if (parse_patient(t, 2, &p, &next, err, errlen) != 0)
                return -1;
            c->u.set.var = PROTO_VAR_PATIENT;
            c->u.set.v[0] = p.op;
            for (int i = 0; i < 6; i++)
                c->u.set.v[1 + i] = p.v[i];
        } else if (strcasecmp(var, "pointer") == 0) {
            /* the simulated pointer, the syntax of a POINTER line */
            c->u.set.var = PROTO_VAR_POINTER;
            if (parse_pointer(t, 2, c->u.set.v, &next, err, errlen) != 0)
                return -1;
        } else {
            ERR("SET: unknown variable '%s'", var);
        }
        c->instance = c->u.set.var;
    } else if (strcasecmp(name, "GVF") == 0) {
        c->kind = PROTO_CMD_GVF;
        return parse_gvf(t, c, err, errlen);
    } else if (strcasecmp(name, "TRK") == 0) {
        c->kind = PROTO_CMD_TRK;
        next = 1; /* no arguments; options: wait */
    } else {
        ERR("unknown command '%s'", name);
    }
    return parse_opts(t, next, c, err, errlen);
}

int proto_text_command_words(char **words, int n, proto_command *cmd, char *err, size_t errlen)
{
    tokens t = { words, n };
    return parse_cmd_tokens(&t, cmd, err, errlen);
}

int proto_text_command(const char *line, proto_command *cmd, char *err, size_t errlen)
{
    char buf[PROTO_TEXT_LINE_MAX];
    snprintf(buf, sizeof(buf), "%s", line ? line : "");
    char *hash = strchr(buf, '#');
    if (hash)
        *hash = '\0';
    char *words[PROTO_TEXT_MAX_WORDS];
    int n = proto_text_split(buf, words, PROTO_TEXT_MAX_WORDS);
    return proto_text_command_words(words, n, cmd, err, errlen);
}

int proto_text_hand_words(char *const *words, int n, int first, proto_text_hand *h, int *next,
                          char *err, size_t errlen)
{
    tokens t = { words, n };
    return parse_hand(&t, first, h, next, err, errlen);
}

int proto_text_patient_words(char *const *words, int n, int first, proto_text_patient *p, int *next,
                             char *err, size_t errlen)
{
    tokens t = { words, n };
    return parse_patient(&t, first, p, next, err, errlen);
}

int proto_text_pointer_words(char *const *words, int n, int first, double out[6], int *next,
                             char *err, size_t errlen)
{
    tokens t = { words, n };
    return parse_pointer(&t, first, out, next, err, errlen);
}

