// Tests of OnlineMetrics against analytic signals.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "output/metrics.hpp"

namespace pztsim::output {
namespace test_metrics {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

constexpr double kStep = 500e-9;
constexpr double kBand = 30e-9;

/// Feeds y(t) on a uniform grid [t0, t1] with n intervals, r = step, u = 0.
template <class F>
Metrics run_uniform(double step, double t0, double t1, int n, F y, double band = kBand) {
  OnlineMetrics m(step, band);
  for (int k = 0; k <= n; ++k) {
    const double t = t0 + (t1 - t0) * k / n;
    m.add(t, y(t), step, 0.0, false);
  }
  return m.finish();
}

TEST(OnlineMetrics, ExponentialApproachSettlesAtTheAnalyticCrossing) {
  const double tau = 1e-3;
  const double T = tau * std::log(kStep / kBand);  // s·e^{−T/τ} = δ
  const double dt = 1e-6;
  const int n = 10000;  // 10 ms
  const Metrics m =
      run_uniform(kStep, 0.0, n * dt, n, [&](double t) { return kStep * (1 - std::exp(-t / tau)); });
  ASSERT_TRUE(m.settled);
  // Linear interpolation of the convex e(t) = s·e^{−t/τ}: the chord lies above
  // the curve by at most e·dt²/(8τ²), a time error of at most dt²/(8τ).
  const double bound = dt * dt / (8 * tau);
  EXPECT_NEAR(m.settling_time_s, T, 1.01 * bound) << "T = " << T;
  EXPECT_GE(m.settling_time_s, T - 1e-15);  // the chord reaches δ later than the curve
  EXPECT_DOUBLE_EQ(m.overshoot, 0.0);
  // ∫ s·e^{−t/τ} dt over [0, 10 ms]; trapezoid error ≤ dt²/12·∫|e''| = dt²·s/(12τ).
  const double iae = kStep * tau * (1 - std::exp(-n * dt / tau));
  EXPECT_NEAR(m.iae, iae, dt * dt * kStep / (12 * tau) * 1.01);
  EXPECT_EQ(m.switches, 0);
  EXPECT_DOUBLE_EQ(m.band_m, kBand);
  EXPECT_DOUBLE_EQ(m.saturated_time_s, 0.0);
}

TEST(OnlineMetrics, CoarseGridInterpolatesTheEntryLinearly) {
  // Samples 0.25 ms apart: the entry must lie between the last sample outside
  // and the first inside, where the chord crosses δ.
  const double tau = 1e-3, dt = 0.25e-3;
  const auto y = [&](double t) { return kStep * (1 - std::exp(-t / tau)); };
  const Metrics m = run_uniform(kStep, 0.0, 40 * dt, 40, y);
  const double T = tau * std::log(kStep / kBand);
  const double t0 = std::floor(T / dt) * dt, t1 = t0 + dt;
  const double e0 = kStep - y(t0), e1 = kStep - y(t1);
  const double expected = t0 + dt * (e0 - kBand) / (e0 - e1);
  ASSERT_TRUE(m.settled);
  EXPECT_NEAR(m.settling_time_s, expected, 1e-15);
  EXPECT_NEAR(m.settling_time_s, T, dt * dt / (8 * tau));
}

TEST(OnlineMetrics, LeavingTheBandLateMovesTheSettlingTime) {
  // Piecewise-linear error: enters at 0.875 ms, leaves with a bump to 50 nm
  // at 7.1 ms, back inside at 7.14 ms (exact for linear pieces).
  const auto e = [](double t) {
    if (t <= 1e-3) return 100e-9 - 80e-9 * t / 1e-3;                  // 100 nm → 20 nm at 1 ms
    if (t <= 7.0e-3) return 20e-9 * (1 - (t - 1e-3) / 6e-3);          // → 0 at 7 ms
    if (t <= 7.1e-3) return 50e-9 * (t - 7.0e-3) / 0.1e-3;            // bump up
    if (t <= 7.2e-3) return 50e-9 * (7.2e-3 - t) / 0.1e-3;            // and down
    return 0.0;
  };
  std::vector<double> grid;
  for (int k = 0; k <= 100; ++k) grid.push_back(k * 0.1e-3);  // 0 … 10 ms, includes the kinks
  OnlineMetrics early(kStep, kBand);
  OnlineMetrics m(kStep, kBand);
  for (const double t : grid) {
    m.add(t, kStep + e(t), kStep, 0, false);
    if (t < 6e-3) early.add(t, kStep + e(t), kStep, 0, false);
  }
  const Metrics me = early.finish();
  ASSERT_TRUE(me.settled);
  // The last sample outside is 0.8 ms (e = 36 nm), the first inside 0.9 ms
  // (28 nm): the chord crosses 30 nm at 0.875 ms.
  EXPECT_NEAR(me.settling_time_s, 0.875e-3, 1e-15);
  const Metrics mm = m.finish();
  ASSERT_TRUE(mm.settled);
  // Last sample outside: 7.1 ms (50 nm); first inside 7.2 ms (0); the chord
  // reaches 30 nm at 7.1 + 0.1·20/50 ms.
  EXPECT_NEAR(mm.settling_time_s, 7.14e-3, 1e-15);
}

TEST(OnlineMetrics, EndingOutsideTheBandIsNotSettled) {
  // Settles, then drifts out linearly and ends outside.
  OnlineMetrics m(kStep, kBand);
  for (int k = 0; k <= 100; ++k) {
    const double t = k * 1e-4;
    const double e = t < 5e-3 ? 0.0 : 40e-9 * (t - 5e-3) / 5e-3;  // 40 nm at the end
    m.add(t, kStep + e, kStep, 0, false);
  }
  const Metrics r = m.finish();
  EXPECT_FALSE(r.settled);
  EXPECT_TRUE(std::isnan(r.settling_time_s));
}

TEST(OnlineMetrics, InsideFromTheFirstSampleSettlesAtTheFirstSample) {
  OnlineMetrics m(kStep, kBand);
  for (int k = 0; k <= 10; ++k) m.add(0.5 + k * 0.1, kStep + 10e-9, kStep, 0, false);
  const Metrics r = m.finish();
  ASSERT_TRUE(r.settled);
  EXPECT_DOUBLE_EQ(r.settling_time_s, 0.5);
}

TEST(OnlineMetrics, EntryAtAGuardEventIsTheEventTime) {
  // Outside before the event, inside after it, at the same t.
  OnlineMetrics m(kStep, kBand);
  m.add(0.0, 0.0, kStep, 0, false);
  m.add(1e-3, kStep - 100e-9, kStep, 0, false);
  m.add(1e-3, kStep - 10e-9, kStep, 0, false);
  m.add(2e-3, kStep, kStep, 0, false);
  const Metrics r = m.finish();
  ASSERT_TRUE(r.settled);
  EXPECT_DOUBLE_EQ(r.settling_time_s, 1e-3);
}

TEST(OnlineMetrics, ExactlyOnTheBandEdgeCountsAsInside) {
  OnlineMetrics m(kStep, kBand);
  m.add(0.0, kStep - 2 * kBand, kStep, 0, false);
  m.add(1.0, kStep - kBand, kStep, 0, false);
  const Metrics r = m.finish();
  ASSERT_TRUE(r.settled);
  EXPECT_NEAR(r.settling_time_s, 1.0, 1e-12);  // the chord reaches the edge at the sample
}

TEST(OnlineMetrics, IaeOfARampCrossingZeroIsExact) {
  // e = t − 1 on [0, 3]: ∫|e| = 1/2 + 2 = 2.5; the zero crossing lies inside
  // the interval [0.7, 3].
  OnlineMetrics m(1.0, 0.1);
  for (const double t : {0.0, 0.7, 3.0}) m.add(t, 1.0 + (t - 1), 1.0, 0, false);
  EXPECT_NEAR(m.finish().iae, 2.5, 1e-15);
  // A negative-to-positive crossing, unequal pieces: e = 2t − 1 on [0, 2] →
  // ∫|e| = 1/4 + 9/4 = 2.5.
  OnlineMetrics m2(1.0, 0.1);
  for (const double t : {0.0, 2.0}) m2.add(t, 1.0 + (2 * t - 1), 1.0, 0, false);
  EXPECT_NEAR(m2.finish().iae, 2.5, 1e-15);
}

TEST(OnlineMetrics, IaeOfAbsSineConvergesToFour) {
  // ∫_0^{2π} |sin t| dt = 4, with a grid that does not hit the zero at π.
  const int n = 2001;
  const double T = 2 * std::numbers::pi;
  OnlineMetrics m(1.0, 0.1);
  for (int k = 0; k <= n; ++k) {
    const double t = T * k / n;
    m.add(t, 1.0 + std::sin(t), 1.0, 0, false);
  }
  const double h = T / n;
  // Trapezoid error ≤ h²/12·∫|e''| = h²/12·4, plus the split crossing (exact for lines).
  EXPECT_NEAR(m.finish().iae, 4.0, h * h / 12 * 4 * 1.01);
}

TEST(OnlineMetrics, OvershootOfADampedOscillationMatchesTheAnalyticPeak) {
  const double zeta = 0.3, w = 2 * std::numbers::pi * 300;
  const double wd = w * std::sqrt(1 - zeta * zeta);
  const auto y = [&](double s, double t) {
    return s * (1 - std::exp(-zeta * w * t) *
                        (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t)));
  };
  const double os = std::exp(-std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta));
  const double dt = 1e-7;
  for (const double s : {kStep, -kStep}) {
    const Metrics m = run_uniform(s, 0.0, 20e-3, 200000, [&](double t) { return y(s, t); });
    // The sampled maximum is below the true one by at most ½|y''|dt² at the peak.
    const double ypp = std::abs(s) * w * w * os;  // |y''| ≤ s·ω²·e^{−ζωt_p} near t_p
    EXPECT_LE(m.overshoot, os + 1e-12);
    EXPECT_NEAR(m.overshoot, os, 0.5 * ypp * dt * dt / std::abs(s) + 1e-12) << "step " << s;
  }
  // Step 0: overshoot 0, no division by zero.
  OnlineMetrics zero(0.0, kBand);
  zero.add(0, 1e-9, 0, 0, false);
  zero.add(1, -1e-9, 0, 0, false);
  EXPECT_EQ(zero.finish().overshoot, 0.0);
}

