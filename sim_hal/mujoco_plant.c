/*
 * mujoco_plant.c - the "mujoco" HAL instance: the PA10-6C simulated with
 * MuJoCo 2.2 (sim_hal/models/pa10_6c.xml), with the drive's semantics
 * (servo-ON, brakes, watchdog), the wrist FT sensor, the navigation camera,
 * the surgeon's hand and offscreen rendering. docs/plant.md gives the model
 * behind each service and the measured servo step responses.
 *
 * Drive states (all joints share servo-ON; each joint has its own brake):
 *
 *   [closed] --open()--> [configured: servo off, all brakes applied]
 *   [configured] --write(servo_on, brake_release[j])--> [active: PI servo
 *                  on every joint whose brake is released]
 *   [configured] --write(servo off, brake_release[j])--> [joint j free: it
 *                  moves under gravity and the hand: the emergency mode]
 *   [active or free] --HAL_WATCHDOG_CYCLES sim_step()s without a write-->
 *                  [tripped: servo off, brakes applied, HAL_DRV_WATCHDOG]
 *   [tripped] --robot_clear_fault()--> [configured]
 *   any --close()--> [closed]
 *
 * A command written takes effect at the next sim_step(), as a drive takes a
 * command at its next cycle. The watchdog counts every control period, in
 * any state, as the PA10's link watchdog does (and as the "ideal" instance
 * does): the executive writes a command every cycle, servos on or not. The
 * trip is sticky, and commands written while tripped are ignored, because
 * the PA10's drive stays stopped until it is told to clear the alarm;
 * otherwise a controller that came back after a stall would restart the arm
 * without having looked at why it stopped. An injected drive fault
 * (sim_inject) stops the drive the same way.
 *
 * Time: the plant advances in MuJoCo steps of the model's timestep
 * (0.65 ms, the PA10 servo's 1538 Hz). Both clocks are integers in ns: the
 * control clock (the sum of the dt given to sim_step) and the plant clock
 * (steps taken * 650000 ns). sim_step takes every step that ends at or
 * before the control clock, so a 1 ms period takes 1 or 2 steps, 1538 in
 * 1000 periods, and no floating-point sum can drift or differ between runs.
 *
 * One MuJoCo step is split as mj_step1 (positions, velocities, the inertia
 * matrix: all current), then the servo and the hand write ctrl and
 * xfrc_applied from that state, then mj_step2 (forces, the FT sensor,
 * integration). With the model's Euler integrator this is exactly mj_step.
 *
 * Memory: mjModel and mjData are allocated in open() and freed in close();
 * MuJoCo allocates nothing in a step (its mjData stack is preallocated), and
 * neither does this file outside open(), close() and render_png(). The
 * instance's state is the one static plant_state below (the Zephyr data
 * block); the gains and limits are the constant plant_cfg.
 */
#include "mujoco_plant.h"

#include <arpa/inet.h>
#include <assert.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <mujoco/mujoco.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "hal_path.h"
#include "hal_registry.h"
#include "render_egl.h"

/* The model's file in the model directory (hal_path.h) when hal_options
 * names none ([hal] model). */
#define PLANT_MODEL_FILE "pa10_6c.xml"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Navigation frames captured and not yet handed out, plus the newest one
 * handed out: latency * rate + 2 must fit (checked in open()). */
#define NAV_RING 32
#define NAV_BODIES 3            /* HAL_NAV_ROBOT, _PATIENT, _POINTER */

/* Ground-truth datagram (docs/plant.md): header 16 bytes, 68 per record. */
#define TRUTH_MAGIC 0x5442524Du /* "MRBT" little-endian */
#define TRUTH_VERSION 1u
#define TRUTH_HEADER 16
#define TRUTH_RECORD 68

/* ---- Constant configuration ---------------------------------------------- */

typedef struct {
    double tau_max[HAL_NJ];     /* data sheet torque limits [N m] */
    /* PI velocity servo, inertia-normalised (docs/plant.md):
     *   tau = M_jj(q) (kp (b r - v) + kp/ti * integral(r - v))   */
    double kp[HAL_NJ];          /* [1/s] */
    double ti[HAL_NJ];          /* integral time [s] */
    double b[HAL_NJ];           /* set-point weight of the P term [1] */
    double limit_eps;           /* HAL_DRV_LIMIT within this of a limit [rad] */
    double fts_f_sat;           /* HAL_FTS_SATURATED above |F| [N] */
    double fts_t_sat;           /* ... or above |T| [N m] */
    double fts_arm;             /* torque noise = force noise * this [m] */
    double nav_rate_default;    /* [Hz] */
    double nav_rate_max;        /* [Hz] */
    /* the camera's measurement volume, camera frame (docs/plant.md): a cone
     * about +z (the line of sight) between two planes z = near .. far */
    double vol_near, vol_far;   /* [m] */
    double vol_half_angle;      /* [rad] */
    double vol_margin;          /* PARTIAL within this of a plane [m] ... */
    double vol_margin_angle;    /* ... or of the cone's surface [rad] */
    double occl_tol;            /* a ray hit closer than the marker by more than this occludes [m] */
    double patient_hz_max;      /* breathing frequency bound [Hz] */
    double patient_amp_max;     /* breathing amplitude bound [m] */
    double dt_max;              /* longest sim_step [s] */
} plant_config;

static const plant_config plant_cfg = {
    .tau_max = {200.0, 200.0, 80.0, 15.0, 15.0, 10.0},
    /* S2 and E1 are the slow pair: at E1 = 0 (arm stretched) their
     * anti-phase mode sees 3.96 times the normalised gain, and kp = 360 keeps
     * h * kp * 3.96 = 0.93 < 1, i.e. no sign-alternating (oscillating)
     * discrete mode in any pose. S1 and the wrist are less coupled. Each
     * ti lies just above the critically damped 4 / kp (real poles: no
     * ringing), as short as that allows, for the stiffest hold against
     * gravity and the hand; b then takes the set-point overshoot out. */
    .kp = {650.0, 360.0, 360.0, 650.0, 650.0, 650.0},
    .ti = {0.008, 0.012, 0.012, 0.008, 0.008, 0.008},
    .b = {0.80, 0.67, 0.67, 0.80, 0.80, 0.80},
    .limit_eps = 1e-4,
    .fts_f_sat = 500.0,
    .fts_t_sat = 50.0,
    .fts_arm = 0.1,
    .nav_rate_default = 60.0,
    .nav_rate_max = 1000.0,
    /* NDI Polaris Vega's extended pyramid volume, 0.95 .. 3.0 m from the
     * camera (data sheet), taken as a cone of 30 deg half-angle (about the
     * pyramid's largest opening) */
    .vol_near = 0.95,
    .vol_far = 3.0,
    .vol_half_angle = 30.0 * M_PI / 180.0,
    .vol_margin = 0.02,
    .vol_margin_angle = 1.0 * M_PI / 180.0,
    .occl_tol = 0.005,
    .patient_hz_max = 5.0,
    .patient_amp_max = 0.1,
    .dt_max = 3600.0,
};

static const char *const joint_names[HAL_NJ] = {"S1", "S2", "E1", "W1", "W2", "W3"};

/* ---- State ----------------------------------------------------------------- */

/* splitmix64 (Steele, Lea, Flood 2014) for the bits, Box-Muller for the
 * Gaussians: small, seedable, the same on every platform. One stream per
 * noise source, so that changing one source's settings leaves the others'
 * sequences alone. */
