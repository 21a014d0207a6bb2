/*
 * kin_math.h - fixed-size linear algebra for the real-time cycle.
 *
 * What it is for: the 3x3 and 6x6 algebra that the kinematics, the damped
 * least squares and the adjoint Jacobian need, written by hand so that the
 * cycle is deterministic, allocates nothing and depends on no library.
 * Every routine here is checked against Eigen in tests/unit/test_kin_math.cpp.
 *
 * Contract (the whole library keeps it):
 *   - Types are plain structs of fixed arrays; nothing allocates.
 *   - Argument order: inputs first, output last.
 *   - Aliasing: an output may NOT alias an input unless the function's
 *     comment says "aliasing allowed".
 *   - Matrices are row-major: m[row][col].
 *   - Functions that can fail return an int status (KIN_OK or a negative
 *     KIN_E* code) and leave the output untouched on failure.
 *   - Units are whatever the caller puts in; nothing here converts.
 */
#ifndef MODICAS_KIN_MATH_H
#define MODICAS_KIN_MATH_H

#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes shared by all of firmware/kin. */
enum kin_status {
    KIN_OK = 0,
    KIN_EINVAL = -1,     /* argument out of its domain (NaN, Inf, negative length) */
    KIN_ENOTPD = -2,     /* matrix not symmetric positive definite (Cholesky pivot <= 0) */
    KIN_ESINGULAR = -3   /* configuration outside what the method handles (e.g. arm singular) */
};

typedef struct { double v[3]; } kin_vec3;
typedef struct { double v[6]; } kin_vec6;
typedef struct { double m[3][3]; } kin_mat3;
typedef struct { double m[6][6]; } kin_mat6;

/* ---- 3-vectors ---------------------------------------------------------- */
double kin_v3_dot(const kin_vec3 *a, const kin_vec3 *b);
double kin_v3_norm(const kin_vec3 *a);
void kin_v3_cross(const kin_vec3 *a, const kin_vec3 *b, kin_vec3 *out);
void kin_v3_add(const kin_vec3 *a, const kin_vec3 *b, kin_vec3 *out);   /* aliasing allowed */
void kin_v3_sub(const kin_vec3 *a, const kin_vec3 *b, kin_vec3 *out);   /* aliasing allowed */
void kin_v3_scale(const kin_vec3 *a, double s, kin_vec3 *out);          /* aliasing allowed */

/* ---- 3x3 matrices ------------------------------------------------------- */
void kin_m3_identity(kin_mat3 *out);
void kin_m3_mul(const kin_mat3 *a, const kin_mat3 *b, kin_mat3 *out);
void kin_m3_mul_tn(const kin_mat3 *a, const kin_mat3 *b, kin_mat3 *out); /* a^T b */
void kin_m3_mul_nt(const kin_mat3 *a, const kin_mat3 *b, kin_mat3 *out); /* a b^T */
void kin_m3_transpose(const kin_mat3 *a, kin_mat3 *out);
void kin_m3_mul_v(const kin_mat3 *a, const kin_vec3 *x, kin_vec3 *out);
void kin_m3_mul_tv(const kin_mat3 *a, const kin_vec3 *x, kin_vec3 *out); /* a^T x */
double kin_m3_det(const kin_mat3 *a);
/* Adjugate (transposed cofactor matrix): a * adj(a) = det(a) I, by cofactors
 * only, no division, so it is exact for singular a as well. */
void kin_m3_adjugate(const kin_mat3 *a, kin_mat3 *out);
/* Skew-symmetric matrix S(a) with S(a) b = a x b (appendix A, (A.6)). */
void kin_m3_skew(const kin_vec3 *a, kin_mat3 *out);

/* ---- 6-vectors and 6x6 matrices ----------------------------------------- */
double kin_v6_dot(const kin_vec6 *a, const kin_vec6 *b);
double kin_v6_norm(const kin_vec6 *a);
void kin_m6_mul_v(const kin_mat6 *a, const kin_vec6 *x, kin_vec6 *out);
void kin_m6_mul_tv(const kin_mat6 *a, const kin_vec6 *x, kin_vec6 *out); /* a^T x */
void kin_m6_mul(const kin_mat6 *a, const kin_mat6 *b, kin_mat6 *out);
/* out = a a^T + lambda I (symmetric). */
void kin_m6_aat_plus_lambda(const kin_mat6 *a, double lambda, kin_mat6 *out);

/*
 * Solve S y = b for symmetric positive definite S by Cholesky (S = L L^T).
 * Only the lower triangle of S is read. No inverse is formed.
 * Returns KIN_OK, KIN_ENOTPD if a pivot is <= 0 or not finite (y untouched).
 */
int kin_m6_cholesky_solve(const kin_mat6 *s, const kin_vec6 *b, kin_vec6 *y);

/* Finite check of a buffer of n doubles: 1 if every entry is finite. */
int kin_all_finite(const double *x, int n);

/* Parameter checks: 1 if x is finite and > 0, resp. >= 0 (NaN: 0). */
static inline int kin_positive(double x)
{
    return isfinite(x) && x > 0.0;
}
static inline int kin_nonneg(double x)
{
    return isfinite(x) && x >= 0.0;
}

/* The discrete braking envelope: the largest speed at distance d >= 0 from a
 * stop point from which a motion that slows by at most a dt per cycle (each
 * command held for one period dt) stops exactly there. From v = (n + f) a dt
 * (n whole, 0 <= f < 1) the fastest stop moves v, v - a dt, ..., f a dt for
 * one period each, then 0, and covers D(v) = a dt^2 ((n + 1) f + n (n + 1) / 2).
 * D is continuous and increasing; this returns its inverse at d. Because
 * D(v) = v dt + D(v - a dt), a motion at or below the envelope is still there
 * in the next cycle after slowing by at most a dt, and its last step lands on
 * the stop point. d <= 0 or NaN: 0. Used by the safety layer's joint-limit
 * brake, the fixtures' hard walls and the adjoint's self-motion. */
double kin_brake_speed(double d, double a, double dt);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_KIN_MATH_H */
