// modicas - the host's command line for modicasd (thesis 4.2 command
// library; docs/protocol.md). Every subcommand is one or a few commands of
// Table 4.1 sent through libmodicas (CSM), encoded from the MDL the target
// published; `monitor` and `record` read telemetry (DRM).
//
// Units on the command line: millimetres and degrees (mm/s, deg/s,
// deg/s^2); SI on the wire.
//
// Exit codes:
//   0  done (CMD-DONE; with --wait also TSK-DONE)
//   1  refused (CMD-FAIL), or a waited task ended with an error
//   2  usage: bad arguments, or a command the target's MDL does not offer
//   3  no target (no MDL on the domain, no match) or a timeout
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

extern "C" {
#include "libmodicas.h"
#include "proto_text.h"
}

#include "calibrate_tool.hpp"
#include "nav_register.hpp"

using json = nlohmann::json;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kExitDone = 0, kExitRefused = 1, kExitUsage = 2, kExitNoTarget = 3;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct Global {
  unsigned domain = 0;
  std::string partition = "modicas";
  unsigned host_id = 0;
  double lease = 0;
  double timeout = -1;          // -1: 5 s, or 300 s with --wait
  double connect_timeout = 5;
  bool json = false;
  bool verbose = false;
  std::string security;         // a keystore directory (docs/security.md); empty: none
};

int exit_of(int rc) {
  switch (rc) {
  case MODICAS_OK: return kExitDone;
  case MODICAS_E_REFUSED:
  case MODICAS_E_TASK: return kExitRefused;
  case MODICAS_E_USAGE:
  case MODICAS_E_MDL: return kExitUsage;
  default: return kExitNoTarget;
  }
}

const char *result_name(int rc) {
  switch (rc) {
  case MODICAS_OK: return "done";
  case MODICAS_E_REFUSED: return "refused";
  case MODICAS_E_TASK: return "task-failed";
  case MODICAS_E_USAGE: return "usage";
  case MODICAS_E_MDL: return "not-offered";
  case MODICAS_E_NOTARGET: return "no-target";
  case MODICAS_E_TIMEOUT: return "timeout";
  default: return "dds-error";
  }
}

// The names of the telemetry bit sets (proto/telemetry_bits.def; for the
// faults the same as runtime_fault_string()).
struct BitName {
  uint32_t bit;
  const char *name;
};
const BitName kFaultBits[] = {
#define MODICAS_FAULT_BIT(name, bit, text) {1u << (bit), #name},
#include "telemetry_bits.def"
};
const BitName kSafetyBits[] = {
#define MODICAS_SAFETY_BIT(name, bit, text) {1u << (bit), #name},
#include "telemetry_bits.def"
};

template <size_t N>
std::vector<std::string> bit_names(const BitName (&names)[N], uint32_t v) {
  std::vector<std::string> out;
  for (const auto &n : names)
    if (v & n.bit) out.push_back(n.name);
  return out;
}

std::vector<std::string> fault_names(uint32_t f) { return bit_names(kFaultBits, f); }

std::string join(const std::vector<std::string> &v, const char *sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); i++) s += (i ? sep : "") + v[i];
  return s.empty() ? "none" : s;
}

double parse_number(const std::string &s, const char *what) {
  size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (...) {
    used = 0;
  }
  if (used != s.size() || s.empty()) throw CLI::ValidationError(what, "'" + s + "' is not a number");
  return v;
}

std::vector<double> numbers(const std::vector<std::string> &args, size_t want, const char *what) {
  if (args.size() != want)
    throw CLI::ValidationError(what, "takes " + std::to_string(want) + " numbers, got " +
                                         std::to_string(args.size()));
  std::vector<double> v;
  for (const auto &a : args) v.push_back(parse_number(a, what));
  return v;
}

// "V" or "V1,V2,...,Vn"
std::vector<double> list_or_one(const std::string &s, size_t n, const char *what) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(parse_number(item, what));
  if (v.size() == 1) v.assign(n, v[0]);
  if (v.size() != n)
    throw CLI::ValidationError(what, "expects one value or " + std::to_string(n) + ", comma-separated");
  return v;
}

uint8_t loops_mask(const std::string &s) {
  uint8_t m = 1;  // TCL-ROB always
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "rob") m |= 1;
    else if (item == "fts") m |= 2;
    else if (item == "nav") m |= 4;
    else if (item == "none") {
    } else
      throw CLI::ValidationError("--loops", "expected a list of rob, fts, nav (or none)");
  }
  return m;
}

// A connection for one invocation; prints the error itself.
struct Session {
  modicas_client *m = nullptr;
  ~Session() { modicas_close(m); }
};

void report_error(const Global &g, int rc, const std::string &err, const char *tag = nullptr) {
  if (g.json) {
    json j{{"result", result_name(rc)}, {"error", err}};
    if (tag) j["tag"] = tag;
    std::cout << j.dump() << std::endl;
  } else {
    std::cerr << "modicas: " << err << std::endl;
  }
}

// Opens the session (with the command channel or telemetry only); on failure
// reports the error (under tag, if given) and returns its code.
int open_session(const Global &g, bool commands, Session &s, const char *tag = nullptr) {
  modicas_options o;
  modicas_options_default(&o);
  o.domain = g.domain;
  o.partition = g.partition.c_str();
  o.host_id = g.host_id;
  o.lease_s = g.lease;
  o.connect_timeout_s = g.connect_timeout;
  o.commands = commands;
  o.security = g.security.empty() ? nullptr : g.security.c_str();
  char e[512] = "";
  int rc = modicas_open(&o, &s.m, e, sizeof e);
  if (rc != MODICAS_OK) report_error(g, rc, e, tag);
  if (rc == MODICAS_OK && g.verbose && !g.security.empty())
    std::cerr << "modicas: identity \"" << modicas_identity(s.m) << "\", host id " << modicas_host_id(s.m)
              << std::endl;
  return rc;
}

double timeout_for(const Global &g, bool wait) { return g.timeout > 0 ? g.timeout : (wait ? 300.0 : 5.0); }

// Sends one command by tag and named values on an open session (with wait,
// until TSK-DONE); the result in res, an error's text in err.
int send_on(const Global &g, const Session &s, const char *tag, const std::vector<proto_named> &vals, bool wait,
            modicas_result &res, std::string &err) {
  char e[512] = "";
  int rc = modicas_send_named(s.m, tag, vals.data(), static_cast<int>(vals.size()), wait ? MODICAS_WAIT : 0,
                              timeout_for(g, wait), &res, e, sizeof e);
  err = e;
  return rc;
}

// Prints the outcome of one command (not GET's data) and returns the exit code.
int report(const Global &g, int rc, const modicas_result &res, const std::string &err, const char *tag,
           bool wait) {
  if (g.json) {
    json j{{"tag", tag}, {"result", result_name(rc)}};
    if (rc == MODICAS_OK || rc == MODICAS_E_REFUSED || rc == MODICAS_E_TASK) {
      j["seq"] = res.done.seq;
      j["ack"] = proto_ack_name(res.done.kind);
      j["rtt_ms"] = res.rtt_s * 1e3;
    }
    if (rc == MODICAS_E_REFUSED) {
      j["code"] = proto_error_name(res.done.code);
      j["code_value"] = static_cast<int>(res.done.code);
      j["reason"] = res.done.reason;
    } else if (rc == MODICAS_E_TASK) {
      j["code"] = proto_error_name(res.task.code);
      j["code_value"] = static_cast<int>(res.task.code);
      j["reason"] = res.task.reason;
    } else if (rc != MODICAS_OK) {
      j["error"] = err;
    }
    if (wait && res.got_task) j["task"] = "TSK-DONE";
    std::cout << j.dump() << std::endl;
  } else if (rc == MODICAS_OK) {
    if (g.verbose || wait)
      std::cout << tag << ": seq " << res.done.seq << " CMD-DONE" << (res.got_task ? ", TSK-DONE" : "")
                << std::endl;
  } else if (rc == MODICAS_E_REFUSED) {
    std::cerr << "modicas: " << tag << " refused: " << proto_error_name(res.done.code) << " ("
              << res.done.code << "): " << res.done.reason << std::endl;
  } else {
    std::cerr << "modicas: " << err << std::endl;
  }
  return exit_of(rc);
}

// Sends one command by tag and named values.
int send_named(const Global &g, const char *tag, std::vector<proto_named> vals, bool wait) {
  Session s;
  int rc = open_session(g, true, s, tag);
  if (rc != MODICAS_OK) return exit_of(rc);
  modicas_result res;
  std::string err;
  rc = send_on(g, s, tag, vals, wait, res, err);
  return report(g, rc, res, err, tag, wait);
}

// ---- GET ----------------------------------------------------------------------------------

