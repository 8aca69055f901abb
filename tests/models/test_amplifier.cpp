// The amplifier model (models/amplifier.hpp) against analytic oracles: the small-signal
// exponential, the slew ramp and its hand-over to the exponential, the range limit
// entered and left at analytic instants, and mode re-selection at DSP ticks, with the
// exact number of guard events in every run (no chattering).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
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

namespace test_amplifier {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_util::expect_message;
using namespace pztsim::testing_amplifier;

/// y = c0 + a t (V).
class AffineSource : public Block {
 public:
  AffineSource(std::string n, double c0, double a) : Block(std::move(n)), c0_(c0), a_(a) {
    declare_output({"y", 1, "V"});
  }
  std::string kind() const override { return "test_affine_source"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override { y[0] = c0_ + a_ * t; }

 private:
  double c0_, a_;
};

/// An independent piecewise-analytic solution of the amplifier for a piecewise-constant
/// drive target c(t) = G u(t) (a list of (t_k, c_k), t_0 = 0): in each constant segment
/// the output holds at a range limit, slews at ±S, or relaxes exponentially to c, and
/// the instants where it switches inside a segment are the expected guard events.
struct Oracle {
  struct Piece {
    double t0;
    int kind;  // 0 exponential towards c, ±1 slew, 2 hold
    double v0, c;
  };
  struct Ev {
    double t;
    int guard;
  };
  double tau, S;
  std::vector<Piece> pieces;
  std::vector<Ev> events;

  double v(double t) const {
    const Piece* p = &pieces.front();
    for (const auto& q : pieces)
      if (q.t0 <= t) p = &q;
    const double dt = t - p->t0;
    switch (p->kind) {
      case 0:
        return p->c + (p->v0 - p->c) * std::exp(-dt / tau);
      case 2:
        return p->v0;
      default:
        return p->v0 + p->kind * S * dt;
    }
  }

