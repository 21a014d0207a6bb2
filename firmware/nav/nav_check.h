/*
 * nav_check.h - encoder / navigation redundancy (issue 11 section 5;
 * docs/navigation.md "Encoder / camera redundancy"; docs/safety.md
 * FAULT_NAV_MISMATCH): the flange pose from the joint encoders (FK, (6.10))
 * against the robot's rigid body seen by the camera, through the
 * registration. The dVRK's potentiometer/encoder check, with the camera as
 * the second, independent sensor.
 *
 * For each new camera frame with the robot's RB valid:
 *   cam_T_marker(pred) = base_T_cam^-1 * base_T_flange(q(t_capture)) * flange_T_marker
 * with q(t_capture) linearly interpolated in a ring of (stamp, q) that the
 * cycle fills (nav_check_record, one entry a cycle). Errors: the position
 * difference |p_meas - p_pred| [m] and the angle of R_pred^T R_meas [rad].
 * A frame whose capture time is older than the ring, or older than
 * max_latency before the newest entry, fails the latency check; one stamped
 * after the newest entry takes the newest q (up to max_latency ahead; more
 * fails the check too: the clocks disagree). A frame
 * beyond pos_max or ang_max, or failing the latency check, counts; `frames`
 * such frames in a row are a mismatch (NAV_CHECK_MISMATCH, with the reason
 * naming the error in mm / deg). A good frame resets the count.
 *
 * O(1) per call (the ring is searched from its newest end, at most
 * NAV_CHECK_RING entries), no allocation, no I/O: safe in the cycle.
 * State in the struct; the caller passes the kinematics and registration.
 */
#ifndef MODICAS_NAV_CHECK_H
#define MODICAS_NAV_CHECK_H

#include <stdint.h>

#include "hal.h"
#include "kin/pa10_kin.h"
#include "nav/nav_registration.h"

#ifdef __cplusplus
extern "C" {
#endif

#define NAV_CHECK_RING 256          /* (stamp, q) entries: 256 ms at 1 kHz */
#define NAV_CHECK_REASON_LEN 160

typedef struct {
    double pos_max;                 /* [m]   position error that counts (0: off) */
    double ang_max;                 /* [rad] angle error that counts (0: off) */
    double max_latency;             /* [s]   capture time this far behind the newest q counts */
    int frames;                     /* consecutive counting frames that are a mismatch (>= 1) */
} nav_check_params;

typedef struct {
    uint64_t stamp_ns;
    double q[6];
} nav_check_sample;

typedef struct {
    nav_check_params p;
    nav_check_sample ring[NAV_CHECK_RING];
    uint32_t head;                  /* next slot to write */
    uint32_t count;                 /* entries in the ring */
    uint32_t last_seq;              /* the frame seq checked last */
    uint8_t have_seq;
    int bad_run;                    /* counting frames in a row */
    uint64_t checked;               /* frames compared */
    uint64_t bad_frames;            /* frames that counted */
    double pos_err, ang_err;        /* errors of the last compared frame [m], [rad] */
    double latency;                 /* newest q stamp minus the frame's capture time [s] */
    double max_pos_err, max_ang_err;
    char reason[NAV_CHECK_REASON_LEN];
} nav_check;

enum nav_check_status {
    NAV_CHECK_OK = 0,               /* compared (or nothing to compare) */
    NAV_CHECK_SKIP = 1,             /* no new frame, no robot RB, or no registration */
    NAV_CHECK_MISMATCH = -1,        /* `frames` bad frames in a row: FAULT_NAV_MISMATCH */
    NAV_CHECK_EINVAL = -2           /* bad parameters (init) */
};

/* Defaults (docs/navigation.md says why): 3 mm, 1.5 deg, 100 ms, 3 frames. */
void nav_check_default_params(nav_check_params *p);
/* Returns NAV_CHECK_OK or NAV_CHECK_EINVAL (negative or non-finite values,
 * frames < 1); the state is cleared either way (params taken only on OK). */
int nav_check_init(nav_check *c, const nav_check_params *p);
/* Forget the ring and the run (after a RESET, a new START). */
void nav_check_reset(nav_check *c);
/* One entry a cycle: the measured joint angles [rad] and their stamp on the
 * executive clock. Stamps must not go backwards (an older one is ignored). */
void nav_check_record(nav_check *c, uint64_t stamp_ns, const double q[6]);
/* Interpolated q at t_ns: 0, or -1 when t_ns is outside the ring. */
int nav_check_q_at(const nav_check *c, uint64_t t_ns, double q[6]);
/* Check one frame (a repeated seq is SKIP). kp: the kinematics (FK to the
 * flange, base_T_ee). Returns an enum nav_check_status; on MISMATCH
 * c->reason says why. */
int nav_check_frame(nav_check *c, const pa10_kin_params *kp, const nav_registration *reg,
                    const hal_nav_frame *f);

#ifdef __cplusplus
}
#endif

#endif
