#pragma once
/// \file
/// Variance-based sensitivity: first-order and total Sobol indices of one output from
/// a Saltelli design (the study method `saltelli`, docs/montecarlo.md), with bootstrap
/// percentile intervals.
///
/// Indices (Sobol' 1993, "Sensitivity estimates for nonlinear mathematical models",
/// Math. Model. Comput. Exp. 1, 407–414; Homma and Saltelli 1996, "Importance measures
/// in global sensitivity analysis of nonlinear models", Reliab. Eng. Syst. Saf. 52,
/// 1–17). For Y = f(X_1, …, X_k) with independent inputs and V = Var Y,
///   S_i  = Var(E[Y | X_i]) / V                  (first order: the share of X_i alone),
///   ST_i = E[Var(Y | X_~i)] / V                 (total: X_i with all its interactions),
/// X_~i being every input but X_i. 0 ≤ S_i ≤ ST_i ≤ 1, Σ S_i ≤ 1, equal to 1 for an
/// additive f; ST_i − S_i is the share of the interactions of X_i.
///
/// Design (Saltelli 2002, "Making best use of model evaluations to compute sensitivity
/// indices", Comput. Phys. Commun. 145, 280–297; Saltelli et al. 2010, "Variance
/// based sensitivity analysis of model output. Design and estimator for the total
/// sensitivity index", Comput. Phys. Commun. 181, 259–270). Two independent N × k
/// matrices of inputs A and B (row j: base point j) and, for each parameter i, A_B^i:
/// A with its column i taken from B. The model is run on every row: N·(k + 2) runs. A
/// study lays them out as groups of k + 2 consecutive samples, one group per base
/// point (SaltelliLayout below):
///   sample s = j·(k + 2) + b,  j = ⌊s / (k + 2)⌋ the base point, b = s mod (k + 2):
///   b = 0: A_j,   b = 1: B_j,   b = 2 + m: (A_B^m)_j,
/// so that a prefix of whole groups (a partial or resumed file) is the design of fewer
/// base points. A_j and B_j are the first k and the last k coordinates of point j of the
/// digitally shifted Sobol sequence of dimension 2k (core/sampling.hpp,
/// SampleDesign::sobol(seed, N, 2k)): the two halves of one low-discrepancy point set,
/// the quasi-random construction of Saltelli et al. 2010.
///
/// Estimators. With f_A,j = f(A_j), f_B,j = f(B_j), f_i,j = f((A_B^i)_j), j = 0 … N − 1:
///   f̄    = (1/(2N)) Σ_j (f_A,j + f_B,j),
///   V    = (1/(2N − 1)) Σ_j ((f_A,j − f̄)² + (f_B,j − f̄)²)
///          (the unbiased sample variance of the 2N values of A and B pooled),
///   S_i  = (1/N) Σ_j (f_B,j − f̄)(f_i,j − f_A,j) / V
///          (Saltelli et al. 2010, table 2 (b), with f_B centred by f̄; its numerator is
///          unbiased for Var(E[Y | X_i]): E[f_B f_i] − E[f_B] E[f_A] = Cov(f_B, f_i), as
///          f_B and f_A are independent and f_B and f_i share X_i only. The centring
///          leaves the expectation alone, since E[f_i − f_A] = 0, up to the O(1/N) of f̄
///          being estimated, but removes a variance that grows with the square of the
///          mean of Y: uncentred, the index of a settling time of 3 ms ± 0.1 ms had
///          bootstrap intervals wider than [−1, 2] at N = 256. SALib standardises the
///          output before the same estimator for this reason),
///   ST_i = (1/(2N)) Σ_j (f_A,j − f_i,j)² / V
///          (Jansen 1999, "Analysis of variance designs for model output", Comput.
///          Phys. Commun. 117, 35–43; Saltelli et al. 2010, table 2 (f), the estimator
///          they recommend; its numerator is unbiased for E[Var(Y | X_~i)]).
/// Sums run in index order in double; V is computed with its mean first (two passes).
/// The estimates are not clamped: at small N, S_i may be slightly negative for an
/// input without influence, or S_i > ST_i.
///
/// Intervals: the percentile bootstrap over base points (Archer, Saltelli and Sobol'
/// 1997, "Sensitivity measures, ANOVA-like techniques and the use of bootstrap",
/// J. Statist. Comput. Simul. 58, 99–120; Efron and Tibshirani 1993, ch. 13). Resample
/// r = 0 … R − 1 draws N base indices with replacement,
///   j*_r,t = ⌊N · b_r,t / 2⁶⁴⌋,  b_r,t = RandomStream(seed, r, bootstrap stream).bits(t),
/// t = 0 … N − 1, the bootstrap stream being design_stream(sensitivity_bootstrap, 0)
/// (core/sampling.hpp: a stream of its own, apart from the designs' and from the per-run
/// streams of the same seed); the multiply-shift map is uniform on [0, N) to a relative
/// bias below N/2⁶⁴. Each resample takes whole groups (f_A, f_B and every f_i of a base
/// point together) and recomputes f̄, V, S_i and ST_i from them as above. With
/// confidence c, the interval of each index is
///   [P_{100(1−c)/2}, P_{100(1+c)/2}]
/// of its R resampled values (core/statistics.hpp percentile, Hyndman–Fan definition
/// 7). A resample whose pooled variance is 0 (every drawn value equal: possible only when
/// most outputs coincide) has no indices and is left out; SobolIndices::resamples counts
/// those kept. With R = 0, or when every resample is left out, the intervals are NaN.
/// The result is a pure function of (f_A, f_B, f_i, R, seed, c). The bootstrap treats
/// base points as independent: for Sobol points, whose errors are smaller than those of
/// independent points, the intervals are conservative.
///
/// Errors: std::invalid_argument "sobol_indices: parameter KEY = VALUE violates RULE"
/// (core/checks.hpp) for N < 2 (KEY "N", the size of f_a), f_b or f_ab[i] of another
/// size, no parameter (f_ab empty), a non-finite value (KEY "f_a[j]", "f_b[j]",
/// "f_ab[i][j]"), resamples < 0, confidence outside (0, 1), and V = 0 (KEY "variance":
/// every output of A and B equal, the indices are undefined).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/sampling.hpp"
#include "core/statistics.hpp"

