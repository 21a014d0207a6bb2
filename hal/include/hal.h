/*
 * hal.h - the hardware abstraction layer: robot arm, force/torque sensor,
 * navigation system, and the selector that finds an instance by name
 * (thesis 4.4).
 *
 * Shape (Zephyr's driver model): one API struct of function pointers; each
 * instance is a constant descriptor (name, capability mask, API, config) plus
 * a mutable data block, both defined statically by the instance's file. The
 * public functions below are thin wrappers; an optional slot that is NULL
 * answers HAL_ENOTSUP ("service not supported by the running instance"),
 * which the selector reports as a warning when the instance is chosen.
 *
 * Lifecycle of an instance (libfranka/ros2_control terms):
 *
 *   [closed] --hal_open()--> [configured: states readable, servos off,
 *                             brakes applied] --write(servo_on)--> [active]
 *   any --hal_close()--> [closed]   (servos off, brakes applied first)
 *
 * Real-time contract: hal_robot_read/write, hal_fts_read, hal_nav_read and
 * hal_sim_step are called from the cyclic executive: they must not block,
 * allocate or print. hal_open/hal_close/hal_render_png are not real-time.
 *
 * The PA10's semantics are kept in every instance: servo-ON and the brake of
 * each joint are part of every command written; a drive that gets no new
 * command for HAL_WATCHDOG_CYCLES control cycles stops and applies its brakes
 * by itself (the PA10 drive does this after 3 missed 2 ms cycles).
 *
 * Units: SI. Joint angles [rad], joint rates [rad/s], forces [N], torques
 * [N m], positions [m], time stamps [ns] on the executive's clock.
 */
#ifndef MODICAS_HAL_H
#define MODICAS_HAL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HAL_NJ 6
/* The PA10-6C's joint ranges, +-[deg] per joint (data sheet, pa10-6c.md,
 * medium confidence), as an initializer: the ideal plant's stops and the
 * default soft limits ([safety] q_min/q_max, docs/safety.md). */
#define HAL_PA10_RANGE_DEG { 177.0, 91.0, 137.0, 255.0, 165.0, 255.0 }
#define HAL_WATCHDOG_CYCLES 3
#define HAL_NAV_MAX_BODIES 4

/* Return values of every HAL function. */
enum hal_status {
    HAL_OK = 0,
    HAL_ENOTSUP = -1,   /* the instance lacks this service */
    HAL_EINVAL = -2,    /* bad argument (non-finite, out of range, bad name) */
    HAL_EIO = -3,       /* the device failed (bus error, model failed to load) */
    HAL_ESTATE = -4,    /* not opened / already opened */
    HAL_ENODATA = -5,   /* nothing new this cycle (not an error by itself) */
    HAL_ENOENT = -6,    /* no such instance: none linked, no module file hal_<name>.so */
    HAL_EMODULE = -7    /* the module file is there but unusable (hal_registry.h) */
};

/* ---- Robot arm ------------------------------------------------------------ */

/* Per-joint drive status bits (their meanings: proto/telemetry_bits.def). */
enum hal_drive_bits {
#define MODICAS_DRIVE_BIT(name, bit, text) HAL_DRV_##name = 1u << (bit),
#include "telemetry_bits.def"
};

typedef struct {
    double q[HAL_NJ];               /* [rad] */
    double qd[HAL_NJ];              /* [rad/s] */
    double tau[HAL_NJ];             /* motor torque of the last servo step [N m] (0 if unknown) */
    uint32_t drive[HAL_NJ];         /* hal_drive_bits */
    uint64_t stamp_ns;              /* when the values were sampled */
} hal_robot_state;

typedef struct {
    double qd[HAL_NJ];              /* velocity set points [rad/s] */
    uint8_t servo_on;               /* 1: servo loops on (all joints) */
    uint8_t brake_release[HAL_NJ];  /* 1: brake of that joint released */
} hal_robot_command;

/* ---- Force/torque sensor ---------------------------------------------------- */

enum hal_fts_bits {
    HAL_FTS_VALID = 1u << 0,
    HAL_FTS_SATURATED = 1u << 1,
    HAL_FTS_STALE = 1u << 2         /* no new sample since the last read */
};

typedef struct {
    double raw[6];                  /* raw gauge values [V or counts, instance-defined] */
    uint32_t status;                /* hal_fts_bits */
    uint64_t stamp_ns;
    uint32_t seq;                   /* increments with every new sample */
    uint8_t switches;               /* the handle's two enabling switches (bit 0, bit 1),
                                       wired through the sensor's electronics */
} hal_fts_sample;

/* ---- Navigation system ------------------------------------------------------ */

