#pragma once
/// \file
/// Inverse Bouc-Wen feedforward: a copy ĥ of the PZT's hysteresis state, driven by
/// the amplifier's actual output voltage rate, added to the linear-equivalent command
/// so that the hysteretic deviation of the stroke is cancelled.
///
/// The plant (models/bouc_wen.hpp) is x_p = d·V − h with
///   ḣ = α d V̇ − β |V̇| |h|^(n−1) h − γ V̇ |h|^n.
/// This block integrates the same equation for its own estimate ĥ, with its own
/// parameters (d̂, α̂, β̂, γ̂, n̂: a BoucWenParams that may differ from the plant's),
/// driven by the amplifier's V̇ (input "vdot", the v̇ of the amplifier's state
/// equation, never a numerical derivative):
///
///   dĥ/dt = α̂ d̂ V̇ − β̂ |V̇| |ĥ|^(n̂−1) ĥ − γ̂ V̇ |ĥ|^n̂            [m/s]
///   u     = u_lin + (ĥ − h_ref) / (g_amp · d̂)                       [V]
/// h_ref (m) is the hysteretic state at the stage's rest (docs/models.md, "Operating
/// point"; 0 for a stage that rests at 0 V on the virgin curve), so that u = u_lin at
/// rest and the compensator does not move the operating point.
///
/// Symbols (SI units)
///   u_lin  V     linear-equivalent command at the amplifier input (input "u_lin"),
///                e.g. the precompensator's output
///   v      V     amplifier output = PZT voltage (input "v")
///   vdot   V/s   its exact time derivative (input "vdot")
///   ĥ      m     the model's hysteretic state (continuous state "h", output "h")
///   u      V     compensated command at the amplifier input (output "u")
///   g_amp  V/V   amplifier gain assumed by the compensator (AmplifierParams::gain)
///
/// Resulting linear gain. With an exact model (same parameters and ĥ(0) = h(0)) ĥ and
/// h obey the same equation under the same V̇, so ĥ ≡ h. A lag-free amplifier gives
/// V = g_amp u = g_amp u_lin + ĥ/d, hence
///   x_p = d V − h = d g_amp u_lin + (ĥ − h) = d · g_amp · u_lin:
/// the compensated PZT is linear with gain d per PZT volt (d·g_amp per volt at the
/// amplifier input), not the small-signal d(1 − α) of the bare PZT. An inner loop
/// wrapped around the compensated stage therefore uses k̂_p = g_amp · d̂ · (flexure DC
/// gain) instead of g_amp · d (1 − α).
/// In general (any amplifier, any model), since g_amp u = g_amp u_lin + ĥ/d̂,
///   x_p − d g_amp u_lin = d (V − g_amp u) + (d/d̂) ĥ − h,
/// the amplifier's tracking error plus the model error. While the amplifier is in its
/// linear mode, τ V̇ = g_amp u − V, so with an exact model the residual is exactly
///   x_p − d g_amp u_lin = −τ d V̇:
/// the lag of the PZT voltage. Against u_lin the rising and falling branches are then
/// τ d (|V̇_up| + |V̇_down|) apart: for a sine of angular frequency ω a relative loop
/// width of the order ω τ (sin(atan(ω τ)) for a linear stage; larger by the ratio of
/// the compensated voltage rate to g_amp u̇_lin, since V̇ includes the rate of ĥ/d̂).
///
/// Sign conventions. ĥ > 0 means the hysteretic stroke lies below the linear stroke
/// d V (the rising branch after a long rise); the compensator then raises the command
/// by ĥ/(g_amp d̂) so that the PZT voltage is higher by ĥ/d̂. Rising V̇ drives ĥ towards
/// +(α̂ d̂/(β̂+γ̂))^(1/n̂), falling V̇ towards its negative.
///
/// Direct feedthrough: only from "u_lin" (u = u_lin + a function of the state). "v"
/// and "vdot" enter only dĥ/dt and the guard, so the loop u → amplifier → (v, vdot) →
/// compensator has no algebraic loop (the amplifier's "vdot" depends on its input u
/// directly, the compensator's outputs do not depend on "vdot"). "v" enters no
/// equation: Bouc-Wen is rate independent and depends on the path of V only through
/// V̇; the port is kept so that the block is wired exactly like bouc_wen_pzt, and an
/// output d̂ v − ĥ (the model's stroke) is deliberately not offered, since it would
/// make "v" direct feedthrough and close an algebraic loop through the amplifier.
///
/// Reversals of V̇ are modes, exactly as in bouc_wen_pzt: discrete state "dir" s = ±1,
/// |V̇| = s·V̇ (smooth between events), guard "vdot_reversal" (Rising) g = −s·V̇, which
/// flips s and restarts the solver; refresh_modes() keeps s while s·V̇ ≥ 0, else sets
/// s = sgn(V̇) (at t = 0 and after every discontinuity).
///
/// Validation (SimulationError naming the block, the parameter, its value and the rule):
///   the model's parameters by the rules of bouc_wen_pzt (all finite, d > 0, α > 0,
///   n ≥ 1, β + γ > 0, β ≥ |γ|), reported as "parameter model.<name>";
///   amp_gain > 0, h_typical > 0, |h0| ≤ (α̂ d̂/(β̂+γ̂))^(1/n̂) (the invariant bound),
///   all finite.

#include <string>

#include "core/block.hpp"
#include "models/bouc_wen.hpp"

namespace pztsim {

struct HysteresisCompensatorParams {
  BoucWenParams model;      ///< the compensator's copy of the PZT model (d̂, α̂, β̂, γ̂, n̂)
  double amp_gain = 10.0;   ///< g_amp, V/V, > 0: amplifier gain assumed by the inverse
  double h0 = 0.0;          ///< ĥ(0), m, |h0| ≤ BoucWenPzt::h_bound(model)
  double h_ref = 0.0;       ///< m, finite: ĥ at rest, subtracted in u (normally h0)
  double h_typical = 1e-6;  ///< m, > 0: typical magnitude of ĥ (sets its tolerance)
};

/// Throws SimulationError naming `who`, the parameter, its value and the rule.
void validate(const HysteresisCompensatorParams& p, const std::string& who);

/// Block kind "hysteresis_compensator".
///   inputs:   "u_lin" (V), "v" (V), "vdot" (V/s)
///   outputs:  "u" (V) = u_lin + ĥ/(g_amp d̂);  "h" (m) = ĥ
///   state:    "h" (m), typical h_typical, initially h0
///   discrete: "dir" (1) s = ±1, initially +1 and re-selected at t = 0
///   guard:    "vdot_reversal" (Rising), g = −s·vdot
///   parameters: d, alpha, beta, gamma, n (of the model), amp_gain, h0
class HysteresisCompensator : public Block {
 public:
  enum InputIndex : int { InputULin = 0, InputV = 1, InputVdot = 2 };

  HysteresisCompensator(std::string name, HysteresisCompensatorParams p = {});

  std::string kind() const override { return "hysteresis_compensator"; }
  bool direct_feedthrough(int port) const override { return port == InputULin; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  const HysteresisCompensatorParams& params() const { return p_; }
  /// ĥ/(g_amp d̂), V: the command added to u_lin for the state ĥ (m).
  double compensation(double h) const { return (h - p_.h_ref) / (p_.amp_gain * p_.model.d); }
  /// d̂ · g_amp, m/V: the stroke per volt of u_lin of the compensated, lag-free stage.
  double linear_gain() const { return p_.model.d * p_.amp_gain; }

 private:
  HysteresisCompensatorParams p_;
};

}  // namespace pztsim