TEST(OnlineMetrics, UndershootOnlyGivesZeroOvershoot) {
  const Metrics m = run_uniform(kStep, 0, 1, 10, [](double t) { return kStep * t; });
  EXPECT_EQ(m.overshoot, 0.0);
}

TEST(OnlineMetrics, SaturatedTimeWithEventPairs) {
  OnlineMetrics m(1.0, 0.1);
  struct S { double t; bool sat; };
  // Saturation starts at an event at t = 1, ends at an event at 2.5, starts
  // again at an event at 3 and holds to the end (4): 1.5 + 1 = 2.5.
  const S samples[] = {{0, false}, {1, false}, {1, true}, {2, true},  {2.5, true},
                       {2.5, false}, {3, false}, {3, true}, {4, true}};
  for (const auto& s : samples) m.add(s.t, 0, 0, s.sat ? 2.0 : -0.5, s.sat);
  const Metrics r = m.finish();
  EXPECT_DOUBLE_EQ(r.saturated_time_s, 2.5);
  EXPECT_DOUBLE_EQ(r.peak_abs_u, 2.0);
}

TEST(OnlineMetrics, PeakAbsUAndSwitches) {
  OnlineMetrics m(1.0, 0.1);
  m.add(0, 0, 1, 0.5, false);
  m.add(1, 0, 1, -3.0, true);
  m.add(2, 0, 1, 1.0, false);
  m.add_switch();
  m.add_switch();
  const Metrics r = m.finish();
  EXPECT_DOUBLE_EQ(r.peak_abs_u, 3.0);
  EXPECT_EQ(r.switches, 2);
  EXPECT_DOUBLE_EQ(r.saturated_time_s, 1.0);
}