/* The rigid bodies (RBs) a navigation instance reports, by index into
 * hal_nav_frame.body: the robot's RB on the flange, the patient's RB, the
 * pointer. An NDI tracker's port handles are mapped to these in the order
 * the tools were loaded (docs/navigation.md). */
enum hal_nav_index {
    HAL_NAV_ROBOT = 0,
    HAL_NAV_PATIENT = 1,
    HAL_NAV_POINTER = 2
};

/* Per-body status bits (hal_nav_body.status). */
enum hal_nav_body_bits {
    HAL_NAV_B_VALID = 1u << 0,          /* pose measured this frame (= valid) */
    HAL_NAV_B_MISSING = 1u << 1,        /* not seen (occluded markers, too few markers) */
    HAL_NAV_B_OUT_OF_VOLUME = 1u << 2,  /* outside the measurement volume */
    HAL_NAV_B_PARTIAL = 1u << 3,        /* partly out of volume (pose still given) */
    HAL_NAV_B_DISABLED = 1u << 4        /* the tool is not loaded / enabled */
};

typedef struct {
    double p[3];                    /* position in the camera frame [m] */
    double q[4];                    /* orientation w, x, y, z */
    uint8_t valid;                  /* 1: p, q measured in this frame */
    uint32_t status;                /* hal_nav_body_bits */
    double rms;                     /* the marker fit's RMS error [m] (0 if unknown) */
    uint16_t handle;                /* the tracker's port handle (0: none) */
} hal_nav_body;

typedef struct {
    hal_nav_body body[HAL_NAV_MAX_BODIES]; /* hal_nav_index */
    uint32_t n_bodies;
    uint64_t stamp_ns;              /* when the camera took the frame (executive clock) */
    uint32_t seq;                   /* increments with every new frame */
    uint32_t frame_number;          /* the camera's own frame counter (0 if none) */
    uint32_t system_status;         /* the tracker's system status word (NDI BX; 0 if none) */
} hal_nav_frame;

/* ---- Simulation-only services (sim_hal) ------------------------------------- */

/* The simulated surgeon's hand on the handle. */
typedef enum {
    HAL_HAND_OFF = 0,               /* nobody touches the handle */
    HAL_HAND_WRENCH = 1,            /* a given wrench at the TCP, base frame */
    HAL_HAND_SPRING = 2             /* spring-damper toward a (moving) target pose */
} hal_hand_mode;

typedef struct {
    hal_hand_mode mode;
    double wrench[6];               /* HAL_HAND_WRENCH: [N; N m] at the TCP, base frame */
    double target_p[3];             /* HAL_HAND_SPRING: target position [m] */
    double target_v[3];             /* ... moving at this velocity [m/s] */
    double target_R[9];             /* ... target orientation (row-major), or all 0: keep current */
    double k_lin, d_lin;            /* [N/m], [N s/m] */
    double k_rot, d_rot;            /* [N m/rad], [N m s/rad] */
    double f_max;                   /* clamp of the hand's force [N] (0: none) */
    double tremor_amp;              /* [N], sinusoid along tremor_dir */
    double tremor_hz;               /* 8-12 Hz physiological tremor */
    double tremor_dir[3];
    double noise_sigma;             /* white noise on the hand force [N] */
    uint8_t switch_pressed;         /* the handle's enabling switches (bit 0, bit 1) */
} hal_hand;

/* Faults a simulated instance can be told to show (tests, pa10-sim). */
typedef enum {
    HAL_INJECT_NONE = 0,
    HAL_INJECT_DRIVE_FAULT = 1,     /* arg: joint 0..5 reports HAL_DRV_FAULT (latched) */
    HAL_INJECT_READ_ERROR = 2,      /* arg: number of robot reads that fail (HAL_EIO) */
    HAL_INJECT_FTS_STALE = 3,       /* arg: number of control periods without a new sample */
    HAL_INJECT_FTS_NAN = 4,         /* next FT sample is NaN */
    HAL_INJECT_STOP_WRITES = 5,     /* arg: the next arg writes are lost (drive watchdog) */
    HAL_INJECT_NAV_SILENT = 6,      /* arg: control periods without a new camera frame */
    HAL_INJECT_NAV_OCCLUDE = 7,     /* arg: bit b set: body b (hal_nav_index) occluded
                                       (HAL_NAV_B_MISSING) until injected again; 0 clears */
    HAL_INJECT_ENCODER_OFFSET = 8   /* arg: HAL_INJECT_ENC_ARG(joint, millideg): the joint angle
                                       read reports this offset (mujoco only; 0 mdeg clears) */
} hal_inject_kind;
/* HAL_INJECT_ENCODER_OFFSET's arg: joint 0..5 in bits 24..26, the offset in
 * millidegrees + 2^23 in bits 0..23 (|offset| < 8388 deg). */
