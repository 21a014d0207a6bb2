/*
 * tool_calib.c - see tool_calib.h.
 */
#include "tool_calib.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Gravity in the sensor frame: g_s = s_R_ee ee_R_base g_base (the
 * firmware's fts_gravity_in_sensor, the same two products). */
static void gravity_in_sensor(const kin_mat3 *base_R_ee, const kin_pose *ee_T_sensor,
                              const double g_base[3], double g_s[3])
{
    kin_vec3 gb = { { g_base[0], g_base[1], g_base[2] } }, ge, gs;
    kin_m3_mul_tv(base_R_ee, &gb, &ge);
    kin_m3_mul_tv(&ee_T_sensor->R, &ge, &gs);
    for (int i = 0; i < 3; i++)
        g_s[i] = gs.v[i];
}

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define DEG (M_PI / 180.0)

/* ---- normal equations ------------------------------------------------------- */

void tool_calib_reset(tool_calib_acc *a)
{
    memset(a, 0, sizeof(*a));
}

/* Adds row r (length n) with observation y: A^T A += r r^T, A^T y += r y. */
static void add_row(int n, double *AtA, double *Aty, double *yty, const double *r, double y)
{
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            AtA[i * n + j] += r[i] * r[j];
        Aty[i] += r[i] * y;
    }
    *yty += y * y;
}

int tool_calib_add(tool_calib_acc *a, const double g[3], const double w[6])
{
    if (!kin_all_finite(g, 3) || !kin_all_finite(w, 6))
        return TOOL_CALIB_EINVAL;
    for (int i = 0; i < 3; i++) {
        /* F_i = b_Fi + m g_i */
        double rf[4] = { 0, 0, 0, g[i] };
        rf[i] = 1.0;
        add_row(4, &a->AtA_f[0][0], a->Aty_f, &a->yty_f, rf, w[i]);
    }
    /* M = b_M + s x g: rows of -[g]x on s */
    const double sg[3][3] = { { 0.0, g[2], -g[1] }, { -g[2], 0.0, g[0] }, { g[1], -g[0], 0.0 } };
    for (int i = 0; i < 3; i++) {
        double rm[6] = { 0, 0, 0, sg[i][0], sg[i][1], sg[i][2] };
        rm[i] = 1.0;
        add_row(6, &a->AtA_m[0][0], a->Aty_m, &a->yty_m, rm, w[3 + i]);
    }
    a->n++;
    return TOOL_CALIB_OK;
}

int tool_calib_add_q(tool_calib_acc *a, const pa10_kin_params *kp, const kin_pose *ee_T_sensor,
                     const double g_base[3], const double q[6], const double w_s[6])
{
    pa10_fk fk;
    if (!kin_all_finite(g_base, 3) || pa10_fk_compute(kp, q, &fk) != KIN_OK)
        return TOOL_CALIB_EINVAL;
    double g_s[3];
    gravity_in_sensor(&fk.base_T_ee.R, ee_T_sensor, g_base, g_s);
    return tool_calib_add(a, g_s, w_s);
}

/* Cholesky A = L L^T of a symmetric n x n (n <= 6), in place in L.
 * Returns 0, or -1 if a pivot is not above tol * max diag(A). *ratio:
 * min pivot / max pivot (of L's diagonal, squared). */
static int cholesky(int n, const double *A, double *L, double *ratio)
{
    double dmax = 0.0;
    for (int i = 0; i < n; i++)
        if (A[i * n + i] > dmax)
            dmax = A[i * n + i];
    if (!(dmax > 0.0))
        return -1;
    memset(L, 0, sizeof(double) * (size_t)(n * n));
    double pmin = INFINITY, pmax = 0.0;
    for (int j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (int k = 0; k < j; k++)
            d -= L[j * n + k] * L[j * n + k];
        if (!(d > 1e-9 * dmax))
            return -1;
        if (d < pmin)
            pmin = d;
        if (d > pmax)
            pmax = d;
        double ljj = sqrt(d);
        L[j * n + j] = ljj;
        for (int i = j + 1; i < n; i++) {
            double s = A[i * n + j];
            for (int k = 0; k < j; k++)
                s -= L[i * n + k] * L[j * n + k];
            L[i * n + j] = s / ljj;
        }
    }
    *ratio = pmin / pmax;
    return 0;
}

