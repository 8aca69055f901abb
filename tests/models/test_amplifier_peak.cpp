// The amplifier's peak current (models/amplifier.hpp, "Peak current") and its output
// resistance, against hand-derived piecewise solutions: a large step slews at
// S_pk = I_pk/C_p until the I²t budget is spent at T_pk, then at S = I_max/C_p, and
// relaxes; the budget refills at ḃ = (I_max² − i²)/(I_pk² − I_max²) to its located
// instant; a second step after a partial refill slews at S_pk for exactly the budget
// left; a linear step that draws more than I_max drains and refills without slewing;
// a DSP tick reverses an exhausted slew; and τ = R_out C_p. Every run checks the exact
// list of the amplifier's guard events (no chattering), with both solvers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/amplifier.hpp"
#include "models/reference.hpp"
#include "tests/core/test_blocks.hpp"
#include "tests/models/amplifier_harness.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_amplifier_peak {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_util::expect_message;
using namespace pztsim::testing_amplifier;

/// The stage used below: C_p = 10 µF, I_max = 0.3 A (S = 3e4 V/s), I_pk = 1 A
/// (S_pk = 1e5 V/s), T_pk = 0.5 ms, τ = 1/(2π 4.97 kHz) ≈ 32 µs.
AmplifierParams peak_params() {
  AmplifierParams p;
  p.c_p = 10e-6;
  p.i_max = 0.3;
  p.i_peak = 1.0;
  p.t_peak = 0.5e-3;
  return p;
}