TEST(OnlineMetrics, NoSamplesGivesNaN) {
  OnlineMetrics m(kStep);
  m.add_switch();
  const Metrics r = m.finish();
  EXPECT_FALSE(r.settled);
  EXPECT_TRUE(std::isnan(r.settling_time_s));
  EXPECT_TRUE(std::isnan(r.overshoot));
  EXPECT_TRUE(std::isnan(r.iae));
  EXPECT_TRUE(std::isnan(r.peak_abs_u));
  EXPECT_TRUE(std::isnan(r.saturated_time_s));
  EXPECT_EQ(r.switches, 1);
  EXPECT_DOUBLE_EQ(r.band_m, kDefaultBand_m);
}

TEST(OnlineMetrics, RejectsDecreasingTimeAndBadArguments) {
  OnlineMetrics m(kStep);
  m.add(1.0, 0, kStep, 0, false);
  m.add(1.0, 0, kStep, 0, false);  // equal t is an event pair: fine
  EXPECT_THROW(m.add(0.5, 0, kStep, 0, false), std::invalid_argument);
  EXPECT_THROW(m.add(NaN, 0, kStep, 0, false), std::invalid_argument);
  EXPECT_THROW(OnlineMetrics(kStep, 0.0), std::invalid_argument);
  EXPECT_THROW(OnlineMetrics(kStep, -1e-9), std::invalid_argument);
  EXPECT_THROW(OnlineMetrics(NaN, 1e-9), std::invalid_argument);
}

