// The case types beyond a step (staircase, triangle, sine) run through the scenario
// runner and checked against closed forms of a linear loop: the plant 1/s under a
// proportional gain, y/r = 1/(1 + s τ) with τ = 1/(kp·g), whose error obeys
//   ė = −e/τ − ṙ,   so on a piece with a constant ṙ = σ:
//   e(t) = −σ τ + (e(t0) + σ τ) e^{−(t − t0)/τ}
// (a ramp's steady error −σ τ is the velocity error 1/K_v of the type-1 loop), and at
// a stair y approaches the new level exponentially from where it was. The sine's
// gain and phase are those of 1/(1 + jωτ). Nothing here is a number the code made.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include "scenario_test_util.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario::testing {
namespace test_case_types {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

constexpr double kGain = 2000.0;  // plant 2000/s with kp = 1: tau = 0.5 ms
constexpr double kTau = 1.0 / kGain;

/// The first-order loop with `cases` (YAML lines under cases:), `duration`, grid.
std::string first_order_loop(const std::string& cases, const std::string& duration, const std::string& grid) {
  return "name: t\n"
         "plant:\n"
         "  type: transfer_function\n"
         "  num: [2000]\n"
         "  den: [1, 0]\n"
         "  u_bar: 1 mm\n"
         "controllers:\n"
         "  - {name: p, type: pid, kp: 1}\n"
         "cases:\n" +
         cases + "duration: " + duration +
         "\n"
         "solver: {rtol: 1e-10, atol_scale: 1e-10}\n"
         "output: {grid: " +
         grid + "}\n";
}

output::RunRecord run_first(const std::string& text) {
  const Scenario s = load_scenario_text(text, "t.yaml");
  return run_one(s, s.controllers.at(0), s.cases.at(0));
}

TEST(CaseTypes, StaircaseSettlesEachStairLikeTheExponential) {
  const auto rec = run_first(
      first_order_loop("  - {name: st, type: staircase, levels: [1 um, 3 um, -2 um], dwell: 3 ms}\n", "9 ms", "2 us"));
  ASSERT_EQ(rec.status, "ok") << rec.message;
  ASSERT_EQ(rec.segments.size(), 3u);
  const double levels[] = {1e-6, 3e-6, -2e-6};
  const double band = 30e-9, dwell = 3e-3;
  double y0 = 0, prev = 0;
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    const auto& m = rec.segments[k];
    EXPECT_EQ(m.kind, "stair");
    EXPECT_NEAR(m.t_start, k * dwell, 1e-15);
    EXPECT_EQ(m.r_from, prev);
    EXPECT_EQ(m.r_to, levels[k]);
    const double e0 = y0 - levels[k];  // the error at the stair's start
    const double ts = kTau * std::log(std::abs(e0) / band);
    ASSERT_TRUE(m.settled);
    EXPECT_NEAR(m.settling_time_s, ts, 1e-3 * ts);
    EXPECT_NEAR(m.overshoot, 0.0, 1e-9);  // monotone approach
    const double iae = std::abs(e0) * kTau * (1 - std::exp(-dwell / kTau));
    EXPECT_NEAR(m.iae, iae, 1e-4 * iae);
    EXPECT_NEAR(m.peak_error, std::abs(e0), 1e-6 * std::abs(e0));
    y0 = levels[k] + e0 * std::exp(-dwell / kTau);
    prev = levels[k];
  }
  // The run keeps its IAE (here the stairs fill the run); the settling time is the stairs'.
  EXPECT_TRUE(std::isnan(rec.metrics.settling_time_s));
  EXPECT_NEAR(rec.metrics.iae, rec.segments[0].iae + rec.segments[1].iae + rec.segments[2].iae, 1e-6 * rec.metrics.iae);
}

TEST(CaseTypes, StaircaseOvershootPerStairOnASecondOrderLoop) {
  // wn²/(s (s + 2 zeta wn)) under kp = 1: y/r = wn²/(s² + 2 zeta wn s + wn²), whose step
  // overshoots by exp(−π zeta/√(1 − zeta²)) of the jump, whatever the level before
  // (each stair starts at rest: 10 ms is 20 time constants 1/(zeta wn)).
  const double wn = 2 * std::numbers::pi * 1000, zeta = 0.3;
  const std::string text =
      "name: t\nplant:\n  type: transfer_function\n  num: [" + std::to_string(wn * wn) + "]\n  den: [1, " +
      std::to_string(2 * zeta * wn) +
      ", 0]\n  u_bar: 1 mm\n"
      "controllers:\n  - {name: p, type: pid, kp: 1}\n"
      "cases:\n  - {name: st, type: staircase, levels: [2 um, -1 um, 4 um], dwells: [10 ms, 10 ms, 5 ms]}\n"
      "duration: 25 ms\nsolver: {rtol: 1e-10, atol_scale: 1e-10}\noutput: {grid: 1 us}\n";
  const auto rec = run_first(text);
  ASSERT_EQ(rec.status, "ok") << rec.message;
  ASSERT_EQ(rec.segments.size(), 3u);
  const double os = std::exp(-std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta));
  for (const auto& m : rec.segments) {
    SCOPED_TRACE(m.index);
    // The peak falls between samples of the 1 us grid: within (w_d h)²/8 of the jump.
    EXPECT_NEAR(m.overshoot, os, 1e-4);
    EXPECT_TRUE(m.settled);
  }
  EXPECT_NEAR(rec.segments[2].t_end - rec.segments[2].t_start, 5e-3, 1e-15);
}