/// Hand-derived constants of peak_params().
struct Hand {
  double tau, S, S_pk, s, s_pk, K;  // K = I_max²/(I_pk² − I_max²): ḃ at i = 0
  explicit Hand(const AmplifierParams& p)
      : tau(1.0 / (2 * std::numbers::pi * p.f_bw)),
        S(p.i_max / p.c_p),
        S_pk(*p.i_peak / p.c_p),
        s(tau * S),
        s_pk(tau * S_pk),
        K(p.i_max * p.i_max / (*p.i_peak * *p.i_peak - p.i_max * p.i_max)) {}
  /// The budget refilled from 0 over x seconds of the relaxation e = ±s e^{−x/τ}
  /// (i = ±I_max e^{−x/τ}): ∫ K (1 − e^{−2x'/τ}) dx'.
  double refill_after_slew(double x) const { return K * (x - 0.5 * tau * (1 - std::exp(-2 * x / tau))); }
  /// The x at which refill_after_slew(x) = b (bisection; the function is increasing).
  double time_to_refill(double b) const {
    double lo = 0, hi = b / K + tau;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (refill_after_slew(mid) < b ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
};

/// True when t is within 1e-9 s of one of the instants (a grid point there may be
/// sampled on either side of the event).
bool near_any(double t, std::initializer_list<double> at) {
  return std::any_of(at.begin(), at.end(), [&](double a) { return std::abs(t - a) < 1e-9; });
}

class AmplifierPeakSolvers : public ::testing::TestWithParam<SolverMethod> {};

// A 100 V step of either sign from a full budget: v = v0 ± S_pk t until the budget is
// spent at t_a = T_pk (peak_empty), v = v_a ± S (t − t_a) until the drive is s at
// t_b = t_a + (|c − v_a| − s)/S (slew exit), then v = c ∓ s e^{−(t − t_b)/τ} while the
// budget refills as refill_after_slew(t − t_b), full (peak_full) at t_c where it
// reaches T_pk. Three events, located to 1e-9 s.
TEST_P(AmplifierPeakSolvers, LargeStepSlewsAtThePeakForTPeakThenAtTheAverage) {
  const AmplifierParams base = peak_params();
  const Hand h(base);
  const double T = base.t_peak;
  for (int sign : {1, -1}) {
    AmplifierParams p = base;
    p.v0 = sign > 0 ? 0.0 : 110.0;
    const double c = sign > 0 ? 100.0 : 10.0, delta = std::abs(c - p.v0);
    ASSERT_GT(delta - h.s_pk, h.S_pk * T);  // still slewing when the budget runs out
    const double t_a = T, v_a = p.v0 + sign * h.S_pk * T;
    const double t_b = t_a + (std::abs(c - v_a) - h.s) / h.S;
    const double t_c = t_b + h.time_to_refill(T);
    auto r = run(constant(c / p.gain), "y", p, t_c + 1e-3, 1e-5, GetParam());

    const auto ev = r->tr.of_block(r->amp);
    ASSERT_EQ(ev.size(), 3u) << "sign " << sign;
    EXPECT_EQ(r->res.stats.guard_events, 3);
    EXPECT_NEAR(ev[0].t, t_a, 1e-9);
    EXPECT_EQ(ev[0].guard, Amplifier::GuardPeakEmpty);
    EXPECT_NEAR(ev[1].t, t_b, 1e-9);
    EXPECT_EQ(ev[1].guard, sign > 0 ? Amplifier::GuardSlewHigh : Amplifier::GuardSlewLow);
    EXPECT_NEAR(ev[2].t, t_c, 1e-9);
    EXPECT_EQ(ev[2].guard, Amplifier::GuardPeakFull);
    for (const auto& e : ev) EXPECT_EQ(e.direction, 1);
    std::cout << "[ amp ] 100 V step (" << GetParam() << ", sign " << sign << "): peak_empty " << ev[0].t
              << " s (hand " << t_a << "), slew exit " << ev[1].t << " s (hand " << t_b << "), peak_full " << ev[2].t
              << " s (hand " << t_c << "); max error "
              << std::max({std::abs(ev[0].t - t_a), std::abs(ev[1].t - t_b), std::abs(ev[2].t - t_c)}) << " s\n";

    int on_peak = 0, on_average = 0;
    for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
      const double t = r->tr.t[i];
      if (near_any(t, {t_a, t_b, t_c})) continue;
      const auto& y = r->tr.sig[i];
      const double m = r->tr.d[i][r->mode], level = r->tr.d[i][r->level], b = r->tr.x[i][r->xb];
      double v, vdot, b_want;
      if (t < t_a) {
        v = p.v0 + sign * h.S_pk * t, vdot = sign * h.S_pk, b_want = T - t;
        EXPECT_EQ(m, sign * 1.0);
        EXPECT_EQ(level, 1.0);
        ++on_peak;
      } else if (t < t_b) {
        v = v_a + sign * h.S * (t - t_a), vdot = sign * h.S, b_want = 0.0;
        EXPECT_EQ(m, sign * 1.0);
        EXPECT_EQ(level, 2.0);
        EXPECT_EQ(b, 0.0);  // held exactly
        ++on_average;
      } else {
        const double decay = std::exp(-(t - t_b) / h.tau);
        v = c - sign * h.s * decay, vdot = sign * h.S * decay;
        b_want = t < t_c ? h.refill_after_slew(t - t_b) : T;
        EXPECT_EQ(m, 0.0);
        EXPECT_EQ(level, t < t_c ? 1.0 : 0.0) << "t = " << t;
        if (t > t_c) {
          EXPECT_EQ(b, T);
        }
      }
      EXPECT_NEAR(y[r->v.offset], v, 1e-8 * delta) << "sign " << sign << ", t = " << t;
      EXPECT_NEAR(y[r->vdot.offset], vdot, 1e-7 * h.S_pk) << "sign " << sign << ", t = " << t;
      EXPECT_NEAR(b, b_want, 1e-10) << "sign " << sign << ", t = " << t;
    }
    EXPECT_GT(on_peak, 40);
    EXPECT_GT(on_average, 150);
  }
}

// Recovery: 60 V from a full budget is spent at T_pk and ends its slew at t_b; the
// budget refills during the relaxation to b2 = refill_after_slew(t2 − t_b) when the
// command steps to 0 V at t2 = 3 ms. The second slew (down) runs at S_pk for exactly
// b2 (peak_empty at t2 + b2), then at S to the exit at the drive −s, and the budget
// refills again from 0.
TEST_P(AmplifierPeakSolvers, APartlyRefilledBudgetGivesThePeakForWhatIsLeft) {
  const AmplifierParams p = peak_params();
  const Hand h(p);
  const double T = p.t_peak, c1 = 60.0, t2 = 3e-3, t_end = 6e-3;
  const double t_a = T, v_a = h.S_pk * T;
  const double t_b = t_a + (c1 - v_a - h.s) / h.S;
  const double b2 = h.refill_after_slew(t2 - t_b);
  const double v2 = c1 - h.s * std::exp(-(t2 - t_b) / h.tau);
  ASSERT_GT(b2, 0.2e-3);
  ASSERT_LT(b2, 0.25e-3);  // partly refilled
  const double t_d = t2 + b2, v_d = v2 - h.S_pk * b2;
  ASSERT_GT(v_d, h.s_pk);  // still slewing when the budget runs out
  const double t_e = t_d + (v_d - h.s) / h.S;

  auto r = run(std::make_shared<Reference>("src", std::vector<ReferenceStep>{{0.0, c1 / p.gain}, {t2, 0.0}}, "V"),
               "r", p, t_end, 1e-5, GetParam());
  const auto ev = r->tr.of_block(r->amp);
  ASSERT_EQ(ev.size(), 4u);
  const double want_t[] = {t_a, t_b, t_d, t_e};
  const int want_g[] = {Amplifier::GuardPeakEmpty, Amplifier::GuardSlewHigh, Amplifier::GuardPeakEmpty,
                        Amplifier::GuardSlewLow};
  double t_err = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(ev[i].t, want_t[i], 1e-9) << "event " << i;
    EXPECT_EQ(ev[i].guard, want_g[i]) << "event " << i;
    t_err = std::max(t_err, std::abs(ev[i].t - want_t[i]));
  }
  std::cout << "[ amp ] refill then a second step (" << GetParam() << "): budget left at t2 " << b2
            << " s, second peak_empty " << ev[2].t << " s (hand " << t_d << "); max event time error " << t_err
            << " s\n";
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    if (near_any(t, {t_a, t_b, t2, t_d, t_e})) continue;
    const double level = r->tr.d[i][r->level], b = r->tr.x[i][r->xb], v = r->tr.sig[i][r->v.offset];
    double v_want, b_want, level_want;
    if (t < t_a) {
      v_want = h.S_pk * t, b_want = T - t, level_want = 1;
    } else if (t < t_b) {
      v_want = v_a + h.S * (t - t_a), b_want = 0, level_want = 2;
    } else if (t < t2) {
      v_want = c1 - h.s * std::exp(-(t - t_b) / h.tau), b_want = h.refill_after_slew(t - t_b), level_want = 1;
    } else if (t < t_d) {
      v_want = v2 - h.S_pk * (t - t2), b_want = b2 - (t - t2), level_want = 1;
    } else if (t < t_e) {
      v_want = v_d - h.S * (t - t_d), b_want = 0, level_want = 2;
    } else {
      v_want = h.s * std::exp(-(t - t_e) / h.tau), b_want = h.refill_after_slew(t - t_e), level_want = 1;
    }
    EXPECT_NEAR(v, v_want, 1e-8 * c1) << "t = " << t;
    EXPECT_NEAR(b, b_want, 1e-10) << "t = " << t;
    EXPECT_EQ(level, level_want) << "t = " << t;
  }
}

