// calibrate_tool.hpp - `modicas calibrate-tool`: the off-line tool
// calibration of thesis 5.1 (Heindl's method; host_tools/modicas/tool_calib.h,
// docs/fts.md) driven by a host over DDS.
//
// Contract:
//   - The client must be open with commands enabled; the target is brought
//     to RUNNING with every brake released (INIT, START, UNLOCK as needed:
//     from CONFIGURATION, WAIT or RUNNING; a latched fault is refused).
//   - Nobody touches the handle during the run: the estimate assumes that
//     the sensor sees only the tool's weight and its bias.
//   - The poses are tool_calib_plan_default() around `home` (the current
//     pose unless --home is given): only the wrist turns, by slow PTPs
//     (vmax, amax below). Each pose is checked against the configured joint
//     limits before anything moves.
//   - Samples: every HPL-FTS telemetry packet (fs, ms: the calibrated
//     sensor reading before bias and dead load) paired with the TCL-ROB
//     packet of the same control cycle (q); times are the target's executive
//     time, so --clock sim at any pace gives the same settle/collect windows.
//   - The kinematics and the sensor frame come from the configuration file
//     the target runs with (--config; the defaults otherwise).
//   - The estimator is tool_calib.h (host code, the kin library only); the
//     configuration is read by target_config.hpp (the host's reader of the
//     few keys it needs). The result is plain numbers and the tool record's
//     text (docs/fts.md).
// Returns 0 with the result filled, or a libmodicas error code (MODICAS_E_*)
// with `err`; a calibration that cannot be solved is MODICAS_E_TASK.
#pragma once

#include <functional>
#include <string>
#include <vector>

extern "C" {
#include "libmodicas.h"
}

// Longest tool name of a tool record (FTS_TOOL_NAME_LEN - 1).
constexpr size_t kToolNameMax = 31;

struct CalibrateToolOptions {
  std::string config;            // modicasd's configuration file ("" = defaults)
  std::vector<double> home_deg;  // empty: the current pose
  double settle_s = 0.5;         // wait after each move [s]
  double collect_s = 1.0;        // averaging per pose [s]
  double vmax_deg_s = 20.0;      // PTP profile [deg/s]
  double amax_deg_s2 = 40.0;     // [deg/s^2]
  double timeout_s = 600.0;      // the whole procedure, target time not counted
  bool verbose = false;          // progress on stderr
  std::string name = "tool";     // the tool record's name (1..kToolNameMax characters)
  // Optional, for a caller that shows progress (modicas-console's calibration
  // panel): called before each pose's move (pose 0-based, of n_poses) and
  // once with pose == n_poses when the estimate is solved; in the caller's
  // thread.
  std::function<void(int pose, int n_poses)> progress;
  // Optional: polled between moves and samples; true ends the procedure
  // with MODICAS_E_TASK "stopped" (the move under way completes first).
  std::function<bool()> cancelled;
};

struct CalibrateToolResult {
  double mass = 0;               // [kg]
  double com[3] = {0, 0, 0};     // centre of mass, flange frame [m]
  double bias[6] = {0, 0, 0, 0, 0, 0};   // sensor bias [N, N m], sensor frame
  double sd_mass = 0;            // 1 sigma [kg]
  double sd_com[3] = {0, 0, 0};  // 1 sigma [m]
  double rms_force = 0;          // residual per component [N]
  double rms_torque = 0;         // [N m]
  int samples = 0;
  std::string record;            // the tool file text ([tool] with the quality lines)
  int poses = 0;
  double target_time_s = 0;      // executive time the procedure took
};

int calibrate_tool(modicas_client *m, const CalibrateToolOptions &o, CalibrateToolResult *out,
                   std::string *err);
