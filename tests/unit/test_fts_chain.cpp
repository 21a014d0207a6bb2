// test_fts_chain.cpp - HPL-FTS's signal chain (firmware/fts/hpl_fts.c) on
// both simulated HAL instances: calibration matrix, gravity compensation at
// random orientations, the hand's wrench against the plant's true wrench,
// tare and drift compensation under the plant's bias drift, the tremor
// filter on a trembling hand, the enabling switches, each sensor fault with
// its cause, and the outputs through the runtime.
//
// Oracles: the plant's true hand wrench (sim_true_wrench: at the TCP, base
// axes), the MuJoCo model's physics for the tool's dead load, Eigen for the
// frame changes, the filter's designed response.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "runtime_harness.hpp"
#include "test_fts_support.hpp"
#include "test_support.hpp"

using namespace fts_test;

namespace {

constexpr Vec6 kWork = {0.0, 0.5236, 1.5708, 0.0, 1.0472, 0.0};  // (0, 30, 90, 0, 60, 0) deg

// A tool unlike the model's default handle: 0.6 kg, centre of mass off the axis.
constexpr double kToolMass = 0.6;
constexpr double kToolCom[3] = {0.012, -0.008, 0.075};

hal_options toolOptions(const Vec6 &q0, uint64_t seed = 1) {
  hal_options o = plantOptions(q0, seed);
  o.tool_mass = kToolMass;
  for (int i = 0; i < 3; i++) o.tool_com[i] = kToolCom[i];
  return o;
}

double maxAbs(const V6 &v, int from, int n) { return v.segment(from, n).cwiseAbs().maxCoeff(); }

}  // namespace

// ---------------------------------------------------------------------------

// wrench_sensor = C raw for a general C (ideal instance: raw is exactly the
// hand's wrench at the sensor, computed here again with Eigen).
TEST(FtsChain, CalibrationMatrixIsAppliedToTheRawValues) {
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vec6 q0 = modicas_test::deg({10, 40, 70, 20, 50, -30});
  const double zero[3] = {0, 0, 0};
  hpl_fts_params p = exactParams(0.0, zero);
  Eigen::Matrix<double, 6, 6> C;
  for (int i = 0; i < 6; i++)
    for (int j = 0; j < 6; j++) C(i, j) = (i == j ? 2.0 + i : 0.0) + 0.3 * u(rng);
  for (int i = 0; i < 6; i++)
    for (int j = 0; j < 6; j++) p.calib[i][j] = C(i, j);
  p.range_f = 1e4;
  p.range_t = 1e3;
  Rig r(hal_find("ideal"), plantOptions(q0), p);
  ASSERT_EQ(r.rc(), HAL_OK);
  ASSERT_EQ(r.ftsRc(), HPL_FTS_OK);
  const Vec6 w = {3, -4, 5, 0.3, -0.2, 0.1};
  r.setHand(handWrench(w));
  r.cycle(hwCommand(false, false));
  ASSERT_EQ(r.exec(), HPL_FTS_OK);

  // the raw values the ideal sensor must give: sensor 30 mm, TCP 100 mm along flange z
  const Eigen::Matrix3d R = rotOf(r.fk().base_T_ee.R);
  const Eigen::Vector3d F(w[0], w[1], w[2]), T(w[3], w[4], w[5]);
  const Eigen::Vector3d arm = R * Eigen::Vector3d(0, 0, 0.07);
  V6 raw;
  raw << R.transpose() * F, R.transpose() * (T + arm.cross(F));
  const V6 expect = C * raw;
  EXPECT_LT((v6(r.out().wrench_sensor) - expect).cwiseAbs().maxCoeff(), 1e-12);
  // With the identity (the default) the reading is raw itself.
  hpl_fts_params p2 = exactParams(0.0, zero);
  ASSERT_EQ(hpl_fts_init(&r.fts(), &p2), HPL_FTS_OK);
  r.cycle(hwCommand(false, false), false);
  ASSERT_EQ(r.exec(), HPL_FTS_OK);
  EXPECT_LT((v6(r.out().wrench_sensor) - raw).cwiseAbs().maxCoeff(), 1e-12);
  // and the chain inverts the ideal sensor: the hand's wrench at the TCP, base axes
  EXPECT_LT((v6(r.out().wrench_base) - v6(w.data())).cwiseAbs().maxCoeff(), 1e-12);
  V6 w_tcp;
  const Eigen::Matrix3d Rt = rotOf(r.fk().base_T_tcp.R);
  w_tcp << Rt.transpose() * F, Rt.transpose() * T;
  EXPECT_LT((v6(r.out().wrench_tcp) - w_tcp).cwiseAbs().maxCoeff(), 1e-12);
}

