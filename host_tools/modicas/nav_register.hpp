// nav_register.hpp - `modicas calibrate-nav` and `modicas register-patient`:
// the two registration procedures of navigation (docs/navigation.md) driven
// by a host over DDS, with the solvers of host_tools/nav/ (nav_reg.hpp) and
// the registration file of reg_file.hpp.
//
// Contract, both:
//   - The client must be open with commands enabled. Navigation data are the
//     TEL_NAV telemetry (loop 2: status[3] per body (hal_nav_body_bits),
//     robot_p/q, patient_p/q, pointer_p/q in the camera frame, m and w x y z);
//     a body counts in a frame only with HAL_NAV_B_VALID. Times are the
//     target's executive time ("t" of the packets), so settle windows hold
//     at any --clock sim pace.
//   - Returns 0 with the result filled, or a libmodicas error code
//     (MODICAS_E_*) with `err`: MODICAS_E_USAGE for bad options or a points
//     file that cannot be read, MODICAS_E_TIMEOUT when no navigation data
//     come, MODICAS_E_TASK when the data cannot be solved (too few usable
//     poses, degenerate, a fault latched meanwhile).
//
// calibrate_nav: brings the target to RUNNING with the brakes released
// (INIT, START, UNLOCK as needed), moves the arm by slow PTPs through
// `poses` joint poses around home (home plus Halton-spread offsets: the
// shoulder and elbow +-10/8/8 deg, the wrist +-30/25/40 deg, inside the
// configured joint limits), at each waits `settle_s` of target time after
// the PTP's TSK-DONE, then averages `frames` camera frames in which the
// robot's RB is valid (and the joint angles of TCL-ROB over the same
// window). A pose where the RB is not seen within `pose_timeout_s` is
// skipped. The last `check` usable poses are held out; the others are
// solved by Park-Martin (Tsai-Lenz as the cross-check of X); residuals on
// both sets. Back home at the end.
//
// register_patient: INIT and START as needed (the arm does not move). For
// each fiducial of the points file: the operator touches it with the
// pointer and presses Enter on `in` (or, with sim_touch, SET pointer puts
// the simulated pointer's tip on the fiducial's world position from the
// file), then `frames` frames with the pointer and the patient's RB both
// valid are averaged: the tip (tip_offset in the pointer's frame) in the
// patient RB's frame. Solved by Arun (Horn as the cross-check), FRE and the
// leave-one-out error of each fiducial.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

extern "C" {
#include "libmodicas.h"
}

#include "../nav/nav_reg.hpp"
#include "../nav/reg_file.hpp"

struct CalibrateNavOptions {
  std::string config;            // modicasd's configuration file ("" = defaults): joint limits
  std::vector<double> home_deg;  // empty: the current pose
  int poses = 15;                // all poses of the plan (including the held-out ones)
  int check = 3;                 // held out for the check (>= 1)
  double settle_s = 0.5;         // after each PTP [s]
  int frames = 30;               // camera frames averaged per pose
  double pose_timeout_s = 10.0;  // wall time to see the RB at a pose
  double vmax_deg_s = 20.0, amax_deg_s2 = 40.0;
  double timeout_s = 900.0;
  bool verbose = false;
};

struct CalibrateNavResult {
  navreg::RobotRegistration reg;
  navreg::Residuals fit, check;
  int planned = 0, skipped = 0;
  int motions = 0;
  double axis_spread = 0;
  double target_time_s = 0;
  std::string section;           // the [robot] section's text
};

int calibrate_nav(modicas_client *m, const CalibrateNavOptions &o, CalibrateNavResult *out, std::string *err);

struct Fiducial {
  std::string name;
  Eigen::Vector3d image = Eigen::Vector3d::Zero();  // [m], image (planning) frame
  bool has_world = false;
  Eigen::Vector3d world = Eigen::Vector3d::Zero();  // [m], the plant's world (= base) frame (--sim-touch)
};

// The points file (docs/navigation.md): one fiducial a line, "NAME X Y Z"
// in mm (image frame), optionally followed by "@ WX WY WZ" (mm, the plant's
// world frame: where --sim-touch puts the pointer's tip); '#' starts a
// comment. 0, or -1 with "file:line: what" in *err.
int read_points_file(const std::string &path, std::vector<Fiducial> *out, std::string *err);

struct RegisterPatientOptions {
  std::string points_file;
  bool sim_touch = false;
  Eigen::Vector3d tip_offset = Eigen::Vector3d::Zero();  // the tip in the pointer's frame [m]
  int frames = 30;
  double settle_s = 0.3;         // after SET pointer [s of target time]
  double point_timeout_s = 10.0; // wall time for the frames of one fiducial
  double timeout_s = 900.0;
  bool verbose = false;
  std::istream *in = nullptr;    // Enter per fiducial (not with sim_touch)
};

struct RegisterPatientResult {
  navreg::PatientRegistration reg;
  std::vector<std::string> names;
  std::vector<double> residual_mm;      // per fiducial
  std::vector<double> loo_mm;           // leave-one-out error per fiducial (NaN if not solvable)
  double horn_diff_mm = 0, horn_diff_deg = 0;
  std::string section;                  // the [patient] section's text
};

int register_patient(modicas_client *m, const RegisterPatientOptions &o, RegisterPatientResult *out,
                     std::string *err);
