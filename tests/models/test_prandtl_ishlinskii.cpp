// The Prandtl–Ishlinskii PZT: the play operator against a hand-derived piecewise-linear
// solution, the continuous-time block through the simulator against hand-computed
// corner times and the sampled operator, the rate-dependent thresholds against the
// exact rate filter, the closed-form inverse against hand values and round trips on
// random inputs, NNLS against its optimality conditions, and the fit to the default
// Bouc-Wen stage against the Bouc-Wen block simulated by the solver.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/amplifier.hpp"
#include "models/bouc_wen.hpp"
#include "models/dsp.hpp"
#include "models/prandtl_ishlinskii.hpp"
#include "models/prandtl_ishlinskii_fit.hpp"
#include "models/waveform.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_prandtl_ishlinskii {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_util::expect_message;

constexpr double kPi = std::numbers::pi;

SolverOptions tight(SolverMethod method = SolverMethod::cvode) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-10;  // atol = 1e-9 V for z (typical 10 V)
  return o;
}

// ------------------------------------------------ drives

/// Piecewise-linear V through the points (t_k, V_k), with its exact slope as V̇.
class PwlDrive : public Block {
 public:
  PwlDrive(std::string n, std::vector<double> t, std::vector<double> v)
      : Block(std::move(n)), t_(std::move(t)), v_(std::move(v)) {
    declare_output({"v", 1, "V"});
    declare_output({"vdot", 1, "V/s"});
  }
  std::string kind() const override { return "test_pi_pwl"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override {
    std::size_t k = 0;
    while (k + 2 < t_.size() && t >= t_[k + 1]) ++k;
    const double slope = (v_[k + 1] - v_[k]) / (t_[k + 1] - t_[k]);
    y[0] = v_[k] + slope * (t - t_[k]);
    y[1] = slope;
  }

 private:
  std::vector<double> t_, v_;
};

/// V = V0 + A sin(2π f t) and its exact derivative.
class SineDrive : public Block {
 public:
  SineDrive(std::string n, double v0, double a, double f) : Block(std::move(n)), v0_(v0), a_(a), w_(2 * kPi * f) {
    declare_output({"v", 1, "V"});
    declare_output({"vdot", 1, "V/s"});
  }
  std::string kind() const override { return "test_pi_sine"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override {
    y[0] = v0_ + a_ * std::sin(w_ * t);
    y[1] = a_ * w_ * std::cos(w_ * t);
  }

 private:
  double v0_, a_, w_;
};

/// Triangle between lo and hi with slope ±c, starting at lo and rising.
class TriangleDrive : public Block {
 public:
  TriangleDrive(std::string n, double lo, double hi, double c)
      : Block(std::move(n)), lo_(lo), hi_(hi), c_(c), half_((hi - lo) / c) {
    declare_output({"v", 1, "V"});
    declare_output({"vdot", 1, "V/s"});
  }
  std::string kind() const override { return "test_pi_triangle"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override {
    const double k = std::floor(t / half_), s = t - k * half_;
    const bool rising = std::fmod(k, 2.0) == 0.0;
    y[0] = rising ? lo_ + c_ * s : hi_ - c_ * s;
    y[1] = rising ? c_ : -c_;
  }

 private:
  double lo_, hi_, c_, half_;
};

// ------------------------------------------------ recording

struct Row {
  double t, v, vdot, x, h;
  std::vector<double> z, mode;
};

/// Grid and event-after samples (in time order) and the guard events of block "pzt".
class Trace : public Observer {
 public:
  void sample(const Diagram& dg, const Context& c, SampleKind k) override {
    if (k != SampleKind::EventBefore) all.push_back(row(dg, c));
  }
  void guard_event(const Diagram& dg, const Context& c, int b, int guard, int) override {
    if (dg.block(b).name() != "pzt") return;
    event_t.push_back(c.t);
    event_guard.push_back(dg.block(b).guards()[static_cast<std::size_t>(guard)].name);
    event_vdot.push_back(c.signals[static_cast<std::size_t>(dg.signal("drv", "vdot").offset)]);
  }
  std::vector<Row> all;
  std::vector<double> event_t, event_vdot;
  std::vector<std::string> event_guard;

