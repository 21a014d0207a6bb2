/*
 * trk_law.h - the patient-tracking law of the TRK controller (thesis 4.5.6,
 * Figs. 4.17 and 4.18), as pure arithmetic: no HAL, no clock of its own.
 *
 * Frames (Fig. 4.17): base (the robot's base), cam (the tracker), mp (the
 * patient's rigid body), tcp (the tool). The registration gives base_T_cam;
 * each navigation sample gives cam_T_mp at its capture time.
 *
 *   start:  mp_T_tcp = (base_T_cam cam_T_mp)^-1 base_T_tcp      fixed once
 *   cycle:  base_T_mp(now) = base_T_cam cam_T_mp(stamp) extrapolated to now
 *           with the patient's twist: an alpha-beta filter on the samples
 *           (pose and twist, starting at the first sample with zero twist;
 *           residuals as position and rotation vector)
 *           (latency compensation, clamped to extrap_max seconds)
 *           base_T_des = base_T_mp(now) mp_T_tcp
 *           v = v_ff + kp_pos e_p,  w = w_ff + kp_ori e_r          (5.10)
 *           v_ff, w_ff: the patient's twist carried to the TCP point
 *           (v_mp + w_mp x (p_des - p_mp)), 0 without compensation;
 *           e_p = p_des - p_tcp, e_r = rotvec(R_des R_tcp^T)
 *           then |v| <= v_max and |w| <= w_max (each scaled as a whole)
 *
 * Safe by default (issue 11 section 3): the patient farther than d_max from
 * where tracking started, or faster than v_patient_max, stops the arm
 * (TRK_STOP_DISTANCE / TRK_STOP_SPEED: zero twist, latched until a new
 * start); a sample older than hold_after (occluded marker, dropped frames)
 * holds (TRK_HOLD: zero twist) until a fresh one arrives; the timeout that
 * makes a lost camera a fault belongs to HPL-NAV (hpl_nav.h).
 *
 * Real-time: every function is O(1), allocates nothing, never prints.
 * Units SI: m, rad, s, ns for stamps (the executive's clock).
 */
#ifndef MODICAS_TRK_LAW_H
#define MODICAS_TRK_LAW_H

#include <stdint.h>

#include "kin/kin_quat.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double kp_pos;          /* [1/s] position gain */
    double kp_ori;          /* [1/s] orientation gain */
    double v_max;           /* [m/s] TCP speed limit in TRK */
    double w_max;           /* [rad/s] TCP angular speed limit */
    double d_max;           /* [m] patient displacement from the start that stops */
    double v_patient_max;   /* [m/s] patient speed that stops */
    double hold_after;      /* [s] sample age beyond which TRK holds */
    double extrap_max;      /* [s] longest extrapolation (latency compensation) */
    double alpha, beta;     /* the alpha-beta filter of the patient's pose and twist:
                               (0, 1] and (0, min(2, 4 - 2 alpha)) (stable) */
    uint8_t compensate;     /* 1: filter, extrapolate and feed forward; 0: the newest
                               sample as it is (no latency compensation) */
} trk_params;

typedef enum {
    TRK_TRACKING = 0,       /* following the patient */
    TRK_HOLD = 1,           /* no fresh sample: zero twist, resumes by itself */
    TRK_STOP_DISTANCE = 2,  /* latched: patient left the allowed region */
    TRK_STOP_SPEED = 3      /* latched: patient moved too fast */
} trk_status;

typedef struct {
    trk_params p;
    kin_pose base_T_cam;
    kin_pose mp_T_tcp;      /* the fixed relation (start) */
    kin_vec3 p_mp0;         /* patient RB position at the start, base frame */
    kin_pose base_T_mp;     /* the filtered patient pose at stamp_ns, base frame */
    kin_pose base_T_mp_raw; /* the newest sample itself, base frame */
    uint64_t stamp_ns;      /* its capture time */
    kin_vec3 v_mp, w_mp;    /* patient twist estimate, base frame [m/s, rad/s] */
    uint8_t have_twist;
    uint8_t started;
    trk_status status;      /* latched stops stay until trk_start */
} trk_state;

/* Defaults (docs/navigation.md): kp 20/s, 20/s; 50 mm/s, 0.5 rad/s;
 * d_max 30 mm; v_patient_max 50 mm/s; hold after 0.1 s; extrapolation up
 * to 0.1 s; alpha 0.5, beta 0.1; compensation on. */
void trk_params_default(trk_params *p);

/* 0 if every parameter is finite and in range, else -1. */
int trk_params_check(const trk_params *p);

/* Fixes the relation from the first sample: cam_T_mp captured at stamp_ns,
 * the TCP at base_T_tcp. 0, or -1 on bad arguments (nothing changed). */
int trk_start(trk_state *s, const trk_params *p, const kin_pose *base_T_cam,
              const kin_pose *cam_T_mp, uint64_t stamp_ns, const kin_pose *base_T_tcp);

/* A new navigation sample (cam_T_mp at stamp_ns, newer than the last one):
 * updates the pose and the twist estimate, ends a hold, checks the
 * patient's measured distance and estimated speed (may latch a stop). Returns the status after it; -1 on a
 * non-increasing stamp or a non-finite pose (the sample is ignored). */
int trk_sample(trk_state *s, const kin_pose *cam_T_mp, uint64_t stamp_ns);

/* The patient's pose extrapolated to now_ns (base frame). */
void trk_patient_now(const trk_state *s, uint64_t now_ns, kin_pose *base_T_mp);

/* One control cycle: the TCP twist [v; w] (base frame) that keeps the
 * relation, and the desired TCP pose. Returns the status (zero twist unless
 * TRK_TRACKING). */
trk_status trk_step(trk_state *s, uint64_t now_ns, const kin_pose *base_T_tcp,
                    double twist[6], kin_pose *base_T_des);

/* Rigid-motion helpers (tested against Eigen): inverse of a pose, and the
 * pose rotated by the rotation vector w dt and moved by v dt. */
void trk_pose_inverse(const kin_pose *T, kin_pose *out);
void trk_pose_advance(const kin_pose *T, const kin_vec3 *v, const kin_vec3 *w, double dt,
                      kin_pose *out);

#ifdef __cplusplus
}
#endif

#endif
