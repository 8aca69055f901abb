#pragma once
/// \file
/// Integral resonant control (IRC) of the lightly damped flexure: a damping loop
/// around the stage, added to the tracking command at the amplifier input.
///
/// Idea. A collocated stage G(s) = Y(s)/U(s) (V → m) with DC gain k_dc has, mode by
/// mode, alternating poles and zeros on the imaginary axis. Subtracting a constant
/// feedthrough larger than the DC gain,
///   G̃(s) = G(s) − D_f k_dc,   D_f > 1 (dimensionless),
/// makes G̃(0) = (1 − D_f) k_dc < 0 and moves a pair of zeros BELOW the first mode:
/// for one mode G = k_dc ω²/(s² + 2ζω s + ω²),
///   G̃(s) = −D_f k_dc (s² + 2ζω s + z²)/(s² + 2ζω s + ω²),   z = ω √(1 − 1/D_f) < ω.
/// An integral controller on ỹ = G̃ u_d then has the root locus of integral force
/// feedback: the resonant poles move from ±jω into the left half plane towards the
/// zeros ±jz, and the integrator's pole runs along the negative real axis.
///
/// Definition used here (SI units)
///   y    m       measured stage position (input "y")
///   u_r  V       tracking command at the amplifier input (input "u_r"), e.g. the
///                precompensator's output
///   u_d  V       damping command (continuous state "u_d", output "u_d")
///   u    V       amplifier input command, u = u_r + u_d (output "u")
///   ỹ    m       ỹ = y − D_f k_dc u_d  (the stage plus feedthrough, seen from u_d)
///   k    V/(m·s) integral gain, u̇_d = k ỹ = k (y − D_f k_dc u_d)
/// So the damping command is u_d = k/(s + k D_f k_dc) · y, a first-order low-pass of
/// the position with positive sign (the integral of ỹ with its own feedthrough).
///
/// Why the feedthrough acts on u_d and not on u: with ỹ = y − D_f k_dc (u_r + u_d), the
/// integrator would force ỹ = 0 at DC, i.e. (1 − D_f) k_dc u = 0, and the DC gain
/// from u_r to y would be zero (the damping command would cancel every constant
/// command). Feeding back only the block's own command keeps the same closed-loop
/// poles (the loop from u_d to ỹ is G̃ either way) and a finite DC gain.
///
/// Closed loop with the tracking command (any stage G):
///   Y/U_r = G (s + K) / (s − k G̃(s)),   K = k D_f k_dc  (1/s),
///   DC gain Y/U_r(0) = k_dc · D_f/(D_f − 1),  U_d/U_r(0) = 1/(D_f − 1).
/// For one mode the characteristic polynomial is
///   s (s² + 2ζω s + ω²) + K (s² + 2ζω s + z²) = 0.
///
/// Design rule (maximum damping of mode 1). For an undamped mode (ζ = 0) write the
/// cubic as (s + p)(s² + 2ζ_c Ω s + Ω²); eliminating Ω gives
///   ζ_c² = p² (ω² − z²)² / (4 z² (p² + z²)(p² + ω²)),   K = p (p² + ω²)/(p² + z²),
/// which is largest at p² = z ω. Hence, exactly for ζ = 0,
///   K* = ω √(ω/z),   i.e.   k* = ω √(ω/z) / (D_f k_dc),
///   ζ_max = (ω − z)/(2 z),   Ω = √(z ω),   real closed-loop pole at −√(z ω)
/// (at the optimum Ω² = z² (p² + ω²)/(p² + z²) = z ω and the real pole is −p).
/// With the mode's own damping ζ > 0 the achieved damping is somewhat higher (the
/// plant's damping adds to it: 0.236 instead of 0.207 for ζ = 0.02, D_f = 2, about
/// 1.4 ζ more); phase lag in the loop (amplifier, sensor, sampling) lowers it. D_f
/// trades damping against the DC change D_f/(D_f − 1): D_f = 2 gives z = ω/√2,
/// ζ_max = (√2 − 1)/2 ≈ 0.207 and doubles the DC gain (so an inner loop around the
/// damped stage uses k̂_p = k_dc D_f/(D_f − 1)).
/// For the PZT stage chain (amplifier gain g, Bouc-Wen d, α, flexure DC gain 1) the
/// small-signal k_dc is g d (1 − α) (the Bouc-Wen slope at h = 0), 1.904e-6 m/V by
/// default; with more than one mode the rule uses mode 1's frequency and the total
/// DC gain (the higher modes, with positive residues, keep the interlacing).
///
/// Feedthrough: the outputs depend on the state and on u_r only, so "u_r" is direct
/// feedthrough and "y" is not; a loop y → irc → amplifier → ... → y needs no other
/// breaking block.
///
/// Validation (SimulationError naming the block, the parameter, its value and the
/// rule): k_dc > 0, d_f > 1, k > 0, u_typical > 0, all finite.

#include <string>

#include "core/block.hpp"

namespace pztsim {

struct IrcParams {
  double k_dc = 10.0 * 0.28e-6 * (1.0 - 0.32);  ///< m/V, > 0: stage DC gain from u to y
  double d_f = 2.0;                             ///< 1, > 1: feedthrough relative to k_dc
  double k = 0.0;                               ///< V/(m·s), > 0: integral gain (see irc_design)
  double u_typical = 1.0;                       ///< V, > 0: typical magnitude of u_d
};

/// The design rule above for mode 1 at ω1 (rad/s), an undamped mode.
struct IrcDesign {
  double omega_z = 0.0;    ///< z = ω1 √(1 − 1/D_f), rad/s: zeros of G̃
  double loop_gain = 0.0;  ///< K* = ω1 √(ω1/z), 1/s
  double k = 0.0;          ///< k* = K*/(D_f k_dc), V/(m·s)
  double zeta = 0.0;       ///< ζ_max = (ω1 − z)/(2 z): damping of the mode-1 pair
  double omega_c = 0.0;    ///< natural frequency of the damped pair, rad/s
  double real_pole = 0.0;  ///< −√(z ω1), rad/s: the integrator's closed-loop pole
  double dc_factor = 0.0;  ///< D_f/(D_f − 1): closed-loop DC gain over k_dc
};

/// Throws SimulationError naming `who`, the parameter, its value and the rule.
void validate(const IrcParams& p, const std::string& who);

/// The maximum-damping design for mode 1 at omega1 (rad/s) with DC gain k_dc (m/V)
/// and feedthrough factor d_f (> 1). Throws SimulationError on invalid arguments.
IrcDesign irc_design(double k_dc, double omega1, double d_f);

/// IrcParams with k = irc_design(k_dc, omega1, d_f).k.
IrcParams irc_params(double k_dc, double omega1, double d_f);

/// Block kind "irc".
///   inputs:   "y" (m), "u_r" (V)
///   outputs:  "u" (V) = u_r + u_d;  "u_d" (V)
///   state:    "u_d" (V, typical u_typical, initially 0)
///   parameters: k_dc (m/V), d_f (1), k (V/(m s))
class Irc : public Block {
 public:
  enum InputIndex : int { InputY = 0, InputUr = 1 };

  Irc(std::string name, IrcParams p);

  std::string kind() const override { return "irc"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int port) const override { return port == InputUr; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;

  const IrcParams& params() const { return p_; }
  /// K = k D_f k_dc, 1/s.
  double loop_gain() const { return p_.k * p_.d_f * p_.k_dc; }

 private:
  IrcParams p_;
};

}  // namespace pztsim