 private:
  static Row row(const Diagram& dg, const Context& c) {
    const auto sig = [&](const char* b, const char* p, int i = 0) {
      return c.signals[static_cast<std::size_t>(dg.signal(b, p).offset + i)];
    };
    Row r{c.t, sig("drv", "v"), sig("drv", "vdot"), sig("pzt", "x"), sig("pzt", "h"), {}, {}};
    const auto& blk = dg.block(dg.block_index("pzt"));
    const int m = blk.outputs()[2].width;
    for (int i = 0; i < m; ++i) {
      r.z.push_back(sig("pzt", "z", i));
      r.mode.push_back(c.d[static_cast<std::size_t>(dg.discrete_index("pzt", "mode" + std::to_string(i + 1)))]);
    }
    return r;
  }
};

struct Run {
  Trace trace;
  SimulationResult result;
};

Run run(std::shared_ptr<const Block> drive, const PrandtlIshlinskiiParams& p, double t_end, double dt,
        const SolverOptions& opt) {
  Diagram dg;
  dg.add(std::move(drive));
  dg.add(std::make_shared<PrandtlIshlinskiiPzt>("pzt", p));
  dg.connect("drv", "v", "pzt", "v");
  dg.connect("drv", "vdot", "pzt", "vdot");
  dg.finalize();
  Run r;
  r.result = simulate(dg, dg.make_context(), t_end, dt, opt, &r.trace);
  return r;
}

PrandtlIshlinskiiParams params_of(double w0, std::vector<double> r, std::vector<double> w, double v0 = 0.0) {
  PrandtlIshlinskiiParams p;
  p.op.w0 = w0;
  p.op.r = std::move(r);
  p.op.w = std::move(w);
  p.v0 = v0;
  return p;
}

/// The sampled operator on the trace's V (all samples in time order, from the block's
/// initial state), column i of the play outputs.
std::vector<std::vector<double>> sampled_plays(const PrandtlIshlinskiiParams& p, const std::vector<Row>& rows,
                                               const std::vector<double>& shift = {}) {
  std::vector<double> z = p.z0.empty() ? std::vector<double>(p.op.r.size(), 0.0) : p.z0;
  std::vector<std::vector<double>> out;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double v = rows[k].v;
    std::vector<double> one{v}, s;
    if (!shift.empty()) s.push_back(shift[k]);
    apply_prandtl_ishlinskii(p.op, one, z, s);
    out.push_back(z);
  }
  return out;
}

// ------------------------------------------------ the hand-derived piecewise-linear case
//
// V through (0, 0) (1, 10) (2, 4) (3, 9) (3.5, 6.5) (4.5, 12): slopes 10, −6, 5, −5, 5.5 V/s.
// Play r = 1 from z = 0:
//   inside until V − 0 = 1 (t = 0.1); up edge z = V − 1 to 9 at t = 1; inside until
//   V + 1 = 9, V = 8 (t = 1 + 2/6); down edge z = V + 1 to 5 at t = 2; inside until
//   V − 1 = 5, V = 6 (t = 2.4); up edge to 8 at t = 3; inside until V + 1 = 8, V = 7
//   (t = 3.4); down edge to 7.5 at t = 3.5; inside until V − 1 = 7.5, V = 8.5
//   (t = 3.5 + 2/5.5); up edge from there.
// Play r = 2 from z = 0:
//   inside until V = 2 (t = 0.2); up edge to 8 at t = 1; inside until V + 2 = 8, V = 6
//   (t = 1 + 4/6); down edge to 6 at t = 2; inside until V − 2 = 6, V = 8 (t = 2.8); up
//   edge to 7 at t = 3; inside through the minor reversal 9 → 6.5 → (V + 2 ≥ 8.5 > 7)
//   until V − 2 = 7, V = 9 (t = 3.5 + 2.5/5.5); up edge from there.

const std::vector<double> kPwlT{0.0, 1.0, 2.0, 3.0, 3.5, 4.5};
const std::vector<double> kPwlV{0.0, 10.0, 4.0, 9.0, 6.5, 12.0};

double pwl_v(double t) {
  if (t <= 1.0) return 10.0 * t;
  if (t <= 2.0) return 10.0 - 6.0 * (t - 1.0);
  if (t <= 3.0) return 4.0 + 5.0 * (t - 2.0);
  if (t <= 3.5) return 9.0 - 5.0 * (t - 3.0);
  return 6.5 + 5.5 * (t - 3.5);
}

double hand_z1(double t) {
  if (t <= 0.1) return 0.0;
  if (t <= 1.0) return 10.0 * t - 1.0;
  if (t <= 1.0 + 2.0 / 6.0) return 9.0;
  if (t <= 2.0) return 10.0 - 6.0 * (t - 1.0) + 1.0;
  if (t <= 2.4) return 5.0;
  if (t <= 3.0) return 4.0 + 5.0 * (t - 2.0) - 1.0;
  if (t <= 3.4) return 8.0;
  if (t <= 3.5) return 9.0 - 5.0 * (t - 3.0) + 1.0;
  if (t <= 3.5 + 2.0 / 5.5) return 7.5;
  return 6.5 + 5.5 * (t - 3.5) - 1.0;
}

double hand_z2(double t) {
  if (t <= 0.2) return 0.0;
  if (t <= 1.0) return 10.0 * t - 2.0;
  if (t <= 1.0 + 4.0 / 6.0) return 8.0;
  if (t <= 2.0) return 10.0 - 6.0 * (t - 1.0) + 2.0;
  if (t <= 2.8) return 6.0;
  if (t <= 3.0) return 4.0 + 5.0 * (t - 2.0) - 2.0;
  if (t <= 3.5 + 2.5 / 5.5) return 7.0;
  return 6.5 + 5.5 * (t - 3.5) - 2.0;
}

/// The hand-derived corner events in time order: (time, guard).
const std::vector<std::pair<double, std::string>> kPwlEvents{
    {0.1, "edge1"},      {0.2, "edge2"},     {1.0, "up_turn"},   {1.0 + 2.0 / 6.0, "edge1"},
    {1.0 + 4.0 / 6.0, "edge2"}, {2.0, "down_turn"}, {2.4, "edge1"},    {2.8, "edge2"},
    {3.0, "up_turn"},    {3.4, "edge1"},     {3.5, "down_turn"}, {3.5 + 2.0 / 5.5, "edge1"},
    {3.5 + 2.5 / 5.5, "edge2"}};

/// w0 = 0.5, w = (0.3, 0.2) for the plays r = 1 and r = 2 above.
PrandtlIshlinskiiParams pwl_params() { return params_of(0.5, {1.0, 2.0}, {0.3, 0.2}); }

TEST(PlayOperator, SampledPiecewiseLinearMatchesHandDerivation) {
  // Samples every 0.01 s and at the corners and hand-computed edge times.
  std::vector<double> ts;
  for (int k = 0; k <= 440; ++k) ts.push_back(k * 0.01);
  for (const auto& e : kPwlEvents) ts.push_back(e.first);
  std::sort(ts.begin(), ts.end());
  std::vector<double> v;
  for (const double t : ts) v.push_back(pwl_v(t));
  std::vector<double> z(2, 0.0);
  double err = 0.0;
  for (std::size_t k = 0; k < ts.size(); ++k) {
    const std::vector<double> one{v[k]};
    const auto y = apply_prandtl_ishlinskii(pwl_params().op, one, z);
    err = std::max({err, std::abs(z[0] - hand_z1(ts[k])), std::abs(z[1] - hand_z2(ts[k]))});
    EXPECT_NEAR(y[0], 0.5 * v[k] + 0.3 * hand_z1(ts[k]) + 0.2 * hand_z2(ts[k]), 1e-12) << "t = " << ts[k];
  }
  EXPECT_LT(err, 1e-12);
  // The whole sequence at once gives the same, and play_update is the clamp.
  const auto y_all = apply_prandtl_ishlinskii(pwl_params().op, v);
  EXPECT_NEAR(y_all.back(), 0.5 * 11.45 + 0.3 * hand_z1(4.4) + 0.2 * hand_z2(4.4), 1e-12);  // V(4.4) = 11.45
  EXPECT_EQ(play_update(5.0, 1.0, 0.0), 4.0);
  EXPECT_EQ(play_update(5.0, 1.0, 9.0), 6.0);
  EXPECT_EQ(play_update(5.0, 1.0, 5.5), 5.5);
}

class PiSolvers : public ::testing::TestWithParam<SolverMethod> {};

// The block through the simulator: every corner event at its hand-computed time (once,
// in order, by the right guard), and z, x, h at every sample equal to the hand solution
// and to the sampled operator on the same V.
TEST_P(PiSolvers, PiecewiseLinearCornersAndPlays) {
  const double t_end = 4.4;
  auto r = run(std::make_shared<PwlDrive>("drv", kPwlT, kPwlV), pwl_params(), t_end, 0.01, tight(GetParam()));
  const auto& ev = r.trace.event_t;
  ASSERT_EQ(ev.size(), kPwlEvents.size());
  EXPECT_EQ(r.result.stats.guard_events, static_cast<long>(kPwlEvents.size()));
  double t_err = 0.0;
  for (std::size_t k = 0; k < ev.size(); ++k) {
    EXPECT_NEAR(ev[k], kPwlEvents[k].first, 1e-9) << "event " << k;
    EXPECT_EQ(r.trace.event_guard[k], kPwlEvents[k].second) << "event " << k;
    t_err = std::max(t_err, std::abs(ev[k] - kPwlEvents[k].first));
  }
  const auto alg = sampled_plays(pwl_params(), r.trace.all);
  double z_err = 0.0, alg_err = 0.0;
  const double d = pwl_params().d;
  for (std::size_t k = 0; k < r.trace.all.size(); ++k) {
    const Row& row = r.trace.all[k];
    EXPECT_NEAR(row.v, pwl_v(row.t), 1e-12);
    z_err = std::max({z_err, std::abs(row.z[0] - hand_z1(row.t)), std::abs(row.z[1] - hand_z2(row.t))});
    alg_err = std::max({alg_err, std::abs(row.z[0] - alg[k][0]), std::abs(row.z[1] - alg[k][1])});
    EXPECT_NEAR(row.x, d * (0.5 * row.v + 0.3 * row.z[0] + 0.2 * row.z[1]), 1e-18);
    EXPECT_NEAR(row.h, d * row.v - row.x, 1e-18);
  }
  EXPECT_LT(z_err, 1e-7);
  EXPECT_LT(alg_err, 1e-7);
  std::cout << "[ PI ] piecewise linear (" << GetParam() << "): max event time error " << t_err
            << " s, max |z - hand| " << z_err << " V, max |z - sampled operator| " << alg_err << " V\n";
}

// A sine from V(0) = 50 V (plays 1–3 start on their up edge, play 4 inside): the
// reversals at t = (k + 1/2)/(2f) and every edge reached at the hand-computed phase
// (V = 60 V; after a maximum at 120 − 2r; after a minimum at −20 + 2r).
TEST_P(PiSolvers, SineCornersAtHandComputedTimes) {
  const double f = 5.0, T = 1.0 / f, w = 2 * kPi * f, t_end = 2.3 * T;
  const std::vector<double> r{5.0, 20.0, 45.0, 60.0};
  const auto p = params_of(0.4, r, {0.2, 0.2, 0.1, 0.1}, 50.0);
  auto run_ = run(std::make_shared<SineDrive>("drv", 50.0, 70.0, f), p, t_end, T / 40, tight(GetParam()));
  std::vector<std::pair<double, std::string>> expected{{std::asin(10.0 / 70.0) / w, "edge4"}};
  for (int k = 0; (k + 0.5) / (2 * f) < t_end; ++k) {
    const double tk = (k + 0.5) / (2 * f);
    expected.push_back({tk, k % 2 == 0 ? "up_turn" : "down_turn"});
    for (std::size_t i = 0; i < r.size(); ++i) {
      // After a maximum (k even) at sin = 1 − 2r/70 on the way down, after a minimum at
      // sin = 2r/70 − 1 on the way up.
      const double base = std::floor((k + 0.5) / 2.0) * 2 * kPi;
      const double ph = k % 2 == 0 ? base + kPi - std::asin(1.0 - 2 * r[i] / 70.0)
                                   : base + 2 * kPi + std::asin(2 * r[i] / 70.0 - 1.0);
      if (ph / w < t_end) expected.push_back({ph / w, "edge" + std::to_string(i + 1)});
    }
  }
  std::sort(expected.begin(), expected.end());
  ASSERT_EQ(expected.size(), 22u);
  const auto& ev = run_.trace.event_t;
  ASSERT_EQ(ev.size(), expected.size());
  for (std::size_t k = 0; k < ev.size(); ++k) {
    EXPECT_NEAR(ev[k], expected[k].first, 1e-9) << "event " << k;
    EXPECT_EQ(run_.trace.event_guard[k], expected[k].second) << "event " << k;
  }
  // Modes: plays 1–3 ride up from t = 0; z equals the sampled operator everywhere.
  const Row& first = run_.trace.all.front();
  EXPECT_EQ(first.mode, (std::vector<double>{1.0, 1.0, 1.0, 0.0}));
  EXPECT_NEAR(first.z[0], 45.0, 1e-12);
  EXPECT_NEAR(first.z[3], 0.0, 1e-12);
  const auto alg = sampled_plays(p, run_.trace.all);
  double err = 0.0;
  for (std::size_t k = 0; k < run_.trace.all.size(); ++k)
    for (std::size_t i = 0; i < r.size(); ++i) err = std::max(err, std::abs(run_.trace.all[k].z[i] - alg[k][i]));
  EXPECT_LT(err, 1e-7);
  std::cout << "[ PI ] sine (" << GetParam() << "): max |z - sampled operator| " << err << " V\n";
}

// Rate-dependent thresholds r_i + λ q: on a triangle |V̇| = c throughout, so the filter
// state is exactly q(t) = c (1 − e^(−t/τ_q)); z equals the sampled operator with the
// thresholds shifted by λ q(t_k) at each sample.
TEST_P(PiSolvers, RateDependentThresholdsFollowTheRateFilter) {
  const double lo = -20.0, hi = 120.0, c = 700.0, half = (hi - lo) / c, lambda = 2e-3, tau = 0.05;
  auto p = params_of(0.5, {5.0, 20.0}, {0.3, 0.2}, lo);
  p.rate_gain = lambda;
  p.rate_tau = tau;
  auto r = run(std::make_shared<TriangleDrive>("drv", lo, hi, c), p, 3.5 * half, half / 200, tight(GetParam()));
  std::vector<double> shift;
  for (const auto& row : r.trace.all) shift.push_back(lambda * c * (1.0 - std::exp(-row.t / tau)));
  const auto alg = sampled_plays(p, r.trace.all, shift);
  double err = 0.0;
  for (std::size_t k = 0; k < alg.size(); ++k)
    for (std::size_t i = 0; i < 2; ++i) err = std::max(err, std::abs(r.trace.all[k].z[i] - alg[k][i]));
  EXPECT_LT(err, 1e-6);
  // Three corners, each a located turn (the riders' edge reverses with V̇).
  long turns = 0;
  for (const auto& g : r.trace.event_guard) turns += (g == "up_turn" || g == "down_turn");
  EXPECT_EQ(turns, 3);
  std::cout << "[ PI ] rate dependent (" << GetParam() << "): max |z - sampled operator| " << err << " V\n";
}

// Behind the amplifier driven into its range limits: V is held exactly at 120 V and
// −20 V (V̇ ≡ 0) for part of every half period, the riders stay on their edge through
// the hold (sticky) and leave when the amplifier's exit event turns V̇ (refresh_modes
// after that event). The amplifier starts settled at 50 V (V̇(0) = 0), so plays 1–3
// start on their up edge at rest: with the command rising they ride it, with it
// falling the restart's probe of the turn guard releases them at t = 0. z equals the
// sampled operator on the same V throughout.
TEST_P(PiSolvers, BehindTheAmplifierThroughItsRangeLimits) {
  const double f = 5.0;
  for (const double amplitude : {8.0, -8.0}) {  // u = 5 ± 8 sin(2π f t): rising or falling from rest
    Diagram dg;
    dg.add(std::make_shared<Sine>("cmd", SineParams{5.0, amplitude, f, 0.0, "V"}));
    AmplifierParams ap;
    ap.v0 = 50.0;
    dg.add(std::make_shared<Amplifier>("drv", ap));
    const auto p = params_of(0.4, {5.0, 20.0, 45.0, 60.0}, {0.2, 0.2, 0.1, 0.1}, 50.0);
    dg.add(std::make_shared<PrandtlIshlinskiiPzt>("pzt", p));
    dg.connect("cmd", "y", "drv", "u");
    dg.connect("drv", "v", "pzt", "v");
    dg.connect("drv", "vdot", "pzt", "vdot");
    dg.finalize();
    Trace tr;
    auto opt = tight(GetParam());
    opt.atol_scale = 1e-9;
    simulate(dg, dg.make_context(), 2.2 / f, 1.0 / (400 * f), opt, &tr);
    EXPECT_EQ(tr.all.front().vdot, 0.0);
    double held = 0.0, err = 0.0;
    for (const auto& row : tr.all) held += (row.v == 120.0 || row.v == -20.0) && row.vdot == 0.0;
    const auto alg = sampled_plays(p, tr.all);
    for (std::size_t k = 0; k < tr.all.size(); ++k)
      for (std::size_t i = 0; i < 4; ++i) err = std::max(err, std::abs(tr.all[k].z[i] - alg[k][i]));
    EXPECT_GT(held, 100.0) << "amplitude " << amplitude;  // the holds are real
    if (amplitude < 0.0) {  // released by the probe at t = 0
      ASSERT_FALSE(tr.event_t.empty());
      EXPECT_EQ(tr.event_t.front(), 0.0);
      EXPECT_EQ(tr.event_guard.front(), "up_turn");
    }
    EXPECT_LT(err, 1e-6) << "amplitude " << amplitude;
    std::cout << "[ PI ] behind a clipping amplifier (" << GetParam() << ", amplitude " << amplitude << " V): " << held
              << " samples held at a range limit, max |z - sampled operator| " << err << " V\n";
  }
}

// Behind the amplifier fed by a DAC (2 kHz ZOH): V̇ = (G u_k − V)/τ keeps its sign
// between ticks, so V turns at ticks, where V̇ jumps; refresh_modes() after the tick
// releases the riders, no guard is needed. (A turn guard can still fire where V is at
// rest, V̇ ≈ 0 within the integration error, as after the start here.) z equals the
// sampled operator on V at the grid (= the ticks) and events.
TEST_P(PiSolvers, TurnsAtDacTicksAreAppliedByRefresh) {
  const double f = 5.0, fs = 2000.0;
  Diagram dg;
  dg.add(std::make_shared<Sine>("cmd", SineParams{5.0, 6.9, f, -kPi / 2, "V"}));
  DspParams dp;
  dp.f_sample = fs;
  dp.delay_samples = 0;
  dg.add(std::make_shared<DspDac>("dac", dp));
  AmplifierParams ap;
  ap.v0 = 10.0 * (5.0 - 6.9);
  dg.add(std::make_shared<Amplifier>("drv", ap));
  const auto p = params_of(0.4, {5.0, 20.0, 45.0, 60.0}, {0.2, 0.2, 0.1, 0.1}, ap.v0);
  dg.add(std::make_shared<PrandtlIshlinskiiPzt>("pzt", p));
  dg.connect("cmd", "y", "dac", "u");
  dg.connect("dac", "u_held", "drv", "u");
  dg.connect("drv", "v", "pzt", "v");
  dg.connect("drv", "vdot", "pzt", "vdot");
  dg.finalize();
  Trace tr;
  simulate(dg, dg.make_context(), 2.2 / f, 1.0 / fs, tight(GetParam()), &tr);
  long turns = 0, edges = 0;
  for (std::size_t k = 0; k < tr.event_guard.size(); ++k) {
    const bool turn = tr.event_guard[k] == "up_turn" || tr.event_guard[k] == "down_turn";
    (turn ? turns : edges) += 1;
    if (turn) {
      EXPECT_LT(std::abs(tr.event_vdot[k]), 1.0) << "a located turn at t = " << tr.event_t[k] << " s";
    }
  }
  const auto alg = sampled_plays(p, tr.all);
  double err = 0.0;
  for (std::size_t k = 0; k < tr.all.size(); ++k)
    for (std::size_t i = 0; i < 4; ++i) err = std::max(err, std::abs(tr.all[k].z[i] - alg[k][i]));
  EXPECT_LE(turns, 2);     // the 10 turns of V are not located by guards
  EXPECT_GE(edges, 12);  // every play reached an edge after each of the turns
  EXPECT_LT(err, 1e-7);
  std::cout << "[ PI ] behind a DAC and the amplifier (" << GetParam() << "): " << edges << " edge events, " << turns
            << " located turns, max |z - sampled operator| " << err << " V\n";
}

INSTANTIATE_TEST_SUITE_P(PrandtlIshlinskii, PiSolvers, ::testing::Values(SolverMethod::cvode, SolverMethod::odeint));

TEST(PrandtlIshlinskii, RateFilterStateIsExact) {
  const double c = 700.0, tau = 0.05;
  auto p = params_of(0.5, {5.0, 20.0}, {0.3, 0.2}, -20.0);
  p.rate_gain = 2e-3;
  p.rate_tau = tau;
  Diagram dg;
  dg.add(std::make_shared<TriangleDrive>("drv", -20.0, 120.0, c));
  dg.add(std::make_shared<PrandtlIshlinskiiPzt>("pzt", p));
  dg.connect("drv", "v", "pzt", "v");
  dg.connect("drv", "vdot", "pzt", "vdot");
  dg.finalize();
  const auto res = simulate(dg, dg.make_context(), 0.5, 0.01, tight());
  const double q = res.final_context.x[static_cast<std::size_t>(dg.state_index("pzt", "q"))];
  EXPECT_NEAR(q, c * (1.0 - std::exp(-0.5 / tau)), 1e-7 * c);
}

// ------------------------------------------------ initial state

TEST(PrandtlIshlinskii, InitialStateIsThePlayUpdateAtV0) {
  const auto p = params_of(0.5, {5.0, 20.0, 60.0}, {0.3, 0.2, 0.1}, 50.0);
  // From z0 = 0 moved to 50 V: 45, 30, 0 (the last play's band [−10, 110] holds 0).
  EXPECT_EQ(initial_play_state(p), (std::vector<double>{45.0, 30.0, 0.0}));
  PrandtlIshlinskiiPzt b("pzt", p);
  EXPECT_EQ(b.states()[0].initial, 45.0);
  EXPECT_EQ(b.states()[2].initial, 0.0);
  auto q = p;
  q.z0 = {48.0, 60.0, -5.0};
  EXPECT_EQ(initial_play_state(q), (std::vector<double>{48.0, 60.0, -5.0}));
  // V(0) outside a band: the run stops at t = 0 naming v0.
  Diagram dg;
  dg.add(std::make_shared<SineDrive>("drv", 50.0, 10.0, 1.0));
  dg.add(std::make_shared<PrandtlIshlinskiiPzt>("pzt", params_of(0.5, {5.0}, {0.5}, 0.0)));
  dg.connect("drv", "v", "pzt", "v");
  dg.connect("drv", "vdot", "pzt", "vdot");
  dg.finalize();
  expect_message([&] { simulate(dg, dg.make_context(), 0.1, 0.01, tight()); },
                 {"prandtl_ishlinskii_pzt block 'pzt'", "parameter v0 = 0 V", "V(0) = 50 V", "play operator 1"});
}

// ------------------------------------------------ the closed-form inverse

// w0 = 0.5, w = (0.3, 0.2), r = (2, 5): W = 0.5, 0.8, 1.0, so by hand
//   r1' = 0.5·2 = 1,  r2' = 0.5·5 + 0.3·(5 − 2) = 3.4,
//   w0' = 2,  w1' = 1/0.8 − 1/0.5 = −0.75,  w2' = 1/1.0 − 1/0.8 = −0.25.
// The initial loading curve at V = 6: 0.5·6 + 0.3·4 + 0.2·1 = 4.4, and the inverse's at
// 4.4: 2·4.4 − 0.75·3.4 − 0.25·1.0 = 6.
TEST(PrandtlIshlinskiiInverse, ClosedFormByHand) {
  PrandtlIshlinskiiOperator op{0.5, {2.0, 5.0}, {0.3, 0.2}};
  const auto inv = invert_prandtl_ishlinskii(op);
  EXPECT_NEAR(inv.w0, 2.0, 1e-15);
  ASSERT_EQ(inv.r.size(), 2u);
  EXPECT_NEAR(inv.r[0], 1.0, 1e-15);
  EXPECT_NEAR(inv.r[1], 3.4, 1e-15);
  EXPECT_NEAR(inv.w[0], -0.75, 1e-15);
  EXPECT_NEAR(inv.w[1], -0.25, 1e-15);
  const std::vector<double> up{0.0, 6.0};
  EXPECT_NEAR(apply_prandtl_ishlinskii(op, up).back(), 4.4, 1e-14);
  const std::vector<double> y_up{0.0, 4.4};
  EXPECT_NEAR(apply_prandtl_ishlinskii(inv, y_up).back(), 6.0, 1e-14);
  // The memory map: z = (3, 1) gives z1' = 0.8·3 + 0.2·1 = 2.6, z2' = 1.0·1 = 1.
  const std::vector<double> z{3.0, 1.0};
  const auto zi = inverse_play_state(op, z);
  EXPECT_NEAR(zi[0], 2.6, 1e-15);
  EXPECT_NEAR(zi[1], 1.0, 1e-15);
}

/// Random piecewise-monotone samples: `turns` turning points uniform in [lo, hi], each
/// monotone run sampled with 1…40 random steps.
std::vector<double> random_path(std::mt19937_64& rng, double lo, double hi, int turns) {
  std::uniform_real_distribution<double> level(lo, hi), frac(0.0, 1.0);
  std::uniform_int_distribution<int> steps(1, 40);
  std::vector<double> v{0.0};
  for (int k = 0; k < turns; ++k) {
    const double a = v.back(), b = level(rng);
    const int n = steps(rng);
    std::vector<double> cuts;
    for (int i = 0; i < n - 1; ++i) cuts.push_back(frac(rng));
    std::sort(cuts.begin(), cuts.end());
    for (const double cfrac : cuts) v.push_back(a + (b - a) * cfrac);
    v.push_back(b);
  }
  return v;
}

PrandtlIshlinskiiOperator random_operator(std::mt19937_64& rng, int m) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PrandtlIshlinskiiOperator op;
  op.w0 = 0.1 + u(rng);
  double r = 0.0;
  for (int i = 0; i < m; ++i) {
    r += 0.5 + 10.0 * u(rng);
    op.r.push_back(r);
    op.w.push_back(i % 4 == 3 ? 0.0 : u(rng));  // some zero weights
  }
  return op;
}

TEST(PrandtlIshlinskiiInverse, RoundTripsOnRandomPiecewiseMonotoneInputs) {
  std::mt19937_64 rng(20260612);
  std::vector<PrandtlIshlinskiiOperator> ops{default_prandtl_ishlinskii_operator()};
  for (int k = 0; k < 4; ++k) ops.push_back(random_operator(rng, 3 + 5 * k));
  double worst_v = 0.0, worst_y = 0.0;
  for (const auto& op : ops) {
    const auto inv = invert_prandtl_ishlinskii(op);
    for (int trial = 0; trial < 5; ++trial) {
      // PI⁻¹(PI(V)) = V, both from zero memory.
      const auto v = random_path(rng, -20.0, 120.0, 30);
      const auto y = apply_prandtl_ishlinskii(op, v);
      const auto back = apply_prandtl_ishlinskii(inv, y);
      for (std::size_t k = 0; k < v.size(); ++k) worst_v = std::max(worst_v, std::abs(back[k] - v[k]));
      // PI(PI⁻¹(y)) = y.
      const auto yd = random_path(rng, -10.0, 100.0, 30);
      const auto vc = apply_prandtl_ishlinskii(inv, yd);
      const auto yy = apply_prandtl_ishlinskii(op, vc);
      for (std::size_t k = 0; k < yd.size(); ++k) worst_y = std::max(worst_y, std::abs(yy[k] - yd[k]));
    }
    // The inverse of the inverse is the operator.
    const auto again = invert_prandtl_ishlinskii(inv);
    EXPECT_NEAR(again.w0, op.w0, 1e-13 * op.w0);
    for (std::size_t i = 0; i < op.r.size(); ++i) {
      EXPECT_NEAR(again.r[i], op.r[i], 1e-12 * op.r.back());
      EXPECT_NEAR(again.w[i], op.w[i], 1e-12);
    }
  }
  std::cout << "[ PI ] inverse round trips: max |PI^-1(PI(V)) - V| = " << worst_v
            << " V, max |PI(PI^-1(y)) - y| = " << worst_y << " V\n";
  EXPECT_LT(worst_v, 1e-11);
  EXPECT_LT(worst_y, 1e-11);
}

// The memory map: after any input, the inverse's play outputs (run on y = PI[V]) are
// inverse_play_state of the forward ones.
TEST(PrandtlIshlinskiiInverse, MemoriesAreRelatedByInversePlayState) {
  std::mt19937_64 rng(7);
  const auto op = random_operator(rng, 9);
  const auto inv = invert_prandtl_ishlinskii(op);
  double worst = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const auto v = random_path(rng, -20.0, 120.0, 12);
    std::vector<double> z(op.r.size(), 0.0), zi(op.r.size(), 0.0);
    const auto y = apply_prandtl_ishlinskii(op, v, z);
    apply_prandtl_ishlinskii(inv, y, zi);
    const auto mapped = inverse_play_state(op, z);
    for (std::size_t i = 0; i < z.size(); ++i) worst = std::max(worst, std::abs(mapped[i] - zi[i]));
  }
  EXPECT_LT(worst, 1e-11);
}

