// Study statistics (core/statistics.hpp): the definition-7 percentile against NumPy's
// documented results and hand computations, right censoring, the Wilson interval against
// Newcombe (1998), and the order-statistic percentile interval against binomial sums done
// here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/statistics.hpp"

namespace test_statistics {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <class F>
std::string message_of(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (...) {
    return "(another exception type)";
  }
  return "(no exception)";
}

/// P(B ≤ k) for B ~ Binomial(n, q), summed from the pmf by the recurrence
/// pmf(i + 1) = pmf(i)·(n − i)/(i + 1)·q/(1 − q), in long double.
double binomial_cdf(int n, double q, int k) {
  if (k < 0) return 0.0;
  long double pmf = std::pow(1.0L - q, n), sum = 0.0L;
  for (int i = 0; i <= std::min(k, n); ++i) {
    sum += pmf;
    pmf *= static_cast<long double>(n - i) / (i + 1) * q / (1.0L - q);
  }
  return static_cast<double>(sum);
}

}  // namespace

TEST(Statistics, PercentileDefinition7AsNumPy) {
  // numpy.percentile's documentation: a = [[10, 7, 4], [3, 2, 1]], np.percentile(a, 50) = 3.5
  // (sorted 1 2 3 4 7 10, h = 5·0.5 = 2.5: 3 + 0.5·(4 − 3)).
  const std::vector<double> a = {10, 7, 4, 3, 2, 1};
  EXPECT_EQ(percentile(a, 50), 3.5);
  // By hand, x = 15 20 35 40 50 (n = 5, h = 4p/100):
  //   p = 0: 15;  p = 5: h = 0.2, 15 + 0.2·5 = 16;  p = 30: h = 1.2, 20 + 0.2·15 = 23;
  //   p = 40: h = 1.6, 20 + 0.6·15 = 29;  p = 50: 35;  p = 75: h = 3, 40;  p = 100: 50.
  const std::vector<double> x = {40, 15, 50, 35, 20};
  EXPECT_EQ(percentile(x, 0), 15.0);
  EXPECT_NEAR(percentile(x, 5), 16.0, 1e-13);
  EXPECT_NEAR(percentile(x, 30), 23.0, 1e-13);
  EXPECT_NEAR(percentile(x, 40), 29.0, 1e-13);
  EXPECT_EQ(percentile(x, 50), 35.0);
  EXPECT_EQ(percentile(x, 75), 40.0);
  EXPECT_EQ(percentile(x, 100), 50.0);
  // np.percentile([1, 2, 3, 4], [25, 50, 75]) = [1.75, 2.5, 3.25].
  const std::vector<double> y = {4, 1, 3, 2};
  EXPECT_EQ(percentile(y, 25), 1.75);
  EXPECT_EQ(percentile(y, 50), 2.5);
  EXPECT_EQ(percentile(y, 75), 3.25);
  EXPECT_EQ(x[0], 40.0);  // the input is not reordered
  const std::vector<double> one = {7.0};
  EXPECT_EQ(percentile(one, 0), 7.0);
  EXPECT_EQ(percentile(one, 63), 7.0);
  EXPECT_EQ(percentile(one, 100), 7.0);
}

TEST(Statistics, PercentileWithInfiniteEntries) {
  const std::vector<double> x = {1.0, 2.0, kInf};
  EXPECT_EQ(percentile(x, 50), 2.0);
  EXPECT_EQ(percentile(x, 75), kInf);
  EXPECT_EQ(percentile(x, 100), kInf);
  const std::vector<double> y = {-kInf, 1.0};
  EXPECT_EQ(percentile(y, 50), -kInf);
  EXPECT_EQ(percentile(y, 100), 1.0);
  const std::vector<double> z = {kInf, kInf};
  EXPECT_EQ(percentile(z, 30), kInf);
  const std::vector<double> big = {-1e308, 1e308};
  EXPECT_EQ(percentile(big, 50), 0.0);  // no overflow in x_(k+1) − x_(k)
}

