// test_host_config.cpp - the host's reader of modicasd's configuration
// (host_tools/modicas/target_config.cpp, what calibrate-tool needs) against
// the target's own loader (firmware/core/config.c) as the oracle: the
// defaults, config/modicasd.ini and a file that sets every key it reads,
// bit for bit; and the refusals.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "target_config.hpp"

extern "C" {
#include "core/config.h"
}

namespace {

void expect_same(const TargetConfig &h, const modicas_config &t, const std::string &what) {
  for (int i = 0; i < 6; i++) {
    EXPECT_EQ(h.tcp[i], t.tcp[i]) << what << " tcp " << i;
    EXPECT_EQ(h.fts_sensor[i], t.fts_sensor[i]) << what << " fts_sensor " << i;
    EXPECT_EQ(h.q_min[i], t.q_min[i]) << what << " q_min " << i;
    EXPECT_EQ(h.q_max[i], t.q_max[i]) << what << " q_max " << i;
  }
  EXPECT_EQ(h.joint_margin, t.joint_margin) << what;
}

std::string write(const std::string &name, const std::string &text) {
  std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(HostConfig, DefaultsAreModicasdsDefaults) {
  TargetConfig h;
  target_config_defaults(&h);
  modicas_config t;
  config_defaults(&t);
  expect_same(h, t, "defaults");
}

TEST(HostConfig, ReadsTheSameValuesAsModicasd) {
  for (const std::string &path : {std::string(MODICAS_SOURCE_DIR "/config/modicasd.ini"),
                                 write("host_config.ini",
                                       "[limits]\nq_min_deg = -170, -80 -130,-250 -160 -250\n"
                                       "q_max_deg = 170 80 130 250 160 250\njoint_margin_deg = 3.5\n"
                                       "qd_max_deg_s = 20 20 20 40 40 40\n"
                                       "[tool]\ntcp_mm = 1.5 -2 212.25\ntcp_rpy_deg = 0 90 -45\nmass_kg = 0.4\n"
                                       "[fts]\nsensor_mm = 0 0 41.5\nsensor_rpy_deg = 0, 0, 30\n")}) {
    TargetConfig h;
    std::string err;
    ASSERT_EQ(target_config_load(path, &h, &err), 0) << err;
    modicas_config t;
    config_defaults(&t);
    char e[256] = "";
    ASSERT_EQ(config_load(&t, path.c_str(), e, sizeof e), 0) << e;
    expect_same(h, t, path);
  }
}

TEST(HostConfig, RefusesWhatModicasdRefuses) {
  for (const char *bad : {"[tool]\ntcp_mm = 1 2\n", "[limits]\njoint_margin_deg = 31\n",
                          "[fts]\nsensor_rpy_deg = 0 0 nan\n", "[limits]\nq_min_deg = 10 0 0 0 0 0\n"
                                                               "q_max_deg = 5 1 1 1 1 1\n"}) {
    std::string path = write("host_config_bad.ini", bad);
    TargetConfig h;
    std::string err;
    EXPECT_NE(target_config_load(path, &h, &err), 0) << bad;
    EXPECT_NE(err.find(path), std::string::npos) << err;
    modicas_config t;
    config_defaults(&t);
    char e[256] = "";
    EXPECT_NE(config_load(&t, path.c_str(), e, sizeof e), 0) << bad;
  }
  TargetConfig h;
  std::string err;
  EXPECT_NE(target_config_load("/nonexistent/modicasd.ini", &h, &err), 0);
}

}  // namespace