// ------------------------------------------------ NNLS

TEST(NonnegativeLeastSquares, HandSolvedProblems) {
  // A = I: the projection of b onto x ≥ 0.
  const Eigen::Vector3d x1 = nonnegative_least_squares(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, -2, 3));
  EXPECT_NEAR(x1(0), 1.0, 1e-15);
  EXPECT_EQ(x1(1), 0.0);
  EXPECT_NEAR(x1(2), 3.0, 1e-15);
  // Rows (1, 0), (0, 1), (1, 1), b = (1, −3, 0): the unconstrained solution has x2 < 0;
  // with x2 = 0, min (x1 − 1)² + x1² gives x1 = 1/2, and the gradient of x2 is
  // (−3 − 0) + (0 − 1/2) = −3.5 ≤ 0, so (1/2, 0) is optimal.
  Eigen::MatrixXd A(3, 2);
  A << 1, 0, 0, 1, 1, 1;
  const Eigen::VectorXd x2 = nonnegative_least_squares(A, Eigen::Vector3d(1, -3, 0));
  EXPECT_NEAR(x2(0), 0.5, 1e-15);
  EXPECT_EQ(x2(1), 0.0);
}

// Random problems: the KKT conditions of min ‖Ax − b‖², x ≥ 0 (an optimality
// certificate for this convex problem): x ≥ 0, g = Aᵀ(b − Ax) = 0 where x > 0 and
// g ≤ 0 where x = 0. A nonnegative exact solution with zeros is recovered.
TEST(NonnegativeLeastSquares, RandomProblemsMeetTheOptimalityConditions) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  int active_seen = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const int rows = 30 + trial, cols = 3 + trial % 9;
    Eigen::MatrixXd A(rows, cols);
    Eigen::VectorXd b(rows);
    for (int i = 0; i < rows; ++i) {
      b(i) = n01(rng);
      for (int j = 0; j < cols; ++j) A(i, j) = n01(rng);
    }
    const Eigen::VectorXd x = nonnegative_least_squares(A, b);
    const Eigen::VectorXd g = A.transpose() * (b - A * x);
    const double scale = A.norm() * b.norm();
    for (int j = 0; j < cols; ++j) {
      EXPECT_GE(x(j), 0.0);
      if (x(j) > 0.0)
        EXPECT_LT(std::abs(g(j)), 1e-10 * scale) << "trial " << trial << ", j " << j;
      else
        EXPECT_LT(g(j), 1e-10 * scale) << "trial " << trial << ", j " << j;
      active_seen += x(j) == 0.0;
    }
    // Exact data from a sparse nonnegative x.
    Eigen::VectorXd xt(cols);
    for (int j = 0; j < cols; ++j) xt(j) = j % 3 == 1 ? 0.0 : 0.5 + std::abs(n01(rng));
    const Eigen::VectorXd xr = nonnegative_least_squares(A, A * xt);
    EXPECT_LT((xr - xt).cwiseAbs().maxCoeff(), 1e-10) << "trial " << trial;
  }
  EXPECT_GT(active_seen, 10);  // the constraints were active, not a plain least-squares test
  EXPECT_THROW(nonnegative_least_squares(Eigen::MatrixXd::Ones(3, 2), Eigen::VectorXd::Ones(2)), NumericalError);
}

