#include <gtest/gtest.h>

#include <cmath>

#include "core/random.hpp"

using pztsim::RandomStream;

TEST(RandomStream, SameKeySameNumbersInAnyOrder) {
  RandomStream a(42, 7, 3), b(42, 7, 3);
  std::vector<double> fwd, back(1000);
  for (std::uint64_t k = 0; k < 1000; ++k) fwd.push_back(a.normal(k));
  for (std::uint64_t k = 1000; k-- > 0;) back[k] = b.normal(k);
  EXPECT_EQ(fwd, back);
}

TEST(RandomStream, DifferentKeysGiveDifferentStreams) {
  RandomStream base(1, 0, 0);
  for (auto s : {RandomStream(2, 0, 0), RandomStream(1, 1, 0), RandomStream(1, 0, 1)}) {
    int equal = 0;
    for (std::uint64_t k = 0; k < 1000; ++k) equal += base.bits(k) == s.bits(k);
    EXPECT_EQ(equal, 0);
  }
}

TEST(RandomStream, MomentsOfNormalDraws) {
  // Mean 0 and variance 1 within 5 standard errors for n = 200000.
  RandomStream r(2026, 0, 0);
  const int n = 200000;
  double s = 0, s2 = 0;
  for (int k = 0; k < n; ++k) {
    const double v = r.normal(static_cast<std::uint64_t>(k));
    s += v;
    s2 += v * v;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / n));
}

TEST(RandomStream, UniformStaysInOpenInterval) {
  RandomStream r(0, 0, 0);
  for (std::uint64_t k = 0; k < 100000; ++k) {
    const double u = r.uniform(k);
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
}
