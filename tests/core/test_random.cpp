#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "core/random.hpp"

namespace test_random {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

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

TEST(RandomStream, UniformOfTheExtremeBitsStaysInsideTheInterval) {
  // (⌊b/2^11⌋ + 1/2)·2^−53 in double: exact below 1/2; above, the tie rounds to even, and
  // the all-ones value, which would round to 1, is held at 1 − 2^−53.
  EXPECT_EQ(RandomStream::uniform_of_bits(0), 0x1p-54);
  EXPECT_EQ(RandomStream::uniform_of_bits(0x7fffffffffffffffull), 0.5 - 0x1p-54);
  EXPECT_EQ(RandomStream::uniform_of_bits(0x8000000000000000ull), 0.5);
  EXPECT_EQ(RandomStream::uniform_of_bits(0xffffffffffffffffull - 0x800), 1.0 - 0x1p-52);
  EXPECT_EQ(RandomStream::uniform_of_bits(0xffffffffffffffffull), 1.0 - 0x1p-53);
}

TEST(RandomStream, SampleAndStreamIndicesHave32Bits) {
  EXPECT_NO_THROW(RandomStream(0, RandomStream::kMaxIndex, RandomStream::kMaxIndex));
  EXPECT_THROW(RandomStream(0, RandomStream::kMaxIndex + 1, 0), std::out_of_range);
  EXPECT_THROW(RandomStream(0, 0, RandomStream::kMaxIndex + 1), std::out_of_range);
  EXPECT_THROW(RandomStream(0, ~0ull, 0), std::out_of_range);
  // Keys that a sum, an xor or a truncation of the words would merge stay apart.
  const RandomStream base(5, 1, 0);
  for (auto s : {RandomStream(5, 0, 1), RandomStream(5, 0, RandomStream::kMaxIndex), RandomStream(4, 1, 1),
                 RandomStream(5 + (1ull << 32), 1, 0)}) {
    int equal = 0;
    for (std::uint64_t k = 0; k < 1000; ++k) equal += base.bits(k) == s.bits(k);
    EXPECT_EQ(equal, 0);
  }
}

// Known-answer vectors of Philox2x64-10: the three "philox2x64 10" lines of Random123's
// tests/kat_vectors (Random123 1.14, github.com/DEShawResearch/random123), each
// "counter word 0, counter word 1, key word 0, then the two output words".
struct PhiloxKat {
  std::uint64_t ctr0, ctr1, key0, out0, out1;
};
constexpr PhiloxKat kPhilox2x64_10[] = {
    {0x0000000000000000ull, 0x0000000000000000ull, 0x0000000000000000ull, 0xca00a0459843d731ull, 0x66c24222c9a845b5ull},
    {0xffffffffffffffffull, 0xffffffffffffffffull, 0xffffffffffffffffull, 0x65b021d60cd8310full, 0x4d02f3222f86df20ull},
    {0x243f6a8885a308d3ull, 0x13198a2e03707344ull, 0xa4093822299f31d0ull, 0x0a5e742c2997341cull, 0xb0f883d38000de5dull},
};

TEST(RandomStream, Random123MatchesItsKnownAnswers) {
  // The library alone, called as Random123's own tests call it.
  for (const auto& v : kPhilox2x64_10) {
    const RandomStream::Philox::ctr_type out = RandomStream::Philox{}({{v.ctr0, v.ctr1}}, {{v.key0}});
    EXPECT_EQ(out[0], v.out0) << std::hex << v.ctr0;
    EXPECT_EQ(out[1], v.out1) << std::hex << v.ctr0;
  }
}

TEST(RandomStream, BlocksAreTheKnownAnswersOfTheDocumentedKeyLayout) {
  // core/random.hpp: key = {seed}, counter = {n, sample·2^32 + stream}. Each vector's
  // key and counter words read back as (seed, sample, stream, n), through the class.
  for (const auto& v : kPhilox2x64_10) {
    const RandomStream r(v.key0, v.ctr1 >> 32, v.ctr1 & 0xffffffffull);
    const std::uint64_t n = v.ctr0;
    const std::array<std::uint64_t, 2> w = r.block(n);
    EXPECT_EQ(w[0], v.out0) << std::hex << n;
    EXPECT_EQ(w[1], v.out1) << std::hex << n;
    // normal(n) is Box–Muller on the two words of block n, for every n.
    const double u1 = (static_cast<double>(v.out0 >> 11) + 0.5) / 9007199254740992.0;
    const double u2 = (static_cast<double>(v.out1 >> 11) + 0.5) / 9007199254740992.0;
    EXPECT_DOUBLE_EQ(r.normal(n), std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2));
    if (n >> 63) continue;  // bits(2n) exists for n < 2^63 only (the all-ones vector)
    EXPECT_EQ(r.bits(2 * n), v.out0);
    EXPECT_EQ(r.bits(2 * n + 1), v.out1);
    EXPECT_EQ(r.uniform(2 * n), u1);
    EXPECT_EQ(r.uniform(2 * n + 1), u2);
  }
}