// ------------------------------------------------ fit to the default Bouc-Wen stage

/// The Bouc-Wen block through the simulator under V = 50 + 70 sin(2π t) (1 Hz, full
/// range), sampled every T/2000 from t = 0: (t, V, x).
struct Series {
  std::vector<double> t, v, x;
};

class SeriesTrace : public Observer {
 public:
  void sample(const Diagram& dg, const Context& c, SampleKind k) override {
    if (k != SampleKind::Grid) return;
    s.t.push_back(c.t);
    s.v.push_back(c.signals[static_cast<std::size_t>(dg.signal("drv", "v").offset)]);
    s.x.push_back(c.signals[static_cast<std::size_t>(dg.signal("pzt", "x").offset)]);
  }
  Series s;
};

Series bouc_wen_sine(const BoucWenParams& p, double t_end, int per_period) {
  Diagram dg;
  dg.add(std::make_shared<SineDrive>("drv", 50.0, 70.0, 1.0));
  dg.add(std::make_shared<BoucWenPzt>("pzt", p));
  dg.connect("drv", "v", "pzt", "v");
  dg.connect("drv", "vdot", "pzt", "vdot");
  dg.finalize();
  SolverOptions o;
  o.rtol = 1e-11;
  o.atol_scale = 1e-8;
  SeriesTrace tr;
  simulate(dg, dg.make_context(), t_end, 1.0 / per_period, o, &tr);
  return tr.s;
}

