/*
 * kin_ik.c - damped least squares and adjoint Jacobian inversion.
 * See kin_ik.h for the contract and the case diagram.
 */
#include "kin_ik.h"

#include <math.h>
#include <stddef.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- Damped least squares ------------------------------------------------ */

void kin_dls_params_default(kin_dls_params *p)
{
    p->lambda0 = 1e-3;
    p->w_t = 4e-3;
}

double kin_dls_lambda(const kin_dls_params *p, double w)
{
    /* (6.34) */
    if (w >= p->w_t)
        return 0.0;
    double r = 1.0 - w / p->w_t;
    return p->lambda0 * r * r;
}

int kin_dls_solve(const kin_mat6 *J, const kin_vec6 *x, double lambda, kin_vec6 *qdot)
{
    if (!kin_all_finite(&J->m[0][0], 36) || !kin_all_finite(x->v, 6) ||
        !isfinite(lambda) || lambda < 0.0)
        return KIN_EINVAL;
    /* (6.28): qdot = J^T (J J^T + lambda I)^-1 x, the 6x6 system solved by
     * Cholesky; no inverse is formed. */
    kin_mat6 S;
    kin_vec6 y;
    kin_m6_aat_plus_lambda(J, lambda, &S);
    int rc = kin_m6_cholesky_solve(&S, x, &y);
    if (rc != KIN_OK)
        return rc;
    kin_m6_mul_tv(J, &y, qdot);
    return KIN_OK;
}

int pa10_ik_dls(const pa10_kin_params *kp, const pa10_fk *fk, pa10_point point,
                const kin_dls_params *dp, const kin_vec6 *x, kin_vec6 *qdot,
                double *lambda_out)
{
    if (!(dp->lambda0 >= 0.0) || !(dp->w_t > 0.0))
        return KIN_EINVAL;
    kin_mat6 J;
    pa10_jacobian(fk, point, &J);
    /* (6.33): w = sqrt(det(J J^T)) = |det J| for the square PA10 Jacobian */
    double w = fabs(pa10_det_jacobian(kp, fk));
    double lambda = kin_dls_lambda(dp, w);
    int rc = kin_dls_solve(&J, x, lambda, qdot);
    if (rc == KIN_OK && lambda_out)
        *lambda_out = lambda;
    return rc;
}

/* ---- Adjoint Jacobian ---------------------------------------------------- */

void kin_adjoint_params_default(kin_adjoint_params *p)
{
    p->qdot_max = 1.0;
    p->v_max = 0.25;
    p->eps_wrist = 1e-9;
    p->eps_type_b = 1e-6;
    p->dt = 0.0;
    p->qdd_self = 0.0;
}

void kin_adjoint_state_init(kin_adjoint_state *s)
{
    s->held = 0;
    s->type_b = 0;
    s->q4_target = 0.0;
}

/* Hysteresis of the memory (kin_ik.h): while a decision is held the band is
 * twice as wide, type B is kept up to 4 times its entry tolerance, and the
 * held zero is given up only when it is more than 90 + 30 deg away (the
 * other zero nearer by more than 60 deg). */
#define ADJ_BAND_EXIT 2.0
#define ADJ_TYPE_B_EXIT 4.0
#define ADJ_TARGET_MARGIN (M_PI / 6.0)

static int sgn(double x)
{
    return x < 0.0 ? -1 : 1;
}

static void scale6(const kin_vec6 *a, double k, kin_vec6 *out)
{
    for (int i = 0; i < 6; i++)
        out->v[i] = a->v[i] * k;
}


/* A regular pose: b from (6.52), sigma = sgn(det J) (6.59), qdot = sigma b n
 * (6.40), exact (6.53) or restricted (6.54). */
