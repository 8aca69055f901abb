// Sobol indices from a Saltelli design (core/sensitivity.hpp): the Ishigami function
// and a linear model against their analytic indices (computed here from the formulas
// below), the analytic values inside the bootstrap intervals, the coverage of those
// intervals over many independent designs (SensitivitySlow), the layout of the design,
// and the error messages.
//
// Ishigami and Homma (1990): f(x) = sin x1 + a sin² x2 + b x3⁴ sin x1, x_i ~ U(−π, π)
// independent, a = 7, b = 0.1. With E sin x = 0, E sin² x = 1/2, E sin⁴ x = 3/8,
// E x⁴ = π⁴/5 and E x⁸ = π⁸/9 for x ~ U(−π, π), and f = sin x1 (1 + b x3⁴) + a sin² x2:
//   E[f | x1] = sin x1 (1 + bπ⁴/5) + a/2          → V1 = (1 + bπ⁴/5)²/2,
//   E[f | x2] = a sin² x2 (+ const)               → V2 = a² Var sin² x2 = a² (3/8 − 1/4) = a²/8,
//   E[f | x3] = a/2                               → V3 = 0,
//   Var(sin x1 (1 + b x3⁴)) = (1 + 2bπ⁴/5 + b²π⁸/9)/2 = V1 + V13
//                                                 → V13 = b²π⁸ (1/18 − 1/50),
// no other interaction, so V = V1 + V2 + V13 = a²/8 + bπ⁴/5 + b²π⁸/18 + 1/2 and
//   S1 = V1/V ≈ 0.3139,  S2 = V2/V ≈ 0.4424,  S3 = 0,
//   ST1 = (V1 + V13)/V ≈ 0.5576,  ST2 = V2/V ≈ 0.4424,  ST3 = V13/V ≈ 0.2437.
// (The decimals are for the reader; the tests use the formulas.)
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/sampling.hpp"
#include "core/sensitivity.hpp"