  Oracle(const std::vector<std::pair<double, double>>& cmd, double t_end, const AmplifierParams& p)
      : tau(1.0 / (2.0 * std::numbers::pi * p.f_bw)), S(p.i_max / p.c_p) {
    const double s = tau * S;
    double v = p.v0;
    for (std::size_t k = 0; k < cmd.size(); ++k) {
      const double c = cmd[k].second;
      const double tb = k + 1 < cmd.size() ? cmd[k + 1].first : t_end;
      double t = cmd[k].first;
      while (t < tb) {
        if ((v >= p.v_max && c > p.v_max) || (v <= p.v_min && c < p.v_min)) {
          pieces.push_back({t, 2, v, c});
          break;
        }
        if (std::abs(c - v) > s) {
          const int dir = c > v ? 1 : -1;
          const double lim = dir > 0 ? p.v_max : p.v_min;
          const double d_slew = std::abs(c - v) - s, d_lim = dir * (lim - v);
          const bool hits_limit = d_lim < d_slew;
          const double dt = (hits_limit ? d_lim : d_slew) / S;
          pieces.push_back({t, dir, v, c});
          if (t + dt >= tb) {
            v += dir * S * (tb - t);
            break;
          }
          t += dt;
          if (hits_limit) {
            v = lim;
            events.push_back({t, dir > 0 ? 2 : 3});
          } else {
            v = c - dir * s;
            events.push_back({t, dir > 0 ? 0 : 1});
          }
          continue;
        }
        pieces.push_back({t, 0, v, c});
        double dt = std::numeric_limits<double>::infinity();
        if (c > p.v_max) dt = tau * std::log((c - v) / (c - p.v_max));
        if (c < p.v_min) dt = tau * std::log((v - c) / (p.v_min - c));
        if (t + dt >= tb) {
          v = c + (v - c) * std::exp(-(tb - t) / tau);
          break;
        }
        t += dt;
        v = c > p.v_max ? p.v_max : p.v_min;
        events.push_back({t, c > p.v_max ? 2 : 3});
      }
    }
  }
};

class AmplifierSolvers : public ::testing::TestWithParam<SolverMethod> {};

// A step small enough not to slew: v = G u (1 − e^{−t/τ}), no event, not limited.
TEST_P(AmplifierSolvers, SmallSignalStepIsFirstOrder) {
  const AmplifierParams p;
  const double u = 0.1, tau = 1.0 / (2 * std::numbers::pi * p.f_bw);
  ASSERT_LT(p.gain * u, tau * p.i_max / p.c_p);  // below the slew threshold
  auto r = run(constant(u), "y", p, 10 * tau, tau / 4, GetParam());
  EXPECT_EQ(r->res.stats.guard_events, 0);
  ASSERT_EQ(r->tr.t.size(), 41u);
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    const double v = p.gain * u * (1 - std::exp(-t / tau)), vdot = p.gain * u * std::exp(-t / tau) / tau;
    const auto& y = r->tr.sig[i];
    EXPECT_NEAR(y[r->v.offset], v, 1e-7 * std::abs(v)) << "t = " << t;
    EXPECT_NEAR(y[r->vdot.offset], vdot, 1e-7 * p.gain * u / tau) << "t = " << t;
    EXPECT_EQ(y[r->limited.offset], 0.0);
    EXPECT_EQ(r->tr.d[i][r->mode], 0.0);
  }
}

// A large step of either sign (G u = 50 V, −15 V): a pure slew ramp v = ±S t until
// (G u − v)/τ = ±S at t1 = (|G u| − τ S)/S (one located event), then the exponential
// approach v = G u ∓ τ S e^{−(t − t1)/τ}.
TEST_P(AmplifierSolvers, LargeStepSlewsThenRelaxes) {
  const AmplifierParams p;
  const double tau = 1.0 / (2 * std::numbers::pi * p.f_bw), S = p.i_max / p.c_p, s = tau * S;
  for (int sign : {1, -1}) {
    const double c = sign > 0 ? 50.0 : -15.0, u = c / p.gain;  // inside the range
    const double t1 = (std::abs(c) - s) / S;
    const double t_end = t1 + 8 * tau;
    auto r = run(constant(u), "y", p, t_end, 1e-5, GetParam());
    const auto ev = r->tr.of_block(r->amp);
    ASSERT_EQ(ev.size(), 1u) << "sign " << sign;
    EXPECT_EQ(r->res.stats.guard_events, 1);
    EXPECT_NEAR(ev[0].t, t1, 1e-9) << "sign " << sign;
    EXPECT_EQ(ev[0].guard, sign > 0 ? Amplifier::GuardSlewHigh : Amplifier::GuardSlewLow);
    EXPECT_EQ(ev[0].direction, 1);
    for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
      const double t = r->tr.t[i];
      const bool slewing = t < t1;
      const double v = slewing ? sign * S * t : c - sign * s * std::exp(-(t - t1) / tau);
      const double vdot = slewing ? sign * S : sign * S * std::exp(-(t - t1) / tau);
      const auto& y = r->tr.sig[i];
      EXPECT_NEAR(y[r->v.offset], v, 1e-8 * std::abs(c)) << "sign " << sign << ", t = " << t;
      EXPECT_NEAR(y[r->vdot.offset], vdot, 1e-7 * S) << "sign " << sign << ", t = " << t;
      EXPECT_EQ(y[r->limited.offset], slewing ? 1.0 : 0.0) << "t = " << t;
      EXPECT_EQ(r->tr.d[i][r->mode], slewing ? sign * 1.0 : 0.0) << "t = " << t;
      // The excess beyond the threshold, at the input: (c − v ∓ s)/G while slewing
      // (falling linearly to 0 at t1), 0 after; never at a range limit.
      const double excess = slewing ? (c - v - sign * s) / p.gain : 0.0;
      EXPECT_NEAR(y[r->dg.signal("amp", "slew_excess").offset], excess, 1e-8 * std::abs(c) / p.gain) << "t = " << t;
      EXPECT_EQ(y[r->dg.signal("amp", "at_range").offset], 0.0) << "t = " << t;
    }
  }
}

