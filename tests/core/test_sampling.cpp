// Designs of experiments (core/sampling.hpp): marginals against their distributions
// (Kolmogorov–Smirnov, tests/core/test_ks.hpp), the Latin hypercube's strata, Sobol's
// published first points, Boost's engine and the net property, the integration error of
// Sobol against random points, independence of the order of evaluation, the grid's full
// factorial, and the error messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <numbers>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <boost/random/sobol.hpp>

#include "core/distributions.hpp"
#include "core/error.hpp"
#include "core/random.hpp"
#include "core/sampling.hpp"
#include "tests/core/test_ks.hpp"

namespace test_sampling {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <class F>
std::string message_of(F f) {
  try {
    f();
  } catch (const SimulationError& e) {
    return e.what();
  } catch (const std::invalid_argument& e) {
    return std::string("invalid_argument: ") + e.what();
  } catch (...) {
    return "(another exception type)";
  }
  return "(no exception)";
}

/// All points of a design, row i = sample i.
std::vector<std::vector<double>> all_points(const SampleDesign& design) {
  std::vector<std::vector<double>> rows(design.samples(), std::vector<double>(design.dimension()));
  for (std::uint64_t i = 0; i < design.samples(); ++i) design.point(i, rows[i]);
  return rows;
}

/// A permutation of [0, n) from keyed draws (Fisher–Yates), the same on every platform.
std::vector<std::uint64_t> shuffled_indices(std::uint64_t n, std::uint64_t key) {
  std::vector<std::uint64_t> idx(n);
  for (std::uint64_t i = 0; i < n; ++i) idx[i] = i;
  const RandomStream r(key, 0, 0);
  for (std::uint64_t i = n; i > 1; --i) std::swap(idx[i - 1], idx[r.bits(i) % i]);
  return idx;
}

const std::vector<Distribution>& study_distributions() {
  static const std::vector<Distribution> all = {
      Distribution::normal(1.0, 0.03),
      Distribution::lognormal(2e-6, 0.4),
      Distribution::truncated_normal(0.0, 1.0, -0.5, 2.0),
      Distribution::truncated_normal(0.0, 1.0, 10.0, kInf),
      Distribution::triangular(0.0, 1.0, 4.0),
      Distribution::uniform(-1.0, 3.0),
  };
  return all;
}

}  // namespace

TEST(SamplingKS, MarginalsOfEveryMethodFollowTheirDistributions) {
  // KS at level α = 0.001 (asymptotic critical value), N = 2048, fixed seeds. A
  // stratified design (LHS, or Sobol with N = 2^m) has every marginal one point per
  // cell of width 1/N, hence D ≤ 1/N exactly (plus the rounding of cdf ∘ quantile).
  const std::uint64_t n = 2048;
  const auto& dists = study_distributions();
  const auto d = static_cast<std::int64_t>(dists.size());
  const double critical = test::ks_critical_value(n, 0.001);
  for (const SampleDesign& design : {SampleDesign::random(11, static_cast<std::int64_t>(n), d),
                                     SampleDesign::latin_hypercube(12, static_cast<std::int64_t>(n), d),
                                     SampleDesign::sobol(13, static_cast<std::int64_t>(n), d)}) {
    const auto rows = all_points(design);
    for (std::size_t j = 0; j < dists.size(); ++j) {
      std::vector<double> x(n);
      for (std::uint64_t i = 0; i < n; ++i) x[i] = dists[j].quantile(rows[i][j]);
      const double ks = test::ks_statistic(x, [&](double v) { return dists[j].cdf(v); });
      EXPECT_LT(ks, critical) << design.describe() << ", " << dists[j].describe();
      if (design.method() != DesignMethod::random) {
        EXPECT_LE(ks, 1.0 / static_cast<double>(n) + 1e-9) << design.describe() << ", " << dists[j].describe();
      }
    }
  }
}

