/*
 * kin_math.c - fixed-size linear algebra; see kin_math.h for the contract.
 */
#include "kin_math.h"

#include <math.h>

double kin_v3_dot(const kin_vec3 *a, const kin_vec3 *b)
{
    return a->v[0] * b->v[0] + a->v[1] * b->v[1] + a->v[2] * b->v[2];
}

double kin_v3_norm(const kin_vec3 *a)
{
    return sqrt(kin_v3_dot(a, a));
}

void kin_v3_cross(const kin_vec3 *a, const kin_vec3 *b, kin_vec3 *out)
{
    kin_vec3 r;
    r.v[0] = a->v[1] * b->v[2] - a->v[2] * b->v[1];
    r.v[1] = a->v[2] * b->v[0] - a->v[0] * b->v[2];
    r.v[2] = a->v[0] * b->v[1] - a->v[1] * b->v[0];
    *out = r;
}

void kin_v3_add(const kin_vec3 *a, const kin_vec3 *b, kin_vec3 *out)
{
    for (int i = 0; i < 3; i++)
        out->v[i] = a->v[i] + b->v[i];
}

void kin_v3_sub(const kin_vec3 *a, const kin_vec3 *b, kin_vec3 *out)
{
    for (int i = 0; i < 3; i++)
        out->v[i] = a->v[i] - b->v[i];
}

void kin_v3_scale(const kin_vec3 *a, double s, kin_vec3 *out)
{
    for (int i = 0; i < 3; i++)
        out->v[i] = a->v[i] * s;
}

void kin_m3_identity(kin_mat3 *out)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out->m[i][j] = (i == j) ? 1.0 : 0.0;
}

void kin_m3_mul(const kin_mat3 *a, const kin_mat3 *b, kin_mat3 *out)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out->m[i][j] = a->m[i][0] * b->m[0][j] + a->m[i][1] * b->m[1][j] +
                           a->m[i][2] * b->m[2][j];
}

void kin_m3_mul_tn(const kin_mat3 *a, const kin_mat3 *b, kin_mat3 *out)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out->m[i][j] = a->m[0][i] * b->m[0][j] + a->m[1][i] * b->m[1][j] +
                           a->m[2][i] * b->m[2][j];
}

void kin_m3_mul_nt(const kin_mat3 *a, const kin_mat3 *b, kin_mat3 *out)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out->m[i][j] = a->m[i][0] * b->m[j][0] + a->m[i][1] * b->m[j][1] +
                           a->m[i][2] * b->m[j][2];
}

void kin_m3_transpose(const kin_mat3 *a, kin_mat3 *out)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            out->m[i][j] = a->m[j][i];
}

void kin_m3_mul_v(const kin_mat3 *a, const kin_vec3 *x, kin_vec3 *out)
{
    for (int i = 0; i < 3; i++)
        out->v[i] = a->m[i][0] * x->v[0] + a->m[i][1] * x->v[1] + a->m[i][2] * x->v[2];
}

void kin_m3_mul_tv(const kin_mat3 *a, const kin_vec3 *x, kin_vec3 *out)
{
    for (int i = 0; i < 3; i++)
        out->v[i] = a->m[0][i] * x->v[0] + a->m[1][i] * x->v[1] + a->m[2][i] * x->v[2];
}

