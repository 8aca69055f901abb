#pragma once
/// \file
/// The sensor's analog noise and drift (block kind "sensor_noise"), added to the input of
/// the sensor's own first-order filter (models/sensor.hpp with SensorParams::noise_input),
/// so that the band-limited analog output y_analog, which an analog inner loop feeds
/// back, carries it (docs/models.md §5.5.1):
///
///   τ ẏ_f = y + n(t) − y_f,   τ = 1/(2π f_s),
///   n(t)  = a_k + Σ_j c_j,k + w_k + ḋ·t        for t in [k h, (k+1) h),  h = 1/f_n
///
/// 1. White part, piecewise constant at the noise rate f_n (≫ f_s):
///      a_k = s·ν_0,k,   s = σ_a √((1 + φ)/(1 − φ)),   φ = exp(−h/τ)
///    The first-order filter of a piecewise-constant white sequence of variance s² is,
///    sampled at the steps, the AR(1) recursion y_k+1 = φ y_k + (1 − φ) a_k, whose
///    stationary variance is s² (1 − φ)/(1 + φ) = σ_a²: σ_a (`rms`) is the RMS of
///    y_analog's noise at the steps, in the sensor bandwidth (between the steps, at
///    θ = t − k h, it is φ_θ² σ_a² + (1 − φ_θ)² s², φ_θ = exp(−θ/τ)).
///    The equivalent one-sided noise density at the filter input (f ≪ f_n) is
///      S_0 = 2 s² h  [m²/Hz],   S_0 → 2 σ_a²/(π f_s) as h → 0,
///    the noise-equivalent bandwidth of a first-order lag being (π/2) f_s.
/// 2. Flicker (1/f) part, optional (corner f_c > 0): N Ornstein–Uhlenbeck processes with
///    corner frequencies f_j = f_min ρ^j (ρ = 10^(1/3), three per decade, j = 0 … N − 1,
///    N = ⌈3 log10(10 f_s/f_min)⌉ + 1: f_min up to 10 f_s), each of variance
///      v = S_0 f_c ln ρ,   sampled exactly at the steps:
///      c_j,0 = √v ν_j,0,   c_j,k = e^(−2π f_j h) c_j,k−1 + √(v (1 − e^(−4π f_j h))) ν_j,k.
///    Each has the one-sided PSD (2v/(π f_j))/(1 + (f/f_j)²); over geometrically spaced
///    corners their sum is v/(f ln ρ) = S_0 f_c/f; the corners missing below f_min take
///    (2/π) f_min/f of it and those above 10 f_s (2/π) f/(10 f_s), so over
///    10 f_min ≤ f ≤ f_s it holds within 10 % (measured for f_n = 50 f_s: slope and level,
///    tests/models/test_sensor_noise.cpp; lower f_n adds aliased power). The 1/f density
///    equals the white density S_0 at the corner f_c (the usual definition of the
///    flicker corner; Fleming & Leang, "Design, Modeling and Control of Nanopositioning
///    Systems", Springer 2014, on position-sensor noise and its density/RMS conventions).
/// 3. Drift, optional: a rate ḋ (m/s) and a random walk w_0 = 0, w_k = w_k−1 + σ_w √h ν_W,k,
///    var(w_k) = σ_w² k h; σ_w (`walk`, m/√s) is the RMS of the walk after 1 s. Through
///    the filter from y_f(0) = 0 the rate gives y_f = ḋ (t − τ (1 − e^(−t/τ))).
///
/// ν_c,k = RandomStream(seed, sample, stream).normal(2^48·(c + 1) + k), c = 0 (white),
/// 1 (walk), 2 + j (flicker j): keyed counter-based draws (core/random.hpp) with the step
/// index k, in a counter range that the ADC's noise (counter k, models/sensor.hpp) never
/// reaches, so the sensor's ADC noise is unchanged by this block; any thread, any order
/// gives the same values, and Monte Carlo samples (the `sample` key) differ.
///
/// Each step is a discontinuity of n, so every step restarts the integrator (on_tick
/// reports a changed vector field): the cost is measured in docs/models.md §5.5.1. With
/// only the rate ḋ (no white, flicker or walk) the block has no steps.
///
/// Symbols (SI units)
///   σ_a  m     rms: RMS of the white part at y_analog (≥ 0)
///   f_s  Hz    the sensor's bandwidth (τ = 1/(2π f_s)), > 0
///   f_n  Hz    the noise rate (steps h = 1/f_n), > f_s
///   f_c  Hz    flicker corner (0: none; > 0 needs σ_a > 0);  f_min Hz, 0 < f_min < 10 f_s
///   ḋ    m/s   drift rate;  σ_w  m/√s  random-walk coefficient (≥ 0)
/// Ports: output "n" (m); no inputs. States: discrete "white", "walk", "flicker1" …
/// "flickerN" (m), all 0 until the first step at t = 0.
/// Parameters are validated (SimulationError naming the block, parameter, value, rule).

#include <cstdint>
#include <string>
#include <vector>

#include "core/block.hpp"

namespace pztsim {

struct SensorNoiseParams {
  double rms = 0.0;             ///< σ_a, m, ≥ 0
  double f_s = 4.97e3;          ///< Hz, > 0: the sensor's bandwidth
  double rate = 200e3;          ///< f_n, Hz, > f_s
  double flicker_corner = 0.0;  ///< f_c, Hz, ≥ 0 (0: none)
  double flicker_min = 1.0;     ///< f_min, Hz, 0 < f_min < 10 f_s
  double drift_rate = 0.0;      ///< ḋ, m/s, finite
  double walk = 0.0;            ///< σ_w, m/√s, ≥ 0
  std::uint64_t seed = 0;       ///< key: RandomStream(seed, sample, stream)
  std::uint64_t sample = 0;     ///< < 2^32
  std::uint64_t stream = 0;     ///< < 2^32
};

/// The white step size s (m) for σ_a, f_s and f_n (item 1).
double sensor_noise_step_sigma(const SensorNoiseParams& p);
/// S_0 = 2 s² h (m²/Hz), the one-sided white density at the filter input (item 1).
double sensor_noise_density(const SensorNoiseParams& p);

/// Block kind "sensor_noise"; see the file comment.
class SensorNoise : public Block {
 public:
  SensorNoise(std::string name, SensorNoiseParams p = {});

  std::string kind() const override { return "sensor_noise"; }
  bool direct_feedthrough(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const override;

  const SensorNoiseParams& params() const { return p_; }
  const std::vector<double>& flicker_corners() const { return f_j_; }  ///< Hz
  double flicker_variance() const { return v_; }                       ///< m², v per process
  /// The discrete states after step k from those after step k − 1 (d: white, walk,
  /// flicker…; any values before k = 0). Used by on_tick.
  void step(std::int64_t k, MutVec d) const;
  /// n at time t from the discrete states d (m).
  double value(double t, ConstVec d) const;

 private:
  std::string who_;
  SensorNoiseParams p_;
  double h_, s_, v_, walk_step_;
  std::vector<double> f_j_, a_j_, b_j_;  // corners, AR coefficients, innovation sizes
};

}  // namespace pztsim