TEST(Statistics, PercentileWithRightCensoring) {
  // Eight runs settled at 1 … 8 ms, two did not settle within T = 10 ms: n = 10, h = 9p/100.
  std::vector<Observation> s;
  for (int k = 1; k <= 8; ++k) s.push_back({static_cast<double>(k), false});
  s.push_back({10.0, true});
  s.insert(s.begin() + 3, Observation{10.0, true});
  // p = 50: h = 4.5 between 5 and 6, both observed.
  PercentileEstimate e = percentile(s, 50);
  EXPECT_NEAR(e.value, 5.5, 1e-14);
  EXPECT_FALSE(e.censored);
  // p = 70: h = 6.3, 7 + 0.3 (8 − 7).
  e = percentile(s, 70);
  EXPECT_NEAR(e.value, 7.3, 1e-14);
  EXPECT_FALSE(e.censored);
  // p = 80: h = 7.2, between 8 and a censored run (> 10): above 8 + 0.2 (10 − 8) = 8.4.
  e = percentile(s, 80);
  EXPECT_NEAR(e.value, 8.4, 1e-14);
  EXPECT_TRUE(e.censored);
  // p = 90, 100: wholly among the censored, above T.
  e = percentile(s, 90);
  EXPECT_EQ(e.value, 10.0);
  EXPECT_TRUE(e.censored);
  e = percentile(s, 100);
  EXPECT_EQ(e.value, 10.0);
  EXPECT_TRUE(e.censored);
  // Exactly at an observed order statistic with a censored neighbour: a third censored
  // run makes n = 11, h = 10p/100 = 7 at p = 70, f = 0: x_(7) = 8 alone.
  std::vector<Observation> s11 = s;
  s11.push_back({12.0, true});
  e = percentile(s11, 70);
  EXPECT_FALSE(e.censored);
  EXPECT_EQ(e.value, 8.0);
  // A censored value below an observed one: the order is unknown.
  const std::vector<Observation> bad = {{5.0, false}, {3.0, true}};
  EXPECT_EQ(message_of([&] { percentile(bad, 50); }),
            "percentile: parameter sample[1].value = 3 violates censored values >= every uncensored value "
            "(largest 5)");
}

TEST(Statistics, WilsonIntervalAgainstNewcombe1998) {
  // Newcombe, Statist. Med. 17, 857–872 (1998), Table II, method 3 (score, no continuity
  // correction), 95 %: 81/263 → 0.2553–0.3662, 15/148 → 0.0624–0.1605,
  // 0/20 → 0.0000–0.1611, 1/29 → 0.0061–0.1718.
  struct Case {
    int k, n;
    double lower, upper;
  };
  for (const Case& c : {Case{81, 263, 0.2553, 0.3662}, Case{15, 148, 0.0624, 0.1605}, Case{0, 20, 0.0, 0.1611},
                        Case{1, 29, 0.0061, 0.1718}}) {
    const Interval w = wilson_interval(c.k, c.n);
    EXPECT_NEAR(w.lower, c.lower, 5e-5) << c.k << "/" << c.n;
    EXPECT_NEAR(w.upper, c.upper, 5e-5) << c.k << "/" << c.n;
    EXPECT_NEAR(w.width(), c.upper - c.lower, 1e-4);
  }
}

TEST(Statistics, WilsonIntervalInvertsTheScoreTest) {
  // Each end p solves |k/n − p| = z √(p (1 − p)/n), z = Φ⁻¹(0.995) = 2.5758293035489 at 99 %.
  const double z = 2.5758293035489;
  for (const auto& [k, n] : {std::pair{1, 29}, std::pair{17, 40}, std::pair{999, 1000}}) {
    const Interval w = wilson_interval(k, n, 0.99);
    const double phat = static_cast<double>(k) / n;
    for (const double p : {w.lower, w.upper})
      EXPECT_NEAR(std::abs(phat - p), z * std::sqrt(p * (1.0 - p) / n), 1e-12) << k << "/" << n;
  }
}

