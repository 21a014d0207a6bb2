// test_fts_calib.cpp - the off-line tool calibration (Heindl's method,
// host_tools/modicas/tool_calib.c, host code), its poses and procedure, the per-tool and
// sensor files (fts_tool.c), and the [fts] configuration.
//
// Oracles: Eigen's column-pivoting QR on the stacked least-squares problem
// (for the hand-written normal equations and Cholesky), Eigen's SVD for the
// conditioning of the poses, and the MuJoCo plant's TRUE tool (hal_options
// tool_mass / tool_com, which the plant puts into the model) for the whole
// procedure run on the plant with sensor noise.

#include <gtest/gtest.h>

// GCC 12 sees a false "may be used uninitialized" inside Eigen's dynamic-size
// QR (TriangularMatrixVector.h); the warning is Eigen's, not this file's.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "test_fts_support.hpp"
#include "test_support.hpp"

extern "C" {
#include "core/config.h"
#include "fts/fts_tool.h"
#include "fts/hpl_fts_config.h"
}

using namespace fts_test;

namespace {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;

Eigen::Vector3d randomUnit(std::mt19937_64 &rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

// The model (fts_tool.h) for given parameters.
V6 model(const Eigen::Vector3d &g, double m, const Eigen::Vector3d &c, const V6 &b) {
  V6 w;
  w << b.head<3>() + m * g, b.tail<3>() + c.cross(m * g);
  return w;
}

// The stacked least-squares problems, built independently of tool_calib.c.
struct Stacked {
  MatX Af, Am;
  VecX yf, ym;
};
Stacked stack(const std::vector<Eigen::Vector3d> &g, const std::vector<V6> &w) {
  const int n = (int)g.size();
  Stacked s{MatX::Zero(3 * n, 4), MatX::Zero(3 * n, 6), VecX(3 * n), VecX(3 * n)};
  for (int k = 0; k < n; k++) {
    Eigen::Matrix3d skew;
    skew << 0, -g[k](2), g[k](1), g[k](2), 0, -g[k](0), -g[k](1), g[k](0), 0;
    s.Af.block<3, 3>(3 * k, 0).setIdentity();
    s.Af.block<3, 1>(3 * k, 3) = g[k];
    s.Am.block<3, 3>(3 * k, 0).setIdentity();
    s.Am.block<3, 3>(3 * k, 3) = -skew;  // s x g = -[g]x s
    s.yf.segment<3>(3 * k) = w[k].head<3>();
    s.ym.segment<3>(3 * k) = w[k].tail<3>();
  }
  return s;
}

std::string tempPath(const char *name) { return ::testing::TempDir() + name; }

void writeFile(const std::string &path, const std::string &text) {
  std::ofstream f(path);
  f << text;
}

}  // namespace

// ---------------------------------------------------------------------------
// The estimator

TEST(FtsCalib, NormalEquationsAndCholeskyMatchEigensQr) {
  std::mt19937_64 rng(0xCA11B);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; trial++) {
    const double m = 0.1 + 2.0 * std::fabs(u(rng));
    const Eigen::Vector3d c = 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    V6 b;
    b << u(rng), u(rng), u(rng), 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng);
    const double noise = trial % 2 ? 0.05 : 0.0;
    std::normal_distribution<double> nz(0, 1);
    std::vector<Eigen::Vector3d> g;
    std::vector<V6> w;
    tool_calib_acc acc;
    tool_calib_reset(&acc);
    const int n = 3 + trial % 20;
    for (int k = 0; k < n; k++) {
      g.push_back(kG * randomUnit(rng));
      V6 wk = model(g.back(), m, c, b);
      for (int i = 0; i < 6; i++) wk(i) += noise * (i < 3 ? 1.0 : 0.1) * nz(rng);
      w.push_back(wk);
      ASSERT_EQ(tool_calib_add(&acc, g.back().data(), wk.data()), TOOL_CALIB_OK);
    }
    tool_calib_result r;
    ASSERT_EQ(tool_calib_solve(&acc, &r), TOOL_CALIB_OK) << trial;
    const Stacked s = stack(g, w);
    const VecX xf = s.Af.colPivHouseholderQr().solve(s.yf), xm = s.Am.colPivHouseholderQr().solve(s.ym);
    for (int i = 0; i < 3; i++) {
      EXPECT_NEAR(r.bias[i], xf(i), 1e-10);
      EXPECT_NEAR(r.bias[3 + i], xm(i), 1e-10);
      EXPECT_NEAR(r.com_s[i], xm(3 + i) / xf(3), 1e-10);
    }
    EXPECT_NEAR(r.mass, xf(3), 1e-10);
    // residuals and standard deviations
    const double rf = (s.Af * xf - s.yf).squaredNorm(), rm = (s.Am * xm - s.ym).squaredNorm();
    // the residual from the normal equations (y'y - 2 x'A'y + x'A'Ax) has a
    // cancellation floor of ~sqrt(eps y'y / 3n), some 1e-7 N here
    EXPECT_NEAR(r.rms_force, std::sqrt(rf / (3 * n)), 1e-6);
    EXPECT_NEAR(r.rms_torque, std::sqrt(rm / (3 * n)), 1e-6);
    const MatX covf = (s.Af.transpose() * s.Af).inverse() * (rf / (3 * n - 4));
    if (noise > 0) {
      EXPECT_NEAR(r.sd_mass / std::sqrt(covf(3, 3)), 1.0, 1e-6);
    }
    if (noise == 0.0) {
      EXPECT_NEAR(r.mass, m, 1e-12);
      for (int i = 0; i < 3; i++) EXPECT_NEAR(r.com_s[i], c(i), 1e-12);
      for (int i = 0; i < 6; i++) EXPECT_NEAR(r.bias[i], b(i), 1e-12);
    }
  }
}