/// x(u) loop of one period [t0, t0 + T] that rises for T/2 and then falls: the largest
/// |rising − falling| over 281 points of the common u range, and the span of x.
struct Loop {
  double width = 0.0, span = 0.0;
  double ratio() const { return width / span; }
};

Loop loop_of(const std::vector<double>& t, const std::vector<double>& u, const std::vector<double>& x, double t0,
             double T) {
  std::vector<std::pair<double, double>> up, down;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const double eps = 1e-9 * T;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < t0 - eps || t[k] > t0 + T + eps) continue;
    lo = std::min(lo, x[k]);
    hi = std::max(hi, x[k]);
    if (t[k] <= t0 + T / 2 + eps) up.push_back({u[k], x[k]});
    if (t[k] >= t0 + T / 2 - eps) down.push_back({u[k], x[k]});
  }
  std::sort(up.begin(), up.end());
  std::sort(down.begin(), down.end());
  const auto at = [](const std::vector<std::pair<double, double>>& b, double val) {
    auto it = std::lower_bound(b.begin(), b.end(), std::make_pair(val, -std::numeric_limits<double>::infinity()));
    if (it == b.begin()) return it->second;
    if (it == b.end()) return (it - 1)->second;
    const auto& [u1, x1] = *(it - 1);
    const auto& [u2, x2] = *it;
    return u2 == u1 ? x2 : x1 + (x2 - x1) * (val - u1) / (u2 - u1);
  };
  const double umin = std::max(up.front().first, down.front().first);
  const double umax = std::min(up.back().first, down.back().first);
  Loop loop;
  loop.span = hi - lo;
  for (int i = 0; i < 281; ++i) {
    const double val = umin + (umax - umin) * i / 280.0;
    loop.width = std::max(loop.width, std::abs(at(up, val) - at(down, val)));
  }
  return loop;
}