TEST(Statistics, WilsonIntervalEdgeCases) {
  // k = 0: [0, z²/(n + z²)]; k = n: [n/(n + z²), 1]; exact ends, symmetric under k → n − k.
  const double z = 1.959963984540054, z2 = z * z;
  for (const int n : {1, 5, 100, 100000}) {
    const Interval none = wilson_interval(0, n), all = wilson_interval(n, n);
    EXPECT_EQ(none.lower, 0.0);
    EXPECT_NEAR(none.upper, z2 / (n + z2), 1e-15);
    EXPECT_EQ(all.upper, 1.0);
    EXPECT_NEAR(all.lower, n / (n + z2), 1e-15);
    EXPECT_NEAR(none.width(), all.width(), 1e-15);
  }
  const Interval a = wilson_interval(3, 17), b = wilson_interval(14, 17);
  EXPECT_NEAR(a.lower, 1.0 - b.upper, 1e-15);
  EXPECT_NEAR(a.upper, 1.0 - b.lower, 1e-15);
  // The width falls like 1/√n (the stopping rule's measure): at p̂ = 1/2, about 2z·0.5/√n.
  EXPECT_NEAR(wilson_interval(5000, 10000).width(), 2.0 * z * 0.5 / 100.0, 1e-5);
  EXPECT_EQ(message_of([] { wilson_interval(3, 0); }), "wilson_interval: parameter trials = 0 violates trials >= 1");
  EXPECT_EQ(message_of([] { wilson_interval(4, 3); }),
            "wilson_interval: parameter successes = 4 violates 0 <= successes <= trials (trials = 3)");
  EXPECT_EQ(message_of([] { wilson_interval(1, 3, 1.0); }),
            "wilson_interval: parameter confidence = 1 violates 0 < confidence < 1");
}

TEST(Statistics, PercentileRankIntervalOfTheMedianOfTen) {
  // n = 10, median, 95 %: B ~ Binomial(10, 1/2), P(B ≤ 1) = 11/1024 ≤ 0.025 < P(B ≤ 2) =
  // 56/1024, so l = 2 and by symmetry u = 9: coverage P(2 ≤ B ≤ 8) = 1 − 22/1024.
  const RankInterval r = percentile_rank_interval(10, 50);
  EXPECT_EQ(r.lower_rank, 2);
  EXPECT_EQ(r.upper_rank, 9);
  EXPECT_NEAR(r.coverage, 1.0 - 22.0 / 1024.0, 1e-14);
  const std::vector<double> x = {7, 3, 10, 1, 9, 2, 8, 4, 6, 5};
  const Interval v = percentile_interval(x, 50);
  EXPECT_EQ(v.lower, 2.0);
  EXPECT_EQ(v.upper, 9.0);
}

TEST(Statistics, PercentileRankIntervalAgainstBinomialSums) {
  for (const auto& [n, p, c] : {std::tuple{100, 90.0, 0.95}, std::tuple{250, 50.0, 0.99}, std::tuple{60, 10.0, 0.9},
                                std::tuple{1000, 99.0, 0.95}}) {
    const double q = p / 100.0, tail = (1.0 - c) / 2.0;
    const RankInterval r = percentile_rank_interval(n, p, c);
    const int l = static_cast<int>(r.lower_rank), u = static_cast<int>(r.upper_rank);
    // l is the largest rank with P(B ≤ l − 1) ≤ tail, u the smallest with P(B ≥ u) ≤ tail.
    EXPECT_LE(binomial_cdf(n, q, l - 1), tail) << n << " " << p;
    if (l < n) {
      EXPECT_GT(binomial_cdf(n, q, l), tail) << n << " " << p;
    }
    EXPECT_LE(1.0 - binomial_cdf(n, q, u - 1), tail + 1e-15) << n << " " << p;
    if (u > 1) {
      EXPECT_GT(1.0 - binomial_cdf(n, q, u - 2), tail) << n << " " << p;
    }
    const double coverage = binomial_cdf(n, q, u - 1) - binomial_cdf(n, q, l - 1);
    EXPECT_NEAR(r.coverage, coverage, 1e-12) << n << " " << p;
    EXPECT_GE(r.coverage, c);
  }
}