// Three gravity directions determine everything (three distinct points on
// the sphere are never collinear); fewer do not.
TEST(FtsCalib, RefusesOrientationsThatDoNotDetermineTheTool) {
  const V6 b = V6::Zero();
  const Eigen::Vector3d c(0.01, 0.02, 0.05), gx(kG, 0, 0), gy(0, kG, 0), gz(0, 0, -kG);
  tool_calib_acc acc;
  tool_calib_result r;
  tool_calib_reset(&acc);
  EXPECT_EQ(tool_calib_solve(&acc, &r), TOOL_CALIB_EFEW);
  for (int k = 0; k < 100; k++) tool_calib_add(&acc, gz.data(), model(gz, 0.5, c, b).data());
  EXPECT_EQ(tool_calib_solve(&acc, &r), TOOL_CALIB_ERANK) << "one orientation";
  tool_calib_add(&acc, gx.data(), model(gx, 0.5, c, b).data());
  EXPECT_EQ(tool_calib_solve(&acc, &r), TOOL_CALIB_ERANK) << "two orientations: s along g1 - g2 unknown";
  tool_calib_add(&acc, gy.data(), model(gy, 0.5, c, b).data());
  ASSERT_EQ(tool_calib_solve(&acc, &r), TOOL_CALIB_OK) << "three";
  EXPECT_NEAR(r.mass, 0.5, 1e-12);
  for (int i = 0; i < 3; i++) EXPECT_NEAR(r.com_s[i], c(i), 1e-12);
  // a negative "mass" (a sensor mounted the other way round) is refused
  tool_calib_reset(&acc);
  for (const auto &g : {gx, gy, gz}) tool_calib_add(&acc, g.data(), model(g, -0.5, c, b).data());
  EXPECT_EQ(tool_calib_solve(&acc, &r), TOOL_CALIB_EMASS);
  const double nan3[3] = {NAN, 0, 0}, w6[6] = {0};
  EXPECT_EQ(tool_calib_add(&acc, nan3, w6), TOOL_CALIB_EINVAL);
}

// ---------------------------------------------------------------------------
// Poses

