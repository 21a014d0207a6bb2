/*
 * command.h - the decoded form of every command of Table 4.1, and which
 * system state accepts which command (Fig. 4.6, 4.10).
 *
 * Whatever the transport (a scenario file now, DDS packets later), a command
 * is decoded into one `command` and goes through the same path: the command
 * parser (firmware/comm/cpm.h) checks state and plausibility, the real-time
 * cycle takes it and acknowledges it (CMD-DONE / CMD-FAIL), and tasks that
 * finish later report TSK-DONE with the same sequence number.
 *
 * Units inside a command are SI (rad, m, s); the edges convert.
 */
#ifndef MODICAS_COMMAND_H
#define MODICAS_COMMAND_H

#include <stdint.h>

#include "vf/vf_spec.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Table 4.1, in its order. Values are stable (they appear in telemetry). */
typedef enum {
    CMD_NONE = 0,
    CMD_ABORT = 1,  /* cancel any running operation: motion ramps to zero, hold */
    CMD_CVEL = 2,   /* Cartesian velocity */
    CMD_EXIT = 3,   /* finish everything, brakes on, terminate */
    CMD_GET = 4,    /* read a variable */
    CMD_GVF = 5,    /* guidance virtual fixture (later issue) */
    CMD_INIT = 6,   /* the host's configuration; ends the configuration state */
    CMD_JVEL = 7,   /* joint velocity */
    CMD_LIN = 8,    /* Cartesian straight line */
    CMD_PTP = 9,    /* joint point-to-point */
    CMD_RESET = 10, /* clear a recoverable error */
    CMD_SET = 11,   /* write a variable */
    CMD_START = 12, /* enter the running state */
    CMD_STOP = 13,  /* leave the running state (to wait) */
    CMD_TRK = 14,   /* patient tracking (later issue) */
    CMD_UNLOCK = 15,/* release / apply the brakes */
    CMD__COUNT,
    /* Not a command of Table 4.1 and never on the wire: the comm side's
     * signal, through the same command queue, that the commanding host's
     * DDS liveliness lease expired (firmware/comm/comm_dds.c). */
    CMD_INTERNAL_HOST_LOST = 0x100,
    /* The comm supervisor's signal that the comm process (DDS participant
     * and CPM) died or stalled (firmware/comm/comm_proc.c): FAULT_COMM_LOST. */
    CMD_INTERNAL_COMM_LOST = 0x101
} cmd_kind;

/* Instances the runtime tells apart (proto/commands.def lists them all). */
#define CMD_INST_START_CFG 1    /* START with a configuration (u.config.loops) */

/* Top-level states of Fig. 4.10. */
typedef enum {
    SYS_INIT = 0,
    SYS_CONFIG = 1,
    SYS_WAIT = 2,
    SYS_RUNNING = 3,
    SYS_EXIT = 4,
    SYS__COUNT
} sys_state;

/* Variables for GET / SET. */
typedef enum {
    VAR_NONE = 0,
    VAR_JOINTS = 1,     /* GET: q [rad] */
    VAR_TCP = 2,        /* GET: TCP pose; SET: the tool transform EE_T_TCP */
    VAR_STATE = 3,      /* GET: state, sub-state, faults */
    VAR_WRENCH = 4,     /* GET: FT wrench at the TCP */
    VAR_TOOL = 5,       /* SET: tool mass [kg] and centre of mass [m] */
    VAR_IK = 6,         /* SET: inverse kinematics method (0 DLS, 1 adjoint) */
    VAR_TIMING = 7,     /* GET: cycle statistics */
    VAR_HAND = 8,       /* SET: the simulated surgeon's hand (a simulated plant only):
                           v[0] mode (0 off, 1 wrench), v[1..6] wrench at the TCP,
                           base frame [N, N m], v[7] enabling switches (bits 0, 1) */
    VAR_PATIENT = 9,    /* SET: the simulated patient's motion (a plant with a patient only):
                           v[0] hal_patient_op, v[1..6] its values (hal.h, SI) */
    VAR_POINTER = 10,   /* SET: the simulated pointer's tip pose: v[0..2] [m], v[3..5]
                           roll pitch yaw [rad], base frame */
    VAR__COUNT
} cmd_var;

/* Knots of LIN's rate table (LIN_KNOTS in control/lin.h; checked there). */
#define CMD_LIN_KNOTS 64

/* CVEL frames: the values of cvel_frame in control/cvel.h. */
#define CMD_FRAME_BASE 0
#define CMD_FRAME_TCP 1

