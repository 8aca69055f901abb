#pragma once
/// \file
/// State sources for state-feedback controllers on a measured position
/// (Section 4 of the paper: "backward differentiation of the measurable position
/// signals cascaded with an appropriate noise filter").
///
/// Sampled (period Ts, cutoff f_c):
///   v_k  = (y_k − y_{k−1}) / Ts                     backward difference
///   v̂_k = v̂_{k−1} + α (v_k − v̂_{k−1}),  α = 1 − exp(−2π f_c Ts)
///                                                   first-order low-pass (exact
///                                                   discretisation of 1/(s/ω_c + 1)
///                                                   for a piecewise-constant input)
/// starting from rest: y_{−1} = y_0, v̂_{−1} = 0. Output "x" = [y_k, v̂_k] held
/// between ticks (zero-order hold).
///
/// Continuous (cutoff f_c): the filtered derivative s/(τ s + 1), τ = 1/(2π f_c):
///   τ ẇ = y − w,  v̂ = (y − w)/τ,  w(0) = 0 (from rest at y = 0).
/// Output "x" = [y, v̂].
///
/// Input "y" (m). Output "x" (2: m, m/s).

#include "core/block.hpp"

namespace pztsim {

class VelocityEstimator : public Block {
 public:
  /// sample_period 0 gives the continuous filtered derivative.
  VelocityEstimator(std::string name, double cutoff_hz, double sample_period);

  std::string kind() const override { return "velocity_estimator"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return ts_ <= 0; }
  /// Sampled: the outputs are the held sample and estimate (discrete states).
  bool outputs_held_between_events() const override { return ts_ > 0; }
  bool outputs_read_input(int) const override { return ts_ <= 0; }
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const override;

 private:
  double fc_, ts_, tau_, alpha_;
};

/// Stacks scalar inputs "in0", "in1", … into one output "y" of width n.
class Mux : public Block {
 public:
  Mux(std::string name, int n);
  std::string kind() const override { return "mux"; }
  bool affine_between_events() const override { return true; }
  /// y is its inputs: held when they are.
  bool outputs_held_between_events() const override { return true; }
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
};

}  // namespace pztsim