TEST(RandomStream, DrawsDoNotDependOnOrderOrOnOtherStreams) {
  const std::uint64_t n = 4096;
  const RandomStream a(42, 7, 3);
  std::vector<std::uint64_t> bits(n);
  std::vector<double> uni(n), nor(n);
  for (std::uint64_t k = 0; k < n; ++k) bits[k] = a.bits(k), uni[k] = a.uniform(k), nor[k] = a.normal(k);

  // The same counters in a shuffled order, a fresh stream for every draw (as the sensor
  // makes one per tick), with draws of the neighbouring keys in between.
  std::vector<std::uint64_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::mt19937_64 shuffle_rng(2011);
  std::shuffle(order.begin(), order.end(), shuffle_rng);
  const RandomStream others[] = {RandomStream(42, 7, 4), RandomStream(42, 8, 3), RandomStream(43, 7, 3)};
  std::vector<std::uint64_t> bits2(n);
  std::vector<double> uni2(n), nor2(n), other_draws;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t k = order[i];
    for (const auto& o : others) other_draws.push_back(o.normal(order[(i + 1) % n]) + o.uniform(k));
    bits2[k] = RandomStream(42, 7, 3).bits(k);
    nor2[k] = RandomStream(42, 7, 3).normal(k);
    uni2[k] = RandomStream(42, 7, 3).uniform(k);
  }
  EXPECT_EQ(bits2, bits);
  EXPECT_EQ(uni2, uni);
  EXPECT_EQ(nor2, nor);
  EXPECT_EQ(other_draws.size(), 3 * n);
}

namespace {
/// Pearson's χ² of counts against equal expected counts.
double chi_square(const std::vector<double>& counts, double expected) {
  double x2 = 0;
  for (double c : counts) x2 += (c - expected) * (c - expected) / expected;
  return x2;
}
}  // namespace

TEST(RandomStream, UniformPassesChiSquareOnItsHighAndLowBitsAndOnPairs) {
  // 2^20 draws into 1024 equal cells, for three keys: χ² with 1023 degrees of freedom
  // lies in [822.2, 1252.6] with probability 1 − 2·10⁻⁶ (scipy.stats.chi2.ppf(1e-6, 1023)
  // and .isf(1e-6, 1023)). Too small a χ² fails too: a counter leaking through would
  // be too even. Cells: the top 10 bits of the 53 (⌊1024 u⌋), the lowest 10 of the 53
  // that uniform() takes (bits 11 … 20 of bits(k); above u = 1/2 a double holds only 52
  // of them, so they are read from bits()), and the pair (uniform(2k), uniform(2k+1)) of
  // one block, the two uniforms of normal(k), on a 32 × 32 grid.
  const std::uint64_t n = 1u << 20;
  const double lo = 822.2, hi = 1252.6, expected = static_cast<double>(n) / 1024.0;
  for (const RandomStream& r : {RandomStream(1, 0, 0), RandomStream(2026, 3, 1), RandomStream(~0ull, 0, 5)}) {
    std::vector<double> top(1024, 0.0), low(1024, 0.0), pair(1024, 0.0);
    for (std::uint64_t k = 0; k < n; ++k) {
      const double u = r.uniform(k);
      top[static_cast<std::size_t>(u * 1024.0)] += 1;
      low[static_cast<std::size_t>((r.bits(k) >> 11) % 1024)] += 1;
      const double u1 = r.uniform(2 * k), u2 = r.uniform(2 * k + 1);
      pair[static_cast<std::size_t>(u1 * 32.0) * 32 + static_cast<std::size_t>(u2 * 32.0)] += 1;
    }
    for (const auto& [name, counts] : {std::pair{"top bits", &top}, {"low bits", &low}, {"pairs", &pair}}) {
      const double x2 = chi_square(*counts, expected);
      EXPECT_GT(x2, lo) << name;
      EXPECT_LT(x2, hi) << name;
    }
  }
}

TEST(RandomStream, UniformPassesKolmogorovSmirnov) {
  // 2^16 draws against the uniform CDF: √n·D_n lies in [0.2775, 2.693] with probability
  // 1 − 2·10⁻⁶ (the Kolmogorov distribution, scipy.stats.kstwobign.ppf(1e-6) and
  // .isf(1e-6)); a sample far more even than random falls below.
  const std::size_t n = 1u << 16;
  RandomStream r(314159, 2, 7);
  std::vector<double> u(n);
  for (std::size_t k = 0; k < n; ++k) u[k] = r.uniform(k);
  std::sort(u.begin(), u.end());
  double d = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double f = static_cast<double>(i) / n, g = static_cast<double>(i + 1) / n;
    d = std::max({d, u[i] - f, g - u[i]});
  }
  const double k = std::sqrt(static_cast<double>(n)) * d;
  EXPECT_GT(k, 0.2775);
  EXPECT_LT(k, 2.693);
}

}  // namespace test_random
