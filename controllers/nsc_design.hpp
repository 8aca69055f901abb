#pragma once
/// \file
/// Nested switching control (NSC) design of Zheng & Fu, Section 3, for a design
/// model of any order n.
///
/// Sign convention. The design model is in POSITIVE-gain form
///   ẋ_p = A x_p + B̃ σ_p(ũ),   y = C x_p,
/// with (A, B̃) stabilisable; A need not be Hurwitz (integrating models, such as the
/// double integrator of a fast positioning stage, are designed as any other). The paper's (35) enters the input with −b̃
/// (DC gain −1.027). Flipping the sign of B̃ flips H of (4) and every gain K_ρ and leaves P̄_ρ, μ_ρ, the sets X_ρ and the
/// closed loop unchanged; use companion_model(a1, a2, +b̃).
///
/// Notation. The paper reuses ρ₀, ρ₁, ρ₂ both for the sector constants of (14),
/// (22) and for the over-saturation levels. Here ρ alone is ALWAYS the
/// over-saturation level; the sector constants are
///   κ₁ = (2+ρ)/(2(1+ρ))  sector_mid,   κ₂ = ρ/(2(1+ρ))  sector_halfwidth,
///   κ₀ = κ₂/κ₁ = ρ/(2+ρ) sector_ratio.
///
/// Design steps (Section 3.1–3.4), all in SI units:
///   the steady state of the step from [A B̃; C 0]·[x_r; u_r] = [0; y_r],
///   H = u_r / y_r (for a Hurwitz A this is −(C A⁻¹ B̃)⁻¹ of (4), and x_r = −A⁻¹ B̃ H y_r;
///   a double integrator has H = 0); no solution (a zero at s = 0) is a DesignError;
///   ū_s = ū − |H y_r| (5),  B = B̃ ū_s (7),  x(0) = x_p0 − x_r with x_p0 = 0 (34);
///   for each level ρ: R = r/(1−κ₀²), G = B R⁻¹ Bᵀ, P̄_ρ from (21) (solve_care),
///   K_ρ = −κ₁⁻¹ r⁻¹ Bᵀ P̄_ρ (23), μ_ρ = r / ((1−κ₀) √(Bᵀ P̄_ρ B)) (24),
///   X_ρ = {x : xᵀ P̄_ρ x ≤ μ_ρ²} (20).
/// On the boundary of X_ρ the largest |K_ρ x| = μ_ρ √(K_ρ P̄_ρ⁻¹ K_ρᵀ) = 1 + ρ, so the
/// over-saturation bound (11) is tight.
///
/// Q̄ from (ω, ζ) (companion models only) is Q̄ = r·diag(q1, q2) with q1, q2 from
/// (37), (38) and b = b̃ ū_s; for r = 1 (the paper's choice (33)) this is (36)–(38)
/// exactly, and for any r it keeps the ρ = 0 poles at (−ζ ± j√(1−ζ²)) ω.
///
/// ρ_N (step 4) is found for any n as the least root of
///   f(ρ) = x0ᵀ P̄_ρ x0 / μ_ρ² − 1
/// (f(0) > 0 when (49) holds; for a Hurwitz A, f → −∞ as ρ → ∞ because μ_ρ → ∞
/// while P̄_ρ tends to the Lyapunov solution, and for a double integrator
/// x0ᵀP̄_ρx0/μ_ρ² still falls like 1/ρ; for an exponentially unstable A it may level
/// off, the sets X_ρ staying inside the bounded null-controllable region): an upper
/// bracket is grown geometrically from ρ = 1/8 by factors of 2 up to 1e12 (beyond:
/// DesignError "step", x(0) outside every X_ρ) and the root refined by a
/// safeguarded Illinois iteration to ~1e-13 relative. The root ρ* is then rounded up,
///   ρ_N = ρ* (1 + rho_margin) + kRhoAbsoluteFloor,
/// and x0 is required to be strictly inside X_N (DesignError otherwise). With
/// DesignSpec::rho_n the outer level is that ρ instead (x0 must lie inside X_N).
///
/// Checks reported in Design::checks (name → meaning; Check::Severity says how a
/// failure reads). Failing (39), (40) and the input checks throw DesignError
/// instead, unless DesignSpec::warn_only (checks: warn), which reports (39) and
/// (40) as failed warning checks; a check that does not apply to the model is
/// reported passed with a detail starting "not applicable".
///   eq39_omega          (39) ω > √|a1|  (Q̄ from ω, ζ)
///   eq40_zeta           (40) 0 < ζ ≤ 1 and ζ² > (2a1 + a2²)/(4ω²) + 0.5
///   eq49_x0_outside_X0  (49) x0ᵀ P̄_0 x0 > μ_0². NOT an error when it fails (and
///                       increase_omega is false): the design is then the single
///                       LQ level 0 and no switching happens.
///   riccati_residual    max over levels of solve_care's relative residual ≤ kCareResidualTolerance
///   P_positive_definite every P̄_i ≻ 0 (Cholesky; the smallest eigenvalue of the
///                       unit-diagonal scaling D P̄_i D, D = diag(P̄_ii^-1/2), is reported)
///   eq30_P_increasing   (30) P̄_{i+1} − P̄_i ≻ 0: smallest generalised eigenvalue λ of
///                       (P̄_{i+1} − P̄_i) v = λ P̄_i v is > −kMatrixOrderTolerance
///   lemma1_nested       Lemma 1: X_i ⊂ X_{i+1} ⇔ P̄_i/μ_i² − P̄_{i+1}/μ_{i+1}² ⪰ 0,
///                       smallest generalised eigenvalue relative to P̄_i/μ_i²
///                       ≥ −kMatrixOrderTolerance
///   closed_form_41_48   2nd-order companion models with diagonal Q̄: max over
///                       levels of max_ij |ΔP_ij|/√(P_ii P_jj), of the relative K and μ
///                       difference between the CARE and (41)–(48) ≤ kClosedFormTolerance
///   x0_inside_XN        x0 strictly inside the outermost set (guard < 0). For the
///                       `lq` baseline (levels_only_zero) this only reports whether
///                       x0 ∈ X_0 and does not fail the design.

