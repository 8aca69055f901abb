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
///   τ      s     small-signal time constant, τ = 1/(2π f_bw) (f_bw = 4.97 kHz → τ ≈ 32 µs);
///                with an output resistance R_out (Ω) given instead, τ = R_out C_p
///                (f_bw = 1/(2π R_out C_p): the bandwidth then follows the load)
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
/// (not a numerical derivative); "limited" is 1 when m ≠ 0, "limit_dir" = sgn(m), and
/// "at_range" is 1 when |m| = 2 (a range limit, not a slew).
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
/// Peak current (optional, off by default: then everything above is the whole model,
/// with one current limit I_max). An E-617-class amplifier delivers a peak current
/// I_pk > I_max for about T_pk = 5 ms, and then only its average current I_max. This
/// is modelled by a heat-like budget b (the continuous state "budget", s): the time
/// the amplifier could still deliver I_pk. With the output current i = C_p v̇,
///   ḃ = (I_max² − i²) / (I_pk² − I_max²)     (an I²t budget, smooth in i)
/// so a full budget b = T_pk lasts exactly T_pk at i = ±I_pk (ḃ = −1), the average
/// current I_max is sustained for ever (ḃ = 0), and below I_max the budget refills,
/// fastest at i = 0 (ḃ = I_max²/(I_pk² − I_max²)). The slew limit is S_pk = I_pk / C_p
/// while budget remains and S = I_max / C_p once it is spent. A discrete budget level
/// ℓ (discrete state "budget_level") holds where b is clamped:
///   ℓ = 0  full     b = T_pk held (ḃ = 0); only while |i| <= I_max: linear with
///                   |e| <= s, or a range mode. Slew limit S_pk (threshold s_pk = τ S_pk).
///   ℓ = 1  partial  ḃ as above: m = ±1 (slew at S_pk): ḃ = −1; m = 0: i = C_p e/τ;
///                   m = ±2: i = 0. Slew limit S_pk.
///   ℓ = 2  empty    b = 0 held; only while slewing (m = ±1) at S, where i = ±I_max
///                   and ḃ = 0 exactly. Slew limit S (threshold s = τ S).
/// The slew threshold of the mode guards above is s_ℓ = s_pk for ℓ = 0, 1 and s for ℓ = 2.
/// Guards (Rising), in addition to the four above:
///   peak_drain:  ℓ = 0, m = 0: |e| − s   (the current exceeds I_max: → ℓ = 1)
///                else:         −s
///   peak_empty:  ℓ = 1: −b               (budget spent: → ℓ = 2, b = 0 exactly; a linear
///                                          mode drawing more than I_max goes to slew
///                                          at S in the direction of e)
///                else:  −T_pk
///   peak_full:   ℓ = 1: b − T_pk         (budget refilled: → ℓ = 0, b = T_pk exactly)
///                else:  −T_pk
/// Leaving ℓ = 2: its slew mode ends (slew exit at e = ±s → linear, or a range limit
/// reached) and the level goes to 1 with b = 0: the current is at or below I_max there,
/// so the budget starts to refill; the peak is available again at once, and since the
/// drive is below s it draws more than I_max only when the drive grows again, which
/// spends the small refilled budget and re-enters ℓ = 2 at a located instant (no
/// chattering: each switch needs the drive to cross s or b to cross 0 or T_pk).
/// Closed regions of the level (m' = the sticky mode for s_pk, m'' for s):
///   R(ℓ=0): b >= T_pk and (m' = ±2 or (m' = 0 and |e| <= s))
///   R(ℓ=1): not (b >= T_pk and (m' = ±2 or (m' = 0 and |e| < s)))
///           and not (b <= 0 and (m' = ±1 or (m' = 0 and |e| > s)))
///   R(ℓ=2): b <= 0 and m'' = ±1
/// refresh_modes() keeps (m, ℓ) when ℓ's region holds (with m re-selected stickily for
/// s_ℓ); otherwise: if b <= 0, ℓ = 2 when m'' = ±1 (mode m''), else ℓ = 1 (mode m'');
/// if b >= T_pk, ℓ = 0 when R(ℓ=0) holds (mode m'), else ℓ = 1 (mode m'); otherwise
/// ℓ = 1 with mode m'. So a DSP tick that makes the drive jump is handled at once
/// (e.g. a reversal while the budget is empty continues at S in the new direction).
/// Known limit (as for the range limit above): a restart with b exactly 0 in ℓ = 1 and
/// the drive exactly s that then grows makes the guard peak_empty zero at the restart
/// and on the probe, so its crossing is not located: until the next event or tick,
/// which selects ℓ = 2, the amplifier draws more than I_max on a spent budget (b < 0;
/// b keeps that excursion, since refresh_modes() cannot write states).
///
/// Feedthrough: "vdot" (and, through refresh_modes, the mode) depends on u at the same
/// instant, so the input is declared direct feedthrough; "v" itself does not depend on
/// u directly, but the per-port feedthrough API cannot say so. A feedback loop closed
/// through "u" therefore needs a non-feedthrough block (sampled DSP, a plant) in it.

#include <optional>
#include <string>
#include <utility>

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
  /// I_pk, A, > i_max: the peak output current, available for t_peak from a full
  /// budget; not given: one current limit i_max (no budget state, no extra guards)
  std::optional<double> i_peak;
  double t_peak = 5e-3;  ///< T_pk, s, > 0: how long I_pk lasts from a full budget (E-617: about 5 ms)
  /// R_out, Ohm, > 0: the output resistance; when given, τ = R_out c_p and
  /// f_bw = 1/(2π R_out c_p) replaces the f_bw above (params() then holds that value)
  std::optional<double> r_out;
};