namespace test_sensitivity {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kA = 7.0, kB = 0.1;

struct Analytic {
  std::vector<double> first, total;
};

Analytic ishigami_indices() {
  const double pi4 = std::pow(kPi, 4), pi8 = std::pow(kPi, 8);
  const double v1 = 0.5 * std::pow(1 + kB * pi4 / 5, 2);
  const double v2 = kA * kA / 8;
  const double v13 = kB * kB * pi8 * (1.0 / 18 - 1.0 / 50);
  const double v = kA * kA / 8 + kB * pi4 / 5 + kB * kB * pi8 / 18 + 0.5;
  return {{v1 / v, v2 / v, 0.0}, {(v1 + v13) / v, v2 / v, v13 / v}};
}

double ishigami(std::span<const double> x) {
  return std::sin(x[0]) + kA * std::pow(std::sin(x[1]), 2) + kB * std::pow(x[2], 4) * std::sin(x[0]);
}

/// The outputs of a Saltelli design split by block: the design's base points from
/// `base` (dimension 2k), u mapped to an input by `input`, the model `f`.
struct Outputs {
  std::vector<double> a, b;
  std::vector<std::vector<double>> ab;
  std::vector<std::span<const double>> ab_spans() const { return {ab.begin(), ab.end()}; }
};

template <class Input, class Model>
Outputs run_design(const SampleDesign& base, std::size_t k, Input input, Model f) {
  const SaltelliLayout layout{base.samples(), k};
  Outputs out;
  out.a.resize(layout.base_samples);
  out.b.resize(layout.base_samples);
  out.ab.assign(k, std::vector<double>(layout.base_samples));
  std::vector<double> u(k), x(k);
  for (std::uint64_t s = 0; s < layout.samples(); ++s) {
    saltelli_point(base, s, u);
    for (std::size_t c = 0; c < k; ++c) x[c] = input(c, u[c]);
    const double y = f(std::span<const double>(x));
    const std::uint64_t j = layout.group(s);
    const int b = layout.block(s);
    if (b == SaltelliLayout::kBlockA)
      out.a[j] = y;
    else if (b == SaltelliLayout::kBlockB)
      out.b[j] = y;
    else
      out.ab[static_cast<std::size_t>(b - 2)][j] = y;
  }
  return out;
}

double uniform_pi(std::size_t, double u) { return -kPi + 2 * kPi * u; }

bool inside(double x, const Interval& i) { return i.lower <= x && x <= i.upper; }

template <class F>
std::string message_of(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument";
  return "";
}

TEST(SaltelliLayout, SamplesAreGroupsOfKPlusTwoBlocks) {
  const SaltelliLayout l{8, 3};
  EXPECT_EQ(l.group_size(), 5u);
  EXPECT_EQ(l.samples(), 40u);
  EXPECT_EQ(l.group(0), 0u);
  EXPECT_EQ(l.block(0), SaltelliLayout::kBlockA);
  EXPECT_EQ(l.group(6), 1u);
  EXPECT_EQ(l.block(6), SaltelliLayout::kBlockB);
  EXPECT_EQ(l.block(39), SaltelliLayout::block_ab(2));
  EXPECT_EQ(l.sample(7, SaltelliLayout::block_ab(1)), 7u * 5 + 3);
  EXPECT_EQ(l.complete_groups(14), 2u);
  EXPECT_EQ(l.complete_groups(15), 3u);
  EXPECT_EQ(l.complete_groups(1000), 8u);
}

// A_j and B_j are the two halves of point j of the 2k-dimensional design; A_B^m is
// A_j with column m of B_j.
TEST(SaltelliDesign, BlocksTakeTheirColumnsFromTheTwoHalvesOfOneSobolPoint) {
  constexpr std::size_t k = 3;
  const SampleDesign base = SampleDesign::sobol(5, 16, 2 * k);
  const SaltelliLayout l{16, k};
  std::array<double, 2 * k> p{};
  std::array<double, k> u{};
  for (std::uint64_t s = 0; s < l.samples(); ++s) {
    base.point(l.group(s), p);
    saltelli_point(base, s, u);
    const int b = l.block(s);
    for (std::size_t c = 0; c < k; ++c) {
      const bool from_b = b == SaltelliLayout::kBlockB || b == SaltelliLayout::block_ab(c);
      EXPECT_EQ(u[c], from_b ? p[k + c] : p[c]) << "sample " << s << " column " << c;
    }
  }
  EXPECT_NE(
      message_of([&] { saltelli_point(base, l.samples(), u); }).find("sample = 80 violates sample < N(k + 2) = 80"),
      std::string::npos);
  std::array<double, 2> two{};
  EXPECT_NE(
      message_of([&] { saltelli_point(base, 0, two); }).find("base dimension = 6 violates base dimension = 2k = 4"),
      std::string::npos);
}

TEST(SobolIndices, IshigamiFromSobolPointsMatchesTheAnalyticIndices) {
  const Analytic exact = ishigami_indices();
  constexpr std::uint64_t n = 4096;
  const Outputs o = run_design(SampleDesign::sobol(1, n, 6), 3, uniform_pi, ishigami);
  const SobolIndices r = sobol_indices(o.a, o.b, o.ab_spans(), 1000, 1);
  ASSERT_EQ(r.index.size(), 3u);
  EXPECT_EQ(r.base_samples, n);
  EXPECT_EQ(r.resamples, 1000);
  EXPECT_EQ(r.confidence, 0.95);
  for (std::size_t i = 0; i < 3; ++i) {
    const SobolIndex& x = r.index[i];
    std::printf("  x%zu: S = %.4f [%.4f, %.4f] (exact %.4f), ST = %.4f [%.4f, %.4f] (exact %.4f)\n", i + 1, x.first,
                x.first_interval.lower, x.first_interval.upper, exact.first[i], x.total, x.total_interval.lower,
                x.total_interval.upper, exact.total[i]);
    EXPECT_NEAR(x.first, exact.first[i], 0.02) << "S" << i + 1;
    EXPECT_NEAR(x.total, exact.total[i], 0.02) << "ST" << i + 1;
    EXPECT_TRUE(inside(exact.first[i], x.first_interval)) << "S" << i + 1;
    EXPECT_TRUE(inside(exact.total[i], x.total_interval)) << "ST" << i + 1;
    EXPECT_LE(x.first_interval.lower, x.first);
    EXPECT_GE(x.first_interval.upper, x.first);
  }
  // V estimates Var f = V1 + V2 + V13 (the denominators of the analytic indices).
  const double v = kA * kA / 8 + kB * std::pow(kPi, 4) / 5 + kB * kB * std::pow(kPi, 8) / 18 + 0.5;
  EXPECT_NEAR(r.variance, v, 0.02 * v);
}

// f = Σ c_i x_i with x_i ~ U(0, w_i) independent: additive, so S_i = ST_i =
// c_i² Var x_i / Σ_l c_l² Var x_l, Var x_i = w_i²/12.
TEST(SobolIndices, ALinearModelHasEqualFirstAndTotalIndicesOfItsVarianceShares) {
  const std::array<double, 4> c{1.0, -2.0, 0.5, 3.0}, w{1.0, 0.5, 2.0, 0.25};
  double sum = 0;
  std::array<double, 4> share{};
  for (std::size_t i = 0; i < 4; ++i) sum += share[i] = c[i] * c[i] * w[i] * w[i] / 12;
  for (double& s : share) s /= sum;
  const Outputs o = run_design(
      SampleDesign::sobol(3, 4096, 8), 4, [&](std::size_t i, double u) { return w[i] * u; },
      [&](std::span<const double> x) {
        double y = 0;
        for (std::size_t i = 0; i < 4; ++i) y += c[i] * x[i];
        return y;
      });
  const SobolIndices r = sobol_indices(o.a, o.b, o.ab_spans(), 500, 9);
  EXPECT_EQ(r.resamples, 500);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(r.index[i].first, share[i], 0.01) << i;
    EXPECT_NEAR(r.index[i].total, share[i], 0.01) << i;
    EXPECT_TRUE(inside(share[i], r.index[i].first_interval)) << i;
    EXPECT_TRUE(inside(share[i], r.index[i].total_interval)) << i;
  }
  EXPECT_NEAR(r.variance, sum, 0.01 * sum);
}

