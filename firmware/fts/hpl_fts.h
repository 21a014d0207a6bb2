/*
 * hpl_fts.h - HPL-FTS, the force/torque sensor task loop (thesis 4.3.3,
 * 5.1, Fig. 5.2): data acquisition and signal conditioning of the wrist
 * sensor behind the handle, for the guidance controller (GVF, chapter 5).
 *
 * One sub-state (4.3.3: "each calculation is performed sequentially one
 * after the other every cycle time"), every execution in this order:
 *
 *   1. read the HAL sample; stale / NaN / saturation checks (faults below)
 *   2. voltage-to-force: w_cal = C raw, C the sensor's 6x6 calibration
 *      matrix (identity for both simulated instances)
 *   3. mean value: moving mean over mean_samples           -> wrench_sensor
 *   4. gravity compensation (Heindl [48], fts_tool.h): subtract the tool's
 *      dead load [m g_s ; c_s x m g_s] for the current orientation
 *   5. drift compensation: subtract the bias. The bias is measured (tare)
 *      for tare_s after every restart and then tracked with time constant
 *      bias_tau_s, but only while nobody holds the handle (both enabling
 *      switches released) and the arm stands still, and a residual larger
 *      than the gate is taken for a touch, not for drift   -> bias
 *   6. hand wrench at the sensor -> at the TCP, base axes  -> wrench_base_unfiltered
 *   7. tremor low-pass (fts_filter.h: Butterworth, order and cut-off from
 *      the configuration) in base axes                   -> wrench_base
 *   8. the same in TCP axes                               -> wrench_tcp
 *
 * Departure from Fig. 5.2's order (filter, then gravity compensation): the
 * dead load and the bias are subtracted before the low-pass, and the
 * low-pass runs in base axes. The dead load changes with the orientation;
 * subtracting it after a filter with ~90 ms delay would leave a transient
 * of about m g w tau while the tool turns (0.15 kg at 1 rad/s: 0.13 N), and
 * a hand force that stays put in the room would be smeared by the turning
 * sensor frame. Linear stages commute otherwise.
 *
 * For the guidance controller (firmware/vf): read f->out (hpl_fts_output).
 * Move the arm only while out.valid && out.enabled; out.wrench_base is the
 * surgeon's hand wrench acting at the TCP, in base axes, [N; N m].
 *
 * States of the loop:
 *
 *   [TARE: valid = 0] --tare_s of quiet samples--> [RUN: valid = 1]
 *   [TARE] or [RUN] --stale / NaN / saturation / HAL error--> [FAULT: valid = 0]
 *   any --hpl_fts_restart()--> [TARE]   (tare_s = 0: straight to RUN, bias
 *                                        from the tool file or 0)
 * The fault is sticky (the task manager ends the loops, 4.3.2) until the
 * next restart, so that its cause stays readable; hpl_fts_exec() returns
 * it on every call without touching the sensor.
 *
 * Faults and their causes (hpl_fts_describe() words them with the value):
 *   HPL_FTS_E_STALE      no new sample for stale_s (at least 2 loop cycles),
 *                        or the sample lacks HAL_FTS_VALID
 *   HPL_FTS_E_NONFINITE  a raw value is NaN or infinite
 *   HPL_FTS_E_SATURATED  the sensor reports saturation (HAL_FTS_SATURATED)
 *   HPL_FTS_E_HAL        the HAL read failed (not HAL_OK / HAL_ENODATA)
 *   HPL_FTS_E_RANGE      |F| > range_f or |M| > range_t of the calibrated reading
 *
 * Real-time: hpl_fts_exec() does not allocate, block or print. No globals.
 * Units SI; frames named base_T_x as in kin/pa10_kin.h.
 */
#ifndef MODICAS_HPL_FTS_H
#define MODICAS_HPL_FTS_H

#include <stddef.h>
#include <stdint.h>

#include "fts_filter.h"
#include "fts_tool.h"
#include "hal.h"
#include "kin/pa10_kin.h"

