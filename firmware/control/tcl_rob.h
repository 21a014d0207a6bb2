/*
 * tcl_rob.h - TCL-ROB, the time-critical robot task loop (thesis 4.3.3,
 * 4.5), with its sub-states and its state manager (4.3.4).
 *
 * Sub-states and how they switch (the function behind each arrow):
 *
 *          tcl_rob_request(cmd for another controller): switch_via_init
 *   HOLD | ctl --------------------------------------------> INIT (pending SWITCH)
 *   INIT ------ init_pass (tcl_rob_exec) -----------------> next = HOLD | JVEL | CVEL
 *                                                                  | PTP | LIN | GVF
 *   ctl ------- tcl_rob_request(cmd for ctl): update_in_place -> ctl (pending IN_PLACE,
 *                                                              re-planned next exec)
 *   any but OFF -- tcl_rob_ramp() (ABORT, STOP, EXIT, faults) --> RAMP
 *   RAMP ------ ramp_finished (arm stands) ---------------> INIT -> HOLD
 *   any ------- tcl_rob_off() (servos off) ---------------> OFF;  tcl_rob_init() -> HOLD
 *   (ctl: one of the controllers JVEL, CVEL, PTP, LIN, GVF)
 *
 *   - Every switch between different sub-states passes through INIT for one
 *     cycle: INIT starts the new controller from the measured state and
 *     holds the previous command for that cycle (the safety layer's
 *     acceleration limit makes the hand-over smooth).
 *   - A new command for the sub-state that is already active (a new PTP
 *     target while moving, a new JVEL set point) is taken in place: the
 *     controller re-plans, no INIT cycle (PTP "re-planned on a new target").
 *   - RAMP decelerates to zero (ABORT, STOP, EXIT, faults) and then goes to
 *     HOLD; `tcl_rob_stopped()` tells the runtime when the arm stands.
 *   - HOLD keeps the position where it began (P control on the joints).
 *   - OFF: the servos are off (outside RUNNING): output zero.
 *
 * The state manager's hand-over is lock-free by construction: requests are
 * made from inside the real-time cycle (the runtime pops them from the
 * command queue), so nothing else ever touches this struct.
 *
 * Every output goes through the safety layer (firmware/control/safety.h)
 * inside tcl_rob_exec().
 */
#ifndef MODICAS_TCL_ROB_H
#define MODICAS_TCL_ROB_H

#include <stdint.h>

#include "control/ctl_params.h"
#include "control/cvel.h"
#include "control/jvel.h"
#include "control/lin.h"
#include "control/ptp.h"
#include "control/safety.h"
#include "control/trk.h"
#include "core/command.h"
#include "kin/pa10_kin.h"
#include "vf/gvf.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    ROB_OFF = 0,
    ROB_INIT = 1,
    ROB_HOLD = 2,
    ROB_JVEL = 3,
    ROB_CVEL = 4,
    ROB_PTP = 5,
    ROB_LIN = 6,
    ROB_GVF = 7,
    ROB_TRK = 8,
    ROB_RAMP = 9,
    ROB__COUNT
} rob_substate;

/* What the state manager holds for the next tcl_rob_exec() (the field
 * pending_mode; `pending` is the command itself). */
typedef enum {
    ROB_PENDING_NONE = 0,       /* nothing waits */
    ROB_PENDING_SWITCH = 1,     /* a command for another controller: sub is INIT, and
                                   the INIT cycle starts it (sub becomes next) */
    ROB_PENDING_IN_PLACE = 2,   /* a command for the active controller: it re-plans in
                                   place at the start of the next cycle, no INIT pass */
} rob_pending;

/* The sub-state invariants tcl_rob_check() tests (0: all hold). Values from
 * 100 up, so that runtime_check_state() (core/runtime_check.h) can return
 * either its own or these in one int. */
typedef enum {
    ROB_INV_OK = 0,
    ROB_INV_SUB_RANGE = 100,        /* sub is a rob_substate */
    ROB_INV_NEXT_RANGE,             /* next is a rob_substate other than INIT */
    ROB_INV_PENDING_RANGE,          /* pending_mode is a rob_pending */
    ROB_INV_SWITCH_NOT_IN_INIT,     /* PENDING_SWITCH only in INIT, next = the command's */
    ROB_INV_IN_PLACE_OTHER_SUB,     /* PENDING_IN_PLACE only for the active controller */
    ROB_INV_INIT_WITHOUT_TARGET,    /* INIT with nothing pending leads to HOLD (after RAMP) */
    ROB_INV_OFF_NOT_CLEAR,          /* OFF: nothing pending, no active task, qd_prev zero */
    ROB_INV_RAMP_STOPPED,           /* RAMP is never `stopped` (it leaves RAMP when it is) */
    ROB_INV_GVF_HOLD_AND_RAMP,      /* guidance holds or brakes, never both */
    ROB_INV__END
} rob_invariant;

