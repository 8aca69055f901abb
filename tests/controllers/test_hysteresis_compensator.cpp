// Inverse Bouc-Wen feedforward: the block's ĥ against the exact piecewise-exponential
// solution in V (n = 1), the loop of the compensated PZT behind the amplifier (exact
// and mismatched model) against the bare PZT and against a lag-free closed-form
// reference, and parameter validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "controllers/hysteresis_compensator.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/amplifier.hpp"
#include "models/bouc_wen.hpp"
#include "models/waveform.hpp"
#include "tests/core/test_blocks.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_hysteresis_compensator {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_blocks::Constant;
using pztsim::testing_util::expect_message;

constexpr double kPi = std::numbers::pi;

SolverOptions tight(SolverMethod method = SolverMethod::cvode) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-8;
  return o;
}

// ------------------------------------------------ independent reference (n = 1)
// Along a monotone move of V with s = sgn(ΔV) and σ = sgn(h):
//   dh/dV = α d − β s h − γ |h| = a − k h,   a = α d,   k = β s + γ σ,
// so each piece with constant σ is h = a/k + (h0 − a/k) e^(−k ΔV) (h0 + a ΔV for k = 0).
// h runs towards 0 when σ = −s; it reaches 0 after ΔV* = ln(1 − k h0/a)/k (−h0/a for
// k = 0) and continues with σ = s, i.e. k = (β + γ) s.
double closed_form(const BoucWenParams& p, double h, double v0, double v1) {
  if (v1 == v0) return h;
  const double s = v1 > v0 ? 1.0 : -1.0, a = p.alpha * p.d;
  const auto piece = [a](double h0, double k, double dv) {
    return k == 0.0 ? h0 + a * dv : a / k + (h0 - a / k) * std::exp(-k * dv);
  };
  double dv = v1 - v0;
  if (h != 0.0 && (h > 0.0) != (s > 0.0)) {
    const double sigma = h > 0.0 ? 1.0 : -1.0, k = p.beta * s + p.gamma * sigma;
    const double to_zero = k == 0.0 ? -h / a : std::log(1.0 - k * h / a) / k;
    if (std::abs(dv) <= std::abs(to_zero)) return piece(h, k, dv);
    dv -= to_zero;
    h = 0.0;
  }
  return piece(h, (p.beta + p.gamma) * s, dv);
}

/// h after V runs through the turning points `turns` (from v_start) and then to v.
double chained(const BoucWenParams& p, double h0, double v_start, const std::vector<double>& turns, double v) {
  double h = h0, at = v_start;
  for (const double t : turns) {
    h = closed_form(p, h, at, t);
    at = t;
  }
  return closed_form(p, h, at, v);
}

// ------------------------------------------------ drives and recording

/// V = v0 + c t, V̇ = c.
class RampDrive : public Block {
 public:
  RampDrive(std::string n, double v0, double c) : Block(std::move(n)), v0_(v0), c_(c) {
    declare_output({"v", 1, "V"});
    declare_output({"vdot", 1, "V/s"});
  }
  std::string kind() const override { return "test_hc_ramp"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override {
    y[0] = v0_ + c_ * t;
    y[1] = c_;
  }

 private:
  double v0_, c_;
};

/// Records chosen signals at grid and event-after samples, and the guard events of
/// one block (time and the recorded signals then).
class Recorder : public Observer {
 public:
  Recorder(std::vector<SignalRef> refs, std::string event_block) : refs_(std::move(refs)), block_(std::move(event_block)) {}
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k == SampleKind::EventBefore) return;
    t.push_back(c.t);
    rows.push_back(values(c));
  }
  void guard_event(const Diagram& dg, const Context& c, int b, int, int) override {
    if (dg.block(b).name() != block_) return;
    event_t.push_back(c.t);
    event_rows.push_back(values(c));
  }
  std::vector<double> t, event_t;
  std::vector<std::vector<double>> rows, event_rows;

 private:
  std::vector<double> values(const Context& c) const {
    std::vector<double> r;
    for (const auto& s : refs_) r.push_back(c.signals[static_cast<std::size_t>(s.offset)]);
    return r;
  }
  std::vector<SignalRef> refs_;
  std::string block_;
};

