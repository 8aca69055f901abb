// Saturation and reference blocks against analytic event times, exact clipped time
// and the documented mode conventions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "models/reference.hpp"
#include "models/saturation.hpp"
#include "tests/core/test_blocks.hpp"
#include "tests/models/model_test_util.hpp"

namespace test_saturation_reference {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

using pztsim::testing_util::expect_message;

SolverOptions tight(SolverMethod method) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-10;
  return o;
}

/// y = a sin(ω t).
class Sine : public Block {
 public:
  Sine(std::string n, double a, double w) : Block(std::move(n)), a_(a), w_(w) { declare_output({"y", 1, "m"}); }
  std::string kind() const override { return "test_sine"; }
  void outputs(double t, ConstVec, ConstVec, const Inputs&, MutVec y) const override { y[0] = a_ * std::sin(w_ * t); }

 private:
  double a_, w_;
};

/// ẋ = u: integrates a piecewise-constant signal exactly between events.
class Integrator : public Block {
 public:
  Integrator(std::string n, double typical) : Block(std::move(n)) {
    declare_state({"x", "", typical, 0.0});
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
  }
  std::string kind() const override { return "test_integrator"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  void outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const override { y[0] = x[0]; }
  void derivatives(double, ConstVec, ConstVec, const Inputs& u, MutVec dx) const override { dx[0] = u.scalar(0); }
};

/// Sampled: outputs values[k] from tick k on (the last value after the list ends).
class HeldSequence : public Block {
 public:
  HeldSequence(std::string n, double ts, std::vector<double> v) : Block(std::move(n)), v_(std::move(v)) {
    declare_sample_period(ts);
    declare_discrete({"value", "", 0.0});
    declare_output({"y", 1, "m"});
  }
  std::string kind() const override { return "test_held_sequence"; }
  bool affine_between_events() const override { return true; }
  void outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const override { y[0] = d[0]; }
  EventEffect on_tick(std::int64_t k, double, MutVec, MutVec d, const Inputs&) const override {
    const double next = v_[std::min<std::size_t>(static_cast<std::size_t>(k), v_.size() - 1)];
    const bool changed = next != d[0];
    d[0] = next;
    return {changed, false};
  }

