#include "core/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <numeric>

#include "core/checks.hpp"
#include "core/text.hpp"

namespace pztsim {

namespace {

using Policy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;
using BoostNormal = boost::math::normal_distribution<double, Policy>;
using BoostBinomial = boost::math::binomial_distribution<double, Policy>;

constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] void fail(const char* who, const std::string& key, double value, const std::string& rule) {
  throw_violation<std::invalid_argument>(who, key, value, "", rule);
}

[[noreturn]] void fail_integer(const char* who, const std::string& key, std::int64_t value, const std::string& rule) {
  throw_violation<std::invalid_argument>(who, key, std::to_string(value), rule);
}

void check_not_empty(const char* who, std::size_t n) {
  if (n == 0) throw_violation<std::invalid_argument>(who, "sample", "[] (empty)", "at least one value");
}

void check_no_nan(const char* who, std::span<const double> sample) {
  for (std::size_t i = 0; i < sample.size(); ++i)
    if (std::isnan(sample[i]))
      fail(who, "sample[" + std::to_string(i) + "]", sample[i],
           "not NaN (leave a failed run out or count it as censored)");
}

void check_confidence(const char* who, double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0)) fail(who, "confidence", confidence, "0 < confidence < 1");
}

/// a + f (b − a) for a ≤ b and 0 ≤ f < 1, without inf − inf or overflow.
double interpolate(double a, double b, double f) {
  if (f == 0.0 || a == b) return a;
  if (std::isinf(a)) return a;  // −∞, weighted by 1 − f > 0
  if (std::isinf(b)) return b;  // +∞, weighted by f > 0
  const double d = b - a;
  return std::isfinite(d) ? a + f * d : (1.0 - f) * a + f * b;
}

struct Rank {
  std::size_t k = 0;
  double f = 0.0;
};

/// h = ((n − 1)·p)/100 split into ⌊h⌋ and its fraction (exact order statistics for
/// integer h, which (n − 1)·(p/100) would miss by an ulp).
Rank definition7_rank(std::size_t n, double p) {
  const double h = static_cast<double>(n - 1) * p / 100.0;
  const auto k = std::min(static_cast<std::size_t>(std::floor(h)), n - 1);
  return {k, k + 1 < n ? h - static_cast<double>(k) : 0.0};
}

void check_percent(const char* who, double p) {
  if (!(p >= 0.0 && p <= 100.0)) fail(who, "p", p, "0 <= p <= 100");
}

/// The observations sorted, uncensored first; returns how many are uncensored.
std::size_t sort_observations(const char* who, std::span<const Observation> sample, std::vector<double>& sorted) {
  check_not_empty(who, sample.size());
  std::vector<double> observed, censored;
  double max_observed = -kInf;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const Observation& o = sample[i];
    if (std::isnan(o.value))
      fail(who, "sample[" + std::to_string(i) + "].value", o.value,
           "not NaN (leave a failed run out or count it as censored)");
    (o.censored ? censored : observed).push_back(o.value);
    if (!o.censored) max_observed = std::max(max_observed, o.value);
  }
  for (std::size_t i = 0; i < sample.size(); ++i)
    if (sample[i].censored && sample[i].value < max_observed)
      fail(who, "sample[" + std::to_string(i) + "].value", sample[i].value,
           "censored values >= every uncensored value (largest " + format_value(max_observed) + ")");
  std::sort(observed.begin(), observed.end());
  std::sort(censored.begin(), censored.end());
  sorted = observed;
  sorted.insert(sorted.end(), censored.begin(), censored.end());
  return observed.size();
}

}  // namespace

double percentile(std::span<const double> sample, double p) {
  const char* who = "percentile";
  check_not_empty(who, sample.size());
  check_no_nan(who, sample);
  check_percent(who, p);
  std::vector<double> sorted(sample.begin(), sample.end());
  std::sort(sorted.begin(), sorted.end());
  const Rank r = definition7_rank(sorted.size(), p);
  return r.f == 0.0 ? sorted[r.k] : interpolate(sorted[r.k], sorted[r.k + 1], r.f);
}

PercentileEstimate percentile(std::span<const Observation> sample, double p) {
  const char* who = "percentile";
  check_percent(who, p);
  std::vector<double> sorted;
  const std::size_t uncensored = sort_observations(who, sample, sorted);
  const Rank r = definition7_rank(sorted.size(), p);
  const bool censored = r.k >= uncensored || (r.f > 0.0 && r.k + 1 >= uncensored);
  const double value = r.f == 0.0 ? sorted[r.k] : interpolate(sorted[r.k], sorted[r.k + 1], r.f);
  return {value, censored};
}

