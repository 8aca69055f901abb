// Tests of the SB02MD CARE wrapper against solutions derived by hand.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include "controllers/care.hpp"
#include "controllers/test_helpers.hpp"
#include "core/error.hpp"

namespace test_care {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using Eigen::MatrixXd;
using pztsim::NumericalError;
using pztsim::solve_care;
using pztsim::test::care_residual;
using pztsim::test::MatrixNear;

MatrixXd scalar(double v) { return MatrixXd::Constant(1, 1, v); }

struct ScalarCase {
  double a, g, q;
};

class ScalarCare : public ::testing::TestWithParam<ScalarCase> {};

// 2 a p + q − g p² = 0, stabilising root (a − g p < 0): p = (a + √(a² + g q))/g.
TEST_P(ScalarCare, MatchesExactRoot) {
  const auto c = GetParam();
  const double exact = (c.a + std::sqrt(c.a * c.a + c.g * c.q)) / c.g;
  const auto sol = solve_care(scalar(c.a), scalar(c.g), scalar(c.q));
  EXPECT_NEAR(sol.P(0, 0), exact, 1e-13 * std::abs(exact));
  EXPECT_LE(sol.residual_rel, 1e-14);
  EXPECT_GT(sol.P(0, 0), 0.0);
  EXPECT_LT(c.a - c.g * sol.P(0, 0), 0.0);  // stabilising
}

INSTANTIATE_TEST_SUITE_P(Cases, ScalarCare,
                         ::testing::Values(ScalarCase{2.0, 3.0, 5.0},          // unstable a
                                           ScalarCase{-1.0, 1.0, 1.0},         // stable a
                                           ScalarCase{0.0, 4.0, 9.0},          // marginal a
                                           ScalarCase{-1.9e3, 2.0e2, 6.0e10},  // SI-sized
                                           ScalarCase{1e-6, 1e8, 1e-8}));

// Double integrator A = [[0,1],[0,0]], G = diag(0, g), Q = diag(q1, q2). Entrywise:
//   (1,1) q1 − g p2² = 0,  (1,2) p1 − g p2 p3 = 0,  (2,2) 2 p2 + q2 − g p3² = 0, so
//   p2 = √(q1/g), p3 = √((2 p2 + q2)/g), p1 = g p2 p3.
MatrixXd double_integrator_solution(double g, double q1, double q2) {
  const double p2 = std::sqrt(q1 / g);
  const double p3 = std::sqrt((2.0 * p2 + q2) / g);
  MatrixXd P(2, 2);
  P << g * p2 * p3, p2, p2, p3;
  return P;
}

TEST(Care, DoubleIntegratorHandSolution) {
  MatrixXd A(2, 2);
  A << 0, 1, 0, 0;
  for (const auto& [g, q1, q2] : {std::tuple{1.0, 1.0, 2.0}, std::tuple{3.0, 7.0, 0.5},
                                  std::tuple{190.0, 6e10, 900.0}}) {
    MatrixXd G = MatrixXd::Zero(2, 2), Q = MatrixXd::Zero(2, 2);
    G(1, 1) = g;
    Q(0, 0) = q1;
    Q(1, 1) = q2;
    const auto sol = solve_care(A, G, Q);
    EXPECT_TRUE(MatrixNear(sol.P, double_integrator_solution(g, q1, q2), 1e-12));
    EXPECT_LE(care_residual(A, G, Q, sol.P), 1e-13);
    EXPECT_LE(sol.residual_rel, pztsim::kCareResidualTolerance);
    EXPECT_TRUE(pztsim::test::is_positive_definite(sol.P));
    EXPECT_GT(sol.rcond, 0.0);
  }
  // SLICOT's own documented example: q1 = 1, q2 = 2, g = 1 gives X = [[2,1],[1,2]].
  MatrixXd G = MatrixXd::Zero(2, 2), Q = MatrixXd::Zero(2, 2);
  G(1, 1) = 1.0;
  Q(0, 0) = 1.0;
  Q(1, 1) = 2.0;
  MatrixXd X(2, 2);
  X << 2, 1, 1, 2;
  EXPECT_TRUE(MatrixNear(solve_care(A, G, Q).P, X, 1e-14));
}

// Under x = S z the CARE data become A' = S⁻¹AS, G' = S⁻¹GS⁻ᵀ, Q' = SᵀQS and the
// solution P' = SᵀPS. A dense, badly scaled S turns the hand solution above into a
// coupled 2×2 case whose exact answer is still known.
TEST(Care, TransformedDoubleIntegratorFullyCoupled) {
  MatrixXd A(2, 2);
  A << 0, 1, 0, 0;
  MatrixXd G = MatrixXd::Zero(2, 2), Q = MatrixXd::Zero(2, 2);
  G(1, 1) = 2.0;
  Q(0, 0) = 5.0;
  Q(1, 1) = 1.0;
  MatrixXd S(2, 2);
  S << 1e-6, 3e-7, -2e-4, 1e-3;
  const MatrixXd Si = S.inverse();
  const MatrixXd A2 = Si * A * S, G2 = Si * G * Si.transpose(), Q2 = S.transpose() * Q * S;
  const MatrixXd P2 = S.transpose() * double_integrator_solution(2.0, 5.0, 1.0) * S;
  const auto sol = solve_care(A2, G2, Q2);
  EXPECT_TRUE(MatrixNear(sol.P, P2, 1e-9));
  EXPECT_LE(care_residual(A2, G2, Q2, sol.P), 1e-12);
}

TEST(Care, ConvenienceOverloadBuildsGFromBAndR) {
  // Scalar: G = b²/R, so p = (a + √(a² + b² q / R)) R / b².
  const double a = 0.5, b = 3.0, R = 4.0, q = 2.0;
  const double exact = (a + std::sqrt(a * a + b * b * q / R)) * R / (b * b);
  const auto sol = solve_care(scalar(a), scalar(b), scalar(R), scalar(q));
  EXPECT_NEAR(sol.P(0, 0), exact, 1e-14 * exact);
  // Double integrator with B = [0; β], R = ρ: g = β²/ρ.
  MatrixXd A(2, 2), B(2, 1), Q = MatrixXd::Zero(2, 2);
  A << 0, 1, 0, 0;
  B << 0, 2.0;
  Q(0, 0) = 3.0;
  Q(1, 1) = 1.0;
  EXPECT_TRUE(MatrixNear(solve_care(A, B, scalar(0.5), Q).P,
                         double_integrator_solution(8.0, 3.0, 1.0), 1e-12));
}

TEST(Care, UnstabilisableThrowsNumericalError) {
  // ẋ = x with no input: no stabilising solution.
  try {
    solve_care(scalar(1.0), scalar(0.0), scalar(1.0));
    FAIL() << "expected NumericalError";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("SB02MD"), std::string::npos) << e.what();
  }
  // Unstabilisable 2-state: the unstable mode x1 is not reachable.
  MatrixXd A(2, 2), G = MatrixXd::Zero(2, 2);
  A << 1, 0, 0, -1;
  G(1, 1) = 1.0;
  EXPECT_THROW(solve_care(A, G, MatrixXd::Identity(2, 2)), NumericalError);
}

TEST(Care, UndetectableThrowsNumericalError) {
  // Mode on the imaginary axis that Q does not see: Hamiltonian eigenvalues at 0.
  EXPECT_THROW(solve_care(scalar(0.0), scalar(1.0), scalar(0.0)), NumericalError);
  // Stable but unobserved: the stabilising solution is P = 0, not positive definite.
  try {
    solve_care(scalar(-1.0), scalar(1.0), scalar(0.0));
    FAIL() << "expected NumericalError";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("P not positive definite"), std::string::npos)
        << e.what();
  }
}

TEST(Care, RejectsBadShapes) {
  EXPECT_THROW(solve_care(MatrixXd::Identity(2, 2), MatrixXd::Identity(3, 3),
                          MatrixXd::Identity(2, 2)),
               std::invalid_argument);
  EXPECT_THROW(solve_care(MatrixXd(0, 0), MatrixXd(0, 0), MatrixXd(0, 0)),
               std::invalid_argument);
  EXPECT_THROW(solve_care(scalar(-1.0), scalar(1.0), scalar(-1.0), scalar(1.0)),
               std::invalid_argument);  // R not positive definite
}

}  // namespace

}  // namespace test_care
