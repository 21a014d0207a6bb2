/*
 * vf_fixture.c - the fixture classes of 5.8 at the TCP. See vf_fixture.h.
 */
#include "vf/vf_fixture.h"

#include <math.h>
#include <string.h>

static void vec_of(const double a[3], kin_vec3 *v)
{
    v->v[0] = a[0];
    v->v[1] = a[1];
    v->v[2] = a[2];
}

int vf_fixture_init(vf_fixture *f, const vf_spec *spec, const kin_pose *tcp, double hyst)
{
    if (!f || !spec || !tcp || spec->trans >= VF_T__COUNT || spec->rot >= VF_R__COUNT ||
        spec->frame >= VF_FRAME__COUNT)
        return KIN_EINVAL;
    f->spec = *spec;
    f->hyst = hyst > 0.0 ? hyst : 0.0;
    f->s_hat = -1.0;
    if (spec->flags & VF_F_TARGET_AT_TCP) {
        f->target = *tcp;
    } else {
        vec_of(spec->target_p, &f->target.p);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                f->target.R.m[i][j] = spec->target_R[3 * i + j];
    }
    if (spec->trans == VF_T_SPLINE) {
        if (vf_spline_init(&f->spline, (const double(*)[3])spec->pts, spec->n_pts) != KIN_OK)
            return KIN_EINVAL;
        vf_spline_hit hit;
        vf_spline_closest(&f->spline, &tcp->p, -1.0, 0.0, &hit);
        f->s_hat = hit.s;
    }
    return KIN_OK;
}

/* A unit of the spec in base coordinates. */
static void unit_base(const vf_fixture *f, const kin_pose *tcp, const double u[3], kin_vec3 *out)
{
    kin_vec3 x;
    vec_of(u, &x);
    switch (f->spec.frame) {
    case VF_FRAME_TARGET:
        kin_m3_mul_v(&f->target.R, &x, out);
        break;
    case VF_FRAME_TCP:
        kin_m3_mul_v(&tcp->R, &x, out);
        break;
    default:
        *out = x;
        break;
    }
}

/* c_V of (5.7) along a direction n: n^T C_V n. */
static double c_along(const double c[3], const kin_vec3 *n)
{
    return c[0] * n->v[0] * n->v[0] + c[1] * n->v[1] * n->v[1] + c[2] * n->v[2] * n->v[2];
}

static vf_constraint *add_con(vf_block *b, vf_geom g, vf_bkind kind, double mu, double c_out,
                              int n_exp)
{
    if (b->n_con >= VF_MAX_CON)
        return NULL; /* cannot happen: at most 4 per block */
    vf_constraint *c = &b->con[b->n_con++];
    memset(c, 0, sizeof *c);
    c->geom = (uint8_t)g;
    c->kind = (uint8_t)kind;
    c->mu = mu;
    c->c_out = c_out;
    c->hard = c_out <= 0.0;
    c->n_exp = (uint8_t)(n_exp < 1 ? 1 : n_exp);
    return c;
}

static void add_plane(vf_block *b, const kin_vec3 *point, const kin_vec3 *normal, double mu)
{
    vf_constraint *c = add_con(b, VF_G_PLANE, VF_B_U, mu, 0.0, 1);
    if (c) {
        c->c = *point;
        c->a = *normal;
    }
}

static void add_fixed(vf_block *b, vf_bkind kind, double d, const kin_vec3 *n, double mu,
                      double c_out, int n_exp)
{
    vf_constraint *c = add_con(b, VF_G_FIXED, kind, mu, c_out, n_exp);
    if (c) {
        c->d = d;
        c->n = *n;
    }
}

/* A volume's wall: the penetration becomes the error to compensate. */
static void wall_error(vf_block *b, double d, const kin_vec3 *n)
{
    if (d < 0.0)
        kin_v3_scale(n, d, &b->e_v); /* d n: back to the wall, inward */
    else
        b->e_v.v[0] = b->e_v.v[1] = b->e_v.v[2] = 0.0;
}