// Two base points by hand: f_A = (0, 2), f_B = (1, 3), f_AB = (1, 1). f̄ = 3/2,
// V = (9/4 + 1/4 + 1/4 + 9/4)/3 = 5/3, S = ((1 − 3/2)·1 + (3 − 3/2)·(−1))/2 / V = −3/5,
// ST = (1 + 1)/4 / V = 3/10.
TEST(SobolIndices, TheEstimatorsAreTheFormulasOfTheHeader) {
  const std::vector<double> a{0, 2}, b{1, 3}, ab{1, 1};
  const SobolIndices r = sobol_indices(a, b, {ab}, 0);
  EXPECT_DOUBLE_EQ(r.variance, 5.0 / 3);
  EXPECT_DOUBLE_EQ(r.index[0].first, -0.6);
  EXPECT_DOUBLE_EQ(r.index[0].total, 0.3);
  EXPECT_EQ(r.resamples, 0);
  EXPECT_TRUE(std::isnan(r.index[0].first_interval.lower));
  EXPECT_TRUE(std::isnan(r.index[0].total_interval.upper));
}

TEST(SobolIndices, TheIntervalsArePureFunctionsOfTheInputsAndTheSeed) {
  const Outputs o = run_design(SampleDesign::sobol(2, 256, 6), 3, uniform_pi, ishigami);
  const SobolIndices one = sobol_indices(o.a, o.b, o.ab_spans(), 200, 4);
  const SobolIndices two = sobol_indices(o.a, o.b, o.ab_spans(), 200, 4);
  const SobolIndices other = sobol_indices(o.a, o.b, o.ab_spans(), 200, 5);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(one.index[i].first_interval.lower, two.index[i].first_interval.lower);
    EXPECT_EQ(one.index[i].total_interval.upper, two.index[i].total_interval.upper);
    EXPECT_EQ(one.index[i].first, other.index[i].first);  // the estimate has no randomness
    EXPECT_NE(one.index[i].total_interval.upper, other.index[i].total_interval.upper);
  }
  // A wider confidence gives a wider interval of the same resamples.
  const SobolIndices wide = sobol_indices(o.a, o.b, o.ab_spans(), 200, 4, 0.99);
  EXPECT_LE(wide.index[0].first_interval.lower, one.index[0].first_interval.lower);
  EXPECT_GE(wide.index[0].first_interval.upper, one.index[0].first_interval.upper);
}

