// Inverse Prandtl–Ishlinskii feedforward: the command voltage against the forward
// operator (one monotone move from the model's memory must give exactly the desired
// value), the compensated stage behind the real amplifier against the lag bound (PI
// plant) and against the open-loop Bouc-Wen loop (Bouc-Wen plant), and validation.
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

#include "controllers/prandtl_ishlinskii_compensator.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/amplifier.hpp"
#include "models/bouc_wen.hpp"
#include "models/prandtl_ishlinskii.hpp"
#include "models/prandtl_ishlinskii_fit.hpp"
#include "models/waveform.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_prandtl_ishlinskii_compensator {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_util::expect_message;

constexpr double kPi = std::numbers::pi;

TEST(PrandtlIshlinskiiCompensator, DeclarationsAndFeedthrough) {
  const PrandtlIshlinskiiCompensator c("comp");
  EXPECT_EQ(c.kind(), "prandtl_ishlinskii_compensator");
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
  const std::size_t m = c.params().model.op.r.size();
  EXPECT_EQ(c.states().size(), m);
  EXPECT_EQ(c.discrete_states().size(), m);
  EXPECT_EQ(c.guards().size(), m + 2);
  EXPECT_EQ(c.guards()[0].name, "up_turn");
  EXPECT_EQ(c.guards()[2].name, "edge1");
  EXPECT_NEAR(c.linear_gain(), 0.28e-6 * 10.0, 1e-20);
  const auto& ps = c.parameters();
  ASSERT_GE(ps.size(), 3u);
  EXPECT_EQ(ps[ps.size() - 3].name, "amp_gain");
  EXPECT_EQ(ps[ps.size() - 2].name, "offset");
  EXPECT_EQ(ps.back().name, "y_ref");
}

// V* = command_voltage(y, z) is the voltage to which a monotone move from the memory z
// takes the forward operator to y: w0 V* + Σ w_i play_update(V*, r_i, z_i) = y,
// checked with the forward operator alone, for memories left by random inputs.
TEST(PrandtlIshlinskiiCompensator, CommandVoltageSolvesTheForwardOperator) {
  const PrandtlIshlinskiiCompensator c("comp");
  const auto& op = c.params().model.op;
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> level(-20.0, 120.0), target(-30.0, 110.0);
  double worst = 0.0;
  int moved = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> path{0.0};
    for (int k = 0; k < 6; ++k) path.push_back(level(rng));
    std::vector<double> z(op.r.size(), 0.0);
    apply_prandtl_ishlinskii(op, path, z);
    const double y = target(rng);
    const double v_star = c.command_voltage(y, z);
    double g = op.w0 * v_star;
    for (std::size_t i = 0; i < z.size(); ++i) {
      const double zi = play_update(v_star, op.r[i], z[i]);
      moved += zi != z[i];
      g += op.w[i] * zi;
    }
    worst = std::max(worst, std::abs(g - y));
  }
  EXPECT_LT(worst, 1e-11);
  EXPECT_GT(moved, 200);  // the moves did push play operators (not only the linear term)
  // From the demagnetised state, V* of y on the initial loading curve: y = 0 gives 0.
  const std::vector<double> zero(op.r.size(), 0.0);
  EXPECT_EQ(c.command_voltage(0.0, zero), 0.0);
}

// ------------------------------------------------ the stage behind the amplifier

struct Rec : public Observer {
  std::vector<SignalRef> refs;
  std::vector<double> t;
  std::vector<std::vector<double>> rows;
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k == SampleKind::EventBefore) return;
    t.push_back(c.t);
    std::vector<double> r;
    for (const auto& s : refs) r.push_back(c.signals[static_cast<std::size_t>(s.offset)]);
    rows.push_back(std::move(r));
  }
};

enum Col { kULin = 0, kULinDot, kV, kVdot, kXbw, kXpi, kLimited, kU };

/// Max vertical gap between the rising and falling branches of y(x) over the span of y.
double loop_ratio(const std::vector<double>& xs, const std::vector<double>& ys, const std::vector<bool>& rising) {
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
  const auto [lo, hi] = std::minmax_element(ys.begin(), ys.end());
  return width / (*hi - *lo);
}

