/*
 * vf_spline.c - Catmull-Rom curve (B.6), arc-length table (B.2), closest
 * point by quadratic minimisation (appendix C). See vf_spline.h.
 */
#include "vf/vf_spline.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

/* 5-point Gauss-Legendre on [-1, 1]. */
static const double gl_x[5] = { -0.9061798459386640, -0.5384693101056831, 0.0,
                                0.5384693101056831, 0.9061798459386640 };
static const double gl_w[5] = { 0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                0.4786286704993665, 0.2369268850561891 };

static int segment_of(const vf_spline *s, double u, double *t)
{
    double umax = (double)(s->n - 1);
    if (!(u > 0.0))
        u = 0.0;
    if (u > umax)
        u = umax;
    int i = (int)floor(u);
    if (i > s->n - 2)
        i = s->n - 2;
    *t = u - (double)i;
    return i;
}

void vf_spline_eval_u(const vf_spline *s, double u, kin_vec3 *q, kin_vec3 *dq)
{
    double t;
    int i = segment_of(s, u, &t);
    const kin_vec3 *p0 = &s->e[i], *p1 = &s->e[i + 1], *p2 = &s->e[i + 2], *p3 = &s->e[i + 3];
    double t2 = t * t, t3 = t2 * t;
    /* (B.6) with the factor 1/2: coefficients of p_{i-1}, p_i, p_{i+1}, p_{i+2} */
    double b0 = 0.5 * (-t3 + 2.0 * t2 - t);
    double b1 = 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0);
    double b2 = 0.5 * (-3.0 * t3 + 4.0 * t2 + t);
    double b3 = 0.5 * (t3 - t2);
    for (int k = 0; k < 3; k++)
        q->v[k] = b0 * p0->v[k] + b1 * p1->v[k] + b2 * p2->v[k] + b3 * p3->v[k];
    if (dq) { /* (B.5) */
        double d0 = 0.5 * (-3.0 * t2 + 4.0 * t - 1.0);
        double d1 = 0.5 * (9.0 * t2 - 10.0 * t);
        double d2 = 0.5 * (-9.0 * t2 + 8.0 * t + 1.0);
        double d3 = 0.5 * (3.0 * t2 - 2.0 * t);
        for (int k = 0; k < 3; k++)
            dq->v[k] = d0 * p0->v[k] + d1 * p1->v[k] + d2 * p2->v[k] + d3 * p3->v[k];
    }
}

static double speed_u(const vf_spline *s, double u)
{
    kin_vec3 q, dq;
    vf_spline_eval_u(s, u, &q, &dq);
    return kin_v3_norm(&dq);
}

/* (B.8) over [a, b] inside one segment, Gauss-Legendre. */
static double arc_gl(const vf_spline *s, double a, double b)
{
    double c = 0.5 * (a + b), r = 0.5 * (b - a), sum = 0.0;
    for (int i = 0; i < 5; i++)
        sum += gl_w[i] * speed_u(s, c + r * gl_x[i]);
    return r * sum;
}

double vf_spline_arc_u(const vf_spline *s, double u)
{
    double umax = (double)(s->n - 1);
    if (!(u > 0.0))
        return 0.0;
    if (u > umax)
        u = umax;
    const double du = 1.0 / VF_ARC_PER_SEG;
    double sum = 0.0, a = 0.0;
    while (a + du < u) {
        sum += arc_gl(s, a, a + du);
        a += du;
    }
    return sum + arc_gl(s, a, u);
}