Interval wilson_interval(std::int64_t successes, std::int64_t trials, double confidence) {
  const char* who = "wilson_interval";
  if (trials < 1) fail_integer(who, "trials", trials, "trials >= 1");
  if (successes < 0 || successes > trials)
    fail_integer(who, "successes", successes, "0 <= successes <= trials (trials = " + std::to_string(trials) + ")");
  check_confidence(who, confidence);
  const double z = boost::math::quantile(boost::math::complement(BoostNormal(0.0, 1.0), (1.0 - confidence) / 2.0));
  const auto k = static_cast<double>(successes), n = static_cast<double>(trials);
  const double z2 = z * z;
  const double centre = (k + z2 / 2.0) / (n + z2);
  const double half = z * std::sqrt(k * (n - k) / n + z2 / 4.0) / (n + z2);
  const double lower = successes == 0 ? 0.0 : std::max(0.0, centre - half);
  const double upper = successes == trials ? 1.0 : std::min(1.0, centre + half);
  return {lower, upper};
}

RankInterval percentile_rank_interval(std::int64_t n, double p, double confidence) {
  const char* who = "percentile_rank_interval";
  if (n < 1) fail_integer(who, "n", n, "n >= 1");
  if (!(p > 0.0 && p < 100.0)) fail(who, "p", p, "0 < p < 100");
  check_confidence(who, confidence);
  const BoostBinomial b(static_cast<double>(n), p / 100.0);
  const double tail = (1.0 - confidence) / 2.0;
  // P(B ≤ r − 1) and P(B ≥ r) for a rank r ∈ [0, n + 1].
  const auto below = [&](std::int64_t r) { return r <= 0 ? 0.0 : boost::math::cdf(b, static_cast<double>(r - 1)); };
  const auto at_or_above = [&](std::int64_t r) {
    if (r <= 0) return 1.0;
    if (r > n) return 0.0;
    return boost::math::cdf(boost::math::complement(b, static_cast<double>(r - 1)));
  };
  // l: the largest rank in [0, n] with P(B ≤ l − 1) ≤ tail (true at 0; monotone).
  std::int64_t lo = 0, hi = n;
  while (lo < hi) {
    const std::int64_t mid = lo + (hi - lo + 1) / 2;
    if (below(mid) <= tail)
      lo = mid;
    else
      hi = mid - 1;
  }
  const std::int64_t l = lo;
  // u: the smallest rank in [1, n + 1] with P(B ≥ u) ≤ tail (true at n + 1).
  lo = 1;
  hi = n + 1;
  while (lo < hi) {
    const std::int64_t mid = lo + (hi - lo) / 2;
    if (at_or_above(mid) <= tail)
      hi = mid;
    else
      lo = mid + 1;
  }
  const std::int64_t u = lo;
  return {l, u, 1.0 - below(l) - at_or_above(u)};
}

Interval percentile_interval(std::span<const double> sample, double p, double confidence) {
  const char* who = "percentile_interval";
  check_not_empty(who, sample.size());
  check_no_nan(who, sample);
  const RankInterval r = percentile_rank_interval(static_cast<std::int64_t>(sample.size()), p, confidence);
  std::vector<double> sorted(sample.begin(), sample.end());
  std::sort(sorted.begin(), sorted.end());
  const auto n = static_cast<std::int64_t>(sorted.size());
  return {r.lower_rank == 0 ? -kInf : sorted[static_cast<std::size_t>(r.lower_rank - 1)],
          r.upper_rank == n + 1 ? kInf : sorted[static_cast<std::size_t>(r.upper_rank - 1)]};
}

Interval percentile_interval(std::span<const Observation> sample, double p, double confidence) {
  const char* who = "percentile_interval";
  std::vector<double> sorted;
  const std::size_t uncensored = sort_observations(who, sample, sorted);
  const auto n = static_cast<std::int64_t>(sorted.size());
  const RankInterval r = percentile_rank_interval(n, p, confidence);
  const auto upper_index = static_cast<std::size_t>(r.upper_rank - 1);
  return {r.lower_rank == 0 ? -kInf : sorted[static_cast<std::size_t>(r.lower_rank - 1)],
          r.upper_rank == n + 1 || upper_index >= uncensored ? kInf : sorted[upper_index]};
}

double mean(std::span<const double> sample) {
  const char* who = "mean";
  check_not_empty(who, sample.size());
  check_no_nan(who, sample);
  double sum = 0.0;
  for (const double x : sample) sum += x;
  return sum / static_cast<double>(sample.size());
}

double minimum(std::span<const double> sample) {
  const char* who = "minimum";
  check_not_empty(who, sample.size());
  check_no_nan(who, sample);
  return *std::min_element(sample.begin(), sample.end());
}

double maximum(std::span<const double> sample) {
  const char* who = "maximum";
  check_not_empty(who, sample.size());
  check_no_nan(who, sample);
  return *std::max_element(sample.begin(), sample.end());
}

namespace {

void check_finite_sample(const char* who, const char* key, std::span<const double> x) {
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) fail(who, std::string(key) + "[" + std::to_string(i) + "]", x[i], "finite");
}

