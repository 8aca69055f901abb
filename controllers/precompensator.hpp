#pragma once
/// \file
/// The inner-loop precompensator: an integrator with a lag and a notch filter at
/// flexure mode 1, turning the outer loop's position command into the amplifier
/// input voltage (defaults and their sources: docs/models.md, "precompensator").
///
///   C_in(s) = K · 1/(s (τ_a s + 1)) · N(s),   K = k_i / k̂_p   (V/(m·s)),
///   N(s) = (s²/ω_z² + 2ζ_z s/ω_z + 1) / (s²/ω_p² + 2ζ_p s/ω_p + 1)    (N(0) = 1),
/// acting on e = r − y (m); output u in V (amplifier input).
///
/// N(s) is a general second-order section ("biquad"). Its zeros (ω_z = omega_n, ζ_z)
/// sit on flexure mode 1 and cancel it. Its poles are free: ω_p = ω_z gives the
/// classic notch (s² + 2ζ_z ω s + ω²)/(s² + 2ζ_p ω s + ω²), which with ζ_p = 0.7
/// costs 34° of phase at 1 kHz; the default puts them at
///   (τ1 s + 1)(τ_f s + 1),  τ1 = 32 µs (one τ1 of the paper's plant (1)),
///   τ_f = 1/(2π·20 kHz) = 7.96 µs,
/// i.e. ω_p = 1/sqrt(τ1 τ_f) = 62 665.7 rad/s (9.97 kHz), ζ_p = ω_p (τ1 + τ_f)/2 = 1.252,
/// so that the cancelled mode is replaced by the third lag τ1 of (1) (the amplifier
/// and the sensor supply the other two) and a fast pole. notch_poles_from_lags()
/// computes (ω_p, ζ_p) for other lags.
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
///   ω_z   rad/s  zero frequency of N, parameter omega_n (default 2π·2500, mode 1)
///   ζ_z   1      zero damping (default 0.02, the mode's damping)
///   ω_p   rad/s  pole frequency of N (default 62 665.7 rad/s, above)
///   ζ_p   1      pole damping (default 1.252, above)
///
/// ## Realisation (continuous states, all in m·s, in this order)
///   "integral" I:  İ = e                (İ = 0 while the clamp holds, see below)
///   "lag"      w:  τ_a ẇ = I − w        (w = I/(τ_a s + 1))
///   "notch1"  q1:  q̇1 = ω_p q2
///   "notch2"  q2:  q̇2 = ω_p (w − q1) − 2 ζ_p ω_p q2
///   u = K (κ w + (1 − κ) q1 + κ (2 ζ_z ω_z − 2 ζ_p ω_p)/ω_p · q2),  κ = ω_p²/ω_z²   [V]
/// With q the state of 1/(s² + 2ζ_p ω_p s + ω_p²) driven by w, q1 = ω_p² q and
/// q2 = ω_p q̇ (a scaled controllable canonical form: both notch states have the unit
/// and size of w, and the A entries are all of order ω_p), and
///   N(s) = κ (s² + 2ζ_z ω_z s + ω_z²)/(s² + 2ζ_p ω_p s + ω_p²)
///        = κ + κ ((2ζ_z ω_z − 2ζ_p ω_p) s + ω_z² − ω_p²)/(s² + 2ζ_p ω_p s + ω_p²).
/// For ω_p = ω_z (κ = 1) this is u = K (w + 2 (ζ_z − ζ_p) q2). With the notch
/// disabled (PrecompensatorParams::notch = false) the states q1, q2 are absent and
/// u = K w. u has no direct feedthrough from any input (C_in is strictly proper), so
/// a loop closed through the amplifier needs no other breaking block.
/// Typical magnitudes (absolute tolerances): error_typical / k_i for every state, so
/// that K·state is of the size of the command produced by error_typical.
///
/// ## Anti-windup: conditional integration, a mode switched at located events
/// Input "limited" (1): 1 while the amplifier is at a limit the integrator must not
/// wind into, else 0. The compensated stage feeds it the amplifier's "at_range" (the
/// range limits only; controllers/compensated_stage.hpp says why not the slew limit);
/// the amplifier's "limited" (range or slew) also fits. The saturation direction D is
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
/// ## Tracking anti-windup at a rate limit (optional: PrecompensatorParams::excess_input)
/// Input "excess" (V): the part of u the actuator cannot follow, 0 when it follows
/// (the amplifier's "slew_excess", which is 0 at the slew threshold). Then
///   İ = e − x_s / (K T_t)        (outside the clamp; İ = 0 while it holds)
/// the back-calculation (tracking) anti-windup of Åström and Hägglund (Advanced PID
/// Control, 2006, §3.5) in the units of I: K İ is the command rate, and the excess x_s
/// pulls it back with the time constant T_t (default τ_a: the loop I → lag → u → x_s
/// → İ is then τ_a T_t s² + T_t s + 1 with damping 1/2). Because x_s is 0 where a slew
/// starts and ends, the vector field is continuous there, unlike a clamp, which would
/// make the loop slide along the slew threshold (controllers/compensated_stage.hpp).
///
/// ## Validation (SimulationError naming the block, the parameter, its value, the rule)
/// k_i > 0, τ_a > 0, k̂_p > 0, ω_n > 0, ζ_z ≥ 0, ω_p > 0, ζ_p > 0, error_typical > 0,
/// T_t > 0, all finite.