TEST(FtsCalib, DefaultPosesStayInsideTheLimitsAndAreWellConditioned) {
  modicas_config cfg;
  config_defaults(&cfg);
  const pa10_kin_params kp = modelKin();
  hpl_fts_params fp;
  hpl_fts_params_default(&fp, 0.001);
  tool_calib_plan plan;
  ASSERT_EQ(tool_calib_plan_default(&plan, &kp, &fp.ee_T_sensor, cfg.q0, cfg.q_min, cfg.q_max,
                                    cfg.joint_margin),
            TOOL_CALIB_OK);
  ASSERT_EQ(plan.n_poses, TOOL_CALIB_DEFAULT_POSES);
  std::vector<Eigen::Vector3d> g;
  std::vector<V6> w;
  for (int k = 0; k < plan.n_poses; k++) {
    for (int j = 0; j < 6; j++) {
      EXPECT_GE(plan.q[k][j], cfg.q_min[j] + cfg.joint_margin);
      EXPECT_LE(plan.q[k][j], cfg.q_max[j] - cfg.joint_margin);
      if (j < 3) {
        EXPECT_EQ(plan.q[k][j], cfg.q0[j]) << "only the wrist moves";
      }
    }
    const pa10_fk fk = modicas_test::fkOf(kp, {plan.q[k][0], plan.q[k][1], plan.q[k][2], plan.q[k][3],
                                               plan.q[k][4], plan.q[k][5]});
    double gs[3];
    fts_gravity_in_sensor(&fk.base_T_ee.R, &fp.ee_T_sensor, plan.g_base, gs);
    g.emplace_back(gs[0], gs[1], gs[2]);
    w.push_back(V6::Zero());
  }
  EXPECT_NEAR(g[0](2), kG, 1e-9) << "home: the tool hangs straight down (sensor z down)";
  const Stacked s = stack(g, w);
  auto cond = [](const MatX &A) {
    Eigen::JacobiSVD<MatX> svd(A);
    return svd.singularValues()(0) / svd.singularValues()(svd.singularValues().size() - 1);
  };
  // conditioning of the design matrices, every unknown as the force or
  // moment it makes (m g [N], s g [N m]: the mass and s columns over g)
  MatX Af = s.Af, Am = s.Am;
  Af.col(3) /= kG;
  Am.rightCols(3) /= kG;
  const double cf = cond(Af), cm = cond(Am);
  double gmin = 1;  // how well the directions cover the sphere: the worst
  for (int a = 0; a < 200; a++) {  // of 200 random directions, its best dot product
    std::mt19937_64 rng(a);
    const Eigen::Vector3d d = randomUnit(rng);
    double best = -1;
    for (const auto &gk : g) best = std::max(best, d.dot(gk) / kG);
    gmin = std::min(gmin, best);
  }
  std::printf("[ poses    ] %d calibration poses around home: cond(A_force) %.1f, cond(A_torque) %.1f; "
              "every direction within %.0f deg of a gravity direction\n",
              plan.n_poses, cf, cm, std::acos(gmin) / modicas_test::kDeg);
  EXPECT_LT(cf, 40);
  EXPECT_LT(cm, 40);
  EXPECT_GT(gmin, std::cos(60 * modicas_test::kDeg));

  // a home pose whose wrist turns would leave the limits
  double home[6];
  std::copy(cfg.q0, cfg.q0 + 6, home);
  home[4] = -140 * modicas_test::kDeg;
  double q[TOOL_CALIB_MAX_POSES][6];
  int n = -1;
  EXPECT_EQ(tool_calib_poses(home, cfg.q_min, cfg.q_max, cfg.joint_margin, q, TOOL_CALIB_MAX_POSES, &n),
            TOOL_CALIB_ELIMIT);
  EXPECT_EQ(n, 1) << "the second pose (W2 - 45 deg) is the first outside";
  EXPECT_EQ(tool_calib_poses(cfg.q0, cfg.q_min, cfg.q_max, 0, q, 5, &n), TOOL_CALIB_EINVAL);
}

// ---------------------------------------------------------------------------
// The whole procedure on the plant

