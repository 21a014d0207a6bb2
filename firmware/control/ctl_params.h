/*
 * ctl_params.h - parameters shared by the TCL-ROB controllers (JVEL, CVEL,
 * PTP, LIN; thesis 4.5.1-4.5.4) and the safety layer (architecture.md
 * section 2, step 7), the error codes of the command checks, and the few
 * helpers that more than one controller needs.
 *
 * Contract of every controller in firmware/control (libfranka style):
 *
 *   *_check()   pure; runs OUTSIDE the cycle, in the command parser (CPM).
 *               May take microseconds to milliseconds (LIN samples its path).
 *               Accepts a command (returns CTL_OK and fills a prepared
 *               command) or rejects it (returns a CTL_E_* code and writes a
 *               short reason into why[why_len]); on rejection it changes
 *               nothing but why.
 *   *_start()   inside the cycle, cheap, cannot fail: takes an accepted
 *   *_set()     command. start = entering the mode (controller time 0),
 *               set = a new set point or target while the mode runs.
 *   *_step()    every cycle, with the measured joint state and the time
 *               since start t [s] (0 on the first call). Writes the joint
 *               velocity command qd_cmd[6] [rad/s] and done (1 when a PTP/LIN
 *               target is reached: TSK-DONE; velocity modes never finish).
 *               Returns CTL_OK, or an error if the measured state is not
 *               usable; qd_cmd is then all zeros (hold) and the caller
 *               treats it as a fault.
 *
 * The controllers only compute a command; the safety layer (safety.h)
 * filters every output before it is written to the drives.
 *
 * Units: SI everywhere (rad, rad/s, rad/s^2, m, m/s, s). Joint order S1, S2,
 * E1, W1, W2, W3. Twists are [v; w] in the base frame unless a name says
 * otherwise.
 *
 * Argument order: the module state first (as "this"), then the inputs, the
 * outputs last. No globals, no heap, no I/O.
 */
#ifndef MODICAS_CTL_PARAMS_H
#define MODICAS_CTL_PARAMS_H

#include <stddef.h>

#include "kin/kin_ik.h"
#include "kin/pa10_kin.h"
#include "nav/trk_law.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CTL_NJ PA10_NJ

#define CTL_PI 3.14159265358979323846
#define CTL_DEG (CTL_PI / 180.0)

/* Stable error codes of the command checks and the controllers. The numbers
 * are part of the protocol (CMD-FAIL carries them): never renumber. */
enum ctl_error {
    CTL_OK = 0,
    CTL_E_INVAL = -1,         /* bad argument: NULL, unknown enum, bad parameter set */
    CTL_E_NOT_FINITE = -2,    /* NaN or Inf in a command or in the measured state */
    CTL_E_JOINT_LIMIT = -3,   /* a joint target outside the joint limits (minus margin) */
    CTL_E_VEL_LIMIT = -4,     /* a velocity above its hard limit */
    CTL_E_ACC_LIMIT = -5,     /* an acceleration above its hard limit */
    CTL_E_NOT_ROTATION = -6,  /* a rotation matrix that is not orthonormal with det +1 */
    CTL_E_WORKSPACE = -7,     /* a Cartesian target outside the workspace */
    CTL_E_PATH_LIMIT = -8,    /* a LIN path that would cross a joint limit */
    CTL_E_UNREACHABLE = -9,   /* a LIN path that cannot be followed to its target */
    CTL_E_KIN = -10           /* the kinematics library refused (should not happen) */
};

/* Short constant name of a code ("CTL_E_JOINT_LIMIT"), "CTL_E_?" if unknown. */
const char *ctl_error_str(int code);

/* Singularity-robust inverse used by CVEL and LIN (thesis chapter 6). */
typedef enum {
    CTL_IK_DLS = 0,      /* damped least squares (6.28), (6.34) */
    CTL_IK_ADJOINT = 1   /* adjoint Jacobian (6.40), (6.52) */
} ctl_ik_method;

