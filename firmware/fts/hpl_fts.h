/*
 * hpl_fts.h - HPL-FTS, the force/torque sensor task loop (thesis 4.3.3, 5.1,
 * Fig. 5.2).
 *
 * One sub-state, every cycle in this order:
 *   raw values -> wrench by the 6x6 calibration matrix -> sensor frame to the
 *   TCP frame (the wrench acting at the TCP, in TCP axes).
 * Mean value, drift compensation, the tremor filter and the tool's gravity
 * compensation are stages of the guidance issue and plug in between.
 *
 * Faults (the loop ends by error, the task manager ends running):
 *   - no new sample for HPL_FTS_STALE_LIMIT consecutive cycles,
 *   - a non-finite raw value,
 *   - the sensor reports saturation.
 *
 * Real-time: hpl_fts_exec() does not allocate, block or print.
 */
#ifndef MODICAS_HPL_FTS_H
#define MODICAS_HPL_FTS_H

#include <stdint.h>

#include "hal.h"
#include "kin/pa10_kin.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HPL_FTS_STALE_LIMIT 5

enum hpl_fts_fault {
    HPL_FTS_OK = 0,
    HPL_FTS_E_STALE = 1,
    HPL_FTS_E_NONFINITE = 2,
    HPL_FTS_E_SATURATED = 3,
    HPL_FTS_E_HAL = 4
};

typedef struct {
    double calib[6][6];             /* raw -> wrench in the sensor frame */
    kin_pose ee_T_sensor;           /* sensor frame in the flange frame */
    /* outputs */
    double wrench_sensor[6];        /* [N, N m] sensor frame */
    double wrench_tcp[6];           /* [N, N m] at the TCP, TCP frame */
    double wrench_base[6];          /* [N, N m] at the TCP, base frame */
    uint32_t last_seq;
    int stale_cycles;
    int fault;                      /* hpl_fts_fault */
    uint64_t samples;
} hpl_fts;

/* Initialization stage: identity calibration, sensor at the flange. */
void hpl_fts_init(hpl_fts *f);
/* Execution stage. Returns 0, or a hpl_fts_fault (latched in f->fault). */
int hpl_fts_exec(hpl_fts *f, hal_instance *hal, const pa10_kin_params *kp,
                 const pa10_fk *fk);

#ifdef __cplusplus
}
#endif

#endif
