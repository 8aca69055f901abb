#pragma once
/// \file
/// The PZT drive amplifier (PI E-617 class): a first-order small-signal lag with a
/// gain, a slew-rate limit set by the output current into the PZT capacitance, and
/// an output voltage range. Each limit is a discrete mode entered and left at
/// located events, so the vector field is smooth between events and the amplifier
/// never chatters at a limit.
///
/// Symbols (SI units)
///   u      V     command at the amplifier input (input port "u")
///   v      V     amplifier output = PZT voltage (the continuous state, typical 10 V)
///   G      V/V   gain (default 10)
///   τ      s     small-signal time constant, τ = 1/(2π f_bw) (f_bw = 4.97 kHz → τ ≈ 32 µs)
///   S      V/s   slew limit, S = I_max / C_p (0.3 A / 3 µF = 1e5 V/s = 0.1 V/µs)
///   V_min, V_max  V  output range (−20 … 120 V)
///   V_off  V     DC offset (the E-617's offset setting; 0 by default): with u = 0 the
///                output settles at V_off, the stage's rest voltage (docs/models.md,
///                "Operating point")
///   e      V     drive, e = G u + V_off − v; the unclamped small-signal rate is e/τ
///   s      V     slew threshold on the drive, s = τ S (≈ 3.2 V by default)
///
/// Equations by mode m (discrete state "mode"):
///   m =  0  linear       v̇ = e/τ = (G u + V_off − v)/τ
///   m = +1  slew high    v̇ = +S
///   m = −1  slew low     v̇ = −S
///   m = +2  range high   v̇ = 0, v = V_max (held exactly)
///   m = −2  range low    v̇ = 0, v = V_min (held exactly)
/// Together: v̇ = clamp(e/τ, −S, S) inside the range, and v̇ = 0 at a range limit
/// while the drive pushes outward. The output "vdot" is this v̇ of the state equation
/// (not a numerical derivative); "limited" is 1 when m ≠ 0 and "limit_dir" = sgn(m).
///
/// Guards (all declared Rising; all in volts; the sign depends on the mode so that
/// "rising" always means leaving the current region or entering an adjacent one,
/// and a guard that does not apply to the mode is a negative constant or a value
/// bounded away from zero):
///   slew_high:  m = +1: s − e      (drive drops below the slew threshold: → linear)
///               m ∈ {0, −1}: e − s (drive rises through s: → slew high; ≤ −2s at m = −1)
///               m = ±2: −s         (inactive at a range limit)
///   slew_low:   m = −1: e + s      (→ linear);  m ∈ {0, +1}: −e − s (→ slew low);  m = ±2: −s
///   range_high: m = +2: −e         (drive turns inward: → linear)
///               else:  v − V_max   (v reaches V_max, necessarily with v̇ > 0, i.e.
///                                   drive outward: → range high; the handler sets
///                                   v = V_max exactly, a state reset of the root
///                                   finder's residual)
///   range_low:  m = −2: e          (→ linear);  else: V_min − v (→ range low, v = V_min)
///
/// Range and slew together: a range mode takes precedence over slew. While slewing,
/// v can run into a range limit (slew_high → range_high at v = V_max); at the limit
/// v̇ = 0, so the slew limit is moot and its guards are inactive. A located exit from
/// a range limit happens where the drive passes through zero, so it always goes to
/// linear (|e| ≈ 0 < s); an exit caused by a jump of u (a DSP tick) is handled by
/// refresh_modes(), which may go straight from a range limit to a slew mode.
///
/// Closed regions (the mode is sticky, as in models/saturation.hpp), with e = G u − v:
///   R(+2): v ≥ V_max and e ≥ 0          R(−2): v ≤ V_min and e ≤ 0
///   R(+1): e ≥ s and v < V_max           R(−1): e ≤ −s and v > V_min
///   R(0):  −s ≤ e ≤ s, and not (v ≥ V_max and e > 0), and not (v ≤ V_min and e < 0)
/// refresh_modes() — at t = 0 and after every discontinuity — keeps the current mode
/// when its closed region holds; otherwise it selects, in this order, +2 if v ≥ V_max
/// and e > 0, −2 if v ≤ V_min and e < 0, +1 if e > s, −1 if e < −s, else 0. Because
/// the root finders report a crossing on its far side (the guard already ≥ 0), the
/// mode a handler switches to always holds its closed region at the located instant,
/// so the refresh that follows never undoes a located switch.
///
/// Known limit (of root finding, as for the saturation block): if v sits exactly at
/// V_max in the linear mode with exactly zero drive at a restart of the integrator,
/// and the drive then turns outward, the range_high guard is zero at the restart and
/// stays zero on the Euler probe, so the entry is not located; v then passes V_max in
/// the linear mode until the next event or tick, whose refresh_modes() selects range
/// high (the output is V_max from then on, the state keeps its small overshoot, since
/// refresh_modes() cannot write states). Only a drive that is exactly zero at V_max
/// at a restart can cause this.
///
/// Feedthrough: "vdot" (and, through refresh_modes, the mode) depends on u at the same
/// instant, so the input is declared direct feedthrough; "v" itself does not depend on
/// u directly, but the per-port feedthrough API cannot say so. A feedback loop closed
/// through "u" therefore needs a non-feedthrough block (sampled DSP, a plant) in it.