// A command G u(t) = 150 V − b t: the output slews (v = S t), reaches V_max at
// t_a = V_max/S while the drive still pushes outward, holds V_max exactly, leaves it
// where the drive turns inward, t_b = (150 V − V_max)/b, and then follows the ramp:
// v = 150 − b t + b τ − b τ e^{−(t − t_b)/τ} (|v̇| < b < S, no further slewing).
TEST_P(AmplifierSolvers, RangeLimitHeldExactlyAndLeftWhenDriveTurnsInward) {
  const AmplifierParams p;
  const double tau = 1.0 / (2 * std::numbers::pi * p.f_bw), S = p.i_max / p.c_p;
  const double c0 = 150.0, b = 1e4;
  const double t_a = p.v_max / S, t_b = (c0 - p.v_max) / b, t_end = 5e-3;
  ASSERT_GT(c0 - b * t_a - p.v_max, tau * S);  // still slewing when V_max is reached
  auto r = run(std::make_shared<AffineSource>("src", c0 / p.gain, -b / p.gain), "y", p, t_end, 5e-5, GetParam());
  const auto ev = r->tr.of_block(r->amp);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(r->res.stats.guard_events, 2);
  EXPECT_NEAR(ev[0].t, t_a, 1e-9);
  EXPECT_NEAR(ev[1].t, t_b, 1e-9);
  for (const auto& e : ev) {
    EXPECT_EQ(e.guard, Amplifier::GuardRangeHigh);
    EXPECT_EQ(e.direction, 1);
  }
  int held = 0;
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    const auto& y = r->tr.sig[i];
    // A grid point at an event instant may be sampled on either side of it.
    if (std::abs(t - t_a) < 1e-9 || std::abs(t - t_b) < 1e-9) continue;
    if (t < t_a) {
      EXPECT_NEAR(y[r->v.offset], S * t, 1e-9 * p.v_max) << "t = " << t;
      EXPECT_EQ(y[r->vdot.offset], S);
      EXPECT_EQ(r->tr.d[i][r->mode], 1.0);
    } else if (t < t_b) {
      EXPECT_EQ(y[r->v.offset], p.v_max) << "t = " << t;
      EXPECT_EQ(r->tr.x[i][r->xv], p.v_max) << "t = " << t;
      EXPECT_EQ(y[r->vdot.offset], 0.0);
      EXPECT_EQ(y[r->limited.offset], 1.0);
      EXPECT_EQ(y[r->dg.signal("amp", "at_range").offset], 1.0);
      EXPECT_EQ(y[r->dg.signal("amp", "slew_excess").offset], 0.0);
      EXPECT_EQ(r->tr.d[i][r->mode], 2.0);
      ++held;
    } else {
      const double v = c0 - b * t + b * tau - b * tau * std::exp(-(t - t_b) / tau);
      const double vdot = -b + b * std::exp(-(t - t_b) / tau);
      EXPECT_NEAR(y[r->v.offset], v, 1e-9 * p.v_max) << "t = " << t;
      EXPECT_NEAR(y[r->vdot.offset], vdot, 1e-7 * b) << "t = " << t;
      EXPECT_EQ(y[r->limited.offset], 0.0);
    }
  }
  EXPECT_GT(held, 30);
}