TEST(SamplingKS, RawUniformsOfRandomDesign) {
  const std::uint64_t n = 5000;
  const SampleDesign design = SampleDesign::random(2026, static_cast<std::int64_t>(n), 3);
  const auto rows = all_points(design);
  for (std::size_t j = 0; j < 3; ++j) {
    std::vector<double> u(n);
    for (std::uint64_t i = 0; i < n; ++i) u[i] = rows[i][j];
    EXPECT_LT(test::ks_statistic(u, [](double v) { return std::clamp(v, 0.0, 1.0); }),
              test::ks_critical_value(n, 0.001));
  }
  // The documented stream layout.
  const double u = to_unit(RandomStream(2026, 17, design_stream(DesignStreamPurpose::random, 2)).bits(0));
  EXPECT_EQ(rows[17][2], u);
}

TEST(SamplingKS, DiscreteFrequenciesUnderLatinHypercube) {
  // With one point per stratum, the count of each value is within 1 of N w_i / W.
  const Distribution d = Distribution::discrete({-1.0, 0.0, 2.0, 5.0}, {0.2, 0.5, 0.3, 0.0});
  for (const std::int64_t n : {7, 100, 999}) {
    const SampleDesign design = SampleDesign::latin_hypercube(5, n, 1);
    std::vector<int> count(4, 0);
    double u = 0.0;
    for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(n); ++i) {
      design.point(i, std::span<double>(&u, 1));
      const double x = d.quantile(u);
      count[x == -1.0 ? 0 : x == 0.0 ? 1 : x == 2.0 ? 2 : 3]++;
    }
    const std::vector<double> weights = {0.2, 0.5, 0.3, 0.0};
    for (std::size_t k = 0; k < 4; ++k)
      EXPECT_LE(std::abs(count[k] - static_cast<double>(n) * weights[k]), 1.0) << "n = " << n << ", k = " << k;
    EXPECT_EQ(count[3], 0);
  }
}

TEST(SamplingLHS, EveryStratumOfEveryDimensionHoldsExactlyOnePoint) {
  for (const std::int64_t n : {1, 2, 3, 5, 7, 10, 64, 100, 257, 1000, 1023, 1024, 4097}) {
    for (const std::uint64_t seed : {1ull, 99ull}) {
      const SampleDesign design = SampleDesign::latin_hypercube(seed, n, 4);
      const auto rows = all_points(design);
      for (std::size_t j = 0; j < 4; ++j) {
        std::vector<int> hits(static_cast<std::size_t>(n), 0);
        for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(n); ++i) {
          const double u = rows[i][j];
          ASSERT_GT(u, 0.0);
          ASSERT_LT(u, 1.0);
          const auto stratum = static_cast<std::uint64_t>(std::floor(u * static_cast<double>(n)));
          ASSERT_EQ(stratum, design.lhs_stratum(i, j));
          ++hits[stratum];
        }
        EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), n) << "N = " << n << ", seed " << seed << ", j = " << j;
      }
    }
  }
}

TEST(SamplingLHS, PermutationsOfDimensionsAndSeedsAreUnrelated) {
  // Spearman's rank correlation of π_j(i) with i and with each other: for independent
  // random permutations its standard deviation is 1/√(N − 1); allow 4 of them.
  const std::int64_t n = 3000;
  const SampleDesign a = SampleDesign::latin_hypercube(7, n, 3);
  const SampleDesign b = SampleDesign::latin_hypercube(8, n, 3);
  const auto rank_correlation = [&](auto ra, auto rb) {
    double s = 0.0;
    const double mid = (static_cast<double>(n) - 1.0) / 2.0;
    for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(n); ++i)
      s += (static_cast<double>(ra(i)) - mid) * (static_cast<double>(rb(i)) - mid);
    const double nd = static_cast<double>(n);
    return s / (nd * (nd * nd - 1.0) / 12.0);
  };
  const double bound = 4.0 / std::sqrt(static_cast<double>(n - 1));
  const auto identity = [](std::uint64_t i) { return i; };
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_LT(std::abs(rank_correlation(identity, [&](std::uint64_t i) { return a.lhs_stratum(i, j); })), bound);
    EXPECT_LT(std::abs(rank_correlation([&](std::uint64_t i) { return a.lhs_stratum(i, j); },
                                        [&](std::uint64_t i) { return b.lhs_stratum(i, j); })),
              bound);
  }
  EXPECT_LT(std::abs(rank_correlation([&](std::uint64_t i) { return a.lhs_stratum(i, 0); },
                                      [&](std::uint64_t i) { return a.lhs_stratum(i, 1); })),
            bound);
  // Not the identity, not a fixed shift.
  int fixed_points = 0;
  for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(n); ++i) fixed_points += a.lhs_stratum(i, 0) == i;
  EXPECT_LT(fixed_points, 10);  // a random permutation has 1 on average
}

