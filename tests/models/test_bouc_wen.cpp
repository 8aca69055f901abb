// The Bouc-Wen PZT against analytic reversal times, its invariant bound, an exact
// piecewise-exponential solution in V (n = 1), rate independence and minor loops.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <vector>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "tests/models/model_test_util.hpp"
#include "core/simulator.hpp"
#include "models/bouc_wen.hpp"

namespace test_bouc_wen {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_util::expect_message;

constexpr double kPi = std::numbers::pi;

SolverOptions bw_tight(SolverMethod method = SolverMethod::cvode) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-8;  // atol = 1e-14 m for h (typical 1e-6 m)
  return o;
}

/// V = V0 + A sin(2π f t) and its exact derivative.
class SineDrive : public Block {
 public:
  SineDrive(std::string n, double v0, double a, double f) : Block(std::move(n)), v0_(v0), a_(a), w_(2 * kPi * f) {
    declare_output({"v", 1, "V"});
    declare_output({"vdot", 1, "V/s"});
  }
  std::string kind() const override { return "test_bw_sine"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override {
    y[0] = v0_ + a_ * std::sin(w_ * t);
    y[1] = a_ * w_ * std::cos(w_ * t);
  }

 private:
  double v0_, a_, w_;
};

/// V = V0 + c t, V̇ = c.
class RampDrive : public Block {
 public:
  RampDrive(std::string n, double v0, double c) : Block(std::move(n)), v0_(v0), c_(c) {
    declare_output({"v", 1, "V"});
    declare_output({"vdot", 1, "V/s"});
  }
  std::string kind() const override { return "test_bw_ramp"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override {
    y[0] = v0_ + c_ * t;
    y[1] = c_;
  }

 private:
  double v0_, c_;
};

/// Triangle between lo and hi with slope ±c, starting at lo and rising: corners at
/// t_k = (k + 1) (hi − lo)/c, where V̇ jumps (a test of reversals that are jumps of V̇).
class TriangleDrive : public Block {
 public:
  TriangleDrive(std::string n, double lo, double hi, double c)
      : Block(std::move(n)), lo_(lo), hi_(hi), c_(c), half_((hi - lo) / c) {
    declare_output({"v", 1, "V"});
    declare_output({"vdot", 1, "V/s"});
  }
  std::string kind() const override { return "test_bw_triangle"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override {
    const double k = std::floor(t / half_), s = t - k * half_;
    const bool rising = std::fmod(k, 2.0) == 0.0;
    y[0] = rising ? lo_ + c_ * s : hi_ - c_ * s;
    y[1] = rising ? c_ : -c_;
  }

 private:
  double lo_, hi_, c_, half_;
};

/// Half-cosine moves between levels: from L_i to L_{i+1} during [iτ, (i+1)τ], τ = 1/(2f),
///   V = (L_i + L_{i+1})/2 + (L_i − L_{i+1})/2 cos(π (t − iτ)/τ),
/// so V̇ = 0 exactly at every t = iτ (C¹ drive, reversals at iτ); L_last afterwards.
/// Alternating two levels gives a sine; shrinking the swing steps the amplitude down.
class LevelsDrive : public Block {
 public:
  LevelsDrive(std::string n, double f, std::vector<double> levels)
      : Block(std::move(n)), tau_(0.5 / f), l_(std::move(levels)) {
    declare_output({"v", 1, "V"});
    declare_output({"vdot", 1, "V/s"});
  }
  std::string kind() const override { return "test_bw_levels"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override {
    const double seg = std::floor(t / tau_);
    if (seg >= static_cast<double>(l_.size() - 1)) {
      y[0] = l_.back();
      y[1] = 0.0;
      return;
    }
    const auto i = static_cast<std::size_t>(std::max(0.0, seg));
    const double a = l_[i], b = l_[i + 1], ph = kPi * (t - static_cast<double>(i) * tau_) / tau_;
    y[0] = 0.5 * (a + b) + 0.5 * (a - b) * std::cos(ph);
    y[1] = -0.5 * (a - b) * (kPi / tau_) * std::sin(ph);
  }

 private:
  double tau_;
  std::vector<double> l_;
};

struct Row {
  double t, v, vdot, x, h, dir;
};

class Trace : public Observer {
 public:
  void sample(const Diagram& dg, const Context& c, SampleKind k) override {
    if (k == SampleKind::Grid) grid.push_back(row(dg, c));
    if (k == SampleKind::EventAfter) after.push_back(row(dg, c));
    if (k != SampleKind::EventBefore) all.push_back(row(dg, c));
  }
  void guard_event(const Diagram& dg, const Context& c, int, int, int direction) override {
    events.push_back(row(dg, c));
    directions.push_back(direction);
  }
  std::vector<Row> grid, after, events;
  std::vector<Row> all;  ///< grid and event-after samples in time order (an event pair replaces a grid sample)
  std::vector<int> directions;