json get_json(const std::string &var, const modicas_result &res) {
  auto field = [&](const char *name, int want) {
    int n = 0;
    const double *v = modicas_reply_get(&res, name, &n);
    if (!v || n != want) throw std::runtime_error(std::string("reply has no field ") + name);
    return std::vector<double>(v, v + n);
  };
  auto scale = [](std::vector<double> v, double k) {
    for (auto &x : v) x *= k;
    return v;
  };
  if (var == "joints") return json{{"q_deg", scale(field("q", 6), 1 / kDeg)}};
  if (var == "tcp")
    return json{{"p_mm", scale(field("p", 3), 1e3)}, {"rpy_deg", scale(field("rpy", 3), 1 / kDeg)}};
  if (var == "wrench") return json{{"f_n", field("f", 3)}, {"m_nm", field("m", 3)}};
  if (var == "state") {
    uint32_t faults = static_cast<uint32_t>(field("faults", 1)[0]);
    int st = static_cast<int>(field("state", 1)[0]), sub = static_cast<int>(field("substate", 1)[0]);
    return json{{"state", proto_state_name(st)},
                {"substate", proto_substate_name(sub)},
                {"faults", fault_names(faults)},
                {"faults_value", faults},
                {"brakes_released", static_cast<int>(field("brakes_released", 1)[0])},
                {"servo_on", static_cast<int>(field("servo_on", 1)[0])}};
  }
  // timing
  return json{{"tick", static_cast<uint64_t>(field("tick", 1)[0])},
              {"t_s", field("t", 1)[0]},
              {"overruns", static_cast<uint64_t>(field("overruns", 1)[0])},
              {"late_last_s", field("late_last", 1)[0]},
              {"late_max_s", field("late_max", 1)[0]},
              {"compute_last_s", field("compute_last", 1)[0]},
              {"compute_max_s", field("compute_max", 1)[0]}};
}

std::string get_text(const std::string &var, const json &j) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(3);
  auto arr = [&](const char *k) {
    for (const auto &x : j[k]) o << " " << x.get<double>();
  };
  if (var == "joints") {
    o << "q [deg]:";
    arr("q_deg");
  } else if (var == "tcp") {
    o << "p [mm]:";
    arr("p_mm");
    o << "  rpy [deg]:";
    arr("rpy_deg");
  } else if (var == "wrench") {
    o << "f [N]:";
    arr("f_n");
    o << "  m [N m]:";
    arr("m_nm");
  } else if (var == "state") {
    o << "state " << j["state"].get<std::string>() << "  substate " << j["substate"].get<std::string>()
      << "  faults " << join(j["faults"].get<std::vector<std::string>>(), "|") << "  brakes_released 0x"
      << std::hex << j["brakes_released"].get<int>() << std::dec << "  servo_on " << j["servo_on"].get<int>();
  } else {
    o.precision(6);
    o << "tick " << j["tick"].get<uint64_t>() << "  t " << j["t_s"].get<double>() << " s  overruns "
      << j["overruns"].get<uint64_t>() << "  late max " << j["late_max_s"].get<double>() * 1e6
      << " us  compute max " << j["compute_max_s"].get<double>() * 1e6 << " us";
  }
  return o.str();
}

// The name `modicas get` takes for a GET variable (NULL if none).
const char *get_var_name(int var) {
  switch (var) {
  case PROTO_VAR_JOINTS: return "joints";
  case PROTO_VAR_TCP: return "tcp";
  case PROTO_VAR_STATE: return "state";
  case PROTO_VAR_WRENCH: return "wrench";
  case PROTO_VAR_TIMING: return "timing";
  default: return nullptr;
  }
}

int do_get(const Global &g, const std::string &var) {
  static const std::pair<const char *, const char *> tags[] = {
      {"joints", "GET_JOINTS"}, {"tcp", "GET_TCP"}, {"state", "GET_STATE"},
      {"wrench", "GET_WRENCH"}, {"timing", "GET_TIMING"}};
  const char *tag = nullptr;
  for (const auto &t : tags)
    if (var == t.first) tag = t.second;
  if (!tag) throw CLI::ValidationError("VAR", "expected joints, tcp, state, wrench or timing");
  Session s;
  int rc = open_session(g, true, s, tag);
  if (rc != MODICAS_OK) return exit_of(rc);
  modicas_result res;
  std::string err;
  rc = send_on(g, s, tag, {}, false, res, err);
  if (rc != MODICAS_OK) return report(g, rc, res, err, tag, false);
  json j;
  try {
    j = get_json(var, res);
  } catch (const std::exception &ex) {
    report_error(g, MODICAS_E_MDL, std::string(tag) + ": " + ex.what());
    return kExitUsage;
  }
  if (g.json)
    std::cout << j.dump() << std::endl;
  else
    std::cout << get_text(var, j) << std::endl;
  return kExitDone;
}

// ---- JVEL / CVEL (optionally streamed) --------------------------------------------------------

int stream(const Global &g, const char *tag, const std::vector<proto_named> &vals,
           const std::vector<proto_named> &zero, double for_s, double rate) {
  Session s;
  int rc = open_session(g, true, s, tag);
  if (rc != MODICAS_OK) return exit_of(rc);
  modicas_result res;
  std::string err;
  const double t0 = modicas_now();
  const double period = 1.0 / (rate > 0 ? rate : 50.0);
  uint64_t sent = 0;
  double next = t0;
  do {
    rc = send_on(g, s, tag, vals, false, res, err);
    if (rc != MODICAS_OK) return report(g, rc, res, err, tag, false);
    sent++;
    next += period;
    double wait = next - modicas_now();
    if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
  } while (for_s > 0 && modicas_now() - t0 < for_s && !g_stop);
  if (for_s > 0) {
    // The stream ends: stop at once rather than after the set point's timeout.
    rc = send_on(g, s, tag, zero, false, res, err);
    if (rc != MODICAS_OK) return report(g, rc, res, err, tag, false);
  }
  if (g.json) {
    std::cout << json{{"tag", tag}, {"result", "done"}, {"sent", sent}}.dump() << std::endl;
  } else if (g.verbose) {
    std::cout << tag << ": " << sent << " set points sent" << std::endl;
  }
  return kExitDone;
}

// ---- monitor / record -----------------------------------------------------------------------

struct Line {
  std::string text;
  json j;
};

Line status_line(const modicas_tel &rob, const modicas_tel *fts) {
  auto get = [&](const modicas_tel &t, const char *name, int want) {
    int n = 0;
    const double *v = modicas_tel_get(&t, name, &n);
    std::vector<double> out(static_cast<size_t>(want), NAN);
    if (v && n == want) out.assign(v, v + n);
    return out;
  };
  auto st = get(rob, "state", 1)[0], sub = get(rob, "substate", 1)[0];
  auto q = get(rob, "q", 6), p = get(rob, "tcp_p", 3), quat = get(rob, "tcp_q", 4);
  uint32_t faults = static_cast<uint32_t>(get(rob, "faults", 1)[0]);
  double safety_v = get(rob, "safety", 1)[0];
  uint32_t safety = std::isfinite(safety_v) ? static_cast<uint32_t>(safety_v) : 0u;
  // rpy from the quaternion (w x y z), R = Rz Ry Rx
  double w = quat[0], x = quat[1], y = quat[2], z = quat[3];
  double roll = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  double pitch = std::asin(std::fmax(-1.0, std::fmin(1.0, 2 * (w * y - z * x))));
  double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  std::vector<double> f(3, 0.0), m(3, 0.0);
  if (fts) {
    f = get(*fts, "f", 3);
    m = get(*fts, "m", 3);
  }
  Line l;
  const char *sname = proto_state_name(static_cast<int>(st));
  const char *subname = proto_substate_name(static_cast<int>(sub));
  std::vector<double> qd(6), pmm(3), rpy{roll / kDeg, pitch / kDeg, yaw / kDeg};
  for (int i = 0; i < 6; i++) qd[static_cast<size_t>(i)] = q[static_cast<size_t>(i)] / kDeg;
  for (int i = 0; i < 3; i++) pmm[static_cast<size_t>(i)] = p[static_cast<size_t>(i)] * 1e3;
  l.j = json{{"tick", static_cast<uint64_t>(get(rob, "tick", 1)[0])},
             {"state", sname},
             {"substate", subname},
             {"q_deg", qd},
             {"p_mm", pmm},
             {"rpy_deg", rpy},
             {"f_n", f},
             {"m_nm", m},
             {"faults", fault_names(faults)},
             {"safety", bit_names(kSafetyBits, safety)}};
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "%-13s %-5s q[deg] %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f  tcp[mm] %7.1f %7.1f %7.1f "
                "rpy[deg] %6.1f %6.1f %6.1f  F[N] %6.2f %6.2f %6.2f  M[Nm] %5.2f %5.2f %5.2f  faults %s",
                sname, subname, qd[0], qd[1], qd[2], qd[3], qd[4], qd[5], pmm[0], pmm[1], pmm[2], rpy[0],
                rpy[1], rpy[2], f[0], f[1], f[2], m[0], m[1], m[2], join(fault_names(faults), "|").c_str());
  l.text = buf;
  if (safety) l.text += "  safety " + join(bit_names(kSafetyBits, safety), "|");
  return l;
}