/// Block kind "amplifier".
///   input:    "u" (V)
///   outputs:  "v" (V) amplifier output (V_max / V_min in a range mode);
///             "vdot" (V/s) v̇ of the state equation in the current mode;
///             "limited" (1) = 1 while a slew or range limit is active, else 0;
///             "limit_dir" (1) = sgn(m): +1 at the upper slew or range limit, −1 at
///             the lower one, 0 in the linear mode (the direction an inner-loop
///             integrator must not wind further into; see controllers/precompensator.hpp);
///             "at_range" (1) = 1 at V_min or V_max (|m| = 2), 0 while linear or
///             slewing: what the inner loop's integrator clamp reads
///             (controllers/compensated_stage.hpp says why not "limited");
///             "slew_excess" (V) = (e − s_ℓ)/G while slewing up, (e + s_ℓ)/G while
///             slewing down, else 0: the input beyond what the slew limit lets the
///             output follow (0 at the threshold, so continuous where a slew starts
///             and ends), for a tracking anti-windup (controllers/precompensator.hpp)
///   state:    "v" (V, typical 10 V), initially v0; with i_peak also "budget" (s,
///             typical t_peak), initially t_peak (full)
///   discrete: "mode" (−2 … +2 as above), initially 0 and re-selected at t = 0; with
///             i_peak also "budget_level" (0 full, 1 partial, 2 empty), initially 0
///   guards:   "slew_high", "slew_low", "range_high", "range_low" as above; with i_peak
///             also "peak_drain", "peak_empty", "peak_full"
///   parameters: gain, f_bw, i_max, c_p, v_min, v_max, v0, offset; with r_out also r_out
///   (f_bw then the derived value); with i_peak also i_peak, t_peak (SimulationError
///   naming the block, the parameter, its value and the rule when one is not finite or
///   breaks its rule)
class Amplifier : public Block {
 public:
  enum Mode : int { RangeLow = -2, SlewLow = -1, Linear = 0, SlewHigh = 1, RangeHigh = 2 };
  enum GuardIndex : int {
    GuardSlewHigh = 0,
    GuardSlewLow = 1,
    GuardRangeHigh = 2,
    GuardRangeLow = 3,
    GuardPeakDrain = 4,  ///< with i_peak only
    GuardPeakEmpty = 5,
    GuardPeakFull = 6,
  };
  /// The budget level ℓ (with i_peak only).
  enum Level : int { BudgetFull = 0, BudgetPartial = 1, BudgetEmpty = 2 };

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
  double slew_rate() const { return slew_; }              ///< S = I_max / C_p, V/s
  double slew_threshold() const { return tau_ * slew_; }  ///< s = τ S, V (on the drive)
  /// True when a peak current is given (the budget state, level and guards exist).
  bool has_peak() const { return peak_; }
  /// The slew limit at budget level ℓ: S_pk = I_pk / C_p for ℓ = 0, 1, S for ℓ = 2
  /// (S at every level without a peak current), V/s.
  double slew_rate(int level) const { return peak_ && level != BudgetEmpty ? slew_peak_ : slew_; }
  /// s_ℓ = τ S_ℓ, V.
  double slew_threshold(int level) const { return tau_ * slew_rate(level); }

  /// The drive e = G u + V_off − v (V).
  double drive(double u, double v) const { return p_.gain * u + p_.offset - v; }
  /// The sticky mode selection above for output v, drive e and current mode, with the
  /// slew threshold of a full budget (s_pk; s without a peak current).
  int select_mode(double v, double e, int current) const { return select_mode(v, e, current, slew_threshold(0)); }
  /// The same for slew threshold s (V).
  int select_mode(double v, double e, int current, double s) const;
  /// The sticky selection of (mode, level) for output v, drive e, budget b and the
  /// current (mode, level) (with i_peak; the level is 0 without).
  std::pair<int, int> select(double v, double e, double b, int mode, int level) const;
  /// v̇ in mode m for drive e (V/s), at the slew limit of a full budget.
  double rate(double e, int m) const { return rate(e, m, BudgetFull); }
  /// v̇ in mode m at budget level ℓ (V/s).
  double rate(double e, int m, int level) const;
  /// ḃ in mode m at budget level ℓ for drive e (1: s/s; 0 without a peak current).
  double budget_rate(double e, int m, int level) const;
  /// Guard values for state v, drive e, mode m with a full budget (g has 4 entries,
  /// in guard order; without a peak current these are the whole guard vector).
  void guards_for(double v, double e, int m, MutVec g) const;
  /// All 7 guard values with i_peak, for budget b and level ℓ.
  void guards_for(double v, double e, double b, int m, int level, MutVec g) const;

 private:
  /// The four mode guards for slew threshold s.
  void mode_guards(double v, double e, int m, double s, MutVec g) const;
  int level_of(ConstVec d) const { return peak_ ? static_cast<int>(d[1]) : static_cast<int>(BudgetFull); }

  AmplifierParams p_;
  double tau_, slew_;
  bool peak_ = false;
  double slew_peak_ = 0.0;    ///< S_pk, V/s
  double budget_gain_ = 0.0;  ///< 1/(I_pk² − I_max²), 1/A²
};

}  // namespace pztsim
