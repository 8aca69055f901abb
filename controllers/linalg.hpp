#pragma once
/// \file
/// Small dense linear-algebra helpers shared by the discrete designs
/// (controllers/dare.hpp, controllers/state_observer.hpp).
///
/// balance_diagonal(X): a diagonal t (powers of two, so that scaling is exact in
/// floating point) that balances the off-diagonal part of the square matrix X under
///   X → T⁻¹ X T,  T = diag(t):
/// scaling t_i by f multiplies column i of T⁻¹ X T by f and row i by 1/f, so
/// f = (row/col)^(1/4) equalises their squared norms (an Osborne iteration, at most
/// 64 sweeps, a factor 2^64 per step, t_i within 2^±400). Rows or columns without
/// off-diagonal entries keep t_i = 1.
///
/// spectral_radius(X) = max |λ_i(X)| (Eigen's EigenSolver), +∞ when the eigenvalue
/// iteration fails.

#include <Eigen/Dense>

namespace pztsim {

Eigen::VectorXd balance_diagonal(const Eigen::MatrixXd& X);

double spectral_radius(const Eigen::MatrixXd& X);

}  // namespace pztsim