namespace {

struct CalibOutcome {
  tool_calib_result res;
  int status = -99;
  double sim_s = 0;
};

// Runs tool_calib_run on the plant: the "host" moves the arm to each target
// with a joint P loop (as PTP + hold would), reports the arrival, and feeds
// HPL-FTS's wrench_sensor (plus a constant sensor offset b_true, which the
// plant does not model) at every cycle.
CalibOutcome calibrateOnPlant(double noise, const V6 &b_true, const tool_calib_plan &plan, Rig &r) {
  CalibOutcome o;
  tool_calib_run run;
  tool_calib_run_begin(&run, &plan);
  int cycles = 0;
  while (run.phase != TOOL_CALIB_DONE && run.phase != TOOL_CALIB_FAILED && cycles < 200000) {
    const double *target = tool_calib_run_target(&run);
    r.sense();
    Vec6 qd{};
    double e = 0;
    for (int j = 0; j < 6; j++) {
      qd[j] = std::clamp(20.0 * (target[j] - r.robot().q[j]), -2.5, 2.5);
      e = std::max(e, std::fabs(target[j] - r.robot().q[j]));
    }
    const double t = cycles * kPeriod;
    if (run.phase == TOOL_CALIB_MOVE && e < 1e-3) {
      EXPECT_EQ(tool_calib_run_arrived(&run, t), TOOL_CALIB_OK);
    }
    EXPECT_EQ(hpl_fts_exec(&r.fts(), r.inst(), &r.kin(), &r.fk()), HPL_FTS_OK);
    V6 w = v6(r.out().wrench_sensor) + b_true;
    EXPECT_EQ(tool_calib_run_sample(&run, t, r.robot().q, w.data()), TOOL_CALIB_OK);
    const hal_robot_command cmd = hwCommand(true, true, qd);
    EXPECT_EQ(hal_robot_write(r.inst(), &cmd), HAL_OK);
    EXPECT_EQ(hal_sim_step(r.inst(), kPeriod), HAL_OK);
    cycles++;
  }
  (void)noise;
  o.sim_s = cycles * kPeriod;
  o.status = tool_calib_run_finish(&run, &o.res);
  return o;
}

}  // namespace

// The true tool: 0.8 kg, centre of mass (12, -8, 75) mm in the flange frame;
// a sensor offset of ~1 N / 0.03 N m; white noise of 0.05 N (the issue's
// sensor noise) and 0.5 N. Accuracy asked: mass 1 %, centre of mass 1 mm.
// Then HPL-FTS with the estimate compensates the tool at three new wrist
// poses.
TEST(FtsCalib, HeindlOnThePlantRecoversTheTrueToolWithNoise) {
  const double m_true = 0.8;
  const Eigen::Vector3d com_true(0.012, -0.008, 0.075);
  V6 b_true;
  b_true << 0.8, -0.5, 1.2, 0.03, -0.02, 0.01;
  modicas_config cfg;
  config_defaults(&cfg);
  for (double noise : {0.05, 0.5}) {
    hal_options o = plantOptions({cfg.q0[0], cfg.q0[1], cfg.q0[2], cfg.q0[3], cfg.q0[4], cfg.q0[5]}, 11);
    o.tool_mass = m_true;
    for (int i = 0; i < 3; i++) o.tool_com[i] = com_true(i);
    o.fts_noise_sigma = noise;
    const double zero[3] = {0, 0, 0};
    Rig r(hal_find("mujoco"), o, exactParams(0.0, zero));
    ASSERT_EQ(r.rc(), HAL_OK);
    tool_calib_plan plan;
    ASSERT_EQ(tool_calib_plan_default(&plan, &r.kin(), &r.fts().p.ee_T_sensor, cfg.q0, cfg.q_min,
                                      cfg.q_max, cfg.joint_margin),
              TOOL_CALIB_OK);
    const CalibOutcome c = calibrateOnPlant(noise, b_true, plan, r);
    ASSERT_EQ(c.status, TOOL_CALIB_OK) << tool_calib_strerror(c.status);
    tool_calib_tool tool;
    tool_calib_to_tool(&c.res, &plan.ee_T_sensor, "test-tool", &tool);
    const double em = std::fabs(tool.mass - m_true) / m_true;
    const double ec = (Eigen::Vector3d(tool.com[0], tool.com[1], tool.com[2]) - com_true).norm();
    const V6 eb = v6(tool.bias) - b_true;
    std::printf("[ heindl   ] noise %.2f N: %d samples in %.1f s; mass %.5f kg (error %.3f %%, sd %.2g kg), "
                "com error %.3f mm (sd %.2g %.2g %.2g mm), bias error %.4f N / %.5f N m; residual %.3f N / "
                "%.4f N m\n",
                noise, c.res.n, c.sim_s, tool.mass, 100 * em, c.res.sd_mass, 1e3 * ec, 1e3 * c.res.sd_com[0],
                1e3 * c.res.sd_com[1], 1e3 * c.res.sd_com[2], eb.head<3>().norm(), eb.tail<3>().norm(),
                c.res.rms_force, c.res.rms_torque);
    EXPECT_LT(em, 0.01);
    EXPECT_LT(ec, 1e-3);
    EXPECT_LT(eb.head<3>().norm(), 0.05);
    EXPECT_LT(eb.tail<3>().norm(), 0.005);
    EXPECT_GT(c.res.n, 11000);

    // HPL-FTS with the estimate (the bias here is the test's offset, not
    // the plant's: the plant reads without it)
    hpl_fts_params p = exactParams(tool.mass, tool.com);
    ASSERT_EQ(hpl_fts_init(&r.fts(), &p), HPL_FTS_OK);
    double worst = 0;
    for (const Vec6 &wrist : {Vec6{0, 0, 0, 0.4, -0.3, 1.0}, Vec6{0, 0, 0, -0.7, -1.2, -2.0},
                              Vec6{0, 0, 0, 1.2, -2.0, 0.5}}) {
      Vec6 target;
      for (int j = 0; j < 6; j++) target[j] = cfg.q0[j] + wrist[j];
      V6 mean = V6::Zero();
      for (int k = 0; k < 3000; k++) {
        r.sense();
        Vec6 qd{};
        for (int j = 0; j < 6; j++) qd[j] = std::clamp(20.0 * (target[j] - r.robot().q[j]), -2.5, 2.5);
        r.cycle(hwCommand(true, true, qd));
        if (k >= 1500) mean += v6(r.out().wrench_base_unfiltered) / 1500;  // standing: average the noise
      }
      worst = std::max(worst, mean.head<3>().norm());
    }
    std::printf("[ heindl   ] noise %.2f N: compensated with the estimate at 3 new poses (1.5 s means): |F| <= %.4f N\n",
                noise, worst);
    EXPECT_LT(worst, 0.02 + 0.08 * noise);
  }
}