#ifdef __cplusplus
extern "C" {
#endif

enum hpl_fts_fault {
    HPL_FTS_OK = 0,
    HPL_FTS_E_STALE = 1,
    HPL_FTS_E_NONFINITE = 2,
    HPL_FTS_E_SATURATED = 3,
    HPL_FTS_E_HAL = 4,
    HPL_FTS_E_RANGE = 5,
    HPL_FTS_E_PARAM = 6         /* hpl_fts_init(): a parameter is invalid */
};

#define HPL_FTS_SWITCH_MASK 0x03u

typedef struct {
    double period;              /* of this loop: control period x divider [s] */
    double calib[6][6];         /* raw -> wrench, sensor frame */
    kin_pose ee_T_sensor;       /* sensor frame in the flange frame */
    fts_tool tool;              /* dead load; its bias is the start value */
    double g_base[3];           /* gravity, base frame [m/s^2] */
    int mean_samples;           /* 1..FTS_MEAN_MAX */
    int filter_order;           /* 1..4 */
    double cutoff_hz;           /* tremor low-pass (0: off) */
    double tare_s;              /* bias measurement after a restart (0: none) */
    double bias_tau_s;          /* drift tracking time constant (0: none) */
    double bias_gate_f;         /* residual beyond this is a touch, not drift [N] */
    double bias_gate_t;         /* [N m] */
    double still_v, still_w;    /* "the arm stands still" below these [m/s], [rad/s] */
    double overload_f;          /* out.overload above this hand force [N] */
    double overload_t;          /* ... or hand torque [N m] */
    double range_f, range_t;    /* measuring range [N], [N m]: beyond is a fault */
    double stale_s;             /* no new sample for this long is a fault [s] */
} hpl_fts_params;

/* What the loop hands to the guidance controller and to telemetry. */
typedef struct {
    double wrench_base[6];      /* hand wrench at the TCP, base axes, filtered [N; N m]:
                                   THE guidance input */
    double wrench_tcp[6];       /* the same in TCP axes */
    double wrench_base_unfiltered[6]; /* before the tremor filter (overload, tests) */
    double wrench_sensor[6];    /* calibrated reading, sensor frame, moment about the sensor
                                   origin, mean value: before bias and dead load (input of
                                   the tool calibration, tool_calib.h) */
    double bias[6];             /* current bias estimate, sensor frame */
    uint8_t switches;           /* the handle's enabling switches as read (bits 0, 1) */
    uint8_t enabled;            /* 1 while at least one switch is held */
    uint8_t valid;              /* 1: no fault, tared, a sample seen: wrench_* usable */
    uint8_t tared;              /* the bias measurement after the restart is done */
    uint8_t overload;           /* unfiltered hand force or torque above the overload limit */
    uint8_t still;              /* the arm stood still in this cycle */
    int fault;                  /* hpl_fts_fault (sticky), 0: none */
    double fault_value;         /* the offending figure: |F| [N] or |M| [N m] (RANGE,
                                   SATURATED), the age [s] (STALE), the HAL status (HAL) */
    int fault_channel;          /* NONFINITE: the raw channel 0..5; RANGE: 0 force, 3 torque */
    uint32_t seq;               /* HAL seq of the sample the outputs come from */
    uint64_t stamp_ns;          /* its time stamp */
    int stale_cycles;           /* cycles since the last new sample */
} hpl_fts_output;

typedef struct {
    hpl_fts_params p;
    fts_lowpass lp;
    fts_mean mean;
    int stale_limit;            /* cycles */
    double com_s[3];            /* tool centre of mass, sensor frame [m] */
    double tare_acc[6];
    int tare_n;
    kin_pose prev_ee;           /* flange pose of the last execution */
    int have_prev;
    int have_sample;
    uint32_t last_seq;
    uint64_t samples;           /* new samples processed */
    hpl_fts_output out;
} hpl_fts;

/* Defaults (docs/fts.md): identity C, sensor 30 mm along the flange z (the
 * plant's ft_site), no tool, g = (0, 0, -9.81), mean 1, 4th order at 4.5 Hz,
 * tare 0.2 s, drift tau 5 s with gates 1 N / 0.1 N m, still below 2 mm/s and
 * 0.02 rad/s, overload 100 N / 10 N m, range 500 N / 50 N m, stale 5 ms. */
void hpl_fts_params_default(hpl_fts_params *p, double period);

/* HPL_FTS_OK, or HPL_FTS_E_PARAM with the first bad parameter named in why
 * (may be NULL). */
int hpl_fts_params_check(const hpl_fts_params *p, char *why, size_t len);

/* Initialization stage: checks and takes the parameters, designs the
 * filter, then hpl_fts_restart(). HPL_FTS_OK or HPL_FTS_E_PARAM (f is then
 * set up with the defaults for that period, so that exec still works). */
int hpl_fts_init(hpl_fts *f, const hpl_fts_params *p);
/* Back to TARE with the parameters kept (the task manager's init stage at
 * every START): clears the fault, the filters and the bias estimate. */
void hpl_fts_restart(hpl_fts *f);
/* Execution stage, once per loop period. kp: the current tool (TCP) and
 * arm; fk: the forward kinematics of this cycle's joint angles. Returns
 * HPL_FTS_OK or the (sticky) hpl_fts_fault. */
int hpl_fts_exec(hpl_fts *f, hal_instance *hal, const pa10_kin_params *kp, const pa10_fk *fk);

/* A new dead load (SET tool / INIT mass, com): mass [kg] in [0, 20], com in
 * the flange frame [m]; mass NaN or com NULL / com[0] NaN: keep that part.
 * The bias estimate is kept. HPL_FTS_OK or HPL_FTS_E_PARAM (nothing
 * changed). Not during hpl_fts_exec(). */
int hpl_fts_set_tool(hpl_fts *f, double mass, const double com_ee[3]);

/* The guidance input and flags. */
static inline const hpl_fts_output *hpl_fts_get(const hpl_fts *f)
{
    return &f->out;
}

/* The fault's cause in words ("" for none); static strings. */
const char *hpl_fts_strerror(int fault);
/* The fault with its value, e.g. "force/torque sensor: saturated (|F| =
 * 612.3 N)", into buf. Returns the length written (snprintf semantics). */
int hpl_fts_describe(const hpl_fts *f, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif
