// test_core_text.cpp - the two small text helpers of firmware/core that
// several modules share: numlist_parse() (the number lists of the INI files:
// config.c, fts/fts_tool.c) and flag_names_str() (runtime_fault_string,
// can_bus_events_str). Oracles: the contracts in numlist.h and flagnames.h.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

extern "C" {
#include "core/flagnames.h"
#include "core/numlist.h"
#include "core/runtime.h"
}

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

}  // namespace
