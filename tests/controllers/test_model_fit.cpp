// The second-order fit with matched DC gain (controllers/model_fit.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "controllers/model_fit.hpp"
#include "core/error.hpp"

namespace test_model_fit {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using cd = std::complex<double>;

namespace {

std::vector<double> grid(double f0, double f1, int n) {
  std::vector<double> w;
  for (int i = 0; i < n; ++i) w.push_back(2 * std::numbers::pi * f0 * std::pow(f1 / f0, i / double(n - 1)));
  return w;
}

cd model(double a1, double a2, double b, double w) {
  const cd s(0.0, w);
  return b / (s * s - a2 * s - a1);
}

/// The objective the fit minimises at convergence: Σ |G − M|² / |G|², with b̃ = −a1 G0.
double objective(const std::vector<double>& w, const std::vector<cd>& g, double g0, double a1, double a2) {
  double j = 0;
  for (std::size_t k = 0; k < w.size(); ++k) j += std::norm((g[k] - model(a1, a2, -a1 * g0, w[k])) / g[k]);
  return j;
}

TEST(ModelFit, RecoversAnExactSecondOrderModel) {
  const double a1 = -1.1109e6, a2 = -1.9227e3, b = 1.1409e6;  // model (35)
  const auto w = grid(1, 1000, 40);
  std::vector<cd> g;
  for (double wi : w) g.push_back(model(a1, a2, b, wi));
  const auto f = fit_second_order(w, g, b / -a1);
  EXPECT_NEAR(f.a1 / a1, 1.0, 1e-10);
  EXPECT_NEAR(f.a2 / a2, 1.0, 1e-10);
  EXPECT_NEAR(f.b_tilde / b, 1.0, 1e-10);
  EXPECT_LT(f.max_rel_error, 1e-10);
}

TEST(ModelFit, FitOfPlant1IsAStationaryPointOfTheRelativeError) {
  // Plant (1) is 5th order: no exact fit. The Sanathanan–Koerner fixed point must be
  // a minimum of the relative output error (central-difference gradient ≈ 0, and
  // the objective does not decrease in any direction tried).
  const auto w = grid(1, 1000, 60);
  std::vector<cd> g;
  for (double wi : w) {
    const cd s(0.0, wi);
    g.push_back(1.0 / (std::pow(8e-4 * s + 1.0, 2) * std::pow(3.2e-5 * s + 1.0, 3)));
  }
  const auto f = fit_second_order(w, g, 1.0);
  EXPECT_DOUBLE_EQ(f.b_tilde, -f.a1);  // DC gain 1 exactly
  const double j0 = objective(w, g, 1.0, f.a1, f.a2);
  for (const auto& [d1, d2] : {std::pair{1e-4, 0.0}, {0.0, 1e-4}, {1e-4, 1e-4}, {1e-4, -1e-4}}) {
    const double jp = objective(w, g, 1.0, f.a1 * (1 + d1), f.a2 * (1 + d2));
    const double jm = objective(w, g, 1.0, f.a1 * (1 - d1), f.a2 * (1 - d2));
    EXPECT_GE(jp, j0 * (1 - 1e-9));
    EXPECT_GE(jm, j0 * (1 - 1e-9));
    // Gradient along the direction, relative to the curvature scale: ≈ 0 at a minimum.
    EXPECT_LT(std::abs(jp - jm), 0.02 * (jp + jm - 2 * j0) + 1e-14 * j0);
  }
  std::cout << "  fit of (1) on 1 Hz - 1 kHz: a1 = " << f.a1 << " 1/s^2, a2 = " << f.a2 << " 1/s, max rel error "
            << f.max_rel_error << "\n";
}

TEST(ModelFit, RejectsBadInput) {
  const std::vector<double> w = {1.0, 2.0};
  const std::vector<cd> g = {1.0, 0.5};
  EXPECT_THROW(fit_second_order({1.0}, {cd(1.0)}, 1.0), DesignError);
  EXPECT_THROW(fit_second_order(w, g, 0.0), DesignError);
  EXPECT_THROW(fit_second_order(w, {1.0, cd(NAN, 0)}, 1.0), DesignError);
  EXPECT_THROW(fit_second_order({1.0, -2.0}, g, 1.0), DesignError);
}

}  // namespace

}  // namespace test_model_fit
