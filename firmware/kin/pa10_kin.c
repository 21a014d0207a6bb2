/*
 * pa10_kin.c - PA10-6C forward kinematics, Jacobians, singularities.
 * See pa10_kin.h for the conventions.
 */
#include "pa10_kin.h"

#include <math.h>

void pa10_kin_params_default(pa10_kin_params *kp)
{
    kp->l1 = 0.317;
    kp->l2 = 0.450;
    kp->l3 = 0.480;
    kp->l6 = 0.070;
    kin_pose_identity(&kp->ee_T_tcp);
    kp->eps_arm = 1e-6;
    kp->eps_wrist = 1e-6;
    kp->eps_shoulder = 1e-6;
}

void pa10_kin_set_tcp(pa10_kin_params *kp, double x, double y, double z,
                      double roll, double pitch, double yaw)
{
    kin_pose_from_xyz_rpy(x, y, z, roll, pitch, yaw, &kp->ee_T_tcp);
}

int pa10_fk_compute(const pa10_kin_params *kp, const double q[PA10_NJ], pa10_fk *out)
{
    if (!kin_all_finite(q, PA10_NJ))
        return KIN_EINVAL;

    for (int i = 0; i < PA10_NJ; i++) {
        out->q[i] = q[i];
        out->s[i] = sin(q[i]);
        out->c[i] = cos(q[i]);
    }
    const double *s = out->s, *c = out->c;
    out->s23 = sin(q[1] + q[2]);
    out->c23 = cos(q[1] + q[2]);
    const double s1 = s[0], c1 = c[0], s23 = out->s23, c23 = out->c23;

    /* (6.5) */
    out->dh = s[1] * kp->l2 + s23 * kp->l3;
    out->dv = c[1] * kp->l2 + c23 * kp->l3;

    /* (6.3): base_R_3 = R(Z, q1) R(-X, q2 + q3) */
    kin_mat3 *R3 = &out->R3;
    R3->m[0][0] = c1;  R3->m[0][1] = -s1 * c23; R3->m[0][2] = -s1 * s23;
    R3->m[1][0] = s1;  R3->m[1][1] = c1 * c23;  R3->m[1][2] = c1 * s23;
    R3->m[2][0] = 0.0; R3->m[2][1] = -s23;      R3->m[2][2] = c23;

    /* (6.1): 3_R_6 = R(Z, q4) R(-X, q5) R(Z, q6) */
    const double s4 = s[3], c4 = c[3], s5 = s[4], c5 = c[4], s6 = s[5], c6 = c[5];
    kin_mat3 *R36 = &out->R36;
    R36->m[0][0] = c6 * c4 - s6 * c5 * s4;
    R36->m[0][1] = -s6 * c4 - c6 * c5 * s4;
    R36->m[0][2] = -s5 * s4;
    R36->m[1][0] = c6 * s4 + s6 * c5 * c4;
    R36->m[1][1] = -s6 * s4 + c6 * c5 * c4;
    R36->m[1][2] = s5 * c4;
    R36->m[2][0] = -s6 * s5;
    R36->m[2][1] = -c6 * s5;
    R36->m[2][2] = c5;

    /* (6.7): R_EE = 0_R_3 3_R_6 (6_R_7 = I) */
    kin_m3_mul(R3, R36, &out->base_T_ee.R);

    /* Joint origins; (6.4)/(6.8) for the wrist centre. */
    out->p_sh.v[0] = 0.0;
    out->p_sh.v[1] = 0.0;
    out->p_sh.v[2] = kp->l1;
    out->p_el.v[0] = -s1 * s[1] * kp->l2;
    out->p_el.v[1] = c1 * s[1] * kp->l2;
    out->p_el.v[2] = kp->l1 + c[1] * kp->l2;
    out->p_wr.v[0] = -s1 * out->dh;
    out->p_wr.v[1] = c1 * out->dh;
    out->p_wr.v[2] = kp->l1 + out->dv;

    /* (6.9): p_EE = p_wr + R_EE [0 0 l6]^T */
    for (int i = 0; i < 3; i++)
        out->base_T_ee.p.v[i] = out->p_wr.v[i] + out->base_T_ee.R.m[i][2] * kp->l6;

    /* (5.9): T_TCP = T_EE EE_T_TCP */
    kin_pose_mul(&out->base_T_ee, &kp->ee_T_tcp, &out->base_T_tcp);
    return KIN_OK;
}