// u_lin = c + a sin(2π t + φ0) with u_lin(0) = 0 (so that V*(0) = 0 = the amplifier's
// v0, nothing slews, and every model starts demagnetised at 0 V), swept over the fitted
// PI model's major-loop range less 1 %; compensator → amplifier (default, τ = 32 µs) →
// a Bouc-Wen PZT and, in parallel, a PI PZT equal to the compensator's model.
// - PI plant: x − d g u_lin = d (Γ[V] − Γ[V*]) with |V − V*| = τ|V̇| (linear amplifier),
//   so |x − d g u_lin| ≤ d W_m τ |V̇|, W_m = w0 + Σ w_i, at every sample.
// - Bouc-Wen plant: the loop of x against u_lin (the second period) below 2 % of the span.
TEST(PrandtlIshlinskiiCompensator, CompensatedStageBehindTheAmplifier) {
  const PrandtlIshlinskiiCompensatorParams cp;
  const auto& op = cp.model.op;
  // The model's major-loop range in Γ (V): a full-range sine through the operator.
  std::vector<double> vs;
  for (int k = 0; k <= 8000; ++k) vs.push_back(50.0 + 70.0 * std::sin(2 * kPi * k / 4000.0));
  const auto ys = apply_prandtl_ishlinskii(op, vs);
  const auto [ylo_it, yhi_it] = std::minmax_element(ys.begin() + 4000, ys.end());
  const double y_c = 0.5 * (*ylo_it + *yhi_it), y_a = 0.99 * 0.5 * (*yhi_it - *ylo_it);
  const double g = cp.amp_gain, c = y_c / g, a = y_a / g, phi0 = std::asin(-c / a);

  Diagram dg;
  dg.add(std::make_shared<Sine>("cmd", SineParams{c, a, 1.0, phi0, "V"}));
  dg.add(std::make_shared<PrandtlIshlinskiiCompensator>("comp", cp));
  const AmplifierParams ap;
  dg.add(std::make_shared<Amplifier>("amp", ap));
  dg.add(std::make_shared<BoucWenPzt>("bw", BoucWenParams{}));
  dg.add(std::make_shared<PrandtlIshlinskiiPzt>("pi", cp.model));
  dg.connect("cmd", "y", "comp", "u_lin");
  dg.connect("comp", "u", "amp", "u");
  for (const char* b : {"comp", "bw", "pi"}) {
    dg.connect("amp", "v", b, "v");
    dg.connect("amp", "vdot", b, "vdot");
  }
  dg.finalize();
  Rec rec;
  rec.refs = {dg.signal("cmd", "y"), dg.signal("cmd", "ydot"),    dg.signal("amp", "v"), dg.signal("amp", "vdot"),
              dg.signal("bw", "x"),  dg.signal("pi", "x"),        dg.signal("amp", "limited"), dg.signal("comp", "u")};
  SolverOptions opt;
  opt.rtol = 1e-10;
  opt.atol_scale = 1e-8;
  // The minimum of u_lin after the first period: 2π t + φ0 = 3π/2 + 2π.
  const double t0 = (3.5 * kPi - phi0) / (2 * kPi), t_end = t0 + 1.0;
  const auto res = simulate(dg, dg.make_context(), t_end, 1.0 / 4000, opt, &rec);

  const double tau = 1.0 / (2 * kPi * ap.f_bw), d = cp.model.d;
  double w_total = op.w0;
  for (const double w : op.w) w_total += w;
  double bound_excess = -std::numeric_limits<double>::infinity(), lag_max = 0.0, v_lo = 1e300, v_hi = -1e300;
  double limited = 0.0;
  std::vector<double> xs, ys_bw;
  std::vector<bool> rising;
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    const auto& r = rec.rows[k];
    const double err = std::abs(r[kXpi] - d * g * r[kULin]);
    bound_excess = std::max(bound_excess, err - (d * w_total * tau * std::abs(r[kVdot]) * (1 + 1e-6) + 1e-14));
    lag_max = std::max(lag_max, err);
    limited = std::max(limited, r[kLimited]);
    v_lo = std::min(v_lo, r[kV]);
    v_hi = std::max(v_hi, r[kV]);
    if (rec.t[k] < t0) continue;
    xs.push_back(r[kULin]);
    ys_bw.push_back(r[kXbw]);
    rising.push_back(r[kULinDot] > 0.0);
  }
  EXPECT_EQ(limited, 0.0) << "the amplifier must stay linear";
  EXPECT_LE(bound_excess, 0.0);
  const double ratio = loop_ratio(xs, ys_bw, rising);
  const auto [xlo, xhi] = std::minmax_element(ys_bw.begin(), ys_bw.end());
  std::cout << "[ PIcomp ] behind the amplifier at 1 Hz: Bouc-Wen loop against u_lin " << ratio * 100 << " % of "
            << (*xhi - *xlo) * 1e6 << " um; PI plant |x - d g u_lin| <= " << lag_max * 1e9
            << " nm (lag bound d W tau |vdot|); V within " << v_lo << " ... " << v_hi << " V; "
            << res.stats.guard_events << " guard events\n";
  RecordProperty("bouc_wen_loop_width_pct", std::to_string(ratio * 100));
  EXPECT_LT(ratio, 0.02);
  EXPECT_GT(*xhi - *xlo, 25e-6);  // a full-range stroke
  EXPECT_GT(v_lo, -20.0);
  EXPECT_LT(v_hi, 120.0);
  EXPECT_GT(res.stats.guard_events, 100);  // the plays of three blocks turned and were pushed
}

