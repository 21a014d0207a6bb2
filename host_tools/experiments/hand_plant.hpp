// hand_plant.hpp - the hand of hand_model.hpp on modicasd's real path in
// process (the MuJoCo plant, the command parser, the sim-clock executive):
// the configuration of such a run, its start-up, one cycle of the hand from
// the latest telemetry sample, and the EXIT that ends the run after the hand
// let go. `make experiments` (modicas_experiments.cpp) and
// tests/unit/test_escape.cpp drive their hands with it.
#pragma once

#include <Eigen/Dense>
#include <cstring>
#include <string>

#include "hand_model.hpp"

extern "C" {
#include "comm/cpm.h"
#include "core/config.h"
#include "core/runtime.h"
#include "core/scenario.h"
#include "core/telemetry.h"
}

namespace modicas_exp {

// A run's configuration: the MuJoCo plant at rate [Hz], the arm at q0 [rad],
// the TCP (x y z [m], roll pitch yaw [rad], flange frame), the FT sensor's
// noise of HandConst, a fixed seed.
inline modicas_config hand_run_config(double rate, const double q0[6], const double tcp[6]) {
  modicas_config cfg;
  config_defaults(&cfg);
  std::strncpy(cfg.hal, "mujoco", sizeof(cfg.hal) - 1);
  cfg.rate_hz = rate;
  std::memcpy(cfg.q0, q0, sizeof cfg.q0);
  std::memcpy(cfg.tcp, tcp, sizeof cfg.tcp);
  cfg.fts_noise_sigma = HandConst::sensor_noise;
  cfg.seed = 20240601;
  return cfg;
}

// Checks cfg, parses the scenario text (named name, for its messages) into
// sc and opens rt with cfg: "" or what failed ("config: ...", "scenario: ...",
// "runtime: ...").
inline std::string hand_run_open(modicas_runtime *rt, scenario *sc, const modicas_config &cfg,
                                 const char *text, const char *name) {
  char err[512];
  if (config_validate(&cfg, err, sizeof err) != 0) return std::string("config: ") + err;
  if (scenario_parse(sc, text, name, err, sizeof err) != 0) return std::string("scenario: ") + err;
  if (runtime_open(rt, &cfg, err, sizeof err) != 0) return std::string("runtime: ") + err;
  return "";
}

// One cycle of the hand at t [s] (control period dt [s]) from the TCP pose of
// the telemetry sample s: its wrench at the TCP, base frame, into w; false
// once the hand is done (Hand::step).
inline bool hand_step_sample(Hand &hand, double t, double dt, const telemetry_sample &s, double w[6]) {
  Eigen::Vector3d p(s.tcp_p[0], s.tcp_p[1], s.tcp_p[2]);
  Eigen::Quaterniond q(s.tcp_q[0], s.tcp_q[1], s.tcp_q[2], s.tcp_q[3]);
  bool pressed = true;
  return hand.step(t, dt, p, q.normalized().toRotationMatrix(), w, &pressed);
}

// EXIT through the command parser, as a host sends it (seq 9999, host 1):
// how a run ends once the hand has let go.
inline void hand_run_exit(cpm *parser) {
  command c;
  char err[256];
  if (scenario_parse_command("EXIT", &c, err, sizeof err) == 0) {
    c.seq = 9999;
    c.host = 1;
    ack fail;
    cpm_handle(parser, &c, &fail);
  }
}

}  // namespace modicas_exp