/* The adjoint inverse in a closed loop (kin_ik.h, pa10_ik_adjoint_step):
 * the defaults of the band around the wrist singularity inside which the
 * type-A/B decision is held, of the type-B tolerance and of the self-motion's
 * deceleration. One definition for every controller that runs the adjoint
 * with memory (CVEL, LIN: ctl_params; guidance: gvf_params has the same
 * three numbers). Reasons (docs/kinematics.md, "the adjoint with memory"):
 *   wrist band 5e-3 (|s5|, 0.29 deg; 0.57 deg while a decision is held):
 *     above what the drives' compliance does to W2 in the loop (~2 mrad at
 *     a 4-10 N push, ~4 mrad at 8-20 N on the MuJoCo plant; under CVEL the
 *     W1/W3 self-motion alone rocks W2 by ~1e-7 rad, enough to flip
 *     sgn(det J) of (6.59) with the library's 1e-9);
 *   type-B tolerance 2e-3 (|g| / |t| of (6.62)-(6.64): 0.11 deg of W1);
 *   self-motion deceleration 1.75 rad/s^2 (half the wrist's qdd_max), so
 *     that the type-A self-motion (6.65) lands on the type-B pose. */
#define CTL_ADJ_WRIST_BAND 5e-3
#define CTL_ADJ_TYPE_B_TOL 2e-3
#define CTL_ADJ_A_SELF 1.75

/* Measured joint state, as read from the HAL. */
typedef struct {
    double q[CTL_NJ];    /* [rad] */
    double qd[CTL_NJ];   /* [rad/s] */
} ctl_joint_state;

typedef struct {
    double dt;                    /* control period [s] */
    pa10_kin_params kin;          /* lengths and tool (ee_T_tcp) */

    /* Joint limits. q_min/q_max are the data sheet's range; the controllers
     * and the safety layer brake so that a joint stops at q_max - q_margin
     * (q_min + q_margin): the margin absorbs the overshoot of a real drive
     * and the measurement noise. */
    double q_min[CTL_NJ], q_max[CTL_NJ];   /* [rad] */
    double q_margin;                       /* [rad] */
    double qd_max[CTL_NJ];                 /* hard joint speed limit [rad/s] */
    double qdd_max[CTL_NJ];                /* hard joint acceleration limit [rad/s^2] */
    double qddd_max[CTL_NJ];               /* jerk limit [rad/s^3]; 0 = off */

    /* Cartesian limits of the TCP. v_max_tcp/w_max_tcp bound a CVEL set
     * point; a_max_tcp/alpha_max_tcp its timeout ramp. */
    double v_max_tcp;       /* [m/s] */
    double w_max_tcp;       /* [rad/s] */
    double a_max_tcp;       /* [m/s^2] */
    double alpha_max_tcp;   /* [rad/s^2] */
    double v_max_coop;      /* TCP speed limit of the cooperative modes [m/s] */

    /* PTP (thesis 4.5.3). */
    double ptp_vmax[CTL_NJ];   /* default profile speed [rad/s] (<= qd_max) */
    double ptp_amax[CTL_NJ];   /* default profile acceleration [rad/s^2] (<= qdd_max) */
    double kp_ptp;             /* P gain of the joint position loop [1/s] */
    double ptp_tol;            /* done when every |q - q_target| < ptp_tol [rad] */

    /* LIN (thesis 4.5.4). */
    double lin_v_max;          /* peak TCP speed of the profile [m/s] (<= v_max_tcp) */
    double lin_a_max;          /* peak TCP acceleration [m/s^2] */
    double lin_w_max;          /* peak angular speed [rad/s] (<= w_max_tcp) */
    double lin_alpha_max;      /* peak angular acceleration [rad/s^2] */
    double kp_lin;             /* position gain of the Cartesian loop [1/s] */
    double ko_lin;             /* orientation gain [1/s] */
    double lin_tol_pos;        /* done: position error below [m] */
    double lin_tol_ori;        /* done: orientation error below [rad] */
    int lin_check_samples;     /* minimum number of steps of the path simulation */
    double lin_check_tol_pos;  /* simulated final position error above: unreachable [m] */
    double lin_check_tol_ori;  /* simulated final orientation error above: unreachable [rad] */
    double ws_margin;          /* wrist centre at most l2 + l3 - ws_margin from the shoulder [m] */
    double ws_floor_z;         /* TCP z at least this [m] (base frame) */

    /* JVEL / CVEL. */
    double cmd_timeout;        /* set point older than this ramps to zero [s] */
    ctl_ik_method ik_cvel;     /* inverse for CVEL */
    ctl_ik_method ik_lin;      /* inverse for LIN */
    kin_dls_params dls;
    kin_adjoint_params adj;    /* its dt is replaced by the control period */
    /* The adjoint with memory in CVEL and LIN (ctl_ik_step with a state;
     * defaults CTL_ADJ_*, above). 0 band and tolerance: the library's
     * adj.eps_wrist / adj.eps_type_b, i.e. practically no memory. */
    double adj_wrist_band;     /* |s5| below which the decision is held [-] */
    double adj_type_b_tol;     /* |g| / |t| below which the command is type B [-] */
    double adj_a_self;         /* deceleration of the type-A self-motion [rad/s^2]
                                  (used <= qdd_max of W1 and W3) */

    /* Checks of the measured state (safety layer). */
    double meas_pos_tol;       /* fault when q is beyond [q_min, q_max] by more [rad] */
    double meas_vel_factor;    /* fault when |qd| > meas_vel_factor * qd_max */
    double track_err_max;      /* |qd_meas - qd_cmd_prev| above this ... [rad/s] */
    double track_err_time;     /* ... for at least this long is a fault [s] */

    /* TRK, patient tracking (control/trk.h, nav/trk_law.h; [trk] keys). */
    trk_params trk;
    double trk_hold_fault;     /* a hold (patient not seen) this long is FAULT_NAV [s] */
} ctl_params;