TEST(SamplingSobol, UnshiftedFirstPointsArePublishedSobolValues) {
  // The first 8 points of the first two dimensions in Gray-code order, point 0 being the
  // origin (Bratley and Fox 1988; Joe and Kuo 2008; from point 1 on, the sequence Boost's
  // documentation of sobol_engine lists):
  //   dim 1: 0, 1/2, 3/4, 1/4, 3/8, 7/8, 5/8, 1/8
  //   dim 2: 0, 1/2, 1/4, 3/4, 3/8, 7/8, 1/8, 5/8
  // By hand: point i is the XOR of the direction numbers v_r for the bits r of i ⊕ ⌊i/2⌋;
  // dimension 1 has v = 1/2, 1/4, 1/8 (m = 1, 1, 1), dimension 2 (polynomial x + 1,
  // m_k = 2 m_{k−1} ⊕ m_{k−1}) v = 1/2, 3/4, 5/8 (m = 1, 3, 5); e.g. point 4, Gray code
  // 110₂: dim 1 1/4 ⊕ 1/8 = 3/8, dim 2 3/4 ⊕ 5/8 = 0.110₂ ⊕ 0.101₂ = 0.011₂ = 3/8.
  const double dim1[] = {0.0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125};
  const double dim2[] = {0.0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625};
  const SampleDesign design = SampleDesign::sobol(0, 8, 2, SobolShift::none);
  std::vector<double> u(2);
  for (std::uint64_t i = 0; i < 8; ++i) {
    design.point(i, u);
    // to_unit adds half a cell, 2⁻⁵³, so the origin is not 0.
    EXPECT_EQ(u[0], dim1[i] + 0x1p-53) << "i = " << i;
    EXPECT_EQ(u[1], dim2[i] + 0x1p-53) << "i = " << i;
  }
}

TEST(SamplingSobol, UnshiftedPointsEqualBoostEngineOutput) {
  // Boost's engine skips the zero point: its k-th vector (k ≥ 1) is point k.
  const std::size_t d = 10;
  const SampleDesign design =
      SampleDesign::sobol(0, std::int64_t{1} << 40, static_cast<std::int64_t>(d), SobolShift::none);
  boost::random::sobol engine(d);
  std::vector<double> u(d);
  for (std::uint64_t i = 1; i <= 2000; ++i) {
    design.point(i, u);
    for (std::size_t j = 0; j < d; ++j) ASSERT_EQ(u[j], to_unit(engine())) << "i = " << i << ", j = " << j;
  }
  // A jump far into the sequence: engine.seed(n) holds point n + 1.
  for (const std::uint64_t i : {123456789ull, (1ull << 40) - 1, 987654321012ull}) {
    engine.seed(i - 1);
    design.point(i, u);
    for (std::size_t j = 0; j < d; ++j) EXPECT_EQ(u[j], to_unit(engine())) << "i = " << i << ", j = " << j;
  }
}

