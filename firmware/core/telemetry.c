/*
 * telemetry.c - CSV form of a telemetry sample. Not real-time: called by the
 * recorder between cycles (sim) or from the normal-priority thread.
 * The columns, their names and formats are proto/telemetry_columns.def (the
 * host's `modicas record` writes the same); %.17g keeps every double
 * exactly, so equal runs give equal files.
 */
#include "telemetry.h"

#include <inttypes.h>

/* Where each telemetry field of the column list lives in a sample (a field
 * of the list without a line here does not compile). */
#define TEL_AT_tick(s) (&(s)->tick)
#define TEL_AT_t(s) (&(s)->t)
#define TEL_AT_state(s) (&(s)->state)
#define TEL_AT_substate(s) (&(s)->substate)
#define TEL_AT_servo_on(s) (&(s)->servo_on)
#define TEL_AT_brakes_released(s) (&(s)->brakes_released)
#define TEL_AT_q(s) ((s)->q)
#define TEL_AT_qd(s) ((s)->qd)
#define TEL_AT_qd_cmd(s) ((s)->qd_cmd)
#define TEL_AT_q_ref(s) ((s)->q_ref)
#define TEL_AT_tcp_ref(s) ((s)->tcp_ref)
#define TEL_AT_tcp_p(s) ((s)->tcp_p)
#define TEL_AT_tcp_q(s) ((s)->tcp_q)
#define TEL_AT_f(s) ((s)->wrench)
#define TEL_AT_m(s) ((s)->wrench + 3)
#define TEL_AT_faults(s) (&(s)->faults)
#define TEL_AT_safety(s) (&(s)->safety)
#define TEL_AT_drive_bits(s) (&(s)->drive_bits)
#define TEL_AT_last_seq(s) (&(s)->last_seq)
#define TEL_AT_vf_e_pos(s) (&(s)->vf_e_pos)
#define TEL_AT_vf_e_ori(s) (&(s)->vf_e_ori)
#define TEL_AT_gvf_flags(s) (&(s)->gvf_flags)
#define TEL_AT_gvf_comp(s) (&(s)->gvf_comp)
#define TEL_AT_switches(s) (&(s)->switches)

static void put_U(FILE *f, const char *sep, uint64_t v) { fprintf(f, "%s%" PRIu64, sep, v); }
static void put_X(FILE *f, const char *sep, uint32_t v) { fprintf(f, "%s0x%08x", sep, v); }
static void put_F(FILE *f, const char *sep, double v) { fprintf(f, "%s%.17g", sep, v); }

void telemetry_csv_header(FILE *f)
{
    const char *sep = "";
#define MODICAS_TEL_COLUMN(name, field, index, loop, fmt, doc) \
    fprintf(f, "%s%s", sep, #name);                            \
    sep = ",";
#include "telemetry_columns.def"
    fputc('\n', f);
}

void telemetry_csv_row(FILE *f, const telemetry_sample *s)
{
    const char *sep = "";
#define MODICAS_TEL_COLUMN(name, field, index, loop, fmt, doc) \
    put_##fmt(f, sep, TEL_AT_##field(s)[index]);               \
    sep = ",";
#include "telemetry_columns.def"
    fputc('\n', f);
}

int telemetry_csv_columns(void)
{
    int n = 0;
#define MODICAS_TEL_COLUMN(name, field, index, loop, fmt, doc) n++;
#include "telemetry_columns.def"
    return n;
}
