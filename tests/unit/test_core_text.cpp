// test_core_text.cpp - the two small text helpers of firmware/core that
// several modules share: numlist_parse() (the number lists of the INI files:
// config.c, fts/fts_tool.c) and flag_names_str() (runtime_fault_string,
// can_bus_events_str). Oracles: the contracts in numlist.h and flagnames.h.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

extern "C" {
#include "flagnames.h"
#include "core/numlist.h"
#include "control/safety.h"
#include "core/runtime.h"
#include "hal.h"
#include "vf/gvf.h"
}

#include <set>
#include <string>
#include <utility>
#include <vector>

namespace {

TEST(CoreText, NumlistSeparatorsAndCount) {
  double v[3] = {0, 0, 0};
  EXPECT_EQ(numlist_parse("1 2 3", 3, v), NUMLIST_OK);
  EXPECT_EQ(v[0], 1.0);
  EXPECT_EQ(v[2], 3.0);
  EXPECT_EQ(numlist_parse("1,2,3", 3, v), NUMLIST_OK);
  EXPECT_EQ(numlist_parse("  -1.5e-3, 2\t,3,", 3, v), NUMLIST_OK);
  EXPECT_DOUBLE_EQ(v[0], -1.5e-3);
  EXPECT_EQ(numlist_parse("1 2", 3, v), NUMLIST_EPARSE);      // too few
  EXPECT_EQ(numlist_parse("1 2 3 4", 3, v), NUMLIST_EPARSE);  // something after the last
  EXPECT_EQ(numlist_parse("1 2 x", 3, v), NUMLIST_EPARSE);
  EXPECT_EQ(numlist_parse(",1 2 3", 3, v), NUMLIST_EPARSE);   // a leading comma is no number
  EXPECT_EQ(numlist_parse("", 1, v), NUMLIST_EPARSE);
}

TEST(CoreText, NumlistRejectsNonFinite) {
  double v[2];
  EXPECT_EQ(numlist_parse("nan 1", 2, v), NUMLIST_EPARSE);
  EXPECT_EQ(numlist_parse("1 inf", 2, v), NUMLIST_EPARSE);
  EXPECT_EQ(numlist_parse("1e999 1", 2, v), NUMLIST_EPARSE);  // ERANGE
}

TEST(CoreText, FlagNamesJoinedInTableOrder) {
  static const flag_name names[] = {{1u, "A"}, {4u, "CC"}, {2u, "B"}};
  char buf[32];
  EXPECT_STREQ(flag_names_str(1u | 2u | 4u, names, 3, buf, sizeof buf), "A|CC|B");
  EXPECT_STREQ(flag_names_str(8u, names, 3, buf, sizeof buf), "none");  // no named bit
  EXPECT_STREQ(flag_names_str(0u, names, 3, buf, sizeof buf), "none");
}

TEST(CoreText, FlagNamesCutOffAtTheEnd) {
  static const flag_name names[] = {{1u, "AAA"}, {2u, "BBB"}, {4u, "C"}};
  char buf[6];  // "AAA" fits, "|BBB" is cut, "C" does not follow
  EXPECT_STREQ(flag_names_str(7u, names, 3, buf, sizeof buf), "AAA|B");
  char tiny[3];  // not even the first whole: "none", cut
  EXPECT_STREQ(flag_names_str(3u, names, 2, tiny, sizeof tiny), "no");
  char none[1] = {'x'};
  EXPECT_EQ(flag_names_str(3u, names, 2, none, 0), none);  // len 0: untouched
  EXPECT_EQ(none[0], 'x');
}

TEST(CoreText, RuntimeFaultString) {
  char buf[128];
  EXPECT_STREQ(runtime_fault_string(FAULT_DRIVE | FAULT_FATAL, buf, sizeof buf), "DRIVE|FATAL");
  EXPECT_STREQ(runtime_fault_string(0, buf, sizeof buf), "none");
}

// proto/telemetry_bits.def is the one description of the telemetry bit sets.
// The values are on the wire (recorded telemetry, host scripts): these are
// the values of the protocol's first release, written out here on purpose.
TEST(CoreText, TelemetryBitsKeepTheirWireValues) {
  EXPECT_EQ(FAULT_DRIVE, 1u << 0);
  EXPECT_EQ(FAULT_HOST_LOST, 1u << 8);
  EXPECT_EQ(FAULT_TASK, 1u << 9);
  EXPECT_EQ(static_cast<uint32_t>(FAULT_FATAL), 1u << 31);
  EXPECT_EQ(SAFETY_NONFINITE, 1u << 0);
  EXPECT_EQ(SAFETY_TCP_SPEED, 1u << 5);
  EXPECT_EQ(SAFETY_TRACKING, 1u << 9);
  EXPECT_EQ(SAFETY_FAULT_MASK, 0x3c1u);
  EXPECT_EQ(HAL_DRV_SERVO_ON, 1u << 0);
  EXPECT_EQ(HAL_DRV_LIMIT, 1u << 5);
  EXPECT_EQ(GVF_I_HOLD, 1u << 0);
  EXPECT_EQ(GVF_I_DEADBAND, 1u << 7);
}

TEST(CoreText, TelemetryBitsAreDistinctAndNamed) {
  // within each set: no bit twice, no name twice, every meaning written
  std::vector<std::vector<std::pair<int, std::string>>> sets(4);
#define MODICAS_FAULT_BIT(name, bit, text) sets[0].push_back({bit, std::string(#name) + "|" + text});
#define MODICAS_SAFETY_BIT(name, bit, text) sets[1].push_back({bit, std::string(#name) + "|" + text});
#define MODICAS_DRIVE_BIT(name, bit, text) sets[2].push_back({bit, std::string(#name) + "|" + text});
#define MODICAS_GVF_BIT(name, bit, text) sets[3].push_back({bit, std::string(#name) + "|" + text});
#include "telemetry_bits.def"
  for (const auto &set : sets) {
    ASSERT_FALSE(set.empty());
    std::set<int> bits;
    std::set<std::string> names;
    for (const auto &b : set) {
      EXPECT_GE(b.first, 0);
      EXPECT_LE(b.first, 31);
      EXPECT_TRUE(bits.insert(b.first).second) << "bit " << b.first << " twice";
      const std::string name = b.second.substr(0, b.second.find('|'));
      EXPECT_TRUE(names.insert(name).second) << name << " twice";
      EXPECT_GT(b.second.size(), name.size() + 5) << name << ": no meaning";
    }
  }
  // every fault bit has its name in runtime_fault_string, in bit order
  char buf[256];
  uint32_t all = 0;
  std::string want;
  for (const auto &b : sets[0]) {
    all |= 1u << b.first;
    want += (want.empty() ? "" : "|") + b.second.substr(0, b.second.find('|'));
  }
  EXPECT_STREQ(runtime_fault_string(all, buf, sizeof buf), want.c_str());
}

}  // namespace