// A 2 V step (s < 2 V < s_pk): never slews, v = c (1 − e^{−t/τ}) exactly as without a
// peak, but draws i = i0 e^{−t/τ}, i0 = C_p c/τ ≈ 0.62 A > I_max at first: the budget
// drains and refills, b = T_pk + (I_max² t − i0² τ/2 (1 − e^{−2t/τ}))/(I_pk² − I_max²),
// back to T_pk (peak_full) where I_max² t = i0² τ/2 (1 − e^{−2t/τ}). One event.
TEST_P(AmplifierPeakSolvers, ALinearStepAboveTheAverageCurrentDrainsAndRefills) {
  const AmplifierParams p = peak_params();
  const Hand h(p);
  const double c = 2.0, T = p.t_peak, ip = *p.i_peak;
  ASSERT_GT(c, h.s);
  ASSERT_LT(c, h.s_pk);
  const double i0 = p.c_p * c / h.tau, g = 1.0 / (ip * ip - p.i_max * p.i_max);
  const auto b_of = [&](double t) {
    return T + g * (p.i_max * p.i_max * t - i0 * i0 * 0.5 * h.tau * (1 - std::exp(-2 * t / h.tau)));
  };
  double lo = 0.5 * h.tau, hi = 100 * h.tau;  // b_of < T on (0, t_f), > T after
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (b_of(mid) < T ? lo : hi) = mid;
  }
  const double t_f = 0.5 * (lo + hi);
  auto r = run(constant(c / p.gain), "y", p, 10 * t_f, t_f / 40, GetParam());
  const auto ev = r->tr.of_block(r->amp);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].guard, Amplifier::GuardPeakFull);
  EXPECT_NEAR(ev[0].t, t_f, 1e-9);
  std::cout << "[ amp ] linear drain (" << GetParam() << "): peak_full " << ev[0].t << " s (hand " << t_f
            << ", error " << std::abs(ev[0].t - t_f) << " s)\n";
  double b_min = T;
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    if (near_any(t, {t_f})) continue;
    const double b = r->tr.x[i][r->xb];
    b_min = std::min(b_min, b);
    EXPECT_NEAR(r->tr.sig[i][r->v.offset], c * (1 - std::exp(-t / h.tau)), 1e-8 * c) << "t = " << t;
    EXPECT_EQ(r->tr.d[i][r->mode], 0.0);
    EXPECT_NEAR(b, t < t_f ? b_of(t) : T, 1e-12) << "t = " << t;
    EXPECT_EQ(r->tr.d[i][r->level], t < t_f ? 1.0 : 0.0) << "t = " << t;
  }
  EXPECT_LT(b_min, T - 1e-6);  // it did drain
}

