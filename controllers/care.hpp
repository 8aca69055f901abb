#pragma once
/// \file
/// Continuous-time algebraic Riccati equation (CARE), solved with SLICOT SB02MD.
///
/// Solves  Aᵀ P + P A + Q − P G P = 0  for the stabilising symmetric solution P
/// (A − G P Hurwitz) by Laub's Schur-vector method (SB02MD, DICO='C', SORT='S',
/// SCAL='G').
///
/// Scaling. Models in SI units are badly scaled (for the PZT design model
/// A = [[0,1],[−1.1109e6,−1.9227e3]] and P spans about seven decades), so the
/// equation is solved in a diagonally scaled state x = T z, T = diag(t), t_i
/// powers of two (exact in floating point):
///   A_z = T⁻¹ A T,  G_z = T⁻¹ G T⁻ᵀ,  Q_z = Tᵀ Q T,  P = T⁻ᵀ P_z T⁻¹.
/// T balances the Hamiltonian [[A, −G], [−Q, −Aᵀ]] under the symplectic
/// similarity diag(T⁻¹, Tᵀ) (an Osborne-type iteration on the pairs of rows and
/// columns (i, n+i)); SB02MD's own scalar scaling (SCAL='G') is applied on top.
/// Every solution is then checked in the ORIGINAL coordinates:
///   - SB02MD INFO == 0 and the n leading closed-loop eigenvalues have Re < 0;
///   - relative residual  ‖AᵀP+PA+Q−PGP‖_F / (‖Q‖_F + 2‖AᵀP‖_F + ‖PGP‖_F)
///     ≤ kCareResidualTolerance;
///   - P (symmetrised) positive definite (Cholesky; the message gives the
///     smallest eigenvalue).
/// Any failure throws pztsim::NumericalError naming the failed check; inputs of
/// the wrong shape or with non-finite entries throw std::invalid_argument.

#include <Eigen/Dense>

namespace pztsim {

/// Largest accepted relative CARE residual (see the file comment for the norm).
inline constexpr double kCareResidualTolerance = 1e-9;

struct CareSolution {
  Eigen::MatrixXd P;    ///< stabilising solution, symmetric positive definite
  double residual_rel;  ///< relative residual in the original coordinates
  double rcond;         ///< SB02MD's reciprocal condition estimate of the linear system for P
};

/// Solves Aᵀ P + P A + Q − P G P = 0 for the stabilising symmetric P with SLICOT SB02MD
/// (continuous time, Schur method). G and Q must be symmetric (only their upper
/// triangles are read). Throws NumericalError naming SB02MD and its INFO, or the
/// residual, or "P not positive definite" (min eigenvalue) when a check fails.
CareSolution solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G, const Eigen::MatrixXd& Q);

/// Convenience: G = B R⁻¹ Bᵀ (R symmetric positive definite, m×m; B n×m).
CareSolution solve_care(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& Q);

}  // namespace pztsim