static const kin_vec3 *point_position(const pa10_fk *fk, pa10_point point)
{
    return point == PA10_POINT_TCP ? &fk->base_T_tcp.p : &fk->base_T_ee.p;
}

void pa10_jacobian(const pa10_fk *fk, pa10_point point, kin_mat6 *J)
{
    /* Column i of (6.19) is [z_i x (p - o_i); z_i]: the velocity of the point
     * and the angular velocity for a unit rate of joint i. Evaluated from
     * the joint axes rather than from the printed entries of (6.19), whose
     * typesetting has sign slips (e.g. j21); the MuJoCo oracle test checks
     * the result. */
    const double s1 = fk->s[0], c1 = fk->c[0], s4 = fk->s[3], c4 = fk->c[3];
    const kin_mat3 *R3 = &fk->R3;
    kin_vec3 z[PA10_NJ];
    const kin_vec3 *o[PA10_NJ];

    z[0].v[0] = 0.0; z[0].v[1] = 0.0; z[0].v[2] = 1.0;
    z[1].v[0] = -c1; z[1].v[1] = -s1; z[1].v[2] = 0.0;   /* -X1 */
    z[2] = z[1];                                          /* -X2 = -X1 */
    for (int i = 0; i < 3; i++) {
        z[3].v[i] = R3->m[i][2];                          /* Z3 */
        z[4].v[i] = -(R3->m[i][0] * c4 + R3->m[i][1] * s4); /* -X4 */
        z[5].v[i] = fk->base_T_ee.R.m[i][2];              /* Z6 */
    }
    o[0] = &fk->p_sh; /* any point on Z0 */
    o[1] = &fk->p_sh;
    o[2] = &fk->p_el;
    o[3] = o[4] = o[5] = &fk->p_wr;

    const kin_vec3 *p = point_position(fk, point);
    for (int j = 0; j < PA10_NJ; j++) {
        kin_vec3 r, v;
        kin_v3_sub(p, o[j], &r);
        kin_v3_cross(&z[j], &r, &v);
        for (int i = 0; i < 3; i++) {
            J->m[i][j] = v.v[i];
            J->m[i + 3][j] = z[j].v[i];
        }
    }
}

void pa10_wrist_jacobian(const pa10_kin_params *kp, const pa10_fk *fk,
                         pa10_point point, pa10_wrist_jac *wj)
{
    const double *s = fk->s, *c = fk->c;
    const double l2 = kp->l2, l3 = kp->l3;
    const double s3 = s[2], c3 = c[2], s4 = s[3], c4 = c[3], s5 = s[4], c5 = c[4];

    /* Linear velocity of the wrist centre from joints 1-3, in frame 3:
     * joint 1 moves it tangentially by dh (along -X3), joints 2 and 3 in the
     * Y3-Z3 plane (cf. (6.23)). */
    kin_mat3 *A = &wj->A;
    A->m[0][0] = -fk->dh; A->m[0][1] = 0.0;          A->m[0][2] = 0.0;
    A->m[1][0] = 0.0;     A->m[1][1] = l2 * c3 + l3;  A->m[1][2] = l3;
    A->m[2][0] = 0.0;     A->m[2][1] = l2 * s3;       A->m[2][2] = 0.0;

    /* Angular velocity from joints 1-3 in frame 3: Z0 = (0, -s23, c23) in
     * frame 3; S2 and E1 turn about -X3. (6.23) prints +1 for the latter,
     * a sign convention slip; the determinant is unaffected. */
    kin_mat3 *B = &wj->B;
    B->m[0][0] = 0.0;      B->m[0][1] = -1.0; B->m[0][2] = -1.0;
    B->m[1][0] = -fk->s23; B->m[1][1] = 0.0;  B->m[1][2] = 0.0;
    B->m[2][0] = fk->c23;  B->m[2][1] = 0.0;  B->m[2][2] = 0.0;

    /* (6.60) = (6.12): the wrist's own Jacobian J12. */
    kin_mat3 *C = &wj->C;
    C->m[0][0] = 0.0; C->m[0][1] = -c4; C->m[0][2] = -s4 * s5;
    C->m[1][0] = 0.0; C->m[1][1] = -s4; C->m[1][2] = c4 * s5;
    C->m[2][0] = 1.0; C->m[2][1] = 0.0; C->m[2][2] = c5;

    /* (6.24), factorised as (6.55) */
    wj->f_arm = fk->dh * l2 * l3 * s3;
    wj->f_wrist = -s5;
    wj->det = wj->f_arm * wj->f_wrist;

    kin_vec3 r;
    kin_v3_sub(point_position(fk, point), &fk->p_wr, &r);
    kin_m3_mul_tv(&fk->R3, &r, &wj->r3);
}