// The plant with a 0.6 kg tool at 500 random sensor orientations: 10 random
// arm poses (one plant each), 50 random wrist configurations each (W1, W2,
// W3 give every orientation; the servo moves the wrist there, then the
// brakes lock the whole arm). No noise. With the hand off the compensated
// wrench is zero; then a random hand wrench on the handle reads as the
// plant's true wrench, at the TCP in base axes (wrench_base) and in TCP axes
// (wrench_tcp).
TEST(FtsChain, GravityCompensationAndTheHandsWrenchAt500RandomOrientations) {
  const auto t0 = std::chrono::steady_clock::now();
  std::mt19937_64 rng(0xF75);
  std::uniform_real_distribution<double> uf(-20, 20), ut(-2, 2), step(-0.7, 0.7);
  const double margin = 10 * modicas_test::kDeg;
  constexpr int kSettle = 50;
  double e_zero_f = 0, e_zero_t = 0, e_hand_f = 0, e_hand_t = 0, e_tcp = 0, gz_min = 1, gz_max = -1;
  int n = 0;
  long move_cycles = 0;
  for (int a = 0; a < 10; a++) {
    Vec6 q0;
    for (int j = 0; j < 6; j++) {
      const double lim = modicas_test::kLimitDeg[j] * modicas_test::kDeg - margin;
      q0[j] = std::uniform_real_distribution<double>(-lim, lim)(rng);
    }
    q0[1] *= 0.5;  // keep the arm well inside S2's range, the wrist does the rest
    Rig r(hal_find("mujoco"), toolOptions(q0), exactParams(kToolMass, kToolCom));
    ASSERT_EQ(r.rc(), HAL_OK) << a;
    Vec6 target = q0;
    for (int k = 0; k < 50; k++, n++) {
      // the next wrist configuration, within the limits
      for (int j = 3; j < 6; j++) {
        const double lim = modicas_test::kLimitDeg[j] * modicas_test::kDeg - margin;
        target[j] = std::clamp(target[j] + step(rng), -lim, lim);
      }
      hal_hand off;
      std::memset(&off, 0, sizeof off);
      r.setHand(off);
      for (int c = 0; c < 2000; c++) {  // P control of the wrist, arm held
        r.sense();
        Vec6 qd{};
        double e = 0;
        for (int j = 3; j < 6; j++) {
          qd[j] = std::clamp(80.0 * (target[j] - r.robot().q[j]), -8.0, 8.0);
          e = std::max(e, std::fabs(target[j] - r.robot().q[j]));
        }
        if (e < 5e-4 && c > 10) break;
        r.cycle(hwCommand(true, true, qd), false);
        move_cycles++;
      }
      r.cycles(hwCommand(true, false), kSettle, false);  // brakes: the arm stands
      hpl_fts_restart(&r.fts());                          // the filter starts at this sample
      ASSERT_EQ(r.exec(), HPL_FTS_OK);
      const V6 w0 = v6(r.out().wrench_base);
      e_zero_f = std::max(e_zero_f, maxAbs(w0, 0, 3));
      e_zero_t = std::max(e_zero_t, maxAbs(w0, 3, 3));
      const Eigen::Matrix3d Re = rotOf(r.fk().base_T_ee.R);
      gz_min = std::min(gz_min, Re(2, 2));
      gz_max = std::max(gz_max, Re(2, 2));

      const Vec6 w = {uf(rng), uf(rng), uf(rng), ut(rng), ut(rng), ut(rng)};
      r.setHand(handWrench(w));
      r.cycles(hwCommand(true, false), kSettle, false);
      hpl_fts_restart(&r.fts());
      ASSERT_EQ(r.exec(), HPL_FTS_OK);
      const Vec6 tw = r.trueWrench();
      EXPECT_LT(maxAbs(v6(tw.data()) - v6(w.data()), 0, 6), 1e-12) << "the true wrench is the given one";
      const V6 wb = v6(r.out().wrench_base), dw = wb - v6(tw.data());
      e_hand_f = std::max(e_hand_f, maxAbs(dw, 0, 3));
      e_hand_t = std::max(e_hand_t, maxAbs(dw, 3, 3));
      const Eigen::Matrix3d Rt = rotOf(r.fk().base_T_tcp.R);
      V6 wt;
      wt << Rt.transpose() * wb.head<3>(), Rt.transpose() * wb.tail<3>();
      e_tcp = std::max(e_tcp, (v6(r.out().wrench_tcp) - wt).cwiseAbs().maxCoeff());
    }
  }
  std::printf("[ gravity  ] %d orientations (flange z_z from %.2f to %.2f), 0.6 kg tool (load 5.89 N): "
              "compensated |F| <= %.1e N, |M| <= %.1e N m; with the hand: |F - true| <= %.1e N, "
              "|M - true| <= %.1e N m (%.2f s, %ld cycles moving)\n",
              n, gz_min, gz_max, e_zero_f, e_zero_t, e_hand_f, e_hand_t,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), move_cycles);
  EXPECT_EQ(n, 500);
  EXPECT_LT(gz_min, -0.95);
  EXPECT_GT(gz_max, 0.95);
  // Tolerance: what is left of the brake lock's settling (a stiff spring
  // that stopped the last motion), far above rounding.
  EXPECT_LT(e_zero_f, 1e-6);
  EXPECT_LT(e_zero_t, 1e-7);
  EXPECT_LT(e_hand_f, 1e-6);
  EXPECT_LT(e_hand_t, 1e-7);
  EXPECT_LT(e_tcp, 1e-12);
}

