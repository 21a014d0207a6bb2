/*
 * telemetry.h - one sample per control cycle, published by the real-time
 * cycle into a ring (full: the oldest is dropped and counted, the cycle
 * never waits), drained by the recorder (CSV) and later by the DTM.
 *
 * Everything in a sample is a function of the simulated inputs only: no
 * wall-clock values (those go to the timing statistics), so that two runs
 * of the same scenario in --clock sim give byte-identical CSV files.
 *
 * CSV units: SI, named in the header (q1_rad, tcp_x_m, fx_n, ...). The
 * columns, their order, names and formats: proto/telemetry_columns.def (the
 * host's `modicas record` writes the same; docs/protocol.md "Telemetry CSV").
 */
#ifndef MODICAS_TELEMETRY_H
#define MODICAS_TELEMETRY_H

#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint64_t tick;
    double t;                    /* [s] simulated / executive time since start */
    uint8_t state;               /* sys_state */
    uint8_t substate;            /* rob_substate */
    uint8_t servo_on;
    uint8_t brakes_released;     /* bit i: joint i released */
    double q[6], qd[6], qd_cmd[6];
    double q_ref[6];             /* PTP: the joint reference; otherwise q */
    double tcp_ref[3];           /* LIN: the TCP reference [m]; otherwise tcp_p */
    double tcp_p[3];             /* [m] */
    double tcp_q[4];             /* w x y z */
    double wrench[6];            /* FT wrench at the TCP, TCP frame [N, N m] */
    double wrench_sensor[6];     /* the calibrated reading before bias and dead load,
                                    sensor frame [N, N m] (the tool calibration's input) */
    uint32_t faults;             /* latched fault flags (runtime_fault bits) */
    uint32_t safety;             /* safety flags of this cycle */
    uint32_t drive_bits;         /* OR of the drives' status bits */
    uint32_t last_seq;           /* last command taken */
    /* guidance (GVF) diagnostics, 0 outside GVF */
    double vf_e_pos;             /* |e_Vp| (5.31) [m] */
    double vf_e_ori;             /* |e_Vr| (5.31) [rad] */
    uint32_t gvf_flags;          /* gvf_info_flags */
    uint8_t gvf_comp;            /* active compensation: position | orientation << 4 */
    uint8_t switches;            /* the handle's enabling switches */
    /* HPL-NAV's newest camera frame (TEL_NAV; not in the CSV): nav_seq 0 =
     * none yet; poses in the camera frame, hal_nav_index order */
    uint32_t nav_seq, nav_frame;
    double nav_stamp;            /* capture time, executive clock [s] */
    uint32_t nav_status[3];      /* hal_nav_body_bits */
    double robot_p[3], robot_q[4], patient_p[3], patient_q[4], pointer_p[3], pointer_q[4];
    double nav_rms[3];           /* [m] */
} telemetry_sample;

void telemetry_csv_header(FILE *f);
void telemetry_csv_row(FILE *f, const telemetry_sample *s);
/* The number of columns of a row (proto/telemetry_columns.def). */
int telemetry_csv_columns(void);

#ifdef __cplusplus
}
#endif

#endif