typedef struct {
    ctl_params p;
    double hold_kp;                 /* position hold gain [1/s] */
    rob_substate sub;
    rob_substate next;              /* where INIT leads */
    command pending;                /* the command the next exec starts (pending_mode) */
    rob_pending pending_mode;
    uint32_t active_seq;            /* command the running controller serves */
    uint8_t active_wait;            /* its host waits for TSK-DONE */
    uint8_t active_kind;            /* its cmd_kind */
    double t_start;                 /* when the controller started [s] */
    double hold_q[6];
    double qd_prev[6];              /* last output (after safety) */
    jvel_state jvel;
    cvel_state cvel;
    ptp_state ptp;
    lin_state lin;
    safety_state safety;
    uint32_t safety_flags;          /* of the last cycle */
    uint8_t stopped;                /* RAMP finished */
    uint8_t task_done;              /* the PTP / LIN controller reached its target */
    /* GVF (cooperative guidance) */
    gvf_params gp;
    gvf_state gvf;
    gvf_info ginfo;                 /* diagnostics of the last GVF cycle */
    double wrench[6];               /* hand wrench at the TCP, base frame (HPL-FTS) */
    unsigned switches;              /* enabling switches */
    uint8_t wrench_valid;
    uint8_t gvf_holding;            /* the switches are released: joint position hold */
    uint8_t gvf_ramping;            /* released, braking: hold_q follows the ramp's commands */
    uint8_t gvf_guided;             /* gvf_q_guided is valid (this guidance has guided) */
    double gvf_q_guided[6];         /* joints in the last guided cycle: where a release starts */
    int gvf_error;                  /* ctl_error that ended guidance (0: none) */
    /* TRK (patient tracking, control/trk.h) */
    trk_ctl trk;
    trk_input nav_in;               /* this cycle's navigation input (HPL-NAV) */
    /* A task that ended by itself with an error this cycle (TRK's stop): the
     * runtime sends its TSK-DONE with ended_code and ended_reason. */
    uint32_t ended_seq;
    uint8_t ended_kind;
    int ended_code;                 /* cmd_error */
    const char *ended_reason;       /* static text */
    const char *nav_fault;          /* TRK: the patient's marker lost too long (FAULT_NAV) */
} tcl_rob;

/* Initialization stage. */
void tcl_rob_init(tcl_rob *r, const ctl_params *p, double hold_kp, const double q[6]);
/* The state manager: switch to the command's controller (through INIT), or
 * update the active one in place. The command was checked by the parser. */
void tcl_rob_request(tcl_rob *r, const command *c);
/* Ramp to zero, then hold (ABORT, STOP, EXIT, faults). The active task, if
 * any, ends without TSK-DONE (its seq is returned, 0 if none). */
uint32_t tcl_rob_ramp(tcl_rob *r);
/* The guidance inputs of this cycle, from HPL-FTS (before tcl_rob_exec):
 * wrench at the TCP in the base frame [N; N m], gravity compensated and
 * filtered; the enabling switches; valid = 0 while the sensor is taring or
 * faulty (guidance then holds). */
void tcl_rob_set_guidance_input(tcl_rob *r, const double wrench_base[6], unsigned switches,
                                int valid);

/* TRK's navigation input of this cycle (before tcl_rob_exec). */
void tcl_rob_set_nav_input(tcl_rob *r, const trk_input *in);

/* Servos off: output zero, forget the controllers. */
void tcl_rob_off(tcl_rob *r);
int tcl_rob_stopped(const tcl_rob *r);
/* 1 if the arm stands under control: OFF, HOLD, or a PTP / LIN that reached
 * its target and holds it (what parameter changes such as SET tcp/tool need). */
int tcl_rob_standing(const tcl_rob *r);

/* Execution stage: one cycle. js: measured joints; t: executive time [s].
 * qd_out: the command after the safety layer. *done_seq: set to the seq of
 * a task that finished this cycle (TSK-DONE), else 0; *done_kind its
 * command. Returns the safety
 * flags of this cycle (safety.h). */
uint32_t tcl_rob_exec(tcl_rob *r, const ctl_joint_state *js, const pa10_fk *fk,
                      double t, double qd_out[6], uint32_t *done_seq, uint8_t *done_kind);

/* The active controller's reference for telemetry: joint reference (PTP;
 * else the measured q) and TCP reference position (LIN; else measured). */
void tcl_rob_reference(const tcl_rob *r, double t, const double q[6], const double tcp[3],
                       double q_ref[6], double tcp_ref[3]);

const char *rob_substate_name(rob_substate s);

/* The sub-state invariants (rob_invariant; SQLite's assert_pager_state()
 * style): ROB_INV_OK, or the first that does not hold. Read-only, no side
 * effects; runtime_check_state() calls it in every state. */
int tcl_rob_check(const tcl_rob *r);
/* Its name, for a report ("?" for an unknown value). */
const char *rob_invariant_name(int inv);

/*
 * GVF's acceleration limit (used by tcl_rob_exec in guidance; exported for
 * the tests). The admittance law has no inertia, so qd (the new command)
 * may differ from qd_prev (the last output) by more than qdd_max dt. Then
 * qd becomes alpha qd_prev + beta qd: one common factor for what is left of
 * the last motion and one for what is taken up of the new command, so that
 * the joint velocity stays a combination of two motions along their
 * fixtures (a per-joint clamp would bend the path), alpha + beta <= 1 (never
 * beyond the new command in any direction both share). alpha is made as small
 * as the limits allow, then beta as large: a deceleration toward the new
 * command (a push that eases off, a stop, the sliding that a switch from a
 * cone to a line ends) is never slowed down to the pace at which the new
 * command may speed up; from rest, or along an unchanged direction, it is
 * the common-factor ramp of the speed. Returns 1 if it changed qd.
 */
int tcl_rob_gvf_accel_limit(const ctl_params *p, const double qd_prev[6], double qd[6]);

#ifdef __cplusplus
}
#endif

#endif