typedef struct {
    uint64_t s;
    double spare;
    int has_spare;
} plant_rng;

typedef struct {
    uint64_t stamp_ns;          /* plant time of the state captured */
    double p[NAV_BODIES][3];    /* camera frame [m], noise included */
    double q[NAV_BODIES][4];    /* w, x, y, z */
    uint32_t status[NAV_BODIES]; /* hal_nav_body_bits */
} nav_capture;

/* The patient's motion law (hal.h, hal_patient_op): position
 * p_rest + shift + drift_v (t - drift_t0) + normal A sin(2 pi f (t - breathe_t0)). */
typedef struct {
    double p_rest[3], q_rest[4];
    double normal[3];           /* the rest pose's z axis, world */
    double shift[3];            /* sudden shifts, and the motion folded in at each change [m] */
    double drift_v[3];          /* [m/s] */
    uint64_t drift_t0_ns;
    double amp, hz;             /* breathing [m], [Hz] */
    uint64_t breathe_t0_ns;
} patient_motion;

typedef struct {
    int opened;
    mjModel *m;
    mjData *d;

    /* model ids and addresses, checked in open() */
    int act[HAL_NJ];            /* motor of joint j */
    int brake_eq[HAL_NJ];       /* joint equality locking joint j */
    int ft_force_adr, ft_torque_adr;
    int ft_site, tcp_site, tool_marker, patient_marker, nav_camera;
    int handle_body, patient_mocap;
    int pointer_marker, pointer_mocap;
    int nav_site[NAV_BODIES];   /* marker site per hal_nav_index */

    /* clocks [ns] */
    uint64_t step_ns;           /* the MuJoCo timestep */
    uint64_t nsteps;            /* steps taken: plant time = nsteps * step_ns */
    uint64_t control_ns;        /* sum of the dt given to sim_step() */

    /* drive */
    hal_robot_command cmd;      /* the command in effect (0/1 flags) */
    int wrote;                  /* robot_write() since the last sim_step() */
    int missed;                 /* periods without a write */
    int tripped;                /* watchdog latch */
    int fault_joint;            /* injected drive fault (latched), -1: none */
    uint8_t brake_on[HAL_NJ];
    double integ[HAL_NJ];       /* PI integrator [N m] */
    double tau[HAL_NJ];         /* motor torque of the last step [N m] */
    uint32_t sat_mask;          /* bit j: joint j saturated in the last period */

    /* FT sensor */
    double fts_sigma, fts_drift;
    double ft_true[6];          /* MuJoCo's reading of the last step (flange on tool) */
    uint64_t ft_stamp_ns;       /* the plant time that reading belongs to */
    double bias[6];
    hal_fts_sample fts;
    uint32_t fts_read_seq;

    /* hand */
    hal_hand hand;
    uint64_t hand_t0_ns;        /* when it was set: origin of target motion and tremor */
    int hand_take_R;            /* take the current TCP orientation as target */
    double hand_R[9];           /* rotational target, world, row-major */
    double tremor_dir[3];       /* unit, or 0 */
    double hand_w[6];           /* the hand's wrench of the last step, at the TCP, world frame */

    /* navigation */
    double nav_sigma;
    double nav_rate;
    uint64_t nav_latency_ns;
    uint64_t nav_next_ns;       /* capture time of the next frame */
    uint32_t nav_count;         /* frames captured (= seq of the newest) */
    uint32_t nav_read_seq;
    nav_capture nav_ring[NAV_RING];
    patient_motion patient;
    int truth_fd;               /* UDP socket of the ground truth, -1: off */
    struct sockaddr_in truth_to;
    uint64_t truth_sent, truth_failed;

    /* injected faults (sim_inject), for the firmware's fault tests */
    int inj_read_errors;        /* robot reads still to fail */
    int inj_fts_stale;          /* periods still without a new FT sample */
    int inj_nav_silent;         /* periods still without a camera frame */
    int inj_fts_nan;            /* the next FT sample is NaN */
    int inj_lost_writes;        /* writes still to lose */
    uint32_t inj_nav_occluded;  /* bit b: body b occluded */
    double inj_enc_offset[HAL_NJ]; /* added to the joint angle read [rad] (HAL_INJECT_ENCODER_OFFSET) */

    plant_rng rng_fts, rng_hand, rng_nav;
    render_egl render;
} plant_state;

static plant_state plant;

/* ---- Small helpers ------------------------------------------------------------ */

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static void rng_seed(plant_rng *r, uint64_t seed, uint64_t stream)
{
    r->s = seed ^ (stream * 0xD1B54A32D192ED03ull);
    (void)splitmix64(&r->s);
    r->has_spare = 0;
    r->spare = 0.0;
}

