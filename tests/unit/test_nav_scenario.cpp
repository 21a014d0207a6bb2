// test_nav_scenario.cpp - the text forms of the simulated patient and pointer
// (proto/proto_text.c: SET patient / SET pointer, scenario PATIENT / POINTER,
// FAULT nav-occlude; docs/scenario.md) and a scenario run on the mujoco
// plant whose PATIENT and POINTER lines reach the plant through the cycle
// (the camera's frames in the telemetry samples show them).
//
// Oracles: the documented units (mm, mm/s, deg at the edge; SI inside)
// worked out by hand; the plant's frames against the line's displacement.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

extern "C" {
#include "comm/cpm.h"
#include "core/config.h"
#include "core/executive.h"
#include "core/runtime.h"
#include "core/scenario.h"
#include "proto_text.h"
#include "proto.h"
#include "proto_wire.h"
}

namespace {

proto_command parse(const char *line) {
  proto_command c;
  char err[256] = "";
  EXPECT_EQ(proto_text_command(line, &c, err, sizeof err), 0) << line << ": " << err;
  return c;
}

bool refused(const char *line) {
  proto_command c;
  char err[256] = "";
  return proto_text_command(line, &c, err, sizeof err) != 0 && err[0] != '\0';
}

}  // namespace

TEST(NavText, SetPatientWordsInMillimetresAndDegreesGiveSi) {
  proto_command c = parse("SET patient breathe");
  EXPECT_EQ(c.kind, PROTO_CMD_SET);
  EXPECT_EQ(c.u.set.var, PROTO_VAR_PATIENT);
  EXPECT_EQ(c.instance, PROTO_VAR_PATIENT);
  EXPECT_EQ(c.u.set.v[0], 1.0);
  EXPECT_DOUBLE_EQ(c.u.set.v[1], 0.005) << "default 5 mm";
  EXPECT_DOUBLE_EQ(c.u.set.v[2], 0.2) << "default 0.2 Hz";
  c = parse("SET patient breathe 3");
  EXPECT_DOUBLE_EQ(c.u.set.v[1], 0.003);
  EXPECT_DOUBLE_EQ(c.u.set.v[2], 0.2);
  c = parse("SET patient breathe 2.5 0.3");
  EXPECT_DOUBLE_EQ(c.u.set.v[1], 0.0025);
  EXPECT_DOUBLE_EQ(c.u.set.v[2], 0.3);
  c = parse("SET patient drift 1 -2 0.5");
  EXPECT_EQ(c.u.set.v[0], 2.0);
  EXPECT_DOUBLE_EQ(c.u.set.v[1], 0.001);
  EXPECT_DOUBLE_EQ(c.u.set.v[2], -0.002);
  EXPECT_DOUBLE_EQ(c.u.set.v[3], 0.0005);
  c = parse("SET patient shift 0 0 10");
  EXPECT_EQ(c.u.set.v[0], 3.0);
  EXPECT_DOUBLE_EQ(c.u.set.v[3], 0.010);
  c = parse("SET patient pose 600 100 250 0 0 90");
  EXPECT_EQ(c.u.set.v[0], 4.0);
  EXPECT_DOUBLE_EQ(c.u.set.v[1], 0.6);
  EXPECT_DOUBLE_EQ(c.u.set.v[6], M_PI / 2);
  c = parse("SET patient still");
  EXPECT_EQ(c.u.set.v[0], 0.0);
  c = parse("SET pointer 650 -20 300 180 0 45");
  EXPECT_EQ(c.u.set.var, PROTO_VAR_POINTER);
  EXPECT_DOUBLE_EQ(c.u.set.v[0], 0.65);
  EXPECT_DOUBLE_EQ(c.u.set.v[1], -0.02);
  EXPECT_DOUBLE_EQ(c.u.set.v[2], 0.3);
  EXPECT_DOUBLE_EQ(c.u.set.v[3], M_PI);
  EXPECT_DOUBLE_EQ(c.u.set.v[5], M_PI / 4);
  // The wire form round-trips through the codec (SET_PATIENT, SET_POINTER).
  for (const char *line : {"SET patient breathe 4 0.25", "SET pointer 1 2 3 4 5 6"}) {
    proto_command w = parse(line);
    uint8_t buf[PROTO_PACKET_MAX];
    const int n = proto_encode_command(&w, buf, sizeof buf);
    ASSERT_GT(n, 0) << line;
    proto_command back;
    char why[128];
    ASSERT_EQ(proto_decode_command(buf, (size_t)n, &back, why, sizeof why), PROTO_ERR_NONE) << why;
    EXPECT_EQ(back.u.set.var, w.u.set.var);
    for (int i = 0; i < 7; i++) EXPECT_EQ(back.u.set.v[i], w.u.set.v[i]) << line << " " << i;
  }
}

