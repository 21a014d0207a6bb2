/*
 * vf_law.c - admittance (5.6), (5.7), (5.18), manual (5.19)-(5.21) and
 * autonomous (5.22) compensation, the combination of 5.10. See vf_law.h.
 */
#include "vf/vf_law.h"

#include <math.h>
#include <stddef.h>

void vf_admit_block(const vf_basis *U, const double c_u[3], const double c_v[3], double gain,
                    const kin_vec3 *g, kin_vec3 *x)
{
    kin_vec3 pu, pv;
    vf_basis_project_u(U, g, &pu);
    kin_v3_sub(g, &pu, &pv);
    for (int i = 0; i < 3; i++) /* (5.6) with the diagonal matrices of (5.7) */
        x->v[i] = gain * c_u[i] * (pu.v[i] + c_v[i] * pv.v[i]);
}

void vf_admittance(const vf_space *s, const double c_u[6], const double c_v[6], double k_f,
                   double k_t, const kin_vec6 *gamma, kin_vec6 *x)
{
    kin_vec3 f = { { gamma->v[0], gamma->v[1], gamma->v[2] } };
    kin_vec3 t = { { gamma->v[3], gamma->v[4], gamma->v[5] } };
    kin_vec3 v, w;
    vf_admit_block(&s->lin, c_u, c_v, k_f, &f, &v);
    vf_admit_block(&s->ang, c_u + 3, c_v + 3, k_t, &t, &w);
    for (int i = 0; i < 3; i++) {
        x->v[i] = v.v[i];
        x->v[i + 3] = w.v[i];
    }
}

void vf_manual_filter(const vf_basis *U, const kin_vec3 *e_v, const kin_vec3 *g, kin_vec3 *g_e)
{
    if (kin_v3_dot(e_v, g) < 0.0) /* (5.21) */
        vf_basis_project_u(U, g, g_e);
    else
        *g_e = *g;
}

void vf_manual_direction(const vf_basis *U, const kin_vec3 *e_v, const kin_vec3 *g, double k_d,
                         double ref, kin_vec3 *d_e)
{
    kin_vec3 pu;
    vf_basis_project_u(U, g, &pu);
    double gn = kin_v3_norm(g);
    for (int i = 0; i < 3; i++) /* (5.19) */
        d_e->v[i] = (1.0 - k_d) * pu.v[i] + k_d * gn * e_v->v[i] / ref;
}

void vf_manual_block(const vf_basis *U, const kin_vec3 *e_v, double k_d, double ref,
                     const double c_u[3], const double c_v[3], double gain, const kin_vec3 *g,
                     kin_vec3 *x)
{
    kin_vec3 g_e, d_e;
    vf_manual_filter(U, e_v, g, &g_e);               /* (5.21) */
    vf_manual_direction(U, e_v, g, k_d, ref, &d_e);  /* (5.19) from gamma itself */
    vf_basis Ue;
    vf_basis_from_direction(&d_e, &Ue);            /* P_Ue = Ran(D_e) */
    vf_admit_block(&Ue, c_u, c_v, gain, &g_e, x);    /* (5.20) with gamma_e */
}

void vf_autonomous_term(const kin_vec3 *e_v, double k_v, kin_vec3 *x)
{
    kin_v3_scale(e_v, k_v, x); /* (5.22) */
}

vf_active vf_select_comp(vf_comp requested, double e_norm, double e_thr, int auto_allowed)
{
    switch (requested) {
    case VF_COMP_MANUAL:
        return VF_ACTIVE_MANUAL;
    case VF_COMP_AUTO:
        /* 5.10: autonomous only below the threshold; a non-finite error is
         * never "below" */
        if (auto_allowed && e_norm <= e_thr)
            return VF_ACTIVE_AUTONOMOUS;
        return VF_ACTIVE_MANUAL;
    case VF_COMP_NONE:
    default:
        return VF_ACTIVE_NONE;
    }
}

void vf_deadband(const kin_vec3 *g, double db, kin_vec3 *out)
{
    double n = kin_v3_norm(g);
    if (!(n > db)) {
        out->v[0] = out->v[1] = out->v[2] = 0.0;
        return;
    }
    kin_v3_scale(g, 1.0 - db / n, out);
}