/* Uniform in (0, 1): 53 random bits, offset by half a unit, never 0. */
static double rng_uniform(plant_rng *r)
{
    return ((double)(splitmix64(&r->s) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static double rng_gauss(plant_rng *r)
{
    if (r->has_spare) {
        r->has_spare = 0;
        return r->spare;
    }
    double rad = sqrt(-2.0 * log(rng_uniform(r)));
    double phi = 2.0 * M_PI * rng_uniform(r);
    r->spare = rad * sin(phi);
    r->has_spare = 1;
    return rad * cos(phi);
}

static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

static int nonneg_finite(double x)
{
    return isfinite(x) && x >= 0.0;
}

static uint64_t sec_to_ns(double t)
{
    return (uint64_t)llround(t * 1e9);
}

static uint64_t plant_ns(const plant_state *s)
{
    return s->nsteps * s->step_ns;
}

static double clamp_abs(double x, double lim)
{
    return x > lim ? lim : (x < -lim ? -lim : x);
}

/* Rotation vector e (world) with R_target = exp([e]x) R. */
static void rotation_error(const double R_target[9], const double R[9], double e[3])
{
    double qt[4], qc[4], e_local[3];
    mju_mat2Quat(qt, R_target);
    mju_mat2Quat(qc, R);
    /* mju_subQuat: qc * quat(e_local) = qt, e_local in qc's frame */
    mju_subQuat(e_local, qt, qc);
    mju_mulMatVec(e, R, e_local, 3, 3);
}

/* The brake state agrees with the model's equality flags, the plant clock
 * never runs ahead of the control clock. */
static int plant_state_ok(const plant_state *s)
{
    if (!s->opened)
        return 1;
    for (int j = 0; j < HAL_NJ; j++)
        if ((s->m->eq_active[s->brake_eq[j]] != 0) != (s->brake_on[j] != 0))
            return 0;
    return plant_ns(s) <= s->control_ns;
}

/* ---- Drive: brakes, watchdog, servo -------------------------------------------- */

/* A brake is a rigid lock (a joint equality, see the model header) at the
 * angle where it engaged: the PA10's brakes are holding brakes, and a lock
 * cannot creep, which a friction model at this step size would. */
static void brake_set(plant_state *s, int j, int on)
{
    if ((s->brake_on[j] != 0) == (on != 0))
        return;
    int e = s->brake_eq[j];
    int adr = s->m->jnt_qposadr[j];
    if (on)
        s->m->eq_data[e * mjNEQDATA] = s->d->qpos[adr] - s->m->qpos0[adr];
    s->m->eq_active[e] = on ? 1 : 0;
    s->brake_on[j] = on ? 1 : 0;
}

static int drive_stopped(const plant_state *s)
{
    return s->tripped || s->fault_joint >= 0;
}

/* Start of a control period: the watchdog counts it, then the command in
 * effect sets the brakes. */
static void drive_period(plant_state *s)
{
    if (s->wrote) {
        s->missed = 0;
    } else if (++s->missed >= HAL_WATCHDOG_CYCLES) {
        s->tripped = 1;
        s->missed = 0;
    }
    if (drive_stopped(s))
        memset(&s->cmd, 0, sizeof s->cmd);
    s->wrote = 0;
    s->sat_mask = 0;
    for (int j = 0; j < HAL_NJ; j++)
        brake_set(s, j, !s->cmd.brake_release[j]);
}

/* One joint's PI velocity loop for one MuJoCo step. The gains are scaled by
 * the joint's current inertia M_jj (rotor inertia included), so the loop has
 * the same time constant in every pose; fixed gains cannot, since S1's
 * inertia varies 8:1 over the workspace and the explicit 1538 Hz loop must
 * stay below h * gain / inertia = 1 at the smallest (docs/plant.md). The P
 * term acts on b r - v (set-point weighting): with b = 1 a PI loop on a
 * pure inertia overshoots a set-point step (about 1/(ti kp) for a slow
 * integrator, 13 % when critically damped), because the zero of
 * kp s + kp/ti lies below the poles; b < 1 moves that zero out.
 * Anti-windup: while saturated, the integrator moves only if that takes the
 * torque back inside the limit. A braked joint's loop is idle (no torque,
 * integrator 0): the drive closes it at the brake release, so the arm sags
 * a little (docs/plant.md) until the integrator carries the gravity load. */
static void servo_joint(plant_state *s, int j, double h)
{
    double tau = 0.0;
    if (s->cmd.servo_on && !s->brake_on[j]) {
        const plant_config *c = &plant_cfg;
        double M = s->d->qM[s->m->dof_Madr[j]];
        double r = s->cmd.qd[j], v = s->d->qvel[s->m->jnt_dofadr[j]];
        double e = r - v;
        double k = M * c->kp[j];
        double i_next = s->integ[j] + h * k / c->ti[j] * e;
        double lim = c->tau_max[j];
        tau = k * (c->b[j] * r - v) + i_next;
        if (tau > lim || tau < -lim) {
            tau = clamp_abs(tau, lim);
            s->sat_mask |= 1u << j;
            if ((tau > 0.0) != (e > 0.0))
                s->integ[j] = clamp_abs(i_next, lim);
        } else {
            s->integ[j] = i_next;
        }
    } else {
        s->integ[j] = 0.0;
    }
    s->tau[j] = tau;
    s->d->ctrl[s->act[j]] = tau;
}

/* ---- Hand ------------------------------------------------------------------------- */

static void hand_spring(plant_state *s, const double p[3], const double R[9], double t,
                        double F[3], double T[3])
{
    const hal_hand *h = &s->hand;
    double vel[6]; /* [w; v] of the TCP, world frame */
    mj_objectVelocity(s->m, s->d, mjOBJ_SITE, s->tcp_site, vel, 0);
    for (int i = 0; i < 3; i++) {
        double target = h->target_p[i] + h->target_v[i] * t;
        F[i] = h->k_lin * (target - p[i]) + h->d_lin * (h->target_v[i] - vel[3 + i]);
    }
    double e[3];
    rotation_error(s->hand_R, R, e);
    for (int i = 0; i < 3; i++)
        T[i] = h->k_rot * e[i] - h->d_rot * vel[i];
}

/* The hand's wrench for this step, from the current TCP state, into
 * xfrc_applied of the handle body. MuJoCo applies xfrc_applied at the body's
 * centre of mass, so the torque is moved there from the TCP. (mj_applyFT
 * would write generalized forces instead, which the FT sensor would not see:
 * it reads cfrc_int, which counts only Cartesian external forces.) */
static void hand_apply(plant_state *s)
{
    mjData *d = s->d;
    double *xf = d->xfrc_applied + 6 * s->handle_body;
    mju_zero(xf, 6);
    mju_zero(s->hand_w, 6);
    const hal_hand *h = &s->hand;
    if (h->mode == HAL_HAND_OFF)
        return;

    const double *p = d->site_xpos + 3 * s->tcp_site;
    const double *R = d->site_xmat + 9 * s->tcp_site;
    if (s->hand_take_R) {
        mju_copy(s->hand_R, R, 9);
        s->hand_take_R = 0;
    }
    double t = (double)(plant_ns(s) - s->hand_t0_ns) * 1e-9;
    double F[3], T[3];
    if (h->mode == HAL_HAND_WRENCH) {
        mju_copy3(F, h->wrench);
        mju_copy3(T, h->wrench + 3);
    } else {
        hand_spring(s, p, R, t, F, T);
    }
    double tremor = h->tremor_amp * sin(2.0 * M_PI * h->tremor_hz * t);
    for (int i = 0; i < 3; i++)
        F[i] += tremor * s->tremor_dir[i] + h->noise_sigma * rng_gauss(&s->rng_hand);
    double fn = mju_norm3(F);
    if (h->f_max > 0.0 && fn > h->f_max)
        mju_scl3(F, F, h->f_max / fn);

    /* at the handle's centre of mass, for MuJoCo */
    double r[3], rxF[3];
    mju_sub3(r, p, d->xipos + 3 * s->handle_body);
    mju_cross(rxF, r, F);
    mju_copy3(xf, F);
    mju_add3(xf + 3, T, rxF);

    /* for sim_true_wrench(): at the TCP, base (world) frame */
    mju_copy3(s->hand_w, F);
    mju_copy3(s->hand_w + 3, T);
}

/* ---- Navigation ----------------------------------------------------------------- */

static void nav_pose(const plant_state *s, int site, double p[3], double q[4])
{
    const mjData *d = s->d;
    const double *pc = d->site_xpos + 3 * s->nav_camera;
    const double *Rc = d->site_xmat + 9 * s->nav_camera;
    double dp[3], R[9];
    mju_sub3(dp, d->site_xpos + 3 * site, pc);
    mju_mulMatTVec(p, Rc, dp, 3, 3);
    mju_mulMatTMat(R, Rc, d->site_xmat + 9 * site, 3, 3, 3);
    mju_mat2Quat(q, R);
    if (q[0] < 0.0) /* q and -q are the same rotation: report w >= 0 */
        mju_scl(q, q, -1.0, 4);
}

/* Where a marker at p (camera frame) lies in the measurement volume: 0
 * outside it (HAL_NAV_B_OUT_OF_VOLUME), else VALID, with PARTIAL near its
 * boundary. The volume is a cone about the camera's z axis between the
 * planes z = vol_near and z = vol_far (plant_cfg, docs/plant.md). */
static uint32_t nav_volume(const double p[3])
{
    const plant_config *c = &plant_cfg;
    double z = p[2];
    if (!(z > 0.0))
        return HAL_NAV_B_OUT_OF_VOLUME;
    double angle = atan2(sqrt(p[0] * p[0] + p[1] * p[1]), z);
    if (z < c->vol_near || z > c->vol_far || angle > c->vol_half_angle)
        return HAL_NAV_B_OUT_OF_VOLUME;
    if (z < c->vol_near + c->vol_margin || z > c->vol_far - c->vol_margin ||
        angle > c->vol_half_angle - c->vol_margin_angle)
        return HAL_NAV_B_VALID | HAL_NAV_B_PARTIAL;
    return HAL_NAV_B_VALID;
}

/* 1 if a geom lies on the line of sight from the camera to the marker site
 * (MuJoCo's mj_ray over every geom, the marker's own body's included: a
 * handle turned away hides its marker), closer than the marker by more
 * than occl_tol. */
static int nav_occluded(const plant_state *s, int site)
{
    const mjData *d = s->d;
    const double *pc = d->site_xpos + 3 * s->nav_camera;
    double v[3];
    mju_sub3(v, d->site_xpos + 3 * site, pc);
    double len = mju_norm3(v);
    if (len <= plant_cfg.occl_tol)
        return 0;
    int geom = -1;
    double x = mj_ray(s->m, d, pc, v, NULL, 1, -1, &geom);
    return x >= 0.0 && x * len < len - plant_cfg.occl_tol;
}

/* The ground truth of one frame, noise-free, as one UDP datagram
 * (docs/plant.md): little-endian header {u32 magic, u16 version, u16 n,
 * u64 stamp_ns}, then n records {u32 index, u32 visible, f64 p[3], f64 q[4]}.
 * Non-blocking: a full socket buffer drops the datagram (counted). */
static void put_u16(uint8_t *b, uint16_t v)
{
    b[0] = (uint8_t)v;
    b[1] = (uint8_t)(v >> 8);
}

static void put_u32(uint8_t *b, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        b[i] = (uint8_t)(v >> (8 * i));
}

static void put_u64(uint8_t *b, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        b[i] = (uint8_t)(v >> (8 * i));
}

static void put_f64(uint8_t *b, double x)
{
    uint64_t v;
    memcpy(&v, &x, sizeof v);
    put_u64(b, v);
}

static void nav_send_truth(plant_state *s, uint64_t stamp_ns, const double p[][3],
                           const double q[][4], const uint32_t *status)
{
    uint8_t buf[TRUTH_HEADER + NAV_BODIES * TRUTH_RECORD];
    put_u32(buf, TRUTH_MAGIC);
    put_u16(buf + 4, TRUTH_VERSION);
    put_u16(buf + 6, NAV_BODIES);
    put_u64(buf + 8, stamp_ns);
    for (int b = 0; b < NAV_BODIES; b++) {
        uint8_t *r = buf + TRUTH_HEADER + b * TRUTH_RECORD;
        put_u32(r, (uint32_t)b);
        put_u32(r + 4, (status[b] & HAL_NAV_B_VALID) ? 1u : 0u);
        for (int i = 0; i < 3; i++)
            put_f64(r + 8 + 8 * i, p[b][i]);
        for (int i = 0; i < 4; i++)
            put_f64(r + 32 + 8 * i, q[b][i]);
    }
    ssize_t n = sendto(s->truth_fd, buf, sizeof buf, MSG_DONTWAIT, (const struct sockaddr *)&s->truth_to,
                       sizeof s->truth_to);
    if (n == (ssize_t)sizeof buf)
        s->truth_sent++;
    else
        s->truth_failed++;
}

/* The camera takes frame n at n / rate; here at the first step at or after
 * that time, from that step's current kinematics (up to one step late).
 * Per body: in the volume? on an unobstructed line of sight (or an injected
 * occlusion)? then the pose with noise: Gaussian on each position axis,
 * sigma = nav_sigma / sqrt(3), so that nav_sigma is the 3D RMS the data
 * sheets quote; the orientation is exact. */
static void nav_capture_frame(plant_state *s)
{
    nav_capture *c = &s->nav_ring[s->nav_count % NAV_RING];
    double truth_p[NAV_BODIES][3], truth_q[NAV_BODIES][4];
    c->stamp_ns = plant_ns(s);
    double sig = s->nav_sigma / sqrt(3.0);
    for (int b = 0; b < NAV_BODIES; b++) {
        nav_pose(s, s->nav_site[b], truth_p[b], truth_q[b]);
        uint32_t st = nav_volume(truth_p[b]);
        if ((st & HAL_NAV_B_VALID) &&
            ((s->inj_nav_occluded & (1u << b)) || nav_occluded(s, s->nav_site[b])))
            st = HAL_NAV_B_MISSING;
        c->status[b] = st;
        mju_copy4(c->q[b], truth_q[b]);
        /* the noise is drawn for every body in every frame, seen or not, so
         * that one body's visibility leaves the others' noise alone */
        for (int i = 0; i < 3; i++)
            c->p[b][i] = truth_p[b][i] + sig * rng_gauss(&s->rng_nav);
    }
    if (s->truth_fd >= 0)
        nav_send_truth(s, c->stamp_ns, truth_p, truth_q, c->status);
    s->nav_count++;
    s->nav_next_ns = sec_to_ns((double)s->nav_count / s->nav_rate);
}

/* ---- Patient ---------------------------------------------------------------------- */

static double patient_breath(const patient_motion *pm, uint64_t now)
{
    if (pm->amp == 0.0)
        return 0.0;
    double t = (double)(now - pm->breathe_t0_ns) * 1e-9;
    return pm->amp * sin(2.0 * M_PI * pm->hz * t);
}

/* The motion so far, folded into shift, so that a change of law starts
 * where the patient is (no jump but for SHIFT and POSE). */
static void patient_fold(patient_motion *pm, uint64_t now)
{
    double t = (double)(now - pm->drift_t0_ns) * 1e-9;
    double b = patient_breath(pm, now);
    for (int i = 0; i < 3; i++)
        pm->shift[i] += pm->drift_v[i] * t + pm->normal[i] * b;
    pm->drift_t0_ns = now;
    pm->breathe_t0_ns = now;
}

/* Writes the patient's pose at plant time now into its mocap body. */
static void patient_apply(plant_state *s, uint64_t now)
{
    const patient_motion *pm = &s->patient;
    double t = (double)(now - pm->drift_t0_ns) * 1e-9;
    double b = patient_breath(pm, now);
    double *mp = s->d->mocap_pos + 3 * s->patient_mocap;
    for (int i = 0; i < 3; i++)
        mp[i] = pm->p_rest[i] + pm->shift[i] + pm->drift_v[i] * t + pm->normal[i] * b;
    mju_copy4(s->d->mocap_quat + 4 * s->patient_mocap, pm->q_rest);
}

static void patient_rest(plant_state *s, const double p[3], const double q[4])
{
    patient_motion *pm = &s->patient;
    uint64_t now = plant_ns(s);
    mju_copy3(pm->p_rest, p);
    mju_copy4(pm->q_rest, q);
    double R[9];
    mju_quat2Mat(R, q);
    pm->normal[0] = R[2];
    pm->normal[1] = R[5];
    pm->normal[2] = R[8];
    /* breathing goes on with the new normal, from zero; drift from here */
    mju_zero3(pm->shift);
    pm->drift_t0_ns = now;
    pm->breathe_t0_ns = now;
    patient_apply(s, now);
}

/* Roll-pitch-yaw [rad] to w x y z: R = Rz(yaw) Ry(pitch) Rx(roll). */
static void rpy_quat(const double rpy[3], double q[4])
{
    double cr = cos(rpy[0] / 2), sr = sin(rpy[0] / 2);
    double cp = cos(rpy[1] / 2), sp = sin(rpy[1] / 2);
    double cy = cos(rpy[2] / 2), sy = sin(rpy[2] / 2);
    q[0] = cy * cp * cr + sy * sp * sr;
    q[1] = cy * cp * sr - sy * sp * cr;
    q[2] = cy * sp * cr + sy * cp * sr;
    q[3] = sy * cp * cr - cy * sp * sr;
}

/* ---- The plant step --------------------------------------------------------------- */

static void plant_step(plant_state *s)
{
    mjModel *m = s->m;
    mjData *d = s->d;
    patient_apply(s, plant_ns(s)); /* the mocap pose of this step, before its kinematics */
    mj_step1(m, d);
    if (s->inj_nav_silent > 0)
        s->inj_nav_silent--; /* the camera sees nothing: no frame */
    else if (plant_ns(s) >= s->nav_next_ns)
        nav_capture_frame(s);
    for (int j = 0; j < HAL_NJ; j++)
        servo_joint(s, j, m->opt.timestep);
    hand_apply(s);
    mj_step2(m, d);
    mju_copy3(s->ft_true, d->sensordata + s->ft_force_adr);
    mju_copy3(s->ft_true + 3, d->sensordata + s->ft_torque_adr);
    s->ft_stamp_ns = plant_ns(s);
    s->nsteps++;
}

/* One sample per control period: MuJoCo's reading with its sign turned,
 * plus a bias doing a random walk and white noise; torques get the force
 * figures times fts_arm (0.1 m, the lever hal.h gives for the torque
 * noise). MuJoCo's <force>/<torque> give the wrench the flange side exerts
 * on the tool; the sensor reports the one the tool side exerts on the
 * sensor (docs/fts.md: the tool's weight points down, a hand's push adds
 * +F), i.e. the opposite. The enabling switches of the hand come with the
 * sample, wired through the sensor's electronics (hal.h). */
static void fts_sample(plant_state *s, double dt)
{
    const plant_config *c = &plant_cfg;
    if (s->inj_fts_stale > 0) {
        s->inj_fts_stale--;
        return;
    }
    double walk = s->fts_drift * sqrt(dt);
    hal_fts_sample *f = &s->fts;
    for (int i = 0; i < 6; i++) {
        double scale = i < 3 ? 1.0 : c->fts_arm;
        s->bias[i] += scale * walk * rng_gauss(&s->rng_fts);
        f->raw[i] = -s->ft_true[i] + s->bias[i] + scale * s->fts_sigma * rng_gauss(&s->rng_fts);
    }
    f->switches = s->hand.switch_pressed;
    f->status = HAL_FTS_VALID;
    if (mju_norm3(f->raw) > c->fts_f_sat || mju_norm3(f->raw + 3) > c->fts_t_sat)
        f->status |= HAL_FTS_SATURATED;
    if (s->inj_fts_nan) {
        s->inj_fts_nan = 0;
        f->raw[0] = NAN;
    }
    f->stamp_ns = s->ft_stamp_ns;
    f->seq++;
}

/* ---- open() -------------------------------------------------------------------------- */

/* "A.B.C.D:PORT" into an IPv4 address; 0 or -1. */
static int parse_truth_addr(const char *a, struct sockaddr_in *to)
{
    char host[64];
    const char *colon = a ? strrchr(a, ':') : NULL;
    if (!colon || colon == a || (size_t)(colon - a) >= sizeof host)
        return -1;
    memcpy(host, a, (size_t)(colon - a));
    host[colon - a] = '\0';
    char *end;
    errno = 0;
    long port = strtol(colon + 1, &end, 10);
    if (errno || *end || end == colon + 1 || port < 1 || port > 65535)
        return -1;
    memset(to, 0, sizeof *to);
    to->sin_family = AF_INET;
    to->sin_port = htons((uint16_t)port);
    if (strcmp(host, "localhost") == 0)
        return inet_pton(AF_INET, "127.0.0.1", &to->sin_addr) == 1 ? 0 : -1;
    return inet_pton(AF_INET, host, &to->sin_addr) == 1 ? 0 : -1;
}

static int truth_on(const hal_options *o)
{
    return o->nav_truth_udp && o->nav_truth_udp[0];
}

static int check_options(const hal_options *o)
{
    if (!all_finite(o->q0, HAL_NJ) || !nonneg_finite(o->fts_noise_sigma) ||
        !nonneg_finite(o->fts_bias_drift) || !nonneg_finite(o->nav_noise_sigma) ||
        !nonneg_finite(o->nav_latency) || !nonneg_finite(o->nav_rate_hz) ||
        o->nav_rate_hz > plant_cfg.nav_rate_max || !nonneg_finite(o->tool_mass) ||
        !all_finite(o->tool_com, 3))
        return HAL_EINVAL;
    double rate = o->nav_rate_hz > 0.0 ? o->nav_rate_hz : plant_cfg.nav_rate_default;
    if (o->nav_latency * rate + 2.0 > NAV_RING)
        return HAL_EINVAL;
    struct sockaddr_in to;
    if (truth_on(o) && parse_truth_addr(o->nav_truth_udp, &to) != 0)
        return HAL_EINVAL;
    return HAL_OK;
}

static int find_id(const mjModel *m, mjtObj type, const char *name, int *id)
{
    *id = mj_name2id(m, type, name);
    return *id >= 0;
}

/* Predicate behind find_ids(): 1 if every id was found and fits. */
static int model_usable(plant_state *s)
{
    const mjModel *m = s->m;
    char name[32];
    if (m->nq != HAL_NJ || m->nv != HAL_NJ || m->opt.timestep <= 0.0)
        return 0;
    for (int j = 0; j < HAL_NJ; j++) {
        int jid;
        if (!find_id(m, mjOBJ_JOINT, joint_names[j], &jid) || jid != j ||
            m->jnt_qposadr[j] != j || m->jnt_dofadr[j] != j)
            return 0;
        snprintf(name, sizeof name, "%s_motor", joint_names[j]);
        if (!find_id(m, mjOBJ_ACTUATOR, name, &s->act[j]) ||
            m->actuator_trntype[s->act[j]] != mjTRN_JOINT ||
            m->actuator_trnid[2 * s->act[j]] != j)
            return 0;
        snprintf(name, sizeof name, "%s_brake", joint_names[j]);
        if (!find_id(m, mjOBJ_EQUALITY, name, &s->brake_eq[j]) ||
            m->eq_type[s->brake_eq[j]] != mjEQ_JOINT || m->eq_obj1id[s->brake_eq[j]] != j ||
            m->eq_obj2id[s->brake_eq[j]] >= 0)
            return 0;
    }
    int fs, ts, body, pointer;
    if (!find_id(m, mjOBJ_SENSOR, "ft_force", &fs) || !find_id(m, mjOBJ_SENSOR, "ft_torque", &ts) ||
        !find_id(m, mjOBJ_SITE, "ft_site", &s->ft_site) ||
        !find_id(m, mjOBJ_SITE, "tcp", &s->tcp_site) ||
        !find_id(m, mjOBJ_SITE, "tool_marker", &s->tool_marker) ||
        !find_id(m, mjOBJ_SITE, "patient_marker", &s->patient_marker) ||
        !find_id(m, mjOBJ_SITE, "nav_camera", &s->nav_camera) ||
        !find_id(m, mjOBJ_BODY, "handle", &s->handle_body) ||
        !find_id(m, mjOBJ_BODY, "patient", &body) ||
        !find_id(m, mjOBJ_SITE, "pointer_marker", &s->pointer_marker) ||
        !find_id(m, mjOBJ_BODY, "pointer", &pointer))
        return 0;
    if (m->sensor_dim[fs] != 3 || m->sensor_dim[ts] != 3 || m->body_mocapid[body] < 0 ||
        m->body_mocapid[pointer] < 0 || m->site_bodyid[s->patient_marker] != body ||
        m->site_bodyid[s->pointer_marker] != pointer ||
        m->site_bodyid[s->tcp_site] != s->handle_body)
        return 0;
    s->ft_force_adr = m->sensor_adr[fs];
    s->ft_torque_adr = m->sensor_adr[ts];
    s->patient_mocap = m->body_mocapid[body];
    s->pointer_mocap = m->body_mocapid[pointer];
    s->nav_site[HAL_NAV_ROBOT] = s->tool_marker;
    s->nav_site[HAL_NAV_PATIENT] = s->patient_marker;
    s->nav_site[HAL_NAV_POINTER] = s->pointer_marker;
    return 1;
}

/* The plant relies on the model's structure: six hinges S1..W3 as dofs
 * 0..5, a motor and a brake per joint, the FT sensors, sites, the patient.
 * HAL_OK or HAL_EIO (the file is not a model this plant can drive). */
static int find_ids(plant_state *s)
{
    return model_usable(s) ? HAL_OK : HAL_EIO;
}

/* A tool of the given mass and centre of mass (flange frame) replaces the
 * model's default handle mass; its inertia is the default handle's scaled by
 * the mass ratio. The handle body's frame is the flange frame shifted along
 * z (the sensor body sits at the flange, see the model header), so the
 * centre of mass in the handle's frame is tool_com - body_pos[handle]. */
static void apply_tool(plant_state *s, const hal_options *o)
{
    mjModel *m = s->m;
    int b = s->handle_body;
    if (o->tool_mass <= 0.0)
        return;
    double ratio = m->body_mass[b] > 0.0 ? o->tool_mass / m->body_mass[b] : 1.0;
    m->body_mass[b] = o->tool_mass;
    mju_sub3(m->body_ipos + 3 * b, o->tool_com, m->body_pos + 3 * b);
    mju_scl3(m->body_inertia + 3 * b, m->body_inertia + 3 * b, ratio);
    mj_setConst(m, s->d); /* subtree masses and inverse weights follow the new mass */
}

static void plant_free(plant_state *s)
{
    if (s->truth_fd >= 0)
        close(s->truth_fd);
    render_egl_free(&s->render);
    if (s->d)
        mj_deleteData(s->d);
    if (s->m)
        mj_deleteModel(s->m);
    memset(s, 0, sizeof *s);
}

static void init_from_options(plant_state *s, const hal_options *o)
{
    s->step_ns = sec_to_ns(s->m->opt.timestep);
    s->fts_sigma = o->fts_noise_sigma;
    s->fts_drift = o->fts_bias_drift;
    s->nav_sigma = o->nav_noise_sigma;
    s->nav_rate = o->nav_rate_hz > 0.0 ? o->nav_rate_hz : plant_cfg.nav_rate_default;
    s->nav_latency_ns = sec_to_ns(o->nav_latency);
    rng_seed(&s->rng_fts, o->seed, 1);
    rng_seed(&s->rng_hand, o->seed, 2);
    rng_seed(&s->rng_nav, o->seed, 3);
}

static int plant_open(hal_instance *inst, const hal_options *opt)
{
    plant_state *s = inst->data;
    static const hal_options zero_options;
    const hal_options *o = opt ? opt : &zero_options;
    if (s->opened)
        return HAL_ESTATE;
    if (check_options(o) != HAL_OK)
        return HAL_EINVAL;

    memset(s, 0, sizeof *s);
    s->fault_joint = -1;
    s->truth_fd = -1;
    render_egl_init(&s->render);
    char deflt[512], err[512] = "";
    const char *path = o->model_path;
    if (!path) {
        if (hal_path_model(PLANT_MODEL_FILE, deflt, sizeof deflt, err, sizeof err) != 0) {
            fprintf(stderr, "mujoco plant: no model path: %s\n", err);
            plant_free(s);
            return HAL_EIO;
        }
        path = deflt;
    }
    s->m = mj_loadXML(path, NULL, err, sizeof err);
    if (!s->m) {
        fprintf(stderr, "mujoco plant: cannot load %s: %s%s\n", path, err,
                o->model_path ? "" : " (the model directory: $MODICAS_MODEL_DIR, else "
                                     "<exe dir>/../share/modicas/models; or [hal] model)");
        plant_free(s);
        return HAL_EIO;
    }
    if (find_ids(s) != HAL_OK) {
        fprintf(stderr, "mujoco plant: %s lacks what the plant needs (docs/plant.md)\n", path);
        plant_free(s);
        return HAL_EIO;
    }
    s->d = mj_makeData(s->m);
    if (!s->d) {
        fprintf(stderr, "mujoco plant: mj_makeData failed for %s\n", path);
        plant_free(s);
        return HAL_EIO;
    }
    for (int j = 0; j < HAL_NJ; j++) {
        if (o->q0[j] < s->m->jnt_range[2 * j] || o->q0[j] > s->m->jnt_range[2 * j + 1]) {
            plant_free(s);
            return HAL_EINVAL;
        }
    }
    apply_tool(s, o);
    init_from_options(s, o);
    if (truth_on(o)) {
        (void)parse_truth_addr(o->nav_truth_udp, &s->truth_to);
        s->truth_fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
        if (s->truth_fd < 0) {
            fprintf(stderr, "mujoco plant: nav_truth_udp: socket: %s\n", strerror(errno));
            plant_free(s);
            return HAL_EIO;
        }
    }

    mj_resetData(s->m, s->d);
    mju_copy(s->d->qpos, o->q0, HAL_NJ);
    /* the patient rests where the model puts it, still */
    patient_rest(s, s->d->mocap_pos + 3 * s->patient_mocap, s->d->mocap_quat + 4 * s->patient_mocap);
    mj_forward(s->m, s->d);
    s->opened = 1;
    for (int j = 0; j < HAL_NJ; j++)
        brake_set(s, j, 1);
    mj_forward(s->m, s->d); /* the held arm: the first FT sample is static */
    mju_copy3(s->ft_true, s->d->sensordata + s->ft_force_adr);
    mju_copy3(s->ft_true + 3, s->d->sensordata + s->ft_torque_adr);
    fts_sample(s, 0.0);
    assert(plant_state_ok(s));
    return HAL_OK;
}

/* ---- The other slots ------------------------------------------------------------------ */

static void plant_close(hal_instance *inst)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return;
    /* servo off, brakes on: what the drive does when it is switched off */
    memset(&s->cmd, 0, sizeof s->cmd);
    for (int j = 0; j < HAL_NJ; j++)
        brake_set(s, j, 1);
    plant_free(s);
}

static int plant_robot_read(hal_instance *inst, hal_robot_state *st)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (!st)
        return HAL_EINVAL;
    if (s->inj_read_errors > 0) {
        s->inj_read_errors--;
        return HAL_EIO;
    }
    const mjModel *m = s->m;
    for (int j = 0; j < HAL_NJ; j++) {
        double q = s->d->qpos[j];
        uint32_t bits = 0;
        if (s->cmd.servo_on)
            bits |= HAL_DRV_SERVO_ON;
        if (s->brake_on[j])
            bits |= HAL_DRV_BRAKE_ON;
        if (s->tripped)
            bits |= HAL_DRV_WATCHDOG;
        if (s->fault_joint == j)
            bits |= HAL_DRV_FAULT;
        if (s->sat_mask & (1u << j))
            bits |= HAL_DRV_TORQUE_SAT;
        if (q <= m->jnt_range[2 * j] + plant_cfg.limit_eps ||
            q >= m->jnt_range[2 * j + 1] - plant_cfg.limit_eps)
            bits |= HAL_DRV_LIMIT;
        st->q[j] = q + s->inj_enc_offset[j];
        st->qd[j] = s->d->qvel[j];
        st->tau[j] = s->tau[j];
        st->drive[j] = bits;
    }
    st->stamp_ns = plant_ns(s);
    return HAL_OK;
}

static int plant_robot_write(hal_instance *inst, const hal_robot_command *c)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (!c || !all_finite(c->qd, HAL_NJ))
        return HAL_EINVAL;
    if (s->inj_lost_writes > 0) {
        s->inj_lost_writes--;
        return HAL_OK; /* lost on the way: the drive never sees it */
    }
    s->wrote = 1;
    if (drive_stopped(s))
        return HAL_OK; /* stopped until robot_clear_fault(), see the header */
    for (int j = 0; j < HAL_NJ; j++) {
        s->cmd.qd[j] = c->qd[j];
        s->cmd.brake_release[j] = c->brake_release[j] ? 1 : 0;
    }
    s->cmd.servo_on = c->servo_on ? 1 : 0;
    return HAL_OK;
}