#define HAL_INJECT_ENC_BIAS (1 << 23)
#define HAL_INJECT_ENC_ARG(joint, mdeg) (((joint) << 24) | ((int)(mdeg) + HAL_INJECT_ENC_BIAS))
#define HAL_INJECT_ENC_JOINT(arg) ((arg) >> 24)
#define HAL_INJECT_ENC_MDEG(arg) (((arg) & 0xffffff) - HAL_INJECT_ENC_BIAS)

/* The simulated patient's motion (sim_patient; docs/plant.md, "Patient").
 * The patient's pose is p(t) = p_rest + shift + v_drift (t - t_drift)
 * + n A sin(2 pi f (t - t_breathe)), orientation that of the rest pose,
 * where n is the patient's surface normal (the rest pose's z axis). */
typedef enum {
    HAL_PATIENT_STILL = 0,          /* breathing and drift stop where they are (the offset so far stays) */
    HAL_PATIENT_BREATHE = 1,        /* v[0] amplitude A [m] (peak, half of peak to peak),
                                       v[1] frequency f [Hz]; A = 0 stops breathing */
    HAL_PATIENT_DRIFT = 2,          /* v[0..2] drift velocity [m/s], base frame (0: stop) */
    HAL_PATIENT_SHIFT = 3,          /* v[0..2] a sudden displacement [m], base frame, at once */
    HAL_PATIENT_POSE = 4            /* v[0..2] rest position [m], v[3..5] roll pitch yaw [rad]
                                       (R = Rz Ry Rx), base frame; shift and drift reset */
} hal_patient_op;

typedef struct {
    hal_patient_op op;
    double v[6];
} hal_patient_cmd;

/* ---- Instance descriptor ------------------------------------------------------ */

enum hal_caps {
    HAL_CAP_ROBOT = 1u << 0,
    HAL_CAP_FTS = 1u << 1,
    HAL_CAP_NAV = 1u << 2,
    HAL_CAP_SIM = 1u << 3,          /* a simulated plant: sim_step, hand */
    HAL_CAP_RENDER = 1u << 4        /* offscreen snapshots */
};

/* Options given to hal_open(); instances read what applies to them. */
typedef struct {
    double control_period;          /* [s] of the executive, for the watchdog */
    double q0[HAL_NJ];              /* initial joint angles of a simulated arm [rad] */
    uint64_t seed;                  /* for every simulated noise source */
    const char *model_path;         /* MJCF file for the MuJoCo plant */
    const char *can_iface;          /* CAN interface for pa10_can */
    /* simulated sensor imperfections */
    double fts_noise_sigma;         /* [N] (torques: sigma * 0.1 m) */
    double fts_bias_drift;          /* bias random walk [N/sqrt(s)] */
    double nav_rate_hz;             /* default 60 */
    double nav_noise_sigma;         /* [m] */
    double nav_latency;             /* [s] */
    const char *nav_addr;           /* HOST:PORT of an NDI tracker (instance ndi) */
    const char *nav_tool_files[HAL_NAV_MAX_BODIES]; /* tool definition files (.rom) for
                                       PVWR, in hal_nav_index order; NULL: none */
    /* tool on the handle, for a plant that models it */
    double tool_mass;               /* [kg] */
    double tool_com[3];             /* in the flange frame [m] */
    /* simulated navigation: where a plant sends its noise-free ground truth,
     * one UDP datagram per camera frame ("HOST:PORT", IPv4; NULL or "": off;
     * docs/plant.md, "Ground truth for ndi-sim") */
    const char *nav_truth_udp;
} hal_options;

void hal_options_default(hal_options *o);

struct hal_instance;

/* The slots. Mandatory slots are marked (M); optional ones (O) may be NULL.
 * Each operation is documented at its public wrapper below. */
typedef struct hal_api {
    int (*open)(struct hal_instance *inst, const hal_options *opt);          /* (M) */
    void (*close)(struct hal_instance *inst);                                /* (M) */
    int (*robot_read)(struct hal_instance *inst, hal_robot_state *st);       /* (O) */
    int (*robot_write)(struct hal_instance *inst, const hal_robot_command *c); /* (O) */
    int (*robot_clear_fault)(struct hal_instance *inst);                     /* (O) */
    int (*fts_read)(struct hal_instance *inst, hal_fts_sample *s);           /* (O) */
    int (*nav_read)(struct hal_instance *inst, hal_nav_frame *f);            /* (O) */
    int (*sim_step)(struct hal_instance *inst, double dt);                   /* (O) */
    int (*sim_set_hand)(struct hal_instance *inst, const hal_hand *h);       /* (O) */
    int (*sim_true_wrench)(struct hal_instance *inst, double w[6]);          /* (O) */
    int (*render_png)(struct hal_instance *inst, const char *path, int w, int h); /* (O) */
    int (*sim_inject)(struct hal_instance *inst, hal_inject_kind kind, int arg);  /* (O) */
    int (*sim_patient)(struct hal_instance *inst, const hal_patient_cmd *c);  /* (O) */
    int (*sim_set_pointer)(struct hal_instance *inst, const double p[3], const double q[4]); /* (O) */
} hal_api;

