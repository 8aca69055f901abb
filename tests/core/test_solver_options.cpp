// SolverOptions::validate(): each option against its rule, the message naming the
// option, the value and the rule, and simulate() refusing options that fail it
// before it touches the diagram or an integrator.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_solver_options {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The message of validate() for the defaults changed by `change`; "" when valid.
std::string problem(const std::function<void(SolverOptions&)>& change) {
  SolverOptions o;
  change(o);
  std::string why = "(untouched)";
  if (o.validate(&why)) return "";
  return why;
}

TEST(SolverOptions, DefaultsAndEdgeValuesAreValid) {
  EXPECT_TRUE(SolverOptions{}.validate());
  EXPECT_EQ(problem([](SolverOptions& o) { o.max_step = 0; }), "");  // 0: no limit
  EXPECT_EQ(problem([](SolverOptions& o) { o.max_steps = 1; }), "");
  EXPECT_EQ(problem([](SolverOptions& o) { o.chatter_max_events = 1; }), "");
  EXPECT_EQ(problem([](SolverOptions& o) { o.method = SolverMethod::odeint; }), "");
  EXPECT_EQ(problem([](SolverOptions& o) { o.chatter_policy = ChatterPolicy::Latch; }), "");
  EXPECT_EQ(problem([](SolverOptions& o) { o.rtol = 1e-300; }), "");
  // A valid options object leaves the message alone.
  std::string untouched = "x";
  EXPECT_TRUE(SolverOptions{}.validate(&untouched));
  EXPECT_EQ(untouched, "x");
}

TEST(SolverOptions, EachRuleNamesTheOptionTheValueAndTheRule) {
  EXPECT_EQ(problem([](SolverOptions& o) { o.rtol = 0; }),
            "SolverOptions: parameter rtol = 0 violates rtol > 0 (finite)");
  EXPECT_EQ(problem([](SolverOptions& o) { o.rtol = -1e-6; }),
            "SolverOptions: parameter rtol = -1e-06 violates rtol > 0 (finite)");
  EXPECT_EQ(problem([](SolverOptions& o) { o.rtol = kNaN; }),
            "SolverOptions: parameter rtol = nan violates rtol > 0 (finite)");
  EXPECT_EQ(problem([](SolverOptions& o) { o.rtol = kInf; }),
            "SolverOptions: parameter rtol = inf violates rtol > 0 (finite)");
  EXPECT_EQ(problem([](SolverOptions& o) { o.atol_scale = 0; }),
            "SolverOptions: parameter atol_scale = 0 violates atol_scale > 0 (finite)");
  EXPECT_EQ(problem([](SolverOptions& o) { o.max_step = -1; }),
            "SolverOptions: parameter max_step = -1 violates max_step >= 0 (finite; 0: no limit)");
  EXPECT_EQ(problem([](SolverOptions& o) { o.max_step = kNaN; }),
            "SolverOptions: parameter max_step = nan violates max_step >= 0 (finite; 0: no limit)");
  EXPECT_EQ(problem([](SolverOptions& o) { o.max_steps = 0; }),
            "SolverOptions: parameter max_steps = 0 violates max_steps >= 1");
  EXPECT_EQ(problem([](SolverOptions& o) { o.chatter_max_events = -3; }),
            "SolverOptions: parameter chatter_max_events = -3 violates chatter_max_events >= 1");
  EXPECT_EQ(problem([](SolverOptions& o) { o.chatter_window = 0; }),
            "SolverOptions: parameter chatter_window = 0 violates chatter_window > 0 (finite)");
  EXPECT_EQ(problem([](SolverOptions& o) { o.method = static_cast<SolverMethod>(7); }),
            "SolverOptions: parameter method = 7 violates method is SolverMethod::cvode, SolverMethod::odeint or "
            "SolverMethod::exact");
  EXPECT_EQ(problem([](SolverOptions& o) { o.chatter_policy = static_cast<ChatterPolicy>(5); }),
            "SolverOptions: parameter chatter_policy = 5 violates chatter_policy is ChatterPolicy::Error or "
            "ChatterPolicy::Latch");
  // The first broken rule, in member order, is the one reported.
  EXPECT_EQ(problem([](SolverOptions& o) {
              o.chatter_window = -1;
              o.rtol = -1;
            }),
            "SolverOptions: parameter rtol = -1 violates rtol > 0 (finite)");
  EXPECT_FALSE([] {
    SolverOptions o;
    o.max_steps = 0;
    return o.validate(nullptr);
  }());
}

TEST(SolverOptions, SimulateRefusesInvalidOptionsWithTheSameMessage) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.0));
  dg.add(std::make_shared<Lag>("lag", 1e-3));
  dg.connect("src", "y", "lag", "u");
  dg.finalize();
  for (const SolverMethod m : {SolverMethod::cvode, SolverMethod::odeint}) {
    SolverOptions o;
    o.method = m;
    o.chatter_window = -1e-6;
    try {
      simulate(dg, dg.make_context(), 1e-3, 1e-4, o);
      ADD_FAILURE() << m << ": simulate accepted chatter_window < 0";
    } catch (const SimulationError& e) {
      EXPECT_EQ(std::string(e.what()),
                "simulate: SolverOptions: parameter chatter_window = -1e-06 violates chatter_window > 0 "
                "(finite)")
          << m;
      EXPECT_EQ(e.reason(), FailureReason::internal) << m;
    }
    o.chatter_window = 1e-6;
    EXPECT_NO_THROW(simulate(dg, dg.make_context(), 1e-3, 1e-4, o)) << m;
  }
}

TEST(SolverOptions, MethodNamesRoundTripThroughTheirTable) {
  for (const SolverMethod m : kSolverMethodNames.values) {
    EXPECT_EQ(kSolverMethodNames.find(kSolverMethodNames.name(m)), m);
    std::ostringstream os;
    os << m;
    EXPECT_EQ(os.str(), kSolverMethodNames.name(m));
  }
  EXPECT_EQ(kSolverMethodNames.name(SolverMethod::cvode), "cvode");
  EXPECT_EQ(kSolverMethodNames.name(SolverMethod::odeint), "odeint");
  EXPECT_FALSE(kSolverMethodNames.find("rk4").has_value());
  EXPECT_EQ(kChatterPolicyNames.find("latch"), ChatterPolicy::Latch);
  EXPECT_EQ(kChatterPolicyNames.name(ChatterPolicy::Error), "error");
}

}  // namespace

}  // namespace test_solver_options