static int plant_robot_clear_fault(hal_instance *inst)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    s->tripped = 0;
    s->fault_joint = -1;
    s->missed = 0;
    return HAL_OK;
}

static int plant_fts_read(hal_instance *inst, hal_fts_sample *out)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (!out)
        return HAL_EINVAL;
    *out = s->fts;
    if (s->fts.seq == s->fts_read_seq) {
        out->status |= HAL_FTS_STALE;
        return HAL_ENODATA;
    }
    s->fts_read_seq = s->fts.seq;
    return HAL_OK;
}

/* The newest frame whose capture time + latency has passed on the plant
 * clock; frames read too rarely are skipped (seq jumps), as a tracker's
 * driver hands out its latest frame. */
static int plant_nav_read(hal_instance *inst, hal_nav_frame *f)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (!f)
        return HAL_EINVAL;
    uint64_t now = plant_ns(s);
    uint32_t oldest = s->nav_count > NAV_RING ? s->nav_count - NAV_RING : 0;
    for (uint32_t k = s->nav_count; k > oldest; k--) {
        const nav_capture *c = &s->nav_ring[(k - 1) % NAV_RING];
        if (c->stamp_ns + s->nav_latency_ns > now)
            continue;
        if (k <= s->nav_read_seq)
            break;
        memset(f, 0, sizeof *f);
        for (int b = 0; b < NAV_BODIES; b++) {
            hal_nav_body *o = &f->body[b];
            o->status = c->status[b];
            o->valid = (c->status[b] & HAL_NAV_B_VALID) ? 1 : 0;
            o->handle = (uint16_t)(b + 1);
            if (o->valid) {
                mju_copy3(o->p, c->p[b]);
                mju_copy4(o->q, c->q[b]);
                o->rms = s->nav_sigma; /* the marker fit's RMS: the noise's 3D RMS */
            }
        }
        f->n_bodies = NAV_BODIES;
        f->frame_number = k;
        f->stamp_ns = c->stamp_ns;
        f->seq = k;
        s->nav_read_seq = k;
        return HAL_OK;
    }
    return HAL_ENODATA;
}