 private:
  std::vector<double> v_;
};

/// Sampled: holds its input as read at each tick.
class Sampler : public Block {
 public:
  Sampler(std::string n, double ts) : Block(std::move(n)) {
    declare_sample_period(ts);
    declare_discrete({"held", "", 0.0});
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
  }
  std::string kind() const override { return "test_sampler"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  void outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const override { y[0] = d[0]; }
  EventEffect on_tick(std::int64_t, double, MutVec, MutVec d, const Inputs& u) const override {
    const bool changed = d[0] != u.scalar(0);
    d[0] = u.scalar(0);
    return {changed, false};
  }
};

struct Event {
  double t;
  int block, guard, direction;
};

class Trace : public Observer {
 public:
  void sample(const Diagram&, const Context& c, SampleKind k) override {
    if (k == SampleKind::EventBefore) return;
    if (k == SampleKind::EventAfter) {
      after_t.push_back(c.t);
      after_sig.push_back(c.signals);
      return;
    }
    t.push_back(c.t);
    sig.push_back(c.signals);
    d.push_back(c.d);
  }
  /// The signals at instant t: the grid sample there, or the "after" sample of an
  /// event at that instant (which replaces the grid sample, core/simulator.hpp).
  const std::vector<double>* at(double when) const {
    for (std::size_t i = 0; i < after_t.size(); ++i)
      if (same_instant(after_t[i], when)) return &after_sig[i];
    for (std::size_t i = 0; i < t.size(); ++i)
      if (same_instant(t[i], when)) return &sig[i];
    return nullptr;
  }
  std::vector<double> after_t;
  std::vector<std::vector<double>> after_sig;
  void guard_event(const Diagram&, const Context& c, int b, int g, int dir) override {
    events.push_back({c.t, b, g, dir});
  }
  std::vector<double> t;
  std::vector<std::vector<double>> sig, d;
  std::vector<Event> events;
};

class HybridModels : public ::testing::TestWithParam<SolverMethod> {};

// A sine of amplitude A > ū: crossings at asin(ū/A)/ω and its mirror images, each
// located once (no re-triggering), the clipped time exact, the output the clipped sine.
TEST_P(HybridModels, SineThroughSaturationCrossesAtAnalyticTimes) {
  const double ubar = 12.5e-6, A = 1.7 * ubar, w = 2 * std::numbers::pi * 1000, T = 2 * std::numbers::pi / w;
  const double t_end = 2.3 * T;
  Diagram dg;
  dg.add(std::make_shared<Sine>("src", A, w));
  dg.add(std::make_shared<Saturation>("sat", ubar));
  dg.add(std::make_shared<Integrator>("clip_time", 1e-3));
  dg.connect("src", "y", "sat", "u");
  dg.connect("sat", "clipped", "clip_time", "u");
  dg.finalize();
  Trace tr;
  if (GetParam() == SolverMethod::exact) {  // a sine source is not affine between events: refused
    EXPECT_THROW(simulate(dg, dg.make_context(), t_end, T / 40, tight(GetParam()), &tr), SimulationError);
    return;
  }
  const auto res = simulate(dg, dg.make_context(), t_end, T / 40, tight(GetParam()), &tr);

  const double t1 = std::asin(ubar / A) / w;
  std::vector<std::pair<double, int>> expected;  // time, guard
  for (int p = 0; p < 3; ++p) {
    const double t0 = p * T;
    for (auto [t, g] : {std::pair{t0 + t1, 0}, {t0 + T / 2 - t1, 0}, {t0 + T / 2 + t1, 1}, {t0 + T - t1, 1}})
      if (t < t_end) expected.push_back({t, g});
  }
  ASSERT_EQ(tr.events.size(), expected.size());
  EXPECT_EQ(res.stats.guard_events, static_cast<long>(expected.size()));
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(tr.events[i].t, expected[i].first, 1e-9) << "event " << i;
    EXPECT_EQ(tr.events[i].guard, expected[i].second) << "event " << i;
    EXPECT_EQ(tr.events[i].direction, 1);
  }
  // Clipped time: two intervals of T/2 − 2 t1 per period, plus the part of the third.
  double clipped = 0.0;
  for (std::size_t i = 0; i + 1 < expected.size(); i += 2) clipped += expected[i + 1].first - expected[i].first;
  if (expected.size() % 2 == 1) clipped += t_end - expected.back().first;
  const double x_end = res.final_context.x[static_cast<std::size_t>(dg.state_index("clip_time", "x"))];
  EXPECT_NEAR(x_end, clipped, 1e-12);
  EXPECT_NEAR(2 * (T / 2 - 2 * t1) / T, (std::numbers::pi - 2 * std::asin(ubar / A)) / std::numbers::pi, 1e-15);

  const auto y = dg.signal("sat", "y"), c = dg.signal("sat", "clipped");
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const double u = A * std::sin(w * tr.t[i]);
    EXPECT_NEAR(tr.sig[i][y.offset], std::clamp(u, -ubar, ubar), 1e-12 * ubar) << "t = " << tr.t[i];
    EXPECT_EQ(tr.sig[i][c.offset], std::abs(u) > ubar ? 1.0 : 0.0) << "t = " << tr.t[i];
  }
}