TEST(SamplingSobol, ShiftedPointsAreInsideTheOpenCubeAndKeepTheNetProperty) {
  // N = 2^10: each dimension holds one point per cell [k/N, (k+1)/N); the first two
  // dimensions one point per dyadic box 2^-a × 2^-(10−a) ((0, m, 2)-net), after the shift too.
  const int m = 10;
  const std::uint64_t n = 1u << m;
  for (const std::uint64_t seed : {1ull, 2ull, 3ull}) {
    const SampleDesign design = SampleDesign::sobol(seed, static_cast<std::int64_t>(n), 8);
    const auto rows = all_points(design);
    for (std::size_t j = 0; j < 8; ++j) {
      std::vector<int> hits(n, 0);
      for (const auto& row : rows) {
        ASSERT_GT(row[j], 0.0);
        ASSERT_LT(row[j], 1.0);
        ++hits[static_cast<std::size_t>(std::floor(row[j] * static_cast<double>(n)))];
      }
      EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), static_cast<std::ptrdiff_t>(n)) << "j = " << j;
    }
    for (int a = 0; a <= m; ++a) {
      std::set<std::pair<std::uint64_t, std::uint64_t>> boxes;
      for (const auto& row : rows)
        boxes.emplace(static_cast<std::uint64_t>(std::ldexp(row[0], a)),
                      static_cast<std::uint64_t>(std::ldexp(row[1], m - a)));
      EXPECT_EQ(boxes.size(), n) << "a = " << a;
    }
    // The shift is the seed's: another seed gives other points.
    const auto other = all_points(SampleDesign::sobol(seed + 100, static_cast<std::int64_t>(n), 8));
    EXPECT_NE(rows[0], other[0]);
  }
}

TEST(SamplingSobol, IntegratesASmoothFunctionMuchBetterThanRandomPoints) {
  // ∫_[0,1]^4 f = 1 for f(x) = ∏ g(x_j), g(x) = (π/2) sin(π x). RMS error over 40
  // independent seeds (for Sobol: shifts) at N = 4096, against the theory for random
  // points, σ_f/√N with σ_f² = (1 + σ_g²)^4 − 1, σ_g² = π²/8 − 1 (σ_f/√N ≈ 0.0179), and for
  // a Latin hypercube, which removes the main effects Σ_j σ_g² = 4 σ_g² from σ_f²
  // (≈ 0.54 σ_f/√N). 40 replicates estimate an RMS to about 11 %.
  const int d = 4, replicates = 40;
  const std::int64_t n = 4096;
  const auto rms_error = [&](auto make) {
    double sum_sq = 0.0;
    std::vector<double> u(d);
    for (int r = 0; r < replicates; ++r) {
      const SampleDesign design = make(static_cast<std::uint64_t>(1000 + r));
      double s = 0.0;
      for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(n); ++i) {
        design.point(i, u);
        double f = 1.0;
        for (const double x : u) f *= std::numbers::pi / 2.0 * std::sin(std::numbers::pi * x);
        s += f;
      }
      const double err = s / static_cast<double>(n) - 1.0;
      sum_sq += err * err;
    }
    return std::sqrt(sum_sq / replicates);
  };
  const double var_g = std::numbers::pi * std::numbers::pi / 8.0 - 1.0;
  const double var_f = std::pow(1.0 + var_g, d) - 1.0;
  const double random_theory = std::sqrt(var_f / static_cast<double>(n));
  const double random = rms_error([&](std::uint64_t s) { return SampleDesign::random(s, n, d); });
  const double lhs = rms_error([&](std::uint64_t s) { return SampleDesign::latin_hypercube(s, n, d); });
  const double sobol = rms_error([&](std::uint64_t s) { return SampleDesign::sobol(s, n, d); });
  std::printf("RMS integration error at N = %lld: random %.3g (theory %.3g), LHS %.3g (theory %.3g), Sobol %.3g\n",
              static_cast<long long>(n), random, random_theory, lhs,
              std::sqrt((var_f - d * var_g) / static_cast<double>(n)), sobol);
  EXPECT_GT(random, 0.6 * random_theory);  // independent replicates, no hidden correlation
  EXPECT_LT(random, 1.5 * random_theory);
  EXPECT_LT(lhs, 0.8 * random_theory);
  EXPECT_LT(20.0 * sobol, random_theory);
  EXPECT_LT(10.0 * sobol, random);
}