/// Bouc-Wen (n = 1) along monotone steps, the exact piecewise-exponential solution in V
/// (written out here, independently of models/prandtl_ishlinskii_fit.cpp):
///   rising, h ≥ 0: dh/dV = α d − (β + γ) h;   rising, h < 0: dh/dV = α d − (β − γ) h;
/// falling is rising with h → −h.
double bw_rise(const BoucWenParams& p, double h, double dv) {
  const double a = p.alpha * p.d;
  if (h < 0.0) {
    const double k = p.beta - p.gamma;
    const double dv0 = std::log(1.0 - h * k / a) / k;  // to h = 0 (k > 0 for the defaults)
    if (dv <= dv0) return a / k + (h - a / k) * std::exp(-k * dv);
    dv -= dv0;
    h = 0.0;
  }
  const double k = p.beta + p.gamma;
  return a / k + (h - a / k) * std::exp(-k * dv);
}

std::vector<double> bw_exact(const BoucWenParams& p, const std::vector<double>& v) {
  std::vector<double> x;
  double h = 0.0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (k > 0) h = v[k] >= v[k - 1] ? bw_rise(p, h, v[k] - v[k - 1]) : -bw_rise(p, -h, v[k - 1] - v[k]);
    x.push_back(p.d * v[k] - h);
  }
  return x;
}

// The fit's own Bouc-Wen reference (bouc_wen_stroke) against the Bouc-Wen block
// integrated by CVODE, for n = 1 (closed form) and n = 2 (RK4 in V).
TEST(PrandtlIshlinskiiFit, BoucWenReferenceMatchesTheSimulatedBlock) {
  BoucWenParams n2;
  n2.n = 2.0;
  n2.beta = 1.0e4;
  n2.gamma = 0.5e4;
  for (const auto& p : {BoucWenParams{}, n2}) {
    const auto s = bouc_wen_sine(p, 2.0, 1000);
    const auto x = bouc_wen_stroke(p, s.v);
    double err = 0.0, span = 0.0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      err = std::max(err, std::abs(x[k] - s.x[k]));
      span = std::max(span, std::abs(s.x[k]));
    }
    EXPECT_LT(err, 1e-6 * span) << "n = " << p.n;
    std::cout << "[ PI ] bouc_wen_stroke vs simulated block (n = " << p.n << "): " << err / span << " of max |x|\n";
  }
}

TEST(PrandtlIshlinskiiFit, ConditioningSignalTurningPoints) {
  PrandtlIshlinskiiFitOptions o;
  std::size_t first = 0;
  const auto v = conditioning_signal(o, &first);
  // Turning points: the centre 50, then 120, −20, 120, −20, then 50 ± 70·ρ^k.
  std::vector<double> turns{v.front()};
  for (std::size_t k = 1; k + 1 < v.size(); ++k)
    if ((v[k] - v[k - 1]) * (v[k + 1] - v[k]) < 0.0) turns.push_back(v[k]);
  turns.push_back(v.back());
  std::vector<double> expected{50.0, 120.0, -20.0, 120.0, -20.0};
  double a = 70.0;
  for (int k = 1; k <= o.minor_turns; ++k) expected.push_back(50.0 + (k % 2 == 1 ? 1.0 : -1.0) * (a *= o.decay));
  ASSERT_EQ(turns.size(), expected.size());
  for (std::size_t i = 0; i < turns.size(); ++i) EXPECT_NEAR(turns[i], expected[i], 1e-12) << "turn " << i;
  EXPECT_EQ(v[first], -20.0);
  EXPECT_NEAR(v[first - 1], -19.75, 1e-12);  // steps of 0.25 V: 140 V in 560 steps
  for (std::size_t k = 1; k < v.size(); ++k) EXPECT_LE(std::abs(v[k] - v[k - 1]), 0.25 + 1e-12);
}

