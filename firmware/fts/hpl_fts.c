/*
 * hpl_fts.c - see hpl_fts.h.
 */
#include "hpl_fts.h"

#include <math.h>
#include <string.h>

void hpl_fts_init(hpl_fts *f)
{
    memset(f, 0, sizeof(*f));
    for (int i = 0; i < 6; i++)
        f->calib[i][i] = 1.0;
    kin_pose_identity(&f->ee_T_sensor);
}

/* Moves a wrench (force f, moment m about point a) to point b = a + r:
 * the moment about b is m - r x f. */
static void wrench_shift(const kin_vec3 *f, const kin_vec3 *m, const kin_vec3 *r, kin_vec3 *mb)
{
    kin_vec3 rxf;
    kin_v3_cross(r, f, &rxf);
    kin_v3_sub(m, &rxf, mb);
}

int hpl_fts_exec(hpl_fts *f, hal_instance *hal, const pa10_kin_params *kp,
                 const pa10_fk *fk)
{
    hal_fts_sample s;
    int rc = hal_fts_read(hal, &s);
    if (rc != HAL_OK && rc != HAL_ENODATA)
        return f->fault = HPL_FTS_E_HAL;
    if (rc == HAL_ENODATA || s.seq == f->last_seq) {
        if (++f->stale_cycles >= HPL_FTS_STALE_LIMIT)
            return f->fault = HPL_FTS_E_STALE;
        return HPL_FTS_OK; /* keep the last wrench for a few cycles */
    }
    f->stale_cycles = 0;
    f->last_seq = s.seq;
    if (!kin_all_finite(s.raw, 6))
        return f->fault = HPL_FTS_E_NONFINITE;
    if (s.status & HAL_FTS_SATURATED)
        return f->fault = HPL_FTS_E_SATURATED;
    f->samples++;

    for (int i = 0; i < 6; i++) {
        double acc = 0.0;
        for (int j = 0; j < 6; j++)
            acc += f->calib[i][j] * s.raw[j];
        f->wrench_sensor[i] = acc;
    }
    /* sensor frame -> flange frame -> TCP frame. With ee_R_s, ee_T_tcp:
     * f_tcp = tcp_R_ee ee_R_s f_s; moment moved from the sensor origin to
     * the TCP. */
    kin_vec3 fs = { { f->wrench_sensor[0], f->wrench_sensor[1], f->wrench_sensor[2] } };
    kin_vec3 ms = { { f->wrench_sensor[3], f->wrench_sensor[4], f->wrench_sensor[5] } };
    kin_vec3 fe, me, r, me_tcp, ft, mt, fb, mb;
    kin_m3_mul_v(&f->ee_T_sensor.R, &fs, &fe);
    kin_m3_mul_v(&f->ee_T_sensor.R, &ms, &me);
    kin_v3_sub(&kp->ee_T_tcp.p, &f->ee_T_sensor.p, &r);
    wrench_shift(&fe, &me, &r, &me_tcp);
    kin_m3_mul_tv(&kp->ee_T_tcp.R, &fe, &ft);
    kin_m3_mul_tv(&kp->ee_T_tcp.R, &me_tcp, &mt);
    kin_m3_mul_v(&fk->base_T_tcp.R, &ft, &fb);
    kin_m3_mul_v(&fk->base_T_tcp.R, &mt, &mb);
    for (int i = 0; i < 3; i++) {
        f->wrench_tcp[i] = ft.v[i];
        f->wrench_tcp[i + 3] = mt.v[i];
        f->wrench_base[i] = fb.v[i];
        f->wrench_base[i + 3] = mb.v[i];
    }
    return HPL_FTS_OK;
}
