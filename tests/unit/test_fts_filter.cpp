// test_fts_filter.cpp - the tremor low-pass and the moving mean of HPL-FTS
// (firmware/fts/fts_filter.c). Oracles: the closed-form magnitude of a
// bilinear-transformed Butterworth filter, |H|^2 = 1 / (1 + (tan(pi f/fs) /
// tan(pi fc/fs))^(2n)); the transfer function evaluated independently with
// std::complex (phase, finite-difference group delay); sinusoids run
// through the filter sample by sample. docs/fts.md quotes the printed table.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <vector>

extern "C" {
#include "fts/fts_filter.h"
}

namespace {

using cd = std::complex<double>;

// H(e^{jw}) from the coefficients, independently of fts_lowpass_response().
cd transfer(const fts_lowpass_design_t &d, double f) {
  const cd z1 = std::polar(1.0, -2.0 * M_PI * f / d.fs);  // z^-1
  cd h = 1.0;
  for (int s = 0; s < d.n_sections; s++) {
    const fts_biquad &q = d.sec[s];
    h *= (q.b0 + q.b1 * z1 + q.b2 * z1 * z1) / (1.0 + q.a1 * z1 + q.a2 * z1 * z1);
  }
  return h;
}

// Unwrapped phase derivative by central differences [s].
double groupDelayFd(const fts_lowpass_design_t &d, double f) {
  const double df = 1e-4;
  const double p1 = std::arg(transfer(d, f + df)), p0 = std::arg(transfer(d, f - df));
  double dp = p1 - p0;
  while (dp > M_PI) dp -= 2 * M_PI;
  while (dp < -M_PI) dp += 2 * M_PI;
  return -dp / (2 * M_PI * 2 * df);
}

// Runs a unit sinusoid through the filter for `seconds`; returns the peak
// of |y| over the last `window` seconds and the phase lag from a sine fit.
struct SineResult {
  double gain, lag_s;
};
SineResult runSine(const fts_lowpass_design_t &d, double f, double seconds, double window) {
  fts_lowpass lp;
  fts_lowpass_init(&lp, &d);
  fts_lowpass_reset(&lp);
  const int n = (int)std::lround(seconds * d.fs), n0 = n - (int)std::lround(window * d.fs);
  double ss = 0, sc = 0, peak = 0;
  for (int k = 0; k < n; k++) {
    const double t = k / d.fs, x = std::sin(2 * M_PI * f * t);
    double in[FTS_CH], out[FTS_CH];
    for (int c = 0; c < FTS_CH; c++) in[c] = x * (c + 1);  // each channel its own scale
    fts_lowpass_step(&lp, in, out);
    for (int c = 1; c < FTS_CH; c++) EXPECT_NEAR(out[c], out[0] * (c + 1), 1e-9 * (c + 1));
    if (k >= n0) {
      peak = std::max(peak, std::fabs(out[0]));
      ss += out[0] * std::sin(2 * M_PI * f * t);
      sc += out[0] * std::cos(2 * M_PI * f * t);
    }
  }
  // y = A sin(wt - phi): ss ~ A cos(phi) N/2, sc ~ -A sin(phi) N/2
  const double phi = std::atan2(-sc, ss);
  return {peak, phi / (2 * M_PI * f)};
}

double dB(double g) { return 20 * std::log10(g); }

}  // namespace

TEST(FtsFilter, ButterworthMagnitudeMatchesTheClosedFormForEveryOrder) {
  for (double fs : {200.0, 1000.0}) {
    for (int order = 1; order <= 4; order++) {
      for (double fc : {1.0, 4.5, 20.0}) {
        fts_lowpass_design_t d;
        ASSERT_EQ(fts_lowpass_design(&d, order, fc, fs), FTS_FILTER_OK);
        EXPECT_EQ(d.n_sections, (order + 1) / 2);
        const double kc = std::tan(M_PI * fc / fs);
        for (double f = 0; f < 0.5 * fs - 1e-9; f += fs / 997.0) {
          const double r = std::tan(M_PI * f / fs) / kc;
          const double expect = 1.0 / std::sqrt(1.0 + std::pow(r, 2 * order));
          double mag = -1, delay = -1;
          ASSERT_EQ(fts_lowpass_response(&d, f, &mag, &delay), FTS_FILTER_OK);
          EXPECT_NEAR(mag, expect, 1e-9) << "fs " << fs << " order " << order << " fc " << fc << " f " << f;
          EXPECT_NEAR(std::abs(transfer(d, f)), expect, 1e-9);
        }
        double m = 0;
        fts_lowpass_response(&d, fc, &m, nullptr);
        EXPECT_NEAR(dB(m), -3.0103, 1e-3) << "pre-warped: -3 dB exactly at fc";
      }
    }
  }
}

TEST(FtsFilter, GroupDelayMatchesTheDerivativeOfThePhase) {
  for (double fs : {200.0, 1000.0}) {
    for (int order = 1; order <= 4; order++) {
      fts_lowpass_design_t d;
      ASSERT_EQ(fts_lowpass_design(&d, order, 4.5, fs), FTS_FILTER_OK);
      for (double f : {0.2, 1.0, 2.0, 4.5, 10.0, 30.0}) {
        double delay = 0;
        ASSERT_EQ(fts_lowpass_response(&d, f, nullptr, &delay), FTS_FILTER_OK);
        EXPECT_NEAR(delay, groupDelayFd(d, f), 1e-6) << "fs " << fs << " order " << order << " f " << f;
      }
    }
  }
}

// The numbers docs/fts.md gives for the default (4th order, 4.5 Hz) and the
// 2nd-order alternative, at the thesis's 200 Hz and at 1 kHz: attenuation
// in the tremor band measured with sinusoids through the filter, group
// delay at 1 Hz, step overshoot.
TEST(FtsFilter, DefaultFilterTakesOutTremorAndKeepsGuidanceResponsive) {
  struct Case {
    int order;
    double fc, min_db_8, min_db_10, min_db_12;
  };
  const Case cases[] = {{4, 4.5, 19.9, 27.0, 33.5}, {2, 2.5, 10.0, 20.0, 26.0}};
  for (const Case &c : cases) {
    for (double fs : {200.0, 1000.0}) {
      fts_lowpass_design_t d;
      ASSERT_EQ(fts_lowpass_design(&d, c.order, c.fc, fs), FTS_FILTER_OK);
      double att[3], meas[3];
      const double fb[3] = {8, 10, 12};
      for (int i = 0; i < 3; i++) {
        double m;
        fts_lowpass_response(&d, fb[i], &m, nullptr);
        att[i] = -dB(m);
        const SineResult r = runSine(d, fb[i], 4.0, 1.0);
        meas[i] = -dB(r.gain);
        EXPECT_NEAR(meas[i], att[i], 0.05) << "measured vs designed, " << fb[i] << " Hz";
      }
      EXPECT_GE(meas[0], c.min_db_8);
      EXPECT_GE(meas[1], c.min_db_10);
      EXPECT_GE(meas[2], c.min_db_12);
      // pass band: guidance motions up to 1-2 Hz
      double g05, g1, g2, gd1, gd0;
      fts_lowpass_response(&d, 0.5, &g05, nullptr);
      fts_lowpass_response(&d, 1.0, &g1, &gd1);
      fts_lowpass_response(&d, 2.0, &g2, nullptr);
      fts_lowpass_response(&d, 0.0, nullptr, &gd0);
      const SineResult s1 = runSine(d, 1.0, 8.0, 4.0);
      EXPECT_NEAR(s1.gain, g1, 2e-3);
      if (c.order == 4) {
        EXPECT_GT(g2, 0.998) << "flat to 2 Hz";
        EXPECT_LT(gd1, 0.10) << "group delay at 1 Hz below 100 ms";
      }
      // step: the output starts at the first input (no transient), then overshoots
      fts_lowpass lp;
      fts_lowpass_init(&lp, &d);
      fts_lowpass_reset(&lp);
      double in[FTS_CH] = {2, 2, 2, 2, 2, 2}, out[FTS_CH];
      fts_lowpass_step(&lp, in, out);
      EXPECT_DOUBLE_EQ(out[0], 2.0) << "primed to the first sample";
      for (int k = 0; k < 100; k++) {
        fts_lowpass_step(&lp, in, out);
        EXPECT_NEAR(out[3], 2.0, 1e-9) << "constant input stays constant (DC gain 1 to rounding)";
      }
      double peak = 0, t90 = -1;
      for (auto &x : in) x = 3.0;  // a 1 N step
      for (int k = 0; k < (int)(3 * fs); k++) {
        fts_lowpass_step(&lp, in, out);
        peak = std::max(peak, out[0] - 2.0);
        if (t90 < 0 && out[0] - 2.0 >= 0.9) t90 = (k + 1) / fs;
      }
      EXPECT_NEAR(out[0], 3.0, 1e-9);
      std::printf("[ filter   ] order %d fc %.1f Hz at %4.0f Hz: 8/10/12 Hz %.1f/%.1f/%.1f dB (measured "
                  "%.1f/%.1f/%.1f); 0.5/1/2 Hz %.3f/%.3f/%.3f dB; group delay 0/1 Hz %.1f/%.1f ms, "
                  "1 Hz sine lag %.1f ms; step: 90 %% at %.0f ms, overshoot %.1f %%\n",
                  c.order, c.fc, fs, att[0], att[1], att[2], meas[0], meas[1], meas[2], dB(g05), dB(g1),
                  dB(g2), gd0 * 1e3, gd1 * 1e3, s1.lag_s * 1e3, t90 * 1e3, 100 * peak - 100);
    }
  }
}

