/*
 * nav_registration.h - the registration file (docs/navigation.md, "The
 * registration file"): the robot to the camera (hand-eye, written by
 * `modicas calibrate-nav`) and the patient's RB to the planning (image)
 * frame (paired points, `modicas register-patient`). modicasd reads it at
 * INIT when `[nav] registration = FILE` is set; a file that cannot be read
 * or parsed makes INIT fail with the reason (as [fts] tool_file does). The
 * loaded transforms are kept for the patient-tracking controller (TRK) and
 * the encoder/camera redundancy check.
 *
 * T_a_b is the pose of frame b in frame a (p_a = R p_b + t). Each is 12
 * numbers, row-major 3x4 [R | t]: r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz,
 * translations in metres. Files (INI; '#' or ';' start comments):
 *
 *   [robot]                       written by calibrate-nav
 *   T_base_cam = 12 numbers       the camera frame in the robot's base frame
 *   T_flange_marker = 12 numbers  the robot's RB in the flange frame (X of AX = XB)
 *   method = park-martin          (the keys below: read, checked, kept for people)
 *   poses = 12                    poses the solution used
 *   residual_mm = 0.21            RMS position residual over them
 *   residual_deg = 0.03           RMS angle residual
 *   check_poses = 3               held-out poses
 *   check_mm = 0.25               RMS position residual on them
 *   check_deg = 0.04
 *   date = 2026-12-16T21:00:00Z
 *
 *   [patient]                     written by register-patient
 *   T_marker_image = 12 numbers   the image (planning) frame in the patient RB's frame
 *   method = arun
 *   fiducials = 4
 *   fre_mm = 0.31                 fiducial registration error (RMS)
 *   date = ...
 *
 * Either section may be absent (has_robot / has_patient say which are
 * there); a section that is present needs its transforms. Rotations must be
 * orthonormal to 1e-6 with det +1 (they are re-orthonormalised to double
 * precision), translations finite and at most 10 m. Unknown sections or
 * keys are errors (a misspelt key would be lost silently otherwise).
 *
 * Parsing works on strings (pure); nav_registration_load_file() reads the
 * file into a stack buffer (start-up only, never in the cycle). Returns
 * NAV_REG_OK or an error with "name:line: what is wrong" in err; r is
 * written only on success.
 */
#ifndef MODICAS_NAV_REGISTRATION_H
#define MODICAS_NAV_REGISTRATION_H

#include <stddef.h>

#include "kin/kin_quat.h"

#ifdef __cplusplus
extern "C" {
#endif

#define NAV_REG_FILE_MAX 8192        /* longest file [bytes] */
#define NAV_REG_METHOD_LEN 24
#define NAV_REG_DATE_LEN 40
#define NAV_REG_MAX_TRANSLATION 10.0 /* [m] */

enum nav_reg_status {
    NAV_REG_OK = 0,
    NAV_REG_EINVAL = -1,        /* a value out of range, a rotation that is not one */
    NAV_REG_EPARSE = -2,        /* syntax error, unknown key, missing key */
    NAV_REG_EIO = -3            /* cannot read the file, or it is too long */
};

typedef struct {
    int has_robot;
    kin_pose base_T_cam;            /* [robot] T_base_cam */
    kin_pose flange_T_marker;       /* [robot] T_flange_marker */
    char robot_method[NAV_REG_METHOD_LEN];
    int robot_poses;
    double robot_residual_mm, robot_residual_deg;   /* NaN when not given */
    int has_patient;
    kin_pose marker_T_image;        /* [patient] T_marker_image */
    char patient_method[NAV_REG_METHOD_LEN];
    int patient_fiducials;
    double patient_fre_mm;          /* NaN when not given */
} nav_registration;

/* Nothing registered: both has_ flags 0, identity transforms. */
void nav_registration_clear(nav_registration *r);
/* name: for messages. An empty text (or comments only) is an error: a file
 * that registers nothing is a mistake. */
int nav_registration_parse(const char *text, const char *name, nav_registration *r, char *err,
                           size_t errlen);
int nav_registration_load_file(const char *path, nav_registration *r, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif
