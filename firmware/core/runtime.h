/*
 * runtime.h - the target's state machine (thesis 4.3.1, Fig. 4.10), the task
 * manager (4.3.2) with its task loops (4.3.3), and one cycle of the
 * executive (architecture section 2).
 *
 * State diagram (sys_state), with the function behind each transition
 * (runtime.c; take_command() gates a host's command, then calls its cmd_*):
 *
 *   INITIALIZATION --runtime_open() ok--> CONFIGURATION
 *        |                                      | INIT from a host (cmd_init):
 *        +--hardware failed--> EXIT             |   configuration loaded, INIT-DONE
 *                                               v
 *                     +-------------------->  WAIT  <----------------------------+
 *                     |  STOP (cmd_stop, ramp,  |  START (cmd_start; no latched   |
 *                     |  then leave_running)    |  fault): task manager starts the|
 *                     |  recoverable fault      |  loops, servos on, brakes       |
 *                     |  (raise_fault: ramp,    v  applied                        |
 *                     +--- brakes, source) RUNNING                                 |
 *                                               |  EXIT (cmd_exit: ramp, brakes)   |
 *                        unrecoverable fault    v                                  |
 *                        or EXIT ------------> EXIT   (enter_exit: servos off,     |
 *                                                      brakes on; terminal)       |
 *   In WAIT: RESET (cmd_reset) clears a latched fault (if the drives report
 *   none); UNLOCK (cmd_unlock) is the emergency mode (brakes released with
 *   the servos off); INIT again reconfigures; SET changes parameters. The
 *   comm side's signals: on_host_lost, on_comm_lost (faults).
 *
 * The invariants relating these fields (and TCL-ROB's sub-state) are
 * checked by runtime_check_state() (core/runtime_check.h); the cycle asserts
 * them in sanitizer builds.
 *
 * Guarantees per state:
 *   CONFIGURATION, WAIT: servos off; brakes applied unless the emergency
 *     UNLOCK released them.
 *   RUNNING: servos on; motion only with every brake released (UNLOCK) and
 *     no fault; every output passed the safety layer.
 *   EXIT: servos off, brakes applied, the HAL closed.
 *
 * Faults are sticky: once latched, a fault stays until RESET in WAIT,
 * because a fault that clears itself hides its cause from the person who
 * has to look at it.
 *
 * Threads: runtime_cycle() runs in the one real-time thread. Commands reach it
 * through cmd_q (from the command parser), a scenario's HAND and FAULT lines
 * through sim_q (from the scenario feeder), acknowledgements and telemetry
 * leave through ack_q and tel_q. The parser reads a consistent snapshot of
 * the state through a seqlock. Nothing in runtime_cycle() allocates, blocks
 * or prints.
 */
#ifndef MODICAS_RUNTIME_H
#define MODICAS_RUNTIME_H

#include <stdint.h>

#include "command.h"
#include "config.h"
#include "hal.h"
#include "kin/kin_ik.h"
#include "spsc.h"
#include "telemetry.h"
#include "control/tcl_rob.h"
#include "fts/hpl_fts.h"
#include "nav/hpl_nav.h"
#include "nav/nav_registration.h"
#include "nav/nav_check.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Latched fault causes (telemetry `faults`, GET state): the bits and their
 * meanings are in proto/telemetry_bits.def. */
enum runtime_fault {
    FAULT_NONE = 0,
#define MODICAS_FAULT_BIT(name, bit, text) FAULT_##name = 1u << (bit),
#include "telemetry_bits.def"
};

/* Task loops under the task manager. */
typedef enum { TASK_TCL_ROB = 0, TASK_HPL_FTS = 1, TASK_HPL_NAV = 2, TASK__COUNT } task_id;

typedef struct {
    const char *name;
    uint8_t enabled;                /* from the configuration */
    uint8_t running;
    uint32_t divider;               /* runs every divider-th tick */
    uint64_t cycles;
} task_loop;

/* The snapshot the command parser reads (seqlock-protected). */
typedef struct {
    sys_state state;
    rob_substate substate;
    uint32_t faults;
    uint32_t owner;                 /* host that did INIT (0: none) */
    uint8_t brakes_released;        /* bit mask */
    uint8_t servo_on;
    double q[6], qd[6];
    double tcp_p[3], tcp_R[9];
    double wrench[6];
    uint64_t tick;
    double t;
} runtime_snapshot;

/* A seqlock whose data are atomic words (relaxed loads and stores), so that
 * a reader overlapping the writer reads stale words - and retries - rather
 * than racing with it (C11: a data race on plain memory is undefined, and
 * make tsan reported it). */
#define RT_SNAP_WORDS ((sizeof(runtime_snapshot) + 7) / 8)

typedef struct snapshot_lock_s {
    MODICAS_ATOMIC(uint32_t) seq;
    MODICAS_ATOMIC(uint64_t) data[RT_SNAP_WORDS]; /* a runtime_snapshot, word by word */
} snapshot_lock;

/* The simulated world's events of a scenario file (HAND and FAULT lines,
 * firmware/core/scenario.h): not commands - no host sends them and the
 * command parser never sees them. The scenario feeder hands them to the
 * cycle through sim_q (runtime_submit_sim); the cycle applies them at its
 * very start, before it reads the HAL, so the plant, read and stepped by
 * the cycle's thread, is touched by that thread only (with --clock realtime
 * the feeder runs in another thread), and a line of tick N acts in cycle N
 * as it did when the feeder called the HAL itself (--clock sim). What the
 * HAL refuses comes back through sim_refused_q (runtime_pop_sim_refusal). */
typedef enum { RT_SIM_HAND = 1, RT_SIM_FAULT = 2, RT_SIM_PATIENT = 3, RT_SIM_POINTER = 4 } rt_sim_kind;

