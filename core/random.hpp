#pragma once
/// \file
/// Keyed random streams. Every draw is a pure function of (seed, sample, stream,
/// counter): nothing is drawn from a shared generator, so a Monte Carlo sample gives
/// the same numbers on any thread, in any order, on any machine.
///
/// The mixing function is SplitMix64's finaliser applied to a combination of the
/// key words (a counter-based generator in the sense of Salmon et al., 2011).
/// uniform() maps the top 53 bits to (0, 1); normal() uses the Box–Muller
/// transform on two uniforms drawn at counters 2k and 2k+1.

#include <cmath>
#include <cstdint>

namespace pztsim {

class RandomStream {
 public:
  RandomStream(std::uint64_t seed, std::uint64_t sample, std::uint64_t stream)
      : key_(mix(mix(mix(seed ^ 0x243F6A8885A308D3ull) ^ sample) ^ (stream * 0x9E3779B97F4A7C15ull))) {}

  /// 64 random bits for counter k.
  std::uint64_t bits(std::uint64_t k) const { return mix(key_ ^ mix(k + 0x6A09E667F3BCC909ull)); }
  /// Uniform on the open interval (0, 1).
  double uniform(std::uint64_t k) const {
    return (static_cast<double>(bits(k) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  /// Standard normal draw number k.
  double normal(std::uint64_t k) const {
    const double u1 = uniform(2 * k), u2 = uniform(2 * k + 1);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586476925 * u2);
  }

  static std::uint64_t mix(std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t key_;
};

}  // namespace pztsim