TEST(FtsFilter, OffAndInvalidDesigns) {
  fts_lowpass_design_t d;
  ASSERT_EQ(fts_lowpass_design(&d, 4, 0.0, 1000.0), FTS_FILTER_OK);  // off
  fts_lowpass lp;
  fts_lowpass_init(&lp, &d);
  double in[FTS_CH] = {1, -2, 3, -4, 5, -6}, out[FTS_CH];
  for (int k = 0; k < 3; k++) {
    fts_lowpass_step(&lp, in, out);
    for (int c = 0; c < FTS_CH; c++) EXPECT_EQ(out[c], in[c]);
    in[0] += 1;
  }
  EXPECT_EQ(fts_lowpass_design(&d, 0, 4.5, 1000.0), FTS_FILTER_EINVAL);
  EXPECT_EQ(fts_lowpass_design(&d, 5, 4.5, 1000.0), FTS_FILTER_EINVAL);
  EXPECT_EQ(fts_lowpass_design(&d, 4, 90.0, 200.0), FTS_FILTER_EINVAL);  // >= 0.45 fs
  EXPECT_EQ(fts_lowpass_design(&d, 4, -1.0, 200.0), FTS_FILTER_EINVAL);
  EXPECT_EQ(fts_lowpass_design(&d, 4, NAN, 200.0), FTS_FILTER_EINVAL);
  EXPECT_EQ(fts_lowpass_design(&d, 4, 4.5, 0.0), FTS_FILTER_EINVAL);
  EXPECT_EQ(d.order, 0) << "a refused design is 'off'";
  ASSERT_EQ(fts_lowpass_design(&d, 4, 4.5, 200.0), FTS_FILTER_OK);
  EXPECT_EQ(fts_lowpass_response(&d, 101.0, nullptr, nullptr), FTS_FILTER_EINVAL);
}

TEST(FtsFilter, MovingMeanAveragesTheLastSamples) {
  fts_mean m;
  EXPECT_EQ(fts_mean_init(&m, 0), FTS_FILTER_EINVAL);
  EXPECT_EQ(fts_mean_init(&m, FTS_MEAN_MAX + 1), FTS_FILTER_EINVAL);
  ASSERT_EQ(fts_mean_init(&m, 4), FTS_FILTER_OK);
  std::vector<double> xs = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  for (size_t k = 0; k < xs.size(); k++) {
    double in[FTS_CH], out[FTS_CH];
    for (int c = 0; c < FTS_CH; c++) in[c] = xs[k] * (c + 1);
    fts_mean_step(&m, in, out);
    const size_t lo = k >= 3 ? k - 3 : 0;
    double e = 0;
    for (size_t j = lo; j <= k; j++) e += xs[j];
    e /= (double)(k - lo + 1);
    for (int c = 0; c < FTS_CH; c++) EXPECT_NEAR(out[c], e * (c + 1), 1e-12) << k;
  }
  fts_mean_reset(&m);
  double in[FTS_CH] = {7, 7, 7, 7, 7, 7}, out[FTS_CH];
  fts_mean_step(&m, in, out);
  EXPECT_EQ(out[0], 7.0) << "after a reset the history is gone";
}
