#pragma once
/// \file
/// Inverse Prandtl–Ishlinskii feedforward: the voltage command that makes a PI model of
/// the PZT (models/prandtl_ishlinskii.hpp) produce the linear-equivalent stroke, through
/// the operator's closed-form inverse (Kuhnen 2003; Krejčí & Kuhnen 2001).
///
/// The model is x_p = d̂·Γ[V], Γ[V] = ŵ0 V + Σ ŵ_i F_{r̂_i}[V] (V), with its own parameters
/// (a PrandtlIshlinskiiParams that may differ from the plant's). Like the inverse-Bouc-Wen
/// compensator (controllers/hysteresis_compensator.hpp) it keeps a copy of the model's
/// memory driven by the amplifier's actual output: play outputs ẑ_i that follow V and
/// its exact rate V̇ (inputs "v", "vdot") exactly as prandtl_ishlinskii_pzt's z_i do
/// (same states, modes, guards and events). From that memory the command is
///
///   y   = y_ref + g_amp · u_lin                           [V]  desired Γ value
///   ẑ_i' = Ŵ_i ẑ_i + Σ_{j>i} ŵ_j ẑ_j                         [V]  the inverse's memory
///   V*  = ŵ0' y + Σ ŵ_i' · play_update(y, r̂_i', ẑ_i')       [V]  Γ⁻¹[y] from that memory
///   u   = (V* − V_off) / g_amp                            [V]  output "u"
///
/// with the inverse operator (r̂_i', ŵ_i') = invert_prandtl_ishlinskii(model.op) and
/// Ŵ_i = ŵ0 + ŵ_1 + … + ŵ_i. V* is the voltage to which a monotone move of the PZT from
/// its present state takes the model's output to exactly y: the inverse's memory is
/// the forward memory mapped by inverse_play_state, and one play update of the inverse
/// is one monotone move of the forward operator.
///
/// Operating point (docs/models.md §5.12): V_off (offset) is the amplifier's DC offset,
/// the voltage at rest, and y_ref the model's Γ at rest (Γ of V_off with the play
/// outputs at rest). At rest (u_lin = 0) the memory is that of rest, y = Γ, and one
/// play update of the inverse from a consistent memory returns the present voltage,
/// V* = V_off, so u = 0: the compensator leaves the rest where it is. Both default to
/// 0 (a stage at rest at 0 V, the virgin state).
///
/// Symbols (SI units)
///   u_lin  V    linear-equivalent command at the amplifier input (input "u_lin")
///   v, vdot     amplifier output = PZT voltage (V) and its exact rate (V/s)
///   u      V    compensated command at the amplifier input (output "u")
///   h      m    = g_amp d̂ (u − u_lin) = d̂ (V* − V_off − (y − y_ref)): the stroke the
///               command adds to the linear one (output "h"; the meaning of
///               hysteresis_compensator's ĥ − h_ref)
///   V_off  V    amplifier offset = the voltage at rest (offset)
///   y_ref  V    Γ at rest (y_ref)
///   g_amp  V/V  amplifier gain assumed by the compensator (AmplifierParams::gain)
///
/// Resulting linear gain. With a lag-free amplifier (V = g_amp u = V*) and an exact model
/// the PZT's memory is the compensator's, so x_p = d̂ Γ[V*] = d̂ y = d̂ · g_amp · u_lin:
/// the compensated PZT is linear with gain d̂ per PZT volt (linear_gain() = d̂ g_amp per
/// volt of u_lin), the same as with the inverse-Bouc-Wen compensator, so the two are
/// interchangeable behind a precompensator (k̂_p = g_amp d̂ · flexure DC gain). Keep the
/// range of u_lin such that V* stays within the amplifier's range: Γ's slope is below 1
/// on the major loop, so V* exceeds y near the ends of a full-range stroke.
/// With the amplifier's lag V trails V*, the memory follows the actual V, and the
/// residual x_p − d̂ g_amp u_lin is d̂ (Γ[V] − Γ[V*]), of the order d̂ τ V̇ as for the
/// Bouc-Wen compensator.
///
/// Direct feedthrough: only from "u_lin". "v" and "vdot" enter only ẑ's equations, the
/// guards and the modes, so the loop u → amplifier → (v, vdot) → compensator has no
/// algebraic loop (the amplifier's outputs depend on its input directly).
///
/// The model must be rate independent (model.rate_gain = 0): the closed-form inverse is
/// that of the rate-independent operator. model.v0 must be the amplifier's v0 (checked
/// at t = 0 as for prandtl_ishlinskii_pzt).
///
/// Validation (SimulationError naming the block, the parameter, its value and the rule):
///   the model's parameters by the rules of prandtl_ishlinskii_pzt, reported as
///   "parameter model.<name>", model.rate_gain = 0; amp_gain > 0 finite; offset and
///   y_ref finite.

#include <string>

#include "core/block.hpp"
#include "models/prandtl_ishlinskii.hpp"

namespace pztsim {

struct PrandtlIshlinskiiCompensatorParams {
  PrandtlIshlinskiiParams model;  ///< the compensator's copy of the PZT model (rate_gain 0)
  double amp_gain = 10.0;         ///< g_amp, V/V, > 0: amplifier gain assumed by the inverse
  double offset = 0.0;            ///< V_off, V: the amplifier's DC offset (the voltage at rest)
  double y_ref = 0.0;             ///< V: Γ at rest, the target at u_lin = 0
};

/// Throws SimulationError naming `who`, the parameter, its value and the rule.
void validate(const PrandtlIshlinskiiCompensatorParams& p, const std::string& who);

/// Block kind "prandtl_ishlinskii_compensator".
///   inputs:   "u_lin" (V), "v" (V), "vdot" (V/s)
///   outputs:  "u" (V) = V*/g_amp;  "h" (m) = d̂ (V* − g_amp u_lin)
///   states:   "z1" … "zm" (V), the model's play outputs, initially
///             initial_play_state(model), typical model.z_typical
///   discrete: "mode1" … "modem" (−1, 0, +1), initially kUnselected (2), selected at t = 0
///   guards:   "up_turn", "down_turn", "edge1" … "edgem" (Rising), as prandtl_ishlinskii_pzt's
///   parameters: d, w0, r<i>, w<i>, v0 (of the model), amp_gain, offset, y_ref
class PrandtlIshlinskiiCompensator : public Block {
 public:
  enum InputIndex : int { InputULin = 0, InputV = 1, InputVdot = 2 };

  PrandtlIshlinskiiCompensator(std::string name, PrandtlIshlinskiiCompensatorParams p = {});

  std::string kind() const override { return "prandtl_ishlinskii_compensator"; }
  bool direct_feedthrough(int port) const override { return port == InputULin; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  const PrandtlIshlinskiiCompensatorParams& params() const { return p_; }
  /// The inverse operator (r̂_i', ŵ_i') of the model.
  const PrandtlIshlinskiiOperator& inverse() const { return inverse_; }
  /// V* (V): the voltage for which the model, from play outputs z, outputs Γ = y (V).
  double command_voltage(double y, ConstVec z) const;
  /// d̂ · g_amp, m/V: the stroke per volt of u_lin of the compensated, lag-free stage.
  double linear_gain() const { return p_.model.d * p_.amp_gain; }

 private:
  std::string who_;
  PrandtlIshlinskiiCompensatorParams p_;
  PrandtlIshlinskiiOperator inverse_;
  PlayOperatorBank bank_;
};

}  // namespace pztsim
