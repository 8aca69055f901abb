// The exact backend (core/exact_integrator.hpp) against closed-form solutions, to the
// rounding of double arithmetic rather than to a tolerance: state resets (the bouncing
// ball), a system of two time scales 10⁶ apart, and its refusal of a block that is not
// affine. A ramp into a lag (∂f/∂t ≠ 0) and a located crossing are in
// test_simulator_basic.cpp, which runs every backend.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/exact_integrator.hpp"
#include "core/simulator.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_exact_integrator {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

SolverOptions exact_options() {
  SolverOptions o;
  o.method = SolverMethod::exact;
  return o;
}

/// y = u²: not affine, and says so by the default of affine_between_events().
class Square : public Block {
 public:
  explicit Square(std::string n) : Block(std::move(n)) {
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
  }
  std::string kind() const override { return "test_square"; }
  void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override {
    y[0] = u.scalar(0) * u.scalar(0);
  }
};

// The bouncing ball: impacts at t₁ = √(2h₀/g), t_{k+1} = t_k + 2 eᵏ v₁ / g. Each
// reset restarts the backend; the six impacts within 3 s agree to 1e-12 s, where
// the adaptive backends are held to 1e-9 s.
TEST(ExactIntegrator, BouncingBallImpactsMatchTheOracleToRounding) {
  const double h0 = 1.0, e = 0.8, g = 9.81;
  Diagram dg;
  dg.add(std::make_shared<BouncingBall>("ball", h0, e, g));
  dg.finalize();
  Recorder rec(dg.signal("ball", "h"));
  const auto res = simulate(dg, dg.make_context(), 3.0, 1e-2, exact_options(), &rec);
  const double t1 = std::sqrt(2 * h0 / g), v1 = g * t1;
  double tk = t1;
  ASSERT_EQ(rec.event_t.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_NEAR(rec.event_t[k], tk, 1e-12) << "impact " << k;
    tk += 2 * std::pow(e, static_cast<double>(k + 1)) * v1 / g;
  }
  EXPECT_EQ(res.stats.restarts, res.stats.guard_events);
}

// Two lags in series with time constants 1 µs and 1 s (a stiff pair): the slow
// output is u (1 − (τ₂ e^{−t/τ₂} − τ₁ e^{−t/τ₁})/(τ₂ − τ₁)). One exponential per
// grid step of 0.1 s, with ‖A h‖ = 10⁵: scaling and squaring takes 17 squarings, which
// amplify the rounding to about 1.5e-12 per step (3e-11 after 20 steps), still far
// below what an adaptive integrator meets over 10⁶ fast time constants.
TEST(ExactIntegrator, StiffSeriesLagsAreExactToRoundingAtAnyStepSize) {
  const double t1 = 1e-6, t2 = 1.0;
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.0));
  dg.add(std::make_shared<Lag>("fast", t1));
  dg.add(std::make_shared<Lag>("slow", t2));
  dg.connect("src", "y", "fast", "u");
  dg.connect("fast", "y", "slow", "u");
  dg.finalize();
  Recorder rec(dg.signal("slow", "y"));
  const auto res = simulate(dg, dg.make_context(), 2.0, 0.1, exact_options(), &rec);
  ASSERT_EQ(rec.t.size(), 21u);
  for (std::size_t i = 1; i < rec.t.size(); ++i) {
    const double t = rec.t[i];
    const double exact = 1.0 - (t2 * std::exp(-t / t2) - t1 * std::exp(-t / t1)) / (t2 - t1);
    EXPECT_NEAR(rec.v[i], exact, 1e-10) << "t = " << t;
  }
  EXPECT_EQ(res.stats.steps, 20);  // no guards: one exponential per output interval
}

TEST(ExactIntegrator, RefusesABlockThatIsNotAffineAndNamesIt) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("src", 1.0));
  dg.add(std::make_shared<Square>("sq"));
  dg.add(std::make_shared<Lag>("lag", 1e-3));
  dg.connect("src", "y", "sq", "u");
  dg.connect("sq", "y", "lag", "u");
  dg.finalize();
  EXPECT_EQ(first_non_affine_block(dg), 1);
  try {
    simulate(dg, dg.make_context(), 1e-3, 1e-4, exact_options(), nullptr);
    ADD_FAILURE() << "no error";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("block 'sq' (test_square) is not affine between events"), std::string::npos)
        << e.what();
  }
}

}  // namespace

}  // namespace test_exact_integrator