// The same hand wrench on both instances gives the same outputs (both carry
// the same tool, and the same compensation takes it out).
TEST(FtsChain, BothInstancesReadTheHandAlike) {
  const Vec6 q0 = modicas_test::deg({0, 30, 90, 20, 60, 45});
  const Vec6 w = {8, -5, 12, 0.4, 0.3, -0.5};
  V6 out[2];
  const char *names[2] = {"ideal", "mujoco"};
  for (int k = 0; k < 2; k++) {
    Rig r(hal_find(names[k]), toolOptions(q0), exactParams(kToolMass, kToolCom));
    ASSERT_EQ(r.rc(), HAL_OK);
    r.setHand(handWrench(w));
    r.cycles(hwCommand(false, false), 150, false);
    ASSERT_EQ(r.exec(), HPL_FTS_OK);
    out[k] = v6(r.out().wrench_base);
    EXPECT_LT((out[k] - v6(r.trueWrench().data())).cwiseAbs().maxCoeff(), 2e-6) << names[k];
  }
  EXPECT_LT((out[0] - out[1]).cwiseAbs().maxCoeff(), 2e-6);
}

// The ideal sensor carries the tool's weight as the plant's does: at rest,
// with the brakes holding the arm, its raw values equal MuJoCo's sensor (the
// oracle: MuJoCo's own dynamics, sensor site and tool body) at 20 random
// poses (0.2 s on the brakes first). Before, the ideal tool was weightless while the runtime's default
// configuration compensated a 0.15 kg tool: a phantom push of up to 2.9 N
// whenever the flange turned away from the pose of the tare.
TEST(FtsChain, IdealSensorCarriesTheToolsWeightAsThePlantDoes) {
  std::mt19937_64 rng(0x1DEA1);
  const double lo[6] = {-167, -81, -127, -180, -155, -180}, hi[6] = {167, 81, 127, 180, 155, 180};
  double e_f = 0, e_t = 0, f_min = 1e9;
  for (int n = 0; n < 20; n++) {
    Vec6 q0;
    for (int i = 0; i < 6; i++) q0[i] = std::uniform_real_distribution<double>(lo[i], hi[i])(rng) * modicas_test::kDeg;
    V6 raw[2];
    const char *names[2] = {"ideal", "mujoco"};
    for (int k = 0; k < 2; k++) {
      Rig r(hal_find(names[k]), toolOptions(q0), exactParams(kToolMass, kToolCom));
      ASSERT_EQ(r.rc(), HAL_OK) << names[k];
      r.cycles(hwCommand(false, false), 200, false);  // brakes on: the arm stands
      hal_fts_sample fs;
      ASSERT_EQ(hal_fts_read(r.inst(), &fs), HAL_OK) << names[k];
      raw[k] = v6(fs.raw);
    }
    e_f = std::max(e_f, maxAbs(raw[0] - raw[1], 0, 3));
    e_t = std::max(e_t, maxAbs(raw[0] - raw[1], 3, 3));
    f_min = std::min(f_min, raw[0].head<3>().norm());
  }
  std::printf("[ FtsChain ] ideal vs MuJoCo sensor at rest, 20 poses, 0.6 kg tool: |dF| %.2e N, |dT| %.2e N m\n",
              e_f, e_t);
  EXPECT_NEAR(f_min, kToolMass * 9.81, 1e-9) << "the weight's magnitude in every pose";
  // what is left is the plant's settling on its brakes (2.5e-6 N after 0.2 s);
  // a sensor offset or centre of mass wrong by 1 mm would show 6e-3 N m
  EXPECT_LT(e_f, 1e-5);
  EXPECT_LT(e_t, 1e-6);
}

