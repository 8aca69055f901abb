#pragma once
/// \file
/// Rate-independent hysteresis of a piezoelectric stack: the Bouc-Wen model in voltage
/// form (docs/models.md, "bouc_wen_pzt"):
///
///   x_p = d·V − h,
///   ḣ   = α·d·V̇ − β·|V̇|·|h|^(n−1)·h − γ·V̇·|h|^n
///
/// V (V) is the drive voltage, V̇ (V/s) its time derivative, x_p (m) the free stroke
/// (no load) and h (m) the hysteretic deviation from the linear stroke d·V.
///
/// Units: d in m/V; α dimensionless; n ≥ 1 dimensionless; β and γ in 1/(V·m^(n−1)),
/// i.e. 1/V for the usual n = 1.
///
/// V̇ must be the exact derivative of V, taken from the state equation of the block
/// that produces V (an amplifier: V̇ = (K u − V)/τ), never a numerical difference.
///
/// Rate independence: ḣ is V̇ times a function of (h, sgn V̇), so h is a function of the
/// path of V alone — dh/dV = α d − β sgn(V̇) |h|^(n−1) h − γ |h|^n — and the loop x_p(V)
/// does not depend on how fast it is traversed.
///
/// The sign of V̇ is a mode s = ±1 (discrete state "dir"), so the model uses
/// |V̇| = s·V̇, which is smooth between events: a trial step past a reversal of V̇ sees
/// the smooth extension of the current branch, and the guard locates the reversal.
///
/// Guard "vdot_reversal" (declared Rising; "rising" always means "V̇ leaves the current
/// direction"):  g = −s·V̇.  It is ≤ 0 while V̇ has the sign of s and crosses zero
/// upwards exactly when V̇ reverses; on_guard flips s and asks for a solver restart.
///
/// Mode convention (sticky, like the saturation's closed regions): refresh_modes() —
/// run at t = 0 and after every discontinuity, e.g. a V̇ that jumped at a clock tick —
/// keeps s while s·V̇ ≥ 0 (in particular when V̇ is exactly 0) and otherwise sets
/// s = sgn(V̇). Both root finders report a crossing at a time at or just past the
/// root, where V̇ has its new sign or is zero, so the refresh after a located reversal
/// never undoes it. At V̇ = 0 both modes give the same ḣ.
///
/// Boundedness: with α > 0, β + γ > 0 and β ≥ |γ| the set |h| ≤ h_bound(p) =
/// (α d/(β+γ))^(1/n) is invariant (ḣ points inwards on its boundary for either sign of
/// V̇), so h stays within it from any start inside it (h(0) = 0).
///
/// Known limits: for n = 1 the term γ V̇ |h| has a kink at h = 0 (the vector field is
/// Lipschitz but not smooth there); no event is placed at h = 0, the integrator's
/// error control handles the kink. Minor loops of Bouc-Wen do not close after a single
/// cycle (the model has no return-point memory): a cycle between two fixed voltages is
/// a contraction of h (factor e^(−2β ΔV) for n = 1 when h keeps its sign) and the loop
/// closes only in the limit.

#include <string>

#include "core/block.hpp"

namespace pztsim {

/// Parameters of the Bouc-Wen PZT; defaults and their sources in docs/models.md.
struct BoucWenParams {
  double d = 0.28e-6;    ///< m/V, piezoelectric gain (linear stroke per volt)
  double alpha = 0.32;   ///< 1, hysteresis gain α (> 0)
  double beta = 0.010;   ///< 1/(V·m^(n−1)), loop shape β (β ≥ |γ|)
  double gamma = 0.005;  ///< 1/(V·m^(n−1)), loop shape γ (β + γ > 0)
  double n = 1.0;        ///< 1, smoothness exponent (n ≥ 1)
};

/// Checks the parameters: all finite, d > 0, α > 0, n ≥ 1, β + γ > 0 and β ≥ |γ|.
/// Throws SimulationError "WHO: parameter PREFIXKEY = VALUE UNIT violates RULE"
/// (core/checks.hpp; the hysteresis compensator passes the prefix "model.").
void validate_bouc_wen(const BoucWenParams& p, const std::string& who, const std::string& key_prefix = "");

/// Block kind "bouc_wen_pzt".
///   inputs:   "v" (V) drive voltage; "vdot" (V/s) its exact time derivative
///   outputs:  "x" (m) free stroke x_p = d·V − h; "h" (m) hysteretic state
///   state:    "h" (m), typical 1e-6 m, initially h0 (|h0| ≤ h_bound)
///   discrete: "dir" (1) the mode s = ±1 = sgn V̇, initially +1 and re-selected at t = 0
///   guard:    "vdot_reversal" (Rising), g = −s·V̇, as above
///   parameters d (m/V), alpha (1), beta (1/V), gamma (1/V), n (1)
/// Direct feedthrough: "v" yes (x = d·V − h); "vdot" no (it enters only ḣ and the guard).
class BoucWenPzt : public Block {
 public:
  /// Throws SimulationError naming the parameter, its value and the violated rule
  /// unless all parameters are finite, d > 0, α > 0, n ≥ 1, β + γ > 0 and β ≥ |γ|
  /// (validate_bouc_wen with who = "bouc_wen_pzt block 'NAME'").
  /// h0 (m): the initial hysteretic state, |h0| ≤ h_bound(p) (e.g. the end of a
  /// history before t = 0, bouc_wen_h_after).
  BoucWenPzt(std::string name, BoucWenParams p, double h0 = 0.0);

  std::string kind() const override { return "bouc_wen_pzt"; }
  bool direct_feedthrough(int port) const override { return port == 0; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  const BoucWenParams& params() const { return p_; }

  double h0() const { return h0_; }
  /// (α d/(β+γ))^(1/n), m: the bound of |h|.
  static double h_bound(const BoucWenParams& p);
  /// ḣ (m/s) for state h, input rate vdot and mode s = ±1 (|V̇| taken as s·vdot).
  static double h_rate(const BoucWenParams& p, double h, double vdot, int s);
  /// The sticky mode selection above: `current` while current·vdot ≥ 0, else sgn(vdot).
  static int select_direction(double vdot, int current);

 private:
  BoucWenParams p_;
  double h0_ = 0.0;
};

/// h after V moves monotonically from v_from to v_to, starting from h_start: the
/// rate-independent path equation dh/dV = α d − β s |h|^(n−1) h − γ |h|^n with
/// s = sgn(v_to − v_from), integrated by the classical Runge-Kutta method in steps
/// of at most 0.01 V (the solution is smooth on a monotone path; the error is below
/// 1e-12 m for the default stage). A history before t = 0 (a ramp from 0 V to the
/// rest voltage, a previous step, a conditioning sine) is a sequence of such calls,
/// one per monotone segment.
double bouc_wen_h_after(const BoucWenParams& p, double h_start, double v_from, double v_to);

}  // namespace pztsim