/* Solves L L^T x = b. */
static void chol_solve(int n, const double *L, const double *b, double *x)
{
    double y[6];
    for (int i = 0; i < n; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++)
            s -= L[i * n + k] * y[k];
        y[i] = s / L[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = y[i];
        for (int k = i + 1; k < n; k++)
            s -= L[k * n + i] * x[k];
        x[i] = s / L[i * n + i];
    }
}

/* Diagonal of (L L^T)^-1: column k of the inverse is the solution for e_k. */
static void chol_inv_diag(int n, const double *L, double *diag)
{
    for (int k = 0; k < n; k++) {
        double e[6] = { 0 }, x[6];
        e[k] = 1.0;
        chol_solve(n, L, e, x);
        diag[k] = x[k];
    }
}

/* r^T r = y^T y - 2 x^T A^T y + x^T A^T A x (clamped at 0: rounding). */
static double rss(int n, const double *AtA, const double *Aty, double yty, const double *x)
{
    double s = yty;
    for (int i = 0; i < n; i++) {
        s -= 2.0 * x[i] * Aty[i];
        for (int j = 0; j < n; j++)
            s += x[i] * AtA[i * n + j] * x[j];
    }
    return s > 0.0 ? s : 0.0;
}

int tool_calib_solve(const tool_calib_acc *a, tool_calib_result *r)
{
    memset(r, 0, sizeof(*r));
    if (a->n < 2)
        return TOOL_CALIB_EFEW;
    double Lf[16], Lm[36], xf[4], xm[6], df[4], dm[6];
    if (cholesky(4, &a->AtA_f[0][0], Lf, &r->pivot_ratio_f) != 0 ||
        cholesky(6, &a->AtA_m[0][0], Lm, &r->pivot_ratio_m) != 0)
        return TOOL_CALIB_ERANK;
    chol_solve(4, Lf, a->Aty_f, xf);
    chol_solve(6, Lm, a->Aty_m, xm);
    chol_inv_diag(4, Lf, df);
    chol_inv_diag(6, Lm, dm);

    int eq = 3 * a->n;
    double rf = rss(4, &a->AtA_f[0][0], a->Aty_f, a->yty_f, xf);
    double rm = rss(6, &a->AtA_m[0][0], a->Aty_m, a->yty_m, xm);
    r->rms_force = sqrt(rf / eq);
    r->rms_torque = sqrt(rm / eq);
    /* unbiased variance of one equation's residual; 0 dof: no spread known */
    double vf = eq > 4 ? rf / (eq - 4) : 0.0, vm = eq > 6 ? rm / (eq - 6) : 0.0;
    r->n = a->n;
    r->mass = xf[3];
    r->sd_mass = sqrt(vf * df[3]);
    for (int i = 0; i < 3; i++) {
        r->bias[i] = xf[i];
        r->bias[3 + i] = xm[i];
        r->sd_bias[i] = sqrt(vf * df[i]);
        r->sd_bias[3 + i] = sqrt(vm * dm[i]);
    }
    if (!(r->mass > 0.0))
        return TOOL_CALIB_EMASS;
    for (int i = 0; i < 3; i++) {
        r->com_s[i] = xm[3 + i] / r->mass;
        r->sd_com[i] = sqrt(vm * dm[3 + i]) / r->mass;
    }
    return TOOL_CALIB_OK;
}

void tool_calib_to_tool(const tool_calib_result *r, const kin_pose *ee_T_sensor, const char *name,
                        tool_calib_tool *t)
{
    memset(t, 0, sizeof(*t));
    if (name) {
        strncpy(t->name, name, TOOL_CALIB_NAME_LEN - 1);
        t->name[TOOL_CALIB_NAME_LEN - 1] = '\0';
    }
    t->mass = r->mass;
    /* c_ee = ee_p_s + ee_R_s c_s */
    kin_vec3 cs = { { r->com_s[0], r->com_s[1], r->com_s[2] } }, ce;
    kin_m3_mul_v(&ee_T_sensor->R, &cs, &ce);
    kin_v3_add(&ce, &ee_T_sensor->p, &ce);
    for (int i = 0; i < 3; i++)
        t->com[i] = ce.v[i];
    memcpy(t->bias, r->bias, sizeof(t->bias));
    t->has_bias = 1;
}

