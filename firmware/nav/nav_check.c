/*
 * nav_check.c - encoder / navigation redundancy (nav_check.h).
 */
#include "nav/nav_check.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "kin/kin_quat.h"

#define RAD2DEG (180.0 / 3.14159265358979323846)

void nav_check_default_params(nav_check_params *p)
{
    p->pos_max = 3e-3;
    p->ang_max = 1.5 / RAD2DEG;
    p->max_latency = 0.1;
    p->frames = 3;
}

void nav_check_reset(nav_check *c)
{
    c->head = 0;
    c->count = 0;
    c->last_seq = 0;
    c->have_seq = 0;
    c->bad_run = 0;
    c->pos_err = c->ang_err = c->latency = 0.0;
}

int nav_check_init(nav_check *c, const nav_check_params *p)
{
    memset(c, 0, sizeof(*c));
    nav_check_default_params(&c->p);
    if (!p || !isfinite(p->pos_max) || !isfinite(p->ang_max) || !isfinite(p->max_latency) ||
        p->pos_max < 0.0 || p->ang_max < 0.0 || p->max_latency < 0.0 || p->frames < 1)
        return NAV_CHECK_EINVAL;
    c->p = *p;
    return NAV_CHECK_OK;
}

void nav_check_record(nav_check *c, uint64_t stamp_ns, const double q[6])
{
    if (c->count) {
        uint32_t last = (c->head + NAV_CHECK_RING - 1) % NAV_CHECK_RING;
        if (stamp_ns <= c->ring[last].stamp_ns)
            return;
    }
    nav_check_sample *s = &c->ring[c->head];
    s->stamp_ns = stamp_ns;
    memcpy(s->q, q, sizeof(s->q));
    c->head = (c->head + 1) % NAV_CHECK_RING;
    if (c->count < NAV_CHECK_RING)
        c->count++;
}

int nav_check_q_at(const nav_check *c, uint64_t t_ns, double q[6])
{
    if (!c->count)
        return -1;
    /* newest to oldest: the first entry at or before t_ns */
    for (uint32_t k = 0; k < c->count; k++) {
        uint32_t i = (c->head + NAV_CHECK_RING - 1 - k) % NAV_CHECK_RING;
        const nav_check_sample *a = &c->ring[i];
        if (a->stamp_ns > t_ns)
            continue;
        if (k == 0) {
            if (a->stamp_ns != t_ns)
                return -1; /* newer than the newest entry */
            memcpy(q, a->q, sizeof(a->q));
            return 0;
        }
        const nav_check_sample *b = &c->ring[(i + 1) % NAV_CHECK_RING];
        double s = (double)(t_ns - a->stamp_ns) / (double)(b->stamp_ns - a->stamp_ns);
        for (int j = 0; j < 6; j++)
            q[j] = a->q[j] + s * (b->q[j] - a->q[j]);
        return 0;
    }
    return -1; /* older than the ring */
}

static void pose_inverse(const kin_pose *T, kin_pose *out)
{
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++)
            out->R.m[r][k] = T->R.m[k][r];
    for (int r = 0; r < 3; r++)
        out->p.v[r] = -(out->R.m[r][0] * T->p.v[0] + out->R.m[r][1] * T->p.v[1] +
                        out->R.m[r][2] * T->p.v[2]);
}

static int count_bad(nav_check *c, const char *what)
{
    c->bad_frames++;
    if (++c->bad_run < c->p.frames)
        return NAV_CHECK_OK;
    snprintf(c->reason, sizeof(c->reason), "encoder/camera mismatch: %s (%d frames)", what,
             c->bad_run);
    return NAV_CHECK_MISMATCH;
}

