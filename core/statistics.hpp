#pragma once
/// \file
/// Statistics of Monte Carlo studies (the study summary and the report command use this
/// one module).
///
/// Percentile (Hyndman and Fan 1996, definition 7; NumPy's and R's default, Excel's
/// PERCENTILE.INC). For the sample sorted ascending, x_(0) ≤ … ≤ x_(n−1), and p ∈ [0, 100]:
///   h = (n − 1)·p/100,  k = ⌊h⌋,  f = h − k,
///   P_p = x_(k) + f·(x_(k+1) − x_(k))       (P_p = x_(k) when f = 0),
/// so P_0 is the minimum, P_100 the maximum, P_50 the usual median, and the result varies
/// continuously with p. Chosen because it is the default of the tools a reader checks a
/// report with (numpy.percentile, R's quantile), is exact at the data points and needs
/// no extrapolation beyond the sample range. The sample is copied and sorted; ±∞ entries
/// are allowed (an infinite neighbour gives ±∞ when f > 0), NaN is rejected: a failed
/// run must be left out, or counted as censored, by the caller, not silently dropped.
///
/// Right censoring. An Observation {value, censored = true} is a run whose quantity was
/// not reached before value (a run that did not settle within the duration T is
/// {T, true}: its settling time is above T, possibly +∞). Censored observations are
/// ranked above every uncensored one, so every censored value must be ≥ every uncensored
/// value (as with one common duration); otherwise the order is unknown and the call
/// throws. The percentile is definition 7 over the order statistics with each censored
/// entry replaced by its censoring value; when an order statistic that carries weight
/// in the interpolation (x_(k), and x_(k+1) when f > 0) is censored, the result is
/// {value, censored = true}: the true percentile lies above value (definition 7 is
/// increasing in each order statistic), and value is the tightest such bound (for a rank
/// wholly among the censored runs, the least censoring value, i.e. T).
///
/// Wilson score interval for a binomial proportion (Wilson 1927; method 3 of Newcombe
/// 1998), k successes in n trials, confidence c, z = Φ⁻¹(1 − (1 − c)/2) (Boost.Math's
/// normal quantile; 1.959963984540054 for c = 0.95):
///   centre = (k + z²/2)/(n + z²),   half = z·√(k(n − k)/n + z²/4)/(n + z²),
///   [centre − half, centre + half],
/// exactly 0 below for k = 0 and exactly 1 above for k = n, never outside [0, 1]. The
/// width upper − lower is what a sequential study compares with its target to stop.
///
/// Distribution-free confidence interval for the p-th percentile ξ_p (order statistics,
/// e.g. Conover, Practical Nonparametric Statistics, §3.2). With B ~ Binomial(n, p/100)
/// the number of observations ≤ ξ_p, and 1-based ranks X_(1) ≤ … ≤ X_(n), X_(0) = −∞,
/// X_(n+1) = +∞,
///   P(X_(l) ≤ ξ_p < X_(u)) = P(l ≤ B ≤ u − 1)     (any continuous distribution).
/// The ranks are equal-tailed: l the largest in [0, n] with P(B ≤ l − 1) ≤ (1 − c)/2, u the
/// smallest in [1, n + 1] with P(B ≥ u) ≤ (1 − c)/2, so that the coverage is ≥ c; l = 0
/// (u = n + 1) means the sample is too small for a bound below (above) at that level.
/// Binomial probabilities from Boost.Math's binomial distribution. With censored
/// observations the upper bound is +∞ when X_(u) is censored, and a censored X_(l) gives
/// its censoring value as the lower bound (still a valid, conservative bound).
///
/// Mean, minimum, maximum: the plain definitions (the mean summed in sample order).
///
/// Rank correlations (sensitivity of a study's metric to its parameters).
///   Fractional ranks: the values sorted ascending get ranks 1 … n, and a run of ties
///   shares the mean of its ranks (scipy.stats.rankdata's "average").
///   Pearson r = Σ(x − x̄)(y − ȳ) / √(Σ(x − x̄)² Σ(y − ȳ)²), NaN when x or y is constant.
///   Spearman ρ = Pearson r of the ranks of x and y.
///   Partial rank correlation (PRCC; Iman and Conover 1980, Marino et al., J. Theor.
///   Biol. 254, 2008): of parameter j with y, given the other k − 1 parameters: rank
///   every parameter and y; regress the ranks of x_j and of y, each by least squares
///   with an intercept, on the ranks of the other parameters; PRCC_j is the Pearson r
///   of the two residuals. With k = 1 it is Spearman's ρ.
///   p-value of H0 "no correlation" (two-sided), from Student's t with ν degrees of
///   freedom: t = r·√(ν/(1 − r²)), ν = n − 2 for ρ (as scipy.stats.spearmanr), ν = n − 2
///   − (k − 1) for a PRCC with k − 1 parameters partialled out; p = 2·(1 − F_ν(|t|))
///   (Boost.Math's students_t), 0 for |r| = 1, NaN for r NaN or ν < 1.
///   Entries must be finite (a censored run enters with its censoring value: with one
///   common duration, all censored runs tie above the others, as their ranks should).
///
/// Errors: std::invalid_argument "WHO: parameter KEY = VALUE violates RULE"
/// (core/checks.hpp) for an empty sample, a NaN entry (KEY "sample[i]"), p outside
/// [0, 100] ((0, 100) for the interval), confidence outside (0, 1), n < 1, k outside
/// [0, n], or censored values below uncensored ones; for the correlations, samples of
/// unequal length, fewer than 3 values (k + 2 for a PRCC), or a non-finite entry.