typedef struct {
    cmd_kind kind;
    uint16_t instance;      /* which instance of the command (MDL entry) */
    uint32_t seq;           /* the host's sequence number, echoed in acks */
    uint32_t host;          /* sender id: only the INIT host may command */
    uint8_t wait;           /* the host waits for TSK-DONE */
    union {
        struct {            /* PTP(q) and PTP(q, vmax, amax) */
            double q[6];
            double vmax[6], amax[6];
            uint8_t has_profile;
        } ptp;
        struct {            /* LIN(p, R) and LIN(p, rpy) both decode to R */
            double p[3];
            double R[9];    /* row-major base_R_tcp */
            /* Not on the wire: the CPM's path check fills them (control/lin.h,
             * the time law) and the cycle runs the line with them. */
            double T;       /* planned duration [s] */
            uint8_t n_rate; /* CMD_LIN_KNOTS, or 0: the nominal cubic */
            double rate[CMD_LIN_KNOTS]; /* the path rate table r(s) */
        } lin;
        struct { double qd[6]; } jvel;
        struct { double twist[6]; uint8_t frame; } cvel;
        struct {
            uint8_t release[6]; /* 1: release that joint's brake, 0: apply */
        } unlock;
        struct { uint8_t var; } get;
        struct {
            uint8_t var;
            double v[12];
        } set;
        struct {            /* INIT / START with a configuration */
            uint8_t loops;  /* bit 0 TCL-ROB, 1 HPL-FTS, 2 HPL-NAV; 0: keep */
            double tcp[6];  /* x y z [m], roll pitch yaw [rad]; NaN: keep */
            double tool_mass;       /* [kg]; NaN: keep */
            double tool_com[3];     /* [m] in the flange frame; NaN: keep */
        } config;
        vf_spec gvf;        /* GVF: one fixture (vf/vf_spec.h), 1192 bytes */
    } u;
} command;

/* Acknowledgement kinds (thesis 4.2.3 plus INIT-DONE). */
typedef enum {
    ACK_CMD_DONE = 1,
    ACK_CMD_FAIL = 2,
    ACK_TSK_DONE = 3,
    ACK_INIT_DONE = 4
} ack_kind;

/* Stable error codes of CMD-FAIL (values never change; docs/protocol.md). */
typedef enum {
    ERR_NONE = 0,
    ERR_WRONG_STATE = 1,        /* the command is not accepted in this state */
    ERR_NOT_FINITE = 2,         /* NaN or Inf in an argument */
    ERR_JOINT_LIMIT = 3,
    ERR_VEL_LIMIT = 4,
    ERR_ACC_LIMIT = 5,
    ERR_WORKSPACE = 6,          /* target outside the workspace */
    ERR_UNREACHABLE = 7,        /* path cannot be followed / crosses limits */
    ERR_BAD_ARGUMENT = 8,       /* malformed (e.g. not a rotation matrix) */
    ERR_NOT_AVAILABLE = 9,      /* not available in this build */
    ERR_BUSY = 10,              /* the hand-over queue is full: retry */
    ERR_BRAKES = 11,            /* motion needs the brakes released (UNLOCK) */
    ERR_FAULT_ACTIVE = 12,      /* a fault is latched: RESET first */
    ERR_NOT_OWNER = 13,         /* another host did INIT */
    ERR_DECODE = 14,            /* packet malformed (size, unknown id, ...) */
    ERR_HAL = 15,               /* the hardware refused */
    ERR_SUPERSEDED = 16,        /* replaced by a newer command before done */
    /* Decoding of packets (docs/protocol.md, "Refusals"): */
    ERR_TRUNCATED = 17,         /* shorter than the header or than its type definition */
    ERR_OVERSIZED = 18,         /* longer than the largest packet or than its type definition */
    ERR_SIZE_MISMATCH = 19,     /* the size field disagrees with the bytes received */
    ERR_UNKNOWN_ID = 20,        /* no MDL entry has this command ID */
    ERR_OUT_OF_RANGE = 21       /* an integer field (flag, enum, mask) outside its range */
} cmd_error;

#define ACK_MAX_DATA 12

typedef struct {
    ack_kind kind;
    cmd_kind cmd;
    uint32_t seq;           /* the command's sequence number (0: unsolicited) */
    uint32_t host;
    cmd_error code;
    uint64_t tick;          /* cycle that produced it */
    uint8_t ndata;          /* GET: number of values in data */
    double data[ACK_MAX_DATA]; /* GET: the values, SI */
    char reason[96];        /* CMD-FAIL: for a person */
} ack;

const char *cmd_name(cmd_kind k);
const char *sys_state_name(sys_state s);
const char *cmd_error_name(cmd_error e);
/* Whether state s accepts command k at all (Fig. 4.6 / 4.10). */
int cmd_allowed(sys_state s, cmd_kind k);

#ifdef __cplusplus
}
#endif

#endif
