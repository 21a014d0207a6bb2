// test_pa10sim_control.cpp - pa10-sim's control lines (bus_sim_apply_line,
// what its --control socket applies; docs/experiments.md "On the CAN
// path"): the hand's wrench and the switches as the experiments send them,
// exact to the bit through %.17g, and the lines it refuses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

extern "C" {
#include "pa10-sim/bus_sim.h"
}

namespace {

struct Sim {
  std::unique_ptr<bus_sim> b{new bus_sim};
  bool open = false;
  explicit Sim(int multi_axis = 0) {
    bus_sim_options o{};
    o.backend = "ideal";
    o.seed = 1;
    o.fd_frames = 1;
    o.multi_axis = multi_axis;
    o.lockstep = 1;
    char err[200];
    std::memset(b.get(), 0, sizeof(bus_sim));
    open = bus_sim_open(b.get(), &o, nullptr, 0, err, sizeof err) == 0;
  }
  ~Sim() {
    if (open) bus_sim_close(b.get());
  }
  int apply(const std::string &line, std::string *why = nullptr) {
    char err[256] = "";
    int rc = bus_sim_apply_line(b.get(), line.c_str(), 0, err, sizeof err);
    if (why) *why = err;
    return rc;
  }
};

TEST(Pa10SimControl, HandWrenchAndSwitchesAreAppliedExactly) {
  Sim s;
  ASSERT_TRUE(s.open);
  // values that are not short decimals: %.17g must carry every bit
  const double w[6] = {0.1 + 0.2, -1.0 / 3.0, 7.000000000000001, std::ldexp(1.0, -40), -0.0, 1e-300};
  char line[512];
  std::snprintf(line, sizeof line, "hand %.17g %.17g %.17g %.17g %.17g %.17g", w[0], w[1], w[2], w[3], w[4], w[5]);
  ASSERT_EQ(s.apply(line), 0);
  EXPECT_EQ(s.b->hand.mode, HAL_HAND_WRENCH);
  for (int i = 0; i < 6; i++) EXPECT_EQ(std::memcmp(&s.b->hand.wrench[i], &w[i], sizeof(double)), 0) << i;
  ASSERT_EQ(s.apply("switch 3"), 0);
  EXPECT_EQ(s.b->hand.switch_pressed, 3);
  EXPECT_EQ(s.b->hand.mode, HAL_HAND_WRENCH);  // the switches leave the wrench alone
  ASSERT_EQ(s.apply("hand off"), 0);
  EXPECT_EQ(s.b->hand.mode, HAL_HAND_OFF);
  EXPECT_EQ(s.b->hand.switch_pressed, 3);
  ASSERT_EQ(s.apply("switch 0"), 0);
  EXPECT_EQ(s.b->hand.switch_pressed, 0);
}

TEST(Pa10SimControl, BlankAndCommentLinesDoNothing) {
  Sim s;
  ASSERT_TRUE(s.open);
  EXPECT_EQ(s.apply(""), 0);
  EXPECT_EQ(s.apply("   # the hand comes next"), 0);
  EXPECT_EQ(s.b->hand.mode, HAL_HAND_OFF);
}

TEST(Pa10SimControl, RefusesTimedBadAndStartUpOnlyLines) {
  Sim s;
  ASSERT_TRUE(s.open);
  std::string why;
  EXPECT_EQ(s.apply("at 1.0 hand 1 0 0 0 0 0", &why), -1);
  EXPECT_NE(why.find("no 'at'"), std::string::npos) << why;
  EXPECT_EQ(s.b->hand.mode, HAL_HAND_OFF);
  EXPECT_EQ(s.apply("hand 1 2", &why), -1);
  EXPECT_FALSE(why.empty());
  EXPECT_EQ(s.apply("switch 4", &why), -1);
  EXPECT_EQ(s.apply("identity S1", &why), -1);
  EXPECT_NE(why.find("start-up"), std::string::npos) << why;
  EXPECT_EQ(s.apply("silent dev 0.5", &why), -1);  // no multi-axis device here
  EXPECT_NE(why.find("multi-axis"), std::string::npos) << why;
}

TEST(Pa10SimControl, AFaultLineAppliesAtOnce) {
  Sim s(1);
  ASSERT_TRUE(s.open);
  ASSERT_EQ(s.apply("silent dev 0.5"), 0);
  // the device (index 7) is silent from drive time 0 for 0.5 s
  EXPECT_DOUBLE_EQ(s.b->nf[7].silent_until, 0.5);
}

}  // namespace