int vf_spline_init(vf_spline *s, const double (*pts)[3], int n)
{
    if (!s || !pts || n < 2 || n > VF_SPLINE_MAX_PTS)
        return KIN_EINVAL;
    for (int i = 0; i < n; i++) {
        if (!kin_all_finite(pts[i], 3))
            return KIN_EINVAL;
        if (i > 0) {
            double d2 = 0.0;
            for (int k = 0; k < 3; k++)
                d2 += (pts[i][k] - pts[i - 1][k]) * (pts[i][k] - pts[i - 1][k]);
            if (!(sqrt(d2) >= VF_SPLINE_MIN_GAP))
                return KIN_EINVAL;
        }
    }
    memset(s, 0, sizeof *s);
    s->n = n;
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++)
            s->e[i + 1].v[k] = pts[i][k];
    for (int k = 0; k < 3; k++) { /* reflected auxiliary points for (B.3) */
        s->e[0].v[k] = 2.0 * pts[0][k] - pts[1][k];
        s->e[n + 1].v[k] = 2.0 * pts[n - 1][k] - pts[n - 2][k];
    }

    /* No cusps: the tangent (5.29) must exist everywhere. */
    for (int i = 0; i < n - 1; i++) {
        kin_vec3 ch;
        kin_v3_sub(&s->e[i + 2], &s->e[i + 1], &ch);
        double chord = kin_v3_norm(&ch);
        for (int j = 0; j <= 32; j++)
            if (!(speed_u(s, i + j / 32.0) >= 0.01 * chord))
                return KIN_EINVAL;
    }

    /* (B.2) step 1: cumulative length at uniform u (in the u[] array for now) */
    const int m = VF_ARC_PER_SEG * (n - 1);
    const double du = 1.0 / VF_ARC_PER_SEG;
    double S[VF_ARC_MAX];
    S[0] = 0.0;
    for (int j = 0; j < m; j++)
        S[j + 1] = S[j] + arc_gl(s, j * du, (j + 1) * du);
    s->m = m;
    s->L = S[m];
    s->h = s->L / m;

    /* steps 2-3: the parameters of m + 1 equally spaced arc-length knots */
    int j = 0;
    for (int k = 0; k <= m; k++) {
        double target = k * s->h;
        double u;
        if (k == 0) {
            u = 0.0;
        } else if (k == m) {
            u = (double)(n - 1);
        } else {
            while (j < m - 1 && S[j + 1] <= target)
                j++;
            const double uj = j * du;
            double lo = uj, hi = (j + 1) * du;
            double seg = S[j + 1] - S[j];
            u = lo + (seg > 0.0 ? (target - S[j]) / seg : 0.5) * du;
            for (int it = 0; it < 30; it++) { /* safeguarded Newton */
                double F = S[j] + arc_gl(s, uj, u) - target;
                if (F > 0.0)
                    hi = u;
                else
                    lo = u > lo ? u : lo;
                if (fabs(F) < 1e-12 * s->L + 1e-15)
                    break;
                double sp = speed_u(s, u);
                double un = u - F / sp;
                if (!(un > lo && un < hi))
                    un = 0.5 * (lo + hi);
                u = un;
            }
        }
        s->u[k] = u;
        kin_vec3 dq;
        vf_spline_eval_u(s, u, &s->pk[k], &dq);
        s->duds[k] = 1.0 / kin_v3_norm(&dq);
    }
    return KIN_OK;
}

double vf_spline_u_of_s(const vf_spline *s, double sv, double *duds)
{
    if (!(sv > 0.0))
        sv = 0.0;
    if (sv > s->L)
        sv = s->L;
    int k = (int)floor(sv / s->h);
    if (k > s->m - 1)
        k = s->m - 1;
    if (k < 0)
        k = 0;
    double tau = (sv - k * s->h) / s->h;
    double u0 = s->u[k], u1 = s->u[k + 1], D = u1 - u0;
    double m0 = s->duds[k] * s->h, m1 = s->duds[k + 1] * s->h;
    if (D > 0.0) { /* Fritsch-Carlson: alpha^2 + beta^2 <= 9 keeps u(s) monotone */
        double a = m0 / D, b = m1 / D, r = a * a + b * b;
        if (r > 9.0) {
            double f = 3.0 / sqrt(r);
            m0 *= f;
            m1 *= f;
        }
    }
    double t2 = tau * tau, t3 = t2 * tau;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + tau, h01 = -2 * t3 + 3 * t2,
           h11 = t3 - t2;
    if (duds) {
        double d00 = 6 * t2 - 6 * tau, d10 = 3 * t2 - 4 * tau + 1, d01 = -6 * t2 + 6 * tau,
               d11 = 3 * t2 - 2 * tau;
        *duds = (d00 * u0 + d10 * m0 + d01 * u1 + d11 * m1) / s->h;
    }
    return h00 * u0 + h10 * m0 + h01 * u1 + h11 * m1;
}

void vf_spline_eval_s(const vf_spline *s, double sv, kin_vec3 *p, kin_vec3 *tangent)
{
    double u = vf_spline_u_of_s(s, sv, NULL);
    kin_vec3 dq;
    vf_spline_eval_u(s, u, p, &dq);
    if (tangent) /* (5.29) */
        kin_v3_scale(&dq, 1.0 / kin_v3_norm(&dq), tangent);
}

/* xi(s) of (5.28) / (C.1). */
static double xi(const vf_spline *s, const kin_vec3 *p0, double sv)
{
    kin_vec3 p, d;
    vf_spline_eval_s(s, sv, &p, NULL);
    kin_v3_sub(&p, p0, &d);
    return kin_v3_dot(&d, &d);
}

/* Appendix C around knot k: the quadratic minimisation (C.2)-(C.3) inside
 * [s_{k-1}, s_{k+1}]. Returns s^, *xi_out its xi. */