namespace pztsim {

/// The indices of one parameter, with their bootstrap intervals.
struct SobolIndex {
  double first = 0, total = 0;
  Interval first_interval, total_interval;
};

struct SobolIndices {
  std::vector<SobolIndex> index;   ///< one per parameter, in the order of f_ab
  double variance = 0;             ///< V of the pooled f_A and f_B (1/(2N − 1))
  std::uint64_t base_samples = 0;  ///< N
  int resamples = 0;               ///< bootstrap resamples kept (R, less any of zero variance)
  double confidence = 0.95;
};

/// First-order and total indices with bootstrap intervals. f_a, f_b: the N outputs of
/// A and B; f_ab: k spans, each of N values, f_ab[i][j] = f((A_B^i)_j).
SobolIndices sobol_indices(std::span<const double> f_a, std::span<const double> f_b,
                           const std::vector<std::span<const double>>& f_ab, int resamples = 1000,
                           std::uint64_t seed = 0, double confidence = 0.95);

/// Where a sample of a Saltelli study sits in its design (see the file comment): N base
/// points of k + 2 samples each.
struct SaltelliLayout {
  std::uint64_t base_samples = 0;  ///< N
  std::size_t parameters = 0;      ///< k

  static constexpr int kBlockA = 0;
  static constexpr int kBlockB = 1;
  /// The block of A_B^m: 2 + m.
  static constexpr int block_ab(std::size_t m) { return 2 + static_cast<int>(m); }

  /// k + 2, the samples per base point.
  std::uint64_t group_size() const { return parameters + 2; }
  /// N·(k + 2), the samples of the study.
  std::uint64_t samples() const { return base_samples * group_size(); }
  /// j = ⌊sample / (k + 2)⌋: the base point of a sample.
  std::uint64_t group(std::uint64_t sample) const { return sample / group_size(); }
  /// b = sample mod (k + 2): 0 for A, 1 for B, 2 + m for A_B^m.
  int block(std::uint64_t sample) const { return static_cast<int>(sample % group_size()); }
  /// The sample of base point j, block b: j·(k + 2) + b.
  std::uint64_t sample(std::uint64_t j, int b) const { return j * group_size() + static_cast<std::uint64_t>(b); }
  /// The whole groups among the first `done` samples: the base points of a prefix.
  std::uint64_t complete_groups(std::uint64_t done) const { return std::min(done / group_size(), base_samples); }
};

/// The uniforms u (size k) of Saltelli sample `sample`, from the design `base` of
/// dimension 2k (SampleDesign::sobol(seed, N, 2k) in a study): with p = base.point(j),
/// j = ⌊sample / (k + 2)⌋, column c of block b is
///   A (b = 0): p_c,   B (b = 1): p_{k+c},   A_B^m (b = 2 + m): p_{k+c} if c = m, else p_c.
/// Throws std::invalid_argument when base.dimension() ≠ 2·u.size() or j ≥ base.samples().
void saltelli_point(const SampleDesign& base, std::uint64_t sample, std::span<double> u);

}  // namespace pztsim
