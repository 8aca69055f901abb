// The time-optimal bound (controllers/time_optimal.hpp) against closed forms derived
// by hand: the double integrator with the band and the end of the run, and the
// first-order lag.

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "controllers/time_optimal.hpp"
#include "tests/double_integrator_bound.hpp"

namespace pztsim {
namespace test_time_optimal {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

using Eigen::MatrixXd;

using test_util::double_integrator_t_star;

TimeOptimalProblem double_integrator(double b, double u_bar, double r, double delta, double t_end) {
  TimeOptimalProblem p;
  p.A = MatrixXd::Zero(2, 2);
  p.A(0, 1) = 1.0;
  p.B = MatrixXd::Zero(2, 1);
  p.B(1, 0) = b;
  p.C = MatrixXd::Zero(1, 2);
  p.C(0, 0) = 1.0;
  p.D = MatrixXd::Zero(1, 1);
  p.u_bar = u_bar;
  p.step = r;
  p.band = delta;
  p.duration = t_end;
  return p;
}

TEST(TimeOptimal, DoubleIntegratorMatchesTheClosedFormWithTheBand) {
  // Model (35)'s b̃ and ū, without its spring and damping: a = 14.26 m/s².
  const double b = 1.1409e6, u_bar = 12.5e-6, delta = 30e-9, t_end = 2e-3;
  for (const double r : {0.5e-6, 5e-6, 10e-6}) {
    const TimeOptimalProblem p = double_integrator(b, u_bar, r, delta, t_end);
    TimeOptimalOptions o;
    o.tolerance = 0.5e-6;
    o.keep_trajectory = false;  // T* only: the kept input is tested below
    const TimeOptimalResult res = time_optimal_bound(p, o);
    const double exact = double_integrator_t_star(b * u_bar, r, delta, t_end);
    ASSERT_TRUE(res.reachable);
    EXPECT_TRUE(res.converged) << "r = " << r;
    EXPECT_NEAR(res.t_star, exact, o.tolerance) << "r = " << r << ", grid " << res.h;
    // The band matters: without it (entering at rest at r) the time is longer.
    const double no_band = 2 * std::sqrt(r / (b * u_bar));
    EXPECT_LT(exact, no_band - 1e-6);
  }
}

TEST(TimeOptimal, DoubleIntegratorEndOfRunAllowsAFasterEntry) {
  // The run ends 40 µs after the entry: the trajectory may enter faster than
  // 2 √(a δ), since it need not stop inside the band before the end.
  const double b = 1.1409e6, u_bar = 12.5e-6, delta = 30e-9, r = 2e-6;
  const double a = b * u_bar;
  const double long_run = double_integrator_t_star(a, r, delta, 1.0);
  const double t_end = long_run + 40e-6;
  const double exact = double_integrator_t_star(a, r, delta, t_end);
  ASSERT_LT(exact, long_run - 2e-6);  // the end of the run changes the answer
  ASSERT_LT(t_end - exact, 2 * std::sqrt(delta / a));
  TimeOptimalOptions o;
  o.tolerance = 0.25e-6;
  o.keep_trajectory = false;  // T* only
  const TimeOptimalResult res = time_optimal_bound(double_integrator(b, u_bar, r, delta, t_end), o);
  ASSERT_TRUE(res.reachable);
  EXPECT_NEAR(res.t_star, exact, o.tolerance);
}

TEST(TimeOptimal, FirstOrderLagMatchesTheClosedForm) {
  // ẏ = −α y + β u: full input until y = r − δ, then u = α r / β holds y = r:
  // T* = −ln(1 − α (r − δ)/(β ū)) / α.
  const double alpha = 2000.0, beta = 2000.0, u_bar = 1.0, delta = 0.01;
  TimeOptimalProblem p;
  p.A = MatrixXd::Constant(1, 1, -alpha);
  p.B = MatrixXd::Constant(1, 1, beta);
  p.C = MatrixXd::Constant(1, 1, 1.0);
  p.D = MatrixXd::Zero(1, 1);
  p.u_bar = u_bar;
  p.band = delta;
  p.duration = 5e-3;
  for (const double r : {0.3, 0.8, -0.6}) {
    p.step = r;
    TimeOptimalOptions o;
    o.tolerance = 0.5e-6;
    o.keep_trajectory = false;  // T* only
    const TimeOptimalResult res = time_optimal_bound(p, o);
    EXPECT_TRUE(res.converged);
    const double exact = -std::log(1 - alpha * (std::abs(r) - delta) / (beta * u_bar)) / alpha;
    ASSERT_TRUE(res.reachable);
    EXPECT_NEAR(res.t_star, exact, o.tolerance) << "r = " << r;
  }
  // Beyond the DC gain β ū/α = 1 the step cannot be reached.
  p.step = 1.2;
  const TimeOptimalResult far = time_optimal_bound(p, {});
  EXPECT_FALSE(far.reachable);
  EXPECT_TRUE(std::isnan(far.t_star));
  // Inside the band from the start: T* = 0.
  p.step = 0.005;
  EXPECT_EQ(time_optimal_bound(p, {}).t_star, 0.0);
}

TEST(TimeOptimal, TheOptimalInputReplayedThroughThePlantStaysInTheBand) {
  // Model (35), 5 µm: the LP's input, played back through the exact ZOH
  // discretisation on a grid 8 times finer, stays within the band after T* up to
  // the excursion between samples, which the tolerance bounds.
  TimeOptimalProblem p;
  p.A.resize(2, 2);
  p.A << 0, 1, -1.1109e6, -1.9227e3;
  p.B.resize(2, 1);
  p.B << 0, 1.1409e6;
  p.C.resize(1, 2);
  p.C << 1, 0;
  p.D = MatrixXd::Zero(1, 1);
  p.u_bar = 12.5e-6;
  p.step = 5e-6;
  p.band = 30e-9;
  p.duration = 3e-3;
  TimeOptimalOptions o;
  o.tolerance = 1e-6;
  const TimeOptimalResult res = time_optimal_bound(p, o);
  ASSERT_TRUE(res.reachable);
  ASSERT_EQ(res.u.size() + 1, res.y.size());
  for (const double u : res.u) EXPECT_LE(std::abs(u), p.u_bar * (1 + 1e-9));
  const int sub = 8;
  const double h = res.h / sub;
  MatrixXd M = MatrixXd::Zero(3, 3);
  M.topLeftCorner(2, 2) = p.A * h;
  M.topRightCorner(2, 1) = p.B * h;
  const MatrixXd E = M.exp();
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double worst = 0;
  for (std::size_t k = 0; k < res.u.size(); ++k) {
    EXPECT_NEAR(x(0), res.y[k], 1e-3 * p.band) << "sample " << k;
    for (int s = 0; s < sub; ++s) {
      x = E.topLeftCorner(2, 2) * x + E.topRightCorner(2, 1) * res.u[k];
      const double t = static_cast<double>(k) * res.h + (s + 1) * h;
      if (t >= res.t_star) worst = std::max(worst, std::abs(x(0) - p.step) - p.band);
    }
  }
  // Between samples the excursion beyond the band is second order in h.
  EXPECT_LT(worst, 0.05 * p.band);
}

TEST(TimeOptimal, BadInputIsRefused) {
  TimeOptimalProblem p = double_integrator(1.0, 1.0, 1.0, 0.01, 1.0);
  p.u_bar = 0;
  EXPECT_THROW(time_optimal_bound(p, {}), std::invalid_argument);
  p.u_bar = 1;
  p.band = -1;
  EXPECT_THROW(time_optimal_bound(p, {}), std::invalid_argument);
  p.band = 0.01;
  p.B = MatrixXd::Zero(2, 2);
  EXPECT_THROW(time_optimal_bound(p, {}), std::invalid_argument);
}

}  // namespace
}  // namespace test_time_optimal
}  // namespace pztsim