TEST(FtsCalib, ProcedureStateMachine) {
  modicas_config cfg;
  config_defaults(&cfg);
  const pa10_kin_params kp = modelKin();
  kin_pose ee_T_s;
  kin_pose_identity(&ee_T_s);
  tool_calib_plan plan;
  ASSERT_EQ(tool_calib_plan_default(&plan, &kp, &ee_T_s, cfg.q0, cfg.q_min, cfg.q_max, cfg.joint_margin),
            TOOL_CALIB_OK);
  plan.n_poses = 3;
  plan.settle_s = 0.1;
  plan.collect_s = 0.2;
  tool_calib_run run;
  tool_calib_run_begin(&run, &plan);
  EXPECT_EQ(run.phase, TOOL_CALIB_MOVE);
  tool_calib_result res;
  EXPECT_EQ(tool_calib_run_finish(&run, &res), TOOL_CALIB_EINVAL);
  const double w[6] = {0, 0, -5, 0, 0, 0};
  double t = 0;
  for (int k = 0; k < 3; k++) {
    ASSERT_EQ(tool_calib_run_target(&run), run.plan.q[k]);
    EXPECT_EQ(tool_calib_run_sample(&run, t, plan.q[k], w), TOOL_CALIB_OK);  // moving: ignored
    EXPECT_EQ(run.acc.n, k * 200);
    EXPECT_EQ(tool_calib_run_arrived(&run, t), TOOL_CALIB_OK);
    EXPECT_EQ(tool_calib_run_arrived(&run, t), TOOL_CALIB_EINVAL) << "only once";
    for (int i = 0; i < 400; i++, t += 0.001) tool_calib_run_sample(&run, t, plan.q[k], w);
  }
  EXPECT_EQ(run.phase, TOOL_CALIB_DONE);
  EXPECT_EQ(tool_calib_run_target(&run), nullptr);
  EXPECT_NEAR(run.acc.n, 600, 3);
  EXPECT_NE(tool_calib_run_finish(&run, &res), TOOL_CALIB_EINVAL);
  // a non-finite sample fails the run (sticky)
  tool_calib_run_begin(&run, &plan);
  tool_calib_run_arrived(&run, 0);
  const double bad[6] = {NAN, 0, 0, 0, 0, 0};
  EXPECT_EQ(tool_calib_run_sample(&run, 0.5, plan.q[0], bad), TOOL_CALIB_EINVAL);
  EXPECT_EQ(run.phase, TOOL_CALIB_FAILED);
  EXPECT_EQ(tool_calib_run_sample(&run, 0.6, plan.q[0], w), TOOL_CALIB_EINVAL);
  EXPECT_EQ(tool_calib_run_target(&run), nullptr);
}