TEST(SobolIndices, BadInputsNameTheKeyTheValueAndTheRule) {
  const std::vector<double> a{0, 1, 2}, b{1, 2, 3}, ab{0, 0, 1}, two{1, 2};
  const auto has = [](const std::string& message, const std::string& part) {
    return message.find(part) != std::string::npos ? ::testing::AssertionSuccess()
                                                   : ::testing::AssertionFailure() << message;
  };
  EXPECT_TRUE(has(message_of([&] { sobol_indices(std::vector<double>{1}, std::vector<double>{2}, {ab}); }),
                  "sobol_indices: parameter N = 1 violates N >= 2"));
  EXPECT_TRUE(has(message_of([&] { sobol_indices(a, two, {ab}); }),
                  "sobol_indices: parameter f_b size = 2 violates f_b size = N = 3"));
  EXPECT_TRUE(has(message_of([&] {
                    sobol_indices(a, b, {ab, two});
                  }),
                  "sobol_indices: parameter f_ab[1] size = 2 violates f_ab[i] size = N = 3"));
  EXPECT_TRUE(has(message_of([&] { sobol_indices(a, b, {}); }), "parameter f_ab size = 0 violates f_ab size >= 1"));
  const std::vector<double> bad{0, 0, std::nan("")};
  EXPECT_TRUE(has(message_of([&] {
                    sobol_indices(a, b, {ab, bad});
                  }),
                  "sobol_indices: parameter f_ab[1][2] = nan violates a finite model output"));
  const std::vector<double> inf{0, HUGE_VAL, 1};
  EXPECT_TRUE(has(message_of([&] { sobol_indices(inf, b, {ab}); }), "parameter f_a[1] = inf violates"));
  EXPECT_TRUE(
      has(message_of([&] { sobol_indices(a, b, {ab}, -1); }), "parameter resamples = -1 violates resamples >= 0"));
  EXPECT_TRUE(has(message_of([&] { sobol_indices(a, b, {ab}, 10, 0, 1.0); }),
                  "parameter confidence = 1 violates 0 < confidence < 1"));
  const std::vector<double> flat{4, 4, 4};
  EXPECT_TRUE(has(message_of([&] { sobol_indices(flat, flat, {ab}); }),
                  "sobol_indices: parameter variance = 0 violates variance > 0 (every output of A and B is equal: "
                  "the indices are undefined)"));
}

// Coverage of the 95 % percentile-bootstrap intervals over 200 independent designs of
// N = 512 independent (random, not quasi-random) base points, seeds 0 … 199, each with
// R = 1000 resamples. Were each interval exact, the count of the 200 that contain the
// analytic value would be Binomial(200, 0.95): mean 190, standard deviation 3.1. The
// percentile bootstrap is only asymptotically exact (its coverage at N = 512 runs a
// little below 0.95 for skewed estimators), so the band asks for at least 0.88 (176 of
// 200, 4.5 standard deviations below 190 for an exact interval: a false alarm once in
// about 10⁵ for exact intervals, leaving room for the bootstrap's own shortfall of a
// few per cent) and at most 0.995 (199 of 200: intervals that hold the value almost
// every time are too wide; 199 or 200 has probability 4·10⁻⁴ for exact intervals).
// The same band holds for S3 = 0, whose estimator is as unbiased as the others. The
// test is deterministic (fixed seeds); it takes under a second in Release (measured:
// coverage 0.91 to 0.97 over the six indices).
TEST(SensitivitySlow, BootstrapIntervalsCoverTheIshigamiIndicesNinetyFivePerCentOfTheTime) {
  const Analytic exact = ishigami_indices();
  constexpr int kSeeds = 200;
  std::array<int, 3> first_in{}, total_in{};
  for (int seed = 0; seed < kSeeds; ++seed) {
    const auto s = static_cast<std::uint64_t>(seed);
    const Outputs o = run_design(SampleDesign::random(s, 512, 6), 3, uniform_pi, ishigami);
    const SobolIndices r = sobol_indices(o.a, o.b, o.ab_spans(), 1000, s);
    for (std::size_t i = 0; i < 3; ++i) {
      first_in[i] += inside(exact.first[i], r.index[i].first_interval);
      total_in[i] += inside(exact.total[i], r.index[i].total_interval);
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const double f = first_in[i] / double(kSeeds), t = total_in[i] / double(kSeeds);
    std::printf("  coverage of S%zu %.3f, of ST%zu %.3f\n", i + 1, f, i + 1, t);
    EXPECT_GE(f, 0.88) << "S" << i + 1;
    EXPECT_GE(t, 0.88) << "ST" << i + 1;
    EXPECT_LE(f, 0.995) << "S" << i + 1;
    EXPECT_LE(t, 0.995) << "ST" << i + 1;
  }
}

}  // namespace

}  // namespace test_sensitivity