int do_monitor(const Global &g, double rate, long count, double duration) {
  Session s;
  int rc = open_session(g, false, s);
  if (rc != MODICAS_OK) return exit_of(rc);
  char e[256] = "";
  rc = modicas_drm_start(s.m, 0, 1, nullptr, nullptr, e, sizeof e);
  if (rc != MODICAS_OK) {
    report_error(g, rc, e);
    return exit_of(rc);
  }
  const bool tty = isatty(STDOUT_FILENO) && !g.json;
  const double t0 = modicas_now(), period = 1.0 / (rate > 0 ? rate : 10.0);
  long printed = 0;
  double last_data = t0;
  uint32_t last_count = 0;
  while (!g_stop && (count <= 0 || printed < count) && (duration <= 0 || modicas_now() - t0 < duration)) {
    std::this_thread::sleep_for(std::chrono::duration<double>(period));
    modicas_tel rob, fts;
    if (!modicas_drm_latest(s.m, 0, &rob)) {
      if (modicas_now() - t0 > g.connect_timeout) {
        report_error(g, MODICAS_E_TIMEOUT, "no telemetry within the connect timeout");
        return kExitNoTarget;
      }
      continue;
    }
    if (rob.count != last_count) {
      last_data = modicas_now();
      last_count = rob.count;
    } else if (modicas_now() - last_data > g.connect_timeout) {
      if (tty) std::cout << std::endl;
      report_error(g, MODICAS_E_TIMEOUT, "telemetry stopped (the target went away?)");
      return kExitNoTarget;
    }
    bool have_fts = modicas_drm_latest(s.m, 1, &fts);
    Line l = status_line(rob, have_fts ? &fts : nullptr);
    if (g.json)
      std::cout << l.j.dump() << std::endl;
    else if (tty)
      std::cout << "\r" << l.text << std::flush;
    else
      std::cout << l.text << std::endl;
    printed++;
  }
  if (tty) std::cout << std::endl;
  return kExitDone;
}

struct Recorder {
  std::FILE *f = nullptr;
  std::mutex mu;
  modicas_tel fts{};                // the latest HPL-FTS sample (fts.entry NULL: none yet)
  const modicas_mdl_entry *rob = nullptr, *fts_entry = nullptr, *nav_entry = nullptr;
  std::atomic<long> rows{0};
  long max_rows = 0;
  std::FILE *nav_f = nullptr;       // --nav: one row per TEL_NAV packet
  std::atomic<long> nav_rows{0};
};

// The TEL_NAV CSV: host_time_s, count, dropped, then every field of the
// target's TEL_NAV layout in its order, an array field as NAME_0, NAME_1, ...
void nav_header(std::FILE *f, const proto_layout &l) {
  std::fprintf(f, "host_time_s,count,dropped");
  for (int i = 0; i < l.nfields; i++) {
    if (l.f[i].n == 1)
      std::fprintf(f, ",%s", l.f[i].name);
    else
      for (int k = 0; k < l.f[i].n; k++) std::fprintf(f, ",%s_%d", l.f[i].name, k);
  }
  std::fputc('\n', f);
}

void nav_row(std::FILE *f, const modicas_tel *t) {
  const proto_layout &l = t->entry->layout;
  std::fprintf(f, "%.6f,%u,%u", t->host_time, t->count, t->dropped);
  for (int i = 0; i < l.nfields; i++)
    for (int k = 0; k < l.f[i].n; k++) std::fprintf(f, ",%.17g", t->v.v[l.f[i].slot + k]);
  std::fputc('\n', f);
}

// The telemetry CSV's columns, the target's own (proto/telemetry_columns.def;
// firmware/core/telemetry.c writes the same names in the same order and
// formats), after the host's extras.
struct TelColumn {
  const char *name;   // CSV column
  const char *field;  // telemetry field of the protocol
  int index;          // its element
  int loop;           // 0 TEL_ROB, 1 TEL_FTS
  char fmt;           // U, X, F
};
const TelColumn kHostColumns[] = {
#define MODICAS_TEL_HOST_COLUMN(name, field, index, loop, fmt, doc) {#name, #field, index, loop, #fmt[0]},
#include "telemetry_columns.def"
};
const TelColumn kColumns[] = {
#define MODICAS_TEL_COLUMN(name, field, index, loop, fmt, doc) {#name, #field, index, loop, #fmt[0]},
#include "telemetry_columns.def"
};

bool layout_has(const proto_layout &l, const char *field, int index) {
  for (int i = 0; i < l.nfields; i++)
    if (std::strcmp(l.f[i].name, field) == 0) return index < l.f[i].n;
  return false;
}

// One value, formatted as the target formats it; empty if that loop has not
// sent a sample yet.
void put_column(std::FILE *f, const modicas_tel *t, const TelColumn &c) {
  int n = 0;
  const double *v = (t && t->entry) ? modicas_tel_get(t, c.field, &n) : nullptr;
  if (!v || c.index >= n) {
    std::fputc(',', f);
    return;
  }
  const double x = v[c.index];
  if (c.fmt == 'U')
    std::fprintf(f, ",%.0f", x);
  else if (c.fmt == 'X')
    std::fprintf(f, ",0x%08x", static_cast<unsigned>(static_cast<uint32_t>(x)));
  else
    std::fprintf(f, ",%.17g", x);
}

void record_cb(void *user, const modicas_tel *t) {
  auto *r = static_cast<Recorder *>(user);
  std::lock_guard<std::mutex> lock(r->mu);
  if (t->loop == 1) {
    r->fts = *t;
    return;
  }
  if (t->loop == 2) {  // TEL_NAV: its own file (--nav), never a TEL_ROB row
    if (r->nav_f && t->entry) {
      nav_row(r->nav_f, t);
      r->nav_rows++;
    }
    return;
  }
  if (t->loop != 0) return;
  if (r->max_rows > 0 && r->rows >= r->max_rows) return;
  std::fprintf(r->f, "%.6f,%u,%u", t->host_time, t->count, t->dropped);
  for (const TelColumn &c : kHostColumns) put_column(r->f, c.loop == 1 ? &r->fts : t, c);
  for (const TelColumn &c : kColumns) put_column(r->f, c.loop == 1 ? &r->fts : t, c);
  std::fputc('\n', r->f);
  r->rows++;
}

int do_record(const Global &g, const std::string &out, double duration, long count, bool best_effort,
              const std::string &nav_out) {
  Session s;
  int rc = open_session(g, false, s);
  if (rc != MODICAS_OK) return exit_of(rc);
  Recorder r;
  r.max_rows = count;
  for (int i = 0; i < modicas_mdl_count(s.m); i++) {
    const modicas_mdl_entry *e = modicas_mdl_at(s.m, i);
    if (e->cls == PC_TELEMETRY && std::string(e->tag) == "TEL_ROB") r.rob = e;
    if (e->cls == PC_TELEMETRY && std::string(e->tag) == "TEL_FTS") r.fts_entry = e;
    if (e->cls == PC_TELEMETRY && std::string(e->tag) == "TEL_NAV") r.nav_entry = e;
  }
  if (!nav_out.empty() && !r.nav_entry) {
    report_error(g, MODICAS_E_MDL, "--nav: the target's MDL has no TEL_NAV telemetry");
    return kExitUsage;
  }
  if (!r.rob || !r.fts_entry) {
    report_error(g, MODICAS_E_MDL, "the target's MDL lacks the TEL_ROB or TEL_FTS telemetry");
    return kExitUsage;
  }
  // every column's field in the target's MDL (else: another protocol version)
  std::vector<TelColumn> all(std::begin(kHostColumns), std::end(kHostColumns));
  all.insert(all.end(), std::begin(kColumns), std::end(kColumns));
  for (const TelColumn &c : all)
    if (!layout_has((c.loop == 1 ? r.fts_entry : r.rob)->layout, c.field, c.index)) {
      report_error(g, MODICAS_E_MDL, std::string("the target's MDL has no telemetry field '") + c.field +
                                         "' for column " + c.name + " (another protocol version?)");
      return kExitUsage;
    }
  r.f = std::fopen(out.c_str(), "w");
  if (!r.f) {
    report_error(g, MODICAS_E_USAGE, out + ": " + std::strerror(errno));
    return kExitUsage;
  }
  if (!nav_out.empty()) {
    r.nav_f = std::fopen(nav_out.c_str(), "w");
    if (!r.nav_f) {
      std::fclose(r.f);
      report_error(g, MODICAS_E_USAGE, nav_out + ": " + std::strerror(errno));
      return kExitUsage;
    }
    nav_header(r.nav_f, r.nav_entry->layout);
  }
  std::fprintf(r.f, "host_time_s,count,dropped");
  for (const TelColumn &c : kHostColumns) std::fprintf(r.f, ",%s", c.name);
  for (const TelColumn &c : kColumns) std::fprintf(r.f, ",%s", c.name);
  std::fputc('\n', r.f);
  char e[256] = "";
  rc = modicas_drm_start(s.m, best_effort ? 0 : 1, 1000, record_cb, &r, e, sizeof e);
  if (rc != MODICAS_OK) {
    std::fclose(r.f);
    if (r.nav_f) std::fclose(r.nav_f);
    report_error(g, rc, e);
    return exit_of(rc);
  }
  const double t0 = modicas_now();
  while (!g_stop && (duration <= 0 || modicas_now() - t0 < duration) && (count <= 0 || r.rows < count))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  modicas_drm_stop(s.m);
  modicas_drm_stats st;
  modicas_drm_get_stats(s.m, 0, &st);
  std::fclose(r.f);
  if (r.nav_f) std::fclose(r.nav_f);
  if (g.json) {
    json j{{"result", "done"}, {"rows", r.rows.load()}, {"received", st.received}, {"lost", st.lost},
           {"source_dropped", st.source_dropped}};
    if (!nav_out.empty()) j["nav_rows"] = r.nav_rows.load();
    std::cout << j.dump() << std::endl;
  }
  else
    std::cerr << "modicas record: " << r.rows << " rows to " << out << " (received " << st.received << ", lost "
              << st.lost << ", dropped at the source " << st.source_dropped << ")" << std::endl;
  return kExitDone;
}