/// Max vertical gap between the rising and falling branches of y(x), from points
/// (x, y, rising): both branches interpolated on 399 interior x values of their common
/// range.
double branch_gap(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<bool>& rising) {
  std::vector<std::pair<double, double>> up, down;
  for (std::size_t i = 0; i < xs.size(); ++i) (rising[i] ? up : down).push_back({xs[i], ys[i]});
  std::sort(up.begin(), up.end());
  std::sort(down.begin(), down.end());
  const auto at = [](const std::vector<std::pair<double, double>>& b, double x) {
    auto it = std::lower_bound(b.begin(), b.end(), std::make_pair(x, -std::numeric_limits<double>::infinity()));
    if (it == b.begin()) return it->second;
    if (it == b.end()) return (it - 1)->second;
    const auto& [x1, y1] = *(it - 1);
    const auto& [x2, y2] = *it;
    return x2 == x1 ? y2 : y1 + (y2 - y1) * (x - x1) / (x2 - x1);
  };
  const double xmin = std::max(up.front().first, down.front().first);
  const double xmax = std::min(up.back().first, down.back().first);
  double width = 0.0;
  for (int k = 1; k < 400; ++k) {
    const double x = xmin + (xmax - xmin) * k / 400.0;
    width = std::max(width, std::abs(at(down, x) - at(up, x)));
  }
  return width;
}

/// The loop width over the span of y.
double loop_width_ratio(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<bool>& rising) {
  const auto [lo, hi] = std::minmax_element(ys.begin(), ys.end());
  return branch_gap(xs, ys, rising) / (*hi - *lo);
}

// ------------------------------------------------ amplifier → [compensator] → pzt

enum Col { kULin = 0, kULinDot, kV, kVdot, kX, kH, kLimited, kHHat };

struct StageRun {
  Recorder rec{{}, ""};
  double ratio = 0.0;            ///< loop width of x_p against u_lin over the span, last period
  double lag_ratio = 0.0;        ///< the same width of the lag error −τ d V̇ = d (V − g u), over the span
  double x_min = 0.0, x_max = 0.0, v_min = 0.0, v_max = 0.0, limited_max = 0.0;
  long guard_events = 0;
};

/// u_lin = c + a sin(2π f t − π/2) (starting at its minimum, the amplifier starting at
/// the matching output so that nothing slews), for `periods` periods of f = 1 Hz; the
/// plant starts at h(0) = h_plant0, the compensator at its h0; the loop is measured
/// over the last period.
StageRun run_stage(const BoucWenParams& plant, const std::optional<HysteresisCompensatorParams>& comp, double c,
                   double a, AmplifierParams ap, int periods, double h_plant0 = 0.0) {
  const double f = 1.0, T = 1.0 / f;
  Diagram dg;
  dg.add(std::make_shared<Sine>("cmd", SineParams{c, a, f, -kPi / 2, "V"}));
  ap.v0 = ap.gain * (c - a);
  if (comp) ap.v0 += comp->h0 / comp->model.d;
  dg.add(std::make_shared<Amplifier>("amp", ap));
  dg.add(std::make_shared<BoucWenPzt>("pzt", plant));
  if (comp) {
    dg.add(std::make_shared<HysteresisCompensator>("comp", *comp));
    dg.connect("cmd", "y", "comp", "u_lin");
    dg.connect("comp", "u", "amp", "u");
    dg.connect("amp", "v", "comp", "v");
    dg.connect("amp", "vdot", "comp", "vdot");
  } else {
    dg.connect("cmd", "y", "amp", "u");
  }
  dg.connect("amp", "v", "pzt", "v");
  dg.connect("amp", "vdot", "pzt", "vdot");
  dg.finalize();
  std::vector<SignalRef> refs{dg.signal("cmd", "y"), dg.signal("cmd", "ydot"), dg.signal("amp", "v"), dg.signal("amp", "vdot"),
                              dg.signal("pzt", "x"), dg.signal("pzt", "h"), dg.signal("amp", "limited")};
  if (comp) refs.push_back(dg.signal("comp", "h"));
  StageRun r;
  r.rec = Recorder(refs, "pzt");
  SolverOptions opt;
  opt.rtol = 1e-10;
  opt.atol_scale = 1e-8;
  const double t_end = periods * T;
  Context ctx = dg.make_context();
  ctx.x[static_cast<std::size_t>(dg.state_index("pzt", "h"))] = h_plant0;
  r.guard_events = simulate(dg, ctx, t_end, T / 2000, opt, &r.rec).stats.guard_events;
  std::vector<double> xs, ys, lag_err;
  std::vector<bool> rising;
  const double tau = 1.0 / (2 * kPi * ap.f_bw);
  r.x_min = r.v_min = std::numeric_limits<double>::infinity();
  r.x_max = r.v_max = -r.x_min;
  for (std::size_t i = 0; i < r.rec.t.size(); ++i) {
    const auto& row = r.rec.rows[i];
    r.limited_max = std::max(r.limited_max, row[kLimited]);
    r.v_min = std::min(r.v_min, row[kV]);
    r.v_max = std::max(r.v_max, row[kV]);
    if (r.rec.t[i] < t_end - T) continue;
    xs.push_back(row[kULin]);
    ys.push_back(row[kX]);
    lag_err.push_back(-tau * plant.d * row[kVdot]);
    rising.push_back(row[kULinDot] > 0.0);
    r.x_min = std::min(r.x_min, row[kX]);
    r.x_max = std::max(r.x_max, row[kX]);
  }
  r.ratio = loop_width_ratio(xs, ys, rising);
  r.lag_ratio = branch_gap(xs, lag_err, rising) / (r.x_max - r.x_min);
  return r;
}

const BoucWenParams kPlant{};
constexpr double kC = 5.0, kA = 6.9;  // bare stage: amplifier output −19 … 119 V (range −20 … 120 V)
constexpr int kPeriods = 3;

/// h at the lower turning point of the periodic cycle of V between v_lo and v_hi: the
/// fixed point of the closed-form return map (a contraction).
double periodic_h_low(const BoucWenParams& p, double v_lo, double v_hi) {
  double h = 0.0;
  for (int i = 0; i < 200; ++i) h = closed_form(p, closed_form(p, h, v_lo, v_hi), v_hi, v_lo);
  return h;
}

/// The u_lin sine for which the compensated stage sweeps the bare stage's stroke range:
/// x_p = d g u_lin, so u_lin spans [x_min, x_max]/(d g).
std::pair<double, double> matched_sine(const StageRun& bare, const HysteresisCompensatorParams& cp) {
  const double k = cp.model.d * cp.amp_gain;
  return {(bare.x_max + bare.x_min) / (2 * k), (bare.x_max - bare.x_min) / (2 * k)};
}

}  // namespace

TEST(HysteresisCompensator, DeclarationsAndFeedthrough) {
  const HysteresisCompensator c("comp");
  EXPECT_EQ(c.kind(), "hysteresis_compensator");
  ASSERT_EQ(c.inputs().size(), 3u);
  const std::vector<std::pair<std::string, std::string>> in{{"u_lin", "V"}, {"v", "V"}, {"vdot", "V/s"}};
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(c.inputs()[i].name, in[i].first);
    EXPECT_EQ(c.inputs()[i].unit, in[i].second);
  }
  EXPECT_TRUE(c.direct_feedthrough(c.input_index("u_lin")));
  EXPECT_FALSE(c.direct_feedthrough(c.input_index("v")));
  EXPECT_FALSE(c.direct_feedthrough(c.input_index("vdot")));
  ASSERT_EQ(c.outputs().size(), 2u);
  EXPECT_EQ(c.outputs()[0].name, "u");
  EXPECT_EQ(c.outputs()[0].unit, "V");
  EXPECT_EQ(c.outputs()[1].name, "h");
  EXPECT_EQ(c.outputs()[1].unit, "m");
  ASSERT_EQ(c.states().size(), 1u);
  EXPECT_EQ(c.states()[0].unit, "m");
  ASSERT_EQ(c.discrete_states().size(), 1u);
  EXPECT_EQ(c.discrete_states()[0].initial, 1.0);
  ASSERT_EQ(c.guards().size(), 1u);
  EXPECT_EQ(c.guards()[0].name, "vdot_reversal");
  EXPECT_EQ(c.guards()[0].direction, Direction::Rising);
  EXPECT_DOUBLE_EQ(c.linear_gain(), 10.0 * 0.28e-6);
  EXPECT_DOUBLE_EQ(c.compensation(2.8e-6), 2.8e-6 / (10.0 * 0.28e-6));
  // The output: u_lin plus ĥ/(g d), whatever v and vdot are.
  const double x[1] = {1.4e-6}, d[1] = {1.0};
  const double sig[3] = {3.0, 77.0, -5e3};
  const int off[3] = {0, 1, 2}, w[3] = {1, 1, 1};
  double y[2];
  c.outputs(0.0, ConstVec(x, 1), ConstVec(d, 1), Inputs(sig, off, w, 3), MutVec(y, 2));
  EXPECT_DOUBLE_EQ(y[0], 3.0 + 1.4e-6 / 2.8e-6);
  EXPECT_EQ(y[1], 1.4e-6);
}