int tool_calib_format_quality(const tool_calib_result *r, int poses, char *buf, size_t len)
{
    int n = snprintf(buf, len,
                     "residual_n = %.3g\nresidual_nm = %.3g\nsamples = %d\nposes = %d\n"
                     "sd_mass_kg = %.3g\nsd_com_mm = %.3g %.3g %.3g\n",
                     r->rms_force, r->rms_torque, r->n, poses, r->sd_mass, r->sd_com[0] * 1e3,
                     r->sd_com[1] * 1e3, r->sd_com[2] * 1e3);
    return n < 0 || (size_t)n >= len ? TOOL_CALIB_ESPACE : TOOL_CALIB_OK;
}

int tool_calib_format_tool(const tool_calib_tool *t, const char *extra, char *buf, size_t len)
{
    if (!kin_all_finite(&t->mass, 1) || !kin_all_finite(t->com, 3) || !kin_all_finite(t->bias, 6))
        return TOOL_CALIB_EINVAL;
    for (const char *c = t->name; *c; c++)
        if (*c == '\n' || *c == '\r' || *c == ';' || *c == '#')
            return TOOL_CALIB_EINVAL;
    int n = snprintf(buf, len,
                     "; tool calibration (Heindl), written by modicas calibrate-tool; docs/fts.md\n"
                     "[tool]\n"
                     "name = %s\n"
                     "mass_kg = %.9g\n"
                     "com_mm = %.9g %.9g %.9g\n",
                     t->name, t->mass, t->com[0] * 1e3, t->com[1] * 1e3, t->com[2] * 1e3);
    if (n < 0 || (size_t)n >= len)
        return TOOL_CALIB_ESPACE;
    size_t used = (size_t)n;
    if (t->has_bias) {
        n = snprintf(buf + used, len - used, "bias_n = %.9g %.9g %.9g\nbias_nm = %.9g %.9g %.9g\n",
                     t->bias[0], t->bias[1], t->bias[2], t->bias[3], t->bias[4], t->bias[5]);
        if (n < 0 || (size_t)n >= len - used)
            return TOOL_CALIB_ESPACE;
        used += (size_t)n;
    }
    if (extra) {
        n = snprintf(buf + used, len - used, "%s", extra);
        if (n < 0 || (size_t)n >= len - used)
            return TOOL_CALIB_ESPACE;
    }
    return TOOL_CALIB_OK;
}

/* ---- poses --------------------------------------------------------------------- */

/* Wrist offsets (W1, W2, W3) [deg] from home. At the default home
 * (0, 30, 90, 0, 60, 0) the flange points straight down; W2 tilts it in
 * the arm's plane (-90: horizontal, -135: 45 deg above horizontal), W1
 * swings the tilt sideways, W3 turns the sensor about its axis so that the
 * horizontal gravity directions sweep the sensor's x-y plane. The set was
 * chosen for the conditioning of both normal equations (docs/fts.md quotes
 * the pivot ratios) with |W2 offset| <= 135 deg, so that a tool of up to
 * ~0.2 m stays clear of the forearm. */
static const double pose_offsets_deg[TOOL_CALIB_DEFAULT_POSES][3] = {
    { 0, 0, 0 },        /* hanging straight down */
    { 0, -45, 0 },
    { 0, -90, 0 },      /* horizontal, four turns about the axis */
    { 0, -90, 90 },
    { 0, -90, 180 },
    { 0, -90, -90 },
    { 0, -135, 45 },    /* pointing 45 deg up */
    { 0, -135, -135 },
    { 90, -45, 0 },     /* tilted sideways */
    { -90, -45, 90 },
    { 90, -90, -45 },
    { -90, -90, 135 },
};

int tool_calib_poses(const double home[6], const double q_min[6], const double q_max[6],
                     double margin, double q_out[][6], int max, int *n)
{
    *n = 0;
    if (max < TOOL_CALIB_DEFAULT_POSES || !kin_all_finite(home, 6) || !kin_all_finite(q_min, 6) ||
        !kin_all_finite(q_max, 6) || !isfinite(margin) || margin < 0.0)
        return TOOL_CALIB_EINVAL;
    for (int k = 0; k < TOOL_CALIB_DEFAULT_POSES; k++) {
        for (int j = 0; j < 6; j++) {
            double q = home[j] + (j >= 3 ? pose_offsets_deg[k][j - 3] * DEG : 0.0);
            if (q < q_min[j] + margin || q > q_max[j] - margin) {
                *n = k;
                return TOOL_CALIB_ELIMIT;
            }
            q_out[k][j] = q;
        }
    }
    *n = TOOL_CALIB_DEFAULT_POSES;
    return TOOL_CALIB_OK;
}

