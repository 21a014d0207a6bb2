/*
 * kin_quat.c - quaternions, roll-pitch-yaw, poses, orientation error.
 * See kin_quat.h for conventions.
 */
#include "kin_quat.h"

#include <math.h>

void kin_quat_mul(const kin_quat *a, const kin_quat *b, kin_quat *out)
{
    /* (A.5): [eta1 -eps1^T; eps1 eta1 I + S(eps1)] [eta2; eps2] */
    kin_quat r;
    r.w = a->w * b->w - a->x * b->x - a->y * b->y - a->z * b->z;
    r.x = a->w * b->x + a->x * b->w + a->y * b->z - a->z * b->y;
    r.y = a->w * b->y - a->x * b->z + a->y * b->w + a->z * b->x;
    r.z = a->w * b->z + a->x * b->y - a->y * b->x + a->z * b->w;
    *out = r;
}

void kin_quat_conj(const kin_quat *a, kin_quat *out)
{
    kin_quat r = { a->w, -a->x, -a->y, -a->z };
    *out = r;
}

int kin_quat_normalize(const kin_quat *a, kin_quat *out)
{
    double n = sqrt(a->w * a->w + a->x * a->x + a->y * a->y + a->z * a->z);
    if (!(n > 0.0) || !isfinite(n))
        return KIN_EINVAL;
    kin_quat r = { a->w / n, a->x / n, a->y / n, a->z / n };
    *out = r;
    return KIN_OK;
}

void kin_quat_to_rot(const kin_quat *q, kin_mat3 *R)
{
    /* (A.7), written with the unit-norm identity eta^2 + |eps|^2 = 1 kept
     * explicit so that a slightly non-unit q still gives the matrix of (A.7). */
    const double w = q->w, x = q->x, y = q->y, z = q->z;
    R->m[0][0] = w * w + x * x - y * y - z * z;
    R->m[0][1] = 2.0 * (x * y - w * z);
    R->m[0][2] = 2.0 * (x * z + w * y);
    R->m[1][0] = 2.0 * (x * y + w * z);
    R->m[1][1] = w * w - x * x + y * y - z * z;
    R->m[1][2] = 2.0 * (y * z - w * x);
    R->m[2][0] = 2.0 * (x * z - w * y);
    R->m[2][1] = 2.0 * (y * z + w * x);
    R->m[2][2] = w * w - x * x - y * y + z * z;
}

/* Deterministic sign: w > 0; for w == 0 the first non-zero of x, y, z > 0. */
static void quat_canonical_sign(kin_quat *q)
{
    double lead = q->w;
    if (lead == 0.0)
        lead = (q->x != 0.0) ? q->x : (q->y != 0.0) ? q->y : q->z;
    if (lead < 0.0) {
        q->w = -q->w;
        q->x = -q->x;
        q->y = -q->y;
        q->z = -q->z;
    }
}

void kin_rot_to_quat(const kin_mat3 *R, kin_quat *q)
{
    /* Shepperd: of 4w^2, 4x^2, 4y^2, 4z^2 (each a combination of the trace
     * and one diagonal element) take the largest, so the division is by a
     * number >= 1/2. */
    const double (*m)[3] = R->m;
    const double t = m[0][0] + m[1][1] + m[2][2];
    const double d[4] = { 1.0 + t,
                          1.0 + m[0][0] - m[1][1] - m[2][2],
                          1.0 - m[0][0] + m[1][1] - m[2][2],
                          1.0 - m[0][0] - m[1][1] + m[2][2] };
    int k = 0;
    for (int i = 1; i < 4; i++)
        if (d[i] > d[k])
            k = i;
    const double s = 2.0 * sqrt(d[k] > 0.0 ? d[k] : 0.0); /* = 4 |component| */
    kin_quat r;
    switch (k) {
    case 0:
        r.w = 0.25 * s;
        r.x = (m[2][1] - m[1][2]) / s;
        r.y = (m[0][2] - m[2][0]) / s;
        r.z = (m[1][0] - m[0][1]) / s;
        break;
    case 1:
        r.x = 0.25 * s;
        r.w = (m[2][1] - m[1][2]) / s;
        r.y = (m[0][1] + m[1][0]) / s;
        r.z = (m[0][2] + m[2][0]) / s;
        break;
    case 2:
        r.y = 0.25 * s;
        r.w = (m[0][2] - m[2][0]) / s;
        r.x = (m[0][1] + m[1][0]) / s;
        r.z = (m[1][2] + m[2][1]) / s;
        break;
    default:
        r.z = 0.25 * s;
        r.w = (m[1][0] - m[0][1]) / s;
        r.x = (m[0][2] + m[2][0]) / s;
        r.y = (m[1][2] + m[2][1]) / s;
        break;
    }
    quat_canonical_sign(&r);
    if (kin_quat_normalize(&r, q) != KIN_OK) {
        kin_quat id = { 1.0, 0.0, 0.0, 0.0 };
        *q = id; /* only for a non-finite R; callers check finiteness first */
    }
}

