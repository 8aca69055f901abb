// Clocks, simultaneous events, chattering, diagram errors and restart bookkeeping.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_simulator_events {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

class Observed : public Observer {
 public:
  Observed(SignalRef k, SignalRef t) : k_(k), t_(t) {}
  void sample(const Diagram&, const Context& c, SampleKind) override {
    const double k = c.signals[k_.offset];
    const double tk = c.signals[t_.offset];
    // Every recorded tick time must equal k·Ts computed from the integer k.
    if (k >= 0 && tk != k * ts) ++mismatches;
    last_k = k;
    last_t = tk;
    ++samples;
  }
  double ts = 0;
  double last_k = -1, last_t = -1;
  long mismatches = 0, samples = 0;

 private:
  SignalRef k_, t_;
};

TEST(Clock, TickTimesExactAfterAMillionTicks) {
  const double ts = 1e-5;  // not representable in binary: accumulation would drift
  Diagram dg;
  dg.add(std::make_shared<TickCounter>("clk", ts));
  dg.finalize();
  Observed obs(dg.signal("clk", "k"), dg.signal("clk", "t"));
  obs.ts = ts;
  SolverOptions opt;
  auto res = simulate(dg, dg.make_context(), 1e6 * ts, 1e6 * ts / 100, opt, &obs);
  EXPECT_EQ(obs.mismatches, 0);
  EXPECT_EQ(obs.last_k, 1e6);
  EXPECT_EQ(obs.last_t, 1e6 * ts);
  EXPECT_EQ(res.stats.clock_ticks, 1000001);  // ticks 0 … 10^6, the last one at t_end
  EXPECT_EQ(res.stats.restarts, 0);           // ticks that change nothing continuous: no restart
  // What accumulation would have given instead: not the same instant.
  double acc = 0;
  for (int k = 0; k < 1000000; ++k) acc += ts;
  EXPECT_NE(acc, 1e6 * ts);
}

TEST(Clock, TickOnGridPointGivesSingleSample) {
  Diagram dg;
  dg.add(std::make_shared<TickCounter>("clk", 5e-5));
  dg.finalize();
  Recorder rec(dg.signal("clk", "k"));
  simulate(dg, dg.make_context(), 1e-3, 1e-5, SolverOptions{}, &rec);
  ASSERT_EQ(rec.t.size(), 101u);  // grid 0, 10 µs, …, 1 ms, ticks add none
  for (std::size_t i = 1; i < rec.t.size(); ++i) EXPECT_GT(rec.t[i], rec.t[i - 1]);
  // Samples on tick instants show the value after the tick (right-continuous).
  EXPECT_EQ(rec.v[5], 1.0);
  EXPECT_EQ(rec.v[4], 0.0);
  EXPECT_EQ(rec.v[100], 20.0);
}

TEST(Events, SimultaneousCrossingsAppliedInEvaluationOrderAtOneInstant) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.0));
  dg.add(std::make_shared<Lag>("lag", 1e-3));
  dg.add(std::make_shared<Threshold>("b_second", 0.5));
  dg.add(std::make_shared<Threshold>("a_first", 0.5));
  dg.connect("src", "y", "lag", "u");
  dg.connect("lag", "y", "b_second", "u");
  dg.connect("lag", "y", "a_first", "u");
  dg.finalize();
  Recorder rec(dg.signal("a_first", "y"));
  for (const SolverMethod m : {SolverMethod::cvode, SolverMethod::odeint}) {
    SolverOptions opt;
    opt.method = m;
    opt.rtol = 1e-11;
    opt.atol_scale = 1e-12;
    rec = Recorder(dg.signal("a_first", "y"));
    auto res = simulate(dg, dg.make_context(), 2e-3, 1e-4, opt, &rec);
    ASSERT_EQ(rec.event_t.size(), 2u) << m;
    EXPECT_EQ(rec.event_t[0], rec.event_t[1]) << m;
    // Evaluation order is insertion order among independent blocks: b_second (index 2) first.
    EXPECT_EQ(rec.event_block[0], 2) << m;
    EXPECT_EQ(rec.event_block[1], 3) << m;
    EXPECT_EQ(res.stats.restarts, 1) << m;  // one instant, one restart
    EXPECT_NEAR(rec.event_t[0], 1e-3 * std::log(2.0), 1e-9) << m;
    // One before/after pair for the instant, not one per guard.
    EXPECT_EQ(rec.event_samples.size(), 2u) << m;
  }
}