TEST(Sampling, PointsDoNotDependOnTheOrderOfEvaluationOrTheThread) {
  const std::int64_t n = 500;
  const std::vector<SampleDesign> designs = {
      SampleDesign::random(3, n, 5), SampleDesign::latin_hypercube(3, n, 5), SampleDesign::sobol(3, n, 5),
      SampleDesign::sobol(3, n, 5, SobolShift::none), SampleDesign::grid({5, 4, 25})};
  for (const SampleDesign& design : designs) {
    const auto in_order = all_points(design);
    // Alone, in a shuffled order, on a design made afresh.
    const SampleDesign fresh = design;
    std::vector<std::vector<double>> shuffled(in_order.size());
    for (const std::uint64_t i : shuffled_indices(design.samples(), 77)) {
      shuffled[i].resize(design.dimension());
      fresh.point(i, shuffled[i]);
    }
    EXPECT_EQ(shuffled, in_order) << design.describe();
    // Two threads, interleaved indices.
    std::vector<std::vector<double>> threaded(in_order.size(), std::vector<double>(design.dimension()));
    const auto work = [&](std::uint64_t first) {
      for (std::uint64_t i = first; i < design.samples(); i += 2) design.point(i, threaded[i]);
    };
    std::thread t0(work, 0), t1(work, 1);
    t0.join();
    t1.join();
    EXPECT_EQ(threaded, in_order) << design.describe();
    // One point alone, on a design made for it.
    std::vector<double> alone(design.dimension());
    design.point(design.samples() - 1, alone);
    EXPECT_EQ(alone, in_order.back());
  }
}

TEST(SamplingGrid, FullFactorialWithTheLastDimensionFastest) {
  const SampleDesign grid = SampleDesign::grid({2, 3, 4});
  ASSERT_EQ(grid.samples(), 24u);
  ASSERT_EQ(grid.dimension(), 3u);
  std::set<std::vector<std::size_t>> seen;
  std::vector<std::size_t> k(3);
  std::vector<double> u(3);
  for (std::uint64_t i = 0; i < 24; ++i) {
    grid.point(i, k);
    EXPECT_LT(k[0], 2u);
    EXPECT_LT(k[1], 3u);
    EXPECT_LT(k[2], 4u);
    // Nested loops in list order: i = (k0·3 + k1)·4 + k2.
    EXPECT_EQ((k[0] * 3 + k[1]) * 4 + k[2], i);
    seen.insert(k);
    grid.point(i, u);
    const std::uint64_t levels[] = {2, 3, 4};
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(u[j], (static_cast<double>(k[j]) + 0.5) / static_cast<double>(levels[j]));
      EXPECT_EQ(static_cast<std::size_t>(std::floor(u[j] * static_cast<double>(levels[j]))), k[j]);
    }
  }
  EXPECT_EQ(seen.size(), 24u);  // every combination exactly once
  grid.point(1, k);
  EXPECT_EQ(k, (std::vector<std::size_t>{0, 0, 1}));
  grid.point(4, k);
  EXPECT_EQ(k, (std::vector<std::size_t>{0, 1, 0}));
  grid.point(23, k);
  EXPECT_EQ(k, (std::vector<std::size_t>{1, 2, 3}));
  // Grid midpoints through an equally weighted discrete distribution give the listed values.
  const Distribution values = Distribution::discrete_uniform({0.1, 0.2, 0.4});
  for (std::uint64_t i = 0; i < 24; ++i) {
    grid.point(i, u);
    grid.point(i, k);
    EXPECT_EQ(values.quantile(u[1]), (std::vector<double>{0.1, 0.2, 0.4})[k[1]]);
  }
  const SampleDesign single = SampleDesign::grid({1});
  EXPECT_EQ(single.samples(), 1u);
  std::vector<std::size_t> one(1);
  single.point(0, one);
  EXPECT_EQ(one[0], 0u);
}