double pa10_det_jacobian(const pa10_kin_params *kp, const pa10_fk *fk)
{
    /* (6.24) */
    return -fk->dh * kp->l2 * kp->l3 * fk->s[2] * fk->s[4];
}

void pa10_adjugate(const pa10_kin_params *kp, const pa10_fk *fk, pa10_point point,
                   kin_mat6 *adjJ)
{
    /* J = Rb T M with Rb = diag(R3, R3), T = [I -S(r3); 0 I] (shift from the
     * wrist centre to the point) and M = 3J = [A 0; B C]. Since
     * adj(XY) = adj(Y) adj(X), and det Rb = det T = 1:
     *   adj(J) = adj(M) T^-1 Rb^T,  T^-1 = [I S(r3); 0 I],
     *   adj(M) = [f_w adj(A)            0        ]
     *            [-adj(C) B adj(A)   f_a adj(C)   ]
     * Only products and sums: exact at singular poses. */
    pa10_wrist_jac wj;
    pa10_wrist_jacobian(kp, fk, point, &wj);

    kin_mat3 adjA, adjC, BadjA, M21, S, M21S, tmp;
    kin_m3_adjugate(&wj.A, &adjA);
    kin_m3_adjugate(&wj.C, &adjC);
    kin_m3_mul(&wj.B, &adjA, &BadjA);
    kin_m3_mul(&adjC, &BadjA, &M21);      /* adj(C) B adj(A), sign below */
    kin_m3_skew(&wj.r3, &S);

    /* adj(M) T^-1 = [f_w adjA,   f_w adjA S(r3)                    ]
     *               [-M21,       -M21 S(r3) + f_a adjC             ] */
    kin_mat3 b11, b12, b21, b22;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            b11.m[i][j] = wj.f_wrist * adjA.m[i][j];
            b21.m[i][j] = -M21.m[i][j];
        }
    kin_m3_mul(&b11, &S, &b12);
    kin_m3_mul(&M21, &S, &M21S);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            b22.m[i][j] = -M21S.m[i][j] + wj.f_arm * adjC.m[i][j];

    /* ... times Rb^T = diag(R3^T, R3^T): each block right-multiplied by R3^T */
    const kin_mat3 *blk[2][2] = { { &b11, &b12 }, { &b21, &b22 } };
    for (int bi = 0; bi < 2; bi++)
        for (int bj = 0; bj < 2; bj++) {
            kin_m3_mul_nt(blk[bi][bj], &fk->R3, &tmp);
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    adjJ->m[3 * bi + i][3 * bj + j] = tmp.m[i][j];
        }
}

/* Angle of x from the nearest multiple of pi, from its sine and cosine. */
static double dist_to_zero_or_pi(double s, double c)
{
    return atan2(fabs(s), fabs(c));
}

void pa10_singularities(const pa10_kin_params *kp, const pa10_fk *fk,
                        pa10_singularity *out)
{
    out->det = pa10_det_jacobian(kp, fk);
    out->manipulability = fabs(out->det); /* (6.33) for square J */
    out->dist_arm = dist_to_zero_or_pi(fk->s[2], fk->c[2]);
    out->dist_wrist = dist_to_zero_or_pi(fk->s[4], fk->c[4]);
    out->dist_shoulder = fabs(fk->dh);
    out->arm = out->dist_arm <= kp->eps_arm;
    out->wrist = out->dist_wrist <= kp->eps_wrist;
    out->shoulder = out->dist_shoulder <= kp->eps_shoulder;
}

void kin_twist_shift(const kin_vec6 *tw_a, const kin_vec3 *r, kin_vec6 *tw_b)
{
    kin_vec3 w = { { tw_a->v[3], tw_a->v[4], tw_a->v[5] } }, wxr;
    kin_v3_cross(&w, r, &wxr);
    kin_vec6 o;
    for (int i = 0; i < 3; i++) {
        o.v[i] = tw_a->v[i] + wxr.v[i];
        o.v[i + 3] = w.v[i];
    }
    *tw_b = o;
}