#include <string>

#include "core/block.hpp"

namespace pztsim {

/// Parameters of the amplifier (defaults and their sources: docs/models.md, "amplifier").
struct AmplifierParams {
  double gain = 10.0;    ///< G, V/V, > 0
  double f_bw = 4.97e3;  ///< small-signal bandwidth, Hz, > 0 (τ = 1/(2π f_bw))
  double i_max = 0.3;    ///< output current limit, A, > 0
  double c_p = 3e-6;     ///< PZT capacitance, F, > 0 (S = i_max / c_p)
  double v_min = -20.0;  ///< lower output limit, V, < v_max
  double v_max = 120.0;  ///< upper output limit, V
  double v0 = 0.0;       ///< initial output, V, in [v_min, v_max]
  double offset = 0.0;   ///< V_off, V, in [v_min, v_max]: the output at u = 0 (the rest voltage)
};

/// Block kind "amplifier".
///   input:    "u" (V)
///   outputs:  "v" (V) amplifier output (V_max / V_min in a range mode);
///             "vdot" (V/s) v̇ of the state equation in the current mode;
///             "limited" (1) = 1 while a slew or range limit is active, else 0;
///             "limit_dir" (1) = sgn(m): +1 at the upper slew or range limit, −1 at
///             the lower one, 0 in the linear mode (the direction an inner-loop
///             integrator must not wind further into; see controllers/precompensator.hpp)
///   state:    "v" (V, typical 10 V), initially v0
///   discrete: "mode" (−2 … +2 as above), initially 0 and re-selected at t = 0
///   guards:   "slew_high", "slew_low", "range_high", "range_low" as above
///   parameters: gain, f_bw, i_max, c_p, v_min, v_max, v0, offset (SimulationError naming the
///   block, the parameter, its value and the rule when one is not finite or breaks
///   its rule)
class Amplifier : public Block {
 public:
  enum Mode : int { RangeLow = -2, SlewLow = -1, Linear = 0, SlewHigh = 1, RangeHigh = 2 };
  enum GuardIndex : int { GuardSlewHigh = 0, GuardSlewLow = 1, GuardRangeHigh = 2, GuardRangeLow = 3 };

  Amplifier(std::string name, AmplifierParams p = {});

  std::string kind() const override { return "amplifier"; }
  bool direct_feedthrough(int) const override { return true; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  const AmplifierParams& params() const { return p_; }
  double tau() const { return tau_; }                     ///< s
  double slew_rate() const { return slew_; }              ///< S, V/s
  double slew_threshold() const { return tau_ * slew_; }  ///< s = τ S, V (on the drive)

  /// The drive e = G u + V_off − v (V).
  double drive(double u, double v) const { return p_.gain * u + p_.offset - v; }
  /// The sticky mode selection above for output v, drive e and current mode.
  int select_mode(double v, double e, int current) const;
  /// v̇ in mode m for drive e (V/s).
  double rate(double e, int m) const;
  /// Guard values for state v, drive e, mode m (g has 4 entries, in guard order).
  void guards_for(double v, double e, int m, MutVec g) const;

 private:
  AmplifierParams p_;
  double tau_, slew_;
};

}  // namespace pztsim