TEST(PrandtlIshlinskiiCompensator, ParameterValidation) {
  const auto with = [](const std::function<void(PrandtlIshlinskiiCompensatorParams&)>& set) {
    PrandtlIshlinskiiCompensatorParams p;
    set(p);
    return p;
  };
  const auto make = [](const char* name, const PrandtlIshlinskiiCompensatorParams& p) {
    PrandtlIshlinskiiCompensator b(name, p);
  };
  expect_message([&] { make("c1", with([](auto& p) { p.amp_gain = 0.0; })); },
                 {"prandtl_ishlinskii_compensator block 'c1'", "parameter amp_gain = 0 V/V", "amp_gain > 0"});
  expect_message([&] { make("c2", with([](auto& p) { p.model.rate_gain = 1e-3; })); },
                 {"'c2'", "parameter model.rate_gain = 0.001 s", "model.rate_gain = 0"});
  expect_message([&] { make("c3", with([](auto& p) { p.model.op.w[2] = -0.1; })); },
                 {"'c3'", "parameter model.w3 = -0.1", "w3 >= 0"});
  expect_message([&] { make("c4", with([](auto& p) { p.model.d = std::nan(""); })); }, {"'c4'", "model.d = nan m/V"});
  expect_message([&] { make("c5", with([](auto& p) { p.model.op.w0 = 0.0; })); }, {"'c5'", "model.w0 = 0", "w0 > 0"});
  // model.v0 must be the amplifier's v0: checked at t = 0.
  PrandtlIshlinskiiCompensatorParams cp;
  cp.model.v0 = 30.0;
  Diagram dg;
  dg.add(std::make_shared<Sine>("cmd", SineParams{0.0, 1.0, 1.0, 0.0, "V"}));
  dg.add(std::make_shared<PrandtlIshlinskiiCompensator>("comp", cp));
  dg.add(std::make_shared<Amplifier>("amp", AmplifierParams{}));
  dg.connect("cmd", "y", "comp", "u_lin");
  dg.connect("comp", "u", "amp", "u");
  dg.connect("amp", "v", "comp", "v");
  dg.connect("amp", "vdot", "comp", "vdot");
  dg.finalize();
  expect_message([&] { simulate(dg, dg.make_context(), 0.01, 0.001, SolverOptions{}); },
                 {"'comp'", "parameter model.v0 = 30 V", "model.v0 = V(0) = 0 V", "exceeds r ="});
}

}  // namespace

}  // namespace test_prandtl_ishlinskii_compensator
