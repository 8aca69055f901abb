// The velocity estimators against their closed forms on a ramp y = a t.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "controllers/velocity_estimator.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/simulator.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_velocity_estimator {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

struct VelocityRecorder : Observer {
  SignalRef x;
  std::vector<double> t, y, v;
  explicit VelocityRecorder(SignalRef s) : x(s) {}
  void sample(const Diagram&, const Context& c, SampleKind) override {
    t.push_back(c.t);
    y.push_back(c.signals[x.offset]);
    v.push_back(c.signals[x.offset + 1]);
  }
};

constexpr double kSlope = 2e-3;  // m/s
constexpr double kCutoff = 2000;  // Hz

// Sampled: v_0 = 0 (from rest), then v_k = a exactly, and the filter gives
// v̂_k = a (1 − (1 − α)^k), α = 1 − e^{−2π f_c Ts}; values held between ticks.
TEST(VelocityEstimator, SampledBackwardDifferenceAndFilterOnARamp) {
  const double ts = 5e-5;
  Diagram dg;
  dg.add(std::make_shared<Ramp>("ramp", kSlope));
  dg.add(std::make_shared<VelocityEstimator>("est", kCutoff, ts));
  dg.connect("ramp", "y", "est", "y");
  dg.finalize();
  VelocityRecorder rec(dg.signal("est", "x"));
  simulate(dg, dg.make_context(), 2e-3, 1e-5, SolverOptions{}, &rec);
  const double alpha = 1 - std::exp(-2 * std::numbers::pi * kCutoff * ts);
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    const double k = std::floor(rec.t[i] / ts + 1e-9);
    EXPECT_NEAR(rec.y[i], kSlope * k * ts, 1e-15) << rec.t[i];
    EXPECT_NEAR(rec.v[i], kSlope * (1 - std::pow(1 - alpha, k)), 1e-12 * kSlope) << rec.t[i];
  }
}

// Continuous: the filtered derivative s/(τ s + 1) of a ramp, v̂(t) = a (1 − e^{−t/τ}).
TEST(VelocityEstimator, ContinuousFilteredDerivativeOnARamp) {
  Diagram dg;
  dg.add(std::make_shared<Ramp>("ramp", kSlope));
  dg.add(std::make_shared<VelocityEstimator>("est", kCutoff, 0.0));
  dg.connect("ramp", "y", "est", "y");
  dg.finalize();
  SolverOptions opt;
  opt.rtol = 1e-11;
  opt.atol_scale = 1e-12;
  VelocityRecorder rec(dg.signal("est", "x"));
  simulate(dg, dg.make_context(), 1e-3, 1e-5, opt, &rec);
  const double tau = 1 / (2 * std::numbers::pi * kCutoff);
  for (std::size_t i = 0; i < rec.t.size(); ++i) {
    EXPECT_DOUBLE_EQ(rec.y[i], kSlope * rec.t[i]);
    EXPECT_NEAR(rec.v[i], kSlope * (1 - std::exp(-rec.t[i] / tau)), 1e-7 * kSlope) << rec.t[i];
  }
}

TEST(VelocityEstimator, BadParametersAreNamed) {
  auto msg = [](double fc, double ts) {
    try {
      VelocityEstimator e("est", fc, ts);
    } catch (const SimulationError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(msg(0, 5e-5).find("cutoff = 0"), std::string::npos);
  EXPECT_NE(msg(2000, -1).find("parameter sample_period = -1 s"), std::string::npos);
  EXPECT_NE(msg(2000, std::nan("")).find("sample_period = nan"), std::string::npos);
}

}  // namespace

}  // namespace test_velocity_estimator