// ---------------------------------------------------------------------------
// Bias: tare and drift

// A wrong start bias (as from an old tool file) is replaced by the tare:
// without it the output shows the error, with it the output is zero. A
// hand on the handle (a switch held) postpones the tare.
TEST(FtsChain, TareMeasuresTheBiasAndWaitsForTheHandleToBeReleased) {
  const double bias_old[6] = {1.0, -2.0, 0.5, 0.1, -0.05, 0.02};
  for (int tare = 0; tare < 2; tare++) {
    hpl_fts_params p = exactParams(kToolMass, kToolCom);
    p.tool.has_bias = 1;
    std::memcpy(p.tool.bias, bias_old, sizeof bias_old);
    p.tare_s = tare ? 0.2 : 0.0;
    Rig r(hal_find("mujoco"), toolOptions(kWork), p);
    ASSERT_EQ(r.rc(), HAL_OK);
    r.cycles(hwCommand(false, false), 150, false);
    hpl_fts_restart(&r.fts());
    if (tare) {
      hal_hand h = handWrench({0, 0, 0, 0, 0, 0}, 2);  // switch 2 held, no force
      h.mode = HAL_HAND_OFF;
      r.setHand(h);
      r.cycles(hwCommand(false, false), 300);
      EXPECT_FALSE(r.out().tared);
      EXPECT_FALSE(r.out().valid) << "no tare while the handle is held";
      h.switch_pressed = 0;
      r.setHand(h);
      r.cycles(hwCommand(false, false), 199);
      EXPECT_FALSE(r.out().valid);
    }
    r.cycles(hwCommand(false, false), 2);
    EXPECT_TRUE(r.out().valid);
    EXPECT_TRUE(r.out().tared);
    const V6 wb = v6(r.out().wrench_base_unfiltered);
    if (tare) {
      EXPECT_LT(wb.cwiseAbs().maxCoeff(), 2e-6);
      for (int i = 0; i < 6; i++) EXPECT_NEAR(r.out().bias[i], 0.0, 2e-6) << i;
    } else {
      EXPECT_GT(wb.head<3>().norm(), 2.0) << "the stale bias shows";
    }
  }
}