#include <cstdint>
#include <span>
#include <vector>

namespace pztsim {

/// One run's value; censored: the true value lies above `value` (right censoring).
struct Observation {
  double value = 0.0;
  bool censored = false;
};

/// A percentile of a sample with censoring; censored: the percentile lies above value.
struct PercentileEstimate {
  double value = 0.0;
  bool censored = false;
};

struct Interval {
  double lower = 0.0;
  double upper = 0.0;
  double width() const { return upper - lower; }
};

/// 1-based ranks of a distribution-free percentile interval, 0 and n + 1 standing for
/// −∞ and +∞, with the exact coverage P(l ≤ B ≤ u − 1).
struct RankInterval {
  std::int64_t lower_rank = 0;
  std::int64_t upper_rank = 0;
  double coverage = 0.0;
};

/// Definition 7 percentile, p ∈ [0, 100].
double percentile(std::span<const double> sample, double p);
/// Definition 7 percentile with right-censored entries (see the file comment).
PercentileEstimate percentile(std::span<const Observation> sample, double p);

/// Wilson score interval of successes / trials at the given confidence.
Interval wilson_interval(std::int64_t successes, std::int64_t trials, double confidence = 0.95);

/// Equal-tailed order-statistic ranks for the p-th percentile, p ∈ (0, 100), of n values.
RankInterval percentile_rank_interval(std::int64_t n, double p, double confidence = 0.95);
/// [X_(l), X_(u)] of the sample for those ranks (−∞ / +∞ where a rank is 0 / n + 1).
Interval percentile_interval(std::span<const double> sample, double p, double confidence = 0.95);
/// The same with censored entries (+∞ above when X_(u) is censored).
Interval percentile_interval(std::span<const Observation> sample, double p, double confidence = 0.95);

double mean(std::span<const double> sample);
double minimum(std::span<const double> sample);
double maximum(std::span<const double> sample);

/// A correlation with its two-sided p-value and degrees of freedom.
struct Correlation {
  double r = 0.0;
  double p_value = 0.0;
  std::int64_t dof = 0;
};

/// Fractional ranks 1 … n (ties share the mean of their ranks).
std::vector<double> fractional_ranks(std::span<const double> x);
/// Pearson's r of equal-length samples; NaN when either is constant.
double pearson(std::span<const double> x, std::span<const double> y);
/// Spearman's ρ with its p-value (n − 2 degrees of freedom).
Correlation spearman(std::span<const double> x, std::span<const double> y);
/// The PRCC of each column of `x` (k columns of n values) with y.
std::vector<Correlation> partial_rank_correlations(const std::vector<std::span<const double>>& x,
                                                   std::span<const double> y);

}  // namespace pztsim
