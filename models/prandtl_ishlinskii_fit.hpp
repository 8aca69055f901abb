#pragma once
/// \file
/// A Prandtl–Ishlinskii operator fitted to a Bouc-Wen stage (docs/models.md,
/// "prandtl_ishlinskii_pzt", fit): the shape (w0, r_i, w_i) of models/prandtl_ishlinskii.hpp
/// for which d·(w0 V + Σ w_i F_{r_i}[V]) reproduces the Bouc-Wen stroke d·V − h of
/// models/bouc_wen.hpp, with the same d.
///
/// Procedure
/// 1. Thresholds: m operators equally spaced over the half range R = (V_max − V_min)/2,
///    at the midpoints of m equal cells:  r_i = (i − 1/2)·R/m,  i = 1…m. (A play of
///    threshold r changes only after a reversal of at least 2r, so thresholds beyond R
///    never act inside the range; the linear term w0 stands for the threshold 0.)
/// 2. Conditioning signal (rate independence makes only its turning points matter):
///    from the centre c = (V_min + V_max)/2, with h = 0 and every z_i = c, the turning
///    points V_max, V_min (a first full cycle that erases both models' initial states,
///    not fitted), V_max, V_min (the major loop) and then `minor_turns` turning points
///    of a decaying sine c + (−1)^(k+1)·R·ρ^k, k = 1, 2, … (nested minor loops, ρ =
///    decay). Every monotone segment is sampled uniformly with spacing ≤ dv; the fit
///    uses the samples from the first arrival at V_min onwards.
/// 3. Reference: the Bouc-Wen stroke at the samples from bouc_wen_stroke(), an
///    integration independent of the PI model: for n = 1 the exact solution of
///    dh/dV = α d − β sgn(ΔV) h − γ |h| on each monotone step (piecewise exponential
///    in V, through h = 0 where the branch changes), for n ≠ 1 classical RK4 in V with
///    steps of at most 0.01 V.
/// 4. Weights: nonnegative least squares (Lawson & Hanson, "Solving Least Squares
///    Problems", 1974, ch. 23, algorithm NNLS) of the rows
///       [V_k, z_1,k … z_m,k] · [w0, w_1 … w_m]ᵀ ≈ x_BW,k / d       (volts),
///    the z_i,k from apply_prandtl_ishlinskii on the whole signal. Nonnegative weights
///    keep the operator monotone and its closed-form inverse valid; the fit rejects a
///    result with w0 = 0 (NumericalError).
///
/// Measured for the default stage (BoucWenParams{}, −20…120 V, the defaults below;
/// tests/models/test_prandtl_ishlinskii.cpp): see docs/models.md.

#include <Eigen/Dense>
#include <cstddef>
#include <span>
#include <vector>

#include "models/bouc_wen.hpp"
#include "models/prandtl_ishlinskii.hpp"

namespace pztsim {

struct PrandtlIshlinskiiFitOptions {
  int operators = 16;    ///< m, ≥ 1
  double v_min = -20.0;  ///< V, lower end of the voltage range (the amplifier's)
  double v_max = 120.0;  ///< V, upper end, > v_min
  double decay = 0.7;    ///< ρ in (0, 1): ratio of successive minor-loop amplitudes
  int minor_turns = 8;   ///< turning points of the decaying part, ≥ 0
  double dv = 0.25;      ///< V, sample spacing along the signal, in (0, R]
};

struct PrandtlIshlinskiiFit {
  PrandtlIshlinskiiOperator op;  ///< the fitted shape (thresholds as in step 1)
  double d = 0.0;                ///< m/V, the Bouc-Wen stage's d
  std::vector<double> v;         ///< V, the conditioning signal's samples (all of them)
  std::size_t first_fitted = 0;  ///< index of the first sample in the fit
  double rms_error = 0.0;        ///< m, RMS of PI − Bouc-Wen stroke over the fitted samples
  double max_error = 0.0;        ///< m, largest |PI − Bouc-Wen| over the fitted samples
};

/// Checks the options (who "fit_prandtl_ishlinskii"); SimulationError naming the
/// option, its value and the rule.
void validate(const PrandtlIshlinskiiFitOptions& o, const std::string& who);

/// The samples of the conditioning signal of step 2; *first_fitted (when not null) is
/// the index of the first arrival at v_min.
std::vector<double> conditioning_signal(const PrandtlIshlinskiiFitOptions& o, std::size_t* first_fitted = nullptr);

/// Fits the operator to the Bouc-Wen stage `bw` (validated by validate_bouc_wen, who
/// "fit_prandtl_ishlinskii") as described above.
PrandtlIshlinskiiFit fit_prandtl_ishlinskii(const BoucWenParams& bw, const PrandtlIshlinskiiFitOptions& o = {});

/// PrandtlIshlinskiiParams with d and the operator of the fit (other members default).
PrandtlIshlinskiiParams prandtl_ishlinskii_params(const PrandtlIshlinskiiFit& fit);

/// The Bouc-Wen stroke x_k = d V_k − h_k (m) along the samples V_k, from h = h0 at the
/// first sample, each step a monotone move (step 3 above).
std::vector<double> bouc_wen_stroke(const BoucWenParams& p, std::span<const double> v, double h0 = 0.0);

/// argmin ‖A x − b‖₂ subject to x ≥ 0, by Lawson and Hanson's active-set algorithm.
/// An index is added to the passive set while its gradient component (Aᵀ(b − A x))_j
/// exceeds 10·ε·max(rows, cols)·‖A‖₁·‖b‖_∞; each passive least-squares problem is
/// solved by column-pivoted QR. Throws NumericalError when A and b do not match or
/// after 30·cols + 30 passive solves without convergence.
Eigen::VectorXd nonnegative_least_squares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b);

}  // namespace pztsim
