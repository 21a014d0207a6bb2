/*
 * vf_spline.h - the reference trajectory of the GVF (thesis 5.8.7,
 * (5.26)-(5.30); appendix B: Catmull-Rom splines (B.1)-(B.6) and arc-length
 * parameterisation (B.7)-(B.8); appendix C: closest point by quadratic
 * minimisation (C.1)-(C.3)).
 *
 * Curve. n control points P_0..P_{n-1} (2 <= n <= VF_SPLINE_MAX_PTS); the
 * segment between P_i and P_{i+1} is (B.6) with tension 1/2,
 *     Q_i(t) = 1/2 [t^3 t^2 t 1] M [P_{i-1}; P_i; P_{i+1}; P_{i+2}],  t in [0, 1],
 * M = [-1 3 -3 1; 2 -5 4 -1; -1 0 1 0; 0 2 0 0]. (B.6) as printed lacks the
 * factor 1/2 (then Q(0) = 2 P_i); with it, (B.2) and (B.3) hold. The curve
 * passes through every control point; the two auxiliary end points that
 * (B.3) needs are the reflections P_{-1} = 2 P_0 - P_1 and
 * P_n = 2 P_{n-1} - P_{n-2} (the thesis leaves them open), so the end
 * tangents point along the first and last chords. u in [0, n - 1] is the
 * global curve parameter (segment floor(u), t = u - floor(u)).
 *
 * Arc length (B.2). (B.8) is integrated per 1/VF_ARC_PER_SEG of a segment
 * by 5-point Gauss-Legendre (error far below 1e-9 m for surgical paths);
 * the m + 1 = VF_ARC_PER_SEG (n - 1) + 1 equally spaced arc-length knots
 * s_k = k L / m get their curve parameters u_k by safeguarded Newton
 * iteration ((B.2), steps 1-3). Between knots, u(s) is the cubic Hermite
 * interpolant with slopes du/ds = 1 / |Q'(u_k)| (Fritsch-Carlson limited,
 * so monotone): P(s) = Q(u(s)) (B.7) lies exactly on the curve, and s is
 * arc length to the accuracy of the interpolant (about 1e-5 L: a few
 * micrometres on a 0.3 m path with the thesis's sinus; only the ends'
 * boundaries and telemetry use s, the geometry is exact).
 *
 * Closest point (5.27), (5.28), appendix C: xi(s) = |P(s) - p0|^2 is
 * sampled at the arc-length knots; around each of the (at most 3) best
 * local minima of the samples, the three knots s_{k-1}, s_k, s_{k+1} start
 * the quadratic interpolation (C.2), its minimum (C.3) replaces the worst of
 * the four points, until the step is below 1e-11 m. Safeguards the thesis
 * does not need to spell out: the bracket [s_{k-1}, s_{k+1}] is never left,
 * and a non-convex parabola (or one whose minimum falls outside) is replaced
 * by a golden-section step. With a hint (the last cycle's s), the local
 * minimum near the hint is kept unless the global one is nearer by more
 * than the hysteresis: the target does not jump between branches of a
 * curve that passes close to itself.
 *
 * Tangent (5.29): l_tan = Q'(u) / |Q'(u)|. Error (5.30): p(s^) - p_TCP.
 *
 * No heap: vf_spline is about 11 KB and lives in the caller's state.
 * vf_spline_init costs about 130 us for 32 points (the arc-length
 * table); a closest-point search a few microseconds.
 */
#ifndef MODICAS_VF_SPLINE_H
#define MODICAS_VF_SPLINE_H

#include "kin/kin_math.h"
#include "vf/vf_spec.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VF_ARC_PER_SEG 8
#define VF_ARC_MAX ((VF_SPLINE_MAX_PTS - 1) * VF_ARC_PER_SEG + 1)

typedef struct {
    int n;                              /* control points */
    kin_vec3 e[VF_SPLINE_MAX_PTS + 2];  /* P_{-1}, P_0 .. P_{n-1}, P_n */
    int m;                              /* arc-length segments (knots - 1) */
    double L;                           /* length (B.8) [m] */
    double h;                           /* knot spacing L / m [m] */
    double u[VF_ARC_MAX];               /* curve parameter at s_k */
    double duds[VF_ARC_MAX];            /* du/ds at s_k [1/m] */
    kin_vec3 pk[VF_ARC_MAX];            /* P(s_k) [m] */
} vf_spline;

/* A closest point. */
typedef struct {
    double s;          /* arc length of the closest point [m] */
    double dist;       /* |P(s) - p0| [m] */
    kin_vec3 p;        /* P(s) */
    kin_vec3 tangent;  /* (5.29), unit */
} vf_spline_hit;

/*
 * Builds the curve and its arc-length table. Returns KIN_OK, or KIN_EINVAL
 * (n out of range, non-finite point, consecutive points closer than
 * VF_SPLINE_MIN_GAP, or a cusp: |Q'| below 1 % of the segment's chord
 * somewhere). After an error s may be partly written and must not be used.
 */
int vf_spline_init(vf_spline *s, const double (*pts)[3], int n);

/* Q(u) and dQ/du (B.6), (B.5); u clamped to [0, n - 1]. dq may be NULL. */
void vf_spline_eval_u(const vf_spline *s, double u, kin_vec3 *q, kin_vec3 *dq);

/* u(s) (B.7) and du/ds; s clamped to [0, L]. duds may be NULL. */
double vf_spline_u_of_s(const vf_spline *s, double sv, double *duds);

/* P(s) (5.26) and the unit tangent (5.29); tangent may be NULL. */
void vf_spline_eval_s(const vf_spline *s, double sv, kin_vec3 *p, kin_vec3 *tangent);

/* Arc length of Q between u = 0 and u (B.8), by quadrature (for tests). */
double vf_spline_arc_u(const vf_spline *s, double u);

/* Closest point to p0 (5.27). s_hint < 0: global; else tracking with
 * hysteresis hyst [m] as described above. */
void vf_spline_closest(const vf_spline *s, const kin_vec3 *p0, double s_hint, double hyst,
                       vf_spline_hit *out);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_VF_SPLINE_H */
