// target_config.hpp - what a host needs from modicasd's configuration file
// (config/modicasd.ini, docs: every key there): the kinematics' tool
// transform ([tool] tcp_mm, tcp_rpy_deg), the force sensor's frame ([fts]
// sensor_mm, sensor_rpy_deg) and the joint limits ([limits] q_min_deg,
// q_max_deg, joint_margin_deg). `modicas calibrate-tool --config` reads it.
//
// Contract:
//   - The host's own reader (libinih, as the target's): the same keys, units
//     (mm, deg at the edge; SI in the struct: m, rad), number-list syntax
//     (numbers separated by blanks, tabs or commas), ranges and defaults as
//     the target's loader (firmware/core/config.c); every other key of the
//     file is ignored here (the target checks it). A unit test reads
//     config/modicasd.ini and a file of its own with both and compares
//     (HostConfig.*).
//   - target_config_load: 0, or -1 with a message naming the file, section
//     and key; the struct then holds the defaults and what was read before.
#pragma once

#include <string>

struct TargetConfig {
  double tcp[6];          // EE_T_TCP: x y z [m], roll pitch yaw [rad]
  double fts_sensor[6];   // EE_T_sensor: x y z [m], roll pitch yaw [rad]
  double q_min[6];        // [rad]
  double q_max[6];        // [rad]
  double joint_margin;    // [rad]
};

// modicasd's defaults (config_defaults()).
void target_config_defaults(TargetConfig *c);
int target_config_load(const std::string &path, TargetConfig *c, std::string *err);