// An input that jumps at clock ticks (no crossing to locate): refresh_modes re-selects
// the mode at each tick, including a direct jump from the upper to the lower region
// and a jump onto the boundary ū (linear by the closed-region convention).
TEST_P(HybridModels, InputJumpingAtTickReselectsMode) {
  const double ubar = 12.5e-6, ts = 1e-4;
  const std::vector<double> v{0.5, 3.0, -2.0, 1.0, 2.0, 0.2, -0.5, -3.0, 0.0};
  std::vector<double> u;
  for (double k : v) u.push_back(k * ubar);
  Diagram dg;
  dg.add(std::make_shared<HeldSequence>("src", ts, u));
  dg.add(std::make_shared<Saturation>("sat", ubar));
  dg.add(std::make_shared<Integrator>("clip_time", 1e-3));
  dg.connect("src", "y", "sat", "u");
  dg.connect("sat", "clipped", "clip_time", "u");
  dg.finalize();
  Trace tr;
  const auto res = simulate(dg, dg.make_context(), 9 * ts, ts / 2, tight(GetParam()), &tr);
  EXPECT_EQ(res.stats.guard_events, 0);
  const auto y = dg.signal("sat", "y");
  const auto mode = static_cast<std::size_t>(dg.discrete_index("sat", "mode"));
  ASSERT_EQ(tr.t.size(), 19u);
  for (std::size_t i = 0; i + 1 < tr.t.size(); ++i) {
    const double uk = u[i / 2];
    EXPECT_EQ(tr.sig[i][y.offset], std::clamp(uk, -ubar, ubar)) << "t = " << tr.t[i];
    EXPECT_EQ(tr.d[i][mode], uk > ubar ? 1.0 : (uk < -ubar ? -1.0 : 0.0)) << "t = " << tr.t[i];
  }
  EXPECT_NEAR(res.final_context.x[static_cast<std::size_t>(dg.state_index("clip_time", "x"))], 4 * ts, 1e-15);
}

TEST(Saturation, ModeConventionAndValidation) {
  const double ub = 2.0;
  EXPECT_EQ(Saturation::select_mode(2.0, ub, 0), 0);   // boundary: keep linear
  EXPECT_EQ(Saturation::select_mode(2.0, ub, 1), 1);   // boundary: keep upper
  EXPECT_EQ(Saturation::select_mode(2.0, ub, -1), 0);  // lower no longer holds
  EXPECT_EQ(Saturation::select_mode(2.5, ub, 0), 1);
  EXPECT_EQ(Saturation::select_mode(-2.0, ub, -1), -1);
  EXPECT_EQ(Saturation::select_mode(-2.5, ub, 1), -1);
  EXPECT_EQ(Saturation::select_mode(1.9, ub, 1), 0);
  // Rising always means leaving the current region.
  EXPECT_LT(Saturation::upper_edge(1.0, ub, 0), 0.0);
  EXPECT_LT(Saturation::upper_edge(3.0, ub, 1), 0.0);
  EXPECT_LT(Saturation::lower_edge(-3.0, ub, -1), 0.0);
  EXPECT_LT(Saturation::upper_edge(-3.0, ub, -1), 0.0);
  Saturation s("s", 1e-5);
  EXPECT_EQ(s.kind(), "saturation");
  EXPECT_TRUE(s.direct_feedthrough(0));
  expect_message([] { Saturation("sat9", 0.0); }, {"'sat9'", "u_bar = 0", "u_bar > 0"});
  expect_message([] { Saturation("sat9", -1e-6); }, {"u_bar = -1e-06"});
}

// ---------------------------------------------------------------- reference

