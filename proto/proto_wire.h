/*
 * proto_wire.h - the wire structures of the modicas command protocol
 * (thesis 4.2.1): what a command, an acknowledgement and a telemetry packet
 * carry, as C structs, and the names and numbers of the protocol
 * (proto/names.def). Part of libmodicas_proto, the protocol's leaf library:
 * it includes nothing but the C library, so a host (host_tools/lib, a
 * third-party client) and the target share these types without sharing
 * any firmware header.
 *
 * Contract:
 *   - These structs are the *wire* form: each member is what one field of
 *     proto/commands.def carries (the table names these members), in SI
 *     units. The target's command parser (firmware/comm/cpm_wire.h)
 *     translates them to and from the firmware's own types; a firmware
 *     refactor changes that translation, never these structs.
 *   - Every enum value here is stable (never changed, never reused); the
 *     firmware checks at compile time that its enums agree (cpm_wire.c).
 *   - proto_fixture is the wire form of one virtual fixture (thesis 5.8,
 *     the GVF command), member for member the fields of the GVF entry.
 */
#ifndef MODICAS_PROTO_WIRE_H
#define MODICAS_PROTO_WIRE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- names and numbers (proto/names.def) ---------------------------------- */

typedef enum {
#define PROTO_NAME_CMD(name, value) PROTO_CMD_##name = value,
#include "names.def"
    PROTO_CMD__COUNT
} proto_cmd_kind;

typedef enum {
#define PROTO_NAME_STATE(name, value, text) PROTO_STATE_##name = value,
#include "names.def"
    PROTO_STATE__COUNT
} proto_state;

typedef enum {
#define PROTO_NAME_SUB(name, value) PROTO_SUB_##name = value,
#include "names.def"
    PROTO_SUB__COUNT
} proto_substate;

typedef enum {
#define PROTO_NAME_VAR(name, value, text) PROTO_VAR_##name = value,
#include "names.def"
    PROTO_VAR__COUNT
} proto_var;

typedef enum {
#define PROTO_NAME_ACK(name, value, text) PROTO_ACK_##name = value,
#include "names.def"
    PROTO_ACK__END
} proto_ack_kind;

typedef enum {
#define PROTO_NAME_ERR(name, value) PROTO_ERR_##name = value,
#include "names.def"
    PROTO_ERR__COUNT
} proto_error;

/* The START instance with a configuration (START_CFG). */
#define PROTO_INST_START_CFG 1
/* CVEL frames. */
#define PROTO_FRAME_BASE 0
#define PROTO_FRAME_TCP 1

/* ---- the fixture specification (GVF), thesis 5.8 ------------------------------ */

/* Translational part (5.8.2-5.8.7). */
enum {
    PROTO_VF_T_FIXED = 0, PROTO_VF_T_FREE = 1, PROTO_VF_T_LINE = 2, PROTO_VF_T_PLANE = 3,
    PROTO_VF_T_TUBE = 4, PROTO_VF_T_CONE = 5, PROTO_VF_T_SPLINE = 6, PROTO_VF_T__COUNT
};
/* Rotational part. */
enum {
    PROTO_VF_R_FIXED = 0, PROTO_VF_R_FREE = 1, PROTO_VF_R_AXIS = 2, PROTO_VF_R_TWO_AXES = 3,
    PROTO_VF_R__COUNT
};
/* Frame of l and a. */
enum { PROTO_VF_FRAME_BASE = 0, PROTO_VF_FRAME_TARGET = 1, PROTO_VF_FRAME_TCP = 2, PROTO_VF_FRAME__COUNT };
/* Error compensation: none (5.18), manual (5.19)-(5.21), automatic (5.10). */
enum { PROTO_VF_COMP_NONE = 0, PROTO_VF_COMP_MANUAL = 1, PROTO_VF_COMP_AUTO = 2, PROTO_VF_COMP__COUNT };
/* Inverse kinematics (thesis 6.6). */
enum { PROTO_VF_IK_AUTO = 0, PROTO_VF_IK_DLS = 1, PROTO_VF_IK_ADJOINT = 2, PROTO_VF_IK__COUNT };

#define PROTO_VF_SPLINE_MAX_PTS 32
#define PROTO_VF_F_TARGET_AT_TCP (1u << 0) /* target := measured TCP pose at the start */
#define PROTO_VF_F_BOUND_U (1u << 1)       /* translational boundary (5.16) */
#define PROTO_VF_F_SQUARE (1u << 2)        /* plane: square boundary */
#define PROTO_VF_F_BOUND_UR (1u << 3)      /* rotational boundary (5.16) */
#define PROTO_VF_F_BOUND_V (1u << 4)       /* spline: a tube around the curve */
#define PROTO_VF_F_NO_CHORD (1u << 5)      /* spline: no chord feed-forward */
#define PROTO_VF_F__ALL ((1u << 6) - 1u)

/* One fixture, the GVF command's fields (docs/fixtures.md has the meaning
 * of each; the checks are the target's). */
