// Distributions (core/distributions.hpp) against closed forms and published values:
// Φ⁻¹ from Wichura's AS 241 as tabulated (e.g. Φ⁻¹(0.975) = 1.959963984540054,
// Φ⁻¹(0.999) = 3.090232306167813, Φ⁻¹(1e-10) = −6.361340902404056), the inverse CDFs of
// the uniform, triangular and lognormal laws in closed form, and the truncated normal
// against a bisection on std::erfc (an implementation independent of Boost's).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/distributions.hpp"
#include "core/error.hpp"

namespace test_distributions {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kZ975 = 1.959963984540054;  // Φ⁻¹(0.975)
const double kSqrt2 = std::numbers::sqrt2;

/// Φ and Q = 1 − Φ from the C library's erfc (each accurate in its own tail).
double phi_ref(double x) { return 0.5 * std::erfc(-x / kSqrt2); }
double q_ref(double x) { return 0.5 * std::erfc(x / kSqrt2); }

/// The root of a decreasing function g on [lo, hi] by bisection to the last bit.
template <class G>
double bisect_decreasing(const G& g, double lo, double hi) {
  for (int k = 0; k < 2000; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (g(mid) > 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Standard normal truncated to [a, +∞), a > 0: Q(x) = (1 − u) Q(a).
double upper_tail_quantile_ref(double a, double u) {
  const double target = (1.0 - u) * q_ref(a);
  return bisect_decreasing([&](double x) { return q_ref(x) - target; }, a, a + 60.0);
}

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

const std::vector<double> kProbes = {1e-12, 1e-6, 0.01, 0.1, 0.25, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0 - 1e-6};

}  // namespace

TEST(Distribution, NormalQuantileAgainstPublishedValues) {
  const Distribution n01 = Distribution::normal(0.0, 1.0);
  EXPECT_NEAR(n01.quantile(0.975), kZ975, 1e-15);
  EXPECT_NEAR(n01.quantile(0.025), -kZ975, 1e-15);
  EXPECT_NEAR(n01.quantile(0.5), 0.0, 1e-16);
  EXPECT_NEAR(n01.quantile(0.999), 3.090232306167813, 4e-15);
  EXPECT_NEAR(n01.quantile(0.001), -3.090232306167813, 4e-15);
  EXPECT_NEAR(n01.quantile(1e-10), -6.361340902404056, 1e-14);
  EXPECT_NEAR(n01.quantile(0.8413447460685429), 1.0, 1e-15);  // Φ(1)
  const Distribution n = Distribution::normal(1.0, 0.03);
  EXPECT_NEAR(n.quantile(0.975), 1.0 + 0.03 * kZ975, 1e-15);
  EXPECT_NEAR(n.cdf(1.0 + 0.03 * kZ975), 0.975, 1e-15);
  EXPECT_NEAR(n.cdf(1.03), 0.8413447460685429, 1e-15);
  EXPECT_EQ(n.cdf(-kInf), 0.0);
  EXPECT_EQ(n.cdf(kInf), 1.0);
  EXPECT_EQ(n.kind(), DistributionKind::normal);
}

TEST(Distribution, NormalWithZeroSigmaIsAPointMass) {
  const Distribution d = Distribution::normal(2.5, 0.0);
  for (const double u : kProbes) EXPECT_EQ(d.quantile(u), 2.5);
  EXPECT_EQ(d.cdf(2.4999), 0.0);
  EXPECT_EQ(d.cdf(2.5), 1.0);
  EXPECT_EQ(d.cdf(kInf), 1.0);
}

TEST(Distribution, UniformClosedForm) {
  const Distribution d = Distribution::uniform(-1.0, 3.0);
  for (const double u : kProbes) {
    EXPECT_NEAR(d.quantile(u), -1.0 + 4.0 * u, 1e-15);
    EXPECT_NEAR(d.cdf(-1.0 + 4.0 * u), u, 1e-15);
  }
  EXPECT_EQ(d.cdf(-2.0), 0.0);
  EXPECT_EQ(d.cdf(3.0), 1.0);
  EXPECT_EQ(d.cdf(-kInf), 0.0);
  EXPECT_EQ(d.cdf(kInf), 1.0);
}

TEST(Distribution, LognormalIsParametrisedByItsMedian) {
  // X = m exp(s Z), m = 2, s = 0.5: median m, F⁻¹(0.975) = m exp(s·1.959963984540054).
  const Distribution d = Distribution::lognormal(2.0, 0.5);
  EXPECT_NEAR(d.quantile(0.5), 2.0, 1e-15);
  EXPECT_NEAR(d.quantile(0.975), 2.0 * std::exp(0.5 * kZ975), 1e-14);
  EXPECT_NEAR(d.quantile(0.025), 2.0 * std::exp(-0.5 * kZ975), 1e-15);
  EXPECT_NEAR(d.cdf(2.0), 0.5, 1e-15);
  EXPECT_NEAR(d.cdf(2.0 * std::exp(0.5)), 0.8413447460685429, 1e-15);  // log(x/m)/s = 1
  EXPECT_EQ(d.cdf(0.0), 0.0);
  EXPECT_EQ(d.cdf(-1.0), 0.0);
  EXPECT_EQ(d.cdf(kInf), 1.0);
  const Distribution point = Distribution::lognormal(3.0, 0.0);
  EXPECT_EQ(point.quantile(0.9), 3.0);
  EXPECT_EQ(point.cdf(2.9), 0.0);
  EXPECT_EQ(point.cdf(3.0), 1.0);
}

TEST(Distribution, TriangularClosedFormInverse) {
  // F⁻¹(u) = a + √(u(b − a)(c − a)) for u ≤ (c − a)/(b − a), else b − √((1 − u)(b − a)(b − c)).
  const double a = 0.0, c = 1.0, b = 4.0;
  const Distribution d = Distribution::triangular(a, c, b);
  for (const double u : kProbes) {
    const double expected =
        u <= (c - a) / (b - a) ? a + std::sqrt(u * (b - a) * (c - a)) : b - std::sqrt((1.0 - u) * (b - a) * (b - c));
    EXPECT_NEAR(d.quantile(u), expected, 1e-14) << "u = " << u;
  }
  EXPECT_NEAR(d.quantile(0.25), 1.0, 1e-15);  // the mode holds F = (c − a)/(b − a)
  EXPECT_NEAR(d.cdf(1.0), 0.25, 1e-15);
  EXPECT_NEAR(d.cdf(2.0), 1.0 - 4.0 / 12.0, 1e-15);  // 1 − (b − x)²/((b − a)(b − c))
  // The mode at a bound: F⁻¹(u) = 1 − √(1 − u) for triangular(0, 0, 1).
  const Distribution left = Distribution::triangular(0.0, 0.0, 1.0);
  EXPECT_NEAR(left.quantile(0.75), 0.5, 1e-15);
  EXPECT_NEAR(left.quantile(0.19), 0.1, 1e-15);
}

TEST(Distribution, TruncatedNormalHalfNormal) {
  // N(0, 1) on [0, ∞): F⁻¹(u) = Φ⁻¹((1 + u)/2), F(x) = erf(x/√2).
  const Distribution d = Distribution::truncated_normal(0.0, 1.0, 0.0, kInf);
  EXPECT_NEAR(d.quantile(0.5), 0.6744897501960817, 1e-15);
  EXPECT_NEAR(d.quantile(0.95), kZ975, 1e-14);
  for (const double x : {0.1, 0.5, 1.0, 2.0, 5.0}) EXPECT_NEAR(d.cdf(x), std::erf(x / kSqrt2), 1e-15);
  EXPECT_EQ(d.cdf(-0.1), 0.0);
  EXPECT_EQ(d.cdf(kInf), 1.0);
}

TEST(Distribution, TruncatedNormalFarInATailKeepsItsPrecision) {
  // Φ(10) rounds to 1: the textbook Φ⁻¹(Φ(a) + u (Φ(b) − Φ(a))) has nothing left.
  ASSERT_EQ(phi_ref(10.0), 1.0);
  for (const double a : {5.0, 10.0, 20.0, 35.0}) {
    const Distribution upper = Distribution::truncated_normal(0.0, 1.0, a, kInf);
    const Distribution lower = Distribution::truncated_normal(0.0, 1.0, -kInf, -a);
    for (const double u : kProbes) {
      const double ref = upper_tail_quantile_ref(a, u);
      EXPECT_NEAR(upper.quantile(u), ref, 1e-13 * ref) << "a = " << a << ", u = " << u;
      EXPECT_NEAR(lower.quantile(1.0 - u), -ref, 1e-13 * ref) << "a = " << a << ", u = " << u;
      EXPECT_GE(upper.quantile(u), a);
      EXPECT_LE(lower.quantile(u), -a);
    }
  }
  // Shifted and scaled: mean 1, sigma 0.01, truncated 12 sigma above the mean.
  const Distribution d = Distribution::truncated_normal(1.0, 0.01, 1.12, 1.2);
  const double ref =
      bisect_decreasing([](double x) { return q_ref(x) - (0.7 * q_ref(12.0) + 0.3 * q_ref(20.0)); }, 12.0, 20.0);
  EXPECT_NEAR(d.quantile(0.3), 1.0 + 0.01 * ref, 1e-14);
}

TEST(Distribution, TruncatedNormalTwoSided) {
  // N(0.5, 2²) on [−1, 2]: Φ(ξ) = (1 − u) Φ(α) + u Φ(β), α = −0.75, β = 0.75.
  const Distribution d = Distribution::truncated_normal(0.5, 2.0, -1.0, 2.0);
  const double alpha = -0.75, beta = 0.75;
  for (const double u : kProbes) {
    const double target = (1.0 - u) * phi_ref(alpha) + u * phi_ref(beta);
    const double xi = bisect_decreasing([&](double x) { return target - phi_ref(x); }, alpha, beta);
    EXPECT_NEAR(d.quantile(u), 0.5 + 2.0 * xi, 1e-13) << "u = " << u;
  }
  EXPECT_NEAR(d.quantile(0.5), 0.5, 1e-15);  // symmetric about the mean
  // Untruncated (−∞, ∞) is the normal.
  const Distribution whole = Distribution::truncated_normal(1.0, 0.5, -kInf, kInf);
  EXPECT_NEAR(whole.quantile(0.975), 1.0 + 0.5 * kZ975, 1e-15);
}

TEST(Distribution, CdfOfQuantileIsTheIdentity) {
  const std::vector<Distribution> all = {
      Distribution::normal(1.0, 0.03),
      Distribution::uniform(-2.0, 5.0),
      Distribution::lognormal(2e-6, 0.3),
      Distribution::truncated_normal(0.0, 1.0, -0.5, 2.0),
      Distribution::truncated_normal(0.0, 1.0, 10.0, kInf),
      Distribution::truncated_normal(3.0, 2.0, -kInf, -40.0),
      Distribution::triangular(-1.0, 0.2, 3.0),
  };
  for (const Distribution& d : all)
    for (const double u : kProbes)
      EXPECT_NEAR(d.cdf(d.quantile(u)), u, 1e-10 * u + 4e-15) << d.describe() << " u = " << u;
}

TEST(Distribution, DiscreteSmallestIndexWithCumulativeWeightAtLeastU) {
  // Listed {3, 1, 2} with weights {1, 2, 1}: sorted {1, 2, 3}, C = {2, 3, 4}, W = 4.
  const Distribution d = Distribution::discrete({3.0, 1.0, 2.0}, {1.0, 2.0, 1.0});
  const auto& p = std::get<DiscreteParameters>(d.parameters());
  EXPECT_EQ(p.values, (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(p.weights, (std::vector<double>{2.0, 1.0, 1.0}));
  EXPECT_EQ(d.quantile(0.1), 1.0);
  EXPECT_EQ(d.quantile(0.5), 1.0);  // u·W = C_0 exactly: the lower value
  EXPECT_EQ(d.quantile(0.500001), 2.0);
  EXPECT_EQ(d.quantile(0.75), 2.0);  // u·W = C_1
  EXPECT_EQ(d.quantile(0.76), 3.0);
  EXPECT_EQ(d.quantile(0.999999), 3.0);
  EXPECT_EQ(d.cdf(0.5), 0.0);
  EXPECT_EQ(d.cdf(1.0), 0.5);
  EXPECT_EQ(d.cdf(2.5), 0.75);
  EXPECT_EQ(d.cdf(3.0), 1.0);
  // A value of weight 0 is never drawn.
  const Distribution z = Distribution::discrete({1.0, 2.0, 3.0}, {1.0, 0.0, 1.0});
  EXPECT_EQ(z.quantile(0.5), 1.0);
  EXPECT_EQ(z.quantile(0.5000001), 3.0);
  EXPECT_EQ(z.cdf(2.0), 0.5);
  // Equal weights.
  const Distribution e = Distribution::discrete_uniform({10.0, 20.0, 30.0, 40.0});
  for (int k = 0; k < 4; ++k) EXPECT_EQ(e.quantile((k + 0.5) / 4.0), 10.0 * (k + 1));
}

TEST(Distribution, Describe) {
  EXPECT_EQ(Distribution::normal(1.0, 0.03).describe(), "normal(mean = 1, sigma = 0.03)");
  EXPECT_EQ(Distribution::uniform(0.0, 2.5).describe(), "uniform(low = 0, high = 2.5)");
  EXPECT_EQ(Distribution::lognormal(2e-6, 0.1).describe(), "lognormal(median = 2e-06, sigma_log = 0.1)");
  EXPECT_EQ(Distribution::truncated_normal(0.0, 1.0, 0.0, kInf).describe(),
            "truncated_normal(mean = 0, sigma = 1, low = 0, high = inf)");
  EXPECT_EQ(Distribution::triangular(0.0, 1.0, 4.0).describe(), "triangular(low = 0, mode = 1, high = 4)");
  EXPECT_EQ(Distribution::discrete({2.0, 1.0}, {1.0, 3.0}).describe(), "discrete(values = [1, 2], weights = [3, 1])");
  EXPECT_EQ(distribution_kind_name(Distribution::triangular(0.0, 1.0, 4.0).kind()), std::string("triangular"));
  EXPECT_EQ(Distribution::discrete({1.0}, {1.0}).kind(), DistributionKind::discrete);
  EXPECT_EQ(Distribution::truncated_normal(0.0, 1.0, 0.0, 1.0).kind(), DistributionKind::truncated_normal);
}

TEST(Distribution, BadParametersNameTheKeyAndTheRule) {
  EXPECT_EQ(message_of([] { Distribution::normal(0.0, -1.0); }),
            "normal distribution: parameter sigma = -1 violates sigma >= 0 (finite)");
  EXPECT_EQ(message_of([] { Distribution::normal(std::nan(""), 1.0); }),
            "normal distribution: parameter mean = nan violates mean finite");
  EXPECT_EQ(message_of([] { Distribution::normal(0.0, kInf, "distribution of plant.k"); }),
            "distribution of plant.k: parameter sigma = inf violates sigma >= 0 (finite)");
  EXPECT_EQ(message_of([] { Distribution::uniform(2.0, 1.0); }),
            "uniform distribution: parameter high = 1 violates high > low (low = 2), finite");
  EXPECT_EQ(message_of([] { Distribution::uniform(1.0, 1.0); }),
            "uniform distribution: parameter high = 1 violates high > low (low = 1), finite");
  EXPECT_EQ(message_of([] { Distribution::lognormal(0.0, 0.1); }),
            "lognormal distribution: parameter median = 0 violates median > 0 (finite)");
  EXPECT_EQ(message_of([] { Distribution::lognormal(1.0, -0.1); }),
            "lognormal distribution: parameter sigma_log = -0.1 violates sigma_log >= 0 (finite)");
  EXPECT_EQ(message_of([] { Distribution::truncated_normal(0.0, 0.0, 0.0, 1.0); }),
            "truncated normal distribution: parameter sigma = 0 violates sigma > 0 (finite)");
  EXPECT_EQ(message_of([] { Distribution::truncated_normal(0.0, 1.0, 1.0, 1.0); }),
            "truncated normal distribution: parameter high = 1 violates high > low (low = 1)");
  EXPECT_EQ(message_of([] { Distribution::truncated_normal(0.0, 1.0, std::nan(""), 1.0); }),
            "truncated normal distribution: parameter low = nan violates low < +inf (not NaN)");
  EXPECT_EQ(message_of([] { Distribution::truncated_normal(0.0, 1.0, 40.0, kInf); }),
            "truncated normal distribution: parameter low = 40 violates P(low <= X <= high) >= 1e-300 for X ~ "
            "normal(mean = 0, sigma = 1), [low, high] = [40, inf]");
  EXPECT_EQ(message_of([] { Distribution::truncated_normal(0.0, 1.0, -kInf, -39.0); }),
            "truncated normal distribution: parameter high = -39 violates P(low <= X <= high) >= 1e-300 for X ~ "
            "normal(mean = 0, sigma = 1), [low, high] = [-inf, -39]");
  EXPECT_EQ(message_of([] { Distribution::triangular(0.0, 2.0, 1.0); }),
            "triangular distribution: parameter mode = 2 violates low <= mode <= high ([low, high] = [0, 1]), finite");
  EXPECT_EQ(message_of([] { Distribution::triangular(1.0, 1.0, 0.0); }),
            "triangular distribution: parameter high = 0 violates high > low (low = 1), finite");
  EXPECT_EQ(message_of([] { Distribution::discrete({}, {}); }),
            "discrete distribution: parameter values = [] violates at least one value");
  EXPECT_EQ(message_of([] {
              Distribution::discrete({1.0, 2.0}, {1.0});
            }),
            "discrete distribution: parameter weights = [1] violates as many entries as values (2)");
  EXPECT_EQ(message_of([] {
              Distribution::discrete({1.0, 2.0}, {1.0, -1.0});
            }),
            "discrete distribution: parameter weights[1] = -1 violates weights[i] >= 0 (finite)");
  EXPECT_EQ(message_of([] {
              Distribution::discrete({1.0, 2.0}, {0.0, 0.0});
            }),
            "discrete distribution: parameter weights = [0, 0] violates a positive, finite sum");
  EXPECT_EQ(message_of([] {
              Distribution::discrete({1.0, kInf}, {1.0, 1.0});
            }),
            "discrete distribution: parameter values[1] = inf violates finite");
  // u outside (0, 1) and a NaN x are programming errors.
  const Distribution n = Distribution::normal(1.0, 0.03);
  EXPECT_EQ(message_of([&] { n.quantile(0.0); }),
            "invalid_argument: normal(mean = 1, sigma = 0.03): parameter u = 0 violates 0 < u < 1");
  EXPECT_EQ(message_of([&] { n.quantile(1.0); }),
            "invalid_argument: normal(mean = 1, sigma = 0.03): parameter u = 1 violates 0 < u < 1");
  EXPECT_EQ(message_of([&] { n.quantile(std::nan("")); }),
            "invalid_argument: normal(mean = 1, sigma = 0.03): parameter u = nan violates 0 < u < 1");
  EXPECT_EQ(message_of([&] { n.cdf(std::nan("")); }),
            "invalid_argument: normal(mean = 1, sigma = 0.03): parameter x = nan violates x not NaN");
}

TEST(Distribution, ExtremeUniformsStayFiniteAndInRange) {
  // The smallest and largest uniforms a design produces (to_unit: 2⁻⁵³ and 1 − 2⁻⁵³), and
  // a u so small that the tail probability underflows.
  const double lo = 0x1p-53, hi = 1.0 - 0x1p-53;
  const Distribution tn = Distribution::truncated_normal(0.0, 1.0, -kInf, -37.0);
  for (const double u : {1e-320, lo, hi}) {
    const double x = tn.quantile(u);
    EXPECT_TRUE(std::isfinite(x)) << u;
    EXPECT_LE(x, -37.0);
  }
  const Distribution n = Distribution::normal(0.0, 1.0);
  EXPECT_NEAR(n.quantile(lo), -n.quantile(hi), 1e-12);
  EXPECT_TRUE(std::isfinite(n.quantile(lo)));
  const Distribution t = Distribution::triangular(0.0, 0.5, 1.0);
  EXPECT_GT(t.quantile(lo), 0.0);
  EXPECT_LT(t.quantile(hi), 1.0);
}

}  // namespace test_distributions