TEST(Events, BouncingBallImpactTimesMatchTheAnalyticOracle) {
  const double h0 = 1.0, e = 0.8, g = 9.81;
  Diagram dg;
  dg.add(std::make_shared<BouncingBall>("ball", h0, e, g));
  dg.finalize();
  for (const SolverMethod m : {SolverMethod::cvode, SolverMethod::odeint}) {
    SolverOptions opt;
    opt.method = m;
    opt.rtol = 1e-12;
    opt.atol_scale = 1e-12;
    Recorder rec(dg.signal("ball", "h"));
    auto res = simulate(dg, dg.make_context(), 3.0, 1e-2, opt, &rec);
    const double t1 = std::sqrt(2 * h0 / g), v1 = g * t1;
    double tk = t1;
    ASSERT_GE(rec.event_t.size(), 5u) << m;
    for (std::size_t k = 0; k < 5; ++k) {
      EXPECT_NEAR(rec.event_t[k], tk, 1e-9) << m << " impact " << k;
      tk += 2 * std::pow(e, static_cast<double>(k + 1)) * v1 / g;
    }
    EXPECT_EQ(res.stats.restarts, res.stats.guard_events) << m;  // every reset restarts
  }
}

TEST(Events, ChatteringIsAnErrorNamingGuardTimeAndState) {
  // Impacts accumulate at t∞ ≈ 4.06 s; more than 10 within 0.05 s happens well before.
  Diagram dg;
  dg.add(std::make_shared<BouncingBall>("ball", 1.0, 0.8));
  dg.finalize();
  SolverOptions opt;
  opt.rtol = 1e-12;
  opt.atol_scale = 1e-12;
  opt.chatter_max_events = 10;
  opt.chatter_window = 0.05;
  const std::string msg = error_of([&] { simulate(dg, dg.make_context(), 5.0, 1e-2, opt); });
  EXPECT_NE(msg.find("chattering: 11 guard events within 0.05 s"), std::string::npos) << msg;
  EXPECT_NE(msg.find("ball.impact"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at t = 4.0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("state x = ["), std::string::npos) << msg;
}

TEST(Events, ChatteringLatchPolicyDisablesTheGuardAndFinishes) {
  Diagram dg;
  dg.add(std::make_shared<BouncingBall>("ball", 1.0, 0.8));
  dg.finalize();
  SolverOptions opt;
  opt.rtol = 1e-12;
  opt.atol_scale = 1e-12;
  opt.chatter_max_events = 10;
  opt.chatter_window = 0.05;
  opt.chatter_policy = ChatterPolicy::Latch;
  auto res = simulate(dg, dg.make_context(), 5.0, 1e-2, opt);
  ASSERT_EQ(res.warnings.size(), 1u);
  EXPECT_NE(res.warnings[0].find("latched"), std::string::npos);
  EXPECT_DOUBLE_EQ(res.final_context.t, 5.0);
  EXPECT_LT(res.final_context.x[0], 0.0);  // with the impact guard off the ball falls through
}

TEST(Diagram, UnconnectedPortIsNamed) {
  Diagram dg;
  dg.add(std::make_shared<Lag>("plant", 1.0));
  const std::string msg = error_of([&] { dg.finalize(); });
  EXPECT_NE(msg.find("unconnected input port(s): plant.u"), std::string::npos) << msg;
}

TEST(Diagram, AlgebraicLoopNamesItsBlocks) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("source", 1.0));
  dg.add(std::make_shared<Gain>("g1", 2.0));
  dg.add(std::make_shared<Gain>("g2", 3.0));
  dg.connect("g2", "y", "g1", "u");
  dg.connect("g1", "y", "g2", "u");
  const std::string msg = error_of([&] { dg.finalize(); });
  EXPECT_NE(msg.find("algebraic loop"), std::string::npos) << msg;
  EXPECT_NE(msg.find("g1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("g2"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("source"), std::string::npos) << msg;
}

TEST(Diagram, LoopThroughAStatefulBlockIsFine) {
  Diagram dg;
  dg.add(std::make_shared<Gain>("k", -1.0));
  dg.add(std::make_shared<Lag>("lag", 1e-3));
  dg.connect("lag", "y", "k", "u");
  dg.connect("k", "y", "lag", "u");
  EXPECT_NO_THROW(dg.finalize());
}

TEST(Diagram, WidthMismatchAndUnknownPortsAreErrors) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("c", 1.0));
  dg.add(std::make_shared<Lag>("lag", 1.0));
  EXPECT_NE(error_of([&] { dg.connect("c", "nope", "lag", "u"); }).find("has no output port 'nope'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { dg.connect("c", "y", "ghost", "u"); }).find("no block named 'ghost'"),
            std::string::npos);
}