/* The defaults; see docs/controllers.md for the reasons behind each number. */
void ctl_params_default(ctl_params *p);

/* Plausibility of a parameter set (all positive where they must be, limits
 * ordered, defaults within the hard limits). CTL_OK or CTL_E_INVAL + why. */
int ctl_params_check(const ctl_params *p, char *why, size_t why_len);

/* ---- helpers shared by the controllers -------------------------------- */

/* "S1", "S2", "E1", "W1", "W2", "W3"; "?" out of range. */
const char *ctl_joint_name(int i);

/* Writes a printf-style reason into why (if why != NULL and why_len > 0,
 * always terminated) and returns code, so a check can say
 *     return ctl_reject(why, why_len, CTL_E_VEL_LIMIT, "...", ...);  */
int ctl_reject(char *why, size_t why_len, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* Twist x = [v; w] of the TCP (base frame) to joint velocities with the
 * chosen singularity-robust inverse, at the pose fk. The adjoint's dt is the
 * control period p->dt (kin_ik.h: clips the type-A self-motion). The adjoint
 * here is the stateless pa10_ik_adjoint with the library's band p->adj; a
 * controller that calls it every cycle uses ctl_ik_step with its state.
 * CTL_OK, or CTL_E_KIN (qd untouched). */
int ctl_ik(const ctl_params *p, ctl_ik_method method, const pa10_fk *fk,
           const kin_vec6 *x, kin_vec6 *qd);

/* The adjoint's parameters for a controller that runs it with memory,
 * every cycle: p->adj with dt = p->dt, eps_wrist = max(adj.eps_wrist,
 * wrist_band), eps_type_b = max(adj.eps_type_b, type_b_tol) (never tighter
 * than the library's), qdd_self = min(a_self, qdd_max of W1, W3). */
void ctl_adjoint_loop_params(const ctl_params *p, double wrist_band, double type_b_tol,
                             double a_self, kin_adjoint_params *ap);

/* ctl_ik with memory: with method CTL_IK_ADJOINT and st != NULL the adjoint
 * runs as pa10_ik_adjoint_step with *st (kin_ik.h) and the parameters of
 * ctl_adjoint_loop_params(p, p->adj_wrist_band, p->adj_type_b_tol,
 * p->adj_a_self): inside the band around the wrist singularity the type-A/B
 * decision (6.62)-(6.66) is kept from cycle to cycle, so a wobbling W2 does
 * not flip sgn(det J) (6.59) and with it the self-motion (6.65). With DLS,
 * *st is cleared (a later switch to the adjoint decides afresh). st = NULL:
 * exactly ctl_ik. info (may be NULL) gets the adjoint's kin_adjoint_info;
 * with DLS its kind is ADJ_ZERO. Allocation-free; the result depends on the
 * arguments and *st only. CTL_OK, or CTL_E_KIN (qd and *st untouched). */
int ctl_ik_step(const ctl_params *p, ctl_ik_method method, const pa10_fk *fk,
                const kin_vec6 *x, kin_vec6 *qd, kin_adjoint_state *st,
                kin_adjoint_info *info);

/* 1 if all n entries are finite. */
int ctl_finite(const double *x, int n);

#ifdef __cplusplus
}
#endif

#endif /* MODICAS_CTL_PARAMS_H */