typedef struct hal_instance {
    const char *name;               /* unique; what --hal selects */
    const char *description;
    uint32_t caps;                  /* hal_caps: what it can do, as data */
    const hal_api *api;
    void *data;                     /* the instance's mutable state (static storage) */
    int opened;
} hal_instance;

/* ---- Selector ------------------------------------------------------------------ */

/* Finds an instance by name: among the instances linked into the program
 * (hal_registry.h), else in the loadable module hal_<name>.so of the module
 * directory (hal_path.h: $MODICAS_HAL_DIR, else <exe dir>/../lib/modicas),
 * which it loads. HAL_OK with *out; HAL_EINVAL (not a name: [a-z0-9_],
 * 1..31 chars), HAL_ENOENT (neither linked nor a module file), HAL_EMODULE
 * (the module does not load: why in err, e.g. a missing library). err may
 * be NULL. Not real-time (it may dlopen); the cycle uses the pointer. */
int hal_lookup(const char *name, hal_instance **out, char *err, size_t errlen);
/* hal_lookup without the reason: the instance or NULL. */
hal_instance *hal_find(const char *name);
/* Names of the instances linked into the program, NULL-terminated (for
 * --help; modules are not listed: they are found by name). */
const char *const *hal_names(void);
/* Writes one warning line per service the instance lacks into buf
 * (for the selector's "not supported" warning); returns the count. */
int hal_missing_services(const hal_instance *inst, char *buf, int buflen);

/* ---- Public wrappers ------------------------------------------------------------- */

/* Opens the instance: hardware or model up, states readable, servos off,
 * brakes applied. HAL_OK, HAL_ESTATE (already open), HAL_EIO, HAL_EINVAL. */
int hal_open(hal_instance *inst, const hal_options *opt);
/* Servos off, brakes applied, resources released. Safe to call twice. */
void hal_close(hal_instance *inst);
/* Latest joint state. HAL_OK, HAL_ENOTSUP, HAL_ESTATE, HAL_EIO. */
int hal_robot_read(hal_instance *inst, hal_robot_state *st);
/* Writes set points, servo-ON and brakes for the next cycle (each call feeds
 * the drive watchdog). HAL_OK, HAL_ENOTSUP, HAL_ESTATE, HAL_EINVAL (non-finite). */
int hal_robot_write(hal_instance *inst, const hal_robot_command *c);
/* Clears latched drive faults and the watchdog latch. */
int hal_robot_clear_fault(hal_instance *inst);
/* Latest FT sample; HAL_ENODATA with status STALE if nothing new. */
int hal_fts_read(hal_instance *inst, hal_fts_sample *s);
/* Latest navigation frame; HAL_ENODATA if no new frame since the last read. */
int hal_nav_read(hal_instance *inst, hal_nav_frame *f);
/* Advances a simulated plant by dt [s] (lockstep, --clock sim). */
int hal_sim_step(hal_instance *inst, double dt);
/* Sets the simulated hand. */
int hal_sim_set_hand(hal_instance *inst, const hal_hand *h);
/* The hand's true wrench at the TCP, base frame [N; N m] (oracle for tests). */
int hal_sim_true_wrench(hal_instance *inst, double w[6]);
/* Renders the current scene to a PNG file (not real-time). */
int hal_render_png(hal_instance *inst, const char *path, int w, int h);
/* Makes a simulated instance show a fault (tests). */
int hal_sim_inject(hal_instance *inst, hal_inject_kind kind, int arg);
/* Moves the simulated patient (hal_patient_cmd). Real-time safe.
 * HAL_OK, HAL_ENOTSUP (no simulated patient), HAL_ESTATE, HAL_EINVAL. */
int hal_sim_patient(hal_instance *inst, const hal_patient_cmd *c);
/* Places the simulated pointer: its tip at p [m] with orientation q (w x y z,
 * normalised here), base frame. HAL_OK, HAL_ENOTSUP, HAL_ESTATE, HAL_EINVAL. */
int hal_sim_set_pointer(hal_instance *inst, const double p[3], const double q[4]);

const char *hal_strerror(int status);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_HAL_H */