TEST(Solver, CvodeAndOdeintAgreeOnAHybridRun) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.0));
  dg.add(std::make_shared<Lag>("lag", 1e-3));
  dg.add(std::make_shared<Threshold>("th", 0.3));
  dg.add(std::make_shared<Lag>("lag2", 5e-4));
  dg.connect("src", "y", "lag", "u");
  dg.connect("lag", "y", "th", "u");
  dg.connect("th", "y", "lag2", "u");
  dg.finalize();
  SolverOptions a, b;
  a.rtol = b.rtol = 1e-11;
  a.atol_scale = b.atol_scale = 1e-13;
  b.method = SolverMethod::odeint;
  Recorder ra(dg.signal("lag2", "y")), rb(dg.signal("lag2", "y"));
  simulate(dg, dg.make_context(), 4e-3, 1e-4, a, &ra);
  simulate(dg, dg.make_context(), 4e-3, 1e-4, b, &rb);
  ASSERT_EQ(ra.t.size(), rb.t.size());
  for (std::size_t i = 0; i < ra.t.size(); ++i) {
    EXPECT_NEAR(ra.t[i], rb.t[i], 1e-12);
    EXPECT_NEAR(ra.v[i], rb.v[i], 1e-8);
  }
}

TEST(Solver, StatisticsAreSummedAcrossRestarts) {
  // Ten thresholds crossed one after another: ten restarts; the step count over the
  // run must exceed any single segment's, so it cannot be just the last segment's.
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.0));
  dg.add(std::make_shared<Lag>("lag", 1e-3));
  dg.connect("src", "y", "lag", "u");
  for (int i = 0; i < 10; ++i) {
    const std::string n = "th" + std::to_string(i);
    dg.add(std::make_shared<Threshold>(n, 0.05 + 0.09 * i));
    dg.connect("lag", "y", n, "u");
  }
  dg.finalize();
  SolverOptions opt;
  auto all = simulate(dg, dg.make_context(), 5e-3, 1e-4, opt);
  EXPECT_EQ(all.stats.restarts, 10);
  EXPECT_EQ(all.stats.guard_events, 10);
  Diagram single;
  single.add(std::make_shared<Constant>("src", 1.0));
  single.add(std::make_shared<Lag>("lag", 1e-3));
  single.connect("src", "y", "lag", "u");
  single.finalize();
  auto one = simulate(single, single.make_context(), 5e-3, 1e-4, opt);
  EXPECT_GT(all.stats.steps, one.stats.steps);
  EXPECT_GT(all.stats.rhs_evals, one.stats.rhs_evals);
}

}  // namespace

namespace {

/// Holds its input at every tick (a sampler), to check what a tick reads.
class Sampler : public pztsim::Block {
 public:
  Sampler(std::string n, double ts) : Block(std::move(n)) {
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
    declare_discrete({"held", "", 0.0});
    declare_sample_period(ts);
  }
  std::string kind() const override { return "test_sampler"; }
  bool direct_feedthrough(int) const override { return false; }
  void outputs(double, pztsim::ConstVec, pztsim::ConstVec d, const pztsim::Inputs&, pztsim::MutVec y) const override {
    y[0] = d[0];
  }
  pztsim::EventEffect on_tick(std::int64_t, double, pztsim::MutVec, pztsim::MutVec d, const pztsim::Inputs& u) const override {
    d[0] = u.scalar(0);
    return {true, false};
  }
};

// A tick reads the continuous signals at its own instant, not the last evaluated ones:
// the sampler's value after tick k is the lag's exact output 1 − e^{−kTs/τ}.
TEST(Clock, TickReadsTheSignalsAtItsInstant) {
  for (double grid : {1e-4, 3e-5, 1e-3}) {
    Diagram dg;
    dg.add(std::make_shared<Constant>("src", 1.0));
    dg.add(std::make_shared<Lag>("lag", 1e-3));
    dg.add(std::make_shared<Sampler>("s", 1e-4));
    dg.connect("src", "y", "lag", "u");
    dg.connect("lag", "y", "s", "u");
    dg.finalize();
    SolverOptions opt;
    opt.rtol = 1e-11;
    opt.atol_scale = 1e-12;
    Recorder rec(dg.signal("s", "y"));
    simulate(dg, dg.make_context(), 2e-3, grid, opt, &rec);
    for (std::size_t i = 0; i < rec.t.size(); ++i) {
      const double k = std::floor(rec.t[i] / 1e-4 + 1e-9);
      EXPECT_NEAR(rec.v[i], 1.0 - std::exp(-k * 1e-4 / 1e-3), 1e-9) << "grid " << grid << " t = " << rec.t[i];
    }
  }
}

}  // namespace