// Without a slew limit in the way (large I_max): the small-signal exponential reaches
// V_max at τ ln(c/(c − V_max)); a step-down of the command at a known time leaves the
// limit at that instant (mode re-selected, no guard event); a step to a negative
// command reaches V_min at its analytic time and holds it exactly.
TEST_P(AmplifierSolvers, RangeLimitsFromTheLinearRegimeWithCommandSteps) {
  AmplifierParams p;
  p.i_max = 300.0;  // S = 1e8 V/s, τ S ≈ 3200 V: never slews here
  const double tau = 1.0 / (2 * std::numbers::pi * p.f_bw);
  const double t_d = 5e-4, t_n = 1e-3, t_end = 1.6e-3;
  const double c1 = 150.0, c2 = 110.0, c3 = -50.0;
  const double t_hi = tau * std::log(c1 / (c1 - p.v_max));
  const double v_at_tn = c2 + (p.v_max - c2) * std::exp(-(t_n - t_d) / tau);
  const double t_lo = t_n + tau * std::log((v_at_tn - c3) / (p.v_min - c3));
  ASSERT_LT(t_lo, t_end);

  auto r = std::make_unique<AmpRun>();
  r->dg.add(std::make_shared<Reference>(
      "src", std::vector<ReferenceStep>{{0.0, c1 / p.gain}, {t_d, c2 / p.gain}, {t_n, c3 / p.gain}}, "V"));
  r->amp = r->dg.add(std::make_shared<Amplifier>("amp", p));
  r->dg.connect("src", "r", "amp", "u");
  r->dg.finalize();
  r->res = simulate(r->dg, r->dg.make_context(), t_end, 2e-5, tight(GetParam()), &r->tr);
  const auto v_sig = r->dg.signal("amp", "v"), lim = r->dg.signal("amp", "limited");
  const auto mode = static_cast<std::size_t>(r->dg.discrete_index("amp", "mode"));

  const auto ev = r->tr.of_block(r->amp);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_NEAR(ev[0].t, t_hi, 1e-9);
  EXPECT_EQ(ev[0].guard, Amplifier::GuardRangeHigh);
  EXPECT_NEAR(ev[1].t, t_lo, 1e-9);
  EXPECT_EQ(ev[1].guard, Amplifier::GuardRangeLow);
  EXPECT_EQ(r->res.stats.guard_events, 4);  // + the two steps of the reference

  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    const double v = r->tr.sig[i][v_sig.offset];
    const double m = r->tr.d[i][mode];
    if (t < t_hi) {
      EXPECT_NEAR(v, c1 * (1 - std::exp(-t / tau)), 1e-9 * p.v_max) << "t = " << t;
      EXPECT_EQ(m, 0.0);
    } else if (t < t_d) {
      EXPECT_EQ(v, p.v_max) << "t = " << t;
      EXPECT_EQ(m, 2.0);
      EXPECT_EQ(r->tr.sig[i][lim.offset], 1.0);
    } else if (t < t_n) {
      EXPECT_NEAR(v, c2 + (p.v_max - c2) * std::exp(-(t - t_d) / tau), 1e-9 * p.v_max) << "t = " << t;
      EXPECT_EQ(m, 0.0);
    } else if (t < t_lo) {
      EXPECT_NEAR(v, c3 + (v_at_tn - c3) * std::exp(-(t - t_n) / tau), 1e-9 * p.v_max) << "t = " << t;
      EXPECT_EQ(m, 0.0);
    } else {
      EXPECT_EQ(v, p.v_min) << "t = " << t;
      EXPECT_EQ(r->tr.x[i][static_cast<std::size_t>(r->dg.state_index("amp", "v"))], p.v_min);
      EXPECT_EQ(m, -2.0);
    }
  }
}