int nav_check_frame(nav_check *c, const pa10_kin_params *kp, const nav_registration *reg,
                    const hal_nav_frame *f)
{
    if (!reg || !reg->has_robot || !f || f->n_bodies <= HAL_NAV_ROBOT)
        return NAV_CHECK_SKIP;
    if (c->have_seq && f->seq == c->last_seq)
        return NAV_CHECK_SKIP;
    c->last_seq = f->seq;
    c->have_seq = 1;
    const hal_nav_body *b = &f->body[HAL_NAV_ROBOT];
    if (!b->valid || !c->count)
        return NAV_CHECK_SKIP;

    /* latency: the capture time against the newest joint sample */
    uint64_t newest = c->ring[(c->head + NAV_CHECK_RING - 1) % NAV_CHECK_RING].stamp_ns;
    c->latency = ((double)newest - (double)f->stamp_ns) * 1e-9;
    double q[6];
    char what[80];
    uint64_t oldest = c->ring[(c->head + NAV_CHECK_RING - c->count) % NAV_CHECK_RING].stamp_ns;
    if (f->stamp_ns < oldest && (double)(newest - oldest) * 1e-9 < c->p.max_latency)
        return NAV_CHECK_SKIP; /* the ring is younger than the limit (just started) */
    if (f->stamp_ns > newest) {
        /* stamped after the newest joint sample (stamps taken on arrival,
         * another clock's jitter): the newest q, unless far ahead */
        if (-c->latency > c->p.max_latency) {
            snprintf(what, sizeof(what), "camera frame stamped %.1f ms ahead of the joints (limit %.1f ms)",
                     -1e3 * c->latency, 1e3 * c->p.max_latency);
            return count_bad(c, what);
        }
        memcpy(q, c->ring[(c->head + NAV_CHECK_RING - 1) % NAV_CHECK_RING].q, sizeof(q));
    } else if (c->latency > c->p.max_latency || nav_check_q_at(c, f->stamp_ns, q) != 0) {
        snprintf(what, sizeof(what), "camera frame %.1f ms old (limit %.1f ms)", 1e3 * c->latency,
                 1e3 * c->p.max_latency);
        return count_bad(c, what);
    }

    pa10_fk fk;
    if (pa10_fk_compute(kp, q, &fk) != 0)
        return NAV_CHECK_SKIP;
    kin_pose cam_T_base, cam_T_flange, pred;
    pose_inverse(&reg->base_T_cam, &cam_T_base);
    kin_pose_mul(&cam_T_base, &fk.base_T_ee, &cam_T_flange);
    kin_pose_mul(&cam_T_flange, &reg->flange_T_marker, &pred);

    kin_quat qm = { b->q[0], b->q[1], b->q[2], b->q[3] };
    if (kin_quat_normalize(&qm, &qm) != 0)
        return NAV_CHECK_SKIP;
    kin_mat3 Rm;
    kin_quat_to_rot(&qm, &Rm);
    double d2 = 0.0;
    for (int i = 0; i < 3; i++) {
        double d = b->p[i] - pred.p.v[i];
        d2 += d * d;
    }
    /* angle of R_pred^T R_meas from its trace */
    double tr = 0.0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            tr += pred.R.m[k][i] * Rm.m[k][i];
    double ca = 0.5 * (tr - 1.0);
    ca = ca > 1.0 ? 1.0 : (ca < -1.0 ? -1.0 : ca);
    c->pos_err = sqrt(d2);
    c->ang_err = acos(ca);
    c->checked++;
    if (c->pos_err > c->max_pos_err)
        c->max_pos_err = c->pos_err;
    if (c->ang_err > c->max_ang_err)
        c->max_ang_err = c->ang_err;
    int bad_pos = c->p.pos_max > 0.0 && c->pos_err > c->p.pos_max;
    int bad_ang = c->p.ang_max > 0.0 && c->ang_err > c->p.ang_max;
    if (!bad_pos && !bad_ang) {
        c->bad_run = 0;
        return NAV_CHECK_OK;
    }
    snprintf(what, sizeof(what), "%.2f mm, %.2f deg (limits %.2f mm, %.2f deg)", 1e3 * c->pos_err,
             c->ang_err * RAD2DEG, 1e3 * c->p.pos_max, c->p.ang_max * RAD2DEG);
    return count_bad(c, what);
}