TEST(NavText, MalformedPatientAndPointerLinesAreRefused) {
  for (const char *line : {"SET patient", "SET patient wobble", "SET patient drift 1 2", "SET patient shift x 0 0",
                           "SET patient pose 1 2 3 4 5", "SET pointer 1 2 3", "SET pointer 1 2 3 4 5 nan"})
    EXPECT_TRUE(refused(line)) << line;
  std::unique_ptr<scenario> sc(new scenario);
  char err[256];
  for (const char *text : {"@0 PATIENT\n", "@0 PATIENT breathe 5 0.2 7\n", "@0 POINTER 1 2 3 4 5 6 7\n",
                           "@0 PATIENT shift 0 0\n", "@0 FAULT nav-occlude\n"})
    EXPECT_NE(scenario_parse(sc.get(), text, "t.scn", err, sizeof err), 0) << text;
}

TEST(NavText, ScenarioLinesBecomeSimulatedWorldEvents) {
  std::unique_ptr<scenario> sc(new scenario);
  char err[256];
  ASSERT_EQ(scenario_parse(sc.get(),
                           "@0 PATIENT breathe\nt=1 PATIENT shift 0 0 10\n+0 POINTER 650 0 600 0 0 0\n"
                           "+0 FAULT nav-occlude 5\n",
                           "t.scn", err, sizeof err),
            0)
      << err;
  ASSERT_EQ(sc->n, 4);
  EXPECT_EQ(sc->ev[0].kind, EV_PATIENT);
  EXPECT_EQ(sc->ev[0].patient.op, HAL_PATIENT_BREATHE);
  EXPECT_DOUBLE_EQ(sc->ev[0].patient.v[0], 0.005);
  EXPECT_EQ(sc->ev[1].patient.op, HAL_PATIENT_SHIFT);
  EXPECT_DOUBLE_EQ(sc->ev[1].patient.v[2], 0.010);
  EXPECT_EQ(sc->ev[2].kind, EV_POINTER);
  EXPECT_DOUBLE_EQ(sc->ev[2].pointer[2], 0.6);
  EXPECT_EQ(sc->ev[3].kind, EV_FAULT);
  EXPECT_EQ(sc->ev[3].fault, HAL_INJECT_NAV_OCCLUDE);
  EXPECT_EQ(sc->ev[3].fault_arg, 5);
}

namespace {

struct NavSamples {
  std::vector<telemetry_sample> s;
};

void onSample(void *user, const telemetry_sample *s) {
  auto *n = static_cast<NavSamples *>(user);
  if (s->nav_seq != 0 && (n->s.empty() || n->s.back().nav_seq != s->nav_seq)) n->s.push_back(*s);
}

}  // namespace

TEST(NavScenario, PatientAndPointerLinesReachThePlantThroughTheCycle) {
  static std::unique_ptr<modicas_runtime> rt(new modicas_runtime);
  std::unique_ptr<scenario> sc(new scenario);
  std::unique_ptr<exec_stats> st(new exec_stats);
  modicas_config cfg;
  config_defaults(&cfg);
  std::strncpy(cfg.hal, "mujoco", sizeof(cfg.hal) - 1);
  cfg.nav_noise_sigma = 0.0;
  char err[512];
  ASSERT_EQ(config_validate(&cfg, err, sizeof err), 0) << err;
  ASSERT_EQ(scenario_parse(sc.get(),
                           "@0 INIT\n+0.01 START\nt=0.5 PATIENT shift 0 0 10\n+0 POINTER 650 0 600 0 0 0\n"
                           "t=1.0 FAULT nav-occlude 4\nt=1.5 EXIT\n",
                           "nav.scn", err, sizeof err),
            0)
      << err;
  ASSERT_EQ(runtime_open(rt.get(), &cfg, err, sizeof err), 0) << err;
  cpm parser;
  cpm_init(&parser, rt.get());
  NavSamples ns;
  exec_options eo{};
  eo.pace = 0;
  eo.max_time = 3.0;
  eo.on_sample = onSample;
  eo.user = &ns;
  ASSERT_EQ(executive_run(rt.get(), &parser, sc.get(), &eo, st.get()), 0);
  runtime_close(rt.get());
  ASSERT_GT(ns.s.size(), 60u) << "about 60 frames a second while running";
  const telemetry_sample &first = ns.s.front();
  int shifted = 0, occluded = 0;
  for (const telemetry_sample &s : ns.s) {
    EXPECT_EQ(s.nav_status[0], (uint32_t)HAL_NAV_B_VALID);
    EXPECT_EQ(s.nav_status[1], (uint32_t)HAL_NAV_B_VALID);
    double d2 = 0;
    for (int k = 0; k < 3; k++) d2 += (s.patient_p[k] - first.patient_p[k]) * (s.patient_p[k] - first.patient_p[k]);
    if (s.nav_stamp < 0.5 - 1e-9) {
      EXPECT_LT(std::sqrt(d2), 1e-12) << "before the line, t " << s.nav_stamp;
    } else if (s.nav_stamp > 0.501) {
      EXPECT_NEAR(std::sqrt(d2), 0.010, 1e-9) << "after the line, t " << s.nav_stamp;
      shifted++;
    }
    if (s.nav_stamp > 1.001) {
      EXPECT_EQ(s.nav_status[2], (uint32_t)HAL_NAV_B_MISSING) << "nav-occlude 4: the pointer";
      occluded++;
    }
  }
  EXPECT_GT(shifted, 30);
  EXPECT_GT(occluded, 20);
}