TEST_P(HybridModels, StaircaseSwitchesAtItsTimesAndIsRightContinuous) {
  const std::vector<ReferenceStep> st{{0.0, 1e-6}, {1e-3, 3e-6}, {2.5e-3, -1e-6}};
  Diagram dg;
  dg.add(std::make_shared<Reference>("ref", st));
  dg.add(std::make_shared<Integrator>("area", 1e-9));
  dg.connect("ref", "r", "area", "u");
  dg.finalize();
  Trace tr;
  const double t_end = 4e-3;
  const auto res = simulate(dg, dg.make_context(), t_end, 2.5e-4, tight(GetParam()), &tr);
  const auto r = dg.signal("ref", "r");
  ASSERT_FALSE(tr.t.empty());
  EXPECT_EQ(tr.t[0], 0.0);
  EXPECT_EQ(tr.sig[0][r.offset], 1e-6);  // r(0) = step
  ASSERT_EQ(tr.events.size(), 2u);
  EXPECT_NEAR(tr.events[0].t, 1e-3, 1e-15);
  EXPECT_NEAR(tr.events[1].t, 2.5e-3, 1e-15);
  const Reference& ref = static_cast<const Reference&>(dg.block(dg.block_index("ref")));
  for (std::size_t i = 0; i < tr.t.size(); ++i) EXPECT_EQ(tr.sig[i][r.offset], ref.value_at(tr.t[i])) << tr.t[i];
  EXPECT_EQ(ref.value_at(1e-3), 3e-6);
  EXPECT_EQ(ref.value_at(0.999e-3), 1e-6);
  const double area = 1e-6 * 1e-3 + 3e-6 * 1.5e-3 - 1e-6 * (t_end - 2.5e-3);
  EXPECT_NEAR(res.final_context.x[static_cast<std::size_t>(dg.state_index("area", "x"))], area, 1e-12 * 1e-6);
}

// The case reference of a triangle scan: its corners are events at m T_h, the segment
// output counts the boundaries passed, r is the triangle between them, and its integral
// over the scan is the triangles' area L·A·T_l/2 (then r = 0).
TEST_P(HybridModels, CaseReferenceTriangleCornersAreEventsAndItsAreaIsExact) {
  CaseReference::Params p;
  p.shape = CaseReference::Shape::triangle;
  p.amplitude = 4e-6;
  p.rate = 250.0;  // T_l = 4 ms, T_h = 2 ms
  p.count = 2;
  Diagram dg;
  dg.add(std::make_shared<CaseReference>("ref", p));
  dg.add(std::make_shared<Integrator>("area", 1e-9));
  dg.connect("ref", "r", "area", "u");
  dg.finalize();
  Trace tr;
  const auto res = simulate(dg, dg.make_context(), 10e-3, 2.5e-4, tight(GetParam()), &tr);
  ASSERT_EQ(tr.events.size(), 4u);  // the corners at 2, 4, 6 ms and the end at 8 ms
  for (int m = 0; m < 4; ++m) EXPECT_NEAR(tr.events[m].t, (m + 1) * 2e-3, 1e-15);
  const auto r = dg.signal("ref", "r"), seg = dg.signal("ref", "segment");
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const double t = tr.t[i];
    const double tau = std::fmod(t, 4e-3) / 4e-3;  // where in its line
    const double expected = t >= 8e-3 ? 0.0 : 4e-6 * (tau <= 0.5 ? 2 * tau : 2 - 2 * tau);
    EXPECT_NEAR(tr.sig[i][r.offset], expected, 1e-18) << t;
    EXPECT_GE(tr.sig[i][seg.offset], 1.0);
  }
  EXPECT_EQ(tr.sig.back()[seg.offset], 5.0);  // M + 1 after the last line
  // To the integrator's tolerance (rtol 1e-11 on a ramp; the corners are restarts).
  EXPECT_NEAR(res.final_context.x[static_cast<std::size_t>(dg.state_index("area", "x"))], 2 * 4e-6 * 4e-3 / 2,
              1e-9 * 1.6e-8);
}

TEST(Reference, CaseReferenceStaircaseAndSineFollowTheirDefinitions) {
  CaseReference::Params st;
  st.levels = {1e-6, -2e-6};
  st.dwells = {1e-3, 3e-3};
  const CaseReference s("s", st);
  EXPECT_EQ(s.boundaries(), (std::vector<double>{0.0, 1e-3, 4e-3}));
  EXPECT_EQ(s.segment_at(0.0), 1);
  EXPECT_EQ(s.segment_at(1e-3), 2);
  EXPECT_EQ(s.value(1, 0.5e-3), 1e-6);
  EXPECT_EQ(s.value(2, 2e-3), -2e-6);
  EXPECT_EQ(s.value(3, 5e-3), -2e-6);  // held after the last dwell
  CaseReference::Params sn;
  sn.shape = CaseReference::Shape::sine;
  sn.amplitude = 2e-6;
  sn.rate = 100;
  sn.count = 3;
  const CaseReference w("w", sn);
  EXPECT_EQ(w.boundaries(), (std::vector<double>{0.0, 0.03}));
  EXPECT_NEAR(w.value(1, 2.5e-3), 2e-6, 1e-20);  // a quarter period
  EXPECT_EQ(w.value(2, 0.04), 0.0);
  st.dwells = {1e-3, 0.0};
  EXPECT_THROW(CaseReference("bad", st), SimulationError);
  sn.count = 0;
  EXPECT_THROW(CaseReference("bad", sn), SimulationError);
}

