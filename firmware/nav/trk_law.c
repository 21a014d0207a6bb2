/*
 * trk_law.c - the patient-tracking law (trk_law.h; thesis 4.5.6, Fig. 4.18).
 */
#include "nav/trk_law.h"

#include <math.h>
#include <string.h>

void trk_params_default(trk_params *p)
{
    memset(p, 0, sizeof *p);
    p->kp_pos = 20.0;
    p->kp_ori = 20.0;
    p->v_max = 0.05;
    p->w_max = 0.5;
    p->d_max = 0.03;
    p->v_patient_max = 0.05;
    p->hold_after = 0.1;
    p->extrap_max = 0.1;
    p->alpha = 0.5;
    p->beta = 0.1;
    p->compensate = 1;
}

int trk_params_check(const trk_params *p)
{
    const double pos[] = { p->kp_pos, p->kp_ori, p->v_max, p->w_max, p->d_max,
                           p->v_patient_max, p->hold_after };
    for (unsigned i = 0; i < sizeof pos / sizeof pos[0]; i++)
        if (!kin_positive(pos[i]))
            return -1;
    if (!kin_nonneg(p->extrap_max) || !(p->alpha > 0.0 && p->alpha <= 1.0) ||
        !(p->beta > 0.0 && p->beta < 2.0 && p->beta <= 4.0 - 2.0 * p->alpha))
        return -1;
    return p->compensate <= 1 ? 0 : -1;
}

void trk_pose_inverse(const kin_pose *T, kin_pose *out)
{
    kin_pose r;
    kin_m3_transpose(&T->R, &r.R);
    kin_m3_mul_v(&r.R, &T->p, &r.p);
    kin_v3_scale(&r.p, -1.0, &r.p);
    *out = r;
}

void trk_pose_advance(const kin_pose *T, const kin_vec3 *v, const kin_vec3 *w, double dt,
                      kin_pose *out)
{
    kin_pose r;
    double ang = kin_v3_norm(w) * dt;
    if (ang > 0.0) {
        kin_vec3 axis;
        kin_mat3 dR;
        kin_v3_scale(w, 1.0 / kin_v3_norm(w), &axis);
        kin_rot_axis_angle(&axis, ang, &dR);
        kin_m3_mul(&dR, &T->R, &r.R);      /* a rotation about a base-frame axis */
    } else {
        r.R = T->R;
    }
    kin_vec3 dp;
    kin_v3_scale(v, dt, &dp);
    kin_v3_add(&T->p, &dp, &r.p);
    *out = r;
}

static int pose_finite(const kin_pose *T)
{
    return kin_all_finite(&T->R.m[0][0], 9) && kin_all_finite(T->p.v, 3);
}

int trk_start(trk_state *s, const trk_params *p, const kin_pose *base_T_cam,
              const kin_pose *cam_T_mp, uint64_t stamp_ns, const kin_pose *base_T_tcp)
{
    if (!s || !p || !base_T_cam || !cam_T_mp || !base_T_tcp || trk_params_check(p) != 0 ||
        !pose_finite(base_T_cam) || !pose_finite(cam_T_mp) || !pose_finite(base_T_tcp))
        return -1;
    memset(s, 0, sizeof *s);
    s->p = *p;
    s->base_T_cam = *base_T_cam;
    kin_pose_mul(base_T_cam, cam_T_mp, &s->base_T_mp);
    kin_pose mp_T_base;
    trk_pose_inverse(&s->base_T_mp, &mp_T_base);
    kin_pose_mul(&mp_T_base, base_T_tcp, &s->mp_T_tcp);
    s->base_T_mp_raw = s->base_T_mp;
    s->p_mp0 = s->base_T_mp.p;
    s->stamp_ns = stamp_ns;
    s->started = 1;
    s->status = TRK_TRACKING;
    return 0;
}

static double ns_to_s(int64_t ns) { return (double)ns * 1e-9; }

/* Rotation vector of R_a R_b^T (the rotation from b to a, base frame). */
static void rot_residual(const kin_mat3 *Ra, const kin_mat3 *Rb, kin_vec3 *rv)
{
    kin_mat3 d;
    kin_quat q;
    kin_m3_mul_nt(Ra, Rb, &d);
    kin_rot_to_quat(&d, &q);
    kin_quat_to_rotvec(&q, rv);
}

