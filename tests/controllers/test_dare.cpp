// Tests of the SB02OD DARE wrapper against independent references: the scalar
// equation solved in closed form, the Riccati difference equation iterated to its
// fixed point, the closed-loop eigenvalues, and the duality of the filter form.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "controllers/dare.hpp"
#include "controllers/test_helpers.hpp"
#include "core/error.hpp"

namespace test_dare {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using pztsim::DareSolution;
using pztsim::NumericalError;
using pztsim::solve_dare;
using pztsim::solve_filter_dare;
using pztsim::test::MatrixNear;

MatrixXd scalar(double v) { return MatrixXd::Constant(1, 1, v); }

double spectral_radius(const MatrixXd& M) {
  return Eigen::EigenSolver<MatrixXd>(M).eigenvalues().cwiseAbs().maxCoeff();
}

// ---------------------------------------------------------------------------
// Scalar equation: a² x − x − a² b² x² / (r + b² x) + q = 0. Times (r + b² x):
//   b² x² − β x − q r = 0,   β = (a² − 1) r + q b²,
// whose positive root is x = (β + √(β² + 4 b² q r)) / (2 b²), written without
// cancellation as 2 q r / (√(β² + 4 b² q r) − β) when β < 0. Gain k = a b x / (r + b² x).
struct ScalarCase {
  double a, b, q, r;
};

double scalar_root(const ScalarCase& c) {
  const double beta = (c.a * c.a - 1.0) * c.r + c.q * c.b * c.b;
  const double sq = std::sqrt(beta * beta + 4.0 * c.b * c.b * c.q * c.r);
  return beta >= 0.0 ? (beta + sq) / (2.0 * c.b * c.b) : 2.0 * c.q * c.r / (sq - beta);
}

class ScalarDare : public ::testing::TestWithParam<ScalarCase> {};

TEST_P(ScalarDare, MatchesClosedFormRootAndGain) {
  const ScalarCase c = GetParam();
  const double exact = scalar_root(c);
  const DareSolution sol = solve_dare(scalar(c.a), scalar(c.b), scalar(c.q), scalar(c.r));
  EXPECT_NEAR(sol.X(0, 0), exact, 1e-12 * exact);
  EXPECT_LE(sol.residual_rel, 1e-14);
  EXPECT_GT(sol.rcond, 0.0);
  const double k = c.a * c.b * exact / (c.r + c.b * c.b * exact);
  const MatrixXd K = pztsim::dare_gain(scalar(c.a), scalar(c.b), scalar(c.r), sol.X);
  EXPECT_NEAR(K(0, 0), k, 1e-12 * std::abs(k));
  EXPECT_LT(std::abs(c.a - c.b * k), 1.0);  // stabilising

  // The filter form of the same numbers (c = b): p = a² p − a² b² p² / (b² p + r) + q.
  const DareSolution f = solve_filter_dare(scalar(c.a), scalar(c.b), scalar(c.q), scalar(c.r));
  EXPECT_NEAR(f.X(0, 0), exact, 1e-12 * exact);
}

INSTANTIATE_TEST_SUITE_P(Cases, ScalarDare,
                         ::testing::Values(ScalarCase{2.0, 1.0, 1.0, 1.0},          // unstable a
                                           ScalarCase{0.5, 3.0, 2.0, 0.1},          // stable a
                                           ScalarCase{1.0, 1.0, 1e-6, 1.0},         // marginal a, small q
                                           ScalarCase{-1.7, 0.2, 5.0, 3.0},         // negative a
                                           ScalarCase{0.9999, 2.3e-5, 1e12, 1.0},   // SI-sized
                                           ScalarCase{0.98, 1.0, 1e-16, 2.2e-17}));  // (10 nm)², (4.7 nm)²

// ---------------------------------------------------------------------------
// Second method: the Riccati difference equation
//   X ← Aᵀ X A − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q
// from X = 0, which converges to the stabilising solution when (A, B) is
// stabilisable and (Q, A) detectable (here Q > 0).
MatrixXd riccati_fixed_point(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                             int& iterations) {
  MatrixXd X = MatrixXd::Zero(A.rows(), A.rows());
  for (iterations = 0; iterations < 1000000; ++iterations) {
    const MatrixXd S = R + B.transpose() * X * B;
    const MatrixXd BtXA = B.transpose() * X * A;
    MatrixXd next = A.transpose() * X * A - BtXA.transpose() * S.inverse() * BtXA + Q;
    next = 0.5 * (next + next.transpose()).eval();
    const VectorXd d = next.diagonal().cwiseSqrt().cwiseInverse();
    const double change = (d.asDiagonal() * (next - X) * d.asDiagonal()).cwiseAbs().maxCoeff();
    X = next;
    if (iterations > 10 && change < 1e-15) break;
  }
  return X;
}

struct MatrixCase {
  const char* name;
  MatrixXd A, B, Q, R;
};

std::vector<MatrixCase> matrix_cases() {
  std::vector<MatrixCase> v;
  // Three states, one of them unstable, one input.
  v.push_back({"3 states, 1 input",
               (MatrixXd(3, 3) << 1.1, 0.2, 0.0, 0.0, 0.9, 0.3, 0.1, 0.0, 0.7).finished(),
               (MatrixXd(3, 1) << 0.0, 1.0, 0.5).finished(),
               (MatrixXd(3, 3) << 1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 2.0).finished(), scalar(0.3)});
  // The same with two inputs and a non-diagonal R.
  v.push_back({"3 states, 2 inputs", v[0].A, (MatrixXd(3, 2) << 0.0, 1.0, 1.0, 0.0, 0.5, -0.2).finished(), v[0].Q,
               (MatrixXd(2, 2) << 0.4, 0.1, 0.1, 0.2).finished()});
  // A sampled double integrator in SI units (Ts = 50 µs, b = 1.14e6 m/s² per m):
  // x = [m, m/s], Q weighting 1 µm and 1 mm/s alike, R weighting 1 µm of command.
  const double ts = 5e-5, b = 1.1409e6;
  v.push_back({"SI double integrator", (MatrixXd(2, 2) << 1.0, ts, 0.0, 1.0).finished(),
               (MatrixXd(2, 1) << b * ts * ts / 2, b * ts).finished(),
               (MatrixXd(2, 2) << 1e12, 0.0, 0.0, 1e6).finished(), scalar(1e12)});
  return v;
}

TEST(Dare, EqualsTheFixedPointOfTheRiccatiRecursion) {
  for (const auto& c : matrix_cases()) {
    const DareSolution sol = solve_dare(c.A, c.B, c.Q, c.R);
    int iters = 0;
    const MatrixXd ref = riccati_fixed_point(c.A, c.B, c.Q, c.R, iters);
    EXPECT_TRUE(MatrixNear(sol.X, ref, 1e-10)) << c.name << " after " << iters << " iterations";
    EXPECT_LE(sol.residual_rel, pztsim::kDareResidualTolerance) << c.name;
    EXPECT_TRUE(pztsim::test::is_positive_definite(sol.X)) << c.name;

    // Closed loop u = −K x, K = (R + Bᵀ X B)⁻¹ Bᵀ X A from the reference X.
    const MatrixXd K = (c.R + c.B.transpose() * ref * c.B).inverse() * c.B.transpose() * ref * c.A;
    EXPECT_TRUE(MatrixNear(pztsim::dare_gain(c.A, c.B, c.R, sol.X), K, 1e-9)) << c.name;
    const double rad = spectral_radius(c.A - c.B * K);
    EXPECT_LT(rad, 1.0) << c.name;
    std::printf("[ %s ] %d iterations, max rel. diff %.3g, residual %.3g, spectral radius of A - B K %.6f\n",
                c.name, iters, ((sol.X - ref).cwiseAbs().array() / ref.cwiseAbs().array()).maxCoeff(),
                sol.residual_rel, rad);
  }
}

// The filter form is the control form of (Aᵀ, Cᵀ): the same P, which satisfies the
// filter equation P = A P Aᵀ − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ + Qd, and the predictor
// gain L = A P Cᵀ (C P Cᵀ + R)⁻¹ makes A − L C Schur stable.
TEST(Dare, FilterFormIsTheDualControlForm) {
  for (const auto& c : matrix_cases()) {
    const MatrixXd C = c.B.transpose();
    const DareSolution f = solve_filter_dare(c.A.transpose(), C, c.Q, c.R);
    const DareSolution d = solve_dare(c.A, c.B, c.Q, c.R);
    EXPECT_TRUE(MatrixNear(f.X, d.X, 1e-14)) << c.name;
    const MatrixXd Ad = c.A.transpose();
    const MatrixXd& P = f.X;
    const MatrixXd S = C * P * C.transpose() + c.R;
    const MatrixXd L = Ad * P * C.transpose() * S.inverse();
    const MatrixXd rhs = Ad * P * Ad.transpose() - L * S * L.transpose() + c.Q;
    EXPECT_TRUE(MatrixNear(rhs, P, 1e-10)) << c.name;
    EXPECT_LT(spectral_radius(Ad - L * C), 1.0) << c.name;
  }
}

// ---------------------------------------------------------------------------
// Errors

std::string numerical_error_of(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  try {
    solve_dare(A, B, Q, R);
  } catch (const NumericalError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Dare, FailuresAreNamed) {
  // An unstable mode the input cannot reach: no stabilising solution.
  const MatrixXd A = (MatrixXd(2, 2) << 1.5, 0.0, 0.0, 0.5).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0.0, 1.0).finished();
  const std::string msg = numerical_error_of(A, B, MatrixXd::Identity(2, 2), scalar(1.0));
  EXPECT_EQ(msg.rfind("solve_dare: ", 0), 0u) << msg;
  std::printf("[ unstabilisable ] %s\n", msg.c_str());

  const auto invalid = [](auto f) -> std::string {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(invalid([&] { solve_dare(A, MatrixXd::Ones(3, 1), MatrixXd::Identity(2, 2), scalar(1.0)); }),
            "solve_dare: B is 3x1, expected 2x1");
  EXPECT_EQ(invalid([&] { solve_dare(A, B, MatrixXd::Identity(2, 2), scalar(-1.0)); }),
            "solve_dare: R is not symmetric positive definite");
  EXPECT_EQ(invalid([&] { solve_filter_dare(A, MatrixXd::Ones(1, 3), MatrixXd::Identity(2, 2), scalar(1.0)); }),
            "solve_filter_dare: C is 1x3, expected 1x2");
  MatrixXd Qnan = MatrixXd::Identity(2, 2);
  Qnan(0, 1) = std::nan("");
  EXPECT_EQ(invalid([&] { solve_filter_dare(A, B.transpose(), Qnan, scalar(1.0)); }),
            "solve_filter_dare: Qd has non-finite entries");
}

}  // namespace

}  // namespace test_dare