// (a) Ramps of V (V̇ constant, no events), up and down, from ĥ(0) = ∓0.9 of the bound so
// that ĥ passes through 0: the block's ĥ against the closed form in V for its own
// (non-default) parameters, and u = u_lin + ĥ/(g d̂).
TEST(HysteresisCompensator, RampsMatchClosedFormForNEqualsOne) {
  HysteresisCompensatorParams cp;
  cp.model = BoucWenParams{0.31e-6, 0.36, 0.013, 0.004, 1.0};
  cp.amp_gain = 8.0;
  const double hb = BoucWenPzt::h_bound(cp.model), u_lin = 0.7;
  for (const SolverMethod method : {SolverMethod::cvode, SolverMethod::odeint}) {
    for (const int sign : {1, -1}) {
      cp.h0 = -sign * 0.9 * hb;
      const double v_start = sign > 0 ? -20.0 : 120.0, rate = sign * 140.0;
      Diagram dg;
      dg.add(std::make_shared<RampDrive>("drv", v_start, rate));
      dg.add(std::make_shared<Constant>("lin", u_lin));
      dg.add(std::make_shared<HysteresisCompensator>("comp", cp));
      dg.connect("lin", "y", "comp", "u_lin");
      dg.connect("drv", "v", "comp", "v");
      dg.connect("drv", "vdot", "comp", "vdot");
      dg.finalize();
      Recorder rec({dg.signal("drv", "v"), dg.signal("comp", "h"), dg.signal("comp", "u")}, "comp");
      const auto res = simulate(dg, dg.make_context(), 1.0, 1.0 / 200, tight(method), &rec);
      EXPECT_EQ(res.stats.guard_events, 0);
      ASSERT_EQ(rec.t.size(), 201u);
      double err = 0.0, err_u = 0.0;
      bool crossed = false;
      for (const auto& row : rec.rows) {
        const double ref = closed_form(cp.model, cp.h0, v_start, row[0]);
        err = std::max(err, std::abs(row[1] - ref));
        err_u = std::max(err_u, std::abs(row[2] - (u_lin + row[1] / (cp.amp_gain * cp.model.d))));
        crossed |= row[1] * cp.h0 < 0.0;
      }
      EXPECT_TRUE(crossed) << "the ramp should take h through 0";
      EXPECT_LT(err, 1e-6 * hb) << method << " sign " << sign;
      EXPECT_LT(err_u, 1e-12);
      std::cout << "[ HysteresisCompensator ] " << method << " ramp " << (sign > 0 ? "up" : "down")
                << ": max |h_hat - exact| = " << err / hb << " of the bound\n";
    }
  }
}