// A step written at a decimal time that is a tick "up to rounding" (k·Ts and t_k
// differ by an ulp either way) is seen by that tick, not the next one.
TEST_P(HybridModels, StepAtTickInstantIsSeenByThatTick) {
  // Ts = 1/f and t_k = k/f, both rounded: find a k with k·Ts < t_k and one with k·Ts > t_k.
  struct Case {
    double ts;
    int k;
  };
  std::vector<Case> cases;
  for (int sign : {-1, 1}) {
    bool found = false;
    for (double f : {20000.0, 3000.0}) {
      for (int k = 1; k < 200 && !found; ++k) {
        const double d = k * (1.0 / f) - k / f;
        if ((sign < 0 && d < 0) || (sign > 0 && d > 0)) {
          cases.push_back({1.0 / f, k});
          found = true;
        }
      }
    }
    ASSERT_TRUE(found) << "sign " << sign;
  }
  for (const auto [ts, k] : cases) {
    const double tk = k / (1.0 / ts);
    Diagram dg;
    dg.add(std::make_shared<Reference>("ref", std::vector<ReferenceStep>{{tk, 5e-6}}));
    dg.add(std::make_shared<Sampler>("smp", ts));
    dg.add(std::make_shared<Integrator>("dummy", 1.0));
    dg.connect("ref", "r", "smp", "u");
    dg.connect("smp", "y", "dummy", "u");
    dg.finalize();
    Trace tr;
    simulate(dg, dg.make_context(), (k + 2) * ts, ts, tight(GetParam()), &tr);
    const auto y = dg.signal("smp", "y");
    const auto* before = tr.at((k - 1) * ts);
    const auto* at = tr.at(k * ts);
    ASSERT_TRUE(before && at) << "k = " << k;
    EXPECT_EQ((*before)[y.offset], 0.0) << "k = " << k;
    EXPECT_EQ((*at)[y.offset], 5e-6) << "k = " << k << ", k*Ts - t_k = " << k * ts - tk;
    ASSERT_EQ(tr.events.size(), 1u);
    EXPECT_NEAR(tr.events[0].t, tk, 1e-14 * tk);
  }
}

TEST(Reference, StepHelperAndValidation) {
  auto r = Reference::step("ref", 5e-7);
  EXPECT_EQ(r->kind(), "step_reference");
  EXPECT_EQ(r->discrete_states()[0].initial, 1.0);
  EXPECT_EQ(r->value_at(0.0), 5e-7);
  auto late = Reference::step("late", 5e-7, 1e-3);
  EXPECT_EQ(late->value_at(0.0), 0.0);
  EXPECT_EQ(late->discrete_states()[0].initial, 0.0);
  expect_message([] { Reference("r1", {{1e-3, 1.0}, {1e-3, 2.0}}); }, {"'r1'", "step 2", "strictly after"});
  expect_message([] { Reference("r2", {{-1.0, 1.0}}); }, {"'r2'", "step 1", ">= 0"});
  expect_message([] { Reference("r3", {}); }, {"at least one step"});
}

INSTANTIATE_TEST_SUITE_P(Backends, HybridModels,
                         ::testing::Values(SolverMethod::cvode, SolverMethod::odeint, SolverMethod::exact));

}  // namespace

}  // namespace test_saturation_reference