/// The exact error of the first-order loop on a triangle of span A and line rate f,
/// at segment m (0-based) over [t0 + a, t0 + b]: ∫ e² dt and max |e|.
struct Exact {
  double e2 = 0, peak = 0;
};
Exact exact_triangle(double A, double f, int m, double a, double b) {
  const double th = 0.5 / f, v = A / th;
  double e0 = 0;  // from rest
  for (int j = 0; j < m; ++j) {
    const double s = j % 2 == 0 ? v : -v;
    e0 = -s * kTau + (e0 + s * kTau) * std::exp(-th / kTau);
  }
  const double s = m % 2 == 0 ? v : -v;
  const double c = -s * kTau, d = e0 + s * kTau;
  const auto e = [&](double t) { return c + d * std::exp(-t / kTau); };
  Exact x;
  x.e2 = c * c * (b - a) + 2 * c * d * kTau * (std::exp(-a / kTau) - std::exp(-b / kTau)) +
         d * d * kTau / 2 * (std::exp(-2 * a / kTau) - std::exp(-2 * b / kTau));
  x.peak = std::max(std::abs(e(a)), std::abs(e(b)));  // e is monotone on the piece
  return x;
}

TEST(CaseTypes, TriangleErrorIsTheRampsVelocityError) {
  const double A = 10e-6, f = 20;  // trace 25 ms = 50 tau
  const auto rec = run_first(first_order_loop(
      "  - {name: tri, type: triangle, amplitude: 10 um, line_rate: 20 Hz, lines: 2}\n", "100 ms", "5 us"));
  ASSERT_EQ(rec.status, "ok") << rec.message;
  ASSERT_EQ(rec.segments.size(), 4u);
  const double th = 0.5 / f, v = A / th;
  for (int m = 0; m < 4; ++m) {
    SCOPED_TRACE(m);
    const auto& sg = rec.segments[m];
    EXPECT_EQ(sg.kind, m % 2 == 0 ? "trace" : "retrace");
    EXPECT_NEAR(sg.measure_from, m * th + 0.1 * th, 1e-12);
    EXPECT_NEAR(sg.measure_to, (m + 1) * th - 0.1 * th, 1e-12);
    const Exact x = exact_triangle(A, f, m, 0.1 * th, 0.9 * th);
    const double rms = std::sqrt(x.e2 / (0.8 * th));
    EXPECT_NEAR(sg.rms_error, rms, 1e-4 * rms);
    EXPECT_NEAR(sg.peak_error, x.peak, 1e-4 * x.peak);
    // The steady ramp error v tau (velocity error constant K_v = 1/tau), to within the
    // transient left at 10 % of a line (2 e^{-5} of it).
    EXPECT_NEAR(sg.rms_error, v * kTau, 0.02 * v * kTau);
  }
}

TEST(CaseTypes, TriangleTurnaroundKeyMovesTheWindow) {
  const double A = 10e-6, f = 100;  // trace 5 ms = 10 tau: the transient shows
  const auto rec = run_first(first_order_loop(
      "  - {name: tri, type: triangle, amplitude: 10 um, line_rate: 100 Hz, lines: 1, turnaround: 0.25}\n", "10 ms",
      "1 us"));
  ASSERT_EQ(rec.status, "ok") << rec.message;
  ASSERT_EQ(rec.segments.size(), 2u);
  const double th = 0.5 / f;
  for (int m = 0; m < 2; ++m) {
    const Exact x = exact_triangle(A, f, m, 0.25 * th, 0.75 * th);
    const double rms = std::sqrt(x.e2 / (0.5 * th));
    EXPECT_NEAR(rec.segments[m].rms_error, rms, 1e-4 * rms);
    EXPECT_NEAR(rec.segments[m].peak_error, x.peak, 1e-4 * x.peak);
  }
}

