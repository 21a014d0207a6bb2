/*
 * fts_filter.c - see fts_filter.h.
 */
#include "fts_filter.h"

#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Second-order low-pass section 1 / (s^2/wc^2 + s/(Q wc) + 1) by the
 * bilinear transform s = (2/T)(z-1)/(z+1), pre-warped so that the analog
 * and digital responses agree at fc: K = tan(pi fc / fs). */
static fts_biquad section2(double K, double Q)
{
    double K2 = K * K, n = 1.0 / (1.0 + K / Q + K2);
    fts_biquad b;
    b.b0 = K2 * n;
    b.b1 = 2.0 * b.b0;
    b.b2 = b.b0;
    b.a1 = 2.0 * (K2 - 1.0) * n;
    b.a2 = (1.0 - K / Q + K2) * n;
    return b;
}

/* First-order section 1 / (s/wc + 1), same transform. */
static fts_biquad section1(double K)
{
    fts_biquad b;
    b.b0 = K / (1.0 + K);
    b.b1 = b.b0;
    b.b2 = 0.0;
    b.a1 = (K - 1.0) / (K + 1.0);
    b.a2 = 0.0;
    return b;
}

static void design_off(fts_lowpass_design_t *d, double fs)
{
    memset(d, 0, sizeof(*d));
    d->fs = fs;
}

int fts_lowpass_design(fts_lowpass_design_t *d, int order, double fc, double fs)
{
    design_off(d, fs);
    if (!isfinite(fs) || fs <= 0.0 || !isfinite(fc) || fc < 0.0 || fc >= 0.45 * fs)
        return FTS_FILTER_EINVAL;
    if (fc == 0.0)
        return FTS_FILTER_OK;
    if (order < 1 || order > FTS_LP_MAX_ORDER)
        return FTS_FILTER_EINVAL;
    d->order = order;
    d->fc = fc;
    double K = tan(M_PI * fc / fs);
    int k = 0;
    if (order % 2)
        d->sec[k++] = section1(K);
    /* Butterworth pole pairs: angle phi from the negative real axis,
     * Q = 1 / (2 cos phi); even n: phi = (2i-1) pi / (2n), odd n: i pi / n. */
    for (int i = 1; i <= order / 2; i++) {
        double phi = (order % 2) ? i * M_PI / order : (2 * i - 1) * M_PI / (2.0 * order);
        d->sec[k++] = section2(K, 1.0 / (2.0 * cos(phi)));
    }
    d->n_sections = k;
    return FTS_FILTER_OK;
}

/* Polynomial c0 + c1 z^-1 + c2 z^-2 at z = e^{jw}: value (re, im) and the
 * sum of k c_k z^-k (for the group delay). */
static void poly_eval(const double c[3], double w, double *re, double *im, double *dre, double *dim)
{
    *re = *im = *dre = *dim = 0.0;
    for (int k = 0; k < 3; k++) {
        double cr = c[k] * cos(k * w), ci = -c[k] * sin(k * w);
        *re += cr;
        *im += ci;
        *dre += k * cr;
        *dim += k * ci;
    }
}

int fts_lowpass_response(const fts_lowpass_design_t *d, double f, double *mag, double *delay)
{
    if (!isfinite(f) || f < 0.0 || f > 0.5 * d->fs)
        return FTS_FILTER_EINVAL;
    double w = 2.0 * M_PI * f / d->fs, m = 1.0, tau = 0.0; /* tau in samples */
    for (int s = 0; s < d->n_sections; s++) {
        const fts_biquad *q = &d->sec[s];
        const double b[3] = { q->b0, q->b1, q->b2 }, a[3] = { 1.0, q->a1, q->a2 };
        double br, bi, bdr, bdi, ar, ai, adr, adi;
        poly_eval(b, w, &br, &bi, &bdr, &bdi);
        poly_eval(a, w, &ar, &ai, &adr, &adi);
        double nb = br * br + bi * bi, na = ar * ar + ai * ai;
        m *= sqrt(nb / na);
        /* group delay of P(e^{jw}) = Re( sum k c_k z^-k / P ) [samples].
         * At a zero of B (z = -1: f = fs/2) the term is undefined: skip it. */
        if (nb > 1e-300)
            tau += (bdr * br + bdi * bi) / nb;
        tau -= (adr * ar + adi * ai) / na;
    }
    if (mag)
        *mag = m;
    if (delay)
        *delay = tau / d->fs;
    return FTS_FILTER_OK;
}

void fts_lowpass_init(fts_lowpass *lp, const fts_lowpass_design_t *d)
{
    memset(lp, 0, sizeof(*lp));
    lp->d = *d;
}

void fts_lowpass_reset(fts_lowpass *lp)
{
    memset(lp->s, 0, sizeof(lp->s));
    lp->primed = 0;
}

void fts_lowpass_step(fts_lowpass *lp, const double in[FTS_CH], double out[FTS_CH])
{
    double x[FTS_CH];
    memcpy(x, in, sizeof(x));
    for (int s = 0; s < lp->d.n_sections; s++) {
        const fts_biquad *q = &lp->d.sec[s];
        for (int c = 0; c < FTS_CH; c++) {
            double *st = lp->s[s][c];
            if (!lp->primed) {
                /* steady state for a constant input x (DC gain 1, y = x) */
                st[1] = (q->b2 - q->a2) * x[c];
                st[0] = (q->b1 - q->a1) * x[c] + st[1];
            }
            double y = q->b0 * x[c] + st[0];
            st[0] = q->b1 * x[c] - q->a1 * y + st[1];
            st[1] = q->b2 * x[c] - q->a2 * y;
            x[c] = y;
        }
    }
    lp->primed = 1;
    memcpy(out, x, sizeof(x));
}

/* ---- moving mean -------------------------------------------------------- */

int fts_mean_init(fts_mean *m, int n)
{
    memset(m, 0, sizeof(*m));
    if (n < 1 || n > FTS_MEAN_MAX) {
        m->n = 1;
        return FTS_FILTER_EINVAL;
    }
    m->n = n;
    return FTS_FILTER_OK;
}

void fts_mean_reset(fts_mean *m)
{
    m->count = 0;
    m->head = 0;
}

void fts_mean_step(fts_mean *m, const double in[FTS_CH], double out[FTS_CH])
{
    memcpy(m->buf[m->head], in, sizeof(m->buf[0]));
    m->head = (m->head + 1) % m->n;
    if (m->count < m->n)
        m->count++;
    /* summed afresh every time (at most 16 x 6 adds): no running sum that
     * could accumulate rounding */
    for (int c = 0; c < FTS_CH; c++) {
        double acc = 0.0;
        for (int k = 0; k < m->count; k++)
            acc += m->buf[k][c];
        out[c] = acc / m->count;
    }
}