#include <complex>
#include <numbers>
#include <string>
#include <utility>

#include "core/block.hpp"
#include "models/state_space.hpp"

namespace pztsim {

struct PrecompensatorParams {
  double k_i = 625.0;                                ///< 1/s, > 0
  double tau_a = 0.4e-3;                             ///< s, > 0
  double k_p_hat = 10.0 * 0.28e-6 * (1.0 - 0.32);    ///< m/V at the amplifier input, > 0
  double omega_n = 2.0 * std::numbers::pi * 2500.0;  ///< ω_z, rad/s, > 0 (notch zeros)
  double zeta_z = 0.02;                              ///< 1, ≥ 0
  double omega_p = 62665.70686577502;                ///< rad/s, > 0 (notch poles; = omega_n: classic notch)
  double zeta_p = 1.2519902351032959;                ///< 1, > 0
  bool notch = true;                                 ///< false: N(s) = 1, no notch states
  bool limit_dir_input = false;                      ///< true: direction from input "limit_dir"
  bool excess_input = false;                         ///< true: tracking anti-windup from input "excess"
  double t_track = 0.4e-3;                           ///< T_t, s, > 0: its time constant (with excess_input)
  double error_typical = 1e-6;                       ///< m, > 0; sets the states' tolerances
};

/// Throws SimulationError naming `who`, the parameter, its value and the rule.
void validate(const PrecompensatorParams& p, const std::string& who);

/// Notch poles (ω_p, ζ_p) that realise the lags (τ_1 s + 1)(τ_f s + 1):
/// ω_p = 1/sqrt(τ_1 τ_f), ζ_p = ω_p (τ_1 + τ_f)/2. Both τ > 0 (SimulationError).
std::pair<double, double> notch_poles_from_lags(double tau_1, double tau_f);

/// The linear part from e (m) to u (V), clamp off: states [I, w, q1, q2] (or [I, w]
/// without the notch) exactly as in the realisation above, D = 0.
StateSpaceModel precompensator_model(const PrecompensatorParams& p);

/// C_in(jω) evaluated directly from the formula (V/m), ω in rad/s.
std::complex<double> precompensator_response(const PrecompensatorParams& p, double omega);

/// Block kind "precompensator".
///   inputs:   "r" (m), "y" (m), "limited" (1) [, "limit_dir" (1) with limit_dir_input]
///             [, "excess" (V) with excess_input]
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
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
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
  int excess_port_ = -1;  ///< index of input "excess", or −1
};

}  // namespace pztsim