static double refine(const vf_spline *s, const kin_vec3 *p0, int k, double *xi_out)
{
    double lo = (k > 0 ? k - 1 : k) * s->h, hi = (k < s->m ? k + 1 : k) * s->h;
    if (hi > s->L)
        hi = s->L;
    double x[3], f[3];
    x[0] = lo;
    x[2] = hi;
    x[1] = (k > 0 && k < s->m) ? k * s->h : 0.5 * (lo + hi);
    for (int i = 0; i < 3; i++)
        f[i] = xi(s, p0, x[i]);
    const double tol = 1e-11;
    int best = 0;
    for (int i = 1; i < 3; i++)
        if (f[i] < f[best])
            best = i;
    for (int it = 0; it < 100; it++) {
        double s1 = x[0], s2 = x[1], s3 = x[2];
        double num = (s2 * s2 - s3 * s3) * f[0] + (s3 * s3 - s1 * s1) * f[1] +
                     (s1 * s1 - s2 * s2) * f[2];
        double den = (s2 - s3) * f[0] + (s3 - s1) * f[1] + (s1 - s2) * f[2];
        double vol = (s1 - s2) * (s2 - s3) * (s3 - s1);
        double sn;
        int ok = vol != 0.0 && (-den / vol) > 0.0; /* leading coefficient > 0: convex */
        if (ok) {
            sn = 0.5 * num / den; /* (C.3) */
            ok = sn >= lo && sn <= hi && isfinite(sn);
        }
        if (!ok) {
            /* golden-section step into the larger gap beside the best point */
            double xb = x[best], l = lo, r = hi;
            for (int i = 0; i < 3; i++) {
                if (x[i] < xb && x[i] > l)
                    l = x[i];
                if (x[i] > xb && x[i] < r)
                    r = x[i];
            }
            sn = (xb - l > r - xb) ? xb - 0.381966 * (xb - l) : xb + 0.381966 * (r - xb);
        }
        double step = fabs(sn - x[best]);
        int dup = 0;
        for (int i = 0; i < 3; i++)
            if (fabs(sn - x[i]) < 1e-15)
                dup = 1;
        if (dup)
            break;
        double fn = xi(s, p0, sn);
        /* eliminate the point with the largest xi among the four (app. C) */
        int worst = 0;
        for (int i = 1; i < 3; i++)
            if (f[i] > f[worst])
                worst = i;
        if (fn < f[worst]) {
            x[worst] = sn;
            f[worst] = fn;
        }
        best = 0;
        for (int i = 1; i < 3; i++)
            if (f[i] < f[best])
                best = i;
        if (step < tol && ok)
            break;
        /* all three points within tol: converged */
        double xmin = x[0], xmax = x[0];
        for (int i = 1; i < 3; i++) {
            if (x[i] < xmin)
                xmin = x[i];
            if (x[i] > xmax)
                xmax = x[i];
        }
        if (xmax - xmin < tol)
            break;
    }
    *xi_out = f[best];
    return x[best];
}

/* The best local minima of the samples in [k0, k1] (at most 3). */
static int sample_minima(const vf_spline *s, const kin_vec3 *p0, int k0, int k1, int out[3])
{
    double fbest[3];
    int nb = 0;
    double fprev = 0.0, fcur = 0.0, fnext = 0.0;
    for (int k = k0; k <= k1; k++) {
        kin_vec3 d;
        if (k == k0) {
            kin_v3_sub(&s->pk[k], p0, &d);
            fcur = kin_v3_dot(&d, &d);
        }
        if (k < k1) {
            kin_v3_sub(&s->pk[k + 1], p0, &d);
            fnext = kin_v3_dot(&d, &d);
        }
        int is_min = (k == k0 || fcur <= fprev) && (k == k1 || fcur <= fnext);
        if (is_min) { /* keep the best three */
            if (nb < 3) {
                out[nb] = k;
                fbest[nb] = fcur;
                nb++;
            } else {
                int w = 0;
                for (int i = 1; i < 3; i++)
                    if (fbest[i] > fbest[w])
                        w = i;
                if (fcur < fbest[w]) {
                    out[w] = k;
                    fbest[w] = fcur;
                }
            }
        }
        fprev = fcur;
        fcur = fnext;
    }
    return nb;
}

static void search(const vf_spline *s, const kin_vec3 *p0, int k0, int k1, double *s_best,
                   double *xi_best)
{
    int cand[3];
    int nc = sample_minima(s, p0, k0, k1, cand);
    *xi_best = INFINITY;
    *s_best = 0.0;
    for (int i = 0; i < nc; i++) {
        double f;
        double sv = refine(s, p0, cand[i], &f);
        if (f < *xi_best) {
            *xi_best = f;
            *s_best = sv;
        }
    }
}

void vf_spline_closest(const vf_spline *s, const kin_vec3 *p0, double s_hint, double hyst,
                       vf_spline_hit *out)
{
    double sg, fg;
    search(s, p0, 0, s->m, &sg, &fg);
    double sv = sg;
    if (s_hint >= 0.0) {
        int kh = (int)floor(s_hint / s->h + 0.5);
        int k0 = kh - 2 < 0 ? 0 : kh - 2, k1 = kh + 2 > s->m ? s->m : kh + 2;
        double sl, fl;
        search(s, p0, k0, k1, &sl, &fl);
        if (!(sqrt(fg) < sqrt(fl) - hyst))
            sv = sl; /* keep tracking the branch we are on */
    }
    out->s = sv;
    vf_spline_eval_s(s, sv, &out->p, &out->tangent);
    kin_vec3 d;
    kin_v3_sub(&out->p, p0, &d);
    out->dist = kin_v3_norm(&d);
}
