// test_e2e_nav.cpp - `modicas calibrate-nav` and `modicas register-patient`
// end to end over DDS loopback with the real programs (docs/navigation.md):
// usage errors refused before anything moves (exit 2), and a target that
// publishes no navigation telemetry (`--hal ideal`: no camera) reported as
// such (exit 3) after the arm was brought up and moved to the first pose;
// and both procedures on the MuJoCo plant (`--hal mujoco`, its camera's
// default 0.25 mm noise) against the model's true transforms, read from the
// MJCF with MuJoCo itself: T_flange_marker (sites flange, tool_marker),
// T_base_cam (nav_camera), T_marker_image (patient_marker, patient_image).
// The solvers themselves are tested in tests/unit/test_nav_reg.cpp.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <nlohmann/json.hpp>

#include <Eigen/Dense>

#include <cstdio>
#include <fstream>
#include <sstream>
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

namespace {

using Mat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

struct SitePose {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  SitePose inverse() const { return {R.transpose(), -(R.transpose() * t)}; }
  SitePose operator*(const SitePose &o) const { return {R * o.R, R * o.t + t}; }
};

// The model's sites in the world (= base) frame at q (the patient at rest).
struct Model {
  mjModel *m = nullptr;
  mjData *d = nullptr;
  Model() {
    char err[512] = "";
    m = mj_loadXML(MODICAS_SOURCE_DIR "/sim_hal/models/pa10_6c.xml", nullptr, err, sizeof err);
    if (m) d = mj_makeData(m);
  }
  ~Model() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  SitePose site(const char *name, const double q[6]) {
    for (int i = 0; i < 6; i++) d->qpos[i] = q[i];
    mj_kinematics(m, d);
    const int s = mj_name2id(m, mjOBJ_SITE, name);
    EXPECT_GE(s, 0) << name;
    return {Mat3(d->site_xmat + 9 * s), Eigen::Vector3d(d->site_xpos + 3 * s)};
  }
};

SitePose from_json(const nlohmann::json &j) {
  SitePose p;
  for (int i = 0; i < 3; i++) {
    for (int k = 0; k < 3; k++) p.R(i, k) = j["R"][3 * i + k].get<double>();
    p.t(i) = j["t_mm"][i].get<double>() * 1e-3;
  }
  return p;
}

double angle_deg(const Eigen::Matrix3d &a, const Eigen::Matrix3d &b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

}  // namespace

TEST(NavE2E, BothRegistrationsOnThePlantAgainstTheModel) {
  const unsigned D = 164;
  NavDaemon d(D, "mujoco");
  auto m = [&](std::vector<std::string> a, double timeout = 300) { return run(cli(D, a), timeout); };
  Model model;
  ASSERT_NE(model.m, nullptr);
  const double q0[6] = {0, 0, 0, 0, 0, 0};
  const SitePose X_true = model.site("flange", q0).inverse() * model.site("tool_marker", q0);
  const SitePose Y_true = model.site("nav_camera", q0);
  const SitePose P_true = model.site("patient_marker", q0).inverse() * model.site("patient_image", q0);
  const std::string out = dds_test::tmpdir() + "/nav_reg_plant.ini";
  std::remove(out.c_str());

  auto r = m({"calibrate-nav", "--poses", "12", "--check", "3", "--home", "0", "30", "90", "0", "60", "0", "--settle",
              "0.2", "--out", out, "--json"});
  ASSERT_EQ(r.code, 0) << r.out << r.err << d.p.err();
  nlohmann::json j = nlohmann::json::parse(r.out);
  const SitePose X = from_json(j["T_flange_marker"]), Y = from_json(j["T_base_cam"]);
  const double ex = (X.t - X_true.t).norm() * 1e3, ax = angle_deg(X.R, X_true.R);
  const double ey = (Y.t - Y_true.t).norm() * 1e3, ay = angle_deg(Y.R, Y_true.R);
  std::printf("[ nav reg  ] calibrate-nav on the plant: %d poses (+%d held out, %d skipped): T_flange_marker %.3f mm "
              "%.4f deg, T_base_cam %.3f mm %.4f deg from the MJCF; residual %.3f mm, held out %.3f mm\n",
              j["poses"].get<int>(), j["check_poses"].get<int>(), j["skipped"].get<int>(), ex, ax, ey, ay,
              j["residual_mm"].get<double>(), j["check_mm"].get<double>());
  EXPECT_LT(ex, 1.0);
  EXPECT_LT(ax, 0.3);
  EXPECT_LT(ey, 2.0);
  EXPECT_LT(ay, 0.3);
  EXPECT_LT(j["check_mm"].get<double>(), 1.0);

  // The fiducials: planning coordinates in the image frame, and where the
  // simulated operator puts the pointer's tip (world, mm).
  const SitePose W_image = model.site("patient_image", q0);
  std::string pts = "# fiducial_1..4 of the model: image frame [mm] @ world [mm]\n";
  for (int i = 1; i <= 4; i++) {
    const std::string name = "fiducial_" + std::to_string(i);
    const SitePose w = model.site(name.c_str(), q0);
    const Eigen::Vector3d p = W_image.inverse().R * w.t + W_image.inverse().t;
    char line[256];
    std::snprintf(line, sizeof line, "F%d %.6f %.6f %.6f @ %.6f %.6f %.6f\n", i, p.x() * 1e3, p.y() * 1e3, p.z() * 1e3,
                  w.t.x() * 1e3, w.t.y() * 1e3, w.t.z() * 1e3);
    pts += line;
  }
  const std::string fids = write("nav_fiducials.txt", pts);
  r = m({"register-patient", fids, "--sim-touch", "--tip", "0", "0", "-170", "--out", out, "--json"});
  ASSERT_EQ(r.code, 0) << r.out << r.err << d.p.err();
  j = nlohmann::json::parse(r.out);
  const SitePose P = from_json(j["T_marker_image"]);
  const double ep = (P.t - P_true.t).norm() * 1e3, ap = angle_deg(P.R, P_true.R);
  std::printf("[ nav reg  ] register-patient on the plant: %d fiducials, FRE %.3f mm; T_marker_image %.3f mm %.4f deg "
              "from the MJCF\n",
              j["fiducials"].get<int>(), j["fre_mm"].get<double>(), ep, ap);
  EXPECT_EQ(j["fiducials"].get<int>(), 4);
  EXPECT_LT(j["fre_mm"].get<double>(), 0.5);
  EXPECT_LT(ep, 1.0);
  EXPECT_LT(ap, 0.5);

  // One file with both sections, as modicasd reads it.
  std::ifstream f(out);
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_NE(ss.str().find("[robot]"), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("[patient]"), std::string::npos) << ss.str();
}
