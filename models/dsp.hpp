#pragma once
/// \file
/// The DSP's sampled output interface (the DAC) and the converter arithmetic shared
/// with the sensor's ADC (models/sensor.hpp).
///
/// Quantiser (Quantizer), a mid-tread uniform converter with N = 2^bits codes:
///   q      = (max − min) / 2^bits                      step (LSB), in the signal's unit
///   c(v)   = clamp(round((v − min) / q), 0, N − 1)     code, rounding to the nearest
///                                                      code (halves away from zero)
///   Q(v)   = min + c(v)·q                              reconstructed value
/// Choice of step: the divisor is 2^bits, not 2^bits − 1, as in a two's-complement
/// converter. For a symmetric range (min = −max) zero is then exactly a level (code
/// 2^(bits−1)): mid-tread, so a quiet zero signal reads exactly zero. The price is
/// that the top of the range is not a level: the largest value is max − q. Hence
///   |Q(v) − v| ≤ q/2           for min ≤ v ≤ max − q/2,
///   Q(v) = min                 for v ≤ min,
///   Q(v) = max − q             for v ≥ max − q/2 (clipped at the top code).
/// bits = 32 gives 4 294 967 296 codes; all codes and levels are exact in double.
///
/// Delay line (DelayLine): a transport delay of D whole samples, realised in D
/// discrete states used as a ring buffer indexed by the tick counter (slot k mod D).
/// At tick k the slot holds the value stored at tick k − D, which is read out and
/// then overwritten with the new value. Before D ticks have passed the read value is
/// the slot's initial value (0). The delay lives in discrete states because CVODE
/// integrates ordinary differential equations, not delay equations: a delay of whole
/// sample periods on a sampled signal is exact as a shift register updated at the
/// ticks, and stays a pure function of the Context (forking a Context forks the line).
///
/// DspDac (block kind "dsp_dac"), sample period Ts = 1/f_sample:
///   input   "u"      (unit DspParams::unit) controller command, read at the ticks
///   output  "u_held" (same unit) zero-order hold:
///           u_held(t) = Q(u(t_{k−D}))  for t in [t_k, t_{k+1}), k ≥ D
///           u_held(t) = 0              for t in [t_k, t_{k+1}), k < D (and before tick 0)
///           with t_k = k·Ts and D = delay_samples (computation delay, default 1 as
///           in the paper's DSP).
///   output  "clipped" (1 or 0): whether the held value came from an input beyond
///           the converter's range (u < min − q/2 or u > max − q/2, so that Q(u) is
///           an end code and differs from u by more than half a step), delayed with it.
///   discrete states: "u_held" (the held output), then "delay_0" … "delay_{D−1}"
///           (the ring buffer, values already quantised), then "clipped" and
///           "clip_delay_0" … "clip_delay_{D−1}" (the same for the clip flag), all
///           initially 0.
///   No continuous states. The output does not depend on u at the same instant
///   (direct_feedthrough is false), so a DAC breaks an algebraic loop.
///   on_tick reports a changed vector field when the held output changes, so the
///   integrator restarts for blocks downstream.

#include <cstdint>
#include <string>

#include "core/block.hpp"

namespace pztsim {

/// Uniform mid-tread quantiser with clipping, see the file comment.
struct Quantizer {
  double min = -1.0;  ///< lowest level (code 0)
  double max = 1.0;   ///< top of the range (the top code is max − step())
  int bits = 16;      ///< 1 … 32

  /// q = (max − min) / 2^bits.
  double step() const;
  /// Number of codes, 2^bits.
  double codes() const;
  /// c(v) in [0, 2^bits − 1] (as a double: exact up to 2^53). NaN stays NaN.
  double code(double v) const;
  /// Q(v) = min + c(v)·q.
  double quantise(double v) const;
};

/// Ring buffer of D discrete states, see the file comment.
struct DelayLine {
  int length = 0;  ///< D, whole samples; 0 = no delay

  /// Pushes `value` at tick k into `slots` (D entries) and returns the value pushed
  /// at tick k − D (the slot's initial value while k < D). D = 0 returns `value`.
  double shift(std::int64_t k, double value, MutVec slots) const;
};

/// Parameters of the DAC (defaults and their sources: docs/models.md).
struct DspParams {
  double f_sample = 20e3;  ///< sample rate, Hz, > 0 (Ts = 1/f_sample)
  int bits = 16;           ///< resolution, 1 … 32
  double u_min = -2.0;     ///< lowest output, unit, < u_max (assumed: −2 … 12 V spans the
  double u_max = 12.0;     ///< top of the range    gain-10 amplifier's −20 … 120 V)
  int delay_samples = 1;   ///< computation delay D, whole samples, 0 … 64
  std::string unit = "V";  ///< unit of u and u_held
};

/// Block kind "dsp_dac"; see the file comment for ports, states and equations.
/// The constructor throws SimulationError naming the block, the parameter, its value
/// and the rule when a parameter is not finite or breaks its rule.
class DspDac : public Block {
 public:
  DspDac(std::string name, DspParams p = {});

  std::string kind() const override { return "dsp_dac"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return false; }
  /// u_held and clipped are discrete states, changed only at the ticks.
  bool outputs_held_between_events() const override { return true; }
  bool outputs_read_input(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const override;

  const DspParams& params() const { return p_; }
  const Quantizer& quantizer() const { return q_; }
  double ts() const { return 1.0 / p_.f_sample; }  ///< s

 private:
  DspParams p_;
  Quantizer q_;
  DelayLine delay_;
};

namespace converter_detail {
/// Shared validation: throws SimulationError "<what> block '<name>': parameter <param> =
/// <value> <unit> violates <rule>" (core/checks.hpp).
[[noreturn]] void reject(const std::string& what, const std::string& block, const std::string& param, double value,
                         const std::string& unit, const std::string& rule);
void require_positive(const std::string& what, const std::string& block, const std::string& param, double value,
                      const std::string& unit);
void require_finite(const std::string& what, const std::string& block, const std::string& param, double value,
                    const std::string& unit);
void require_int_range(const std::string& what, const std::string& block, const std::string& param, int value, int lo,
                       int hi);
void require_range_order(const std::string& what, const std::string& block, const std::string& lo_name, double lo,
                         const std::string& hi_name, double hi, const std::string& unit);
}  // namespace converter_detail

}  // namespace pztsim