TEST(Sampling, DimensionLimitOfSobolIsBoosts) {
  EXPECT_EQ(kSobolMaxDimension, 3667);
  const SampleDesign big = SampleDesign::sobol(1, 16, kSobolMaxDimension);
  std::vector<double> u(static_cast<std::size_t>(kSobolMaxDimension));
  big.point(15, u);
  for (const double x : u) {
    ASSERT_GT(x, 0.0);
    ASSERT_LT(x, 1.0);
  }
  EXPECT_EQ(message_of([] { SampleDesign::sobol(1, 16, 3668); }),
            "sobol design: parameter dimension = 3668 violates 1 <= dimension <= 3667 (the dimensions of "
            "Boost.Random's Sobol table)");
}

TEST(Sampling, BadInputNamesTheKeyAndTheRule) {
  EXPECT_EQ(message_of([] { SampleDesign::random(1, 0, 3); }),
            "random design: parameter samples = 0 violates 1 <= samples <= 2^52");
  EXPECT_EQ(message_of([] { SampleDesign::latin_hypercube(1, -5, 3); }),
            "latin hypercube design: parameter samples = -5 violates 1 <= samples <= 2^52");
  EXPECT_EQ(message_of([] { SampleDesign::sobol(1, kMaxDesignSamples + 1, 3); }),
            "sobol design: parameter samples = 4503599627370497 violates 1 <= samples <= 2^52");
  EXPECT_EQ(message_of([] { SampleDesign::latin_hypercube(1, 10, 0); }),
            "latin hypercube design: parameter dimension = 0 violates 1 <= dimension < 2^24");
  EXPECT_EQ(message_of([] { SampleDesign::sobol(1, 10, -1); }),
            "sobol design: parameter dimension = -1 violates 1 <= dimension <= 3667 (the dimensions of "
            "Boost.Random's Sobol table)");
  EXPECT_EQ(message_of([] { SampleDesign::grid({}); }),
            "grid design: parameter dimension = 0 violates 1 <= dimension < 2^24 (at least one list of values)");
  EXPECT_EQ(message_of([] {
              SampleDesign::grid({3, 0, 2});
            }),
            "grid design: parameter levels[1] = 0 violates levels[1] >= 1 (a non-empty list)");
  EXPECT_EQ(message_of([] {
              SampleDesign::grid({1 << 30, 1 << 30});
            }),
            "grid design: parameter levels[1] = 1073741824 violates the product of all levels <= 2^52 (levels "
            "before it multiply to 1073741824)");
  const SampleDesign lhs = SampleDesign::latin_hypercube(1, 10, 2);
  std::vector<double> u2(2), u3(3);
  std::vector<std::size_t> k2(2);
  EXPECT_EQ(message_of([&] { lhs.point(10, u2); }),
            "invalid_argument: latin_hypercube(samples = 10, dimension = 2, seed = 1): parameter i = 10 violates i "
            "< samples = 10");
  EXPECT_EQ(message_of([&] { lhs.point(0, u3); }),
            "invalid_argument: latin_hypercube(samples = 10, dimension = 2, seed = 1): parameter output size = 3 "
            "violates output size = dimension = 2");
  EXPECT_EQ(message_of([&] { lhs.point(0, k2); }),
            "invalid_argument: latin_hypercube(samples = 10, dimension = 2, seed = 1): parameter method = "
            "latin_hypercube violates grid (only a grid has level indices)");
  EXPECT_EQ(SampleDesign::grid({2, 3}).describe(), "grid(samples = 6, dimension = 2, levels = [2, 3])");
  EXPECT_EQ(SampleDesign::sobol(7, 1024, 3).describe(),
            "sobol(samples = 1024, dimension = 3, seed = 7, digital shift)");
}

}  // namespace test_sampling