static int eval_position(vf_fixture *f, const kin_pose *tcp, vf_eval *ev)
{
    const vf_spec *s = &f->spec;
    vf_block *b = &ev->pos;
    const kin_vec3 *p = &tcp->p;
    kin_vec3 l1, l2;
    unit_base(f, tcp, s->l[0], &l1);
    unit_base(f, tcp, s->l[1], &l2);
    kin_vec3 units[2] = { l1, l2 };

    switch ((vf_trans)s->trans) {
    case VF_T_FREE:
        vf_basis_full(&b->U);
        break;
    case VF_T_LINE:
    case VF_T_TUBE:
    case VF_T_CONE:
        if (vf_basis_from_units(units, 1, &b->U) != KIN_OK)
            return KIN_EINVAL;
        break;
    case VF_T_PLANE:
        if (vf_basis_from_units(units, 2, &b->U) != KIN_OK)
            return KIN_EINVAL;
        break;
    case VF_T_SPLINE: {
        vf_spline_hit hit;
        vf_spline_closest(&f->spline, p, f->s_hat, f->hyst, &hit); /* (5.27) */
        f->s_hat = hit.s;
        ev->s_hat = hit.s;
        ev->tangent = hit.tangent;
        ev->target.p = hit.p;
        vf_basis_from_direction(&hit.tangent, &b->U); /* S^l = {l_tan} (5.29) */
        break;
    }
    case VF_T_FIXED:
    default:
        vf_basis_empty(&b->U);
        break;
    }
    vf_error_position(&ev->target.p, p, &ev->e_p);     /* (5.10), (5.30) */
    vf_error_split(&b->U, &ev->e_p, &b->delta_u, &b->e_v); /* (5.14), (5.15) */
    b->U_admit = b->U;
    const kin_vec3 *ptar = &ev->target.p;

    switch ((vf_trans)s->trans) {
    case VF_T_LINE:
    case VF_T_TUBE: {
        const kin_vec3 *a = &b->U.q[0];
        if (s->flags & VF_F_BOUND_U) { /* |delta_U| <= r_U (5.16) */
            kin_vec3 q, na;
            for (int k = 0; k < 3; k++)
                q.v[k] = ptar->v[k] + s->r_u[0] * a->v[k];
            add_plane(b, &q, a, s->mu_u);
            for (int k = 0; k < 3; k++)
                q.v[k] = ptar->v[k] - s->r_u[0] * a->v[k];
            kin_v3_scale(a, -1.0, &na);
            add_plane(b, &q, &na, s->mu_u);
        }
        if (s->trans == VF_T_TUBE) { /* the wall |e_Vp| <= r_V (5.17) */
            b->volume = 1;
            vf_basis_full(&b->U_admit);
            double rho = kin_v3_norm(&b->e_v);
            kin_vec3 n;
            if (rho > 1e-15)
                kin_v3_scale(&b->e_v, -1.0 / rho, &n);
            else
                n.v[0] = n.v[1] = n.v[2] = 0.0;
            double cv = c_along(s->c_v, &n);
            vf_constraint *c = add_con(b, VF_G_CYL, VF_B_V, s->mu_v, cv, s->n_exp);
            if (c) {
                c->c = *ptar;
                c->a = *a;
                c->r = s->r_v;
            }
            wall_error(b, s->r_v - rho, &n);
        }
        break;
    }
    case VF_T_PLANE:
        if (s->flags & VF_F_SQUARE) {
            /* oblique coordinates: delta = a1 l1 + a2 l2, a_i = g_i . (p - p_TAR) */
            double n1 = kin_v3_norm(&l1), n2 = kin_v3_norm(&l2);
            kin_vec3 u1, u2;
            kin_v3_scale(&l1, 1.0 / n1, &u1);
            kin_v3_scale(&l2, 1.0 / n2, &u2);
            double cs = kin_v3_dot(&u1, &u2), den = 1.0 - cs * cs;
            kin_vec3 g[2], u[2] = { u1, u2 };
            for (int k = 0; k < 3; k++) {
                g[0].v[k] = (u1.v[k] - cs * u2.v[k]) / den;
                g[1].v[k] = (u2.v[k] - cs * u1.v[k]) / den;
            }
            for (int i = 0; i < 2; i++) {
                kin_vec3 nrm, q;
                kin_v3_scale(&g[i], 1.0 / kin_v3_norm(&g[i]), &nrm);
                for (int sg = -1; sg <= 1; sg += 2) {
                    for (int k = 0; k < 3; k++)
                        q.v[k] = ptar->v[k] + sg * s->r_u[i] * u[i].v[k];
                    kin_vec3 ns;
                    kin_v3_scale(&nrm, (double)sg, &ns);
                    add_plane(b, &q, &ns, s->mu_u);
                }
            }
        } else if (s->flags & VF_F_BOUND_U) {
            /* circle |delta_U| <= r_U: a cylinder about the plane's normal */
            vf_constraint *c = add_con(b, VF_G_CYL, VF_B_U, s->mu_u, 0.0, 1);
            if (c) {
                kin_v3_cross(&b->U.q[0], &b->U.q[1], &c->a);
                c->c = *ptar;
                c->r = s->r_u[0];
            }
        }
        break;
    case VF_T_CONE: {
        /* (5.24): apex p_TAR, opening direction -l1 */
        b->volume = 1;
        vf_basis_full(&b->U_admit);
        kin_vec3 a, l = b->U.q[0];
        kin_v3_scale(&l, -1.0, &a);
        vf_constraint cone;
        memset(&cone, 0, sizeof cone);
        cone.geom = VF_G_CONE;
        cone.c = *ptar;
        cone.a = a;
        cone.r = s->cone_phi;
        double d;
        kin_vec3 n;
        vf_constraint_eval(&cone, p, NULL, &d, &n);
        double cv = c_along(s->c_v, &n);
        /* first, the apex as a point (5.25): within mu_E of it, what does
         * not leave it inside the cone fades out (5.23). The wall alone
         * cannot describe the apex: its normal is the generator's through
         * the TCP, which flips as the TCP crosses the axis, and a push into
         * the apex slid along one generator and stopped by the apex plane
         * left a sideways velocity across the axis (chatter). */
        vf_constraint *k = add_con(b, VF_G_APEX, VF_B_APEX, s->mu_e[0], 0.0, 1);
        if (k) {
            k->hard = 0;
            k->c = cone.c;
            k->a = cone.a;
            k->r = cone.r;
        }
        vf_constraint *c = add_con(b, VF_G_CONE, VF_B_V, s->mu_v, cv, s->n_exp);
        if (c) {
            c->c = cone.c;
            c->a = cone.a;
            c->r = cone.r;
        }
        /* the apex plane: braking only (mu = 0: the transition is the
         * point's above), the hard stop at the apex */
        vf_constraint *ap = add_con(b, VF_G_PLANE, VF_B_APEX, 0.0, 0.0, 1);
        if (ap) {
            ap->c = *ptar;
            ap->a = l;
        }
        wall_error(b, d, &n);
        break;
    }
    case VF_T_SPLINE: {
        const kin_vec3 *t = &ev->tangent;
        kin_vec3 dp, nt;
        kin_v3_sub(p, ptar, &dp);
        ev->sigma = ev->s_hat + kin_v3_dot(t, &dp); /* along the curve, beyond the ends too */
        kin_v3_scale(t, -1.0, &nt);
        add_fixed(b, VF_B_U, ev->sigma, &nt, s->mu_u, 0.0, 1);                  /* s = 0 */
        add_fixed(b, VF_B_U, f->spline.L - ev->sigma, t, s->mu_u, 0.0, 1);      /* s = L */
        if (s->flags & VF_F_BOUND_V) {
            b->volume = 1;
            vf_basis_full(&b->U_admit);
            double rho = kin_v3_norm(&b->e_v);
            kin_vec3 n = { { 0.0, 0.0, 0.0 } };
            if (rho > 1e-15)
                kin_v3_scale(&b->e_v, -1.0 / rho, &n);
            add_fixed(b, VF_B_V, s->r_v - rho, &n, s->mu_v, c_along(s->c_v, &n), s->n_exp);
            wall_error(b, s->r_v - rho, &n);
        }
        break;
    }
    default:
        break;
    }
    return KIN_OK;
}