static int plant_sim_step(hal_instance *inst, double dt)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (!isfinite(dt) || dt < 0.0 || dt > plant_cfg.dt_max)
        return HAL_EINVAL;
    drive_period(s);
    s->control_ns += sec_to_ns(dt);
    while (plant_ns(s) + s->step_ns <= s->control_ns)
        plant_step(s);
    fts_sample(s, dt);
    assert(plant_state_ok(s));
    return HAL_OK;
}

static int check_hand(const hal_hand *h)
{
    if (h->mode != HAL_HAND_OFF && h->mode != HAL_HAND_WRENCH && h->mode != HAL_HAND_SPRING)
        return HAL_EINVAL;
    if (!all_finite(h->wrench, 6) || !all_finite(h->target_p, 3) || !all_finite(h->target_v, 3) ||
        !all_finite(h->target_R, 9) || !all_finite(h->tremor_dir, 3) ||
        !nonneg_finite(h->k_lin) || !nonneg_finite(h->d_lin) || !nonneg_finite(h->k_rot) ||
        !nonneg_finite(h->d_rot) || !nonneg_finite(h->f_max) || !isfinite(h->tremor_amp) ||
        !nonneg_finite(h->tremor_hz) || !nonneg_finite(h->noise_sigma))
        return HAL_EINVAL;
    /* a given target orientation must be a rotation */
    if (mju_norm(h->target_R, 9) > 0.0) {
        double RRt[9];
        mju_mulMatMatT(RRt, h->target_R, h->target_R, 3, 3, 3);
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < 3; k++)
                if (fabs(RRt[3 * i + k] - (i == k)) > 1e-6)
                    return HAL_EINVAL;
        double c[3];
        mju_cross(c, h->target_R, h->target_R + 3);
        if (mju_dot3(c, h->target_R + 6) <= 0.0)
            return HAL_EINVAL;
    }
    return HAL_OK;
}

