/*
 * trk.h - the patient-tracking controller, TRK (thesis 4.5.6, Fig. 4.18):
 * TCL-ROB's TRK sub-state. Each cycle the newest navigation sample of the
 * patient's rigid body (HPL-NAV) goes into the tracking law (nav/trk_law.h:
 * the tool-patient relation fixed at the start, latency extrapolation, the
 * TRK speed limits, stop on a patient too far or too fast, hold on stale
 * samples), and its TCP twist becomes joint velocities through the
 * singularity-robust inverse of CVEL (p->ik_cvel, with the adjoint's memory:
 * ctl_ik_step), so tracking passes the wrist singularity as CVEL does.
 *
 *   trk_ctl_start --> TRACKING <--> HOLD --(held > hold_fault_after)--> *fault
 *                        |
 *                        +--(patient too far / too fast)--> *stop (latched)
 *
 * The caller (tcl_rob.c) turns a stop into a ramp to zero and a TSK-DONE
 * with the reason (trk_ctl_reason), and a fault into FAULT_NAV.
 *
 * Real-time: O(1), no allocation, no printing.
 */
#ifndef MODICAS_TRK_H
#define MODICAS_TRK_H

#include <stdint.h>

#include "control/ctl_params.h"
#include "kin/kin_ik.h"
#include "nav/trk_law.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The navigation input of one cycle (from HPL-NAV, set by the runtime). */
typedef struct {
    kin_pose base_T_cam;        /* the registration (robot to camera) */
    uint8_t registered;         /* base_T_cam is a loaded registration */
    kin_pose cam_T_mp;          /* the newest sample of the patient's RB */
    uint64_t stamp_ns;          /* its capture time (executive clock) */
    uint32_t seq;               /* frame sequence (a new value: a new sample) */
    uint8_t valid;              /* the patient's RB was seen in that frame */
    uint8_t running;            /* HPL-NAV runs */
    uint64_t now_ns;            /* this cycle's time (executive clock) */
} trk_input;

typedef enum {
    TRK_CTL_OK = 0,
    TRK_CTL_STOPPED = 1,        /* a latched stop: ramp and end the task */
    TRK_CTL_FAULT = 2,          /* no patient sample for too long: FAULT_NAV */
    TRK_CTL_NOT_READY = 3       /* no registration, no navigation, patient not seen:
                                   the task cannot start */
} trk_ctl_result;

typedef struct {
    trk_params law_params;
    double hold_fault_after;    /* [s] a hold this long is a fault */
    trk_state law;
    kin_adjoint_state adj;
    uint32_t last_seq;
    uint64_t hold_since_ns;
    uint8_t holding;
    trk_status status;
    double e_pos, e_ori;        /* the relation's error this cycle [m, rad] */
    const char *reason;         /* why it stopped or cannot start (static text) */
} trk_ctl;

/* Parameters of the law and the hold fault (defaults: trk_params_default,
 * 1 s). */
void trk_ctl_init(trk_ctl *t, const trk_params *lp, double hold_fault_after);

/* Starts tracking from the newest sample: TRK_CTL_OK, or TRK_CTL_NOT_READY
 * with t->reason. */
trk_ctl_result trk_ctl_start(trk_ctl *t, const trk_input *in, const pa10_fk *fk);

/* One cycle: qd (joint velocities before the safety layer). TRK_CTL_OK (qd
 * tracks or, in a hold, is zero), TRK_CTL_STOPPED / TRK_CTL_FAULT (qd zero,
 * t->reason says why), or CTL-level failure of the inverse reported as
 * TRK_CTL_STOPPED with its reason. */
trk_ctl_result trk_ctl_step(trk_ctl *t, const ctl_params *p, const trk_input *in,
                            const pa10_fk *fk, double qd[6]);

#ifdef __cplusplus
}
#endif

#endif