// ---------------------------------------------------------------------------
// Files and configuration

TEST(FtsCalib, ToolFileRoundTripAndHplFtsLoadsIt) {
  tool_calib_result res;
  std::memset(&res, 0, sizeof res);
  res.mass = 0.81234567;
  res.com_s[0] = 0.0121;
  res.com_s[1] = -0.0079;
  res.com_s[2] = 0.0451;
  for (int i = 0; i < 6; i++) res.bias[i] = 0.1 * (i + 1) - 0.35;
  res.n = 12000;
  kin_pose ee_T_s;
  kin_pose_identity(&ee_T_s);
  ee_T_s.p.v[2] = 0.03;
  // The host writes the record (tool_calib_format_tool, host_tools/modicas),
  // the firmware reads it (fts_tool_parse via HPL-FTS's configuration).
  static_assert(TOOL_CALIB_NAME_LEN == FTS_TOOL_NAME_LEN, "the tool record's name length");
  tool_calib_tool t;
  tool_calib_to_tool(&res, &ee_T_s, "drill-guide", &t);
  EXPECT_NEAR(t.com[2], 0.0751, 1e-15) << "sensor frame -> flange frame";
  char extra[256], text[1024];
  ASSERT_EQ(tool_calib_format_quality(&res, 12, extra, sizeof extra), TOOL_CALIB_OK);
  ASSERT_EQ(tool_calib_format_tool(&t, extra, text, sizeof text), TOOL_CALIB_OK);
  char small[40];
  EXPECT_EQ(tool_calib_format_tool(&t, extra, small, sizeof small), TOOL_CALIB_ESPACE);
  // ... the same text as the firmware's own writer of the record
  fts_tool ft;
  fts_tool_zero(&ft);
  std::snprintf(ft.name, sizeof ft.name, "%s", t.name);
  ft.mass = t.mass;
  std::memcpy(ft.com, t.com, sizeof ft.com);
  std::memcpy(ft.bias, t.bias, sizeof ft.bias);
  ft.has_bias = t.has_bias;
  char fw_text[1024];
  ASSERT_EQ(fts_tool_format(&ft, extra, fw_text, sizeof fw_text), FTS_TOOL_OK);
  EXPECT_STREQ(text, fw_text);
  t.mass = NAN;
  EXPECT_EQ(tool_calib_format_tool(&t, extra, small, sizeof small), TOOL_CALIB_EINVAL);
  t.mass = ft.mass;
  const std::string path = tempPath("modicas_tool.ini");
  writeFile(path, text);

  modicas_config cfg;
  config_defaults(&cfg);
  std::snprintf(cfg.fts_tool_file, sizeof cfg.fts_tool_file, "%s", path.c_str());
  hpl_fts_params p;
  char err[256] = "";
  ASSERT_EQ(hpl_fts_params_from_config(&cfg, 0.001, &p, err, sizeof err), 0) << err << "\n" << text;
  EXPECT_STREQ(p.tool.name, "drill-guide");
  EXPECT_NEAR(p.tool.mass, t.mass, 1e-9);
  for (int i = 0; i < 3; i++) EXPECT_NEAR(p.tool.com[i], t.com[i], 1e-11);
  EXPECT_EQ(p.tool.has_bias, 1);
  for (int i = 0; i < 6; i++) EXPECT_NEAR(p.tool.bias[i], t.bias[i], 1e-9);
  EXPECT_NEAR(p.cutoff_hz, 4.5, 0);
  // without a file: [tool] mass_kg / com_mm, no bias
  cfg.fts_tool_file[0] = '\0';
  ASSERT_EQ(hpl_fts_params_from_config(&cfg, 0.001, &p, err, sizeof err), 0) << err;
  EXPECT_EQ(p.tool.mass, cfg.tool_mass);
  EXPECT_EQ(p.tool.has_bias, 0);

  // errors name the file, the line and the key
  fts_tool u;
  EXPECT_EQ(fts_tool_parse("[tool]\nmass_kg = 0.5\n", "a.ini", &u, err, sizeof err), FTS_TOOL_EPARSE);
  EXPECT_STREQ(err, "a.ini: [tool] needs mass_kg and com_mm");
  EXPECT_EQ(fts_tool_parse("[tool]\nmass_kg = 0.5\ncom_mm = 1 2\n", "a.ini", &u, err, sizeof err),
            FTS_TOOL_EPARSE);
  EXPECT_STREQ(err, "a.ini:3: [tool] com_mm: expected 3 numbers, got '1 2'");
  EXPECT_EQ(fts_tool_parse("[tool]\nmass_kg = 25\ncom_mm = 0 0 0\n", "a.ini", &u, err, sizeof err),
            FTS_TOOL_EINVAL);
  EXPECT_EQ(fts_tool_parse("[tool]\nweight = 1\n", "a.ini", &u, err, sizeof err), FTS_TOOL_EPARSE);
  EXPECT_STREQ(err, "a.ini:2: [tool] weight: unknown key");
  EXPECT_EQ(fts_tool_parse("[tool]\nmass_kg = 1\ncom_mm = 0 0 0\nbias_n = 1 2 3\n", "a.ini", &u, err, sizeof err),
            FTS_TOOL_EPARSE);
  EXPECT_EQ(fts_tool_parse("[tol]\nmass_kg = 1\n", "a.ini", &u, err, sizeof err), FTS_TOOL_EPARSE);
  cfg.fts_tool_file[0] = '\0';
  std::snprintf(cfg.fts_tool_file, sizeof cfg.fts_tool_file, "/nonexistent/tool.ini");
  EXPECT_EQ(hpl_fts_params_from_config(&cfg, 0.001, &p, err, sizeof err), -1);
  EXPECT_NE(std::string(err).find("[fts] tool_file: /nonexistent/tool.ini: cannot open"), std::string::npos)
      << err;
}