TEST(OnlineMetrics, EachLimitIsTimedAloneAndTheirUnionOnce) {
  // Intervals (left-sample flags hold until the next sample):
  //   [0,1) command; [1,2) command + amplifier range; [2,3) amplifier range;
  //   [3,4) none; [4,5) amplifier slew + DAC; the sample at 5 ends the run.
  OnlineMetrics m(kStep, kDefaultBand_m, Limits{true, true, true, true});
  m.add(0, 0, kStep, 0, Limits{true, false, false, false});
  m.add(1, 0, kStep, 0, Limits{true, false, true, false});
  m.add(2, 0, kStep, 0, Limits{false, false, true, false});
  m.add(3, 0, kStep, 0, Limits{});
  m.add(4, 0, kStep, 0, Limits{false, true, false, true});
  m.add(5, 0, kStep, 0, Limits{true, true, true, true});
  const Metrics r = m.finish();
  EXPECT_DOUBLE_EQ(r.saturated_command_s, 2.0);
  EXPECT_DOUBLE_EQ(r.saturated_amp_range_s, 2.0);
  EXPECT_DOUBLE_EQ(r.saturated_amp_slew_s, 1.0);
  EXPECT_DOUBLE_EQ(r.saturated_dac_s, 1.0);
  EXPECT_DOUBLE_EQ(r.saturated_time_s, 4.0);  // [0,3) and [4,5): overlaps count once
}

TEST(OnlineMetrics, ALimitTheLoopDoesNotHaveIsNaN) {
  OnlineMetrics m(kStep);  // the command clip only (a linear plant)
  m.add(0, 0, kStep, 0, true);
  m.add(2, 0, kStep, 0, false);
  const Metrics r = m.finish();
  EXPECT_DOUBLE_EQ(r.saturated_command_s, 2.0);
  EXPECT_DOUBLE_EQ(r.saturated_time_s, 2.0);
  EXPECT_TRUE(std::isnan(r.saturated_dac_s));
  EXPECT_TRUE(std::isnan(r.saturated_amp_range_s));
  EXPECT_TRUE(std::isnan(r.saturated_amp_slew_s));
}

TEST(OnlineMetrics, UsesConstantMemory) {
  // No per-sample storage: the object is a handful of scalars.
  static_assert(sizeof(OnlineMetrics) <= 20 * sizeof(double));
  OnlineMetrics m(kStep);
  for (int k = 0; k < 100000; ++k) m.add(k * 1e-7, kStep, kStep, 0, false);
  EXPECT_EQ(m.samples(), 100000u);
  EXPECT_DOUBLE_EQ(m.finish().settling_time_s, 0.0);
}

// The controller's output before the clip: its peak and its peak rate between samples
// at distinct times; a jump at one instant (an event's two samples) has no rate.
TEST(OnlineMetrics, PeakCommandAndCommandRateBeforeTheClip) {
  OnlineMetrics m(1e-6, 30e-9);
  // t (s), command (m): 0 → 2 µm over 1 ms, a jump to 5 µm at 1 ms, then 5 → 4 µm over 2 ms.
  // The plant input u is the command clipped at 3 µm.
  const double t[] = {0.0, 1e-3, 1e-3, 3e-3};
  const double c[] = {0.0, 2e-6, 5e-6, 4e-6};
  for (int k = 0; k < 4; ++k) m.add(t[k], 0.0, 1e-6, std::min(c[k], 3e-6), Limits{c[k] > 3e-6}, c[k]);
  const Metrics r = m.finish();
  EXPECT_EQ(r.peak_abs_u, 3e-6);
  EXPECT_EQ(r.peak_abs_command, 5e-6);
  // Rates: 2 µm / 1 ms = 2e-3 m/s, the jump left out, 1 µm / 2 ms = 5e-4 m/s.
  EXPECT_DOUBLE_EQ(r.peak_command_rate, 2e-3);
  // Without a command the plant input stands for it.
  OnlineMetrics n(1e-6, 30e-9);
  n.add(0.0, 0.0, 1e-6, -1e-6, Limits{});
  n.add(1e-3, 0.0, 1e-6, 2e-6, Limits{});
  EXPECT_EQ(n.finish().peak_abs_command, 2e-6);
  EXPECT_DOUBLE_EQ(n.finish().peak_command_rate, 3e-3);
}

}  // namespace
}  // namespace test_metrics
}  // namespace pztsim::output
