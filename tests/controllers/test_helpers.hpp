#pragma once
/// \file
/// Matrix comparison helpers for the controller tests.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <sstream>

namespace pztsim::test {

/// Entrywise relative comparison: |a_ij − b_ij| ≤ rel_tol·|b_ij| + abs_tol for all i, j.
/// On failure prints both matrices, the difference and the worst entry.
inline ::testing::AssertionResult MatrixNear(const Eigen::MatrixXd& actual,
                                             const Eigen::MatrixXd& expected, double rel_tol,
                                             double abs_tol = 0.0) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure()
           << "size mismatch: actual " << actual.rows() << "x" << actual.cols()
           << ", expected " << expected.rows() << "x" << expected.cols();
  }
  double worst = 0.0;
  Eigen::Index wi = 0, wj = 0;
  bool ok = true;
  for (Eigen::Index i = 0; i < actual.rows(); ++i) {
    for (Eigen::Index j = 0; j < actual.cols(); ++j) {
      const double diff = std::abs(actual(i, j) - expected(i, j));
      const double allowed = rel_tol * std::abs(expected(i, j)) + abs_tol;
      if (!(diff <= allowed)) ok = false;
      const double scale = std::abs(expected(i, j)) > 0.0 ? std::abs(expected(i, j)) : 1.0;
      if (diff / scale > worst || !(diff == diff)) {
        worst = diff / scale;
        wi = i;
        wj = j;
      }
    }
  }
  if (ok) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os.precision(17);
  os << "matrices differ (rel_tol " << rel_tol << ", abs_tol " << abs_tol << ")\nactual:\n"
     << actual << "\nexpected:\n"
     << expected << "\ndifference:\n"
     << (actual - expected) << "\nworst relative entry (" << wi << "," << wj
     << "): " << worst;
  return ::testing::AssertionFailure() << os.str();
}

/// Relative residual of Aᵀ P + P A + Q − P G P = 0 in the Frobenius norm,
/// computed independently of the solver.
inline double care_residual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G,
                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& P) {
  const Eigen::MatrixXd AtP = A.transpose() * P;
  const Eigen::MatrixXd PGP = P * G * P;
  return (AtP + AtP.transpose() + Q - PGP).norm() /
         (Q.norm() + 2.0 * AtP.norm() + PGP.norm());
}

/// True when M is symmetric positive definite, tested on the unit-diagonal scaling
/// (robust for badly scaled SI matrices).
inline bool is_positive_definite(const Eigen::MatrixXd& M) {
  if (!(M.diagonal().minCoeff() > 0.0)) return false;
  const Eigen::VectorXd d = M.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd S = d.asDiagonal() * M * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (S + S.transpose()));
  return es.eigenvalues().minCoeff() > 0.0;
}

}  // namespace pztsim::test