/* ---- the procedure ------------------------------------------------------------------ */

int tool_calib_plan_default(tool_calib_plan *p, const pa10_kin_params *kp, const kin_pose *ee_T_sensor,
                            const double home[6], const double q_min[6], const double q_max[6],
                            double margin)
{
    memset(p, 0, sizeof(*p));
    p->settle_s = 0.5;
    p->collect_s = 1.0;
    p->g_base[2] = -9.81;
    p->ee_T_sensor = *ee_T_sensor;
    p->kin = *kp;
    return tool_calib_poses(home, q_min, q_max, margin, p->q, TOOL_CALIB_MAX_POSES, &p->n_poses);
}

void tool_calib_run_begin(tool_calib_run *r, const tool_calib_plan *p)
{
    memset(r, 0, sizeof(*r));
    r->plan = *p;
    tool_calib_reset(&r->acc);
    r->phase = p->n_poses > 0 ? TOOL_CALIB_MOVE : TOOL_CALIB_FAILED;
    r->status = p->n_poses > 0 ? TOOL_CALIB_OK : TOOL_CALIB_EINVAL;
}

const double *tool_calib_run_target(const tool_calib_run *r)
{
    if (r->phase == TOOL_CALIB_DONE || r->phase == TOOL_CALIB_FAILED)
        return NULL;
    return r->plan.q[r->pose];
}

static int run_fail(tool_calib_run *r, int status)
{
    r->phase = TOOL_CALIB_FAILED;
    r->status = status;
    return status;
}

int tool_calib_run_arrived(tool_calib_run *r, double t)
{
    if (r->phase != TOOL_CALIB_MOVE || !isfinite(t))
        return TOOL_CALIB_EINVAL;
    r->phase = TOOL_CALIB_SETTLE;
    r->t_mark = t;
    return TOOL_CALIB_OK;
}

int tool_calib_run_sample(tool_calib_run *r, double t, const double q[6], const double w_s[6])
{
    if (r->phase == TOOL_CALIB_FAILED)
        return r->status;
    if (!isfinite(t))
        return run_fail(r, TOOL_CALIB_EINVAL);
    if (r->phase == TOOL_CALIB_SETTLE && t >= r->t_mark + r->plan.settle_s) {
        r->phase = TOOL_CALIB_COLLECT;
        r->t_mark = t;
        r->samples_in_pose = 0;
    }
    if (r->phase != TOOL_CALIB_COLLECT)
        return TOOL_CALIB_OK;
    if (t >= r->t_mark + r->plan.collect_s) {
        r->pose++;
        r->phase = r->pose >= r->plan.n_poses ? TOOL_CALIB_DONE : TOOL_CALIB_MOVE;
        return TOOL_CALIB_OK;
    }
    int rc = tool_calib_add_q(&r->acc, &r->plan.kin, &r->plan.ee_T_sensor, r->plan.g_base, q, w_s);
    if (rc != TOOL_CALIB_OK)
        return run_fail(r, rc);
    r->samples_in_pose++;
    return TOOL_CALIB_OK;
}

int tool_calib_run_finish(const tool_calib_run *r, tool_calib_result *res)
{
    if (r->phase != TOOL_CALIB_DONE) {
        memset(res, 0, sizeof(*res));
        return TOOL_CALIB_EINVAL;
    }
    return tool_calib_solve(&r->acc, res);
}

const char *tool_calib_strerror(int status)
{
    switch (status) {
    case TOOL_CALIB_OK: return "ok";
    case TOOL_CALIB_EINVAL: return "invalid argument (non-finite value or wrong phase)";
    case TOOL_CALIB_EFEW: return "too few samples";
    case TOOL_CALIB_ERANK: return "the orientations do not determine bias, mass and centre of mass";
    case TOOL_CALIB_EMASS: return "estimated mass not positive";
    case TOOL_CALIB_ELIMIT: return "a calibration pose lies outside the joint limits";
    default: return "unknown error";
    }
}