// The plant's bias does a random walk of 0.1 N/sqrt(s) (torques 0.01 N m /
// sqrt(s)) with 0.05 N of noise. For 30 s nobody holds the handle; then the
// hand pushes with the switch held. With drift tracking (tau 2 s)
// the compensated wrench stays near zero and the push reads right; without
// it (tare only) the error grows with the walk. (0.1 N/sqrt(s) is a steep
// drift; a real strain-gauge sensor drifts less, mostly with temperature.)
TEST(FtsChain, DriftCompensationFollowsThePlantsBiasDrift) {
  double rms[2] = {0, 0}, push_err[2] = {0, 0};
  for (int track = 0; track < 2; track++) {
    hal_options o = toolOptions(kWork, 5);
    o.fts_bias_drift = 0.1;
    o.fts_noise_sigma = 0.05;
    hpl_fts_params p = exactParams(kToolMass, kToolCom);
    p.tare_s = 0.5;
    p.bias_tau_s = track ? 2.0 : 0.0;
    Rig r(hal_find("mujoco"), o, p);
    ASSERT_EQ(r.rc(), HAL_OK);
    const hal_robot_command hold = hwCommand(true, true);
    r.cycles(hold, 15000);  // the servo holds the arm: still
    ASSERT_TRUE(r.out().valid);
    // the drift-tracking error over the next 15 s, from the filtered output
    double s2 = 0;
    int n = 0;
    for (int k = 0; k < 15000; k++) {
      r.cycle(hold);
      const V6 w = v6(r.out().wrench_base);
      s2 += w.head<3>().squaredNorm() / 3;
      n++;
    }
    rms[track] = std::sqrt(s2 / n);
    const Vec6 push = {6, -4, 10, 0, 0, 0};
    r.setHand(handWrench(push));
    r.cycles(hold, 600);  // the filter has settled (0.6 s), the bias drifted 0.08 N since
    EXPECT_TRUE(r.out().enabled);
    const V6 d = v6(r.out().wrench_base) - v6(r.trueWrench().data());
    push_err[track] = d.head<3>().norm();
  }
  std::printf("[ drift    ] 0.1 N/sqrt(s) walk, 15-30 s: rms force error, tare only %.3f N, tracking "
              "(tau 2 s) %.3f N; a 12.8 N push after it reads within %.3f / %.3f N (0.6 s into it)\n",
              rms[0], rms[1], push_err[0], push_err[1]);
  EXPECT_LT(rms[1], 0.15);
  EXPECT_LT(rms[1], 0.5 * rms[0]);
  EXPECT_LT(push_err[1], 0.4);
}

// A hand resting on the handle without a switch (3 N, beyond the 1 N gate)
// is not taken for drift.
TEST(FtsChain, DriftTrackerIgnoresAHandRestingOnTheHandle) {
  hpl_fts_params p = exactParams(kToolMass, kToolCom);
  p.tare_s = 0.1;
  p.bias_tau_s = 1.0;
  Rig r(hal_find("mujoco"), toolOptions(kWork), p);
  ASSERT_EQ(r.rc(), HAL_OK);
  r.cycles(hwCommand(true, true), 300, false);  // the servo takes the load after the brake release
  hpl_fts_restart(&r.fts());
  r.cycles(hwCommand(true, true), 500);
  ASSERT_TRUE(r.out().tared);
  r.setHand(handWrench({0, 0, -3, 0, 0, 0}, 0));
  r.cycles(hwCommand(true, true), 5000);
  EXPECT_FALSE(r.out().enabled);
  EXPECT_NEAR(r.out().wrench_base[2], -3.0, 1e-3);
  for (int i = 0; i < 6; i++) EXPECT_LT(std::fabs(r.out().bias[i]), 1e-3) << i;
}

// ---------------------------------------------------------------------------
// The tremor filter on the plant

