#pragma once
/// \file
/// The nested switching controller (Zheng & Fu, Section 3.3) as a block, for a
/// design (controllers/nsc_design.hpp) of any order n. Also the `lq` baseline: the
/// same block with the single level 0 (no switching).
///
/// Equations (positive-gain form, SI):
///   x_e = x − x_r                                  error state (x from the state source)
///   v   = K_i x_e                                  normalised command of level i (23)
///   ũ   = ū_s σ(v) + H y_r                         (4), σ the unit saturation
/// with levels i = 0 … N, over-saturation levels 0 = ρ^(0) < … < ρ^(N), and K_i used
/// on X_i \ X_{i−1}, X_i = {x_e : x_eᵀ P_i x_e ≤ μ_i²}. The loop starts at the
/// innermost level whose set holds x_e(0) (the design rounds ρ^(N) up so that x(0)
/// lies strictly inside X_N).
///
/// Switching (option `switching`):
/// - latch_inward (default): the level only moves inward. When x_e enters X_{i−1},
///   the law moves to i−1 (or further in, if x_e is already inside deeper sets), and
///   it never moves out again, even if a model mismatch or an estimated state carries
///   x_e out of X_{i−1}.
/// - hysteresis: the level is re-selected from the current x_e. Inward as above;
///   outward when x_e leaves the set of its level inflated by the band,
///   x_eᵀ P_i x_e > ((1 + h) μ_i)², to the innermost level whose set holds x_e (or N).
///
/// Timing:
/// - continuous: guards g = x_eᵀ P_{i−1} x_e − μ_{i−1}² (falling) are located by the
///   root finder, as are the unit-saturation corners v = ±1, which are modes of the
///   block (discrete state sat ∈ {−1, 0, +1}), so the vector field is smooth between
///   events;
/// - sampled at Ts: the law is evaluated at the ticks t_k = k Ts, where a sample may
///   skip levels, and ũ is held (zero-order hold) until the next tick.
///
/// Tracking (option `tracking`, the references beyond steps, docs/controllers.md):
/// the design is made for the set point y_d = design.step (the largest |r| or stair
/// jump of the case), and the reference state and feedforward follow r(t) as a
/// sequence of set points, x_r and H linear in y_r:
///   x_r(t) = x_r^d · r(t)/y_d,   ũ = ū_s σ(K_i x_e) + H r(t),
/// with the margin ū_s = ū − |H y_d| ≥ ū − |H r(t)| of the design. This x_r(t) is the
/// steady state of a constant r only; for a moving r the loop lags (for a ramp of slope
/// ṙ, by the velocity error of the level's law). The extra inputs "r" (m) and
/// "segment" (the case reference's segment index): at t = 0 and whenever the segment
/// changes (a new stair, a new line), the level is re-selected from the state at that instant as the
/// innermost whose set holds x_e (the outermost if none does): the nested ellipsoids
/// are re-centred on the new set point, as for a fresh step from where the loop is.
///
/// Ports: input "x" (n; the design-model state from the state source, [m, m/s] for
/// the 2nd-order model); outputs "u" (ũ, m), "level" (i), "xe" (n), "clipped" (1
/// while σ clips, else 0). Discrete states: level, sat, held_u, held_clipped,
/// last_switch_t, last_switch_from, switch_count (for traces and metrics).

#include <string>

#include "controllers/nsc_design.hpp"
#include "core/block.hpp"

namespace pztsim {

enum class NscSwitching { LatchInward, Hysteresis };

struct NscControllerOptions {
  NscSwitching switching = NscSwitching::LatchInward;
  double hysteresis = 0.01;  ///< relative band h on μ (hysteresis switching only)
  double sample_period = 0;  ///< s; 0 = continuous timing
  std::string kind = "nsc";  ///< registry name reported by kind(): "nsc" or "lq"
  bool tracking = false;     ///< inputs "r" and "segment": x_r and H y_r follow r(t) (above)
  /// Sampled, with the state input straight from the plant (state_source: exact): the
  /// output "xe" reads that input at every instant, so the block is declared direct
  /// feedthrough and evaluated after the plant. (Without it the sampled block, whose
  /// "u" is held, could be evaluated first and read the plant's outputs before they
  /// exist.) A sampled estimator or observer holds its own output, so the ordering it
  /// gives is kept and nothing changes for those.
  bool state_feedthrough = false;
};

class NscController : public Block {
 public:
  /// The largest design order: the error state lives on the stack (no allocation on
  /// the hot path, where the guards and outputs are evaluated at every solver stage).
  static constexpr int kMaxOrder = 16;
  using ErrorVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxOrder, 1>;

 public:
  NscController(std::string name, nsc::Design design, NscControllerOptions options);

  std::string kind() const override { return opt_.kind; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int) const override { return opt_.sample_period <= 0 || opt_.state_feedthrough; }
  /// The outputs are functions of the mode, the held command (sampled) and the error
  /// state of the inputs, never of t: held while the inputs are (it reads them all,
  /// also sampled, where y's error state is that of the current inputs).
  bool outputs_held_between_events() const override { return true; }
  const nsc::Design& design() const { return design_; }
  int order() const { return n_; }

  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  /// Indices of the discrete states.
  enum Discrete { kLevel = 0, kSat, kHeldU, kHeldClipped, kLastSwitchT, kLastSwitchFrom, kSwitchCount, kSegment };
  enum Guard { kEnterInner = 0, kLeave, kSatHigh, kSatLow };

 private:
  ErrorVec error_state(const Inputs& u) const;
  double set_point(const Inputs& u) const;  ///< y_r: the design's step, or r(t) when tracking
  /// Tracking: on a new segment, the level re-selected from x_e (true when it did).
  bool retarget(double t, MutVec d, const Inputs& u) const;
  double quad(int level, const ErrorVec& xe) const;  ///< x_eᵀ P_i x_e
  double v_of(int level, const ErrorVec& xe) const { return design_.levels[level].K.dot(xe); }
  int inward_level(int level, const ErrorVec& xe) const;
  int reselect_outward(int level, const ErrorVec& xe) const;
  void switch_to(int level, double t, MutVec d) const;
  static int sat_mode(double v, int current);

  nsc::Design design_;
  NscControllerOptions opt_;
  int n_;
  int top_;  ///< N, the outermost level
};

}  // namespace pztsim