TEST(Statistics, PercentileIntervalTooSmallASampleIsUnbounded) {
  // n = 5, p = 95: P(B ≥ 5) = 0.95^5 = 0.774 > 0.025, so no order statistic bounds it above.
  const RankInterval r = percentile_rank_interval(5, 95);
  EXPECT_EQ(r.upper_rank, 6);
  EXPECT_EQ(r.lower_rank, 4);  // P(B ≤ 3) = 0.0226 ≤ 0.025 < P(B ≤ 4) = 0.226
  const std::vector<double> x = {5, 4, 3, 2, 1};
  const Interval v = percentile_interval(x, 95);
  EXPECT_EQ(v.lower, 4.0);
  EXPECT_EQ(v.upper, kInf);
  // p = 5: no bound below.
  EXPECT_EQ(percentile_interval(x, 5).lower, -kInf);
}

TEST(Statistics, PercentileIntervalWithCensoring) {
  // 10 runs, 2 censored at T: the median interval [X_(2), X_(9)] has a censored upper end.
  std::vector<Observation> s;
  for (int k = 1; k <= 8; ++k) s.push_back({static_cast<double>(k), false});
  s.push_back({10.0, true});
  s.push_back({10.0, true});
  Interval v = percentile_interval(s, 50);
  EXPECT_EQ(v.lower, 2.0);
  EXPECT_EQ(v.upper, kInf);
  // One censored run: X_(9) = 9 is observed.
  s.pop_back();
  s.push_back({9.0, false});
  v = percentile_interval(s, 50);
  EXPECT_EQ(v.upper, 9.0);
}

TEST(Statistics, MeanMinimumMaximum) {
  const std::vector<double> x = {2.0, -1.0, 4.5, 0.5};
  EXPECT_EQ(mean(x), 1.5);
  EXPECT_EQ(minimum(x), -1.0);
  EXPECT_EQ(maximum(x), 4.5);
  const std::vector<double> inf = {1.0, kInf};
  EXPECT_EQ(mean(inf), kInf);
  EXPECT_EQ(maximum(inf), kInf);
}

TEST(Statistics, BadInputNamesTheKeyAndTheRule) {
  const std::vector<double> empty;
  const std::vector<double> with_nan = {1.0, std::nan(""), 3.0};
  const std::vector<double> ok = {1.0, 2.0};
  EXPECT_EQ(message_of([&] { percentile(empty, 50); }),
            "percentile: parameter sample = [] (empty) violates at least one value");
  EXPECT_EQ(message_of([&] { percentile(with_nan, 50); }),
            "percentile: parameter sample[1] = nan violates not NaN (leave a failed run out or count it as censored)");
  EXPECT_EQ(message_of([&] { percentile(ok, 101); }), "percentile: parameter p = 101 violates 0 <= p <= 100");
  EXPECT_EQ(message_of([&] { percentile(ok, -1); }), "percentile: parameter p = -1 violates 0 <= p <= 100");
  EXPECT_EQ(message_of([&] { mean(empty); }), "mean: parameter sample = [] (empty) violates at least one value");
  EXPECT_EQ(message_of([&] { minimum(with_nan); }),
            "minimum: parameter sample[1] = nan violates not NaN (leave a failed run out or count it as censored)");
  EXPECT_EQ(message_of([&] { percentile_rank_interval(0, 50); }),
            "percentile_rank_interval: parameter n = 0 violates n >= 1");
  EXPECT_EQ(message_of([&] { percentile_rank_interval(10, 100); }),
            "percentile_rank_interval: parameter p = 100 violates 0 < p < 100");
  EXPECT_EQ(message_of([&] { percentile_interval(ok, 50, 0.0); }),
            "percentile_rank_interval: parameter confidence = 0 violates 0 < confidence < 1");
  const std::vector<Observation> nan_obs = {{std::nan(""), true}};
  EXPECT_EQ(message_of([&] { percentile(nan_obs, 50); }),
            "percentile: parameter sample[0].value = nan violates not NaN (leave a failed run out or count it as "
            "censored)");
}

