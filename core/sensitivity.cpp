#include "core/sensitivity.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/checks.hpp"
#include "core/random.hpp"

namespace pztsim {

namespace {

const char* const kWho = "sobol_indices";

void check_values(std::span<const double> values, const std::string& key) {
  for (std::size_t j = 0; j < values.size(); ++j)
    if (!std::isfinite(values[j]))
      throw_violation<std::invalid_argument>(kWho, key + "[" + std::to_string(j) + "]", values[j], "",
                                             "a finite model output");
}

/// f̄, V, S_i and ST_i over the base points index(t), t = 0 … n − 1 (index(t) = t for
/// the estimate itself, the drawn j*_r,t for a resample). Returns V; first and total
/// receive the k indices when V > 0.
template <class Index>
double estimate(std::span<const double> f_a, std::span<const double> f_b,
                const std::vector<std::span<const double>>& f_ab, std::uint64_t n, Index index,
                std::vector<double>& first, std::vector<double>& total) {
  double sum = 0;
  for (std::uint64_t t = 0; t < n; ++t) {
    const std::uint64_t j = index(t);
    sum += f_a[j] + f_b[j];
  }
  const double two_n = 2.0 * static_cast<double>(n);
  const double mean = sum / two_n;
  double squares = 0;
  for (std::uint64_t t = 0; t < n; ++t) {
    const std::uint64_t j = index(t);
    const double da = f_a[j] - mean, db = f_b[j] - mean;
    squares += da * da + db * db;
  }
  const double variance = squares / (two_n - 1.0);
  if (!(variance > 0)) return variance;
  for (std::size_t i = 0; i < f_ab.size(); ++i) {
    const std::span<const double> f_i = f_ab[i];
    double first_sum = 0, total_sum = 0;
    for (std::uint64_t t = 0; t < n; ++t) {
      const std::uint64_t j = index(t);
      const double d = f_i[j] - f_a[j];
      first_sum += (f_b[j] - mean) * d;
      total_sum += d * d;
    }
    first[i] = first_sum / static_cast<double>(n) / variance;
    total[i] = total_sum / two_n / variance;
  }
  return variance;
}

}  // namespace

SobolIndices sobol_indices(std::span<const double> f_a, std::span<const double> f_b,
                           const std::vector<std::span<const double>>& f_ab, int resamples, std::uint64_t seed,
                           double confidence) {
  const std::uint64_t n = f_a.size();
  if (n < 2)
    throw_violation<std::invalid_argument>(kWho, "N", std::to_string(n),
                                           "N >= 2 (the size of f_a: base points of the design)");
  if (f_b.size() != n)
    throw_violation<std::invalid_argument>(kWho, "f_b size", std::to_string(f_b.size()),
                                           "f_b size = N = " + std::to_string(n) + " (the size of f_a)");
  if (f_ab.empty())
    throw_violation<std::invalid_argument>(kWho, "f_ab size", "0", "f_ab size >= 1 (one span per parameter)");
  for (std::size_t i = 0; i < f_ab.size(); ++i)
    if (f_ab[i].size() != n)
      throw_violation<std::invalid_argument>(kWho, "f_ab[" + std::to_string(i) + "] size",
                                             std::to_string(f_ab[i].size()),
                                             "f_ab[i] size = N = " + std::to_string(n) + " (the size of f_a)");
  if (resamples < 0)
    throw_violation<std::invalid_argument>(kWho, "resamples", std::to_string(resamples), "resamples >= 0");
  if (!(confidence > 0 && confidence < 1))
    throw_violation<std::invalid_argument>(kWho, "confidence", confidence, "", "0 < confidence < 1");
  check_values(f_a, "f_a");
  check_values(f_b, "f_b");
  for (std::size_t i = 0; i < f_ab.size(); ++i) check_values(f_ab[i], "f_ab[" + std::to_string(i) + "]");

  const std::size_t k = f_ab.size();
  SobolIndices out;
  out.base_samples = n;
  out.confidence = confidence;
  out.index.resize(k);
  std::vector<double> first(k), total(k);
  out.variance = estimate(
      f_a, f_b, f_ab, n, [](std::uint64_t t) { return t; }, first, total);
  if (!(out.variance > 0))
    throw_violation<std::invalid_argument>(
        kWho, "variance", out.variance, "",
        "variance > 0 (every output of A and B is equal: the indices are undefined)");
  for (std::size_t i = 0; i < k; ++i) {
    out.index[i].first = first[i];
    out.index[i].total = total[i];
  }

  // The bootstrap: resample r draws base points from its own keyed stream.
  const std::uint64_t stream = design_stream(DesignStreamPurpose::sensitivity_bootstrap, 0);
  std::vector<std::uint64_t> drawn(n);
  std::vector<std::vector<double>> boot_first(k), boot_total(k);
  for (std::size_t i = 0; i < k; ++i) {
    boot_first[i].reserve(static_cast<std::size_t>(resamples));
    boot_total[i].reserve(static_cast<std::size_t>(resamples));
  }
  for (int r = 0; r < resamples; ++r) {
    const RandomStream draws(seed, static_cast<std::uint64_t>(r), stream);
    // bits(t) is word t mod 2 of block ⌊t/2⌋: one Philox call for two draws.
    for (std::uint64_t t = 0; t < n; t += 2) {
      const std::array<std::uint64_t, 2> w = draws.block(t / 2);
      for (std::uint64_t h = 0; h < 2 && t + h < n; ++h)
        drawn[t + h] = static_cast<std::uint64_t>((static_cast<unsigned __int128>(w[h]) * n) >> 64);
    }
    const double v = estimate(
        f_a, f_b, f_ab, n, [&](std::uint64_t t) { return drawn[t]; }, first, total);
    if (!(v > 0)) continue;
    for (std::size_t i = 0; i < k; ++i) {
      boot_first[i].push_back(first[i]);
      boot_total[i].push_back(total[i]);
    }
  }
  out.resamples = static_cast<int>(boot_first[0].size());
  const double p_lower = 50.0 * (1.0 - confidence), p_upper = 50.0 * (1.0 + confidence);
  const auto interval = [&](const std::vector<double>& values) {
    if (values.empty()) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      return Interval{nan, nan};
    }
    return Interval{percentile(values, p_lower), percentile(values, p_upper)};
  };
  for (std::size_t i = 0; i < k; ++i) {
    out.index[i].first_interval = interval(boot_first[i]);
    out.index[i].total_interval = interval(boot_total[i]);
  }
  return out;
}

void saltelli_point(const SampleDesign& base, std::uint64_t sample, std::span<double> u) {
  const std::size_t k = u.size();
  if (k == 0 || base.dimension() != 2 * k)
    throw_violation<std::invalid_argument>(
        "saltelli_point", "base dimension", std::to_string(base.dimension()),
        "base dimension = 2k = " + std::to_string(2 * k) + " (A and B side by side; k >= 1)");
  const SaltelliLayout layout{base.samples(), k};
  const std::uint64_t j = layout.group(sample);
  if (j >= base.samples())
    throw_violation<std::invalid_argument>("saltelli_point", "sample", std::to_string(sample),
                                           "sample < N(k + 2) = " + std::to_string(layout.samples()));
  std::vector<double> p(2 * k);
  base.point(j, p);
  const int b = layout.block(sample);
  for (std::size_t c = 0; c < k; ++c) {
    const bool from_b = b == SaltelliLayout::kBlockB || (b >= 2 && static_cast<std::size_t>(b - 2) == c);
    u[c] = from_b ? p[k + c] : p[c];
  }
}

}  // namespace pztsim