static void adj_regular(const pa10_wrist_jac *wj, const kin_vec6 *n, double n_norm,
                        double k_lim, double v, kin_adjoint_info *inf, kin_vec6 *out)
{
    inf->n_norm = n_norm;
    inf->sigma = sgn(wj->det); /* (6.59) */
    if (wj->det != 0.0 && n_norm <= k_lim * fabs(wj->det)) {
        inf->kind = ADJ_EXACT;                 /* (6.53) */
        inf->b = v / fabs(wj->det);
    } else if (n_norm > 0.0) {
        inf->kind = ADJ_RESTRICTED;            /* (6.54) */
        inf->b = k_lim * v / n_norm;
    } else {
        /* det = 0 and adj(J) u = 0 away from the wrist: an arm or
         * shoulder singularity with a type-B direction, which the thesis
         * leaves open (6.4.2). Do not move. */
        inf->kind = ADJ_RESTRICTED;
        inf->b = 0.0;
    }
    scale6(n, inf->sigma * inf->b, out);
}

/* Type B at the wrist singularity: cancel f_w (6.56)-(6.58); what stays is
 * n_B = [a ; -K t] with K = [0 0 -1; c4 s4 0; 0 0 0] (6.63), to be divided
 * by f_arm: (6.66) for the wrist rows. The wrist rows produce exactly the
 * part of the wrist's task t orthogonal to the singular direction d
 * (C(s5) [-K t] = t + g d for every s5: the first two columns of C do not
 * depend on s5), so away from s5 = 0 only the component g is left out. */
static void adj_type_b(const kin_vec3 *a, const kin_vec3 *t, double s4, double c4,
                       double f_arm, double k_lim, double v, kin_adjoint_info *inf,
                       kin_vec6 *out)
{
    kin_vec6 nb;
    for (int i = 0; i < 3; i++)
        nb.v[i] = a->v[i];
    nb.v[3] = t->v[2];
    nb.v[4] = -(c4 * t->v[0] + s4 * t->v[1]);
    nb.v[5] = 0.0;
    const double nb_norm = kin_v6_norm(&nb);
    inf->kind = ADJ_TYPE_B;
    inf->n_norm = nb_norm;
    inf->sigma = sgn(f_arm);
    if (f_arm != 0.0 && nb_norm <= k_lim * fabs(f_arm))
        inf->b = v / fabs(f_arm);       /* (6.58) */
    else if (nb_norm > 0.0)
        inf->b = k_lim * v / nb_norm;   /* (6.52) restriction */
    else
        inf->b = 0.0;
    scale6(&nb, inf->sigma * inf->b, out);
}

int pa10_ik_adjoint(const pa10_kin_params *kp, const pa10_fk *fk, pa10_point point,
                    const kin_adjoint_params *ap, const kin_vec6 *x, kin_vec6 *qdot,
                    kin_adjoint_info *info)
{
    return pa10_ik_adjoint_step(kp, fk, point, ap, x, qdot, info, NULL);
}