TEST(Statistics, FractionalRanksShareTiesAsSciPysRankdata) {
  // scipy.stats.rankdata's documented example: rankdata([0, 2, 3, 2]) = [1, 2.5, 4, 2.5].
  const std::vector<double> x = {0, 2, 3, 2};
  EXPECT_EQ(fractional_ranks(x), (std::vector<double>{1, 2.5, 4, 2.5}));
  const std::vector<double> same = {7, 7, 7};
  EXPECT_EQ(fractional_ranks(same), (std::vector<double>{2, 2, 2}));
}

TEST(Statistics, SpearmanAsSciPysDocumentedExample) {
  // scipy.stats.spearmanr([1, 2, 3, 4, 5], [5, 6, 7, 8, 7]): statistic 0.8207826816681233,
  // p-value 0.08858700531354381 (SciPy 1.10's documentation and output).
  const std::vector<double> x = {1, 2, 3, 4, 5}, y = {5, 6, 7, 8, 7};
  const Correlation c = spearman(x, y);
  EXPECT_NEAR(c.r, 0.8207826816681233, 1e-15);
  EXPECT_NEAR(c.p_value, 0.08858700531354381, 1e-13);
  EXPECT_EQ(c.dof, 3);
  // A monotone map of x: ρ = 1 exactly, p = 0; a constant y: undefined.
  std::vector<double> e;
  for (const double v : x) e.push_back(std::exp(-v));
  EXPECT_EQ(spearman(x, e).r, -1.0);
  EXPECT_EQ(spearman(x, e).p_value, 0.0);
  EXPECT_TRUE(std::isnan(spearman(x, std::vector<double>(5, 1.0)).r));
}

TEST(Statistics, PartialRankCorrelationRemovesTheOtherParameters) {
  // y a monotone function of x1 alone: the residual ranks of y and x1 given x2 are equal,
  // PRCC_1 = 1; given x1, the ranks of y have no residual left, so PRCC_2 is undefined.
  std::vector<double> x1, x2, y;
  for (int i = 0; i < 40; ++i) {
    x1.push_back(std::sin(1.7 * i));
    x2.push_back(std::cos(2.9 * i + 0.3));
    y.push_back(std::exp(x1.back()));
  }
  const auto c = partial_rank_correlations({x1, x2}, y);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_NEAR(c[0].r, 1.0, 1e-12);
  EXPECT_EQ(c[0].dof, 37);
  EXPECT_TRUE(std::isnan(c[1].r));
  // y = x1 + x2 on a full 2-D lattice (x1 and x2 orthogonal): a positive PRCC for both,
  // equal by symmetry.
  std::vector<double> a, b, s;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j) {
      a.push_back(i);
      b.push_back(j);
      s.push_back(i + j);
    }
  const auto d = partial_rank_correlations({a, b}, s);
  EXPECT_GT(d[0].r, 0.9);
  EXPECT_NEAR(d[0].r, d[1].r, 1e-12);
  // With one parameter the PRCC is Spearman's ρ.
  const std::vector<double> x = {1, 2, 3, 4, 5}, yy = {5, 6, 7, 8, 7};
  EXPECT_NEAR(partial_rank_correlations({x}, yy)[0].r, spearman(x, yy).r, 0.0);
  // Errors: too few values, unequal lengths, a non-finite entry.
  EXPECT_THROW(partial_rank_correlations({a, b}, std::vector<double>(3, 1.0)), std::invalid_argument);
  EXPECT_THROW(spearman(std::vector<double>{1, 2}, std::vector<double>{1, 2}), std::invalid_argument);
  EXPECT_NE(message_of([] {
              (void)spearman(std::vector<double>{1, 2, kInf}, std::vector<double>{1, 2, 3});
            }).find("finite"),
            std::string::npos);
}

}  // namespace test_statistics
