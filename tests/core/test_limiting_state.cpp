// A solver that cannot meet its tolerances names the state that limits its step.
//
// The construction decides which state that is, independently of the code: three
// states with identical dynamics (the same ODE, the same initial value), so every
// integrator computes the same local error estimate e for each, differ only in their
// typical magnitudes, hence in their absolute tolerances atol_i = atol_scale ×
// typical_i. With rtol |x_i| far below every atol_i, each state's weighted error is
// e / atol_i, so the state with the smallest atol must be the one named, wherever it
// stands in the vector.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "core/block.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"

namespace test_limiting_state {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

/// States a, b, c (unit m), each ẋ = A ω cos(ω t), x(0) = 0: x = A sin(ω t).
class Triplet : public Block {
 public:
  Triplet(std::string name, std::vector<double> typical, double amplitude, double omega)
      : Block(std::move(name)), amplitude_(amplitude), omega_(omega) {
    const char* names[] = {"a", "b", "c"};
    for (std::size_t i = 0; i < 3; ++i) declare_state({names[i], "m", typical[i], 0.0});
    declare_output({"y", 1, "m"});
  }
  std::string kind() const override { return "test_triplet"; }
  void outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const override { y[0] = x[0]; }
  void derivatives(double t, ConstVec, ConstVec, const Inputs&, MutVec dx) const override {
    for (int i = 0; i < 3; ++i) dx[i] = amplitude_ * omega_ * std::cos(omega_ * t);
  }

 private:
  double amplitude_, omega_;
};

/// ẋ = 0 for three states held at 1 m.
class Held : public Block {
 public:
  Held(std::string name, std::vector<double> typical) : Block(std::move(name)) {
    const char* names[] = {"p", "q", "r"};
    for (std::size_t i = 0; i < 3; ++i) declare_state({names[i], "m", typical[i], 1.0});
  }
  std::string kind() const override { return "test_held"; }
  void outputs(double, ConstVec, ConstVec, const Inputs&, MutVec) const override {}
  void derivatives(double, ConstVec, ConstVec, const Inputs&, MutVec dx) const override {
    for (int i = 0; i < 3; ++i) dx[i] = 0.0;
  }
};

struct Failure {
  FailureReason reason;
  std::string message;
};

/// Runs the diagram and returns the SimulationError it must end with.
Failure failure_of(const Diagram& dg, const SolverOptions& opt, double t_end) {
  try {
    simulate(dg, dg.make_context(), t_end, t_end, opt);
  } catch (const SimulationError& e) {
    return {e.reason(), e.what()};
  }
  ADD_FAILURE() << "the simulation did not fail";
  return {FailureReason::internal, ""};
}

struct Case {
  SolverMethod method;
  int tight;  ///< index of the state with the small typical magnitude
};

class TightestState : public ::testing::TestWithParam<Case> {};

// 1000 periods of the sine in one output interval of at most 40 steps: the step
// budget runs out (too_many_steps), and the state with the tightest atol is named,
// with its atol = atol_scale × typical.
TEST_P(TightestState, TooManyStepsNamesTheStateWithTheSmallestAtol) {
  const Case c = GetParam();
  std::vector<double> typical = {1.0, 1.0, 1.0};
  typical[static_cast<std::size_t>(c.tight)] = 1e-6;
  Diagram dg;
  dg.add(std::make_shared<Triplet>("osc", typical, 1e-3, 2 * std::numbers::pi * 1000.0));
  dg.finalize();
  SolverOptions opt;
  opt.method = c.method;
  opt.rtol = 1e-12;  // rtol |x| ≤ 1e-15 m, below every atol (1e-6 m and 1e-12 m)
  opt.atol_scale = 1e-6;
  opt.max_steps = 40;
  const Failure f = failure_of(dg, opt, 1.0);
  EXPECT_EQ(f.reason, FailureReason::too_many_steps) << f.message;
  const std::string name = std::string(1, "abc"[c.tight]);
  const std::string expected =
      "the step is limited by state 'osc." + name + "' (x[" + std::to_string(c.tight) + "]) = ";
  EXPECT_NE(f.message.find(expected), std::string::npos) << f.message;
  // atol_scale × typical = 1e-6 × 1e-6 m.
  EXPECT_NE(f.message.find(", atol = 1e-12 m ("), std::string::npos) << f.message;
}

INSTANTIATE_TEST_SUITE_P(Drills, TightestState,
                         ::testing::Values(Case{SolverMethod::cvode, 0}, Case{SolverMethod::cvode, 1},
                                           Case{SolverMethod::cvode, 2}, Case{SolverMethod::odeint, 0},
                                           Case{SolverMethod::odeint, 1}, Case{SolverMethod::odeint, 2}),
                         [](const auto& p) {
                           return std::string(kSolverMethodNames.name(p.param.method)) + "_x" +
                                  std::to_string(p.param.tight);
                         });

// The tolerances are below the rounding of the states' values (rtol = 1e-30,
// since SolverOptions::validate() requires rtol > 0, and
// |x| / atol = 1e20 for one of them; unit roundoff ≈ 2.2e-16): CVODE stops with
// CV_TOO_MUCH_ACC, naming the state whose tolerance is the furthest below the
// rounding of its value — the one with the largest |x_i| / atol_i.
TEST(TightestStateCvode, TooMuchAccuracyNamesTheStateFurthestBelowRounding) {
  Diagram dg;
  dg.add(std::make_shared<Held>("held", std::vector<double>{1.0, 1e-3, 1e-14}));
  dg.finalize();
  SolverOptions opt;
  opt.rtol = 1e-30;
  opt.atol_scale = 1e-6;  // atol = 1e-6, 1e-9, 1e-20 m
  const Failure f = failure_of(dg, opt, 1.0);
  EXPECT_EQ(f.reason, FailureReason::solver_error) << f.message;
  EXPECT_NE(f.message.find("CV_TOO_MUCH_ACC"), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("the tolerance is below the rounding of state 'held.r' (x[2]) = 1 m, atol = 1e-20 m"),
            std::string::npos)
      << f.message;
}

}  // namespace

}  // namespace test_limiting_state