TEST(CaseTypes, SineGainAndPhaseAreTheTransferFunctions) {
  const double f = 200, A = 1e-6;
  const auto rec = run_first(
      first_order_loop("  - {name: s, type: sine, amplitude: 1 um, frequency: 200 Hz, cycles: 10, settle_cycles: 5}\n",
                       "50 ms", "10 us"));
  ASSERT_EQ(rec.status, "ok") << rec.message;
  ASSERT_EQ(rec.segments.size(), 1u);
  const auto& sg = rec.segments[0];
  const double wt = 2 * std::numbers::pi * f * kTau;
  // G = 1/(1 + j w tau); the error E = (G - 1) R.
  const double gain = 1 / std::sqrt(1 + wt * wt);
  const double phase = -std::atan(wt) * 180 / std::numbers::pi;
  EXPECT_NEAR(sg.gain, gain, 1e-6);
  EXPECT_NEAR(sg.phase_deg, phase, 1e-4);
  const double err = A * wt / std::sqrt(1 + wt * wt);  // |G - 1| A
  EXPECT_NEAR(sg.rms_error, err / std::sqrt(2.0), 1e-5 * err);
  EXPECT_NEAR(sg.peak_error, err, 1e-4 * err);
  EXPECT_NEAR(sg.measure_from, 5 / f, 1e-15);
  EXPECT_NEAR(sg.measure_to, 10 / f, 1e-15);
}

// ---------------------------------------------------------------------------------
// The state-feedback controllers on the references beyond a step
// ---------------------------------------------------------------------------------

/// Model (35) of paper_table1 with nsc and lq (continuous, exact state).
std::string model35(const std::string& cases, const std::string& duration) {
  return "name: t\nplant:\n  type: model35\n  a1: -1.1109e6 1/s^2\n  a2: -1.9227e3 1/s\n"
         "  b_tilde: 1.1409e6 1/s^2\n  u_bar: 12.5 um\n"
         "controllers:\n  - {name: nsc, type: nsc, omega: 300 Hz, zeta: 0.785}\n"
         "  - {name: lq, type: lq, omega: 300 Hz, zeta: 0.785}\n"
         "cases:\n" +
         cases + "duration: " + duration + "\noutput: {grid: 10 us}\n";
}

TEST(CaseTypes, NscIsReTargetedAtEachStairAndSettlesIt) {
  const Scenario s = load_scenario(example_file("staircase.yaml"));
  for (const auto& c : s.controllers) {
    const auto rec = run_one(s, c, s.cases.at(0));
    SCOPED_TRACE(c.name);
    ASSERT_EQ(rec.status, "ok") << rec.message;
    ASSERT_EQ(rec.segments.size(), 5u);
    for (const auto& m : rec.segments) {
      SCOPED_TRACE(m.index);
      EXPECT_TRUE(m.settled);
      EXPECT_LT(m.settling_time_s, 6e-3);
    }
    if (c.type == "nsc") {
      // The level is re-selected at every stair after the first: a switch outward at
      // each stair's start (the error jumps out of the inner sets).
      for (int k = 1; k < 5; ++k) {
        const double t0 = rec.segments[k].t_start;
        bool outward = false;
        for (const auto& ev : rec.events) outward = outward || (std::abs(ev.t - t0) < 1e-9 && ev.to > ev.from);
        EXPECT_TRUE(outward) << "no outward switch at stair " << k + 1 << " (t = " << t0 << " s)";
      }
    }
  }
}

TEST(CaseTypes, LqOnASineIsItsLinearClosedLoop) {
  // Far from the clip, lq is linear: u = u_s K (x − x_r r/y_d) + H r with x_r/y_d = [1, 0]
  // (the companion model at rest) and H = −a1/b̃. y/r = b̃(H − u_s K x_r/y_d)/(s² − (a2 +
  // b̃ u_s K2) s − (a1 + b̃ u_s K1)), with u_s K the design's K_physical.
  const Scenario s =
      load_scenario_text(model35("  - {name: s, type: sine, amplitude: 1 um, frequency: 300 Hz, cycles: 12, "
                                 "settle_cycles: 6}\n",
                                 "40 ms"),
                         "t.yaml");
  const auto rec = run_one(s, s.controllers.at(1), s.cases.at(0));
  ASSERT_EQ(rec.status, "ok") << rec.message;
  ASSERT_EQ(rec.design.size(), 1u);
  const auto& K = rec.design[0].K_physical;
  const double a1 = -1.1109e6, a2 = -1.9227e3, bt = 1.1409e6, H = -a1 / bt;
  const double w = 2 * std::numbers::pi * 300;
  // positive-gain form: u = K_physical (x − x_r) + H r
  const std::complex<double> jw(0, w);
  const std::complex<double> den = jw * jw - (a2 + bt * K[1]) * jw - (a1 + bt * K[0]);
  const std::complex<double> T = bt * (H - K[0]) / den;
  ASSERT_EQ(rec.segments.size(), 1u);
  EXPECT_NEAR(rec.segments[0].gain, std::abs(T), 1e-4);
  EXPECT_NEAR(rec.segments[0].phase_deg, std::arg(T) * 180 / std::numbers::pi, 1e-2);
}