typedef struct {
    uint8_t trans, rot, frame, comp, ik;   /* the enums above */
    uint8_t n_exp;                         /* exponent n of (5.17) */
    uint8_t n_pts;                         /* spline control points used */
    uint32_t flags;                        /* PROTO_VF_F_* */
    double target_p[3];                    /* p_TAR, base frame [m] (5.8) */
    double target_R[9];                    /* base_R_tar, row-major */
    double l[2][3];                        /* linear virtual units l1, l2 */
    double a[2][3];                        /* angular virtual units a1, a2 */
    double c_u[6], c_v[6];                 /* diag C_U, C_V of (5.7) */
    double r_u[2];                         /* translational boundary [m] */
    double mu_u;                           /* its transition [m] */
    double r_ur, mu_ur;                    /* rotational boundary, transition [rad] */
    double r_v, mu_v;                      /* tube radius, wall transition [m] */
    double cone_phi;                       /* cone half-angle [rad] (5.24) */
    double mu_e[2];                        /* approach transitions [m, rad] (5.23) */
    double k_d;                            /* (5.19) */
    double k_v[2];                         /* (5.22) gains [1/s] */
    double e_thr[2];                       /* 5.10 thresholds [m, rad] */
    double pts[PROTO_VF_SPLINE_MAX_PTS][3];/* spline control points, base frame [m] */
} proto_fixture;

/* ---- packets -------------------------------------------------------------------- */

/* A command: which entry (kind + instance), the transport's fields and the
 * arguments of that entry. */
typedef struct {
    uint16_t kind;          /* proto_cmd_kind */
    uint16_t instance;      /* the entry's instance */
    uint32_t seq;           /* the host's sequence number, echoed in acks */
    uint32_t host;          /* sender id */
    uint8_t wait;           /* the host waits for TSK-DONE */
    union {
        struct {            /* PTP_Q, PTP_QVA */
            double q[6];
            double vmax[6], amax[6];
            uint8_t has_profile;    /* 3: PTP_QVA (vmax and amax given) */
        } ptp;
        struct {            /* LIN_R (p, R), LIN_RPY (p, rpy) */
            double p[3];
            double R[9];    /* row-major base_R_tcp */
            double rpy[3];  /* R = Rz(yaw) Ry(pitch) Rx(roll) */
        } lin;
        struct { double qd[6]; } jvel;
        struct { double twist[6]; uint8_t frame; } cvel;
        struct { uint8_t release[6]; } unlock;
        struct { uint8_t var; } get;          /* proto_var */
        struct { uint8_t var; double v[12]; } set;
        struct {            /* INIT_CFG, START_CFG; NaN / 0: keep */
            uint8_t loops;
            double tcp[6];
            double tool_mass;
            double tool_com[3];
        } config;
        proto_fixture gvf;
    } u;
} proto_command;

#define PROTO_ACK_MAX_DATA 12
#define PROTO_REASON_MAX 96

typedef struct {
    uint16_t kind;          /* proto_ack_kind */
    uint32_t cmd;           /* proto_cmd_kind of the command */
    uint32_t seq;           /* the command's sequence number (0: unsolicited) */
    uint32_t host;
    uint32_t code;          /* proto_error */
    uint64_t tick;          /* cycle that produced it */
    uint8_t ndata;          /* GET: number of values in data */
    double data[PROTO_ACK_MAX_DATA];
    char reason[PROTO_REASON_MAX];
} proto_ack;

/* TEL_ROB, TEL_FTS and TEL_NAV (one struct for all; each entry uses its fields). */
typedef struct {
    uint64_t tick;
    double t;
    uint8_t state, substate, servo_on, brakes_released;
    double q[6], qd[6], qd_cmd[6], q_ref[6];
    double tcp_p[3], tcp_q[4], tcp_ref[3];
    uint32_t faults, safety, drive_bits, last_seq;
    double vf_e_pos, vf_e_ori;
    uint32_t gvf_flags;
    uint8_t gvf_comp, switches;
    double wrench[6];
    double wrench_sensor[6];
    /* TEL_NAV: the newest camera frame, camera frame, hal_nav_index order */
    uint32_t nav_seq, nav_frame;
    double nav_stamp;                      /* capture time, executive clock [s] */
    uint32_t nav_status[3];                /* hal_nav_body_bits */
    double robot_p[3], robot_q[4], patient_p[3], patient_q[4], pointer_p[3], pointer_q[4];
    double nav_rms[3];                     /* [m] */
} proto_telemetry;

/* ---- names ------------------------------------------------------------------------ */

/* "ABORT", ...; "?" for a value not in names.def (all of these). */
const char *proto_cmd_name(int kind);
const char *proto_state_name(int state);       /* "INITIALIZATION", ... */
const char *proto_substate_name(int sub);      /* "OFF", "HOLD", ... */
const char *proto_var_name(int var);           /* "joints", ... */
const char *proto_error_name(int code);        /* "WRONG_STATE", ... */
const char *proto_ack_name(int kind);          /* "CMD-DONE", ... */
/* The value of a name (case-insensitive), or -1. */
int proto_cmd_from_name(const char *name);
int proto_var_from_name(const char *name);

#ifdef __cplusplus
}
#endif

#endif
