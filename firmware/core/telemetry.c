/*
 * telemetry.c - CSV form of a telemetry sample. Not real-time: called by the
 * recorder between cycles (sim) or from the normal-priority thread.
 * %.17g keeps every double exactly, so equal runs give equal files.
 */
#include "telemetry.h"

#include <inttypes.h>

void telemetry_csv_header(FILE *f)
{
    fputs("tick,time_s,state,substate,servo_on,brakes_released", f);
    for (int i = 1; i <= 6; i++) fprintf(f, ",q%d_rad", i);
    for (int i = 1; i <= 6; i++) fprintf(f, ",qd%d_rad_s", i);
    for (int i = 1; i <= 6; i++) fprintf(f, ",qdcmd%d_rad_s", i);
    for (int i = 1; i <= 6; i++) fprintf(f, ",qref%d_rad", i);
    fputs(",tcpref_x_m,tcpref_y_m,tcpref_z_m", f);
    fputs(",tcp_x_m,tcp_y_m,tcp_z_m,tcp_qw,tcp_qx,tcp_qy,tcp_qz", f);
    fputs(",fx_n,fy_n,fz_n,tx_nm,ty_nm,tz_nm,faults,safety,drive_bits,last_seq", f);
    fputs(",vf_e_pos_m,vf_e_ori_rad,gvf_flags,gvf_comp,switches\n", f);
}

void telemetry_csv_row(FILE *f, const telemetry_sample *s)
{
    fprintf(f, "%" PRIu64 ",%.17g,%u,%u,%u,%u", s->tick, s->t, s->state, s->substate,
            s->servo_on, s->brakes_released);
    for (int i = 0; i < 6; i++) fprintf(f, ",%.17g", s->q[i]);
    for (int i = 0; i < 6; i++) fprintf(f, ",%.17g", s->qd[i]);
    for (int i = 0; i < 6; i++) fprintf(f, ",%.17g", s->qd_cmd[i]);
    for (int i = 0; i < 6; i++) fprintf(f, ",%.17g", s->q_ref[i]);
    for (int i = 0; i < 3; i++) fprintf(f, ",%.17g", s->tcp_ref[i]);
    for (int i = 0; i < 3; i++) fprintf(f, ",%.17g", s->tcp_p[i]);
    for (int i = 0; i < 4; i++) fprintf(f, ",%.17g", s->tcp_q[i]);
    for (int i = 0; i < 6; i++) fprintf(f, ",%.17g", s->wrench[i]);
    fprintf(f, ",0x%08x,0x%08x,0x%08x,%u", s->faults, s->safety, s->drive_bits, s->last_seq);
    fprintf(f, ",%.17g,%.17g,0x%08x,%u,%u\n", s->vf_e_pos, s->vf_e_ori, s->gvf_flags,
            s->gvf_comp, s->switches);
}
