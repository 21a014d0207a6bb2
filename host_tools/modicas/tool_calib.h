/*
 * tool_calib.h - the off-line tool calibration of thesis 5.1 (J. Heindl's
 * method [48]): hold the tool still in several orientations, and estimate
 * from the sensor's readings its bias (force and torque), the tool's mass
 * and its centre of mass by linear least squares.
 *
 * Host code: `modicas calibrate-tool` runs it (calibrate_tool.cpp); the
 * firmware never does (HPL-FTS only loads the tool file it writes). It
 * moved here from firmware/fts/ (issue 12) and uses the kin library only.
 *
 * Model (docs/fts.md; the sign convention of fts_tool.h), per sample with
 * g_s the gravity vector in the sensor frame:
 *
 *   F = b_F + m g_s                       3 equations, unknowns b_F, m
 *   M = b_M + s x g_s = b_M - [g_s]x s    3 equations, unknowns b_M, s = m c_s
 *
 * Linear in x_F = (b_F, m) and x_M = (b_M, s): two decoupled problems of 4
 * and 6 unknowns. The estimator keeps only their normal equations
 * (A^T A, A^T y, y^T y), so any number of samples fits in a fixed struct;
 * it solves them by a hand-written Cholesky factorisation (the firmware
 * side has no Eigen; the tests check it against Eigen's QR). With poses
 * chosen as tool_calib_poses() does, cond(A^T A) is a few tens, so squaring
 * the condition number by the normal equations costs nothing measurable.
 *
 * Identifiability: b_F and m need two different g_s. s and b_M need three
 * different g_s: each orientation shows only the part of s across g_s, and
 * with the bias unknown only differences g_k - g_l count, which must span a
 * plane (three distinct points of the sphere |g| = 9.81 always do). Two
 * orientations leave s along g_1 - g_2 unknown. tool_calib_solve() refuses
 * (TOOL_CALIB_ERANK) when a Cholesky pivot falls below 1e-9 of the largest
 * diagonal entry; good conditioning needs directions spread over the
 * sphere, which tool_calib_poses() gives (cond 1.4 / 1.6, docs/fts.md).
 *
 * The procedure (a host command `modicas calibrate-tool`, or a scenario):
 *   1. tool_calib_poses(): the PTP targets, a home pose plus wrist turns.
 *   2. per pose: PTP there, wait settle_s for the arm to stand still, then
 *      for collect_s feed every (q, w_sensor) sample to tool_calib_add_q()
 *      (w_sensor: hpl_fts's output wrench_sensor, the calibrated reading
 *      before bias and gravity compensation).
 *   3. tool_calib_solve(), then tool_calib_to_tool() and tool_calib_format_tool()
 *      give the per-tool file that HPL-FTS loads ([fts] tool_file).
 * tool_calib_run is the same procedure as a small state machine the host
 * can drive from its telemetry loop.
 *
 * Units SI. No heap, no globals; nothing here is called by the real-time
 * cycle.
 */
#ifndef MODICAS_TOOL_CALIB_H
#define MODICAS_TOOL_CALIB_H

#include <stddef.h>
#include <stdint.h>

#include "kin/pa10_kin.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TOOL_CALIB_MAX_POSES 16
#define TOOL_CALIB_DEFAULT_POSES 12

enum tool_calib_status {
    TOOL_CALIB_OK = 0,
    TOOL_CALIB_EINVAL = -1,     /* non-finite input, bad argument */
    TOOL_CALIB_EFEW = -2,       /* fewer samples than unknowns */
    TOOL_CALIB_ERANK = -3,      /* orientations do not determine the unknowns */
    TOOL_CALIB_EMASS = -4,      /* estimated mass <= 0: no centre of mass */
    TOOL_CALIB_ELIMIT = -5,     /* a pose would leave the joint limits */
    TOOL_CALIB_ESPACE = -6      /* output buffer too small */
};

/* The per-tool record HPL-FTS loads ([tool] in a tool file, docs/fts.md;
 * the firmware's fts_tool, which reads what tool_calib_format_tool writes:
 * FtsCalib.ToolFileRoundTripAndHplFtsLoadsIt). */
#define TOOL_CALIB_NAME_LEN 32
typedef struct {
    char name[TOOL_CALIB_NAME_LEN];
    double mass;                /* [kg] */
    double com[3];              /* centre of mass, flange frame [m] */
    double bias[6];             /* sensor bias [N, N m], sensor frame */
    int has_bias;
} tool_calib_tool;

/* The normal equations of both problems. */
typedef struct {
    double AtA_f[4][4], Aty_f[4], yty_f;
    double AtA_m[6][6], Aty_m[6], yty_m;
    int n;                      /* samples */
} tool_calib_acc;

typedef struct {
    double mass;                /* [kg] */
    double com_s[3];            /* centre of mass, sensor frame [m] */
    double bias[6];             /* [N, N m], sensor frame */
    double rms_force;           /* residual per force component [N] (from the normal
                                   equations: a cancellation floor of ~1e-7 N) */
    double rms_torque;          /* residual per torque component [N m] */
    double sd_mass;             /* 1-sigma of the estimate, from the residual scatter [kg] */
    double sd_com[3];           /* [m] (first order: sd(s) / m) */
    double sd_bias[6];
    double pivot_ratio_f, pivot_ratio_m; /* min/max Cholesky pivot^2: ~1/cond */
    int n;                      /* samples used */
} tool_calib_result;

void tool_calib_reset(tool_calib_acc *a);
/* One sample: gravity g_s [m/s^2] and the reading w_s [N, N m], both in the
 * sensor frame. TOOL_CALIB_OK or TOOL_CALIB_EINVAL (non-finite). */