static int eval_orientation(vf_fixture *f, const kin_pose *tcp, vf_eval *ev)
{
    const vf_spec *s = &f->spec;
    vf_block *b = &ev->ori;
    kin_vec3 units[2];
    unit_base(f, tcp, s->a[0], &units[0]);
    unit_base(f, tcp, s->a[1], &units[1]);
    switch ((vf_rot)s->rot) {
    case VF_R_FREE:
        vf_basis_full(&b->U);
        break;
    case VF_R_AXIS:
        if (vf_basis_from_units(units, 1, &b->U) != KIN_OK)
            return KIN_EINVAL;
        break;
    case VF_R_TWO_AXES:
        if (vf_basis_from_units(units, 2, &b->U) != KIN_OK)
            return KIN_EINVAL;
        break;
    case VF_R_FIXED:
    default:
        vf_basis_empty(&b->U);
        break;
    }
    b->U_admit = b->U;
    vf_error_orientation(&b->U, &ev->target.R, &tcp->R, &ev->e_r, &b->delta_u, &b->e_v);
    if ((s->flags & VF_F_BOUND_UR) && (s->rot == VF_R_AXIS || s->rot == VF_R_TWO_AXES)) {
        /* |delta_Ur| <= r_ur (5.16): outward = away from the target */
        double dn = kin_v3_norm(&b->delta_u);
        kin_vec3 n = { { 0.0, 0.0, 0.0 } };
        if (dn > 1e-15)
            kin_v3_scale(&b->delta_u, -1.0 / dn, &n);
        add_fixed(b, VF_B_U, s->r_ur - dn, &n, s->mu_ur, 0.0, 1);
    }
    return KIN_OK;
}

static double min_dist(const vf_block *b, const kin_vec3 *p)
{
    double m = INFINITY;
    for (int i = 0; i < b->n_con; i++) {
        double d;
        kin_vec3 n;
        vf_constraint_eval(&b->con[i], p, NULL, &d, &n);
        if (d < m)
            m = d;
    }
    return m;
}

int vf_fixture_eval(vf_fixture *f, const kin_pose *tcp, vf_eval *ev)
{
    memset(ev, 0, sizeof *ev);
    ev->target = f->target;
    int rc = eval_position(f, tcp, ev);
    if (rc == KIN_OK)
        rc = eval_orientation(f, tcp, ev);
    ev->pos.bound_dist = min_dist(&ev->pos, &tcp->p);
    ev->ori.bound_dist = min_dist(&ev->ori, &tcp->p);
    return rc;
}
