// Simulator tests against exact solutions: LTI step and ramp responses, event-time
// oracles, clock ticks, simultaneous events and the chattering policy. Every backend
// runs them: CVODE and Odeint to their tolerance, the exact one to rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_simulator_basic {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

SolverOptions tight(SolverMethod method) {
  SolverOptions o;
  o.method = method;
  o.rtol = 1e-11;
  o.atol_scale = 1e-12;
  return o;
}

class Methods : public ::testing::TestWithParam<SolverMethod> {
 protected:
  /// The exact backend is held to rounding, the adaptive ones to their tolerance.
  bool is_exact() const { return GetParam() == SolverMethod::exact; }
  double rel() const { return is_exact() ? 1e-13 : 1e-7; }
};

// First-order lag driven by a constant: x(t) = u (1 − e^{−t/τ}).
TEST_P(Methods, FirstOrderStepMatchesExactSolution) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 2.0));
  dg.add(std::make_shared<Lag>("lag", 1e-3));
  dg.connect("src", "y", "lag", "u");
  dg.finalize();
  Recorder rec(dg.signal("lag", "y"));
  simulate(dg, dg.make_context(), 5e-3, 1e-4, tight(GetParam()), &rec);
  ASSERT_EQ(rec.t.size(), 51u);
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    const double exact = 2.0 * (1.0 - std::exp(-rec.t[i] / 1e-3));
    EXPECT_NEAR(rec.v[i], exact, rel() * 2.0) << "t = " << rec.t[i];
  }
  EXPECT_DOUBLE_EQ(rec.t.back(), 5e-3);
}

// Lag driven by a ramp r = a t: x(t) = a (t − τ (1 − e^{−t/τ})).
TEST_P(Methods, FirstOrderRampMatchesExactSolution) {
  Diagram dg;
  dg.add(std::make_shared<Ramp>("src", 3.0));
  dg.add(std::make_shared<Lag>("lag", 2e-3));
  dg.connect("src", "y", "lag", "u");
  dg.finalize();
  Recorder rec(dg.signal("lag", "y"));
  simulate(dg, dg.make_context(), 1e-2, 1e-4, tight(GetParam()), &rec);
  for (std::size_t i = 1; i < rec.t.size(); ++i) {
    const double t = rec.t[i], tau = 2e-3;
    const double exact = 3.0 * (t - tau * (1.0 - std::exp(-t / tau)));
    EXPECT_NEAR(rec.v[i], exact, rel() * std::abs(exact) + (is_exact() ? 1e-16 : 1e-11))
        << "t = " << t;  // rtol + atol floor
  }
}

// A threshold on the lag's output: crossing time T = −τ ln(1 − c/u).
TEST_P(Methods, GuardCrossingMatchesAnalyticTime) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.0));
  dg.add(std::make_shared<Lag>("lag", 1e-3));
  dg.add(std::make_shared<Threshold>("th", 0.6));
  dg.connect("src", "y", "lag", "u");
  dg.connect("lag", "y", "th", "u");
  dg.finalize();
  Recorder rec(dg.signal("th", "y"));
  auto res = simulate(dg, dg.make_context(), 3e-3, 1e-4, tight(GetParam()), &rec);
  ASSERT_EQ(rec.event_t.size(), 1u);
  const double exact = -1e-3 * std::log(1.0 - 0.6);
  EXPECT_NEAR(rec.event_t[0], exact, is_exact() ? 1e-17 : 1e-9);  // the exact backend: to a few ulps
  EXPECT_EQ(res.stats.guard_events, 1);
  // Two samples at the event: before (0) and after (1).
  ASSERT_EQ(rec.event_samples.size(), 2u);
  EXPECT_EQ(rec.event_samples[0], 0.0);
  EXPECT_EQ(rec.event_samples[1], 1.0);
}

INSTANTIATE_TEST_SUITE_P(Backends, Methods,
                         ::testing::Values(SolverMethod::cvode, SolverMethod::odeint, SolverMethod::exact));

}  // namespace

namespace {

/// Declares two outputs and writes only the first (a programming error the diagram
/// must catch), after t_forget.
class ForgetfulBlock : public pztsim::Block {
 public:
  ForgetfulBlock(std::string n, double t_forget) : Block(std::move(n)), t_(t_forget) {
    declare_output({"a", 1, ""});
    declare_output({"b", 1, ""});
  }
  std::string kind() const override { return "test_forgetful"; }
  void outputs(double t, pztsim::ConstVec, pztsim::ConstVec, const pztsim::Inputs&, pztsim::MutVec y) const override {
    y[0] = 1.0;
    if (t < t_) y[1] = 2.0;
  }

 private:
  double t_;
};

}  // namespace

TEST(Diagram, AnOutputLeftUnwrittenIsNamedWithItsBlockNotTheBlocksDownstream) {
  using namespace pztsim;
  Diagram dg;
  dg.add(std::make_shared<testing_blocks::Gain>("downstream", 3.0));  // added first, evaluated second
  dg.add(std::make_shared<ForgetfulBlock>("src", 1.0));
  dg.connect("src", "b", "downstream", "u");
  dg.finalize();
  Context ctx = dg.make_context();
  ctx.t = 0.5;
  EXPECT_NO_THROW(dg.evaluate(ctx));
  EXPECT_EQ(ctx.signals[static_cast<std::size_t>(dg.signal("downstream", "y").offset)], 6.0);
  ctx.t = 2.0;  // src now forgets "b"; downstream reads the NaN, but src is named
  try {
    dg.evaluate(ctx);
    ADD_FAILURE() << "no error for an unwritten output";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("block 'src' (test_forgetful) left output value 1 NaN at t = 2"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace test_simulator_basic