// The fitted default operator against the Bouc-Wen block: the width of the 1 Hz
// full-range loop (5th period, from the minimum at t = 3.75 s) within 1 % of the span,
// and the inverse as open-loop feedforward (V = PI⁻¹(desired), the exact Bouc-Wen
// stroke, no amplifier) cuts the loop of x against the desired stroke below 2 %.
TEST(PrandtlIshlinskiiFit, DefaultStageMajorLoopAndFeedforward) {
  const BoucWenParams bw{};
  const auto fit = fit_prandtl_ishlinskii(bw);
  ASSERT_EQ(fit.op.r.size(), 16u);
  EXPECT_GT(fit.op.w0, 0.0);
  for (std::size_t i = 0; i < fit.op.r.size(); ++i) {
    EXPECT_NEAR(fit.op.r[i], (static_cast<double>(i) + 0.5) * 70.0 / 16.0, 1e-12);
    EXPECT_GE(fit.op.w[i], 0.0);
  }
  const double t0 = 3.75, T = 1.0;
  const auto s = bouc_wen_sine(bw, t0 + T + 0.01, 4000);
  const auto y_pi = apply_prandtl_ishlinskii(fit.op, s.v);
  std::vector<double> x_pi;
  for (const double y : y_pi) x_pi.push_back(fit.d * y);
  const Loop bw_loop = loop_of(s.t, s.v, s.x, t0, T), pi_loop = loop_of(s.t, s.v, x_pi, t0, T);
  const double width_diff = std::abs(pi_loop.width - bw_loop.width) / bw_loop.span;
  double worst = 0.0;
  for (std::size_t k = 0; k < s.t.size(); ++k)
    if (s.t[k] >= t0) worst = std::max(worst, std::abs(x_pi[k] - s.x[k]));
  std::cout << "[ PI ] fit: w0 = " << fit.op.w0 << ", rms error " << fit.rms_error * 1e9 << " nm, max "
            << fit.max_error * 1e9 << " nm over " << fit.v.size() - fit.first_fitted << " samples\n"
            << "[ PI ] 1 Hz full-range loop: Bouc-Wen width " << bw_loop.ratio() * 100 << " % of "
            << bw_loop.span * 1e6 << " um, PI " << pi_loop.ratio() * 100 << " % of " << pi_loop.span * 1e6
            << " um; |width difference| " << width_diff * 100 << " % of the Bouc-Wen span; max |x_PI - x_BW| "
            << worst / bw_loop.span * 100 << " % of the span\n";
  RecordProperty("bw_loop_width_pct", std::to_string(bw_loop.ratio() * 100));
  RecordProperty("pi_loop_width_pct", std::to_string(pi_loop.ratio() * 100));
  RecordProperty("width_difference_pct_of_span", std::to_string(width_diff * 100));
  EXPECT_LT(width_diff, 0.01);
  EXPECT_GT(bw_loop.ratio(), 0.08);  // a real loop, the measure is not vacuous
  EXPECT_LT(std::abs(pi_loop.span - bw_loop.span), 0.02 * bw_loop.span);

  // Feedforward: the desired stroke sweeps the PI major loop's range (so that V stays
  // within −20…120 V) as y_d = c + a sin(2π t); V = PI⁻¹[y_d/d]; x from Bouc-Wen.
  double y_lo = std::numeric_limits<double>::infinity(), y_hi = -y_lo;
  for (std::size_t k = 0; k < s.t.size(); ++k)
    if (s.t[k] >= t0 && s.t[k] <= t0 + T) y_lo = std::min(y_lo, y_pi[k]), y_hi = std::max(y_hi, y_pi[k]);
  std::vector<double> yd, xd;
  for (const double t : s.t) yd.push_back(0.5 * (y_lo + y_hi) + 0.5 * (y_hi - y_lo) * std::sin(2 * kPi * t));
  const auto v_cmd = apply_prandtl_ishlinskii(invert_prandtl_ishlinskii(fit.op), yd);
  const auto x_ff = bw_exact(bw, v_cmd);
  for (const double y : yd) xd.push_back(fit.d * y);
  const Loop ff = loop_of(s.t, xd, x_ff, t0, T);
  const Loop bare = loop_of(s.t, s.v, bw_exact(bw, s.v), t0, T);  // the exact solution's own bare loop
  double v_lo = std::numeric_limits<double>::infinity(), v_hi = -v_lo;
  for (std::size_t k = 0; k < s.t.size(); ++k)
    if (s.t[k] >= t0) v_lo = std::min(v_lo, v_cmd[k]), v_hi = std::max(v_hi, v_cmd[k]);
  std::cout << "[ PI ] inverse-PI feedforward on the Bouc-Wen stage (open loop, no amplifier lag): loop width "
            << ff.ratio() * 100 << " % of " << ff.span * 1e6 << " um (bare stage " << bare.ratio() * 100
            << " %), V within " << v_lo << " ... " << v_hi << " V\n";
  RecordProperty("feedforward_loop_width_pct", std::to_string(ff.ratio() * 100));
  EXPECT_LT(ff.ratio(), 0.02);
  EXPECT_NEAR(bare.ratio(), bw_loop.ratio(), 1e-5);  // the closed form agrees with the block
  EXPECT_GT(v_lo, -20.0 - 1e-9);
  EXPECT_LT(v_hi, 120.0 + 1e-9);
}

// ------------------------------------------------ declarations and validation

