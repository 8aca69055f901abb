#pragma once
// Exact solutions of linear time-invariant ODEs, the reference for the model tests.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

namespace pztsim::testing_exact {

/// z(t) of ż = M z + c, z(0) = z0, from the exponential of the augmented matrix. The
/// states are first scaled by their physical magnitudes `scale` (z = S z̃), because
/// the scaling-and-squaring exponential of a badly scaled companion matrix (entries
/// 1 and 1e6) loses about 1e-7 of accuracy.
inline Eigen::VectorXd affine_flow(const Eigen::MatrixXd& M, const Eigen::VectorXd& c, const Eigen::VectorXd& z0,
                                   double t, const Eigen::VectorXd& scale) {
  if (t == 0.0) return z0;
  const auto n = M.rows();
  const Eigen::VectorXd inv = scale.cwiseInverse();
  const Eigen::MatrixXd Ms = inv.asDiagonal() * M * scale.asDiagonal();
  const Eigen::VectorXd cs = inv.asDiagonal() * c;
  // The constant input enters as a state ζ ≡ 1 scaled by σ, so that its column is
  // of the size of the others (a huge column would force many squarings).
  const double sigma = cs.norm() > 0 ? std::max(Ms.norm(), 1.0 / std::abs(t)) / cs.norm() : 1.0;
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + 1, n + 1);
  aug.topLeftCorner(n, n) = Ms * t;
  aug.topRightCorner(n, 1) = cs * sigma * t;
  const Eigen::MatrixXd E = aug.exp();
  return scale.asDiagonal() * (E.topLeftCorner(n, n) * inv.asDiagonal() * z0 + E.topRightCorner(n, 1) / sigma);
}

}  // namespace pztsim::testing_exact