typedef struct {
    rt_sim_kind kind;
    int line;                       /* the scenario line, for a report */
    int rc;                         /* refusals: the HAL's status */
    hal_hand hand;                  /* RT_SIM_HAND: hal_sim_set_hand */
    hal_inject_kind fault;          /* RT_SIM_FAULT: hal_sim_inject(fault, fault_arg) */
    int fault_arg;
    hal_patient_cmd patient;        /* RT_SIM_PATIENT: hal_sim_patient */
    double pointer[6];              /* RT_SIM_POINTER: tip x y z [m], roll pitch yaw [rad], base */
} rt_sim_event;

#define RT_CMD_QUEUE 64
#define RT_ACK_QUEUE 256
#define RT_TEL_QUEUE 4096
#define RT_SIM_QUEUE 64
#define RT_SIM_REFUSED_QUEUE 16

typedef struct {
    modicas_config cfg;
    hal_instance *hal;
    hal_instance *nav_hal;          /* HPL-NAV's instance: hal, another (--nav), or NULL (none) */
    pa10_kin_params kin;
    double dt;                      /* control period [s] */

    sys_state state;
    uint32_t owner;                 /* host of the INIT */
    uint32_t faults;
    char fault_reason[128];
    uint8_t emergency;              /* WAIT with the brakes released, servos off */
    uint8_t brake_release[6];
    uint8_t exit_requested;         /* EXIT taken: ramp, then exit */
    uint8_t stop_requested;         /* STOP taken or recoverable fault: ramp, then wait */
    uint8_t closed;

    task_loop task[TASK__COUNT];
    tcl_rob rob;
    hpl_fts fts;
    hpl_nav nav;
    nav_check nav_chk;              /* encoder/camera redundancy (nav/nav_check.h) */
    nav_registration nav_reg;       /* [nav] registration, read at start-up (TRK, redundancy) */

    hal_robot_state robot;
    hal_robot_command out;
    pa10_fk fk;

    uint64_t tick;
    double t;
    uint32_t last_seq;
    uint32_t last_safety;
    uint32_t overruns_in_row;
    uint64_t overruns;              /* all overruns */
    double late_last, late_max;     /* wake-up lateness [s] */
    double compute_last, compute_max; /* compute time of a cycle [s] */
    uint32_t read_failures;         /* consecutive failed robot reads */

    /* hand-over queues and their storage */
    spsc_queue cmd_q, ack_q, tel_q;
    command cmd_store[RT_CMD_QUEUE];
    ack ack_store[RT_ACK_QUEUE];
    telemetry_sample tel_store[RT_TEL_QUEUE];
    spsc_queue sim_q, sim_refused_q;     /* feeder -> cycle, cycle -> feeder */
    rt_sim_event sim_store[RT_SIM_QUEUE];
    rt_sim_event sim_refused_store[RT_SIM_REFUSED_QUEUE];
    snapshot_lock snap;
} modicas_runtime;

/* Start-up (not real-time): copies cfg, opens the HAL instance by name,
 * reads the arm once. Ends in CONFIGURATION, or returns -1 with err (and the
 * runtime in EXIT). */
int runtime_open(modicas_runtime *rt, const modicas_config *cfg, char *err, size_t errlen);

/* One cycle of the executive (architecture section 2, steps 2-9, after a
 * step 1 of our own: the scenario's HAND and FAULT lines queued in sim_q
 * reach the simulated HAL): read the HAL, run the task loops, take commands, control, safety, write the HAL,
 * publish. Real-time: no allocation, no blocking, no printing.
 * Returns 1 while the runtime goes on, 0 once it has reached EXIT. */
int runtime_cycle(modicas_runtime *rt);

/* Called by the executive after every cycle with its wake-up lateness and
 * compute time [s] (0 where not measured) and whether it overran its
 * period; counted for GET timing and the overrun fault. */
void runtime_note_timing(modicas_runtime *rt, double late, double compute, int overran);

/* Closes the HAL (servos off, brakes applied). Safe to call twice. */
void runtime_close(modicas_runtime *rt);

/* Reads a consistent copy of the snapshot (any thread). */
void runtime_snapshot_read(modicas_runtime *rt, runtime_snapshot *out);

/* The seqlock itself, for a copy of the snapshot kept elsewhere (the comm
 * process's view in shared memory, firmware/comm/comm_proc.h): one writer,
 * any number of readers; a reader retries while a write is under way. */
void snapshot_lock_read(snapshot_lock *l, runtime_snapshot *out);
void snapshot_lock_write(snapshot_lock *l, const runtime_snapshot *in);

/* For the command parser: hand a checked command to the cycle.
 * 1 if queued, 0 if the queue is full. */
int runtime_submit(modicas_runtime *rt, const command *c);
/* Acknowledgements from the cycle, 1 if one was popped. */
int runtime_pop_ack(modicas_runtime *rt, ack *a);
/* Posts an ack from outside the cycle (the parser's CMD-FAIL). */
int runtime_post_ack(modicas_runtime *rt, const ack *a);
int runtime_pop_telemetry(modicas_runtime *rt, telemetry_sample *s);
/* For the scenario feeder (the one producer): hand a HAND or FAULT line to
 * the cycle. 1 if queued, 0 if the queue is full (try again later). */
int runtime_submit_sim(modicas_runtime *rt, const rt_sim_event *e);
/* An event the HAL refused (e->rc says why), 1 if one was popped. At most
 * RT_SIM_REFUSED_QUEUE wait; later refusals are dropped until popped. */
int runtime_pop_sim_refusal(modicas_runtime *rt, rt_sim_event *e);

const char *runtime_fault_string(uint32_t faults, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif
