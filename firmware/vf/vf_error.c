/*
 * vf_error.c - deviation error (5.10)-(5.15) with quaternions and the
 * swing-twist split of the orientation error. See vf_error.h.
 */
#include "vf/vf_error.h"

#include <math.h>
#include <stddef.h>

void vf_error_position(const kin_vec3 *p_tar, const kin_vec3 *p_tcp, kin_vec3 *e_p)
{
    kin_v3_sub(p_tar, p_tcp, e_p); /* (5.10) */
}

void vf_error_split(const vf_basis *U, const kin_vec3 *e, kin_vec3 *delta_u, kin_vec3 *e_v)
{
    vf_basis_project_u(U, e, delta_u); /* (5.15) */
    kin_v3_sub(e, delta_u, e_v);       /* (5.14) */
}

double vf_swing_twist(const kin_quat *q, const kin_vec3 *axis, int twist_first, kin_quat *q_tw,
                      kin_quat *q_sw)
{
    kin_quat p = *q;
    if (p.w < 0.0) { /* same rotation; w >= 0 makes the twist angle unique */
        p.w = -p.w; p.x = -p.x; p.y = -p.y; p.z = -p.z;
    }
    /* The twist keeps q's scalar part and the vector part's component along
     * the axis; this holds for either order (the cross term of the product
     * is perpendicular to the axis). */
    double s = p.x * axis->v[0] + p.y * axis->v[1] + p.z * axis->v[2];
    double n = sqrt(p.w * p.w + s * s);
    kin_quat t = { 1.0, 0.0, 0.0, 0.0 };
    double angle = 0.0;
    if (n > 1e-12) {
        t.w = p.w / n;
        t.x = s / n * axis->v[0];
        t.y = s / n * axis->v[1];
        t.z = s / n * axis->v[2];
        angle = 2.0 * atan2(s, p.w); /* p.w >= 0: angle in [-pi, pi] */
    }
    kin_quat tc, sw;
    kin_quat_conj(&t, &tc);
    if (twist_first)
        kin_quat_mul(&tc, &p, &sw); /* q = t sw  ->  sw = conj(t) q */
    else
        kin_quat_mul(&p, &tc, &sw); /* q = sw t  ->  sw = q conj(t) */
    if (q_tw)
        *q_tw = t;
    if (q_sw)
        *q_sw = sw;
    return angle;
}

void vf_error_orientation(const vf_basis *U, const kin_mat3 *R_tar, const kin_mat3 *R_tcp,
                          kin_vec3 *e_r, kin_vec3 *delta_u, kin_vec3 *e_v)
{
    /* (5.11)-(5.12) with quaternions: q_c = q_TAR conj(q_TCP) is
     * R_TAR R_TCP^T, the correction from the TCP to the target (base). */
    kin_quat qt, qp, qpc, qc;
    kin_rot_to_quat(R_tar, &qt);
    kin_rot_to_quat(R_tcp, &qp);
    kin_quat_conj(&qp, &qpc);
    kin_quat_mul(&qt, &qpc, &qc);
    kin_vec3 er;
    kin_quat_to_rotvec(&qc, &er); /* (5.13), full angle */
    if (e_r)
        *e_r = er;

    const kin_vec3 zero = { { 0.0, 0.0, 0.0 } };
    switch (U->k) {
    case 0:
        *delta_u = zero;
        *e_v = er;
        break;
    case 3:
        *delta_u = er;
        *e_v = zero;
        break;
    case 1: {
        kin_quat sw;
        double th = vf_swing_twist(&qc, &U->q[0], 1, NULL, &sw);
        kin_v3_scale(&U->q[0], th, delta_u);
        kin_quat_to_rotvec(&sw, e_v);
        /* the swing's axis is perpendicular to alpha up to rounding;
         * project so that e_V is exactly in V */
        vf_basis_project_v(U, e_v, e_v);
        break;
    }
    default: { /* k = 2 */
        kin_vec3 beta;
        kin_v3_cross(&U->q[0], &U->q[1], &beta); /* unit: q0, q1 orthonormal */
        kin_quat sw;
        double th = vf_swing_twist(&qc, &beta, 0, NULL, &sw);
        kin_v3_scale(&beta, th, e_v);
        kin_quat_to_rotvec(&sw, delta_u);
        vf_basis_project_u(U, delta_u, delta_u);
        break;
    }
    }
}
