#pragma once
/// \file
/// Discrete-time algebraic Riccati equation (DARE), solved with SLICOT SB02OD; the
/// discrete counterpart of controllers/care.hpp.
///
/// ## Control form (solve_dare)
/// For x_{k+1} = A x_k + B u_k (A n×n, B n×m), Q n×n symmetric ≥ 0, R m×m
/// symmetric > 0, the stabilising symmetric solution X of
///   Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0
/// (returned as DareSolution::X), with the gain of u_k = −K x_k
///   K = (R + Bᵀ X B)⁻¹ Bᵀ X A,   A − B K Schur stable (spectral radius < 1).
/// X minimises Σ xᵀQx + uᵀRu (the infinite-horizon discrete LQ problem).
/// SB02OD: DICO = 'D', JOBB = 'B' (B and R given), FACT = 'N', JOBL = 'Z' (no cross
/// term), SORT = 'S' (stable deflating subspace of the extended symplectic pencil:
/// generalised Schur method).
///
/// ## Filter form (solve_filter_dare), by duality
/// For x_{k+1} = Ad x_k + w_k, y_k = C x_k + v_k (Ad n×n, C p×n; Cov w = Qd n×n
/// symmetric ≥ 0, Cov v = R p×p symmetric > 0) the a-priori error covariance P of
/// the steady-state Kalman filter is the stabilising solution of
///   P = Ad P Adᵀ − Ad P Cᵀ (C P Cᵀ + R)⁻¹ C P Adᵀ + Qd,
/// with the predictor gain K = Ad P Cᵀ (C P Cᵀ + R)⁻¹ and Ad − K C Schur stable.
/// This is the control form of the dual problem A = Adᵀ, B = Cᵀ, Q = Qd (the same R):
/// substituting gives Ad X Adᵀ − X − Ad X Cᵀ (R + C X Cᵀ)⁻¹ C X Adᵀ + Qd = 0, so
/// P = X, the filter gain is the transpose of the control gain (K_filter = K_controlᵀ)
/// and Ad − K_filter C = (A − B K_control)ᵀ has the same eigenvalues.
///
/// ## Scaling and checks (both forms)
/// The equation is homogeneous in (X, Q, R), so it is solved for X/ρ with (Q/ρ, R/ρ),
/// ρ = max diag R, and in a diagonally scaled state x = S z (S = diag(s), s_i powers
/// of two, exact in floating point):
///   A_z = S⁻¹ A S,  B_z = S⁻¹ B,  Q_z = S Q S,  X = S⁻¹ X_z S⁻¹,
/// first with s balancing A (balance_diagonal, controllers/linalg.hpp), then once
/// more with s_i = 2^round(−½ log2(X_ii/ρ)) (a unit diagonal of X_z) when that
/// changes s; the solution with the smaller residual is kept. It is checked in the
/// ORIGINAL coordinates:
///   - SB02OD INFO == 0 and the n leading generalised eigenvalues inside the unit
///     circle;
///   - relative residual, with S_R = R + Bᵀ X B and L = Aᵀ X B S_R⁻¹,
///       ‖Aᵀ X A − L S_R Lᵀ + Q − X‖_F / (‖X‖_F + ‖Aᵀ X A‖_F + ‖L S_R Lᵀ‖_F + ‖Q‖_F)
///     ≤ kDareResidualTolerance;
///   - A − B K Schur stable;
///   - X positive semidefinite (no diagonal entry below −1e-9 max|X_ii|, smallest
///     eigenvalue of the unit-diagonal scaling ≥ −1e-9).
/// Any failure throws pztsim::NumericalError naming the failed check; inputs of the
/// wrong shape or with non-finite entries, or R not symmetric positive definite,
/// throw std::invalid_argument. Messages start with the function's name and use the
/// symbols of its form (A, B, Q, X, A - B K; or Ad, C, Qd, P, Ad - K C).

#include <Eigen/Dense>

namespace pztsim {

/// Largest accepted relative DARE residual (see the file comment for the norm).
inline constexpr double kDareResidualTolerance = 1e-9;

struct DareSolution {
  Eigen::MatrixXd X;    ///< stabilising solution (symmetric, positive semidefinite)
  double residual_rel;  ///< relative residual in the original coordinates
  double rcond;         ///< SB02OD's reciprocal condition estimate
};

/// Control form: Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0 for the stabilising
/// X (A n×n, B n×m, Q n×n symmetric ≥ 0, R m×m symmetric > 0; the symmetric parts of
/// Q and R are used). Argument order as MATLAB's dare(A, B, Q, R).
DareSolution solve_dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                        const Eigen::MatrixXd& R);

/// Filter form: P = Ad P Adᵀ − Ad P Cᵀ (C P Cᵀ + R)⁻¹ C P Adᵀ + Qd for the stabilising
/// P (returned as DareSolution::X), solved as the control form of (Adᵀ, Cᵀ, Qd, R).
DareSolution solve_filter_dare(const Eigen::MatrixXd& Ad, const Eigen::MatrixXd& C, const Eigen::MatrixXd& Qd,
                               const Eigen::MatrixXd& R);

/// The control gain K = (R + Bᵀ X B)⁻¹ Bᵀ X A of u_k = −K x_k (m×n) for a solution X.
Eigen::MatrixXd dare_gain(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& R,
                          const Eigen::MatrixXd& X);

}  // namespace pztsim