TEST(PrandtlIshlinskii, DeclarationsAndConventions) {
  const PrandtlIshlinskiiPzt b("pzt", pwl_params());
  EXPECT_EQ(b.kind(), "prandtl_ishlinskii_pzt");
  ASSERT_EQ(b.inputs().size(), 2u);
  EXPECT_EQ(b.inputs()[0].name, "v");
  EXPECT_EQ(b.inputs()[0].unit, "V");
  EXPECT_EQ(b.inputs()[1].name, "vdot");
  EXPECT_EQ(b.inputs()[1].unit, "V/s");
  EXPECT_TRUE(b.direct_feedthrough(0));
  EXPECT_FALSE(b.direct_feedthrough(1));
  ASSERT_EQ(b.outputs().size(), 3u);
  EXPECT_EQ(b.outputs()[0].name, "x");
  EXPECT_EQ(b.outputs()[0].unit, "m");
  EXPECT_EQ(b.outputs()[1].name, "h");
  EXPECT_EQ(b.outputs()[2].name, "z");
  EXPECT_EQ(b.outputs()[2].width, 2);
  ASSERT_EQ(b.states().size(), 2u);  // no rate filter state by default
  EXPECT_EQ(b.states()[0].name, "z1");
  EXPECT_EQ(b.states()[1].unit, "V");
  ASSERT_EQ(b.discrete_states().size(), 2u);
  EXPECT_EQ(b.discrete_states()[1].name, "mode2");
  EXPECT_EQ(b.discrete_states()[1].initial, PlayOperatorBank::kUnselected);
  const std::vector<std::string> guards{"up_turn", "down_turn", "edge1", "edge2"};
  ASSERT_EQ(b.guards().size(), guards.size());
  for (std::size_t i = 0; i < guards.size(); ++i) {
    EXPECT_EQ(b.guards()[i].name, guards[i]);
    EXPECT_EQ(b.guards()[i].direction, Direction::Rising);
  }
  const std::vector<std::pair<std::string, std::string>> params{{"d", "m/V"}, {"w0", "1"},   {"r1", "V"},
                                                                {"w1", "1"},  {"r2", "V"},   {"w2", "1"},
                                                                {"v0", "V"},  {"rate_gain", "s"}, {"rate_tau", "s"}};
  ASSERT_EQ(b.parameters().size(), params.size());
  for (std::size_t i = 0; i < params.size(); ++i) {
    EXPECT_EQ(b.parameters()[i].name, params[i].first);
    EXPECT_EQ(b.parameters()[i].unit, params[i].second);
  }
  // The default parameters: rate independent, the fitted operator, d of the stage.
  const PrandtlIshlinskiiParams dflt;
  EXPECT_EQ(dflt.rate_gain, 0.0);
  EXPECT_EQ(dflt.d, BoucWenParams{}.d);
  EXPECT_EQ(dflt.op.r.size(), 16u);
  EXPECT_NO_THROW(PrandtlIshlinskiiPzt("dflt"));
  // The rate-dependent block has the filter state "q".
  auto rp = pwl_params();
  rp.rate_gain = 1e-3;
  const PrandtlIshlinskiiPzt rb("rb", rp);
  ASSERT_EQ(rb.states().size(), 3u);
  EXPECT_EQ(rb.states()[2].name, "q");
  EXPECT_EQ(rb.states()[2].unit, "V/s");
  // Sticky modes: keep riding while the edge does not move back; enter only when it moves out.
  using PB = PlayOperatorBank;
  EXPECT_EQ(PB::select_mode(1.0, 1.0, 0.0, 0.0, 1), 1);
  EXPECT_EQ(PB::select_mode(1.0, 1.0, -1e-300, -1e-300, 1), 0);
  EXPECT_EQ(PB::select_mode(-1.0, 1.0, 0.0, 0.0, -1), -1);
  EXPECT_EQ(PB::select_mode(-1.0, 1.0, 1e-300, 1e-300, -1), 0);
  EXPECT_EQ(PB::select_mode(1.0, 1.0, 3.0, 3.0, 0), 1);
  EXPECT_EQ(PB::select_mode(1.0, 1.0, 0.0, 0.0, 0), 0);
  // At t = 0 an operator on an edge at rest rides it (V(0) reached it by a monotone move).
  EXPECT_EQ(PB::select_mode(1.0, 1.0, 0.0, 0.0, 0, true), 1);
  EXPECT_EQ(PB::select_mode(-1.0, 1.0, 0.0, 0.0, 0, true), -1);
  EXPECT_EQ(PB::select_mode(1.0, 1.0, -1e-300, 0.0, 0, true), 0);
  EXPECT_EQ(PB::select_mode(-1.0, 1.0, -3.0, -3.0, 0), -1);
  EXPECT_EQ(PB::select_mode(0.5, 1.0, 3.0, 3.0, 0), 0);
  EXPECT_EQ(PB::select_mode(0.5, 1.0, -3.0, -3.0, 1), 0);
}

TEST(PrandtlIshlinskii, ParameterValidation) {
  const auto with = [](const std::function<void(PrandtlIshlinskiiParams&)>& set) {
    PrandtlIshlinskiiParams p = pwl_params();
    set(p);
    return p;
  };
  const auto make = [](const char* name, const PrandtlIshlinskiiParams& p) { PrandtlIshlinskiiPzt b(name, p); };
  expect_message([&] { make("p1", with([](auto& p) { p.d = 0.0; })); },
                 {"prandtl_ishlinskii_pzt block 'p1'", "parameter d = 0 m/V", "d > 0"});
  expect_message([&] { make("p2", with([](auto& p) { p.op.w0 = -0.1; })); }, {"'p2'", "w0 = -0.1", "w0 > 0"});
  expect_message([&] { make("p3", with([](auto& p) { p.op.r = {2.0, 1.0}; })); },
                 {"'p3'", "parameter r2 = 1 V", "r2 > r1 = 2 V", "strictly increasing"});
  expect_message([&] { make("p4", with([](auto& p) { p.op.r[0] = 0.0; })); }, {"'p4'", "r1 = 0 V", "r1 > 0"});
  expect_message([&] { make("p5", with([](auto& p) { p.op.w[1] = -0.2; })); }, {"'p5'", "w2 = -0.2", "w2 >= 0"});
  expect_message([&] { make("p6", with([](auto& p) { p.op.w.push_back(0.1); })); },
                 {"'p6'", "parameter w = 3 weights", "one weight per threshold (2 thresholds)"});
  expect_message([&] { make("p7", with([](auto& p) { p.z0 = {1.0}; })); }, {"'p7'", "z0 = 1 values", "z0 empty"});
  expect_message([&] { make("p8", with([](auto& p) { p.z0 = {1.0, std::nan("")}; })); },
                 {"'p8'", "z0_2 = nan V", "finite"});
  expect_message([&] { make("p9", with([](auto& p) { p.rate_gain = -1e-3; })); },
                 {"'p9'", "rate_gain = -0.001 s", "rate_gain >= 0"});
  expect_message([&] { make("p10", with([](auto& p) { p.rate_tau = 0.0; })); },
                 {"'p10'", "rate_tau = 0 s", "rate_tau > 0"});
  expect_message([&] { make("p11", with([](auto& p) { p.v0 = std::numeric_limits<double>::infinity(); })); },
                 {"'p11'", "v0 = inf V", "finite"});
  expect_message([&] { make("p12", with([](auto& p) { p.z_typical = -1.0; })); },
                 {"'p12'", "z_typical = -1 V", "z_typical > 0"});
  expect_message([&] { make("p13", with([](auto& p) { p.op.r[1] = std::nan(""); })); }, {"'p13'", "r2 = nan V"});
  // The inverse needs positive partial sums; negative weights are allowed as long as they hold.
  expect_message([] { invert_prandtl_ishlinskii({1.0, {1.0, 2.0}, {-0.5, -0.6}}); },
                 {"invert_prandtl_ishlinskii", "parameter w2 = -0.6", "w0 + w1 + ... + w2 > 0", "sum is -0.1"});
  EXPECT_NO_THROW(invert_prandtl_ishlinskii({1.0, {1.0, 2.0}, {-0.5, -0.4}}));
  // Fit options.
  const auto fit_with = [](const std::function<void(PrandtlIshlinskiiFitOptions&)>& set) {
    PrandtlIshlinskiiFitOptions o;
    set(o);
    return o;
  };
  expect_message([&] { conditioning_signal(fit_with([](auto& o) { o.operators = 0; })); },
                 {"fit_prandtl_ishlinskii", "operators = 0", "operators >= 1"});
  expect_message([&] { conditioning_signal(fit_with([](auto& o) { o.v_max = -30.0; })); },
                 {"v_max = -30 V", "v_max > v_min = -20 V"});
  expect_message([&] { conditioning_signal(fit_with([](auto& o) { o.decay = 1.0; })); }, {"decay = 1", "0 < decay < 1"});
  expect_message([&] { conditioning_signal(fit_with([](auto& o) { o.dv = 100.0; })); },
                 {"dv = 100 V", "dv <= (v_max - v_min)/2 = 70 V"});
  expect_message([&] {
    BoucWenParams bad;
    bad.alpha = 0.0;
    fit_prandtl_ishlinskii(bad);
  }, {"fit_prandtl_ishlinskii", "alpha = 0", "alpha > 0"});
}

}  // namespace

}  // namespace test_prandtl_ishlinskii
