#pragma once
/// \file
/// Capacitive position sensor with its ADC (block kind "sensor").
///
/// Chain, in SI units:
///   1. bandwidth: a first-order lag with f_s (default 4.97 kHz, one τ1 of the paper)
///        τ ẏ_f = y − y_f,   τ = 1/(2π f_s),   y_f(0) = 0           (continuous state "y_f", m)
///      With noise_input (off by default) a second input "n" (m), the analog noise and
///      drift of models/sensor_noise.hpp, enters the filter: τ ẏ_f = y + n − y_f.
///   2. ADC, sampled at f_adc (default 20 kHz), Ts = 1/f_adc, ticks t_k = k·Ts:
///        s_k = Q(y_f(t_k) + σ·n_k)
///      n_k = RandomStream(seed, sample, stream).normal(k): a keyed, counter-based
///      standard normal draw (Philox2x64-10, core/random.hpp) with the tick index k as
///      the counter (reproducible on any thread, in any order; never a shared
///      generator). sample and stream are < 2^32. σ default 4.7 nm.
///      Q is the mid-tread quantiser of models/dsp.hpp (Quantizer) with `bits` over
///      [range_min, range_max] (default 16 bits over −15 … +15 µm): step
///      q = (range_max − range_min)/2^bits (≈ 0.46 nm by default), rounding to the
///      nearest code, clipped to codes 0 … 2^bits − 1 (top level range_max − q).
///   3. transport delay of D = delay_samples whole samples (default 0):
///        y_meas(t) = s_{k−D}  for t in [t_k, t_{k+1}), k ≥ D;  0 while k < D
///      held between ticks (zero-order hold). The delay is a ring buffer of D discrete
///      states (DelayLine in models/dsp.hpp): CVODE integrates ODEs, not delay
///      equations, and a whole-sample delay of a sampled signal is exactly a shift
///      register updated at the ticks; it stays part of the Context, so a forked run
///      forks the delay line too.
///
/// Ports: input "y" (m, true position); outputs "y_meas" (m, held measurement) and
/// "y_analog" (m) = y_f, the band-limited analog signal before the ADC (noise-free
/// unless noise_input: σ n_k is added where the ADC samples it). With noise_input the
/// ADC samples y_f including n, so its samples carry the analog noise (σ_a² per sample
/// at the noise steps, models/sensor_noise.hpp) on top of σ². An analog inner loop feeds back
/// y_analog; the DSP's outer loop reads y_meas.
/// States: continuous "y_f" (m, typical 1e-6 m, initially 0);
///         discrete "y_meas" (m, the held output), then "delay_0" … "delay_{D−1}" (m).
/// The outputs depend only on states: direct_feedthrough is false.
/// on_tick reports a changed vector field when y_meas changes (downstream blocks see
/// a jump), so the integrator restarts then.
/// Order: add the sensor before a sampled controller of the same rate, so that at a
/// common instant the sensor ticks first and the controller reads the new sample.

#include <cstdint>
#include <string>

#include "core/block.hpp"
#include "models/dsp.hpp"

namespace pztsim {

/// Parameters of the sensor (defaults and their sources: docs/models.md).
struct SensorParams {
  double f_s = 4.97e3;        ///< sensor bandwidth, Hz, > 0 (τ = 1/(2π f_s))
  double f_adc = 20e3;        ///< ADC sample rate, Hz, > 0 (Ts = 1/f_adc)
  double sigma = 4.7e-9;      ///< white measurement noise, standard deviation per sample, m, ≥ 0
  int bits = 16;              ///< ADC resolution, 1 … 32
  double range_min = -15e-6;  ///< ADC range, m, range_min < range_max
  double range_max = 15e-6;   ///< m
  int delay_samples = 0;      ///< transport delay D in whole samples, 0 … 64
  std::uint64_t seed = 0;     ///< noise key: RandomStream(seed, sample, stream)
  std::uint64_t sample = 0;   ///< Monte Carlo sample index, 0 … 2^32 − 1
  std::uint64_t stream = 0;   ///< stream index within a sample, 0 … 2^32 − 1
  bool noise_input = false;   ///< declare input "n" (m), added to the filter's input
};

/// Block kind "sensor"; see the file comment. The constructor throws SimulationError
/// naming the block, the parameter, its value and the rule when a parameter is not
/// finite or breaks its rule.
class Sensor : public Block {
 public:
  Sensor(std::string name, SensorParams p = {});

  std::string kind() const override { return "sensor"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const override;

  const SensorParams& params() const { return p_; }
  const Quantizer& quantizer() const { return q_; }
  double tau() const { return tau_; }           ///< s
  double ts() const { return 1.0 / p_.f_adc; }  ///< s
  /// σ·n_k, the noise added at tick k (m).
  double noise(std::int64_t k) const;

 private:
  SensorParams p_;
  Quantizer q_;
  DelayLine delay_;
  double tau_;
};

}  // namespace pztsim