int trk_sample(trk_state *s, const kin_pose *cam_T_mp, uint64_t stamp_ns)
{
    if (!s->started || !pose_finite(cam_T_mp) || stamp_ns <= s->stamp_ns)
        return -1;
    kin_pose z;
    kin_pose_mul(&s->base_T_cam, cam_T_mp, &z);
    double dt = ns_to_s((int64_t)(stamp_ns - s->stamp_ns));
    if (!s->have_twist) {
        /* the filter starts from the first sample with a zero twist (the
         * patient at rest when tracking starts): a twist from the first two
         * noisy samples alone (0.25 mm over 17 ms: 15 mm/s) would throw the
         * tool off by a millimetre before the filter caught it */
        s->have_twist = 1;
    }
    {
        /* alpha-beta filter on position and orientation: predict with the
         * twist, correct by alpha of the residual, the twist by beta/dt */
        kin_pose pred;
        trk_pose_advance(&s->base_T_mp, &s->v_mp, &s->w_mp, dt, &pred);
        kin_vec3 rp, rr;
        kin_v3_sub(&z.p, &pred.p, &rp);
        rot_residual(&z.R, &pred.R, &rr);
        const double a = s->p.alpha, b = s->p.beta;
        kin_vec3 dp, dr;
        kin_v3_scale(&rp, a, &dp);
        kin_v3_scale(&rr, a, &dr);
        trk_pose_advance(&pred, &dp, &dr, 1.0, &s->base_T_mp);
        for (int i = 0; i < 3; i++) {
            s->v_mp.v[i] += b / dt * rp.v[i];
            s->w_mp.v[i] += b / dt * rr.v[i];
        }
    }
    s->base_T_mp_raw = z;
    s->stamp_ns = stamp_ns;
    if (s->status == TRK_HOLD)
        s->status = TRK_TRACKING;   /* a fresh sample ends a hold */
    if (s->status == TRK_TRACKING) {
        kin_vec3 d;
        kin_v3_sub(&z.p, &s->p_mp0, &d);
        if (kin_v3_norm(&d) > s->p.d_max)
            s->status = TRK_STOP_DISTANCE;
        else if (kin_v3_norm(&s->v_mp) > s->p.v_patient_max)
            s->status = TRK_STOP_SPEED;
    }
    return (int)s->status;
}

void trk_patient_now(const trk_state *s, uint64_t now_ns, kin_pose *base_T_mp)
{
    double age = now_ns > s->stamp_ns ? ns_to_s((int64_t)(now_ns - s->stamp_ns)) : 0.0;
    if (!s->p.compensate) {
        *base_T_mp = s->base_T_mp_raw;
        return;
    }
    if (!s->have_twist) {
        *base_T_mp = s->base_T_mp;
        return;
    }
    if (age > s->p.extrap_max)
        age = s->p.extrap_max;
    trk_pose_advance(&s->base_T_mp, &s->v_mp, &s->w_mp, age, base_T_mp);
}

static void clamp_norm(double *x, double max)
{
    double n = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    if (n > max) {
        double k = max / n;
        x[0] *= k; x[1] *= k; x[2] *= k;
    }
}

trk_status trk_step(trk_state *s, uint64_t now_ns, const kin_pose *base_T_tcp,
                    double twist[6], kin_pose *base_T_des)
{
    for (int i = 0; i < 6; i++)
        twist[i] = 0.0;
    if (!s->started) {
        *base_T_des = *base_T_tcp;
        return TRK_HOLD;
    }
    kin_pose mp;
    trk_patient_now(s, now_ns, &mp);
    kin_pose_mul(&mp, &s->mp_T_tcp, base_T_des);
    if (s->status == TRK_STOP_DISTANCE || s->status == TRK_STOP_SPEED)
        return s->status;
    double age = now_ns > s->stamp_ns ? ns_to_s((int64_t)(now_ns - s->stamp_ns)) : 0.0;
    if (age > s->p.hold_after) {
        s->status = TRK_HOLD;
        return TRK_HOLD;
    }
    s->status = TRK_TRACKING;
    /* feed-forward: the patient's twist carried to the desired TCP point */
    kin_vec3 vff = { { 0, 0, 0 } }, wff = { { 0, 0, 0 } };
    if (s->p.compensate && s->have_twist) {
        kin_vec3 r, wxr;
        kin_v3_sub(&base_T_des->p, &mp.p, &r);
        kin_v3_cross(&s->w_mp, &r, &wxr);
        kin_v3_add(&s->v_mp, &wxr, &vff);
        wff = s->w_mp;
    }
    /* feedback (5.10): e_p = p_des - p_tcp, e_r = rotvec(R_des R_tcp^T) */
    kin_vec3 ep, er;
    kin_v3_sub(&base_T_des->p, &base_T_tcp->p, &ep);
    kin_orientation_error_base(&base_T_des->R, &base_T_tcp->R, &er);
    for (int i = 0; i < 3; i++) {
        twist[i] = vff.v[i] + s->p.kp_pos * ep.v[i];
        twist[3 + i] = wff.v[i] + s->p.kp_ori * er.v[i];
    }
    clamp_norm(twist, s->p.v_max);
    clamp_norm(twist + 3, s->p.w_max);
    return TRK_TRACKING;
}