// ---- run FILE ---------------------------------------------------------------------------------

int do_run(const Global &g, const std::string &path) {
  std::ifstream in(path);
  if (!in) {
    report_error(g, MODICAS_E_USAGE, path + ": cannot open");
    return kExitUsage;
  }
  struct Step {
    int line;
    std::string text;
    bool sleep;
    double seconds;
    proto_command c;
  };
  std::vector<Step> steps;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    lineno++;
    std::string t = line.substr(0, line.find('#'));
    size_t a = t.find_first_not_of(" \t\r"), b = t.find_last_not_of(" \t\r");
    if (a == std::string::npos) continue;
    t = t.substr(a, b - a + 1);
    Step s{lineno, t, false, 0, {}};
    if (t.rfind("sleep", 0) == 0 && (t.size() == 5 || t[5] == ' ' || t[5] == '\t')) {
      std::istringstream ss(t.substr(5));
      double sec = -1;
      std::string rest;
      if (!(ss >> sec) || (ss >> rest) || !(sec >= 0) || !std::isfinite(sec)) {
        report_error(g, MODICAS_E_USAGE, path + ":" + std::to_string(lineno) + ": sleep needs SECONDS");
        return kExitUsage;
      }
      s.sleep = true;
      s.seconds = sec;
    } else {
      char err[256];
      if (proto_text_command(t.c_str(), &s.c, err, sizeof err) != 0) {
        report_error(g, MODICAS_E_USAGE, path + ":" + std::to_string(lineno) + ": " + err);
        return kExitUsage;
      }
    }
    steps.push_back(s);
  }
  Session sess;
  int rc = open_session(g, true, sess);
  if (rc != MODICAS_OK) return exit_of(rc);
  for (const auto &s : steps) {
    if (g_stop) return kExitRefused;
    if (s.sleep) {
      std::this_thread::sleep_for(std::chrono::duration<double>(s.seconds));
      continue;
    }
    modicas_result res;
    char e[512] = "";
    bool wait = s.c.wait != 0;
    rc = modicas_send_command(sess.m, &s.c, wait ? MODICAS_WAIT : 0, timeout_for(g, wait), &res, e, sizeof e);
    const char *tag = res.entry ? res.entry->tag : proto_cmd_name(s.c.kind);
    if (g.json) {
      json j{{"line", s.line}, {"command", s.text}, {"tag", tag}, {"result", result_name(rc)}};
      if (rc == MODICAS_E_REFUSED) {
        j["code"] = proto_error_name(res.done.code);
        j["reason"] = res.done.reason;
      } else if (rc != MODICAS_OK) {
        j["error"] = e;
      }
      if (rc == MODICAS_OK && s.c.kind == PROTO_CMD_GET) {
        j["data"] = std::vector<double>(res.done.data, res.done.data + res.done.ndata);  // SI, wire order
        if (const char *vn = get_var_name(s.c.u.get.var)) {
          try {
            j["value"] = get_json(vn, res);  // as `modicas get VAR --json` (mm, deg)
          } catch (const std::exception &) {
          }
        }
      }
      std::cout << j.dump() << std::endl;
    } else {
      if (rc == MODICAS_OK) {
        std::cout << path << ":" << s.line << ": " << s.text << ": done";
        if (s.c.kind == PROTO_CMD_GET) {
          const char *vn = get_var_name(s.c.u.get.var);
          try {
            if (!vn) throw std::runtime_error("unknown variable");
            std::cout << ": " << get_text(vn, get_json(vn, res));
          } catch (const std::exception &) {
            for (int i = 0; i < res.done.ndata; i++) std::cout << " " << res.done.data[i];
          }
        }
        std::cout << std::endl;
      } else if (rc == MODICAS_E_REFUSED) {
        std::cerr << path << ":" << s.line << ": " << s.text << ": refused: " << proto_error_name(res.done.code)
                  << ": " << res.done.reason << std::endl;
      } else {
        std::cerr << path << ":" << s.line << ": " << s.text << ": " << e << std::endl;
      }
    }
    if (rc != MODICAS_OK) return exit_of(rc);
  }
  return kExitDone;
}

// ---- mdl ------------------------------------------------------------------------------------

int do_mdl(const Global &g) {
  Session s;
  int rc = open_session(g, false, s);
  if (rc != MODICAS_OK) return exit_of(rc);
  if (g.json) {
    json entries = json::array();
    for (int i = 0; i < modicas_mdl_count(s.m); i++) {
      const modicas_mdl_entry *e = modicas_mdl_at(s.m, i);
      entries.push_back({{"id", e->id}, {"tag", e->tag}, {"class", proto_class_name(e->cls)},
                         {"type", e->typedef_text}, {"reply", e->reply_text}});
    }
    std::cout << json{{"target", modicas_target_name(s.m)}, {"period_s", modicas_target_period(s.m)},
                      {"host_lease_s", modicas_target_lease(s.m)}, {"entries", entries}}
                     .dump()
              << std::endl;
  } else {
    std::printf("%s, period %.4f s, host lease %.3f s\n", modicas_target_name(s.m), modicas_target_period(s.m),
                modicas_target_lease(s.m));
    for (int i = 0; i < modicas_mdl_count(s.m); i++) {
      const modicas_mdl_entry *e = modicas_mdl_at(s.m, i);
      std::printf("0x%04x %-10s %-11s %s%s%s\n", e->id, proto_class_name(e->cls), e->tag, e->typedef_text,
                  e->reply_text[0] ? "  -> " : "", e->reply_text);
    }
  }
  return kExitDone;
}

// GVF from the fields of the target's MDL entry (the fixture's structure
// belongs to the guidance controller; the host only fills it by name).
int do_gvf(const Global &g, const std::string &spec_text, bool wait) {
  json spec = json::object();
  if (!spec_text.empty()) {
    try {
      spec = json::parse(spec_text);
    } catch (const std::exception &ex) {
      throw CLI::ValidationError("--spec", std::string("not JSON: ") + ex.what());
    }
    if (!spec.is_object()) throw CLI::ValidationError("--spec", "expects a JSON object");
  }
  Session s;
  int rc = open_session(g, true, s, "GVF");
  if (rc != MODICAS_OK) return exit_of(rc);
  const modicas_mdl_entry *e = modicas_mdl_find(s.m, "GVF");
  if (!e) {
    report_error(g, MODICAS_E_MDL, "the target does not offer GVF");
    return kExitUsage;
  }
  std::vector<std::vector<double>> store(static_cast<size_t>(e->layout.nfields));
  std::vector<proto_named> vals;
  for (int i = 0; i < e->layout.nfields; i++) {
    const proto_lfield &f = e->layout.f[i];
    auto &v = store[static_cast<size_t>(i)];
    v.assign(f.n, 0.0);
    if (std::string(f.name) == "target_R" && f.n == 9) v = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (spec.contains(f.name)) {
      const json &x = spec[f.name];
      if (x.is_number()) {
        v.assign(f.n, x.get<double>());
      } else if (x.is_array() && x.size() == f.n) {
        for (size_t k = 0; k < f.n; k++) v[k] = x[k].get<double>();
      } else {
        throw CLI::ValidationError("--spec", std::string(f.name) + " takes " + std::to_string(f.n) + " numbers");
      }
    }
    vals.push_back(proto_named{f.name, v.data(), static_cast<int>(v.size()), nullptr});
  }
  for (auto it = spec.begin(); it != spec.end(); ++it)
    if (proto_layout_find(&e->layout, it.key().c_str()) < 0)
      throw CLI::ValidationError("--spec", "'" + it.key() + "' is not a field of the target's GVF");
  modicas_result res;
  std::string err;
  rc = send_on(g, s, "GVF", vals, wait, res, err);
  return report(g, rc, res, err, "GVF", wait);
}