int tool_calib_add(tool_calib_acc *a, const double g_s[3], const double w_s[6]);
/* Same from joint angles: g_s from the forward kinematics and ee_T_sensor,
 * g_base e.g. (0, 0, -9.81). TOOL_CALIB_OK or TOOL_CALIB_EINVAL. */
int tool_calib_add_q(tool_calib_acc *a, const pa10_kin_params *kp, const kin_pose *ee_T_sensor,
                     const double g_base[3], const double q[6], const double w_s[6]);
/* Least squares. TOOL_CALIB_OK, TOOL_CALIB_EFEW (n < 2), TOOL_CALIB_ERANK,
 * TOOL_CALIB_EMASS (mass and bias are then set, the rest 0). */
int tool_calib_solve(const tool_calib_acc *a, tool_calib_result *r);

/* The result as the per-tool record HPL-FTS loads (centre of mass into the
 * flange frame). */
void tool_calib_to_tool(const tool_calib_result *r, const kin_pose *ee_T_sensor,
                        const char *name, tool_calib_tool *t);
/* The quality lines for the tool file (residual_n, ..., sd_com_mm), for
 * tool_calib_format_tool()'s extra. TOOL_CALIB_OK or TOOL_CALIB_ESPACE. */
int tool_calib_format_quality(const tool_calib_result *r, int poses, char *buf, size_t len);
/* The tool file's text: a comment, [tool] name, mass_kg, com_mm, bias_n,
 * bias_nm (if has_bias), then extra. TOOL_CALIB_OK, TOOL_CALIB_EINVAL (a
 * non-finite value, a name with a line break, ';' or '#'), TOOL_CALIB_ESPACE. */
int tool_calib_format_tool(const tool_calib_tool *t, const char *extra, char *buf, size_t len);

/* ---- poses ----------------------------------------------------------------- */

/* The default calibration poses: home, then the wrist (W1, W2, W3) turned
 * by fixed offsets (tool_calib.c) so that the sensor sees gravity from
 * 12 directions spread over the sphere, arm joints S1..E1 unchanged (small,
 * slow moves near the patient-free home pose). Each pose is checked
 * against [q_min + margin, q_max - margin]. Writes *n poses into q_out.
 * TOOL_CALIB_OK, TOOL_CALIB_EINVAL (max < 12, non-finite), TOOL_CALIB_ELIMIT
 * (*n = index of the first pose outside the limits). */
int tool_calib_poses(const double home[6], const double q_min[6], const double q_max[6],
                     double margin, double q_out[][6], int max, int *n);

/* ---- the procedure as a state machine (host side) ------------------------------
 *
 *   [MOVE k] --tool_calib_run_arrived(t)--> [SETTLE k] --t >= arrived + settle_s--> [COLLECT k]
 *   [COLLECT k] --t >= settle end + collect_s--> [MOVE k+1] ... --last pose--> [DONE]
 *   any --error--> [FAILED] (sticky: the run must be begun again)
 *
 * In MOVE the host sends PTP tool_calib_run_target() and waits for its
 * TSK-DONE; samples are taken only in COLLECT. */
typedef enum {
    TOOL_CALIB_MOVE = 0,
    TOOL_CALIB_SETTLE = 1,
    TOOL_CALIB_COLLECT = 2,
    TOOL_CALIB_DONE = 3,
    TOOL_CALIB_FAILED = 4
} tool_calib_phase;

typedef struct {
    double q[TOOL_CALIB_MAX_POSES][6];
    int n_poses;
    double settle_s;            /* wait after arriving [s] (default 0.5) */
    double collect_s;           /* averaging time per pose [s] (default 1.0) */
    double g_base[3];           /* gravity in the base frame [m/s^2] */
    kin_pose ee_T_sensor;
    pa10_kin_params kin;
} tool_calib_plan;

typedef struct {
    tool_calib_plan plan;
    tool_calib_acc acc;
    tool_calib_phase phase;
    int pose;
    double t_mark;              /* start of the current phase [s] */
    int samples_in_pose;
    int status;                 /* the error that made it FAILED */
} tool_calib_run;

/* A plan with the default poses around home, settle 0.5 s, collect 1 s,
 * g = (0, 0, -9.81). Same returns as tool_calib_poses(). */
int tool_calib_plan_default(tool_calib_plan *p, const pa10_kin_params *kp, const kin_pose *ee_T_sensor,
                            const double home[6], const double q_min[6], const double q_max[6],
                            double margin);
void tool_calib_run_begin(tool_calib_run *r, const tool_calib_plan *p);
/* The PTP target of the current pose, or NULL when DONE/FAILED. */
const double *tool_calib_run_target(const tool_calib_run *r);
/* The PTP reached its target at time t [s]. TOOL_CALIB_OK, TOOL_CALIB_EINVAL
 * (not in MOVE). */
int tool_calib_run_arrived(tool_calib_run *r, double t);
/* A sample at time t: joints q [rad], w_sensor [N, N m]. Advances the phase.
 * TOOL_CALIB_OK or the error (then FAILED). */
int tool_calib_run_sample(tool_calib_run *r, double t, const double q[6], const double w_s[6]);
/* The estimate once DONE. TOOL_CALIB_EINVAL if not DONE, else tool_calib_solve()'s. */
int tool_calib_run_finish(const tool_calib_run *r, tool_calib_result *res);

const char *tool_calib_strerror(int status);

#ifdef __cplusplus
}
#endif

#endif