static int plant_sim_set_hand(hal_instance *inst, const hal_hand *h)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (!h || check_hand(h) != HAL_OK)
        return HAL_EINVAL;
    s->hand = *h;
    s->hand_t0_ns = plant_ns(s);
    /* all-zero target_R: hold the orientation the TCP has at the next step */
    s->hand_take_R = mju_norm(h->target_R, 9) == 0.0;
    if (!s->hand_take_R)
        mju_copy(s->hand_R, h->target_R, 9);
    double n = mju_norm3(h->tremor_dir);
    if (n > 0.0)
        mju_scl3(s->tremor_dir, h->tremor_dir, 1.0 / n);
    else
        mju_zero3(s->tremor_dir);
    return HAL_OK;
}

static int plant_sim_true_wrench(hal_instance *inst, double w[6])
{
    const plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (!w)
        return HAL_EINVAL;
    mju_copy(w, s->hand_w, 6);
    return HAL_OK;
}

/* Not real-time. The kinematics are recomputed for the picture (after
 * mj_step2 they belong to the state one step back); that writes only fields
 * the next mj_step1 recomputes, so rendering leaves the simulation
 * bit-identical. */
static int plant_render_png(hal_instance *inst, const char *path, int w, int h)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    mj_kinematics(s->m, s->d);
    mj_camlight(s->m, s->d);
    int rc = render_egl_png(&s->render, s->m, s->d, "view34", path, w, h);
    if (rc == RENDER_EGL_OK)
        return HAL_OK;
    fprintf(stderr, "mujoco plant: render_png: %s\n", s->render.error);
    return rc == RENDER_EGL_EINVAL ? HAL_EINVAL : HAL_EIO;
}