// An exhausted slew reaching V_max: v reaches 120 V at t_r = T_pk + (120 − S_pk T_pk)/S
// (range_high), holds it with i = 0, and the budget refills at K from 0, full at
// t_r + T_pk/K.
TEST_P(AmplifierPeakSolvers, AnExhaustedSlewIntoTheRangeLimitRefillsAtZeroCurrent) {
  const AmplifierParams p = peak_params();
  const Hand h(p);
  const double T = p.t_peak, c = 150.0;
  const double t_r = T + (p.v_max - h.S_pk * T) / h.S, t_f = t_r + T / h.K;
  ASSERT_GT(c - p.v_max, h.s);  // still slewing at V_max
  auto r = run(constant(c / p.gain), "y", p, t_f + 1e-3, 2e-5, GetParam());
  const auto ev = r->tr.of_block(r->amp);
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[0].guard, Amplifier::GuardPeakEmpty);
  EXPECT_NEAR(ev[0].t, T, 1e-9);
  EXPECT_EQ(ev[1].guard, Amplifier::GuardRangeHigh);
  EXPECT_NEAR(ev[1].t, t_r, 1e-9);
  EXPECT_EQ(ev[2].guard, Amplifier::GuardPeakFull);
  EXPECT_NEAR(ev[2].t, t_f, 1e-9);
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    if (t <= t_r + 1e-9) continue;
    EXPECT_EQ(r->tr.sig[i][r->v.offset], p.v_max);
    EXPECT_EQ(r->tr.d[i][r->mode], 2.0);
    if (near_any(t, {t_f})) continue;
    EXPECT_NEAR(r->tr.x[i][r->xb], t < t_f ? h.K * (t - t_r) : T, 1e-10) << "t = " << t;
    EXPECT_EQ(r->tr.d[i][r->level], t < t_f ? 1.0 : 0.0);
  }
}