double kin_m3_det(const kin_mat3 *a)
{
    const double (*m)[3] = a->m;
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

void kin_m3_adjugate(const kin_mat3 *a, kin_mat3 *out)
{
    const double (*m)[3] = a->m;
    /* adj(a)[i][j] = cofactor[j][i] */
    out->m[0][0] = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    out->m[0][1] = m[0][2] * m[2][1] - m[0][1] * m[2][2];
    out->m[0][2] = m[0][1] * m[1][2] - m[0][2] * m[1][1];
    out->m[1][0] = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    out->m[1][1] = m[0][0] * m[2][2] - m[0][2] * m[2][0];
    out->m[1][2] = m[0][2] * m[1][0] - m[0][0] * m[1][2];
    out->m[2][0] = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    out->m[2][1] = m[0][1] * m[2][0] - m[0][0] * m[2][1];
    out->m[2][2] = m[0][0] * m[1][1] - m[0][1] * m[1][0];
}

void kin_m3_skew(const kin_vec3 *a, kin_mat3 *out)
{
    out->m[0][0] = 0.0;       out->m[0][1] = -a->v[2]; out->m[0][2] = a->v[1];
    out->m[1][0] = a->v[2];   out->m[1][1] = 0.0;      out->m[1][2] = -a->v[0];
    out->m[2][0] = -a->v[1];  out->m[2][1] = a->v[0];  out->m[2][2] = 0.0;
}

double kin_v6_dot(const kin_vec6 *a, const kin_vec6 *b)
{
    double s = 0.0;
    for (int i = 0; i < 6; i++)
        s += a->v[i] * b->v[i];
    return s;
}

double kin_v6_norm(const kin_vec6 *a)
{
    return sqrt(kin_v6_dot(a, a));
}

void kin_m6_mul_v(const kin_mat6 *a, const kin_vec6 *x, kin_vec6 *out)
{
    for (int i = 0; i < 6; i++) {
        double s = 0.0;
        for (int k = 0; k < 6; k++)
            s += a->m[i][k] * x->v[k];
        out->v[i] = s;
    }
}

void kin_m6_mul_tv(const kin_mat6 *a, const kin_vec6 *x, kin_vec6 *out)
{
    for (int i = 0; i < 6; i++) {
        double s = 0.0;
        for (int k = 0; k < 6; k++)
            s += a->m[k][i] * x->v[k];
        out->v[i] = s;
    }
}

void kin_m6_mul(const kin_mat6 *a, const kin_mat6 *b, kin_mat6 *out)
{
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) {
            double s = 0.0;
            for (int k = 0; k < 6; k++)
                s += a->m[i][k] * b->m[k][j];
            out->m[i][j] = s;
        }
}

void kin_m6_aat_plus_lambda(const kin_mat6 *a, double lambda, kin_mat6 *out)
{
    for (int i = 0; i < 6; i++)
        for (int j = 0; j <= i; j++) {
            double s = 0.0;
            for (int k = 0; k < 6; k++)
                s += a->m[i][k] * a->m[j][k];
            if (i == j)
                s += lambda;
            out->m[i][j] = s;
            out->m[j][i] = s;
        }
}

int kin_m6_cholesky_solve(const kin_mat6 *s, const kin_vec6 *b, kin_vec6 *y)
{
    double L[6][6];
    double inv_diag[6];

    /* S = L L^T, column by column (Cholesky-Banachiewicz). */
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j <= i; j++) {
            double sum = s->m[i][j];
            for (int k = 0; k < j; k++)
                sum -= L[i][k] * L[j][k];
            if (i == j) {
                /* Written as !(sum > 0) so that NaN fails too. */
                if (!(sum > 0.0) || !isfinite(sum))
                    return KIN_ENOTPD;
                L[i][i] = sqrt(sum);
                inv_diag[i] = 1.0 / L[i][i];
            } else {
                L[i][j] = sum * inv_diag[j];
            }
        }
    }
    /* Forward substitution L z = b, then back substitution L^T y = z. */
    double z[6];
    for (int i = 0; i < 6; i++) {
        double sum = b->v[i];
        for (int k = 0; k < i; k++)
            sum -= L[i][k] * z[k];
        z[i] = sum * inv_diag[i];
    }
    kin_vec6 r;
    for (int i = 5; i >= 0; i--) {
        double sum = z[i];
        for (int k = i + 1; k < 6; k++)
            sum -= L[k][i] * r.v[k];
        r.v[i] = sum * inv_diag[i];
    }
    *y = r;
    return KIN_OK;
}

int kin_all_finite(const double *x, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

double kin_brake_speed(double d, double a, double dt)
{
    if (!(d > 0.0))
        return 0.0;
    const double x = d / (a * dt * dt); /* distance in units of a dt^2 */
    double n = floor(0.5 * (sqrt(8.0 * x + 1.0) - 1.0));
    /* guard the floor against rounding: n (n + 1) / 2 <= x < (n + 1) (n + 2) / 2 */
    while (n > 0.0 && 0.5 * n * (n + 1.0) > x)
        n -= 1.0;
    while (0.5 * (n + 1.0) * (n + 2.0) <= x)
        n += 1.0;
    double f = (x - 0.5 * n * (n + 1.0)) / (n + 1.0);
    if (f > 1.0)
        f = 1.0;
    return (n + f) * a * dt;
}