// (a) A sine V = c + A sin(2π f t): the reversals of V̇ are located at (k + 1/2)/(2f) and
// ĥ follows the closed form chained over the turning points.
TEST(HysteresisCompensator, SineReversalsAndChainedClosedForm) {
  HysteresisCompensatorParams cp;
  const double c = 50.0, A = 70.0, f = 5.0, T = 1.0 / f, t_end = 2.3 * T;
  Diagram dg;
  dg.add(std::make_shared<Sine>("drv", SineParams{c, A, f, 0.0, "V"}));
  dg.add(std::make_shared<Constant>("lin", 0.0));
  dg.add(std::make_shared<HysteresisCompensator>("comp", cp));
  dg.connect("lin", "y", "comp", "u_lin");
  dg.connect("drv", "y", "comp", "v");
  dg.connect("drv", "ydot", "comp", "vdot");
  dg.finalize();
  Recorder rec({dg.signal("drv", "y"), dg.signal("comp", "h")}, "comp");
  simulate(dg, dg.make_context(), t_end, T / 200, tight(), &rec);
  ASSERT_EQ(rec.event_t.size(), 5u);
  std::vector<double> turns;
  for (std::size_t k = 0; k < rec.event_t.size(); ++k) {
    EXPECT_NEAR(rec.event_t[k], (static_cast<double>(k) + 0.5) / (2 * f), 1e-9) << "reversal " << k;
    turns.push_back(k % 2 == 0 ? c + A : c - A);
  }
  const double hb = BoucWenPzt::h_bound(cp.model);
  double err = 0.0;
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    std::vector<double> passed;
    for (std::size_t k = 0; k < turns.size(); ++k)
      if ((static_cast<double>(k) + 0.5) / (2 * f) <= rec.t[i]) passed.push_back(turns[k]);
    err = std::max(err, std::abs(rec.rows[i][1] - chained(cp.model, 0.0, c, passed, rec.rows[i][0])));
  }
  EXPECT_LT(err, 1e-5 * hb);
  std::cout << "[ HysteresisCompensator ] sine: max |h_hat - exact| = " << err / hb << " of the bound\n";
}

