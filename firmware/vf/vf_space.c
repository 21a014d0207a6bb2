/*
 * vf_space.c - virtual units, D and the projections P_U, P_V (thesis 5.2).
 * See vf_space.h.
 */
#include "vf/vf_space.h"

#include <math.h>
#include <string.h>

int vf_basis_from_units(const kin_vec3 *units, int n, vf_basis *out)
{
    if (n < 0 || n > 3 || (n > 0 && !units))
        return KIN_EINVAL;
    vf_basis b;
    memset(&b, 0, sizeof b);
    for (int i = 0; i < n; i++) {
        if (!kin_all_finite(units[i].v, 3))
            return KIN_EINVAL;
        double len = kin_v3_norm(&units[i]);
        if (!(len > VF_UNIT_MIN))
            return KIN_EINVAL;
        kin_vec3 r;
        kin_v3_scale(&units[i], 1.0 / len, &r);
        /* modified Gram-Schmidt, twice ("twice is enough", Kahan/Parlett) */
        for (int pass = 0; pass < 2; pass++)
            for (int j = 0; j < b.k; j++) {
                double c = kin_v3_dot(&b.q[j], &r);
                for (int a = 0; a < 3; a++)
                    r.v[a] -= c * b.q[j].v[a];
            }
        double rn = kin_v3_norm(&r);
        if (!(rn > VF_INDEP_MIN))
            return KIN_EINVAL; /* (5.1): the units must be linearly independent */
        kin_v3_scale(&r, 1.0 / rn, &b.q[b.k]);
        b.k++;
    }
    *out = b;
    return KIN_OK;
}

void vf_basis_from_direction(const kin_vec3 *d, vf_basis *out)
{
    memset(out, 0, sizeof *out);
    if (!kin_all_finite(d->v, 3))
        return;
    double n = kin_v3_norm(d);
    if (!(n > VF_UNIT_MIN))
        return;
    kin_v3_scale(d, 1.0 / n, &out->q[0]);
    out->k = 1;
}

void vf_basis_full(vf_basis *out)
{
    memset(out, 0, sizeof *out);
    out->k = 3;
    for (int i = 0; i < 3; i++)
        out->q[i].v[i] = 1.0;
}

void vf_basis_empty(vf_basis *out)
{
    memset(out, 0, sizeof *out);
}

void vf_basis_project_u(const vf_basis *b, const kin_vec3 *x, kin_vec3 *out)
{
    kin_vec3 r = { { 0.0, 0.0, 0.0 } };
    if (b->k == 3) {
        r = *x; /* the identity, exactly */
    } else {
        for (int j = 0; j < b->k; j++) {
            double c = kin_v3_dot(&b->q[j], x);
            for (int a = 0; a < 3; a++)
                r.v[a] += c * b->q[j].v[a];
        }
    }
    *out = r;
}

void vf_basis_project_v(const vf_basis *b, const kin_vec3 *x, kin_vec3 *out)
{
    kin_vec3 u;
    vf_basis_project_u(b, x, &u);
    kin_v3_sub(x, &u, out);
}

void vf_basis_pu(const vf_basis *b, kin_mat3 *P)
{
    memset(P, 0, sizeof *P);
    for (int j = 0; j < b->k; j++)
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                P->m[r][c] += b->q[j].v[r] * b->q[j].v[c];
}

int vf_space_from_units(const kin_vec3 *lin, int p, const kin_vec3 *ang, int k, vf_space *out)
{
    vf_space s;
    if (vf_basis_from_units(lin, p, &s.lin) != KIN_OK ||
        vf_basis_from_units(ang, k, &s.ang) != KIN_OK)
        return KIN_EINVAL;
    *out = s;
    return KIN_OK;
}

void vf_space_pu(const vf_space *s, kin_mat6 *P)
{
    kin_mat3 Pl, Pa;
    vf_basis_pu(&s->lin, &Pl);
    vf_basis_pu(&s->ang, &Pa);
    memset(P, 0, sizeof *P);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            P->m[r][c] = Pl.m[r][c];
            P->m[r + 3][c + 3] = Pa.m[r][c];
        }
}

void vf_space_pv(const vf_space *s, kin_mat6 *P)
{
    vf_space_pu(s, P);
    for (int r = 0; r < 6; r++)
        for (int c = 0; c < 6; c++)
            P->m[r][c] = (r == c ? 1.0 : 0.0) - P->m[r][c];
}

void vf_space_project_u(const vf_space *s, const kin_vec6 *x, kin_vec6 *out)
{
    kin_vec3 a = { { x->v[0], x->v[1], x->v[2] } }, b = { { x->v[3], x->v[4], x->v[5] } };
    vf_basis_project_u(&s->lin, &a, &a);
    vf_basis_project_u(&s->ang, &b, &b);
    for (int i = 0; i < 3; i++) {
        out->v[i] = a.v[i];
        out->v[i + 3] = b.v[i];
    }
}

void vf_space_project_v(const vf_space *s, const kin_vec6 *x, kin_vec6 *out)
{
    kin_vec3 a = { { x->v[0], x->v[1], x->v[2] } }, b = { { x->v[3], x->v[4], x->v[5] } };
    vf_basis_project_v(&s->lin, &a, &a);
    vf_basis_project_v(&s->ang, &b, &b);
    for (int i = 0; i < 3; i++) {
        out->v[i] = a.v[i];
        out->v[i + 3] = b.v[i];
    }
}
