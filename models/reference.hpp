#pragma once
/// \file
/// Position references: a step, or a staircase (Reference, piecewise constant); and
/// the references of the case types beyond steps (CaseReference, below).
///
/// A staircase is a list of (t_k, v_k), t_1 < t_2 < … (all ≥ 0 s):
///   r(t) = 0      for t < t_1   (the loop starts at rest at zero),
///   r(t) = v_k    for t_k ≤ t < t_{k+1},
/// i.e. right-continuous: a step at t_1 = 0 gives r(0) = v_1, so the first sample
/// of a run already sees the step. A single step is the staircase {(0, step)}.
///
/// The block has no continuous state. Its discrete state "segment" (0..K, the number
/// of steps already taken) selects the output, so r is constant between events; the
/// switching instants are located as events by the guard
///   next_step = t − (t_{segment+1} − 32 ε t_{segment+1})   (Rising; −1 once every step is taken),
/// ε the double epsilon. The guard leads t_k by 32 ε t_k, more than the 16-ulp window
/// of pztsim::same_instant: a clock tick that is the same instant as t_k (k·Ts and
/// t_k agreeing to rounding) is then never reached before the step's root, so the
/// step is applied before that tick — guard events precede ticks at one instant
/// (core/simulator.hpp) — and a sampled controller ticking at t_k sees the new value,
/// whichever way k·Ts rounds. The step is therefore taken at most ~1e-14 t_k early.
/// refresh_modes() re-derives the segment from t (counting t_k ≤ t or the same
/// instant as t), never going back.

#include <memory>
#include <string>
#include <vector>

#include "core/block.hpp"

namespace pztsim {

struct ReferenceStep {
  double time = 0.0;   ///< s, ≥ 0
  double value = 0.0;  ///< the reference from `time` on (unit of the block)
};

/// Block kind "step_reference".
///   output:   "r" (unit)
///   discrete: "segment" (number of steps taken), initially the count of t_k ≤ 0
///   guard:    "next_step" (Rising)
/// Throws SimulationError on an empty list, a negative or non-finite time, times that
/// do not increase strictly, or a non-finite value.
class Reference : public Block {
 public:
  Reference(std::string name, std::vector<ReferenceStep> steps, std::string unit = "m");

  /// r(t) = value for t ≥ at (0 before).
  static std::shared_ptr<Reference> step(std::string name, double value, double at = 0.0);

  std::string kind() const override { return "step_reference"; }
  bool affine_between_events() const override { return true; }
  /// r is the value of the current segment (a discrete state, changed by the guard).
  bool outputs_held_between_events() const override { return true; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  const std::vector<ReferenceStep>& steps() const { return steps_; }
  /// r(t) from the definition above (no events involved).
  double value_at(double t) const;
  /// Number of steps with t_k ≤ t (or the same instant as t).
  int segment_at(double t) const;

 private:
  double value_of(int segment) const { return segment == 0 ? 0.0 : steps_[segment - 1].value; }
  std::vector<ReferenceStep> steps_;
};

/// Block kind "case_reference": the reference of a staircase, triangle or sine case,
/// with the index of its segment as an output (for the per-segment metrics and the
/// re-targeting of nsc/lq at each stair). With boundaries b_0 = 0 < b_1 < … < b_M:
///
///   staircase (levels v_k, dwells D_k, k = 1 … K; M = K):
///     b_k = D_1 + … + D_k,  r(t) = v_k on [b_{k−1}, b_k),  r = v_K after b_K;
///   triangle (span A, line rate f_l, L lines; M = 2L, half-line T_h = 1/(2 f_l)):
///     b_m = m T_h, on segment m (1 … 2L) with τ = (t − b_{m−1})/T_h ∈ [0, 1]:
///       r = A τ (m odd: trace),  r = A (1 − τ) (m even: retrace);   r = 0 after b_M;
///   sine (peak A, frequency f, N cycles; M = 1, b_1 = N/f):
///     r = A sin(2π f t) on [0, b_1),  r = 0 after.
///
/// r is continuous for the triangle and the sine (they start and end at 0) and jumps
/// at each stair. Output "segment" = the discrete state: the number of boundaries b_j
/// ≤ t (1 on the first segment, M + 1 after the last). The boundaries are located as
/// events by the guard "next_boundary" exactly as the steps of Reference (leading
/// b_j by 32 ε b_j), so that a corner of the triangle or a stair is an event of the
/// integrator and never falls inside a step; between events r is the polynomial or
/// sine of its segment, extended past b_j until the event is taken.
class CaseReference : public Block {
 public:
  enum class Shape { staircase, triangle, sine };
  struct Params {
    Shape shape = Shape::staircase;
    std::vector<double> levels, dwells;  ///< staircase: m, s (one dwell per level)
    double amplitude = 0;                ///< m: the triangle's span, the sine's peak
    double rate = 0;                     ///< Hz: the triangle's line rate, the sine's frequency
    int count = 0;                       ///< the triangle's lines, the sine's cycles
  };
  /// Throws SimulationError on parameters outside the definitions above.
  CaseReference(std::string name, Params p, std::string unit = "m");

  std::string kind() const override { return "case_reference"; }
  /// A staircase is constant and a triangle affine in t between events; a sine is neither.
  bool affine_between_events() const override { return p_.shape != Shape::sine; }
  using Block::outputs;
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  /// b_0 … b_M, s.
  const std::vector<double>& boundaries() const { return bounds_; }
  /// r on segment `segment` at t (the definitions above, without events).
  double value(int segment, double t) const;
  /// The number of b_j ≤ t (or the same instant as t).
  int segment_at(double t) const;

 private:
  Params p_;
  std::vector<double> bounds_;
};

}  // namespace pztsim
