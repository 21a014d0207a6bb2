// runtime_harness.hpp - runs modicasd's real path in-process for tests:
// configuration, HAL by name, the command parser, the scenario feeder and
// the sim-clock executive, collecting every acknowledgement and telemetry
// sample.
#pragma once

#include <array>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

extern "C" {
#include "comm/cpm.h"
#include "core/config.h"
#include "core/executive.h"
#include "core/runtime.h"
#include "core/scenario.h"
}

namespace modicas_test {

struct RunResult {
  int rc = -99;                          // executive_run's result
  std::string error;                     // start-up error, if any
  std::vector<telemetry_sample> tel;
  std::vector<ack> acks;
  sys_state final_state = SYS_INIT;
  uint32_t faults = 0;
  std::string fault_reason;

  // The acks of one sequence number.
  std::vector<ack> of(uint32_t seq) const {
    std::vector<ack> r;
    for (const auto &a : acks)
      if (a.seq == seq) r.push_back(a);
    return r;
  }
  bool has(uint32_t seq, ack_kind k, cmd_error code = ERR_NONE) const {
    for (const auto &a : acks)
      if (a.seq == seq && a.kind == k && a.code == code) return true;
    return false;
  }
  const ack *find(uint32_t seq, ack_kind k) const {
    for (const auto &a : acks)
      if (a.seq == seq && a.kind == k) return &a;
    return nullptr;
  }
};

inline RunResult runScenario(const std::string &hal, const std::string &text,
                             const std::function<void(modicas_config &)> &mod = {},
                             double max_time = 0.0,
                             const std::function<void(modicas_runtime &)> &after_open = {}) {
  static std::unique_ptr<modicas_runtime> rt(new modicas_runtime);
  static std::unique_ptr<scenario> sc(new scenario);
  RunResult res;
  modicas_config cfg;
  config_defaults(&cfg);
  std::strncpy(cfg.hal, hal.c_str(), sizeof(cfg.hal) - 1);
  if (mod) mod(cfg);
  char err[512];
  if (config_validate(&cfg, err, sizeof err) != 0) {
    res.error = err;
    return res;
  }
  if (scenario_parse(sc.get(), text.c_str(), "test", err, sizeof err) != 0) {
    res.error = err;
    return res;
  }
  if (runtime_open(rt.get(), &cfg, err, sizeof err) != 0) {
    res.error = err;
    return res;
  }
  if (after_open) after_open(*rt);
  cpm parser;
  cpm_init(&parser, rt.get());
  exec_options eo{};
  eo.max_time = max_time > 0 ? max_time : 60.0;
  eo.no_mlock = 1;  // a --clock realtime run must not lock the test program's memory
  eo.user = &res;
  eo.on_ack = [](void *u, const ack *a) { static_cast<RunResult *>(u)->acks.push_back(*a); };
  eo.on_sample = [](void *u, const telemetry_sample *s) {
    static_cast<RunResult *>(u)->tel.push_back(*s);
  };
  exec_stats *st = new exec_stats;
  res.rc = executive_run(rt.get(), &parser, sc.get(), &eo, st);
  delete st;
  res.final_state = rt->state;
  res.faults = rt->faults;
  res.fault_reason = rt->fault_reason;
  return res;
}

// A hand does not apply 50 N in a millisecond: scenario lines that ramp the
// wrench from f0 to f1 over [t0, t1] [s] in 30 steps.
inline std::string hand_ramp(double t0, double t1, const std::array<double, 6> &f0,
                             const std::array<double, 6> &f1) {
  std::string out;
  char line[200];
  for (int k = 1; k <= 30; k++) {
    double a = k / 30.0, t = t0 + (t1 - t0) * a;
    std::array<double, 6> f{};
    for (int i = 0; i < 6; i++) f[i] = f0[i] + (f1[i] - f0[i]) * a;
    std::snprintf(line, sizeof line, "t=%.4f HAND wrench %.3f %.3f %.3f %.3f %.3f %.3f\n", t, f[0],
                  f[1], f[2], f[3], f[4], f[5]);
    out += line;
  }
  return out;
}

}  // namespace modicas_test