// (b) Amplifier → PZT at 1 Hz over the full range, with and without the compensator (exact
// model): the loop of x_p against u_lin shrinks from about 12 % of the span to the
// amplifier-lag residual. With ĥ = h, x_p − d g u_lin = d (V − g u) is the lag error of
// the PZT voltage, which in the amplifier's linear mode is exactly −τ d V̇ (τ V̇ = g u − V):
// the loop width of −τ d V̇ (from the recorded V̇) must match the measured one; it is of
// the order ω τ (sin(atan(ω τ)) for a linear stage, larger here by the ratio of the
// compensated PZT voltage rate to the linear one), and a ten times faster amplifier
// leaves a ten times smaller residual (it is the lag, not the inverse). Both runs start
// on the periodic cycle (h(0) = ĥ(0) = the closed-form fixed point at −19 V), so the
// compensated PZT voltage sweeps the bare one's −19 … 119 V without a start-up overshoot.
TEST(HysteresisCompensator, ExactModelRemovesTheLoopUpToAmplifierLag) {
  const AmplifierParams ap{};
  const double h_low = periodic_h_low(kPlant, ap.gain * (kC - kA), ap.gain * (kC + kA));
  const StageRun bare = run_stage(kPlant, std::nullopt, kC, kA, ap, kPeriods, h_low);
  HysteresisCompensatorParams cp;
  cp.model = kPlant;
  cp.amp_gain = ap.gain;
  cp.h0 = h_low;
  const auto [c, a] = matched_sine(bare, cp);
  const StageRun comp = run_stage(kPlant, cp, c, a, ap, kPeriods, h_low);
  AmplifierParams fast = ap;
  fast.f_bw *= 10.0;
  const StageRun comp_fast = run_stage(kPlant, cp, c, a, fast, kPeriods, h_low);

  const double wt = 2 * kPi * 1.0 / (2 * kPi * ap.f_bw), lag_residual = std::sin(std::atan(wt));
  std::cout << "[ HysteresisCompensator ] loop width / span: bare " << 100 * bare.ratio << " %, compensated "
            << 100 * comp.ratio << " % (amplifier-lag estimate sin(atan(w tau)) = " << 100 * lag_residual
            << " %), with a 10x faster amplifier " << 100 * comp_fast.ratio << " %\n";
  std::cout << "[ HysteresisCompensator ] lag error -tau d Vdot, its loop width: "
            << 100 * comp.lag_ratio << " % (10x faster amplifier: " << 100 * comp_fast.lag_ratio << " %)\n";
  std::cout << "[ HysteresisCompensator ] u_lin = " << c << " +- " << a << " V; PZT voltage " << comp.v_min << " ... "
            << comp.v_max << " V (bare " << bare.v_min << " ... " << bare.v_max << " V); stroke span "
            << (comp.x_max - comp.x_min) * 1e6 << " um (bare " << (bare.x_max - bare.x_min) * 1e6 << " um)\n";
  RecordProperty("loop_width_ratio_bare", std::to_string(bare.ratio));
  RecordProperty("loop_width_ratio_compensated", std::to_string(comp.ratio));
  RecordProperty("loop_width_ratio_compensated_fast_amp", std::to_string(comp_fast.ratio));
  EXPECT_GT(bare.ratio, 0.10);
  EXPECT_LT(bare.ratio, 0.14);
  // Nothing limits, so the comparison is of the linear amplifier only.
  EXPECT_EQ(bare.limited_max, 0.0);
  EXPECT_EQ(comp.limited_max, 0.0);
  EXPECT_EQ(comp_fast.limited_max, 0.0);
  EXPECT_GT(comp.v_min, -20.0);
  EXPECT_LT(comp.v_max, 120.0);
  // The same stroke range (the compensated gain is d g per volt of u_lin).
  EXPECT_NEAR(comp.x_max - comp.x_min, bare.x_max - bare.x_min, 1e-3 * (bare.x_max - bare.x_min));
  // The residual is the lag: the lag error's width, within a factor 2 of ω τ, and a
  // tenth of it with τ/10.
  EXPECT_NEAR(comp.ratio, comp.lag_ratio, 1e-3 * comp.lag_ratio);
  EXPECT_NEAR(comp_fast.ratio, comp_fast.lag_ratio, 1e-3 * comp_fast.lag_ratio);
  EXPECT_LT(comp.ratio, 2.0 * lag_residual);
  EXPECT_GT(comp.ratio, 0.5 * lag_residual);
  EXPECT_NEAR(comp_fast.ratio / comp.ratio, 0.1, 0.01);
  // The model's ĥ equals the plant's h (same equation, same V̇, same start).
  double dh = 0.0;
  for (const auto& row : comp.rec.rows) dh = std::max(dh, std::abs(row[kHHat] - row[kH]));
  EXPECT_LT(dh, 1e-6 * BoucWenPzt::h_bound(kPlant));
}

