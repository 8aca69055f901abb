#pragma once
/// \file
/// Piecewise-constant position references: a step, or a staircase.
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

}  // namespace pztsim