namespace {

/// y = ū + a·t with an upper limit at ū: the input starts exactly on the limit.
class RampFrom : public pztsim::Block {
 public:
  RampFrom(std::string n, double start, double slope) : Block(std::move(n)), c_(start), a_(slope) {
    declare_output({"y", 1, ""});
  }
  std::string kind() const override { return "test_ramp_from"; }
  void outputs(double t, pztsim::ConstVec, pztsim::ConstVec, const pztsim::Inputs&, pztsim::MutVec y) const override {
    y[0] = c_ + a_ * t;
  }

 private:
  double c_, a_;
};

/// Output min(u, 1) through a mode: linear (0) or clipped (1), guard u − 1 watched
/// rising in linear mode and 1 − u rising in clipped mode.
class UpperLimit : public pztsim::Block {
 public:
  explicit UpperLimit(std::string n) : Block(std::move(n)) {
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
    declare_discrete({"clipped", "", 0.0});
    declare_guard({"edge", pztsim::Direction::Rising});
  }
  std::string kind() const override { return "test_upper_limit"; }
  void outputs(double, pztsim::ConstVec, pztsim::ConstVec d, const pztsim::Inputs& u, pztsim::MutVec y) const override {
    y[0] = d[0] > 0.5 ? 1.0 : u.scalar(0);
  }
  void guard_values(double, pztsim::ConstVec, pztsim::ConstVec d, const pztsim::Inputs& u, pztsim::MutVec g) const override {
    g[0] = d[0] > 0.5 ? 1.0 - u.scalar(0) : u.scalar(0) - 1.0;
  }
  pztsim::EventEffect on_guard(int, int, double, pztsim::MutVec, pztsim::MutVec d, const pztsim::Inputs&) const override {
    d[0] = d[0] > 0.5 ? 0.0 : 1.0;
    return {true, false};
  }
};

// An input that starts exactly on a limit and moves outward: the crossing happens at
// the start instant, where no root finder can see it. The simulator applies it there.
TEST(Events, GuardLeavingZeroAtARestartIsAnEventThere) {
  for (const SolverMethod m : {SolverMethod::cvode, SolverMethod::odeint}) {
    for (double slope : {100.0, -100.0}) {
      Diagram dg;
      dg.add(std::make_shared<RampFrom>("u", 1.0, slope));
      dg.add(std::make_shared<UpperLimit>("lim"));
      dg.add(std::make_shared<Lag>("lag", 1e-3));  // something to integrate
      dg.connect("u", "y", "lim", "u");
      dg.connect("lim", "y", "lag", "u");
      dg.finalize();
      SolverOptions opt;
      opt.method = m;
      Recorder rec(dg.signal("lim", "y"));
      auto res = simulate(dg, dg.make_context(), 5e-3, 1e-3, opt, &rec);
      const double expect = slope > 0 ? 1.0 : 1.0 + slope * 5e-3;
      EXPECT_DOUBLE_EQ(rec.v.back(), expect) << m << " slope " << slope;
      EXPECT_EQ(res.stats.guard_events, slope > 0 ? 1 : 0) << m;
      if (slope > 0) {
        ASSERT_EQ(rec.event_t.size(), 1u);
        EXPECT_EQ(rec.event_t[0], 0.0);
      }
    }
  }
}

}  // namespace

}  // namespace test_simulator_events
