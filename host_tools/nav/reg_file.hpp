// reg_file.hpp - the registration file's text, written by the host tools
// (`modicas calibrate-nav`, `modicas register-patient`) and read by modicasd
// at start-up (firmware/nav/nav_registration.h has the format and the
// parser; docs/navigation.md, "The registration file").
//
// Contract: the format_* functions give one INI section each ([robot] or
// [patient]), transforms as 12 numbers (row-major 3x4 [R | t], t in metres,
// %.10g: 1e-10 relative, and a line stays below libinih's 200 characters). replace_section() puts a section into an
// existing file's text, replacing the section of that name if there is one
// and keeping everything else, so the two tools can share one file.
// write_text_file() writes atomically (a temporary file, then rename) and
// returns 0 or -1 with the reason in *why.
#pragma once

#include <string>

#include "nav_reg.hpp"

namespace navreg {

struct RobotRegistration {
  Pose base_T_cam, flange_T_marker;
  std::string method = "park-martin";
  int poses = 0;                      // used by the solution
  double residual_mm = 0, residual_deg = 0;  // RMS over them
  int check_poses = 0;                // held out
  double check_mm = 0, check_deg = 0; // RMS on the held-out poses
  double cross_check_mm = 0, cross_check_deg = 0;  // Park-Martin against Tsai-Lenz (X)
  std::string date;                   // ISO 8601, UTC
};

struct PatientRegistration {
  Pose marker_T_image;
  std::string method = "arun";
  int fiducials = 0;
  double fre_mm = 0, max_mm = 0;
  std::string date;
};

std::string format_pose12(const Pose &T);
std::string format_robot_section(const RobotRegistration &r);
std::string format_patient_section(const PatientRegistration &r);
std::string replace_section(const std::string &text, const std::string &name, const std::string &section);
// The current time as 2026-12-16T21:00:00Z.
std::string utc_now_iso8601();
// Whole file into *text; 0, or -1 with the reason (a missing file: *text empty, 0 if missing_ok).
int read_text_file(const std::string &path, std::string *text, bool missing_ok, std::string *why);
int write_text_file(const std::string &path, const std::string &text, std::string *why);

}  // namespace navreg
