/*
 * config.h - the configuration of modicasd: built-in defaults, an INI file
 * (parsed by libinih), every value validated.
 *
 * Units: the file speaks the units a person writes, and each key says which
 * (`_deg`, `_mm`, `_hz`, `_s`, `_mm_s`, ...). This struct holds SI values
 * only; the conversion happens once, in config.c.
 *
 * A bad value is reported as "FILE:LINE: [section] key: what is wrong", and
 * loading stops at the first error; the struct is then left as it was
 * before the call (the load works on a copy).
 *
 * config/modicasd.ini documents every key with its default.
 */
#ifndef MODICAS_CONFIG_H
#define MODICAS_CONFIG_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { CLOCK_MODE_SIM = 0, CLOCK_MODE_REALTIME = 1 } clock_mode;
typedef enum { IK_DLS = 0, IK_ADJOINT = 1 } ik_method;

#define CFG_HAL_NAME_LEN 32
#define CFG_PATH_LEN 256

typedef struct {
    /* [executive] */
    double rate_hz;              /* control rate of TCL-ROB [Hz] */
    clock_mode clock;
    double pace;                 /* sim clock: 0 = as fast as possible, 1 = real time */
    int rt_priority;             /* SCHED_FIFO priority in realtime mode */
    int rt_cpu;                  /* CPU to pin the cycle to (-1: none) */
    char service_cpus[CFG_HAL_NAME_LEN]; /* CPUs of the non-real-time side, a systemd
                                  * CPUAffinity= list ("" = all; read by the unit
                                  * generator, docs/deployment.md) */
    double max_time;             /* stop after this much (sim) time [s] (0: no limit) */

    /* [loops] which task loops run and their rates */
    int loop_fts, loop_nav;      /* 0/1 (TCL-ROB always runs) */
    int fts_divider;             /* HPL-FTS runs every N-th tick */
    int nav_divider;             /* HPL-NAV runs every N-th tick */

    /* [hal] */
    char hal[CFG_HAL_NAME_LEN];
    char model[CFG_PATH_LEN];    /* MJCF for the mujoco plant ("" = built-in path) */
    char can_iface[CFG_HAL_NAME_LEN];
    /* the navigation instance, chosen apart from the arm's (docs/ndi.md):
     * "" = the arm's instance if it has a navigation system, "none" = off */
    char nav[CFG_HAL_NAME_LEN];
    char nav_addr[CFG_PATH_LEN];   /* HOST[:PORT] of an NDI tracker (instance ndi) */
    char nav_tool[3][CFG_PATH_LEN]; /* tool definition files (robot, patient, pointer); "" none */
    char nav_truth_udp[CFG_HAL_NAME_LEN]; /* [hal] nav_truth_udp: the plant's ground truth
                                    to HOST:PORT over UDP ("" = off; docs/plant.md) */
    /* the CAN link as the PC must have it (the service's can-setup brings
     * it up so, modicasd --check-rt checks it) */
    int can_bitrate;             /* [bit/s] */
    int can_data_bitrate;        /* CAN FD data phase [bit/s], 0: classic CAN */
    int can_restart_ms;          /* automatic restart after bus-off [ms] */
    int can_txqueuelen;          /* transmit queue [frames] */
    double q0[6];                /* initial joints of a simulated arm [rad] */
    uint64_t seed;

    /* [sim] sensor imperfections of simulated instances */
    double fts_noise_sigma;      /* [N] */
    double fts_bias_drift;       /* [N/sqrt(s)] */
    double nav_rate_hz;
    double nav_noise_sigma;      /* [m] */
    double nav_latency;          /* [s] */
    /* The simulated plant's true tool, when it differs from what the
     * controller believes ([tool]): what the tool calibration must find.
     * sim_tool_mass < 0: the plant carries the [tool] values. */
    double sim_tool_mass;        /* [kg] */
    double sim_tool_com[3];      /* [m] flange frame */

    /* [limits] */
    double q_min[6], q_max[6];   /* [rad] */
    double joint_margin;         /* [rad] kept from the limits */
    double qd_max[6];            /* [rad/s] */
    double qdd_max[6];           /* [rad/s^2] */
    double tcp_v_max;            /* [m/s] */
    double tcp_w_max;            /* [rad/s] */
    double tcp_a_max;            /* [m/s^2] */
    double tcp_alpha_max;        /* [rad/s^2] */
    double coop_v_max;           /* TCP speed limit in cooperative mode [m/s] */

    /* [tool] */
    double tcp[6];               /* x y z [m], roll pitch yaw [rad] */
    double tool_mass;            /* [kg] */
    double tool_com[3];          /* [m] flange frame */

    /* [fts] the HPL-FTS signal chain (docs/fts.md) */
    char fts_calib_file[CFG_PATH_LEN]; /* sensor's 6x6 calibration matrix ("" = identity) */
    char fts_tool_file[CFG_PATH_LEN];  /* per-tool calibration of calibrate-tool ("" = [tool]) */
    double fts_sensor[6];        /* sensor frame in the flange frame: x y z [m], r p y [rad] */
    int fts_mean_samples;        /* moving mean [samples] */
    int fts_filter_order;        /* tremor low-pass order 1..4 */
    double fts_cutoff_hz;        /* its cut-off [Hz] (0: off) */
    double fts_tare_time;        /* bias measurement after START [s] */
    double fts_bias_tau;         /* drift tracking time constant [s] (0: off) */
    double fts_bias_gate_f;      /* [N] */
    double fts_bias_gate_t;      /* [N m] */
    double fts_overload_f;       /* [N] */
    double fts_overload_t;       /* [N m] */
    double fts_range_f;          /* [N] */
    double fts_range_t;          /* [N m] */
    double fts_stale_time;       /* [s] */
    double nav_timeout;          /* [s] HPL-NAV: no camera frame for this long is FAULT_NAV (0: off) */
    char nav_registration_file[CFG_PATH_LEN]; /* [nav] registration: read at INIT ("" = none;
                                   firmware/nav/nav_registration.h) */
    double nav_mismatch_pos;     /* [nav] mismatch_mm: encoder/camera position error that counts [m] (0: off) */
    double nav_mismatch_ang;     /* [nav] mismatch_deg [rad] (0: off) */
    double nav_mismatch_latency; /* [nav] mismatch_latency_ms: older camera frames count [s] */
    int nav_mismatch_frames;     /* [nav] mismatch_frames: this many in a row: FAULT_NAV_MISMATCH */

    /* [control] */
    ik_method ik;
    double cmd_timeout;          /* JVEL/CVEL set point age that ramps to zero [s] */

    /* [trk] patient tracking (control/trk.h, nav/trk_law.h; docs/controllers.md TRK) */
    double trk_kp_pos, trk_kp_ori;   /* [1/s] */
    double trk_v_max;            /* [m/s] */
    double trk_w_max;            /* [rad/s] */
    double trk_d_max;            /* patient displacement that stops [m] */
    double trk_v_patient_max;    /* patient speed that stops [m/s] */
    double trk_hold_after;       /* sample age that holds [s] */
    double trk_extrap_max;       /* longest latency extrapolation [s] */
    double trk_alpha, trk_beta;  /* the alpha-beta filter */
    int trk_compensate;          /* 0/1: latency compensation */
    double trk_hold_fault;       /* a hold this long is FAULT_NAV [s] */
    double ptp_kp;               /* [1/s] */
    double lin_kp_pos, lin_kp_ori; /* [1/s] */
    double lin_v_max;            /* LIN's TCP speed limit [m/s] (at most tcp_v_max) */
    double ptp_tol;              /* [rad] */
    double lin_tol_pos;          /* [m] */
    double lin_tol_ori;          /* [rad] */
    double hold_kp;              /* position hold gain [1/s] */

    /* [safety] */
    double tracking_tol;         /* |qd_meas - qd_cmd| that counts as not following [rad/s] */
    double tracking_time;        /* ... for this long is a fault [s] */
    double overrun_limit;        /* this many consecutive overruns is a fault (realtime) */
} modicas_config;

void config_defaults(modicas_config *c);

/* Loads path over the current values. Returns 0, or -1 with a message
 * "path:line: [section] key: reason" in err. c is unchanged on error. */
int config_load(modicas_config *c, const char *path, char *err, size_t errlen);

/* Same for a string (tests); name is used in messages. */
int config_load_string(modicas_config *c, const char *text, const char *name,
                       char *err, size_t errlen);

/* Cross-field validation (rates divide, limits ordered, ...). 0 or -1 + err. */
int config_validate(const modicas_config *c, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