/* Faults on demand, with the "ideal" instance's meanings (hal.h). A drive
 * fault stops the drive at the next period, like the watchdog. */
static int plant_sim_inject(hal_instance *inst, hal_inject_kind kind, int arg)
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (arg < 0)
        return HAL_EINVAL;
    switch (kind) {
    case HAL_INJECT_DRIVE_FAULT:
        if (arg >= HAL_NJ)
            return HAL_EINVAL;
        s->fault_joint = arg;
        return HAL_OK;
    case HAL_INJECT_READ_ERROR:
        s->inj_read_errors = arg;
        return HAL_OK;
    case HAL_INJECT_FTS_STALE:
        s->inj_fts_stale = arg;
        return HAL_OK;
    case HAL_INJECT_FTS_NAN:
        s->inj_fts_nan = 1;
        return HAL_OK;
    case HAL_INJECT_NAV_SILENT:
        s->inj_nav_silent = arg;
        return HAL_OK;
    case HAL_INJECT_NAV_OCCLUDE:
        if (arg >= (1 << NAV_BODIES))
            return HAL_EINVAL;
        s->inj_nav_occluded = (uint32_t)arg;
        return HAL_OK;
    case HAL_INJECT_STOP_WRITES:
        s->inj_lost_writes = arg;
        return HAL_OK;
    case HAL_INJECT_ENCODER_OFFSET:
        if (HAL_INJECT_ENC_JOINT(arg) >= HAL_NJ)
            return HAL_EINVAL;
        s->inj_enc_offset[HAL_INJECT_ENC_JOINT(arg)] = HAL_INJECT_ENC_MDEG(arg) * 1e-3 * M_PI / 180.0;
        return HAL_OK;
    default:
        return HAL_EINVAL;
    }
}