// GVF in the scenario syntax (docs/scenario.md): `modicas gvf cone at=... phi=25`,
// the arguments joined into one line "GVF CLASS KEY=VALUE ..." and parsed by
// proto_text_command (mm, deg), the same parser as scenario files, `modicas
// run` and the console's requests.
int do_gvf_words(const Global &g, const std::vector<std::string> &words, bool wait) {
  std::string line = "GVF";
  for (const auto &w : words) {
    if (w.empty() || w.find_first_of(" \t\r\n#") != std::string::npos)
      throw CLI::ValidationError("gvf", "'" + w + "': one CLASS or KEY=VALUE per argument, without blanks or '#'");
    if (w == "wait" || w == "WAIT") throw CLI::ValidationError("gvf", "to wait for TSK-DONE give --wait");
    line += " " + w;
  }
  if (line.size() >= PROTO_TEXT_LINE_MAX) throw CLI::ValidationError("gvf", "the fixture's arguments are too long");
  proto_command c;
  char perr[256] = "";
  if (proto_text_command(line.c_str(), &c, perr, sizeof perr) != 0) throw CLI::ValidationError("gvf", perr);
  c.wait = wait ? 1 : 0;
  Session s;
  int rc = open_session(g, true, s, "GVF");
  if (rc != MODICAS_OK) return exit_of(rc);
  modicas_result res;
  char e[512] = "";
  rc = modicas_send_command(s.m, &c, wait ? MODICAS_WAIT : 0, timeout_for(g, wait), &res, e, sizeof e);
  const char *tag = res.entry ? res.entry->tag : "GVF";
  return report(g, rc, res, e, tag, wait);
}

proto_named nv(const char *name, const std::vector<double> &v) {
  return proto_named{name, v.data(), static_cast<int>(v.size()), nullptr};
}

std::vector<double> scaled(std::vector<double> v, double k, size_t from = 0, size_t to = SIZE_MAX) {
  for (size_t i = from; i < v.size() && i < to; i++) v[i] *= k;
  return v;
}


// ---- calibrate-tool ---------------------------------------------------------------------------

struct CalibCli {
  CalibrateToolOptions o;
  std::string out, name = "tool";
  bool apply = false;
};

int do_calibrate_tool(const Global &g, CalibCli &c) {
  if (c.name.empty() || c.name.size() > kToolNameMax || c.name.find_first_of(" \t\r\n=;#") != std::string::npos)
    throw CLI::ValidationError("--name", "a word of 1.." + std::to_string(kToolNameMax) +
                                             " characters without blanks, '=', ';' or '#'");
  Session s;
  int rc = open_session(g, true, s);
  if (rc != MODICAS_OK) return exit_of(rc);
  c.o.verbose = c.o.verbose || !g.json;
  CalibrateToolResult r;
  std::string err;
  c.o.name = c.name;
  rc = calibrate_tool(s.m, c.o, &r, &err);
  if (rc != MODICAS_OK) {
    report_error(g, rc, "calibrate-tool: " + err);
    return exit_of(rc);
  }
  if (!c.out.empty()) {
    std::ofstream f(c.out);
    if (!(f << r.record) || !f.flush()) {
      report_error(g, MODICAS_E_USAGE, "calibrate-tool: cannot write " + c.out);
      return kExitUsage;
    }
  }
  if (c.apply) {
    std::vector<double> mass{r.mass}, com{r.com[0], r.com[1], r.com[2]};
    modicas_result res;
    rc = send_on(g, s, "SET_TOOL", {nv("mass", mass), nv("com", com)}, false, res, err);
    if (rc != MODICAS_OK) {
      report_error(g, rc, "calibrate-tool: SET tool: " + (rc == MODICAS_E_REFUSED ? std::string(res.done.reason) : err));
      return exit_of(rc);
    }
  }
  const CalibrateToolResult &q = r;
  std::vector<double> com_mm{r.com[0] * 1e3, r.com[1] * 1e3, r.com[2] * 1e3};
  std::vector<double> bias_f{q.bias[0], q.bias[1], q.bias[2]}, bias_m{q.bias[3], q.bias[4], q.bias[5]};
  std::vector<double> sd_com_mm{q.sd_com[0] * 1e3, q.sd_com[1] * 1e3, q.sd_com[2] * 1e3};
  if (g.json) {
    json j{{"result", "done"},       {"name", c.name},           {"mass_kg", r.mass},
           {"com_mm", com_mm},       {"bias_f_n", bias_f},       {"bias_m_nm", bias_m},
           {"sd_mass_kg", q.sd_mass}, {"sd_com_mm", sd_com_mm},  {"rms_force_n", q.rms_force},
           {"rms_torque_nm", q.rms_torque}, {"samples", q.samples},    {"poses", r.poses},
           {"target_time_s", r.target_time_s}, {"applied", c.apply}};
    if (!c.out.empty()) j["file"] = c.out;
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("tool calibration (Heindl): %d poses, %d samples, %.1f s of target time\n", r.poses, q.samples,
                r.target_time_s);
    std::printf("  mass            %9.5f kg     (1 sigma %.2g kg)\n", r.mass, q.sd_mass);
    std::printf("  centre of mass  %8.3f %8.3f %8.3f mm, flange frame (1 sigma %.2g %.2g %.2g mm)\n", com_mm[0],
                com_mm[1], com_mm[2], sd_com_mm[0], sd_com_mm[1], sd_com_mm[2]);
    std::printf("  sensor bias     F %7.3f %7.3f %7.3f N   M %7.4f %7.4f %7.4f N m\n", bias_f[0], bias_f[1],
                bias_f[2], bias_m[0], bias_m[1], bias_m[2]);
    std::printf("  residual (rms)  %.3f N, %.4f N m per component\n", q.rms_force, q.rms_torque);
    if (!c.out.empty()) std::printf("written to %s ([fts] tool_file = %s for later starts)\n", c.out.c_str(), c.out.c_str());
    if (c.apply) std::printf("applied: SET tool %.5f kg\n", r.mass);
  }
  return kExitDone;
}

// ---- calibrate-nav, register-patient (nav_register.hpp, docs/navigation.md) -------------------

// Puts `section` into FILE (its other sections kept) when --out is given.
bool write_section(const Global &g, const std::string &tag, const std::string &file, const std::string &name,
                   const std::string &section) {
  if (file.empty()) return true;
  std::string text, why;
  if (navreg::read_text_file(file, &text, true, &why) != 0 ||
      navreg::write_text_file(file, navreg::replace_section(text, name, section), &why) != 0) {
    report_error(g, MODICAS_E_USAGE, tag + ": " + why);
    return false;
  }
  return true;
}

json pose_json(const navreg::Pose &T) {
  std::vector<double> R, t;
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) R.push_back(T.R(i, j));
    t.push_back(T.t(i) * 1e3);
  }
  return json{{"R", R}, {"t_mm", t}};
}

struct CalibNavCli {
  CalibrateNavOptions o;
  std::string out;
};

int do_calibrate_nav(const Global &g, CalibNavCli &c) {
  Session s;
  int rc = open_session(g, true, s);
  if (rc != MODICAS_OK) return exit_of(rc);
  c.o.verbose = c.o.verbose || !g.json;
  CalibrateNavResult r;
  std::string err;
  rc = calibrate_nav(s.m, c.o, &r, &err);
  if (rc != MODICAS_OK) {
    report_error(g, rc, "calibrate-nav: " + err);
    return exit_of(rc);
  }
  if (!write_section(g, "calibrate-nav", c.out, "robot", r.section)) return kExitUsage;
  const navreg::RobotRegistration &q = r.reg;
  if (g.json) {
    json j{{"result", "done"},
           {"method", q.method},
           {"T_base_cam", pose_json(q.base_T_cam)},
           {"T_flange_marker", pose_json(q.flange_T_marker)},
           {"poses", q.poses},
           {"planned", r.planned},
           {"skipped", r.skipped},
           {"motions", r.motions},
           {"axis_spread", r.axis_spread},
           {"residual_mm", q.residual_mm},
           {"residual_deg", q.residual_deg},
           {"max_residual_mm", r.fit.max_pos * 1e3},
           {"check_poses", q.check_poses},
           {"check_mm", q.check_mm},
           {"check_deg", q.check_deg},
           {"check_max_mm", r.check.max_pos * 1e3},
           {"cross_check_mm", q.cross_check_mm},
           {"cross_check_deg", q.cross_check_deg},
           {"target_time_s", r.target_time_s}};
    if (!c.out.empty()) j["file"] = c.out;
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("hand-eye calibration (Park-Martin): %d poses solved, %d held out, %d skipped of %d, %.1f s\n",
                q.poses, q.check_poses, r.skipped, r.planned, r.target_time_s);
    std::printf("  T_flange_marker  t = %8.3f %8.3f %8.3f mm\n", q.flange_T_marker.t.x() * 1e3,
                q.flange_T_marker.t.y() * 1e3, q.flange_T_marker.t.z() * 1e3);
    std::printf("  T_base_cam       t = %8.3f %8.3f %8.3f mm\n", q.base_T_cam.t.x() * 1e3, q.base_T_cam.t.y() * 1e3,
                q.base_T_cam.t.z() * 1e3);
    std::printf("  residual (rms)   %.3f mm, %.3f deg (max %.3f mm)\n", q.residual_mm, q.residual_deg,
                r.fit.max_pos * 1e3);
    std::printf("  held-out check   %.3f mm, %.3f deg (max %.3f mm)\n", q.check_mm, q.check_deg, r.check.max_pos * 1e3);
    std::printf("  Tsai-Lenz vs Park-Martin (X): %.3f mm, %.4f deg\n", q.cross_check_mm, q.cross_check_deg);
    if (!c.out.empty()) std::printf("written to %s ([nav] registration = %s)\n", c.out.c_str(), c.out.c_str());
  }
  return kExitDone;
}

