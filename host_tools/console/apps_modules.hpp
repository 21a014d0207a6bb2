// apps_modules.hpp - the Application panels' execution modules (exec.h;
// issue 10 section 2, thesis 4.8), registered by apps.cpp:
//   teach  (app_teach.cpp)  named poses from the arm, edited, saved to and
//          loaded from JSON files (teach.h), played as PTP or LIN moves
//   calib  (app_calib.cpp)  the calibrate-tool procedure (calibrate_tool.hpp)
//          with progress; blanks the motion widgets while it runs
//   gvf    (app_gvf.cpp)    a fixture spec parsed into the geometry the 3D
//          view draws (gvf_preview.h), then started and watched
// Their messages are in docs/console.md ("Teaching", "Tool calibration",
// "Planning a fixture"). Contract of each on_message: quick, never blocks on
// the target; edits need control (throws std::runtime_error otherwise, which
// the framework answers as an error reply); tasks run in exec.h's threads.
#pragma once

#include <memory>
#include <string>

#include "exec.h"

// The teach files' directory: `dir` if not empty, else $MODICAS_TEACH_DIR,
// else <exe dir>/../console/teach (build/console/teach/ in the build tree),
// for a program under /usr or /opt $XDG_DATA_HOME/modicas/teach
// (~/.local/share/modicas/teach).
std::string teach_default_dir(const std::string &dir);

std::unique_ptr<exec_module> make_teach_module(const std::string &dir);
std::unique_ptr<exec_module> make_calib_module();
std::unique_ptr<exec_module> make_gvf_module();