int pa10_ik_adjoint_step(const pa10_kin_params *kp, const pa10_fk *fk, pa10_point point,
                         const kin_adjoint_params *ap, const kin_vec6 *x, kin_vec6 *qdot,
                         kin_adjoint_info *info, kin_adjoint_state *st)
{
    if (!kin_all_finite(x->v, 6) || !(ap->qdot_max > 0.0) || !(ap->v_max > 0.0) ||
        !(ap->eps_wrist >= 0.0) || !(ap->eps_type_b >= 0.0) || !(ap->dt >= 0.0) ||
        !(ap->qdd_self >= 0.0) || !isfinite(ap->qdd_self))
        return KIN_EINVAL;

    kin_adjoint_info inf = { ADJ_ZERO, 0.0, 0.0, 1, 0.0 };
    kin_vec6 out = { { 0 } };
    kin_adjoint_state ns;
    if (st)
        ns = *st;
    else
        kin_adjoint_state_init(&ns);

    pa10_wrist_jac wj;
    pa10_wrist_jacobian(kp, fk, point, &wj);
    inf.det = wj.det;

    /* (6.35): x = v u */
    const double v = kin_v6_norm(x);
    if (v == 0.0) {
        *qdot = out;
        if (info)
            *info = inf;
        return KIN_OK;
    }
    kin_vec6 u;
    scale6(x, 1.0 / v, &u);

    /* The direction as a twist of the wrist centre in frame 3:
     * u' = T^-1 Rb^T u (see pa10_adjugate). */
    kin_vec3 uv = { { u.v[0], u.v[1], u.v[2] } }, uw = { { u.v[3], u.v[4], u.v[5] } };
    kin_vec3 a3, w3, rxw;
    kin_m3_mul_tv(&fk->R3, &uv, &a3);
    kin_m3_mul_tv(&fk->R3, &uw, &w3);
    kin_v3_cross(&wj.r3, &w3, &rxw);
    kin_v3_add(&a3, &rxw, &a3);             /* u'_v: velocity of the wrist centre */

    /* adj(3J) u' = [f_w a ; adj(C) t] with a = adj(A) u'_v and
     * t = f_a u'_w - B a  (= f_a times the angular velocity the wrist joints
     * must add). */
    kin_mat3 adjA, adjC;
    kin_m3_adjugate(&wj.A, &adjA);
    kin_m3_adjugate(&wj.C, &adjC);
    kin_vec3 a, t, Ba, ct;
    kin_m3_mul_v(&adjA, &a3, &a);
    kin_m3_mul_v(&wj.B, &a, &Ba);
    for (int i = 0; i < 3; i++)
        t.v[i] = wj.f_arm * w3.v[i] - Ba.v[i];
    kin_m3_mul_v(&adjC, &t, &ct);

    kin_vec6 n; /* (6.48) up to the sign (-1)^n: n = adj(J) u */
    for (int i = 0; i < 3; i++) {
        n.v[i] = wj.f_wrist * a.v[i];
        n.v[i + 3] = ct.v[i];
    }
    const double n_norm = kin_v6_norm(&n);
    /* (6.52) threshold: the exact solution v adj(J) u / det J has norm
     * v ||n|| / |det|; it is allowed while ||n|| / |det| <= qdmax / vmax.
     * Compared without dividing by det. */
    const double k_lim = ap->qdot_max / ap->v_max;

    const double s4 = fk->s[3], c4 = fk->c[3];
    const double band = ns.held ? ADJ_BAND_EXIT * ap->eps_wrist : ap->eps_wrist;
    if (fabs(wj.f_wrist) > band) {
        adj_regular(&wj, &n, n_norm, k_lim, v, &inf, &out);
        kin_adjoint_state_init(&ns);
    } else if (!st) {
        /* At the wrist singularity. Split adj(C) = s5 K + adjbar(C) (6.62)-
         * (6.64): adj(C) t = s5 K t + g [-c5, 0, 1]^T with the singular
         * component g = s4 t_x - c4 t_y (t along d = (-s4, c4, 0)). */
        const double g = s4 * t.v[0] - c4 * t.v[1];
        const double t_norm = kin_v3_norm(&t);
        if (fabs(g) <= ap->eps_type_b * t_norm) {
            adj_type_b(&a, &t, s4, c4, wj.f_arm, k_lim, v, &inf, &out);
        } else {
            /* Type A (6.65): self-motion of W1 and W3 (the TCP stays) that
             * turns the singular direction d = (-s4, c4, 0) until it is
             * orthogonal to the wrist's task t: g(q4) = s4 t_x - c4 t_y
             * = rho sin(q4 - phi), phi = atan2(t_y, t_x), vanishes at
             * q4 = phi + k pi. t does not change during the self-motion
             * (joints 1-3 and the flange stay). Sign rule (6.4.4/6.4.5):
             * turn W1 the short way to the nearest zero. */
            double alpha = fmod(fk->q[3] - atan2(t.v[1], t.v[0]), M_PI);
            if (alpha < 0.0)
                alpha += M_PI;                     /* alpha in [0, pi) */
            const int dir = (alpha < 0.5 * M_PI) ? -1 : 1;  /* wanted sign of dq4 */
            const double remaining = (dir < 0) ? alpha : M_PI - alpha;
            inf.kind = ADJ_TYPE_A;
            inf.n_norm = n_norm;
            inf.sigma = (n.v[3] < 0.0) ? -dir : dir;
            inf.b = k_lim * v / n_norm;           /* (6.54); n_norm >= |g| > 0 */
            /* Do not overshoot the zero within one cycle, so the next cycle
             * finds a type-B relation instead of chattering around it. */
            if (ap->dt > 0.0 && fabs(n.v[3]) * inf.b * ap->dt > remaining)
                inf.b = remaining / (fabs(n.v[3]) * ap->dt);
            scale6(&n, inf.sigma * inf.b, &out);
        }
    } else {
        /* In the band around the wrist singularity, with memory. The same
         * split (6.62)-(6.64), g = s4 t_x - c4 t_y = rho sin(q4 - phi). */
        const double g = s4 * t.v[0] - c4 * t.v[1];
        const double t_norm = kin_v3_norm(&t);
        const double q4 = fk->q[3];
        const double phi = atan2(t.v[1], t.v[0]);
        /* q4*: the zero of g nearest q4 (the short way, 6.4.5) for a new
         * decision; a held one is followed to where the current command puts
         * it (the zeros phi + k pi move with t; the command's reversal,
         * t -> -t, leaves them where they are) and kept unless the other
         * zero has become clearly nearer. Hence the sign of the self-motion
         * does not depend on the sign of s5, which the loop cannot see
         * inside the band, nor on a wobble of the command. */
        double z = phi + M_PI * floor((q4 - phi) / M_PI + 0.5);
        if (ns.held) {
            const double zh = phi + M_PI * floor((ns.q4_target - phi) / M_PI + 0.5);
            if (fabs(zh - q4) <= 0.5 * M_PI + ADJ_TARGET_MARGIN)
                z = zh;
        }
        ns.held = 1;
        ns.q4_target = z;
        const double tol = (ns.type_b ? ADJ_TYPE_B_EXIT : 1.0) * ap->eps_type_b * t_norm;
        if (fabs(g) <= tol) {
            /* Type B (6.58)/(6.66): W2 leaves the singularity, in the
             * direction that belongs to this q4 (not to the sign of s5). */
            adj_type_b(&a, &t, s4, c4, wj.f_arm, k_lim, v, &inf, &out);
            ns.type_b = 1;
        } else {
            ns.type_b = 0;
            const int dir = (z > q4) ? 1 : -1;          /* wanted sign of dq4 */
            const double remaining = fabs(z - q4);
            /* If W2 is on the side of q4* (the exact direction turns W1
             * toward it), the regular solution (6.53)/(6.54): J qdot is
             * parallel to x, the TCP follows the command while the wrist
             * turns. It is the same solution as outside the band, so the
             * band's edge is no discontinuity there. */
            kin_vec6 reg;
            kin_adjoint_info ri = inf;
            int use_reg = 0;
            if (wj.f_wrist != 0.0 && wj.det != 0.0) {
                adj_regular(&wj, &n, n_norm, k_lim, v, &ri, &reg);
                use_reg = dir * reg.v[3] > 0.0;
            }
            if (use_reg) {
                inf = ri;
                out = reg;
            } else {
                /* Type A (6.65): only W1 and W3 turn, toward q4*; W2 and the
                 * arm stand (the regular solution on this side of W2 would
                 * turn W1 away from q4*, and with the held sign it would move
                 * the TCP against the command). The speed of (6.54), braked
                 * so that W1 lands on q4*: no overshoot past the zero, so no
                 * reversal of the self-motion. */
                const double c5 = fk->c[4];
                kin_vec6 na = { { 0.0, 0.0, 0.0, -c5 * g, 0.0, g } };
                const double na_norm = kin_v6_norm(&na);    /* >= |g| > 0 */
                inf.kind = ADJ_TYPE_A;
                inf.n_norm = na_norm;
                inf.sigma = (na.v[3] < 0.0) ? -dir : dir;
                inf.b = k_lim * v / na_norm;
                if (ap->dt > 0.0 && na.v[3] != 0.0) {
                    double w4_max = remaining / ap->dt;     /* lands within this cycle */
                    if (ap->qdd_self > 0.0) {
                        const double wb = kin_brake_speed(remaining, ap->qdd_self, ap->dt);
                        if (wb < w4_max)
                            w4_max = wb;
                    }
                    if (fabs(na.v[3]) * inf.b > w4_max)
                        inf.b = w4_max / fabs(na.v[3]);
                }
                scale6(&na, inf.sigma * inf.b, &out);
            }
        }
    }

    if (!kin_all_finite(out.v, 6))
        return KIN_EINVAL;
    *qdot = out;
    if (info)
        *info = inf;
    if (st)
        *st = ns;
    return KIN_OK;
}