void kin_quat_slerp(const kin_quat *a, const kin_quat *b, double t, kin_quat *out)
{
    double cosom = a->w * b->w + a->x * b->x + a->y * b->y + a->z * b->z;
    kin_quat bb = *b;
    if (cosom < 0.0) { /* shorter arc */
        cosom = -cosom;
        bb.w = -bb.w; bb.x = -bb.x; bb.y = -bb.y; bb.z = -bb.z;
    }
    double k0, k1;
    if (cosom > 0.9999999) {
        /* Nearly equal: linear interpolation, then normalise. */
        k0 = 1.0 - t;
        k1 = t;
    } else {
        double om = acos(cosom);
        double so = sin(om);
        k0 = sin((1.0 - t) * om) / so;
        k1 = sin(t * om) / so;
    }
    kin_quat r = { k0 * a->w + k1 * bb.w, k0 * a->x + k1 * bb.x,
                   k0 * a->y + k1 * bb.y, k0 * a->z + k1 * bb.z };
    if (kin_quat_normalize(&r, out) != KIN_OK)
        *out = *a;
}

void kin_quat_to_rotvec(const kin_quat *q, kin_vec3 *rv)
{
    kin_quat p = *q;
    if (p.w < 0.0) { /* same rotation, angle in [0, pi] */
        p.w = -p.w; p.x = -p.x; p.y = -p.y; p.z = -p.z;
    }
    double vn = sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    if (vn == 0.0) {
        rv->v[0] = rv->v[1] = rv->v[2] = 0.0;
        return;
    }
    double angle = 2.0 * atan2(vn, p.w);
    double k = angle / vn;
    rv->v[0] = p.x * k;
    rv->v[1] = p.y * k;
    rv->v[2] = p.z * k;
}

void kin_rot_axis_angle(const kin_vec3 *axis, double angle, kin_mat3 *R)
{
    double h = 0.5 * angle, s = sin(h);
    kin_quat q = { cos(h), axis->v[0] * s, axis->v[1] * s, axis->v[2] * s };
    kin_quat_to_rot(&q, R);
}

void kin_rpy_to_rot(double roll, double pitch, double yaw, kin_mat3 *R)
{
    const double cr = cos(roll), sr = sin(roll);
    const double cp = cos(pitch), sp = sin(pitch);
    const double cy = cos(yaw), sy = sin(yaw);
    R->m[0][0] = cy * cp;
    R->m[0][1] = cy * sp * sr - sy * cr;
    R->m[0][2] = cy * sp * cr + sy * sr;
    R->m[1][0] = sy * cp;
    R->m[1][1] = sy * sp * sr + cy * cr;
    R->m[1][2] = sy * sp * cr - cy * sr;
    R->m[2][0] = -sp;
    R->m[2][1] = cp * sr;
    R->m[2][2] = cp * cr;
}

void kin_rot_to_rpy(const kin_mat3 *R, double *roll, double *pitch, double *yaw)
{
    const double (*m)[3] = R->m;
    const double cp = sqrt(m[0][0] * m[0][0] + m[1][0] * m[1][0]);
    *pitch = atan2(-m[2][0], cp);
    if (cp > 1e-12) {
        *roll = atan2(m[2][1], m[2][2]);
        *yaw = atan2(m[1][0], m[0][0]);
    } else {
        /* Gimbal lock: only yaw - roll (pitch = +90) or yaw + roll
         * (pitch = -90) is defined; put it all in yaw. */
        *roll = 0.0;
        *yaw = atan2(-m[0][1], m[1][1]);
    }
}

void kin_pose_identity(kin_pose *T)
{
    kin_m3_identity(&T->R);
    T->p.v[0] = T->p.v[1] = T->p.v[2] = 0.0;
}

void kin_pose_mul(const kin_pose *a, const kin_pose *b, kin_pose *out)
{
    kin_pose r;
    kin_m3_mul(&a->R, &b->R, &r.R);
    kin_m3_mul_v(&a->R, &b->p, &r.p);
    kin_v3_add(&r.p, &a->p, &r.p);
    *out = r;
}

void kin_pose_apply(const kin_pose *T, const kin_vec3 *p, kin_vec3 *out)
{
    kin_vec3 r;
    kin_m3_mul_v(&T->R, p, &r);
    kin_v3_add(&r, &T->p, out);
}

void kin_pose_from_xyz_rpy(double x, double y, double z, double roll,
                           double pitch, double yaw, kin_pose *T)
{
    kin_rpy_to_rot(roll, pitch, yaw, &T->R);
    T->p.v[0] = x;
    T->p.v[1] = y;
    T->p.v[2] = z;
}

void kin_orientation_error_thesis(const kin_mat3 *R_tar, const kin_mat3 *R_tcp,
                                  kin_vec3 *e_r)
{
    /* (5.12) with quaternions of both frames; equal to the quaternion of
     * R_ERR = R_TAR^T R_TCP (5.11). */
    kin_quat q_tar, q_tcp, q_tar_c, q_err;
    kin_rot_to_quat(R_tar, &q_tar);
    kin_rot_to_quat(R_tcp, &q_tcp);
    kin_quat_conj(&q_tar, &q_tar_c);
    kin_quat_mul(&q_tar_c, &q_tcp, &q_err);
    kin_quat_to_rotvec(&q_err, e_r); /* (5.13) */
}

void kin_orientation_error_base(const kin_mat3 *R_tar, const kin_mat3 *R_tcp,
                                kin_vec3 *e_r)
{
    kin_vec3 e_t;
    kin_orientation_error_thesis(R_tar, R_tcp, &e_t);
    kin_m3_mul_v(R_tar, &e_t, e_r);
    kin_v3_scale(e_r, -1.0, e_r);
}