TEST(FtsCalib, SensorCalibrationFile) {
  std::string text = "; an ATI-style matrix\n[sensor]\n";
  double C[6][6];
  for (int i = 0; i < 6; i++) {
    text += "row" + std::to_string(i + 1) + " =";
    for (int j = 0; j < 6; j++) text += " " + std::to_string(i == j ? 1.5 + i : 0.01 * (i - j));
    text += "\n";
  }
  char err[256];
  ASSERT_EQ(fts_calib_parse(text.c_str(), "s.ini", C, err, sizeof err), FTS_TOOL_OK) << err;
  EXPECT_NEAR(C[2][2], 3.5, 1e-12);
  EXPECT_NEAR(C[0][4], -0.04, 1e-12);
  const std::string path = tempPath("modicas_sensor.ini");
  writeFile(path, text);
  modicas_config cfg;
  config_defaults(&cfg);
  std::snprintf(cfg.fts_calib_file, sizeof cfg.fts_calib_file, "%s", path.c_str());
  hpl_fts_params p;
  ASSERT_EQ(hpl_fts_params_from_config(&cfg, 0.001, &p, err, sizeof err), 0) << err;
  EXPECT_NEAR(p.calib[5][5], 6.5, 1e-12);
  EXPECT_EQ(fts_calib_parse("[sensor]\nrow1 = 1 0 0 0 0 0\n", "s.ini", C, err, sizeof err), FTS_TOOL_EPARSE);
  EXPECT_STREQ(err, "s.ini: [sensor] needs row1 .. row6");
  std::string sing = "[sensor]\n";
  for (int i = 1; i <= 6; i++) sing += "row" + std::to_string(i) + " = 1 1 1 1 1 1\n";
  EXPECT_EQ(fts_calib_parse(sing.c_str(), "s.ini", C, err, sizeof err), FTS_TOOL_EINVAL);
  EXPECT_EQ(fts_calib_parse("[sensor]\nrow7 = 1 0 0 0 0 0\n", "s.ini", C, err, sizeof err), FTS_TOOL_EPARSE);
}

