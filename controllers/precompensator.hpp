#pragma once
/// \file
/// The inner-loop precompensator: an integrator with a lag and a notch at flexure
/// mode 1, turning the outer loop's position command into the amplifier input
/// voltage (defaults and their sources: docs/models.md, "precompensator").
///
///   C_in(s) = K · 1/(s (τ_a s + 1)) · N(s),   K = k_i / k̂_p   (V/(m·s)),
///   N(s) = (s² + 2ζ_z ω_n s + ω_n²) / (s² + 2ζ_p ω_n s + ω_n²),
/// acting on e = r − y (m); output u in V (amplifier input).
///
/// Symbols (SI units)
///   r     m      position command of the outer loop (input "r")
///   y     m      measured stage position (input "y")
///   e     m      error, e = r − y
///   k_i   1/s    integral gain (default 625 = 1/(4 τ_a): a critically damped pair
///                with τ0 = 2 τ_a when k̂_p is the true DC gain)
///   τ_a   s      lag time constant (default 0.4 ms)
///   k̂_p   m/V    assumed stage DC gain per volt at the AMPLIFIER INPUT, default
///                10·d·(1 − α) = 10 · 0.28e-6 · 0.68 = 1.904e-6 m/V (the gain-10
///                amplifier is inside the loop; 0.23 µm/V per volt at the PZT would make
///                the loop ten times too stiff)
///   ω_n   rad/s  notch centre (default 2π·2500, flexure mode 1)
///   ζ_z, ζ_p     notch zero and pole damping (defaults 0.02 and 0.7)
///
/// ## Realisation (continuous states, all in m·s, in this order)
///   "integral" I:  İ = e                (İ = 0 while the clamp holds, see below)
///   "lag"      w:  τ_a ẇ = I − w        (w = I/(τ_a s + 1))
///   "notch1"  q1:  q̇1 = ω_n q2
///   "notch2"  q2:  q̇2 = ω_n (w − q1) − 2 ζ_p ω_n q2
///   u = K (w + 2 (ζ_z − ζ_p) q2)                                        [V]
/// The notch is written as N(s) = 1 + 2(ζ_z − ζ_p) ω_n s / (s² + 2ζ_p ω_n s + ω_n²):
/// with q the state of 1/(s² + 2ζ_p ω_n s + ω_n²) driven by w, q1 = ω_n² q and
/// q2 = ω_n q̇, so both notch states have the unit and size of w (a scaled
/// controllable canonical form; the A entries are all of order ω_n). With the notch
/// disabled (PrecompensatorParams::notch = false) the states q1, q2 are absent and
/// u = K w. u has no direct feedthrough from any input (C_in is strictly proper), so
/// a loop closed through the amplifier needs no other breaking block.
/// Typical magnitudes (absolute tolerances): error_typical / k_i for every state, so
/// that K·state is of the size of the command produced by error_typical.
///
/// ## Anti-windup: conditional integration, a mode switched at located events
/// Input "limited" (1): 1 while the amplifier is at a range or slew limit (the
/// amplifier's output "limited"), else 0. The saturation direction D is
///   - the input "limit_dir" ∈ {−1, 0, +1} when PrecompensatorParams::limit_dir_input
///     is true (the block then has a fourth input "limit_dir");
///   - otherwise the command itself, D = u (its sign): at a range limit the command is
///     beyond the limit, so sign(u) is the direction there. While SLEWING the sign of u
///     can differ from the slew direction (e.g. slewing up from v < −τS with u still
///     negative); use the "limit_dir" input when that matters.
/// Discrete state "hold" (1 while the integrator is clamped). The clamp condition is
///   limited and D·e > 0   (the error drives further into the limit),
/// a closed, sticky region as in pid.hpp: while holding, D·e ≥ 0 keeps it.
/// Guard "windup" (Rising):  limited = 0: −1 (inactive);
///                           hold = 0: D·e (→ hold);  hold = 1: −D·e (→ release).
/// Only the sign of D·e matters (with D = u its unit is V·m). The located handler
/// toggles "hold" and restarts the solver (vector_field_changed). Changes of "limited"
/// and "limit_dir" are discontinuities (events of the amplifier or of the block that
/// drives them): refresh_modes() re-selects "hold" from the values at that instant
/// (and at t = 0). While holding İ = 0 exactly, so I stays bit-for-bit constant.
///
/// ## Validation (SimulationError naming the block, the parameter, its value, the rule)
/// k_i > 0, τ_a > 0, k̂_p > 0, ω_n > 0, ζ_z ≥ 0, ζ_p > 0, error_typical > 0, all finite.

#include <complex>
#include <numbers>
#include <string>

#include "core/block.hpp"
#include "models/state_space.hpp"

namespace pztsim {

struct PrecompensatorParams {
  double k_i = 625.0;                          ///< 1/s, > 0
  double tau_a = 0.4e-3;                       ///< s, > 0
  double k_p_hat = 10.0 * 0.28e-6 * (1.0 - 0.32);  ///< m/V at the amplifier input, > 0
  double omega_n = 2.0 * std::numbers::pi * 2500.0;  ///< rad/s, > 0
  double zeta_z = 0.02;                        ///< 1, ≥ 0
  double zeta_p = 0.7;                         ///< 1, > 0
  bool notch = true;                           ///< false: N(s) = 1, no notch states
  bool limit_dir_input = false;                ///< true: direction from input "limit_dir"
  double error_typical = 1e-6;                 ///< m, > 0; sets the states' tolerances
};

/// Throws SimulationError naming `who`, the parameter, its value and the rule.
void validate(const PrecompensatorParams& p, const std::string& who);

/// The linear part from e (m) to u (V), clamp off: states [I, w, q1, q2] (or [I, w]
/// without the notch) exactly as in the realisation above, D = 0.
StateSpaceModel precompensator_model(const PrecompensatorParams& p);

/// C_in(jω) evaluated directly from the formula (V/m), ω in rad/s.
std::complex<double> precompensator_response(const PrecompensatorParams& p, double omega);

/// Block kind "precompensator".
///   inputs:   "r" (m), "y" (m), "limited" (1) [, "limit_dir" (1) with limit_dir_input]
///   output:   "u" (V), the amplifier input command
///   states:   "integral", "lag" [, "notch1", "notch2"] (m·s, zero initially)
///   discrete: "hold" (1 while the integrator is clamped), initially 0, re-selected at t = 0
///   guard:    "windup" (Rising), as above
class Precompensator : public Block {
 public:
  Precompensator(std::string name, PrecompensatorParams p = {});

  std::string kind() const override { return "precompensator"; }
  bool direct_feedthrough(int) const override { return false; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d,
                       const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  const PrecompensatorParams& params() const { return p_; }
  /// K = k_i / k̂_p, V/(m·s).
  double gain() const { return k_; }

 private:
  double command(ConstVec x) const;
  /// D·e: positive when the error drives further into the active limit.
  double windup_drive(ConstVec x, const Inputs& u) const;

  PrecompensatorParams p_;
  double k_;
};

}  // namespace pztsim
