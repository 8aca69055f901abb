#pragma once
/// \file
/// Designs of experiments for Monte Carlo studies: for sample i ∈ [0, N) and dimension
/// j ∈ [0, d), a uniform u_ij ∈ (0, 1) (each parameter's Distribution::quantile,
/// core/distributions.hpp, maps it to a value), or for a grid a level index k_ij. Every
/// point is a pure function of (method, seed, N, d, i): any sample can be generated
/// alone, on any thread, in any order, and point(i) allocates nothing.
///
/// Random numbers come from core/random.hpp's keyed streams,
///   RandomStream(seed, sample, design_stream(purpose, j)),
///   design_stream(purpose, j) = 2³¹ + purpose·2²⁴ + j,
/// so that designs use streams of their own (the upper half of the 32-bit stream index
/// of core/random.hpp, purposes 1–4 below, and 5 for the bootstrap of
/// core/sensitivity.hpp, j < 2²⁴) and a
/// study may use the same seed for its per-run streams with small stream numbers without
/// any correlation. A 64-bit word b becomes a uniform by
///   to_unit(b) = (⌊b / 2¹²⌋ + 1/2) · 2⁻⁵²,
/// the midpoint of one of 2⁵² equal cells: strictly inside (0, 1) (from 2⁻⁵³ to
/// 1 − 2⁻⁵³, every value exact in double).
///
/// Methods (N = samples, d = dimension):
///   random   u_ij = to_unit(RandomStream(seed, i, design_stream(1, j)).bits(0)):
///            independent uniforms.
///   latin_hypercube  u_ij = (π_j(i) + v_ij) / N, where π_j is a pseudo-random
///            permutation of [0, N) keyed by (seed, j) and
///            v_ij = to_unit(RandomStream(seed, i, design_stream(2, j)).bits(0)) places
///            the point inside its stratum [π_j(i)/N, (π_j(i) + 1)/N): each of the N
///            strata of each dimension holds exactly one point. The strata depend on N:
///            the same seed with another N is an unrelated design (an LHS cannot be
///            extended). A result rounded up to 1 is replaced by 1 − 2⁻⁵³.
///            π_j is a cycle-walking Feistel network, evaluated for one i in O(1)
///            expected time with no table: with m = bit_width(N − 1), a value x < 2^m
///            is split into a high part H of ⌈m/2⌉ bits and a low part L of ⌊m/2⌋ bits,
///            x = H·2^|L| + L, and each of 6 rounds maps (H, L) → (L, H ⊕ (F(L ⊕ K_jr)
///            mod 2^|H|)), the two widths swapping (an unbalanced network when m is odd),
///            with F the MurmurHash3 64-bit finaliser and round keys
///            K_jr = RandomStream(seed, 0, design_stream(3, j)).bits(r). Any F makes a
///            round a bijection of [0, 2^m); cycle walking (apply the network again until
///            the result is < N) restricts it to a bijection of [0, N), since the orbit
///            of i < N returns below N. 2^m < 2N, so fewer than 2 passes are needed on
///            average (a point of d = 20 dimensions costs about 1 µs, 2.4 µs in the
///            worst case N = 2^k + 1, on the development machine).
///   sobol    Sobol's sequence from Boost.Random's boost::random::sobol (Joe and Kuo's
///            2008 direction numbers, 64-bit integers, at most kSobolMaxDimension = 3667
///            dimensions: the table Boost ships). Sample i is point i of the sequence in
///            Gray-code order, x_j(i) = ⊕_{r : bit r of g(i)} V_jr, g(i) = i ⊕ ⌊i/2⌋ (Antonov
///            and Saleev; the order Boost's engine produces), point 0 being the origin.
///            The direction numbers V_jr are read from Boost's engine once, when the design
///            is made (V_jr is point 2^(r+1) − 1, reached by engine.seed(2^(r+1) − 2),
///            since Boost's engine skips the leading zero point: its seed(n) holds point
///            n + 1); point(i) then jumps straight to i by the XOR above, with no engine
///            state (tests compare it with the engine). Random digital shift: each
///            dimension's integer is XORed with a keyed word
///            S_j = RandomStream(seed, 0, design_stream(4, j)).bits(0),
///            u_ij = to_unit(x_j(i) ⊕ S_j). A digitally shifted point is uniform on
///            (0, 1)^d and the shifted set keeps the net structure (for N = 2^m each
///            dimension holds one point in each of the N cells [k/N, (k+1)/N), the first
///            two dimensions one in each dyadic box of area 1/N), so studies with
///            different seeds give independent, unbiased estimates whose spread measures
///            the error. Unshifted (SobolShift::none, for checks): point 0 is the origin
///            (0, …, 0), mapped by to_unit to 2⁻⁵³, point 1 is (1/2, …, 1/2). Use N a
///            power of two: other N lose the balance of the last incomplete block.
///   grid     A full factorial over L_0 × … × L_{d−1} levels, N = ∏ L_j: sample i is
///            written in mixed radix with the LAST dimension varying fastest (the order
///            of nested loops over the dimensions in list order, like Python's
///            itertools.product): k_{d−1} = i mod L_{d−1}, k_{d−2} = ⌊i/L_{d−1}⌋ mod
///            L_{d−2}, …. point(i, span<size_t>) gives the level indices k_ij (index into
///            each parameter's list of values); point(i, span<double>) gives the level
///            midpoints u_ij = (k_ij + 1/2)/L_j, so that a parameter with a distribution
///            gets a grid over its quantiles (and ⌊u_ij·L_j⌋ = k_ij).
///
/// Errors (core/checks.hpp), SimulationError "WHO: parameter KEY = VALUE violates RULE"
/// with WHO "random design", "latin hypercube design", "sobol design", "grid design":
/// samples ≥ 1 and ≤ 2⁵² (the resolution of to_unit); dimension ≥ 1 and < 2²⁴ (the
/// stream layout), ≤ 3667 for Sobol; each grid level count levels[j] ≥ 1 and their
/// product ≤ 2⁵². point() throws std::invalid_argument for i ≥ N, a span whose size is
/// not d, or level indices asked of a design that is not a grid.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace pztsim {