// The hand holds the switch and pushes 5 N with a 0.5 N, 10 Hz tremor (the
// issue's hand model) on the braked arm: the unfiltered wrench swings by
// +-0.5 N, the filtered one by less than the designed -27.8 dB, and its mean
// is the push.
TEST(FtsChain, TremorOfTheHandIsFilteredOut) {
  Rig r(hal_find("mujoco"), toolOptions(kWork), exactParams(kToolMass, kToolCom));
  ASSERT_EQ(r.rc(), HAL_OK);
  hal_hand h = handWrench({0, 5, 0, 0, 0, 0});
  h.tremor_amp = 0.5;
  h.tremor_hz = 10.0;
  h.tremor_dir[0] = 1.0;
  r.setHand(h);
  r.cycles(hwCommand(false, false), 2000);
  double lo_u = 1e9, hi_u = -1e9, lo_f = 1e9, hi_f = -1e9, mean_y = 0;
  for (int k = 0; k < 1000; k++) {
    r.cycle(hwCommand(false, false));
    lo_u = std::min(lo_u, r.out().wrench_base_unfiltered[0]);
    hi_u = std::max(hi_u, r.out().wrench_base_unfiltered[0]);
    lo_f = std::min(lo_f, r.out().wrench_base[0]);
    hi_f = std::max(hi_f, r.out().wrench_base[0]);
    mean_y += r.out().wrench_base[1] / 1000;
  }
  double mag;
  ASSERT_EQ(fts_lowpass_response(&r.fts().lp.d, 10.0, &mag, nullptr), FTS_FILTER_OK);
  std::printf("[ tremor   ] 0.5 N at 10 Hz on the plant: unfiltered %.3f N peak-to-peak, filtered %.4f N "
              "(%.1f dB; designed %.1f dB)\n",
              hi_u - lo_u, hi_f - lo_f, 20 * std::log10((hi_f - lo_f) / (hi_u - lo_u)), 20 * std::log10(mag));
  EXPECT_NEAR(hi_u - lo_u, 1.0, 0.02);
  EXPECT_LT(hi_f - lo_f, 1.0 * mag * 1.05);
  EXPECT_NEAR(mean_y, 5.0, 1e-3);
}

// ---------------------------------------------------------------------------
// Switches and faults

TEST(FtsChain, EnablingSwitchesPassThroughOnBothInstances) {
  for (const char *name : {"ideal", "mujoco"}) {
    const double zero[3] = {0, 0, 0};
    Rig r(hal_find(name), toolOptions(kWork), exactParams(0.0, zero));
    ASSERT_EQ(r.rc(), HAL_OK);
    r.cycle(hwCommand(false, false));
    EXPECT_EQ(r.out().switches, 0);
    EXPECT_EQ(r.out().enabled, 0);
    for (uint8_t sw : {1, 2, 3, 0, 2}) {
      hal_hand h = handWrench({0, 0, 0, 0, 0, 0}, sw);
      h.mode = HAL_HAND_OFF;
      r.setHand(h);
      r.cycle(hwCommand(false, false), false);
      hal_fts_sample s;
      ASSERT_EQ(hal_fts_read(r.inst(), &s), HAL_OK);
      EXPECT_EQ(s.switches, sw) << name;
      r.cycle(hwCommand(false, false), false);
      ASSERT_EQ(r.exec(), HPL_FTS_OK);
      EXPECT_EQ(r.out().switches, sw) << name;
      EXPECT_EQ(r.out().enabled, sw != 0) << name;
    }
  }
}