// (c) A model with β 20 % high or low: the residual loop is larger than with the exact
// model but far below the bare loop; it agrees with the lag-free closed-form reference
// built from the turning points of V (x = d V − h and g u_lin = V − ĥ/d̂, h and ĥ chained
// in closed form with the plant's and the model's parameters). All start at h = ĥ = 0,
// with 85 % of the full-range u_lin swing, so that a too large ĥ (β low) cannot drive
// the amplifier into its range limit.
TEST(HysteresisCompensator, MismatchedModelLeavesABoundedResidual) {
  const AmplifierParams ap{};
  const StageRun bare = run_stage(kPlant, std::nullopt, kC, kA, ap, kPeriods);
  HysteresisCompensatorParams exact;
  exact.model = kPlant;
  const auto [c, a_full] = matched_sine(bare, exact);
  const double a = 0.85 * a_full;
  const StageRun comp_exact = run_stage(kPlant, exact, c, a, ap, kPeriods);
  EXPECT_EQ(comp_exact.limited_max, 0.0);
  for (const double factor : {1.2, 0.8}) {
    HysteresisCompensatorParams cp = exact;
    cp.model.beta *= factor;
    const StageRun comp = run_stage(kPlant, cp, c, a, ap, kPeriods);
    EXPECT_EQ(comp.limited_max, 0.0);
    EXPECT_GT(comp.v_min, -20.0);
    EXPECT_LT(comp.v_max, 120.0);

    // The reference over the last period.
    const double v_start = ap.gain * (c - a), t_end = kPeriods * 1.0;
    std::vector<double> us, xs;
    std::vector<bool> rising;
    for (std::size_t i = 0; i < comp.rec.t.size(); ++i) {
      if (comp.rec.t[i] < t_end - 1.0) continue;
      std::vector<double> turns;
      for (std::size_t k = 0; k < comp.rec.event_t.size(); ++k)
        if (comp.rec.event_t[k] <= comp.rec.t[i]) turns.push_back(comp.rec.event_rows[k][kV]);
      const double v = comp.rec.rows[i][kV];
      const double h = chained(kPlant, 0.0, v_start, turns, v), hh = chained(cp.model, 0.0, v_start, turns, v);
      xs.push_back(kPlant.d * v - h);
      us.push_back((v - hh / cp.model.d) / cp.amp_gain);
      rising.push_back(comp.rec.rows[i][kULinDot] > 0.0);
    }
    const double ratio_ref = loop_width_ratio(us, xs, rising);
    std::cout << "[ HysteresisCompensator ] beta x " << factor << ": loop width / span " << 100 * comp.ratio
              << " % (lag-free closed-form reference " << 100 * ratio_ref << " %; exact model "
              << 100 * comp_exact.ratio << " %, bare " << 100 * bare.ratio << " %)\n";
    RecordProperty(factor > 1 ? "loop_width_ratio_beta_plus20" : "loop_width_ratio_beta_minus20",
                   std::to_string(comp.ratio));
    EXPECT_GT(comp.ratio, 3.0 * comp_exact.ratio);
    EXPECT_LT(comp.ratio, 0.25 * bare.ratio);
    // The simulated residual is the reference's plus at most a few times the lag residual.
    EXPECT_NEAR(comp.ratio, ratio_ref, 5.0 * comp_exact.ratio);
  }
}

// (d) Validation names the block, the parameter, its value and the rule.
TEST(HysteresisCompensator, ParameterValidation) {
  const auto with = [](const std::function<void(HysteresisCompensatorParams&)>& set) {
    HysteresisCompensatorParams p;
    set(p);
    return p;
  };
  expect_message([&] { HysteresisCompensator("hc1", with([](auto& p) { p.model.beta = 0.004; })); },
                 {"hysteresis_compensator block 'hc1'", "model.beta = 0.004", "beta >= |gamma|", "gamma = 0.005"});
  expect_message([&] { HysteresisCompensator("hc2", with([](auto& p) { p.model.alpha = 0.0; })); },
                 {"'hc2'", "model.alpha = 0", "alpha > 0"});
  expect_message([&] { HysteresisCompensator("hc3", with([](auto& p) { p.model.d = std::nan(""); })); },
                 {"'hc3'", "model.d = nan", "finite"});
  expect_message([&] { HysteresisCompensator("hc4", with([](auto& p) { p.model.n = 0.5; })); },
                 {"'hc4'", "model.n = 0.5", "n >= 1"});
  expect_message([&] { HysteresisCompensator("hc5", with([](auto& p) { p.amp_gain = 0.0; })); },
                 {"'hc5'", "amp_gain = 0", "amp_gain > 0"});
  expect_message([&] { HysteresisCompensator("hc6", with([](auto& p) { p.amp_gain = -std::numeric_limits<double>::infinity(); })); },
                 {"'hc6'", "amp_gain = -inf"});
  expect_message([&] { HysteresisCompensator("hc7", with([](auto& p) { p.h0 = 1e-5; })); },
                 {"'hc7'", "h0 = 1e-05", "|h0| <="});
  expect_message([&] { HysteresisCompensator("hc8", with([](auto& p) { p.h_typical = 0.0; })); },
                 {"'hc8'", "h_typical = 0", "h_typical > 0"});
  EXPECT_NO_THROW(HysteresisCompensator("ok", with([](auto& p) { p.h0 = -0.99 * BoucWenPzt::h_bound(p.model); })));
}

}  // namespace test_hysteresis_compensator