void check_pair(const char* who, std::span<const double> x, std::span<const double> y, std::size_t least) {
  if (x.size() != y.size())
    fail_integer(who, "size of y", static_cast<std::int64_t>(y.size()),
                 "equal to the size of x, " + std::to_string(x.size()));
  if (x.size() < least)
    fail_integer(who, "n", static_cast<std::int64_t>(x.size()), "at least " + std::to_string(least) + " values");
  check_finite_sample(who, "x", x);
  check_finite_sample(who, "y", y);
}

/// Two-sided p-value of r with dof degrees of freedom (Student's t).
Correlation with_p_value(double r, std::int64_t dof) {
  Correlation c{r, std::numeric_limits<double>::quiet_NaN(), dof};
  if (std::isnan(r) || dof < 1) return c;
  if (std::abs(r) >= 1.0) {
    c.p_value = 0.0;
    return c;
  }
  const double t = std::abs(r) * std::sqrt(static_cast<double>(dof) / ((1.0 - r) * (1.0 + r)));
  const boost::math::students_t_distribution<double, Policy> st(static_cast<double>(dof));
  c.p_value = 2.0 * boost::math::cdf(boost::math::complement(st, t));
  return c;
}

double pearson_unchecked(std::span<const double> x, std::span<const double> y) {
  const auto n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double dx = x[i] - mx, dy = y[i] - my;
    sxy += dx * dy;
    sxx += dx * dx;
    syy += dy * dy;
  }
  if (sxx == 0.0 || syy == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
}

}  // namespace

std::vector<double> fractional_ranks(std::span<const double> x) {
  check_finite_sample("fractional ranks", "x", x);
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> r(x.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && x[order[j + 1]] == x[order[i]]) ++j;
    const double shared = 0.5 * static_cast<double>(i + j) + 1.0;  // mean of ranks i+1 … j+1
    for (std::size_t m = i; m <= j; ++m) r[order[m]] = shared;
    i = j + 1;
  }
  return r;
}

double pearson(std::span<const double> x, std::span<const double> y) {
  check_pair("pearson", x, y, 2);
  return pearson_unchecked(x, y);
}

Correlation spearman(std::span<const double> x, std::span<const double> y) {
  check_pair("spearman", x, y, 3);
  const std::vector<double> rx = fractional_ranks(x), ry = fractional_ranks(y);
  return with_p_value(pearson_unchecked(rx, ry), static_cast<std::int64_t>(x.size()) - 2);
}

std::vector<Correlation> partial_rank_correlations(const std::vector<std::span<const double>>& x,
                                                   std::span<const double> y) {
  const char* who = "partial rank correlation";
  const std::size_t k = x.size(), n = y.size();
  if (k == 0) fail_integer(who, "parameters", 0, "at least 1");
  for (const auto& col : x) check_pair(who, col, y, k + 2);
  if (k == 1) return {spearman(x[0], y)};
  // Columns: intercept, then the ranks of every parameter.
  Eigen::MatrixXd ranked(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(k));
  for (std::size_t j = 0; j < k; ++j) {
    const std::vector<double> r = fractional_ranks(x[j]);
    for (std::size_t i = 0; i < n; ++i) ranked(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = r[i];
  }
  const std::vector<double> ry = fractional_ranks(y);
  const Eigen::Map<const Eigen::VectorXd> rank_y(ry.data(), static_cast<Eigen::Index>(n));
  std::vector<Correlation> out;
  out.reserve(k);
  const auto ni = static_cast<Eigen::Index>(n);
  for (std::size_t j = 0; j < k; ++j) {
    Eigen::MatrixXd others(ni, static_cast<Eigen::Index>(k));  // intercept + the k − 1 others
    others.col(0).setOnes();
    for (std::size_t m = 0, c = 1; m < k; ++m)
      if (m != j) others.col(static_cast<Eigen::Index>(c++)) = ranked.col(static_cast<Eigen::Index>(m));
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(others);
    const Eigen::VectorXd xj = ranked.col(static_cast<Eigen::Index>(j));
    const Eigen::VectorXd ex = xj - others * qr.solve(xj);
    const Eigen::VectorXd ey = rank_y - others * qr.solve(Eigen::VectorXd(rank_y));
    // A residual that is zero to rounding (x_j determined by the others, or y constant)
    // leaves the correlation undefined.
    const double scale_x = xj.norm(), scale_y = rank_y.norm();
    double r = std::numeric_limits<double>::quiet_NaN();
    if (ex.norm() > 1e-12 * scale_x && ey.norm() > 1e-12 * scale_y)
      r = std::clamp(ex.dot(ey) / (ex.norm() * ey.norm()), -1.0, 1.0);
    out.push_back(with_p_value(r, static_cast<std::int64_t>(n) - 2 - static_cast<std::int64_t>(k - 1)));
  }
  return out;
}

}  // namespace pztsim
