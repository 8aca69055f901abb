// Linearisation against exact linear models and an analytic operating-point slope.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <memory>

#include "core/error.hpp"
#include "core/linearize.hpp"
#include "tests/core/test_blocks.hpp"

namespace test_linearize {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::testing_blocks;

namespace {

/// y = u³ (direct feedthrough): slope 3u² at the operating point.
class Cube : public Block {
 public:
  explicit Cube(std::string n) : Block(std::move(n)) {
    declare_input({"u", 1, ""});
    declare_output({"y", 1, ""});
  }
  std::string kind() const override { return "test_cube"; }
  void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override {
    const double v = u.scalar(0);
    y[0] = v * v * v;
  }
};

// Two lags in series: G(s) = 1/((τ1 s + 1)(τ2 s + 1)), A, B, C, D known exactly.
TEST(Linearize, TwoLagsGiveTheExactStateSpaceAndResponse) {
  const double t1 = 1e-3, t2 = 3.2e-5;
  Diagram dg;
  dg.add(std::make_shared<Constant>("cmd", 0.5));
  dg.add(std::make_shared<Lag>("a", t1));
  dg.add(std::make_shared<Lag>("b", t2));
  dg.connect("cmd", "y", "a", "u");
  dg.connect("a", "y", "b", "u");
  dg.finalize();
  Context ctx = dg.make_context();
  ctx.x = {0.3, -0.2};  // any operating point: the system is linear
  const auto m = linearize(dg, ctx, dg.signal("cmd", "y"), dg.signal("b", "y"));
  Eigen::Matrix2d A;
  A << -1 / t1, 0, 1 / t2, -1 / t2;
  EXPECT_LT((m.A - A).norm(), 1e-6 * A.norm());
  EXPECT_NEAR(m.B(0, 0), 1 / t1, 1e-6 / t1);
  EXPECT_NEAR(m.B(1, 0), 0.0, 1e-9);
  EXPECT_NEAR(m.C(0, 0), 0.0, 1e-9);
  EXPECT_NEAR(m.C(0, 1), 1.0, 1e-9);
  EXPECT_NEAR(m.D(0, 0), 0.0, 1e-9);
  EXPECT_EQ(m.state_names[0], "a.x");
  for (double f : {1.0, 100.0, 1e3, 5e3, 2e4}) {
    const double w = 2 * M_PI * f;
    const std::complex<double> s(0, w);
    const std::complex<double> exact = 1.0 / ((t1 * s + 1.0) * (t2 * s + 1.0));
    EXPECT_LT(std::abs(m.response(w) - exact), 1e-6 * std::abs(exact)) << f << " Hz";
  }
}

// A static nonlinearity: D is its slope at the operating point, 3u².
TEST(Linearize, OperatingPointSlopeOfAStaticNonlinearity) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("cmd", 2.0));
  dg.add(std::make_shared<Cube>("cube"));
  dg.connect("cmd", "y", "cube", "u");
  dg.finalize();
  const auto m = linearize(dg, dg.make_context(), dg.signal("cmd", "y"), dg.signal("cube", "y"));
  EXPECT_EQ(m.A.rows(), 0);
  EXPECT_NEAR(m.D(0, 0), 12.0, 1e-8);
  EXPECT_NEAR(std::abs(m.response(10.0)), 12.0, 1e-8);
}

// A loop closed around a lag by a gain: ẋ = (k(r − x) − x)/τ, exact A = −(1+k)/τ.
TEST(Linearize, ClosedLoopThroughAFeedbackGain) {
  const double tau = 1e-3, k = 4.0;
  class Sum : public Block {
   public:
    explicit Sum(std::string n) : Block(std::move(n)) {
      declare_input({"r", 1, ""});
      declare_input({"y", 1, ""});
      declare_output({"e", 1, ""});
    }
    std::string kind() const override { return "test_sum"; }
    void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override {
      y[0] = u.scalar(0) - u.scalar(1);
    }
  };
  Diagram dg;
  dg.add(std::make_shared<Constant>("r", 1.0));
  dg.add(std::make_shared<Sum>("sum"));
  dg.add(std::make_shared<Gain>("k", k));
  dg.add(std::make_shared<Lag>("plant", tau));
  dg.connect("r", "y", "sum", "r");
  dg.connect("plant", "y", "sum", "y");
  dg.connect("sum", "e", "k", "u");
  dg.connect("k", "y", "plant", "u");
  dg.finalize();
  const auto m = linearize(dg, dg.make_context(), dg.signal("r", "y"), dg.signal("plant", "y"));
  EXPECT_NEAR(m.A(0, 0), -(1 + k) / tau, 1e-6 * (1 + k) / tau);
  EXPECT_NEAR(std::abs(m.response(0.0)), k / (1 + k), 1e-9);
}

TEST(Linearize, RejectsWideSignalsAndUnfinalizedDiagrams) {
  Diagram dg;
  dg.add(std::make_shared<Constant>("cmd", 1.0));
  EXPECT_THROW(linearize(dg, Context{}, {0, 1}, {0, 1}), SimulationError);
  dg.finalize();
  EXPECT_THROW(linearize(dg, dg.make_context(), {0, 2}, {0, 1}), SimulationError);
}

}  // namespace

}  // namespace test_linearize