struct RegPatientCli {
  RegisterPatientOptions o;
  std::string out;
  std::vector<double> tip_mm;
};

int do_register_patient(const Global &g, RegPatientCli &c) {
  if (!c.tip_mm.empty()) c.o.tip_offset = Eigen::Vector3d(c.tip_mm[0], c.tip_mm[1], c.tip_mm[2]) * 1e-3;
  {
    std::vector<Fiducial> f;
    std::string why;
    if (read_points_file(c.o.points_file, &f, &why) != 0) {
      report_error(g, MODICAS_E_USAGE, "register-patient: " + why);
      return kExitUsage;
    }
  }
  Session s;
  int rc = open_session(g, true, s);
  if (rc != MODICAS_OK) return exit_of(rc);
  c.o.verbose = c.o.verbose || !g.json;
  c.o.in = &std::cin;
  RegisterPatientResult r;
  std::string err;
  rc = register_patient(s.m, c.o, &r, &err);
  if (rc != MODICAS_OK) {
    report_error(g, rc, "register-patient: " + err);
    return exit_of(rc);
  }
  if (!write_section(g, "register-patient", c.out, "patient", r.section)) return kExitUsage;
  const navreg::PatientRegistration &q = r.reg;
  if (g.json) {
    json fid = json::array();
    for (size_t i = 0; i < r.names.size(); i++)
      fid.push_back(json{{"name", r.names[i]},
                         {"residual_mm", r.residual_mm[i]},
                         {"leave_one_out_mm", std::isnan(r.loo_mm[i]) ? json(nullptr) : json(r.loo_mm[i])}});
    json j{{"result", "done"},       {"method", q.method},           {"T_marker_image", pose_json(q.marker_T_image)},
           {"fiducials", q.fiducials}, {"fre_mm", q.fre_mm},         {"max_mm", q.max_mm},
           {"per_fiducial", fid},    {"horn_diff_mm", r.horn_diff_mm}, {"horn_diff_deg", r.horn_diff_deg}};
    if (!c.out.empty()) j["file"] = c.out;
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("paired-point registration (Arun): %d fiducials, FRE %.3f mm (max %.3f mm)\n", q.fiducials, q.fre_mm,
                q.max_mm);
    for (size_t i = 0; i < r.names.size(); i++)
      std::printf("  %-12s residual %.3f mm, left out %.3f mm\n", r.names[i].c_str(), r.residual_mm[i], r.loo_mm[i]);
    std::printf("  T_marker_image   t = %8.3f %8.3f %8.3f mm\n", q.marker_T_image.t.x() * 1e3,
                q.marker_T_image.t.y() * 1e3, q.marker_T_image.t.z() * 1e3);
    if (!c.out.empty()) std::printf("written to %s ([nav] registration = %s)\n", c.out.c_str(), c.out.c_str());
  }
  return kExitDone;
}
}  // namespace