// A DSP-held command jumping at ticks (20 kHz) through the range, slew and linear
// regions, with direct jumps range→slew low, range→linear and slew low→slew high, and
// located slew exits and range entries between ticks: refresh_modes re-selects
// the mode at the ticks, and the output follows an independent piecewise-analytic
// solution, with exactly its guard events (every one located once: no chattering).
TEST_P(AmplifierSolvers, DspTicksReselectModesAndMatchPiecewiseSolution) {
  AmplifierParams p;
  p.v0 = 112.0;
  const double ts = 5e-5;
  const std::vector<double> u{13.0, 13.0, 13.0, 11.4, 14.0, 11.7, 11.5, 12.5, 12.5, 0.5, -9.0, -9.0,
                              -2.5, -2.5, -0.5, 9.5, 9.5, 9.5};
  std::vector<std::pair<double, double>> cmd;
  for (std::size_t k = 0; k < u.size(); ++k) cmd.push_back({static_cast<double>(k) * ts, p.gain * u[k]});
  const double t_end = static_cast<double>(u.size()) * ts;
  const Oracle oracle(cmd, t_end, p);
  auto r = run(std::make_shared<HeldCommand>("src", ts, u), "y", p, t_end, ts / 5, GetParam());

  const auto ev = r->tr.of_block(r->amp);
  ASSERT_EQ(ev.size(), oracle.events.size());
  EXPECT_EQ(r->res.stats.guard_events, static_cast<long>(oracle.events.size()));
  EXPECT_EQ(oracle.events.size(), 5u);
  for (std::size_t i = 0; i < ev.size(); ++i) {
    EXPECT_NEAR(ev[i].t, oracle.events[i].t, 1e-9) << "event " << i;
    EXPECT_EQ(ev[i].guard, oracle.events[i].guard) << "event " << i;
  }
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    EXPECT_NEAR(r->tr.sig[i][r->v.offset], oracle.v(t), 1e-8 * p.v_max) << "t = " << t;
    EXPECT_GE(r->tr.sig[i][r->v.offset], p.v_min);
    EXPECT_LE(r->tr.sig[i][r->v.offset], p.v_max);
  }
}

INSTANTIATE_TEST_SUITE_P(AmplifierBackends, AmplifierSolvers, ::testing::Values(SolverMethod::cvode, SolverMethod::odeint));

TEST(Amplifier, ModeSelectionAndGuardConvention) {
  const Amplifier a("a", {});
  const double s = a.slew_threshold(), vmax = 120.0, vmin = -20.0;
  EXPECT_NEAR(a.tau(), 1.0 / (2 * std::numbers::pi * 4.97e3), 1e-18);
  EXPECT_DOUBLE_EQ(a.slew_rate(), 1e5);
  // Fresh selection.
  EXPECT_EQ(a.select_mode(0.0, 0.5 * s, 0), Amplifier::Linear);
  EXPECT_EQ(a.select_mode(0.0, 2 * s, 0), Amplifier::SlewHigh);
  EXPECT_EQ(a.select_mode(0.0, -2 * s, 0), Amplifier::SlewLow);
  EXPECT_EQ(a.select_mode(vmax, 1.0, 0), Amplifier::RangeHigh);
  EXPECT_EQ(a.select_mode(vmax, 2 * s, 1), Amplifier::RangeHigh);  // range before slew
  EXPECT_EQ(a.select_mode(vmin, -1.0, 0), Amplifier::RangeLow);
  EXPECT_EQ(a.select_mode(vmax, -2 * s, 2), Amplifier::SlewLow);   // jump out of the limit
  // Sticky closed regions (the boundary keeps the current mode).
  EXPECT_EQ(a.select_mode(0.0, s, 1), Amplifier::SlewHigh);
  EXPECT_EQ(a.select_mode(0.0, s, 0), Amplifier::Linear);
  EXPECT_EQ(a.select_mode(vmax, 0.0, 2), Amplifier::RangeHigh);
  EXPECT_EQ(a.select_mode(vmax, 0.0, 0), Amplifier::Linear);
  EXPECT_EQ(a.select_mode(vmin, 0.0, -2), Amplifier::RangeLow);
  EXPECT_EQ(a.select_mode(vmin, 0.0, 0), Amplifier::Linear);
  EXPECT_EQ(a.select_mode(0.0, 0.5 * s, 1), Amplifier::Linear);
  // Rates.
  EXPECT_EQ(a.rate(1.0, 0), 1.0 / a.tau());
  EXPECT_EQ(a.rate(100.0, 1), 1e5);
  EXPECT_EQ(a.rate(-100.0, -1), -1e5);
  EXPECT_EQ(a.rate(100.0, 2), 0.0);
  // Inside each mode's region every guard is negative: "rising" means leaving it.
  std::vector<double> g(4);
  const struct {
    double v, e;
    int m;
  } inside[] = {{50.0, 0.3 * s, 0}, {50.0, 3 * s, 1}, {50.0, -3 * s, -1}, {vmax, 5.0, 2}, {vmin, -5.0, -2},
                {vmax - 1.0, 0.0, 0}, {vmin + 1.0, 0.0, 0}};
  for (const auto& c : inside) {
    a.guards_for(c.v, c.e, c.m, g);
    for (int k = 0; k < 4; ++k) EXPECT_LT(g[static_cast<std::size_t>(k)], 0.0) << "mode " << c.m << " guard " << k;
  }
  EXPECT_EQ(a.kind(), "amplifier");
  EXPECT_EQ(a.parameters().size(), 8u);  // gain … v0, offset
  EXPECT_EQ(a.parameters()[0].name, "gain");
  EXPECT_EQ(a.parameters()[0].unit, "V/V");
  EXPECT_EQ(a.states()[0].typical, 10.0);
}