#include <Eigen/Dense>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace pztsim::nsc {

/// Tolerance of the eq30_P_increasing and lemma1_nested eigenvalue checks.
inline constexpr double kMatrixOrderTolerance = 1e-9;
/// Tolerance of the closed_form_41_48 check.
inline constexpr double kClosedFormTolerance = 1e-8;
/// Absolute floor added when rounding ρ* up to ρ_N.
inline constexpr double kRhoAbsoluteFloor = 1e-12;

struct DesignModel {
  Eigen::MatrixXd A;     ///< n×n, (A, B) stabilisable
  Eigen::VectorXd B;     ///< B̃, n
  Eigen::RowVectorXd C;  ///< 1×n
};

/// 2nd-order companion model [[0,1],[a1,a2]], B=[0;b_tilde], C=[1,0];
/// state [position m, velocity m/s]. Pass b_tilde > 0 for the positive-gain form.
DesignModel companion_model(double a1, double a2, double b_tilde);

struct DesignSpec {
  std::optional<double> omega;       ///< rad/s — Q̄ from (36)–(38), 2nd-order companion models only
  std::optional<double> zeta;        ///< dimensionless
  std::optional<Eigen::MatrixXd> Q;  ///< explicit Q̄ (n×n, symmetric positive definite, SI units) instead of omega/zeta
  double r = 1.0;
  std::vector<double> interim_rho;  ///< explicit interim levels, each strictly inside (0, rho_N)
  int interim_count = 0;            ///< or: this many interim levels, evenly spaced in ρ on (0, rho_N)
  bool levels_only_zero = false;    ///< true for the `lq` baseline: only level 0, no bracketing
  bool increase_omega = false;      ///< the paper's "increase ω until (49) holds" loop
  double omega_growth = 1.01;       ///< factor per iteration of that loop
  int omega_max_iterations = 1000;
  double rho_margin = 1e-8;  ///< ρ_N = rho_star*(1+rho_margin) + kRhoAbsoluteFloor, so x(0) is strictly inside X_N
  /// ρ_N given instead of the least root (step 5 of Section 3.4 allows a larger one,
  /// as the paper's ρ₁ = 13); x(0) must lie strictly inside X_N.
  std::optional<double> rho_n;
  /// checks: warn — a violated (39) or (40) is reported as a warning check instead of
  /// a DesignError (they are sufficient, not necessary, for a stabilising CARE solution).
  bool warn_only = false;
};