 private:
  static Row row(const Diagram& dg, const Context& c) {
    const auto sig = [&](const char* b, const char* p) { return c.signals[static_cast<std::size_t>(dg.signal(b, p).offset)]; };
    return {c.t, sig("drv", "v"), sig("drv", "vdot"), sig("pzt", "x"), sig("pzt", "h"),
            c.d[static_cast<std::size_t>(dg.discrete_index("pzt", "dir"))]};
  }
};

struct Run {
  Trace trace;
  SimulationResult result;
};

Run run(std::shared_ptr<const Block> drive, const BoucWenParams& p, double t_end, double dt,
        const SolverOptions& opt, double h0 = 0.0) {
  Diagram dg;
  dg.add(std::move(drive));
  dg.add(std::make_shared<BoucWenPzt>("pzt", p));
  dg.connect("drv", "v", "pzt", "v");
  dg.connect("drv", "vdot", "pzt", "vdot");
  dg.finalize();
  Context ctx = dg.make_context();
  ctx.x[static_cast<std::size_t>(dg.state_index("pzt", "h"))] = h0;
  Run r;
  r.result = simulate(dg, ctx, t_end, dt, opt, &r.trace);
  return r;
}

// ------------------------------------------------ independent reference (n = 1)
// In V the model is dh/dV = α d − β sgn(V̇) h − γ |h|, linear in h on each sign of h:
//   V rising,  h ≥ 0: dh/dV = α d − (β + γ) h     V rising,  h < 0: dh/dV = α d − (β − γ) h
//   V falling, h ≥ 0: dh/dV = α d + (β − γ) h     V falling, h < 0: dh/dV = α d + (β + γ) h
// (falling with h is rising with −h, mirrored). Each piece is h = a/k + (h0 − a/k) e^(−k ΔV)
// (h0 + a ΔV when k = 0); rising from h < 0, h reaches 0 after ΔV* = ln(1 − h0 k/a)/k.

double rise(const BoucWenParams& p, double h, double dv) {
  const double a = p.alpha * p.d;
  const auto piece = [a](double h0, double k, double du) {
    return k == 0.0 ? h0 + a * du : h0 * std::exp(-k * du) - (a / k) * std::expm1(-k * du);
  };
  if (h < 0.0) {
    const double k = p.beta - p.gamma;
    const double dv0 = k == 0.0 ? -h / a : std::log1p(-h * k / a) / k;
    if (dv <= dv0) return piece(h, k, dv);
    dv -= dv0;
    h = 0.0;
  }
  return piece(h, p.beta + p.gamma, dv);
}

/// h after V moves monotonically from v0 to v1, starting at h.
double segment(const BoucWenParams& p, double h, double v0, double v1) {
  return v1 >= v0 ? rise(p, h, v1 - v0) : -rise(p, -h, v0 - v1);
}

/// h(t) under V = V0 + A sin(2π f t) from h(0) = 0: chain the monotone pieces.
double sine_reference(const BoucWenParams& p, double v0, double a, double f, double t) {
  double h = 0.0, v = v0;
  for (int k = 0;; ++k) {
    const double tk = (k + 0.5) / (2 * f);
    if (tk > t) break;
    const double next = k % 2 == 0 ? v0 + a : v0 - a;
    h = segment(p, h, v, next);
    v = next;
  }
  return segment(p, h, v, v0 + a * std::sin(2 * kPi * f * t));
}

// ------------------------------------------------ loop geometry

/// x(V) on a branch (samples with V monotone), by linear interpolation; V ascending.
double interp(std::vector<std::pair<double, double>> const& vx, double v) {
  auto it = std::lower_bound(vx.begin(), vx.end(), v, [](const auto& e, double val) { return e.first < val; });
  if (it == vx.begin()) return it->second;
  if (it == vx.end()) return vx.back().second;
  const auto& [v1, x1] = *it;
  const auto& [v0, x0] = *(it - 1);
  return v1 == v0 ? x1 : x0 + (x1 - x0) * (v - v0) / (v1 - v0);
}

struct Loop {
  std::vector<double> v, up, down;  ///< common V grid, x on the rising and falling branch
  double span = 0.0;                ///< max − min of x over the period
  double width() const {
    double w = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) w = std::max(w, std::abs(up[i] - down[i]));
    return w;
  }
};

/// The loop of one period [t0, t0 + T] starting at a minimum of V: rising for T/2, then
/// falling. `value` picks the plotted quantity of a row (x from the block, or a reference).
Loop loop_of(const std::vector<Row>& rows, double t0, double period, double vmin, double vmax, int n_grid,
             const std::function<double(const Row&)>& value) {
  std::vector<std::pair<double, double>> up, down;
  Loop loop;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const double eps = 1e-9 * period;
  for (const auto& r : rows) {
    if (r.t < t0 - eps || r.t > t0 + period + eps) continue;
    const double x = value(r);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    if (r.t <= t0 + period / 2 + eps) up.push_back({r.v, x});
    if (r.t >= t0 + period / 2 - eps) down.push_back({r.v, x});
  }
  std::sort(up.begin(), up.end());
  std::sort(down.begin(), down.end());
  loop.span = hi - lo;
  for (int i = 0; i < n_grid; ++i) {
    const double v = vmin + (vmax - vmin) * i / (n_grid - 1);
    loop.v.push_back(v);
    loop.up.push_back(interp(up, v));
    loop.down.push_back(interp(down, v));
  }
  return loop;
}


const BoucWenParams kDefaults{};
constexpr double kV0 = 50.0, kA = 70.0;  // full range −20…120 V

class BoucWenSolvers : public ::testing::TestWithParam<SolverMethod> {};

// Every reversal of V̇ of a sine is located at t_k = (k + 1/2)/(2f), once, and the mode
// follows sgn V̇ at every sample.
TEST_P(BoucWenSolvers, ReversalEventsAtAnalyticTimes) {
  const double f = 5.0, T = 1 / f, t_end = 2.3 * T;
  auto r = run(std::make_shared<SineDrive>("drv", kV0, kA, f), kDefaults, t_end, T / 40, bw_tight(GetParam()));
  std::vector<double> expected;
  for (int k = 0; (k + 0.5) / (2 * f) < t_end; ++k) expected.push_back((k + 0.5) / (2 * f));
  ASSERT_EQ(expected.size(), 5u);
  const auto& ev = r.trace.events;
  ASSERT_EQ(ev.size(), expected.size());
  EXPECT_EQ(r.result.stats.guard_events, static_cast<long>(expected.size()));
  ASSERT_EQ(r.trace.after.size(), expected.size());
  for (std::size_t k = 0; k < ev.size(); ++k) {
    EXPECT_NEAR(ev[k].t, expected[k], 1e-9) << "reversal " << k;
    EXPECT_EQ(r.trace.directions[k], 1) << "reversal " << k;
    EXPECT_EQ(ev[k].dir, k % 2 == 0 ? 1.0 : -1.0) << "mode before reversal " << k;
    EXPECT_EQ(r.trace.after[k].dir, k % 2 == 0 ? -1.0 : 1.0) << "mode after reversal " << k;
  }
  for (const auto& row : r.trace.grid) {
    if (std::abs(row.vdot) > 1e-9 * kA * 2 * kPi * f) {
      EXPECT_EQ(row.dir, row.vdot > 0 ? 1.0 : -1.0) << "t = " << row.t;
    }
  }
}

// |h| ≤ (α d/(β+γ))^(1/n) at every sample of a full-range drive, and the bound is
// approached (the check is not vacuous). Also for n = 2 (β, γ in 1/(V·m)).
TEST_P(BoucWenSolvers, StateStaysWithinBound) {
  BoucWenParams n2;
  n2.n = 2.0;
  n2.beta = 1.0e4;
  n2.gamma = 0.5e4;
  for (const auto& p : {kDefaults, n2}) {
    const double hb = BoucWenPzt::h_bound(p);
    auto r = run(std::make_shared<SineDrive>("drv", kV0, kA, 1.0), p, 2.5, 1.0 / 400, bw_tight(GetParam()));
    double peak = 0.0;
    for (const auto* rows : {&r.trace.grid, &r.trace.after})
      for (const auto& row : *rows) {
        EXPECT_LE(std::abs(row.h), hb * (1 + 1e-9)) << "n = " << p.n << ", t = " << row.t;
        peak = std::max(peak, std::abs(row.h));
      }
    EXPECT_GT(peak, 0.7 * hb) << "n = " << p.n;
    EXPECT_LT(peak, hb) << "n = " << p.n;
  }
  EXPECT_NEAR(BoucWenPzt::h_bound(kDefaults), 0.32 * 0.28e-6 / 0.015, 1e-20);
  EXPECT_NEAR(BoucWenPzt::h_bound(n2), std::sqrt(0.32 * 0.28e-6 / 1.5e4), 1e-20);
}

// Along ramps (V̇ constant, no events) h follows the exact piecewise-exponential
// solution in V, through h = 0 where the branch changes; also for β = γ (k = 0 branch).
TEST_P(BoucWenSolvers, RampMatchesExactSolutionInV) {
  BoucWenParams eq = kDefaults;
  eq.beta = eq.gamma = 0.0075;
  for (const auto& p : {kDefaults, eq}) {
    const double hb = BoucWenPzt::h_bound(p);
    for (const int sign : {1, -1}) {
      const double v_start = sign > 0 ? -20.0 : 120.0, c = sign * 140.0, h0 = -sign * 0.9 * hb;
      auto r = run(std::make_shared<RampDrive>("drv", v_start, c), p, 1.0, 1.0 / 200, bw_tight(GetParam()), h0);
      EXPECT_EQ(r.result.stats.guard_events, 0);
      ASSERT_EQ(r.trace.grid.size(), 201u);
      bool crossed = false;
      double err = 0.0;
      for (const auto& row : r.trace.grid) {
        const double ref = segment(p, h0, v_start, row.v);
        err = std::max(err, std::abs(row.h - ref));
        EXPECT_NEAR(row.x, p.d * row.v - row.h, 1e-15);
        EXPECT_EQ(row.dir, static_cast<double>(sign));
        crossed |= (row.h * h0 < 0);
      }
      EXPECT_TRUE(crossed) << "the ramp should take h through 0";
      EXPECT_LT(err, 1e-6 * hb) << "beta = " << p.beta << ", sign " << sign;
      std::cout << "[ BoucWen ] ramp " << (sign > 0 ? "up" : "down") << ", beta = " << p.beta << ": max |h - exact| = " << err / hb << " of the bound\n";
      RecordProperty(std::string("ramp_max_err_rel_") + (sign > 0 ? "up" : "down") + (p.beta == p.gamma ? "_eq" : ""),
                     std::to_string(err / hb));
    }
  }
}

// A triangle: V̇ jumps at the corners, which are located as reversals; between them h
// follows the exact solution in V, chained over the corners.
TEST_P(BoucWenSolvers, TriangleCornersAndExactSolution) {
  const double lo = -20.0, hi = 120.0, c = 700.0, half = (hi - lo) / c, t_end = 4.5 * half;
  auto r = run(std::make_shared<TriangleDrive>("drv", lo, hi, c), kDefaults, t_end, half / 50, bw_tight(GetParam()));
  const auto& ev = r.trace.events;
  ASSERT_EQ(ev.size(), 4u);
  for (std::size_t k = 0; k < ev.size(); ++k) {
    EXPECT_NEAR(ev[k].t, static_cast<double>(k + 1) * half, 1e-9) << "corner " << k;
    EXPECT_EQ(r.trace.after[k].dir, k % 2 == 0 ? -1.0 : 1.0) << "corner " << k;
  }
  const double hb = BoucWenPzt::h_bound(kDefaults);
  double err = 0.0;
  for (const auto& row : r.trace.all) {
    double h = 0.0, v = lo;
    for (int k = 1; k * half < row.t; ++k) {
      const double corner = k % 2 == 1 ? hi : lo;
      h = segment(kDefaults, h, v, corner);
      v = corner;
    }
    h = segment(kDefaults, h, v, row.v);
    err = std::max(err, std::abs(row.h - h));
  }
  // Looser than for the ramps: the step in which a jump of V̇ is located straddles the
  // jump (measured: ~2e-8 of the bound with cvode, ~1e-6 with odeint's dense output).
  EXPECT_LT(err, 1e-5 * hb);
  std::cout << "[ BoucWen ] triangle: max |h - exact| = " << err / hb << " of the bound\n";
}

INSTANTIATE_TEST_SUITE_P(BoucWen, BoucWenSolvers, ::testing::Values(SolverMethod::cvode, SolverMethod::odeint));

// Width of the x_p(V) loop of a 1 Hz full-range sine: max over V of the vertical width
// over the span of x_p, from the last period (5th, from the minimum at t = 3.75 s).
// The same measure on the exact solution agrees; the domain note says about 12 %.
TEST(BoucWen, LoopWidthRatioOfFullRangeSine) {
  const double f = 1.0, T = 1.0, t0 = 3.75;
  auto r = run(std::make_shared<SineDrive>("drv", kV0, kA, f), kDefaults, t0 + T + 0.01, T / 2000, bw_tight());
  const auto sim = loop_of(r.trace.all, t0, T, -20.0, 120.0, 281, [](const Row& row) { return row.x; });
  const auto ref = loop_of(r.trace.all, t0, T, -20.0, 120.0, 281, [&](const Row& row) {
    return kDefaults.d * row.v - sine_reference(kDefaults, kV0, kA, f, row.t);
  });
  const double ratio = sim.width() / sim.span, ratio_ref = ref.width() / ref.span;
  std::cout << "[ BoucWen ] loop width " << sim.width() * 1e6 << " um over span " << sim.span * 1e6
            << " um: ratio " << ratio * 100 << " % (exact solution: " << ratio_ref * 100 << " %)\n";
  RecordProperty("loop_width_ratio", std::to_string(ratio));
  EXPECT_GT(ratio, 0.08);
  EXPECT_LT(ratio, 0.18);
  EXPECT_NEAR(ratio, ratio_ref, 1e-6);
  // Span: d·140 V less the swing of h.
  EXPECT_GT(sim.span, 25e-6);
  EXPECT_LT(sim.span, 0.28e-6 * 140);
}

// x_p(V) on a common V grid at 0.1 Hz and 10 Hz (samples at the same phases) agree
// within 1e-6 of the span: Bouc-Wen is rate independent.
TEST(BoucWen, LoopIsRateIndependent) {
  std::vector<Loop> loops;
  for (const double f : {0.1, 10.0}) {
    const double T = 1 / f;
    auto r = run(std::make_shared<SineDrive>("drv", kV0, kA, f), kDefaults, 1.8 * T, T / 800, bw_tight());
    EXPECT_EQ(r.result.stats.guard_events, 4);
    loops.push_back(loop_of(r.trace.all, 0.75 * T, T, -20.0, 120.0, 201, [](const Row& row) { return row.x; }));
  }
  double diff = 0.0;
  for (std::size_t i = 0; i < loops[0].v.size(); ++i)
    diff = std::max({diff, std::abs(loops[0].up[i] - loops[1].up[i]), std::abs(loops[0].down[i] - loops[1].down[i])});
  std::cout << "[ BoucWen ] 0.1 Hz vs 10 Hz loop: max difference " << diff / loops[0].span << " of the span\n";
  EXPECT_LT(diff, 1e-6 * loops[0].span);
  EXPECT_NEAR(loops[0].span, loops[1].span, 1e-6 * loops[0].span);
}

// Minor loops: after one full-range cycle the swing steps down to 80…120 V. Bouc-Wen has
// no return-point memory, so one cycle between the same two voltages does NOT bring h
// back (the first-cycle drift is checked against the exact return map); the cycle map
// is a contraction and the minor loop closes: h at the 120 V reversal converges to a
// fixed point, and successive cycles end within 1e-9 of the bound of each other.
TEST(BoucWen, MinorLoopsCloseAfterAmplitudeStep) {
  const double f = 10.0, tau = 0.5 / f;
  const int cycles = 40;
  std::vector<double> levels{50.0, 120.0, -20.0, 120.0};
  for (int k = 0; k < cycles; ++k) levels.insert(levels.end(), {80.0, 120.0});
  const double hb = BoucWenPzt::h_bound(kDefaults);
  // Stop before the last level, where V̇ would stay at 0.
  auto r = run(std::make_shared<LevelsDrive>("drv", f, levels), kDefaults, (static_cast<double>(levels.size()) - 1.5) * tau,
               tau / 25, bw_tight());
  const auto& ev = r.trace.events;
  ASSERT_EQ(ev.size(), levels.size() - 2);
  // The exact h at each reversal.
  std::vector<double> exact{0.0};
  for (std::size_t i = 1; i + 1 < levels.size(); ++i) exact.push_back(segment(kDefaults, exact.back(), levels[i - 1], levels[i]));
  double err = 0.0;
  for (std::size_t i = 0; i < ev.size(); ++i) {
    EXPECT_NEAR(ev[i].t, static_cast<double>(i + 1) * tau, 1e-9) << "reversal " << i;
    EXPECT_NEAR(ev[i].v, levels[i + 1], 1e-9) << "reversal " << i;
    err = std::max(err, std::abs(ev[i].h - exact[i + 1]));
  }
  EXPECT_LT(err, 1e-6 * hb);
  std::cout << "[ BoucWen ] minor loop: max |h - exact| at reversals = " << err / hb << " of the bound\n";
  // h at the 120 V reversals of the minor loop: events 2, 4, 6, ... (levels 3, 5, 7, ...).
  std::vector<double> top;
  for (std::size_t i = 2; i < ev.size(); i += 2) top.push_back(ev[i].h);
  ASSERT_EQ(top.size(), static_cast<std::size_t>(cycles));
  const double drift1 = top[1] - top[0];
  const double drift1_exact = exact[5] - exact[3];
  EXPECT_GT(std::abs(drift1), 1e-3 * hb) << "a single minor cycle does not close in Bouc-Wen";
  EXPECT_NEAR(drift1, drift1_exact, 1e-6 * hb);
  // Slope of the exact cycle map h(120 V) -> h(120 V) via 80 V, at the fixed point.
  const auto cycle = [&](double h) { return segment(kDefaults, segment(kDefaults, h, 120.0, 80.0), 80.0, 120.0); };
  const double hstar = exact[exact.size() - 2], dh = 1e-4 * hb;
  const double slope = (cycle(hstar + dh) - cycle(hstar - dh)) / (2 * dh);
  EXPECT_GT(slope, 0.0);
  EXPECT_LT(slope, 1.0);
  // A contraction: near the fixed point each cycle's drift is the exact cycle map's
  // slope times the previous one, until the drift reaches the solver's noise floor.
  for (std::size_t k = 2; k < top.size(); ++k) {
    const double prev = std::abs(top[k - 1] - top[k - 2]), now = std::abs(top[k] - top[k - 1]);
    if (prev > 1e-6 * hb && prev < 1e-2 * hb) {  // near the fixed point, above the noise
      EXPECT_NEAR(now / prev, slope, 0.01) << "cycle " << k;
    }
  }
  const double last = std::abs(top.back() - top[top.size() - 2]);
  std::cout << "[ BoucWen ] minor loop 80-120 V: first-cycle drift " << drift1 / hb << " of the bound (exact "
            << drift1_exact / hb << "), cycle-map slope " << slope << ", last-cycle drift " << last / hb << "\n";
  EXPECT_LT(last, 1e-9 * hb);
  // The same holds at the 80 V reversals.
  const double bottom_last = std::abs(ev[ev.size() - 1].h - ev[ev.size() - 3].h);
  EXPECT_LT(bottom_last, 1e-9 * hb);
}

TEST(BoucWen, DeclarationsAndConventions) {
  BoucWenPzt b("pzt", kDefaults);
  EXPECT_EQ(b.kind(), "bouc_wen_pzt");
  ASSERT_EQ(b.inputs().size(), 2u);
  EXPECT_EQ(b.inputs()[0].name, "v");
  EXPECT_EQ(b.inputs()[0].unit, "V");
  EXPECT_EQ(b.inputs()[1].name, "vdot");
  EXPECT_EQ(b.inputs()[1].unit, "V/s");
  EXPECT_TRUE(b.direct_feedthrough(0));
  EXPECT_FALSE(b.direct_feedthrough(1));
  ASSERT_EQ(b.outputs().size(), 2u);
  EXPECT_EQ(b.outputs()[0].name, "x");
  EXPECT_EQ(b.outputs()[1].name, "h");
  ASSERT_EQ(b.states().size(), 1u);
  EXPECT_EQ(b.states()[0].unit, "m");
  EXPECT_EQ(b.states()[0].typical, 1e-6);
  ASSERT_EQ(b.discrete_states().size(), 1u);
  EXPECT_EQ(b.discrete_states()[0].initial, 1.0);
  ASSERT_EQ(b.guards().size(), 1u);
  EXPECT_EQ(b.guards()[0].direction, Direction::Rising);
  const std::vector<std::pair<std::string, std::string>> params{
      {"d", "m/V"}, {"alpha", "1"}, {"beta", "1/V"}, {"gamma", "1/V"}, {"n", "1"}, {"h0", "m"}};
  ASSERT_EQ(b.parameters().size(), params.size());
  for (std::size_t i = 0; i < params.size(); ++i) {
    EXPECT_EQ(b.parameters()[i].name, params[i].first);
    EXPECT_EQ(b.parameters()[i].unit, params[i].second);
  }
  EXPECT_EQ(b.parameters()[0].value, 0.28e-6);
  // Sticky direction: keep while s·V̇ ≥ 0.
  EXPECT_EQ(BoucWenPzt::select_direction(0.0, -1), -1);
  EXPECT_EQ(BoucWenPzt::select_direction(0.0, 1), 1);
  EXPECT_EQ(BoucWenPzt::select_direction(-1e-300, 1), -1);
  EXPECT_EQ(BoucWenPzt::select_direction(3.0, -1), 1);
  EXPECT_EQ(BoucWenPzt::select_direction(3.0, 1), 1);
  // ḣ at a few points (n = 1): α d V̇ − β |V̇| h − γ V̇ |h|.
  const double h = 2e-6, ad = 0.32 * 0.28e-6;
  EXPECT_NEAR(BoucWenPzt::h_rate(kDefaults, h, 10.0, 1), ad * 10 - 0.010 * 10 * h - 0.005 * 10 * h, 1e-20);
  EXPECT_NEAR(BoucWenPzt::h_rate(kDefaults, -h, -10.0, -1), -ad * 10 + 0.010 * 10 * h + 0.005 * 10 * h, 1e-20);
  EXPECT_NEAR(BoucWenPzt::h_rate(kDefaults, h, -10.0, -1), -ad * 10 - 0.010 * 10 * h + 0.005 * 10 * h, 1e-20);
  // On the bound, ḣ points inwards for either sign of V̇.
  const double hb = BoucWenPzt::h_bound(kDefaults);
  EXPECT_LE(BoucWenPzt::h_rate(kDefaults, hb, 10.0, 1), 1e-20);
  EXPECT_LE(BoucWenPzt::h_rate(kDefaults, hb, -10.0, -1), 0.0);
  EXPECT_GE(BoucWenPzt::h_rate(kDefaults, -hb, -10.0, -1), -1e-20);
  EXPECT_GE(BoucWenPzt::h_rate(kDefaults, -hb, 10.0, 1), 0.0);
}

// The path function of a history before t = 0 (bouc_wen_h_after, Runge-Kutta)
// against the exact solution of each monotone piece (segment above), rising and
// falling, from either sign of h, through h = 0, and over a chain of segments.
TEST(BoucWen, PathFunctionMatchesTheExactSolution) {
  const BoucWenParams p;
  const double hb = BoucWenPzt::h_bound(p);
  const struct {
    double h, v0, v1;
  } cases[] = {{0.0, 0.0, 50.0},     {0.0, 0.0, 120.0}, {0.5 * hb, 50.0, -20.0}, {-0.8 * hb, 10.0, 90.0},
               {0.9 * hb, 120.0, 0.0}, {0.3 * hb, 40.0, 40.0}, {-0.2 * hb, -20.0, -5.0}};
  for (const auto& c : cases)
    EXPECT_NEAR(bouc_wen_h_after(p, c.h, c.v0, c.v1), segment(p, c.h, c.v0, c.v1), 1e-13)
        << "h = " << c.h << ", " << c.v0 << " V -> " << c.v1 << " V";
  // A conditioning history: 0 -> 120 -> -20 -> 90 -> 10 -> 50 V.
  const double path[] = {0.0, 120.0, -20.0, 90.0, 10.0, 50.0};
  double h = 0.0, exact = 0.0;
  for (int i = 0; i + 1 < 6; ++i) {
    h = bouc_wen_h_after(p, h, path[i], path[i + 1]);
    exact = segment(p, exact, path[i], path[i + 1]);
  }
  EXPECT_NEAR(h, exact, 1e-12);
}

// The initial state h0 is the block's initial h, and is checked against the bound.
TEST(BoucWen, InitialStateH0) {
  const BoucWenParams p;
  const double hb = BoucWenPzt::h_bound(p);
  const BoucWenPzt b("bw", p, -0.4 * hb);
  EXPECT_EQ(b.states().at(0).initial, -0.4 * hb);
  expect_message([&] { BoucWenPzt("bw9", p, 1.01 * hb); }, {"'bw9'", "h0 = ", "|h0| <= ", "(finite)"});
  expect_message([&] { BoucWenPzt("bw9", p, std::nan("")); }, {"h0 = nan"});
}

TEST(BoucWen, ParameterValidation) {
  const auto with = [](const std::function<void(BoucWenParams&)>& set) {
    BoucWenParams p;
    set(p);
    return p;
  };
  expect_message([&] { BoucWenPzt("bw1", with([](auto& p) { p.alpha = 0.0; })); }, {"'bw1'", "alpha = 0", "alpha > 0"});
  expect_message([&] { BoucWenPzt("bw2", with([](auto& p) { p.d = -1e-7; })); }, {"'bw2'", "d = -1e-07", "d > 0"});
  expect_message([&] { BoucWenPzt("bw3", with([](auto& p) { p.n = 0.5; })); }, {"'bw3'", "n = 0.5", "n >= 1"});
  expect_message([&] { BoucWenPzt("bw4", with([](auto& p) { p.beta = 0.004; })); },
                 {"'bw4'", "beta = 0.004", "beta >= |gamma|", "gamma = 0.005"});
  expect_message([&] { BoucWenPzt("bw5", with([](auto& p) { p.gamma = -0.01; })); },
                 {"'bw5'", "parameter beta = 0.01 1/V", "beta + gamma > 0 (gamma = -0.01 1/V)"});
  expect_message([&] { BoucWenPzt("bw6", with([](auto& p) { p.beta = std::nan(""); })); }, {"'bw6'", "beta = nan", "finite"});
  expect_message([&] { BoucWenPzt("bw7", with([](auto& p) { p.d = std::numeric_limits<double>::infinity(); })); },
                 {"'bw7'", "d = inf", "finite"});
  expect_message([&] { BoucWenPzt("bw8", with([](auto& p) { p.gamma = -0.02; })); }, {"'bw8'", "beta + gamma"});
  // Negative γ within β ≥ |γ| is allowed, as is β = γ.
  EXPECT_NO_THROW(BoucWenPzt("ok1", with([](auto& p) { p.gamma = -0.004; })));
  EXPECT_NO_THROW(BoucWenPzt("ok2", with([](auto& p) { p.beta = p.gamma = 0.007; })));
}

}  // namespace

}  // namespace test_bouc_wen