// A DSP tick reverses the command while the budget is empty: refresh_modes keeps the
// empty level and slews down at S from v_k = S_pk T_pk + S (t_k − T_pk) to the exit at
// v = s, t_e = t_k + (v_k − s)/S. Events: peak_empty and slew_low only.
TEST_P(AmplifierPeakSolvers, ATickReversingAnExhaustedSlewKeepsTheAverageLimit) {
  const AmplifierParams p = peak_params();
  const Hand h(p);
  const double T = p.t_peak, ts = 0.4e-3, t_k = 2 * ts;
  const double v_k = h.S_pk * T + h.S * (t_k - T), t_e = t_k + (v_k - h.s) / h.S;
  auto r = run(std::make_shared<HeldCommand>("src", ts, std::vector<double>{10.0, 10.0, 0.0}), "y", p, t_e + 0.5e-3,
               ts / 20, GetParam());
  const auto ev = r->tr.of_block(r->amp);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].guard, Amplifier::GuardPeakEmpty);
  EXPECT_NEAR(ev[0].t, T, 1e-9);
  EXPECT_EQ(ev[1].guard, Amplifier::GuardSlewLow);
  EXPECT_NEAR(ev[1].t, t_e, 1e-9);
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    if (t <= t_k + 1e-9 || near_any(t, {t_e})) continue;
    const double v = r->tr.sig[i][r->v.offset];
    if (t < t_e) {
      EXPECT_NEAR(v, v_k - h.S * (t - t_k), 1e-8 * v_k) << "t = " << t;
      EXPECT_EQ(r->tr.d[i][r->mode], -1.0);
      EXPECT_EQ(r->tr.d[i][r->level], 2.0);
    } else {
      EXPECT_NEAR(v, h.s * std::exp(-(t - t_e) / h.tau), 1e-8 * v_k) << "t = " << t;
      EXPECT_EQ(r->tr.d[i][r->level], 1.0);
    }
  }
}

// With a peak current that a small step never reaches (G u = 0.5 V < s): the plain
// first-order response, no event, the budget full and untouched.
TEST_P(AmplifierPeakSolvers, ASmallStepLeavesTheBudgetFull) {
  const AmplifierParams p = peak_params();
  const Hand h(p);
  const double c = 0.5;
  auto r = run(constant(c / p.gain), "y", p, 10 * h.tau, h.tau / 4, GetParam());
  EXPECT_EQ(r->res.stats.guard_events, 0);
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    EXPECT_NEAR(r->tr.sig[i][r->v.offset], c * (1 - std::exp(-t / h.tau)), 1e-7 * c) << "t = " << t;
    EXPECT_EQ(r->tr.x[i][r->xb], p.t_peak);
    EXPECT_EQ(r->tr.d[i][r->level], 0.0);
  }
}