int main(int argc, char **argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  Global g;
  CLI::App app{"modicas - commands to modicasd over DDS (units: mm, deg; docs/protocol.md)\n"
               "Exit codes: 0 done, 1 refused (CMD-FAIL) or task failed, 2 usage or not offered by the\n"
               "target's MDL, 3 no target or timeout."};
  app.require_subcommand(1);
  app.fallthrough();
  app.add_option("--domain", g.domain, "DDS domain id (default 0)")->check(CLI::Range(0, 230));
  app.add_option("--partition", g.partition, "DDS partition (default modicas)");
  app.add_option("--host-id", g.host_id,
                 "this host's identity (default: $MODICAS_HOST_ID, else a hash of uid@hostname)")
      ->check(CLI::Range(1u, 0xffffffffu));
  app.add_option("--lease", g.lease, "liveliness lease to offer [s] (default: the target's)")
      ->check(CLI::Range(0.001, 3600.0));
  app.add_option("--timeout", g.timeout, "for the acknowledgements [s] (default 5; with --wait 300)")
      ->check(CLI::Range(0.001, 1e6));
  app.add_option("--connect-timeout", g.connect_timeout, "for the target's MDL and the match [s] (default 5)")
      ->check(CLI::Range(0.001, 1e6));
  app.add_option("--security", g.security,
                 "DDS Security with this keystore directory (docs/security.md); the host id is then "
                 "the certificate's")
      ->envname("MODICAS_SECURITY");
  app.add_flag("--json", g.json, "print results as JSON");
  app.add_flag("-v,--verbose", g.verbose, "say what was done");

  std::function<int()> action;
  bool wait = false;
  auto add_wait = [&](CLI::App *c) { c->add_flag("--wait", wait, "wait until done (TSK-DONE)"); };
  auto plain = [&](const char *name, const char *tag, const char *help) {
    auto *c = app.add_subcommand(name, help);
    c->callback([&, tag] { action = [&, tag] { return send_named(g, tag, {}, false); }; });
    return c;
  };

  // init
  std::string init_tcp, init_com, init_loops;
  double init_mass = NAN;
  auto *c_init = app.add_subcommand("init", "INIT: take the target (this host becomes its owner)");
  c_init->add_option("--tcp", init_tcp, "TCP in the flange frame: X,Y,Z,ROLL,PITCH,YAW [mm, deg]");
  c_init->add_option("--mass", init_mass, "tool mass [kg]")->check(CLI::Range(0.0, 20.0));
  c_init->add_option("--com", init_com, "tool centre of mass in the flange frame: X,Y,Z [mm]");
  c_init->add_option("--loops", init_loops, "task loops: a list of rob,fts,nav");
  c_init->callback([&] {
    action = [&] {
      if (init_tcp.empty() && init_com.empty() && init_loops.empty() && std::isnan(init_mass))
        return send_named(g, "INIT", {}, false);
      std::vector<double> loops{init_loops.empty() ? 0.0 : static_cast<double>(loops_mask(init_loops))};
      std::vector<double> tp(3, NAN), tr(3, NAN), mass{init_mass}, com(3, NAN);
      if (!init_tcp.empty()) {
        auto v = list_or_one(init_tcp, 6, "--tcp");
        for (int i = 0; i < 3; i++) {
          tp[static_cast<size_t>(i)] = v[static_cast<size_t>(i)] * 1e-3;
          tr[static_cast<size_t>(i)] = v[static_cast<size_t>(i + 3)] * kDeg;
        }
      }
      if (!init_com.empty()) com = scaled(list_or_one(init_com, 3, "--com"), 1e-3);
      return send_named(g, "INIT_CFG",
                        {nv("loops", loops), nv("tcp_p", tp), nv("tcp_rpy", tr), nv("mass", mass), nv("com", com)},
                        false);
    };
  });

  // start
  std::string start_loops;
  auto *c_start = app.add_subcommand("start", "START: enter RUNNING (optionally with these task loops)");
  c_start->add_option("--loops", start_loops, "task loops: a list of rob,fts,nav");
  c_start->callback([&] {
    action = [&] {
      if (start_loops.empty()) return send_named(g, "START", {}, false);
      std::vector<double> loops{static_cast<double>(loops_mask(start_loops))};
      return send_named(g, "START_CFG", {nv("loops", loops)}, false);
    };
  });

  plain("stop", "STOP", "STOP: leave RUNNING for WAIT (motion ramps, brakes on)");
  plain("exit", "EXIT", "EXIT: finish everything and terminate the target");
  plain("abort", "ABORT", "ABORT: cancel the running operation (ramp to zero, hold)");
  plain("reset", "RESET", "RESET: clear a latched fault (in WAIT)");

  // unlock
  std::vector<std::string> unlock_args;
  auto *c_unlock = app.add_subcommand("unlock", "UNLOCK: release all brakes; 'lock' applies them; or J1..J6 (1/0)");
  c_unlock->add_option("ARGS", unlock_args, "nothing (release all), lock, or six values 1 release / 0 apply");
  c_unlock->callback([&] {
    action = [&] {
      std::vector<double> rel(6, 1.0);
      if (unlock_args.size() == 1 && unlock_args[0] == "lock") {
        rel.assign(6, 0.0);
      } else if (unlock_args.size() == 6) {
        for (size_t i = 0; i < 6; i++) {
          if (unlock_args[i] != "0" && unlock_args[i] != "1")
            throw CLI::ValidationError("unlock", "per-joint values are 0 (apply) or 1 (release)");
          rel[i] = unlock_args[i] == "1" ? 1.0 : 0.0;
        }
      } else if (!unlock_args.empty()) {
        throw CLI::ValidationError("unlock", "expected nothing, 'lock', or six values 0/1");
      }
      return send_named(g, "UNLOCK", {nv("release", rel)}, false);
    };
  });

  // get
  std::string get_var;
  auto *c_get = app.add_subcommand("get", "GET: read joints | tcp | state | wrench | timing");
  c_get->add_option("VAR", get_var, "joints, tcp, state, wrench or timing")->required();
  c_get->callback([&] { action = [&] { return do_get(g, get_var); }; });

  // set
  std::string set_var;
  std::vector<std::string> set_args;
  auto *c_set = app.add_subcommand("set", "SET: ik dls|adjoint | tcp X Y Z ROLL PITCH YAW [mm, deg] | "
                                          "tool MASS_KG COMX COMY COMZ [mm] |\n"
                                          "hand off|wrench FX FY FZ MX MY MZ [N, N m, base frame]|switch 0|1 "
                                          "(the simulated surgeon; a simulated plant only) |\n"
                                          "patient still|breathe [A_MM [F_HZ]]|drift VX VY VZ [mm/s]|shift DX DY DZ "
                                          "[mm]|pose X Y Z R P Y [mm, deg] | pointer X Y Z R P Y [mm, deg] "
                                          "(mujoco only)");
  c_set->add_option("VAR", set_var, "ik, tcp, tool, hand, patient or pointer")->required();
  c_set->add_option("VALUES", set_args, "the values");
  c_set->callback([&] {
    action = [&] {
      if (set_var == "ik") {
        if (set_args.size() != 1 || (set_args[0] != "dls" && set_args[0] != "adjoint"))
          throw CLI::ValidationError("set ik", "expected dls or adjoint");
        std::vector<double> ik{set_args[0] == "adjoint" ? 1.0 : 0.0};
        return send_named(g, "SET_IK", {nv("ik", ik)}, false);
      }
      if (set_var == "tcp") {
        auto v = numbers(set_args, 6, "set tcp");
        std::vector<double> p{v[0] * 1e-3, v[1] * 1e-3, v[2] * 1e-3}, r{v[3] * kDeg, v[4] * kDeg, v[5] * kDeg};
        return send_named(g, "SET_TCP", {nv("p", p), nv("rpy", r)}, false);
      }
      if (set_var == "tool") {
        auto v = numbers(set_args, 4, "set tool");
        std::vector<double> mass{v[0]}, com{v[1] * 1e-3, v[2] * 1e-3, v[3] * 1e-3};
        return send_named(g, "SET_TOOL", {nv("mass", mass), nv("com", com)}, false);
      }
      if (set_var == "hand") {
        // the simulated surgeon (a simulated plant only): the syntax of a scenario HAND line
        std::string line = "SET hand";
        for (const auto &a : set_args) line += " " + a;
        proto_command c;
        char e[256] = "";
        if (proto_text_command(line.c_str(), &c, e, sizeof e) != 0) throw CLI::ValidationError("set hand", e);
        std::vector<double> mode{c.u.set.v[0]}, f{c.u.set.v[1], c.u.set.v[2], c.u.set.v[3]},
            m{c.u.set.v[4], c.u.set.v[5], c.u.set.v[6]}, sw{c.u.set.v[7]};
        return send_named(g, "SET_HAND", {nv("mode", mode), nv("f", f), nv("m", m), nv("switches", sw)}, false);
      }
      if (set_var == "patient" || set_var == "pointer") {
        // the simulated patient / pointer (mujoco only): the syntax of a scenario PATIENT / POINTER line
        std::string line = "SET " + set_var;
        for (const auto &a : set_args) line += " " + a;
        proto_command c;
        char e[256] = "";
        if (proto_text_command(line.c_str(), &c, e, sizeof e) != 0) throw CLI::ValidationError("set " + set_var, e);
        const double *v = c.u.set.v;
        if (set_var == "patient")
          return send_named(g, "SET_PATIENT", {nv("op", {v[0]}), nv("v", {v[1], v[2], v[3], v[4], v[5], v[6]})},
                            false);
        return send_named(g, "SET_POINTER", {nv("p", {v[0], v[1], v[2]}), nv("rpy", {v[3], v[4], v[5]})}, false);
      }
      throw CLI::ValidationError("set", "VAR is ik, tcp, tool, hand, patient or pointer");
    };
  });

  // calibrate-tool
  CalibCli calib;
  auto *c_cal = app.add_subcommand(
      "calibrate-tool",
      "the tool calibration (Heindl, thesis 5.1): INIT/START/UNLOCK as needed, then 12 wrist poses around\n"
      "home (slow PTPs), the sensor averaged at each; prints mass, centre of mass [mm], bias, residuals.\n"
      "Nobody may touch the handle meanwhile.");
  c_cal->add_option("--config", calib.o.config, "the configuration file modicasd runs with (sensor frame, limits)")
      ->check(CLI::ExistingFile);
  c_cal->add_option("--out", calib.out, "write the per-tool file ([fts] tool_file) here");
  c_cal->add_option("--name", calib.name, "the tool's name in the file (default tool)");
  c_cal->add_flag("--apply", calib.apply, "SET tool with the estimate at once");
  c_cal->add_option("--home", calib.o.home_deg, "move here first and turn the wrist around it [deg] (default: where "
                                                "the arm stands)")
      ->expected(6);
  c_cal->add_option("--settle", calib.o.settle_s, "wait after each move [s] (default 0.5)")->check(CLI::Range(0.0, 60.0));
  c_cal->add_option("--collect", calib.o.collect_s, "averaging per pose [s] (default 1)")->check(CLI::Range(0.01, 600.0));
  c_cal->add_option("--vmax", calib.o.vmax_deg_s, "PTP joint speed [deg/s] (default 20)")->check(CLI::Range(0.1, 90.0));
  c_cal->add_option("--amax", calib.o.amax_deg_s2, "PTP joint acceleration [deg/s^2] (default 40)")
      ->check(CLI::Range(0.1, 500.0));
  c_cal->callback([&] { action = [&] { return do_calibrate_tool(g, calib); }; });

  // calibrate-nav
  CalibNavCli cnav;
  auto *c_cnav = app.add_subcommand(
      "calibrate-nav",
      "the robot-to-camera registration (hand-eye AX = XB, Park-Martin; docs/navigation.md): INIT/START/UNLOCK\n"
      "as needed, slow PTPs through N poses around home with the robot's RB in view, the camera averaged at\n"
      "each; solves on N-K poses, checks on K held out; prints T_flange_marker, T_base_cam and the residuals.");
  c_cnav->add_option("--poses", cnav.o.poses, "poses in all (default 15)")->check(CLI::Range(4, 200));
  c_cnav->add_option("--check", cnav.o.check, "of them held out for the check (default 3)")->check(CLI::Range(1, 100));
  c_cnav->add_option("--out", cnav.out, "write the [robot] section into this registration file (others kept)");
  c_cnav->add_option("--config", cnav.o.config, "the configuration file modicasd runs with (joint limits)")
      ->check(CLI::ExistingFile);
  c_cnav->add_option("--home", cnav.o.home_deg, "move here first [deg] (default: where the arm stands)")->expected(6);
  c_cnav->add_option("--settle", cnav.o.settle_s, "wait after each move [s] (default 0.5)")->check(CLI::Range(0.0, 60.0));
  c_cnav->add_option("--frames", cnav.o.frames, "camera frames averaged per pose (default 30)")
      ->check(CLI::Range(1, 6000));
  c_cnav->add_option("--vmax", cnav.o.vmax_deg_s, "PTP joint speed [deg/s] (default 20)")->check(CLI::Range(0.1, 90.0));
  c_cnav->add_option("--amax", cnav.o.amax_deg_s2, "PTP joint acceleration [deg/s^2] (default 40)")
      ->check(CLI::Range(0.1, 500.0));
  c_cnav->callback([&] { action = [&] { return do_calibrate_nav(g, cnav); }; });

  // register-patient
  RegPatientCli rpat;
  auto *c_rpat = app.add_subcommand(
      "register-patient",
      "the patient registration (paired points, Arun; docs/navigation.md): for each fiducial of POINTS_FILE\n"
      "(lines NAME X Y Z, mm, image frame) touch it with the pointer and press Enter; the tip is read in the\n"
      "patient RB's frame; prints the FRE and each fiducial's residual and leave-one-out error.");
  c_rpat->add_option("POINTS_FILE", rpat.o.points_file, "the fiducials' planning coordinates")
      ->required()
      ->check(CLI::ExistingFile);
  c_rpat->add_option("--out", rpat.out, "write the [patient] section into this registration file (others kept)");
  c_rpat->add_flag("--sim-touch", rpat.o.sim_touch,
                   "simulated plant only: SET pointer puts the pointer's tip on each fiducial's world position "
                   "(the '@ WX WY WZ' of its line) instead of waiting for Enter");
  c_rpat->add_option("--tip", rpat.tip_mm, "the pointer's tip in its reported frame [mm] (default 0 0 0)")
      ->expected(3);
  c_rpat->add_option("--frames", rpat.o.frames, "camera frames averaged per fiducial (default 30)")
      ->check(CLI::Range(1, 6000));
  c_rpat->callback([&] { action = [&] { return do_register_patient(g, rpat); }; });

  // jvel / cvel
  std::vector<std::string> vel_args;
  double vel_for = 0, vel_rate = 50;
  std::string cvel_frame = "base";
  auto *c_jvel = app.add_subcommand("jvel", "JVEL: joint velocities QD1..QD6 [deg/s]");
  c_jvel->add_option("QD", vel_args, "six joint velocities [deg/s]")->required();
  c_jvel->add_option("--for", vel_for, "keep sending the set point for S seconds, then zero [s]")
      ->check(CLI::Range(0.0, 1e6));
  c_jvel->add_option("--rate", vel_rate, "set points per second while --for runs (default 50)")
      ->check(CLI::Range(1.0, 1000.0));
  c_jvel->callback([&] {
    action = [&] {
      auto qd = scaled(numbers(vel_args, 6, "jvel"), kDeg);
      std::vector<double> zero(6, 0.0);
      return stream(g, "JVEL", {nv("qd", qd)}, {nv("qd", zero)}, vel_for, vel_rate);
    };
  });
  auto *c_cvel = app.add_subcommand("cvel", "CVEL: TCP velocity VX VY VZ [mm/s] WX WY WZ [deg/s]");
  c_cvel->add_option("TWIST", vel_args, "VX VY VZ [mm/s] WX WY WZ [deg/s]")->required();
  c_cvel->add_option("--frame", cvel_frame, "base or tcp (default base)")->check(CLI::IsMember({"base", "tcp"}));
  c_cvel->add_option("--for", vel_for, "keep sending the set point for S seconds, then zero [s]")
      ->check(CLI::Range(0.0, 1e6));
  c_cvel->add_option("--rate", vel_rate, "set points per second while --for runs (default 50)")
      ->check(CLI::Range(1.0, 1000.0));
  std::vector<double> cv_v, cv_w, cv_frame, cv_zero3(3, 0.0);
  c_cvel->callback([&] {
    action = [&] {
      auto t = numbers(vel_args, 6, "cvel");
      cv_v = {t[0] * 1e-3, t[1] * 1e-3, t[2] * 1e-3};
      cv_w = {t[3] * kDeg, t[4] * kDeg, t[5] * kDeg};
      cv_frame = {cvel_frame == "tcp" ? 1.0 : 0.0};
      return stream(g, "CVEL", {nv("v", cv_v), nv("w", cv_w), nv("frame", cv_frame)},
                    {nv("v", cv_zero3), nv("w", cv_zero3), nv("frame", cv_frame)}, vel_for, vel_rate);
    };
  });

  // ptp
  std::vector<std::string> ptp_args;
  std::string ptp_vmax, ptp_amax;
  auto *c_ptp = app.add_subcommand("ptp", "PTP: joint point-to-point to Q1..Q6 [deg]");
  c_ptp->add_option("Q", ptp_args, "six joint angles [deg]")->required();
  c_ptp->add_option("--vmax", ptp_vmax, "joint speed limit [deg/s]: one value or six, comma-separated");
  c_ptp->add_option("--amax", ptp_amax, "joint acceleration limit [deg/s^2]: one value or six");
  add_wait(c_ptp);
  c_ptp->callback([&] {
    action = [&] {
      auto q = scaled(numbers(ptp_args, 6, "ptp"), kDeg);
      if (ptp_vmax.empty() != ptp_amax.empty())
        throw CLI::ValidationError("ptp", "give both --vmax and --amax, or neither");
      if (ptp_vmax.empty()) return send_named(g, "PTP_Q", {nv("q", q)}, wait);
      auto vm = scaled(list_or_one(ptp_vmax, 6, "--vmax"), kDeg);
      auto am = scaled(list_or_one(ptp_amax, 6, "--amax"), kDeg);
      return send_named(g, "PTP_QVA", {nv("q", q), nv("vmax", vm), nv("amax", am)}, wait);
    };
  });

  // lin
  std::vector<std::string> lin_args;
  bool lin_matrix = false;
  auto *c_lin = app.add_subcommand("lin", "LIN: straight line to X Y Z [mm] ROLL PITCH YAW [deg], base frame");
  c_lin->add_option("POSE", lin_args, "X Y Z ROLL PITCH YAW; with --matrix X Y Z R11 .. R33")->required();
  c_lin->add_flag("--matrix", lin_matrix, "the orientation as a rotation matrix (row-major), not rpy");
  add_wait(c_lin);
  c_lin->callback([&] {
    action = [&] {
      auto v = numbers(lin_args, lin_matrix ? 12 : 6, "lin");
      std::vector<double> p{v[0] * 1e-3, v[1] * 1e-3, v[2] * 1e-3};
      if (lin_matrix) {
        std::vector<double> R(v.begin() + 3, v.end());
        return send_named(g, "LIN_R", {nv("p", p), nv("R", R)}, wait);
      }
      std::vector<double> rpy{v[3] * kDeg, v[4] * kDeg, v[5] * kDeg};
      return send_named(g, "LIN_RPY", {nv("p", p), nv("rpy", rpy)}, wait);
    };
  });

  // gvf / trk
  std::string gvf_spec;
  std::vector<std::string> gvf_words;
  auto *c_gvf = app.add_subcommand(
      "gvf", "GVF: a guidance virtual fixture (thesis 5.8), in the scenario syntax of docs/scenario.md:\n"
             "  modicas gvf cone at=620,0,330,180,0,-90 l=0,0,-1 phi=25 muv=2 [--wait]   (mm, deg)\n"
             "or with --spec its fields by name as the target's MDL has them (`modicas mdl`;\n"
             "SI units; unset fields 0, target_R identity)");
  c_gvf->add_option("CLASS_AND_KEYS", gvf_words,
                    "CLASS (target, axis, rotaxis, plane, square, rot2, tube, cone, spline, free), then KEY=VALUE ...");
  c_gvf->add_option("--spec", gvf_spec, "a JSON object, e.g. '{\"trans\":2,\"l\":[1,0,0,0,0,0]}'");
  add_wait(c_gvf);
  c_gvf->callback([&] {
    action = [&] {
      if (!gvf_words.empty() && !gvf_spec.empty())
        throw CLI::ValidationError("gvf", "give CLASS KEY=VALUE ... or --spec, not both");
      if (!gvf_words.empty()) return do_gvf_words(g, gvf_words, wait);
      return do_gvf(g, gvf_spec, wait);
    };
  });
  std::string trk_word;
  auto *c_trk = app.add_subcommand(
      "trk", "TRK: patient tracking, keep the tool-patient relation (docs/controllers.md);\n"
             "  modicas trk [--wait]   start (--wait: until it ends: STOP, ABORT, a stop of its own)\n"
             "  modicas trk stop       end it: ABORT (the arm ramps to zero and holds)");
  c_trk->add_option("WHAT", trk_word, "stop: end the tracking")->check(CLI::IsMember({"stop"}));
  add_wait(c_trk);
  c_trk->callback([&] {
    action = [&] {
      if (trk_word == "stop") return send_named(g, "ABORT", {}, wait);
      return send_named(g, "TRK", {}, wait);
    };
  });

  // monitor / record / run / mdl
  double mon_rate = 10, mon_duration = 0;
  long mon_count = 0;
  auto *c_mon = app.add_subcommand("monitor", "a live status line: state, sub-state, joints, TCP, wrench, faults");
  c_mon->add_option("--rate", mon_rate, "lines per second (default 10)")->check(CLI::Range(0.1, 1000.0));
  c_mon->add_option("--count", mon_count, "stop after N lines")->check(CLI::Range(0L, 1000000000L));
  c_mon->add_option("--duration", mon_duration, "stop after S seconds")->check(CLI::Range(0.0, 1e9));
  c_mon->callback([&] { action = [&] { return do_monitor(g, mon_rate, mon_count, mon_duration); }; });

  std::string rec_out;
  double rec_duration = 0;
  long rec_count = 0;
  bool rec_best_effort = false;
  std::string rec_nav;
  auto *c_rec = app.add_subcommand("record", "record telemetry to CSV (one row per TCL-ROB packet, SI units)");
  c_rec->add_option("--out", rec_out, "the CSV file")->required();
  c_rec->add_option("--duration", rec_duration, "stop after S seconds (default: at Ctrl-C)")->check(CLI::Range(0.0, 1e9));
  c_rec->add_option("--count", rec_count, "stop after N rows")->check(CLI::Range(0L, 1000000000L));
  c_rec->add_flag("--best-effort", rec_best_effort, "best-effort instead of reliable delivery");
  c_rec->add_option("--nav", rec_nav,
                    "also record TEL_NAV (one row per camera frame: every field of the MDL's TEL_NAV, arrays as "
                    "NAME_0.., SI units, camera frame) to this CSV file");
  c_rec->callback(
      [&] { action = [&] { return do_record(g, rec_out, rec_duration, rec_count, rec_best_effort, rec_nav); }; });

  std::string run_file;
  auto *c_run = app.add_subcommand("run", "run a script: one command per line in scenario syntax without WHEN\n"
                                          "(docs/scenario.md; 'wait' waits for TSK-DONE), or 'sleep SECONDS'");
  c_run->add_option("FILE", run_file, "the script")->required();
  c_run->callback([&] { action = [&] { return do_run(g, run_file); }; });

  auto *c_mdl = app.add_subcommand("mdl", "print the target's Meta Data List (command instances and types)");
  c_mdl->callback([&] { action = [&] { return do_mdl(g); }; });

  try {
    app.parse(argc, argv);
    return action ? action() : kExitUsage;
  } catch (const CLI::CallForHelp &e) {
    return app.exit(e) == 0 ? kExitDone : kExitUsage;
  } catch (const CLI::CallForAllHelp &e) {
    return app.exit(e) == 0 ? kExitDone : kExitUsage;
  } catch (const CLI::ParseError &e) {
    app.exit(e);
    return kExitUsage;
  }
}