TEST(FtsChain, EachSensorFaultGivesItsCauseAndIsSticky) {
  const double zero[3] = {0, 0, 0};
  char buf[160];
  for (const char *name : {"ideal", "mujoco"}) {
    SCOPED_TRACE(name);
    hpl_fts_params p = exactParams(0.0, zero);
    p.range_f = 300.0;
    Rig r(hal_find(name), toolOptions(kWork), p);
    ASSERT_EQ(r.rc(), HAL_OK);
    r.cycles(hwCommand(false, false), 10);
    ASSERT_EQ(r.out().fault, HPL_FTS_OK);
    EXPECT_EQ(r.fts().stale_limit, 5);

    // stale: 4 periods without a sample are tolerated, the 5th is a fault
    ASSERT_EQ(hal_sim_inject(r.inst(), HAL_INJECT_FTS_STALE, 4), HAL_OK);
    for (int k = 0; k < 6; k++) EXPECT_EQ(r.cycle(hwCommand(false, false)), HPL_FTS_OK) << k;
    ASSERT_EQ(hal_sim_inject(r.inst(), HAL_INJECT_FTS_STALE, 5), HAL_OK);
    int f = HPL_FTS_OK;
    for (int k = 0; k < 6 && f == HPL_FTS_OK; k++) f = r.cycle(hwCommand(false, false));
    EXPECT_EQ(f, HPL_FTS_E_STALE);
    EXPECT_FALSE(r.out().valid);
    hpl_fts_describe(&r.fts(), buf, sizeof buf);
    EXPECT_STREQ(buf, "force/torque sensor: no new sample for 5 ms");
    // sticky until the restart
    r.cycles(hwCommand(false, false), 3, false);
    EXPECT_EQ(r.exec(), HPL_FTS_E_STALE);
    hpl_fts_restart(&r.fts());
    EXPECT_EQ(r.cycle(hwCommand(false, false)), HPL_FTS_OK);

    // NaN
    ASSERT_EQ(hal_sim_inject(r.inst(), HAL_INJECT_FTS_NAN, 0), HAL_OK);
    r.cycle(hwCommand(false, false), false);
    EXPECT_EQ(r.exec(), HPL_FTS_E_NONFINITE);
    hpl_fts_describe(&r.fts(), buf, sizeof buf);
    EXPECT_STREQ(buf, "force/torque sensor: value not finite (raw channel 0)");
    hpl_fts_restart(&r.fts());

    // beyond the configured range (300 N), below the sensor's 500 N
    r.setHand(handWrench({0, 0, -400, 0, 0, 0}));
    r.cycle(hwCommand(false, false), false);
    EXPECT_EQ(r.exec(), HPL_FTS_E_RANGE);
    hpl_fts_describe(&r.fts(), buf, sizeof buf);
    EXPECT_NE(std::string(buf).find("beyond its measuring range (|F| = "), std::string::npos) << buf;
    std::printf("[ faults   ] %s: \"%s\"\n", name, buf);
    EXPECT_NEAR(r.out().fault_value, 400.0, 10.0);
    hpl_fts_restart(&r.fts());

    // the sensor's own saturation flag (the plant's 500 N range; the ideal
    // sensor never saturates)
    r.setHand(handWrench({0, 0, -600, 0, 0, 0}));
    r.cycle(hwCommand(false, false), false);
    const int want = std::string(name) == "mujoco" ? HPL_FTS_E_SATURATED : HPL_FTS_E_RANGE;
    EXPECT_EQ(r.exec(), want);
    hpl_fts_describe(&r.fts(), buf, sizeof buf);
    if (want == HPL_FTS_E_SATURATED) {
      EXPECT_NE(std::string(buf).find("saturated (|raw F| = "), std::string::npos) << buf;
      std::printf("[ faults   ] %s: \"%s\"\n", name, buf);
    }
    hpl_fts_restart(&r.fts());
    r.setHand(handWrench({0, 0, 0, 0, 0, 0}));
    r.cycle(hwCommand(false, false), false);
    EXPECT_EQ(r.exec(), HPL_FTS_OK);
    // the HAL read fails (here: the instance is closed)
    hal_close(r.inst());
    EXPECT_EQ(hpl_fts_exec(&r.fts(), r.inst(), &r.kin(), &r.fk()), HPL_FTS_E_HAL);
    hpl_fts_describe(&r.fts(), buf, sizeof buf);
    EXPECT_STREQ(buf, "force/torque sensor: read failed (HAL status -4)");
  }
}

TEST(FtsChain, ParametersAreChecked) {
  hpl_fts_params p;
  hpl_fts_params_default(&p, 0.001);
  char why[128];
  EXPECT_EQ(hpl_fts_params_check(&p, why, sizeof why), HPL_FTS_OK);
  hpl_fts_params b = p;
  b.cutoff_hz = 600;
  EXPECT_EQ(hpl_fts_params_check(&b, why, sizeof why), HPL_FTS_E_PARAM);
  EXPECT_NE(std::string(why).find("low-pass"), std::string::npos);
  b = p;
  b.ee_T_sensor.R.m[0][0] = 2;
  EXPECT_EQ(hpl_fts_params_check(&b, why, sizeof why), HPL_FTS_E_PARAM);
  b = p;
  b.tool.mass = -1;
  EXPECT_EQ(hpl_fts_params_check(&b, nullptr, 0), HPL_FTS_E_PARAM);
  b = p;
  b.bias_tau_s = 0.005;  // < 10 periods
  EXPECT_EQ(hpl_fts_params_check(&b, why, sizeof why), HPL_FTS_E_PARAM);
  b = p;
  b.mean_samples = 0;
  EXPECT_EQ(hpl_fts_params_check(&b, why, sizeof why), HPL_FTS_E_PARAM);
  hpl_fts f;
  EXPECT_EQ(hpl_fts_init(&f, &b), HPL_FTS_E_PARAM);
  EXPECT_EQ(f.p.mean_samples, 1) << "a refused set leaves the defaults";
  const double com[3] = {0, 0, 0.05};
  EXPECT_EQ(hpl_fts_set_tool(&f, 0.5, com), HPL_FTS_OK);
  EXPECT_EQ(f.p.tool.mass, 0.5);
  EXPECT_EQ(hpl_fts_set_tool(&f, NAN, nullptr), HPL_FTS_OK) << "keep both";
  EXPECT_EQ(f.p.tool.mass, 0.5);
  EXPECT_EQ(hpl_fts_set_tool(&f, 25.0, com), HPL_FTS_E_PARAM);
  EXPECT_NEAR(f.com_s[2], 0.02, 1e-15) << "com in the sensor frame, 30 mm below";
}