struct Level {
  double rho;                       ///< over-saturation level ρ^(i), ρ^(0) = 0
  Eigen::MatrixXd P;                ///< P̄_ρ of (21), SI
  Eigen::RowVectorXd K;             ///< K_ρ of (23), normalised input (u = K x, |u| ≤ 1 is the linear range)
  Eigen::RowVectorXd K_physical;    ///< ū_s · K, in plant-input units per state unit
  double mu;                        ///< μ_ρ of (24), dimensionless
  double sector_mid, sector_ratio;  ///< κ₁, κ₀
};

struct Check {
  /// How a failed check reads: `required` is a property the design must have (a
  /// failure is a defect, shown FAIL); `warning` a requirement relaxed by the
  /// design option checks: warn (shown warn); `info` a condition that only
  /// describes the design (shown info when it does not hold: (49) failing means a
  /// single level, not an error).
  enum class Severity { required, warning, info };
  std::string name;
  bool passed;
  std::string detail;
  Severity severity = Severity::required;
};

/// "pass" for a passed check, else "FAIL", "warn" or "info" by its severity.
inline const char* check_label(const Check& c) {
  if (c.passed) return "pass";
  switch (c.severity) {
    case Check::Severity::required:
      return "FAIL";
    case Check::Severity::warning:
      return "warn";
    case Check::Severity::info:
      return "info";
  }
  return "FAIL";
}

struct Design {
  double step;         ///< y_r, m
  double H;            ///< (4): H = −(C A⁻¹ B̃)⁻¹
  double u_bar;        ///< m, input saturation level σ_p
  double u_s_bar;      ///< (5): ū − |H y_r|
  double omega, zeta;  ///< NaN when Q̄ was given explicitly; omega is the value actually used (after the increase loop)
  Eigen::MatrixXd Q;
  double r;
  Eigen::MatrixXd B;          ///< normalised B = B̃ ū_s of (7), n×1
  Eigen::VectorXd x_r;        ///< −A⁻¹ B̃ H y_r
  Eigen::VectorXd x0;         ///< (34): x(0) = x_p0 − x_r with x_p0 = 0
  std::vector<Level> levels;  ///< innermost first: levels[0].rho == 0, strictly increasing ρ
  int initial_level;  ///< index of the innermost level whose set contains x0 (guard ≤ 0); the outermost if none does
  double rho_star;    ///< unrounded least root of x0ᵀP̄_ρx0 = μ_ρ² (NaN for a single-level design)
  std::vector<Check> checks;  ///< see the file comment
};

/// Carries out the design. Throws pztsim::DesignError for data that cannot be
/// designed for (ū_s ≤ 0, (39)/(40) violated, Q̄ not SPD, interim ρ outside
/// (0, ρ_N), ω/ζ on a non-companion model, (A, B) not stabilisable, no steady state,
/// x(0) outside every X_ρ, ...; DesignError::parameter() names the input to blame),
/// and pztsim::NumericalError when a Riccati solve fails.
Design design(const DesignModel& model, double u_bar, double y_r, const DesignSpec& spec);

/// V_i(x) − μ_i² : the guard of level i (negative strictly inside X_i).
double level_guard(const Level& level, const Eigen::VectorXd& x_e);

/// Finds a root of f in [lo, hi] with f(lo), f(hi) of opposite signs (or one of them
/// zero) by the Illinois variant of regula falsi, with a bisection step whenever
/// the bracket has not halved in three steps. Stops when the bracket is narrower
/// than rel_tol·max(|lo|,|hi|) + abs_tol or f is exactly zero. Throws
/// std::invalid_argument if [lo, hi] does not bracket a sign change.
double find_root_bracketed(const std::function<double(double)>& f, double lo, double hi, double rel_tol = 1e-13,
                           double abs_tol = 0.0);

}  // namespace pztsim::nsc