enum class DesignMethod { random, latin_hypercube, sobol, grid };

/// "random", "latin_hypercube", "sobol", "grid".
const char* design_method_name(DesignMethod method);

/// Purposes of the design streams (see the file comment).
enum class DesignStreamPurpose : std::uint64_t {
  random = 1,
  lhs_jitter = 2,
  lhs_permutation = 3,
  sobol_shift = 4,
  sensitivity_bootstrap = 5,  ///< the resamples of core/sensitivity.hpp
};

inline constexpr std::uint64_t kDesignStreamTag = 1ull << 31;

/// 2³¹ + purpose·2²⁴ + j, for j < 2²⁴: below 2³², the streams core/random.hpp keys.
constexpr std::uint64_t design_stream(DesignStreamPurpose purpose, std::uint64_t j) {
  return kDesignStreamTag | (static_cast<std::uint64_t>(purpose) << 24) | j;
}

/// (⌊b / 2¹²⌋ + 1/2) · 2⁻⁵² ∈ (0, 1).
constexpr double to_unit(std::uint64_t b) { return (static_cast<double>(b >> 12) + 0.5) * 0x1p-52; }

/// The most dimensions of Boost.Random's default Sobol table.
inline constexpr std::int64_t kSobolMaxDimension = 3667;
/// The most samples of any design, 2⁵².
inline constexpr std::int64_t kMaxDesignSamples = std::int64_t{1} << 52;

enum class SobolShift { random_digital_shift, none };

class SampleDesign {
 public:
  static SampleDesign random(std::uint64_t seed, std::int64_t samples, std::int64_t dimension);
  static SampleDesign latin_hypercube(std::uint64_t seed, std::int64_t samples, std::int64_t dimension);
  static SampleDesign sobol(std::uint64_t seed, std::int64_t samples, std::int64_t dimension,
                            SobolShift shift = SobolShift::random_digital_shift);
  /// levels[j] = L_j, the number of listed values of dimension j.
  static SampleDesign grid(const std::vector<std::int64_t>& levels);

  DesignMethod method() const { return method_; }
  std::uint64_t seed() const { return seed_; }
  std::uint64_t samples() const { return samples_; }
  std::size_t dimension() const { return dimension_; }
  /// L_j of a grid (empty for the other methods).
  const std::vector<std::uint64_t>& grid_levels() const { return grid_levels_; }

  /// The uniforms u_i0 … u_i,d−1 of sample i into u (size d), every method.
  void point(std::uint64_t i, std::span<double> u) const;
  /// The level indices k_i0 … k_i,d−1 of sample i into level (size d); grid only.
  void point(std::uint64_t i, std::span<std::size_t> level) const;

  /// π_j(i) of a Latin hypercube: the stratum of sample i in dimension j.
  std::uint64_t lhs_stratum(std::uint64_t i, std::size_t j) const;

  /// "sobol(samples = 1024, dimension = 3, seed = 7, digital shift)" and the like.
  std::string describe() const;

 private:
  SampleDesign(DesignMethod method, std::uint64_t seed, std::uint64_t samples, std::size_t dimension);
  void check_index(std::uint64_t i, std::size_t size) const;
  std::uint64_t feistel(std::uint64_t x, std::size_t j) const;  ///< one pass of the network of dimension j
  std::uint64_t permute(std::uint64_t i, std::size_t j) const;  ///< π_j(i), unchecked

  DesignMethod method_;
  std::uint64_t seed_;
  std::uint64_t samples_;
  std::size_t dimension_;
  // Latin hypercube: m = bit_width(N − 1) and the round keys K_jr at [j·6 + r].
  unsigned lhs_bits_ = 0;
  std::vector<std::uint64_t> lhs_keys_;
  // Sobol: direction numbers V_jr at [j·64 + r], shifts S_j (zero when unshifted).
  std::vector<std::uint64_t> sobol_directions_;
  std::vector<std::uint64_t> sobol_shifts_;
  bool sobol_shifted_ = false;
  // Grid: L_j.
  std::vector<std::uint64_t> grid_levels_;
};

}  // namespace pztsim