// ---------------------------------------------------------------------------
// Through the runtime (ideal HAL): the telemetry's wrench is HPL-FTS's
// wrench_tcp, a sensor fault names its cause, a tool given by SET reaches
// the compensation.
// Without a tool mass the reading is the hand alone.
TEST(FtsRuntime, TelemetryCarriesTheHandWrenchAndAFaultNamesItsCause) {
  using namespace modicas_test;
  RunResult r = runScenario("ideal",
                            "@0 INIT\n@1 START\n"
                            "t=0.5 HAND wrench 10 0 -5 0 0.5 0\n"
                            "t=2.0 GET wrench\n"
                            "t=2.1 FAULT fts-nan\n"
                            "t=2.5 EXIT\n",
                            [](modicas_config &c) { c.tool_mass = 0.0; });
  ASSERT_EQ(r.error, "");
  ASSERT_FALSE(r.tel.empty());
  const telemetry_sample *at = nullptr;
  for (const auto &s : r.tel)
    if (std::fabs(s.t - 2.0) < 1e-9) at = &s;
  ASSERT_NE(at, nullptr);
  // the TCP at q0 = (0, 30, 90, 0, 60, 0): R = Rx(180)
  const double expect[6] = {10, 0, 5, 0, -0.5, 0};
  for (int i = 0; i < 6; i++) EXPECT_NEAR(at->wrench[i], expect[i], 1e-6) << i;
  EXPECT_NE(r.faults & FAULT_FTS, 0u);
  EXPECT_NE(r.fault_reason.find("force/torque sensor: value not finite (raw channel 0)"), std::string::npos)
      << r.fault_reason;
}

// The runtime's default configuration (a 0.15 kg tool) on the ideal HAL: with
// no hand on the handle the wrench stays zero while PTP turns the flange
// over (W2 60 -> -30 deg, W3 0 -> 90 deg). Before the ideal sensor carried
// the tool's weight, the tare at START took the modelled weight as a bias
// and the reading after the turn was a phantom push of 1.47 N.
TEST(FtsRuntime, NoPhantomPushOnTheIdealHalWhenTheFlangeTurns) {
  using namespace modicas_test;
  RunResult r = runScenario("ideal",
                            "@0 INIT\n@1 START\n@2 UNLOCK\n"
                            "t=0.5 PTP 0 30 90 0 -30 90 wait\n"
                            "done+0.2 EXIT\n");
  ASSERT_EQ(r.error, "");
  ASSERT_EQ(r.final_state, SYS_EXIT);
  ASSERT_GT(r.tel.size(), 1000u);
  const telemetry_sample &end = r.tel.back();
  EXPECT_NEAR(end.q[4], -30 * kDeg, 1e-4) << "the flange turned";
  double wmax = 0;
  for (const auto &s : r.tel)
    for (int i = 0; i < 6; i++) wmax = std::max(wmax, std::fabs(s.wrench[i]));
  std::printf("[ FtsRuntime ] ideal HAL, 0.15 kg tool, PTP turning the flange: largest |wrench| %.2e\n", wmax);
  EXPECT_LT(wmax, 1e-9);
}