// The output resistance sets τ = R_out C_p: 10 Ω × 3 µF = 30 µs, a 1 V step follows
// 1 − e^{−t/30 µs}; doubling C_p doubles τ (the bandwidth follows the load).
TEST_P(AmplifierPeakSolvers, OutputResistanceSetsTheBandwidthFromTheLoad) {
  for (double c_p : {3e-6, 6e-6}) {
    AmplifierParams p;
    p.r_out = 10.0;
    p.c_p = c_p;
    const double tau = 10.0 * c_p, c = 1.0;
    ASSERT_LT(c, tau * p.i_max / c_p);  // below the slew threshold
    auto r = run(constant(c / p.gain), "y", p, 10 * tau, tau / 4, GetParam());
    EXPECT_EQ(r->res.stats.guard_events, 0);
    ASSERT_EQ(r->tr.t.size(), 41u);
    for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
      const double t = r->tr.t[i];
      EXPECT_NEAR(r->tr.sig[i][r->v.offset], c * (1 - std::exp(-t / tau)), 1e-7 * c) << "t = " << t;
      EXPECT_NEAR(r->tr.sig[i][r->vdot.offset], c * std::exp(-t / tau) / tau, 1e-7 * c / tau) << "t = " << t;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AmplifierBackends, AmplifierPeakSolvers,
                         ::testing::Values(SolverMethod::cvode, SolverMethod::odeint));

TEST(AmplifierPeak, OutputResistanceDerivesTheBandwidth) {
  AmplifierParams p;
  p.r_out = 10.0;
  const Amplifier a("a", p);
  EXPECT_DOUBLE_EQ(a.tau(), 30e-6);
  EXPECT_DOUBLE_EQ(a.params().f_bw, 1.0 / (2 * std::numbers::pi * 30e-6));  // ≈ 5305 Hz
  ASSERT_EQ(a.parameters().size(), 9u);
  EXPECT_EQ(a.parameters()[1].name, "r_out");
  EXPECT_EQ(a.parameters()[1].unit, "Ohm");
  EXPECT_EQ(a.parameters()[2].name, "f_bw");
  EXPECT_DOUBLE_EQ(a.parameters()[2].value, 1.0 / (2 * std::numbers::pi * 30e-6));
  EXPECT_FALSE(a.has_peak());
  EXPECT_EQ(a.states().size(), 1u);
  EXPECT_EQ(a.guards().size(), 4u);
}

TEST(AmplifierPeak, SelectionRatesAndGuardConvention) {
  const Amplifier a("a", peak_params());
  const Hand h(peak_params());
  const double s = a.slew_threshold(), sp = a.slew_threshold(Amplifier::BudgetFull), T = 0.5e-3, vmax = 120.0;
  EXPECT_TRUE(a.has_peak());
  EXPECT_DOUBLE_EQ(a.slew_rate(), 3e4);
  EXPECT_DOUBLE_EQ(a.slew_rate(Amplifier::BudgetPartial), 1e5);
  EXPECT_DOUBLE_EQ(a.slew_rate(Amplifier::BudgetEmpty), 3e4);
  EXPECT_NEAR(s, h.s, 1e-15);
  EXPECT_NEAR(sp, h.s_pk, 1e-15);
  using P = std::pair<int, int>;
  // Full budget: kept while the current is at most I_max (|e| <= s), else in use.
  EXPECT_EQ(a.select(0.0, 0.5 * s, T, 0, 0), P(0, 0));
  EXPECT_EQ(a.select(0.0, s, T, 0, 0), P(0, 0));  // sticky at |e| = s
  EXPECT_EQ(a.select(0.0, s, T, 0, 1), P(0, 1));  // ... both ways
  EXPECT_EQ(a.select(0.0, 0.5 * s, T, 0, 1), P(0, 0));
  EXPECT_EQ(a.select(0.0, -1.5 * s, T, 0, 0), P(0, 1));
  EXPECT_EQ(a.select(0.0, 2 * sp, T, 0, 0), P(1, 1));  // a jump straight to the peak slew
  EXPECT_EQ(a.select(vmax, 5.0, T, 2, 0), P(2, 0));
  // Partial: the peak slew while budget remains.
  EXPECT_EQ(a.select(0.0, 2 * sp, 1e-4, 0, 1), P(1, 1));
  EXPECT_EQ(a.select(0.0, 0.5 * (s + sp), 1e-4, 1, 1), P(0, 1));  // below s_pk: linear
  // Empty: slewing at S; a reversal stays empty; the end of the slew refills.
  EXPECT_EQ(a.select(0.0, 2 * sp, 0.0, 1, 2), P(1, 2));
  EXPECT_EQ(a.select(0.0, 0.5 * (s + sp), 0.0, 1, 2), P(1, 2));  // below s_pk, above s
  EXPECT_EQ(a.select(0.0, -2 * sp, 0.0, 1, 2), P(-1, 2));
  EXPECT_EQ(a.select(0.0, s, 0.0, 1, 2), P(1, 2));  // sticky at e = s
  EXPECT_EQ(a.select(0.0, 0.5 * s, 0.0, 1, 2), P(0, 1));
  EXPECT_EQ(a.select(vmax, 5.0, 0.0, 1, 2), P(2, 1));
  // A spent budget with a linear mode drawing more than I_max: slew at S.
  EXPECT_EQ(a.select(0.0, 1.5 * s, 0.0, 0, 1), P(1, 2));
  EXPECT_EQ(a.select(0.0, s, 0.0, 0, 1), P(0, 1));
  EXPECT_EQ(a.select(0.0, 2 * sp, 0.0, 0, 1), P(1, 2));
  // ḃ: −1 at the peak slew, K at zero current, 0 at I_max and when held.
  EXPECT_EQ(a.budget_rate(10.0, 1, 1), -1.0);
  EXPECT_NEAR(a.budget_rate(0.0, 0, 1), h.K, 1e-15);
  EXPECT_NEAR(a.budget_rate(5.0, 2, 1), h.K, 1e-15);
  EXPECT_NEAR(a.budget_rate(s, 0, 1), 0.0, 1e-12);
  EXPECT_NEAR(a.budget_rate(sp, 0, 1), -1.0, 1e-12);
  EXPECT_EQ(a.budget_rate(0.0, 0, 0), 0.0);
  EXPECT_EQ(a.budget_rate(10.0, 1, 2), 0.0);
  EXPECT_DOUBLE_EQ(a.rate(10.0, 1, 2), 3e4);
  EXPECT_DOUBLE_EQ(a.rate(10.0, -1, 1), -1e5);
  // Inside each region every guard is negative: "rising" means leaving it.
  std::vector<double> g(7);
  const struct {
    double v, e, b;
    int m, level;
  } inside[] = {{50.0, 0.5 * s, T, 0, 0},      {50.0, 1.5 * s, 2e-4, 0, 1}, {50.0, 0.5 * s, 2e-4, 0, 1},
                {50.0, 3 * sp, 2e-4, 1, 1},    {50.0, -3 * sp, 2e-4, -1, 1}, {50.0, 3 * s, 0.0, 1, 2},
                {50.0, -3 * s, 0.0, -1, 2},    {vmax, 5.0, T, 2, 0},        {vmax, 5.0, 2e-4, 2, 1},
                {-20.0, -5.0, 2e-4, -2, 1}};
  for (const auto& c : inside) {
    a.guards_for(c.v, c.e, c.b, c.m, c.level, g);
    for (int k = 0; k < 7; ++k)
      EXPECT_LT(g[static_cast<std::size_t>(k)], 0.0) << "mode " << c.m << " level " << c.level << " guard " << k;
  }
  ASSERT_EQ(a.parameters().size(), 10u);
  EXPECT_EQ(a.parameters()[8].name, "i_peak");
  EXPECT_EQ(a.parameters()[9].name, "t_peak");
  ASSERT_EQ(a.states().size(), 2u);
  EXPECT_EQ(a.states()[1].name, "budget");
  EXPECT_EQ(a.states()[1].initial, T);
  ASSERT_EQ(a.discrete_states().size(), 2u);
  EXPECT_EQ(a.discrete_states()[1].name, "budget_level");
  ASSERT_EQ(a.guards().size(), 7u);
  EXPECT_EQ(a.guards()[Amplifier::GuardPeakEmpty].name, "peak_empty");
}

TEST(AmplifierPeak, ParameterValidationNamesParameter) {
  auto with = [](auto f) {
    AmplifierParams p;
    f(p);
    return p;
  };
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.i_peak = 0.2; })); },
                 {"amplifier block 'amp7': parameter i_peak = 0.2 A violates i_peak > i_max (finite; i_max = 0.3 A)"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.i_peak = 0.3; })); },
                 {"i_peak = 0.3 A", "i_peak > i_max"});
  expect_message([&] {
    Amplifier("amp7", with([](AmplifierParams& p) { p.i_peak = std::numeric_limits<double>::infinity(); }));
  },
                 {"i_peak = inf A", "i_peak > i_max"});
  expect_message([&] {
    Amplifier("amp7", with([](AmplifierParams& p) { p.i_peak = std::numeric_limits<double>::quiet_NaN(); }));
  },
                 {"i_peak = nan A"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.i_peak = 1e200; })); },
                 {"parameter i_peak = 1e+200 A", "1/(i_peak^2 - i_max^2)"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.t_peak = 0.0; })); },
                 {"amplifier block 'amp7': parameter t_peak = 0 s violates t_peak > 0 (finite)"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.t_peak = -5e-3; })); },
                 {"t_peak = -0.005 s", "t_peak > 0"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.r_out = -1.0; })); },
                 {"amplifier block 'amp7': parameter r_out = -1 Ohm violates r_out > 0 (finite)"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.r_out = 0.0; })); }, {"r_out = 0 Ohm"});
  expect_message([&] {
    Amplifier("amp7", with([](AmplifierParams& p) {
                p.r_out = 1e300;
                p.c_p = 1e10;
              }));
  },
                 {"parameter r_out = 1e+300 Ohm (tau = inf s)", "tau = r_out c_p"});
  EXPECT_NO_THROW(Amplifier("amp7", peak_params()));
}

}  // namespace

}  // namespace test_amplifier_peak