/* The patient's motion law (hal.h, hal_patient_op). Each change first
 * folds the motion so far into the shift, so that the patient goes on from
 * where it is. */
static int plant_sim_patient(hal_instance *inst, const hal_patient_cmd *c)
{
    plant_state *s = inst->data;
    const plant_config *cf = &plant_cfg;
    if (!s->opened)
        return HAL_ESTATE;
    if (!c || !all_finite(c->v, 6))
        return HAL_EINVAL;
    patient_motion *pm = &s->patient;
    uint64_t now = plant_ns(s);
    switch (c->op) {
    case HAL_PATIENT_STILL:
        patient_fold(pm, now);
        pm->amp = 0.0;
        mju_zero3(pm->drift_v);
        return HAL_OK;
    case HAL_PATIENT_BREATHE:
        if (c->v[0] < 0.0 || c->v[0] > cf->patient_amp_max || c->v[1] < 0.0 ||
            c->v[1] > cf->patient_hz_max || (c->v[0] > 0.0 && c->v[1] == 0.0))
            return HAL_EINVAL;
        patient_fold(pm, now);
        pm->amp = c->v[0];
        pm->hz = c->v[1];
        return HAL_OK;
    case HAL_PATIENT_DRIFT:
        if (mju_norm3(c->v) > 0.1) /* 100 mm/s: no drift */
            return HAL_EINVAL;
        patient_fold(pm, now);
        mju_copy3(pm->drift_v, c->v);
        return HAL_OK;
    case HAL_PATIENT_SHIFT:
        if (mju_norm3(c->v) > 1.0)
            return HAL_EINVAL;
        mju_addTo3(pm->shift, c->v);
        return HAL_OK;
    case HAL_PATIENT_POSE: {
        double q[4];
        rpy_quat(c->v + 3, q);
        patient_rest(s, c->v, q);
        mju_zero3(pm->drift_v);
        return HAL_OK;
    }
    default:
        return HAL_EINVAL;
    }
}

/* The pointer's tip (its body's origin) at p with orientation q, world
 * (= base) frame; it stays there until placed again. */
static int plant_sim_set_pointer(hal_instance *inst, const double p[3], const double q[4])
{
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    if (!p || !q || !all_finite(p, 3) || !all_finite(q, 4))
        return HAL_EINVAL;
    double qn[4];
    mju_copy4(qn, q);
    if (mju_normalize4(qn) < mjMINVAL)
        return HAL_EINVAL;
    mju_copy3(s->d->mocap_pos + 3 * s->pointer_mocap, p);
    mju_copy4(s->d->mocap_quat + 4 * s->pointer_mocap, qn);
    return HAL_OK;
}

/* ---- Simulation-only hooks (mujoco_plant.h) --------------------------------------------- */

int mujoco_plant_set_patient(hal_instance *inst, const double p[3], const double q[4])
{
    if (inst != hal_mujoco_instance() || !p || !q || !all_finite(p, 3) || !all_finite(q, 4))
        return HAL_EINVAL;
    plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    double qn[4];
    mju_copy4(qn, q);
    if (mju_normalize4(qn) < mjMINVAL)
        return HAL_EINVAL;
    patient_rest(s, p, qn);
    return HAL_OK;
}

int mujoco_plant_pose(hal_instance *inst, int kind, const char *name, double p[3], double q[4])
{
    if (inst != hal_mujoco_instance() || !name || !p || !q || (kind != 0 && kind != 1))
        return HAL_EINVAL;
    const plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    int id = mj_name2id(s->m, kind == 0 ? mjOBJ_BODY : mjOBJ_SITE, name);
    if (id < 0)
        return HAL_EINVAL;
    if (kind == 0) {
        mju_copy3(p, s->d->xpos + 3 * id);
        mju_copy4(q, s->d->xquat + 4 * id);
    } else {
        mju_copy3(p, s->d->site_xpos + 3 * id);
        mju_mat2Quat(q, s->d->site_xmat + 9 * id);
    }
    return HAL_OK;
}

int mujoco_plant_truth_stats(hal_instance *inst, uint64_t *sent, uint64_t *failed)
{
    if (inst != hal_mujoco_instance() || !sent || !failed)
        return HAL_EINVAL;
    const plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    *sent = s->truth_sent;
    *failed = s->truth_failed;
    return HAL_OK;
}

int mujoco_plant_hand_switches(hal_instance *inst, uint8_t *pressed)
{
    if (inst != hal_mujoco_instance() || !pressed)
        return HAL_EINVAL;
    const plant_state *s = inst->data;
    if (!s->opened)
        return HAL_ESTATE;
    *pressed = s->hand.switch_pressed;
    return HAL_OK;
}

/* ---- The instance ------------------------------------------------------------------------- */

static const hal_api plant_api = {
    .open = plant_open,
    .close = plant_close,
    .robot_read = plant_robot_read,
    .robot_write = plant_robot_write,
    .robot_clear_fault = plant_robot_clear_fault,
    .fts_read = plant_fts_read,
    .nav_read = plant_nav_read,
    .sim_step = plant_sim_step,
    .sim_set_hand = plant_sim_set_hand,
    .sim_true_wrench = plant_sim_true_wrench,
    .render_png = plant_render_png,
    .sim_inject = plant_sim_inject,
    .sim_patient = plant_sim_patient,
    .sim_set_pointer = plant_sim_set_pointer,
};

static hal_instance plant_instance = {
    .name = "mujoco",
    .description = "MuJoCo plant: PA10-6C with PI velocity servos, brakes and drive watchdog, "
                   "wrist FT sensor, navigation camera, simulated hand, offscreen rendering",
    .caps = HAL_CAP_ROBOT | HAL_CAP_FTS | HAL_CAP_NAV | HAL_CAP_SIM | HAL_CAP_RENDER,
    .api = &plant_api,
    .data = &plant,
    .opened = 0,
};

HAL_INSTANCE_REGISTER(mujoco, plant_instance);

hal_instance *hal_mujoco_instance(void)
{
    return &plant_instance;
}
