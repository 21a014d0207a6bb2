// test_e2e_nav.cpp - `modicas calibrate-nav` and `modicas register-patient`
// end to end over DDS loopback with the real programs (docs/navigation.md):
// usage errors refused before anything moves (exit 2), and a target that
// publishes no navigation telemetry (`--hal ideal`: no camera) reported as
// such (exit 3) after the arm was brought up and moved to the first pose.
// The solvers themselves are tested in tests/unit/test_nav_reg.cpp.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "dds_env.hpp"

using dds_test::bin;
using dds_test::cli;
using dds_test::run;

namespace {

const int kEnv = (dds_test::loopback_env(), 0);

struct NavDaemon {
  dds_test::Proc p;
  NavDaemon(unsigned d, const std::string &hal) {
    std::vector<std::string> argv = {bin("modicasd"), "--hal", hal, "--clock", "sim", "--pace", "4",
                                     "--domain", std::to_string(d), "--partition", dds_test::partition(), "-v"};
    EXPECT_TRUE(p.start(argv, "modicasd_nav_" + std::to_string(d)));
  }
  ~NavDaemon() {
    if (p.running()) {
      p.signal(SIGTERM);
      p.wait(10);
    }
  }
};

std::string write(const std::string &name, const std::string &text) {
  const std::string path = dds_test::tmpdir() + "/" + name;
  std::ofstream f(path);
  f << text;
  return path;
}

}  // namespace

TEST(NavE2E, UsageErrorsAndATargetWithoutNavigation) {
  (void)kEnv;
  const unsigned D = 163;
  NavDaemon d(D, "ideal");
  auto m = [&](std::vector<std::string> a, double timeout = 60) { return run(cli(D, a), timeout); };

  // Points files that cannot be registered: exit 2, the reason named.
  const std::string two = write("nav_two.txt", "F1 0 0 0\nF2 100 0 0\n");
  const std::string bad = write("nav_bad.txt", "# fiducials\nF1 0 0 0\nF2 100 zero 0\n");
  const std::string dup = write("nav_dup.txt", "F1 0 0 0\nF1 100 0 0\nF3 0 100 0\n");
  const std::string noworld = write("nav_noworld.txt", "F1 0 0 0\nF2 100 0 0\nF3 0 100 0 @ 500 0 300\n");
  auto r = m({"register-patient", two});
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("at least 3"), std::string::npos) << r.err;
  r = m({"register-patient", bad});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("nav_bad.txt:3: expected NAME X Y Z"), std::string::npos) << r.err;
  r = m({"register-patient", dup});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("given twice"), std::string::npos) << r.err;
  r = m({"register-patient", noworld, "--sim-touch"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("'F1' has no '@ WX WY WZ'"), std::string::npos) << r.err;
  r = m({"calibrate-nav", "--poses", "4", "--check", "2"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("N - K >= 3"), std::string::npos) << r.err;

  // No camera on the ideal HAL: brought up, moved to the first pose, then
  // "no navigation telemetry" (exit 3), nothing written.
  const std::string out = dds_test::tmpdir() + "/nav_reg_none.ini";
  std::remove(out.c_str());
  r = m({"calibrate-nav", "--poses", "5", "--check", "1", "--out", out, "--json"}, 120);
  EXPECT_EQ(r.code, 3) << r.out << r.err << d.p.err();
  EXPECT_NE(r.out.find("no navigation telemetry (TEL_NAV)"), std::string::npos) << r.out;  // --json: the error on stdout
  std::ifstream f(out);
  EXPECT_FALSE(f.good()) << "no file without a calibration";
}