TEST(CaseTypes, LqOnATriangleLagsByItsVelocityError) {
  // The same linear loop: ÿ = −α1 ẏ − α0 (y − r) with α0 = −(a1 + b̃ K1), α1 = −(a2 + b̃ K2)
  // (K = K_physical, H = −a1/b̃), so T(s) = α0/(s² + α1 s + α0) and on a ramp of slope σ
  // the steady error y − r = −σ α1/α0: the velocity error of a set-point law.
  const Scenario s = load_scenario_text(
      model35("  - {name: tri, type: triangle, amplitude: 2 um, line_rate: 10 Hz, lines: 1}\n", "100 ms"), "t.yaml");
  const auto rec = run_one(s, s.controllers.at(1), s.cases.at(0));
  ASSERT_EQ(rec.status, "ok") << rec.message;
  const auto& K = rec.design.at(0).K_physical;
  const double a1 = -1.1109e6, a2 = -1.9227e3, bt = 1.1409e6;
  const double alpha0 = -(a1 + bt * K[0]), alpha1 = -(a2 + bt * K[1]);
  const double slope = 2e-6 / 0.05;  // 2 um per 50 ms trace
  ASSERT_EQ(rec.segments.size(), 2u);
  for (const auto& m : rec.segments) {
    SCOPED_TRACE(m.kind);
    // The turnaround transient (poles near 2 pi 300 rad/s) has decayed 5 ms in.
    EXPECT_NEAR(m.rms_error, slope * alpha1 / alpha0, 1e-4 * slope * alpha1 / alpha0);
    EXPECT_NEAR(m.peak_error, slope * alpha1 / alpha0, 1e-3 * slope * alpha1 / alpha0);
  }
}

TEST(CaseTypes, NscTracksWithItsInnermostLevelOnceTheErrorIsSmall) {
  // The same scan and sine for nsc: r(0) = 0 puts x_e(0) = 0 in X_0, the level is
  // re-selected at each reversal, and while it stays at level 0 (K_0, the lq gain of
  // the same design) the loop is lq's linear loop: the same velocity error and T(jω).
  const Scenario s = load_scenario_text(
      model35("  - {name: tri, type: triangle, amplitude: 8 um, line_rate: 10 Hz, lines: 1}\n"
              "  - {name: s, type: sine, amplitude: 8 um, frequency: 100 Hz, cycles: 10, settle_cycles: 5}\n",
              "100 ms"),
      "t.yaml");
  const auto tri = run_one(s, s.controllers.at(0), s.cases.at(0));
  ASSERT_EQ(tri.status, "ok") << tri.message;
  ASSERT_GE(tri.design.size(), 2u);  // designed for 8 um: more than the one level of lq
  const auto& K = tri.design.at(0).K_physical;
  const double a1 = -1.1109e6, a2 = -1.9227e3, bt = 1.1409e6, H = -a1 / bt;
  const double alpha0 = -(a1 + bt * K[0]), alpha1 = -(a2 + bt * K[1]);
  const double lag = 8e-6 / 0.05 * alpha1 / alpha0;
  for (const auto& m : tri.segments) EXPECT_NEAR(m.rms_error, lag, 1e-4 * lag) << m.kind;
  for (std::size_t i = 0; i < tri.trace.size(); ++i) {
    if (tri.trace.t[i] > 5e-3 && tri.trace.t[i] < 45e-3) {
      ASSERT_EQ(tri.trace.mode[i], 0) << tri.trace.t[i];
    }
  }

  const auto sine = run_one(s, s.controllers.at(0), s.cases.at(1));
  ASSERT_EQ(sine.status, "ok") << sine.message;
  // Unsaturated (else it is not the linear loop): 100 Hz at 8 um stays off the clip,
  // 300 Hz does not (the gain then falls below |T|).
  EXPECT_EQ(sine.metrics.saturated_command_s, 0.0);
  const auto& Ks = sine.design.at(0).K_physical;  // its own design
  const std::complex<double> jw(0, 2 * std::numbers::pi * 100);
  const std::complex<double> T = bt * (H - Ks[0]) / (jw * jw - (a2 + bt * Ks[1]) * jw - (a1 + bt * Ks[0]));
  ASSERT_EQ(sine.segments.size(), 1u);
  EXPECT_NEAR(sine.segments[0].gain, std::abs(T), 1e-4);
  EXPECT_NEAR(sine.segments[0].phase_deg, std::arg(T) * 180 / std::numbers::pi, 1e-2);
}

}  // namespace
}  // namespace test_case_types
}  // namespace pztsim::scenario::testing