// config/modicasd.ini documents the [fts] keys with the built-in defaults.
TEST(FtsConfig, ShippedFileHasTheDefaults) {
  modicas_config d, f;
  config_defaults(&d);
  config_defaults(&f);
  char err[256];
  ASSERT_EQ(config_load(&f, MODICAS_SOURCE_DIR "/config/modicasd.ini", err, sizeof err), 0) << err;
  EXPECT_STREQ(f.fts_calib_file, "");
  EXPECT_STREQ(f.fts_tool_file, "");
  for (int i = 0; i < 6; i++) EXPECT_NEAR(f.fts_sensor[i], d.fts_sensor[i], 1e-15) << i;
  EXPECT_EQ(f.fts_mean_samples, d.fts_mean_samples);
  EXPECT_EQ(f.fts_filter_order, d.fts_filter_order);
  EXPECT_EQ(f.fts_cutoff_hz, d.fts_cutoff_hz);
  EXPECT_EQ(f.fts_tare_time, d.fts_tare_time);
  EXPECT_EQ(f.fts_bias_tau, d.fts_bias_tau);
  EXPECT_EQ(f.fts_bias_gate_f, d.fts_bias_gate_f);
  EXPECT_EQ(f.fts_bias_gate_t, d.fts_bias_gate_t);
  EXPECT_EQ(f.fts_overload_f, d.fts_overload_f);
  EXPECT_EQ(f.fts_overload_t, d.fts_overload_t);
  EXPECT_EQ(f.fts_range_f, d.fts_range_f);
  EXPECT_EQ(f.fts_range_t, d.fts_range_t);
  EXPECT_NEAR(f.fts_stale_time, d.fts_stale_time, 1e-15);
  // and HPL-FTS's own defaults are the same
  hpl_fts_params p, q;
  ASSERT_EQ(hpl_fts_params_from_config(&f, 0.001, &p, err, sizeof err), 0) << err;
  hpl_fts_params_default(&q, 0.001);
  EXPECT_EQ(p.cutoff_hz, q.cutoff_hz);
  EXPECT_EQ(p.filter_order, q.filter_order);
  EXPECT_EQ(p.tare_s, q.tare_s);
  EXPECT_EQ(p.bias_tau_s, q.bias_tau_s);
  EXPECT_EQ(p.stale_s, q.stale_s);
  EXPECT_NEAR(p.ee_T_sensor.p.v[2], q.ee_T_sensor.p.v[2], 1e-15);
}

TEST(FtsConfig, FtsKeysAreReadAndChecked) {
  modicas_config c;
  config_defaults(&c);
  char err[256];
  ASSERT_EQ(config_load_string(&c,
                               "[fts]\ncutoff_hz = 3\nfilter_order = 2\nsensor_mm = 0 0 40\n"
                               "tare_s = 0.5\nbias_tau_s = 10\noverload_n = 80\nstale_ms = 20\n"
                               "mean_samples = 4\n",
                               "t.ini", err, sizeof err),
            0)
      << err;
  EXPECT_EQ(c.fts_cutoff_hz, 3.0);
  EXPECT_EQ(c.fts_filter_order, 2);
  EXPECT_NEAR(c.fts_sensor[2], 0.04, 1e-15);
  EXPECT_NEAR(c.fts_stale_time, 0.02, 1e-15);
  hpl_fts_params p;
  ASSERT_EQ(hpl_fts_params_from_config(&c, 0.005, &p, err, sizeof err), 0) << err;
  EXPECT_EQ(p.mean_samples, 4);
  EXPECT_NEAR(p.ee_T_sensor.p.v[2], 0.04, 1e-15);
  EXPECT_EQ(p.overload_f, 80.0);
  // the cut-off must suit the loop rate: 200 Hz / divider 2 = 100 Hz
  EXPECT_EQ(config_load_string(&c, "[executive]\nrate_hz = 200\n[loops]\nhpl_fts_divider = 2\n[fts]\ncutoff_hz = 50\n",
                               "t.ini", err, sizeof err),
            -1);
  EXPECT_NE(std::string(err).find("cutoff_hz"), std::string::npos) << err;
  EXPECT_EQ(config_load_string(&c, "[fts]\nfilter_order = 5\n", "t.ini", err, sizeof err), -1);
  EXPECT_EQ(config_load_string(&c, "[fts]\nbias_tau_s = 0.001\n", "t.ini", err, sizeof err), -1);
}
