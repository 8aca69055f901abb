#pragma once
/// \file
/// SISO transfer functions and their checked state-space realisations.
///
///   G(s) = N(s) / D(s) = (b_0 sⁿ + b_1 sⁿ⁻¹ + … + b_n) / (a_0 sⁿ + a_1 sⁿ⁻¹ + … + a_n),
///
/// coefficients in DESCENDING powers of s, SI units (s in rad/s). Leading zeros of
/// the numerator are dropped; the denominator's leading coefficient a_0 must be
/// nonzero. Only proper G (deg N ≤ deg D) is accepted. The stored polynomials are
/// normalised by a_0, so the stored denominator is monic:
///   D(s) = sⁿ + α_1 sⁿ⁻¹ + … + α_n,   N(s) = β_0 sⁿ + β_1 sⁿ⁻¹ + … + β_n
/// (the numerator padded with leading zeros to degree n).
///
/// Zeros/poles/gain form: G(s) = k ∏(s − z_i) / ∏(s − p_j). Complex roots must come
/// in conjugate pairs (matched to 1e-12 relative); they are multiplied out pairwise
/// as s² − 2 Re(p) s + |p|², so the coefficients are real by construction.
///
/// Realisations (n states), with d = β_0 the direct feedthrough and
/// c_i = β_i − β_0 α_i (i = 1..n) the strictly proper part's numerator:
/// - controllable canonical (phase-variable) form, w = u / D(s):
///     x_k = w^(k−1) (k = 1..n),  ẋ_k = x_{k+1} (k < n),
///     ẋ_n = −α_n x_1 − α_{n−1} x_2 − … − α_1 x_n + u,
///     y = c_n x_1 + c_{n−1} x_2 + … + c_1 x_n + d u;
/// - observable canonical form, the transpose (A_o = A_cᵀ, B_o = C_cᵀ, C_o = B_cᵀ):
///     ẋ_1 = −α_n x_n + c_n u,  ẋ_k = x_{k−1} − α_{n−k+1} x_n + c_{n−k+1} u (k ≥ 2),
///     y = x_n + d u.
/// Every realisation is checked: C (sI − A)⁻¹ B + D must equal N(s)/D(s) to 1e-9
/// relative at s = 0 (when N(0) ≠ 0 and D(0) ≠ 0) and at up to 8 points s = jω, ω swept
/// geometrically from 1e-3 ω_c to 1e2 ω_c, where ω_c = max_k |α_k|^(1/k) bounds the
/// pole magnitudes (1 rad/s when every α_k is 0). Points where N(s) or D(s) is
/// ill-conditioned (Σ|coefficient|·|s|^power > 1e4 |value|: near a zero or a pole)
/// are skipped; at least 3 points must remain. Any mismatch throws SimulationError.
/// sI − A is solved after an exact diagonal balancing by powers of two (the LAPACK
/// dgebal idea), so the spread of canonical-form coefficients does not spoil the
/// check, which still tests the very matrices returned.

#include <complex>
#include <memory>
#include <string>
#include <vector>

#include "models/state_space.hpp"

namespace pztsim {

enum class CanonicalForm { Controllable, Observable };

class TransferFunction {
 public:
  /// From coefficients in descending powers of s. Throws SimulationError on an empty
  /// or non-finite list, a zero leading denominator coefficient, or deg N > deg D.
  static TransferFunction from_coefficients(std::vector<double> num, std::vector<double> den);
  /// G(s) = k ∏(s − z_i)/∏(s − p_j). Throws SimulationError on non-finite values,
  /// complex roots without their conjugate, or more zeros than poles.
  static TransferFunction from_zpk(const std::vector<std::complex<double>>& zeros,
                                   const std::vector<std::complex<double>>& poles, double gain);

  int order() const { return static_cast<int>(den_.size()) - 1; }
  /// True when β_0 = 0 (no direct feedthrough).
  bool strictly_proper() const { return num_.front() == 0.0; }
  /// Normalised numerator β_0..β_n (padded to degree n), descending powers.
  const std::vector<double>& numerator() const { return num_; }
  /// Normalised monic denominator 1, α_1..α_n, descending powers.
  const std::vector<double>& denominator() const { return den_; }

  /// N(s)/D(s) by Horner's rule on the normalised polynomials.
  std::complex<double> evaluate(std::complex<double> s) const;
  /// The characteristic frequency ω_c above, rad/s.
  double characteristic_frequency() const;

  /// The realisation in `form`, checked against N(s)/D(s) (see above).
  StateSpaceModel realise(CanonicalForm form = CanonicalForm::Controllable) const;

 private:
  TransferFunction(std::vector<double> num, std::vector<double> den);
  std::vector<double> num_, den_;
};

/// Options of a transfer-function block. The states of a canonical form are not
/// positions, so their typical magnitudes (which set the absolute tolerances) default
/// to scales derived from the poles, erring small (a too small typical magnitude only
/// costs steps, a too large one loosens the error control). With ω_min the smallest
/// nonzero pole magnitude (1 rad/s if there is none):
///   controllable form: typical(x_k) = typical(x_1) · ω_min^(k−1), with
///                      typical(x_1) = input_typical / |α_n| (the DC value of w = u/D),
///                      or input_typical / ω_min^n when α_n = 0;
///   observable form:   typical(x_k) = output_typical · ω_min^(n−k)   (x_n = y − d u).
/// `states`, when not empty, overrides names, units and typical magnitudes.
struct TransferFunctionOptions {
  CanonicalForm form = CanonicalForm::Controllable;
  double input_typical = 1e-6;   ///< typical |u|, in input_unit
  double output_typical = 1e-6;  ///< typical |y|, in output_unit
  std::string input_unit = "m";
  std::string output_unit = "m";
  std::vector<StateDecl> states;
};

/// A StateSpace block (kind "state_space", ports "u" → "y", "x") realising `tf`; its
/// states are named x1..xn (unit left empty: canonical-form states mix powers of s)
/// unless options.states says otherwise.
std::shared_ptr<StateSpace> make_transfer_function_block(std::string name, const TransferFunction& tf,
                                                         const TransferFunctionOptions& options = {});

}  // namespace pztsim
