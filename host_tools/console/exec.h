// exec.h - execution modules (thesis 4.8): the interface the event consumer
// uses to start and end application tasks. A sub-panel of the page (teach,
// calib, gvf, ...) has one module; a module runs at most one task at a time:
// a new task of a panel first ends the old one (stop requested, then joined);
// tasks of different panels run in parallel, each in its own thread; every
// task is ended cleanly (joined) when the console stops.
//
// A browser's `task` message {type:"task", panel, action, ...} goes to that
// panel's module (exec_dispatch). Action "stop" is the framework's: it ends
// the panel's running task. Anything else is the module's: it may answer at
// once (on_message, e.g. editing a list) or return a task to start.
//
// The framework sends `task` {panel, state, progress, text} to every browser:
// state running when a task starts, then done / failed / stopped when it ends
// (progress and text from the task as it goes, ctx.progress()).
//
// Writing a module: derive exec_module (panel(), on_message()) and
// exec_task (run()); register it in apps.cpp (console_apps_register). A
// task's run() polls ctx.stopping() and uses ctx.command() (stoppable) for
// the target; it returns EXEC_DONE or EXEC_FAILED (EXEC_STOPPED when it saw
// stopping()). Contract for on_message: quick (it runs on a WebSocket
// thread), never blocks on the target.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "console_event.h"
#include "libmodicas.h"

struct console;

enum exec_result { EXEC_DONE = 0, EXEC_FAILED = 1, EXEC_STOPPED = 2 };

struct exec_slot;

// What a module and its task see of the console.
class exec_context {
 public:
  exec_context(console *c, const std::string &panel, uint32_t client, exec_slot *slot)
      : c_(c), panel_(panel), client_(client), slot_(slot) {}
  console *con() const { return c_; }
  const std::string &panel() const { return panel_; }
  uint32_t client() const { return client_; }          // the browser that asked
  bool holds_control() const;                          // that browser holds control now
  bool stopping() const;                               // the task is to end
  // Sleeps up to s seconds; false if stopping() came first.
  bool sleep(double s) const;
  // `task` {panel, state:"running", progress, text} to every browser.
  void progress(double p, const std::string &text) const;
  // A message to the browser that asked / to every browser.
  void send(const nlohmann::json &msg) const;
  void broadcast(const nlohmann::json &msg) const;
  // One command through the event consumer on behalf of client() (scenario
  // syntax, docs/scenario.md). Blocks until the final reply or stopping()
  // (then CEV_ERROR "stopped"); *out gets the final reply. Returns its status.
  cev_status command(const std::string &line, bool wait, cev_reply *out) const;
  // The latest telemetry packet of a loop (0 TCL-ROB, 1 HPL-FTS): 1 if any.
  int latest(uint16_t loop, modicas_tel *out) const;

 private:
  console *c_;
  std::string panel_;
  uint32_t client_;
  exec_slot *slot_;
};

class exec_task {
 public:
  virtual ~exec_task() = default;
  // In the task's own thread. text: the final `task` message's text.
  virtual exec_result run(const exec_context &ctx, std::string *text) = 0;
};

class exec_module {
 public:
  virtual ~exec_module() = default;
  virtual const char *panel() const = 0;
  // A `task` message for this panel (not "stop"): handle it, or return a task
  // to start in place of the running one (nullptr: nothing to start).
  virtual std::unique_ptr<exec_task> on_message(const exec_context &ctx, const nlohmann::json &msg) = 0;
  // While this panel's task runs, the GUI handler disables the motion widgets
  // (PTP, LIN, CVEL, JVEL, jog) of every browser (the thesis's example).
  virtual bool blanks_motion() const { return false; }
};

struct exec_slot {
  std::unique_ptr<exec_module> module;
  std::thread th;
  std::atomic<bool> stop{false};
  std::atomic<bool> running{false};
  std::mutex mu;                 // sleep / stop wake-up
  std::condition_variable cv;
  std::string state = "idle";
  double progress = 0;
};

struct exec_framework {
  std::mutex mu;                 // slots map and starting/ending tasks
  std::map<std::string, std::unique_ptr<exec_slot>> slots;
};

// 0, or -1 if a module of that panel is registered already.
int exec_register(console *c, std::unique_ptr<exec_module> m);
// A browser's `task` message. 0, or -1 with the reason (no such panel, the
// browser does not hold control for a starting task, the module refused).
int exec_dispatch(console *c, uint32_t client, const nlohmann::json &msg, std::string *why);
// Ends the panel's task (if any) and joins it.
void exec_stop(console *c, const std::string &panel);
// Ends every task (console shutdown).
void exec_shutdown(console *c);
// Whether a running task blanks the motion widgets.
bool exec_motion_blanked(console *c);
// {panel: state} of every registered panel (for `hello`).
nlohmann::json exec_panels(console *c);

// apps.cpp: registers the application's modules (teach, calib, gvf, ...).
void console_apps_register(console *c);