// The DC offset moves the rest: with v0 = V_off a small command step is the same
// first-order response about V_off, v = V_off + G u (1 − e^{−t/τ}).
TEST_P(AmplifierSolvers, OffsetMovesTheRestAndNotTheResponse) {
  AmplifierParams p;
  p.offset = 50.0;
  p.v0 = 50.0;
  const double u = -0.1, tau = 1.0 / (2 * std::numbers::pi * p.f_bw);
  auto r = run(constant(u), "y", p, 10 * tau, tau / 4, GetParam());
  EXPECT_EQ(r->res.stats.guard_events, 0);
  for (std::size_t i = 0; i < r->tr.t.size(); ++i) {
    const double t = r->tr.t[i];
    EXPECT_NEAR(r->tr.sig[i][r->v.offset], 50.0 + p.gain * u * (1 - std::exp(-t / tau)), 1e-7) << "t = " << t;
  }
  // At rest (u = 0) it stays at V_off exactly.
  auto rest = run(constant(0.0), "y", p, 10 * tau, tau, GetParam());
  for (std::size_t i = 0; i < rest->tr.t.size(); ++i) EXPECT_EQ(rest->tr.sig[i][rest->v.offset], 50.0);
}

TEST(Amplifier, ParameterValidationNamesParameter) {
  auto with = [](auto f) {
    AmplifierParams p;
    f(p);
    return p;
  };
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.gain = 0.0; })); },
                 {"'amp7'", "gain = 0", "gain > 0"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.gain = -2.0; })); },
                 {"gain = -2 V/V"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.f_bw = -1.0; })); },
                 {"'amp7'", "f_bw = -1 Hz", "f_bw > 0"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.f_bw = std::numeric_limits<double>::infinity(); })); },
                 {"f_bw = inf", "finite"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.i_max = 0.0; })); },
                 {"i_max = 0 A", "i_max > 0"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.c_p = std::numeric_limits<double>::quiet_NaN(); })); },
                 {"c_p = nan", "c_p > 0"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.v_max = std::numeric_limits<double>::quiet_NaN(); })); },
                 {"v_max = nan", "finite"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.v_min = 130.0; })); },
                 {"'amp7'", "v_min = 130 V", "v_max = 120 V", "v_min < v_max"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.v0 = 121.0; })); },
                 {"v0 = 121 V", "v_min <= v0 <= v_max"});
  expect_message([&] { Amplifier("amp7", with([](AmplifierParams& p) { p.offset = -25.0; })); },
                 {"offset = -25 V", "v_min <= offset <= v_max"});
  EXPECT_NO_THROW(Amplifier("amp7", AmplifierParams{}));
}

}  // namespace

}  // namespace test_amplifier
