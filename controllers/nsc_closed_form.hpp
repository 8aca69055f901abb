#pragma once
/// \file
/// Closed forms (36)–(50) of Zheng & Fu for the 2nd-order companion design model
///
///   ẋ = [[0, 1], [a1, a2]] x + [0; b] σ(u),   y = [1 0] x,   b = b̃ ū_s,
///
/// in positive-gain form and with the normalised input of (7) (|u| ≤ 1 is the
/// linear range). Everything is in SI: x = [position m, velocity m/s], b in m/s²,
/// P̄ in m⁻² / (m⁻¹ s) / s², K in m⁻¹ and s/m, μ dimensionless.
///
/// Sector constants of (14), (22) (the paper calls them ρ₁, ρ₂, ρ₀; ρ alone is the
/// over-saturation level here):
///   κ₁ = (2+ρ)/(2(1+ρ))  (sector_mid),  κ₂ = ρ/(2(1+ρ))  (sector_halfwidth),
///   κ₀ = κ₂/κ₁ = ρ/(2+ρ)  (sector_ratio).
///
/// The paper sets r = 1. These functions take a general r > 0 for a diagonal
/// Q̄ = diag(q1, q2): Riccati equation (21) reads
///   Aᵀ P + P A + Q̄ − β/b² · P B Bᵀ P = 0,   β := b² (1 − κ₀²) / r.
/// With Q̄ = r·diag(q1(37), q2(38)) every P below is r times its r = 1 value, the
/// gain is unchanged and μ² scales with r (the sets X_ρ do not change).
///
/// Derivation of the entries of P = [[p1, p2], [p2, p3]] from (21):
///   AᵀP + PA = [[2 a1 p2, p1 + a2 p2 + a1 p3], [·, 2 p2 + 2 a2 p3]],
///   P B Bᵀ P = b² [[p2², p2 p3], [p2 p3, p3²]], so entrywise
///   (1,1):  β p2² − 2 a1 p2 − q1 = 0        → p2 = (a1 + √(a1² + β q1)) / β
///   (1,2):  p1 = β p2 p3 − a2 p2 − a1 p3                                    (42)
///   (2,2):  β p3² − 2 a2 p3 − (2 p2 + q2) = 0 → p3 = (a2 + √(a2² + β(2p2 + q2)))/β (44)
/// (positive roots: the closed loop A − (β/b²) B Bᵀ P has the characteristic
/// polynomial s² + (β p3 − a2) s + (β p2 − a1), Hurwitz iff both coefficients are
/// positive, which the "+" roots give). With q1 = (ω⁴ − a1²)/b² of (37) and r = 1,
///   a1² + β q1 = a1² + (1−κ₀²)(ω⁴ − a1²) = (1−κ₀²) ω⁴ + κ₀² a1²,
/// hence the CORRECTED (43):
///   p2 = (a1 + √((1−κ₀²) ω⁴ + κ₀² a1²)) / (b² (1−κ₀²)).
/// The paper prints −κ₀² a1² under the root; that is wrong for every ρ > 0 (at
/// ρ = 0 the two agree). At ρ = 0, b² p2 = a1 + ω², b² p3 = a2 + 2ζω, giving
/// (46), (48) and b² p1 = 2ζω³ − a1 a2, i.e. (49).

#include <Eigen/Dense>

namespace pztsim::nsc::closed_form {

/// κ₁ = (2+ρ)/(2(1+ρ)), the centre of the optimal sector (14).
double sector_mid(double rho);
/// κ₂ = ρ/(2(1+ρ)), the half-width of the sector (14).
double sector_halfwidth(double rho);
/// κ₀ = κ₂/κ₁ = ρ/(2+ρ) of (22).
double sector_ratio(double rho);

/// q1 of (37): (ω⁴ − a1²)/b². Positive iff (39) ω > √|a1|.
double q1(double omega, double a1, double b);
/// q2 of (38): (4ζ²ω² − 2ω² − 2a1 − a2²)/b². Positive iff ζ² exceeds the bound of (40).
double q2(double omega, double zeta, double a1, double a2, double b);
/// The lower bound of (40) on ζ²: (2 a1 + a2²)/(4 ω²) + 0.5.
double eq40_zeta_squared_bound(double omega, double a1, double a2);

struct Companion {
  double a1;  ///< s⁻²
  double a2;  ///< s⁻¹
  double b;   ///< b̃ ū_s, m/s² per unit of normalised input
};

/// P̄_ρ of (41), (42), corrected (43) in its general-q1 form, (44), for Q̄ = diag(q1, q2).
Eigen::Matrix2d P(const Companion& m, double q1, double q2, double rho, double r = 1.0);
/// P̄_ρ for the pole-placement weights Q̄ = r·diag(q1(37), q2(38)) at (ω, ζ).
Eigen::Matrix2d P_omega_zeta(const Companion& m, double omega, double zeta, double rho, double r = 1.0);
/// K_ρ of (23)/(45): −(1/(κ₁ r)) Bᵀ P̄_ρ = −(b/(κ₁ r)) [p2, p3], normalised input.
Eigen::RowVector2d K(const Companion& m, const Eigen::Matrix2d& P, double rho, double r = 1.0);
/// μ_ρ² from (24): r² / ((1−κ₀)² b² p3). At ρ = 0 and Q̄ from (36)–(38), r = 1 this is (48).
double mu_squared(const Companion& m, const Eigen::Matrix2d& P, double rho, double r = 1.0);
/// (48): μ₀² = 1/(a2 + 2ζω) (r = 1).
double eq48_mu0_squared(double omega, double zeta, double a2);
/// Left side of (49): y_r² (2ζω³ − a1 a2) − b²/(a2 + 2ζω). x(0) = [−y_r, 0] lies
/// outside X_0 iff it is positive.
double eq49_lhs(const Companion& m, double omega, double zeta, double y_r);
/// Right side of (50) minus y_r: (ρ+2)/(2 b √(p1 p3)) − y_r, with P̄_ρ at (ω, ζ).
double eq50_residual(const Companion& m, double omega, double zeta, double y_r, double rho);
/// ρ_N from (50) (root of eq50_residual in ρ > 0), by geometric bracketing and a
/// bracketed root finder to ~1e-13 relative. Requires (49) (else there is no
/// positive root) — throws pztsim::DesignError otherwise.
double eq50_rho_N(const Companion& m, double omega, double zeta, double y_r);

}  // namespace pztsim::nsc::closed_form
