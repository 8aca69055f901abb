#pragma once
/// \file
/// Rate-independent hysteresis of a piezoelectric stack as a Prandtl–Ishlinskii (PI)
/// operator in voltage form (docs/models.md, "prandtl_ishlinskii_pzt"):
///
///   x_p = d · ( w0·V + Σ_{i=1..m} w_i · z_i ),     z_i = F_{r_i}[V],
///   h   = d·V − x_p
///
/// F_r is the play (backlash) operator of threshold r. On a sampled input it is
///   z_i,k = max(V_k − r_i, min(V_k + r_i, z_i,k−1))                     (play_update)
/// and in continuous time it keeps |V − z_i| ≤ r_i and moves z_i only while V pushes it:
///   mode +1, riding the up edge:    z_i = V − r_i,  ż_i = V̇   (while V̇ ≥ 0)
///   mode −1, riding the down edge:  z_i = V + r_i,  ż_i = V̇   (while V̇ ≤ 0)
///   mode  0, inside:                |V − z_i| ≤ r_i, ż_i = 0
///
/// Symbols (SI units)
///   V     V     drive voltage (input "v");  V̇  V/s  its exact time derivative ("vdot")
///   x_p   m     free stroke (output "x");   h  m  deviation from the linear stroke d·V
///                 (output "h", the same meaning as bouc_wen_pzt's h)
///   d     m/V   piezoelectric gain;  w0  1  weight of the linear term (> 0)
///   r_i   V     play thresholds, 0 < r_1 < … < r_m;  w_i  1  play weights (≥ 0)
///   z_i   V     play outputs (continuous states "z1" … "zm", output "z")
/// With all z_i = V (no hysteresis) x_p = d·(w0 + Σ w_i)·V; a fit to a Bouc-Wen stage
/// (models/prandtl_ishlinskii_fit.hpp) gives w0 + Σ w_i ≈ 1.
///
/// V̇ must be the exact derivative of V, from the state equation of the block that
/// produces V (the amplifier's "vdot"), as for bouc_wen_pzt. The model is rate
/// independent: the z_i, hence x_p, depend on the path of V only, not on its speed.
///
/// Initial state (the choice made here): the play outputs start from z0 (default all 0:
/// the demagnetised stack at 0 V) and V(0) = v0 (default 0, the amplifier's v0) moves
/// them as a monotone move from 0 V would:  z_i(0) = play_update(v0, r_i, z0_i).
/// refresh_modes() at t = 0 throws SimulationError naming v0 when the actual V(0) lies
/// outside an operator's band |V(0) − z_i(0)| ≤ r_i (v0 is not the source's V(0)).
///
/// Guards (all Rising), 2 + m of them:
///   "up_turn"    some operator rides the up edge:   g = −(V̇ − λ q̇)   (the up edge
///                V − r_i(t) turns downwards; with λ = 0 that is V̇ turning negative);
///                no operator in mode +1: g = −1
///   "down_turn"  some operator rides the down edge: g = V̇ + λ q̇;   else g = −1
///   "edge<i>"    operator i inside: g = |V − z_i| − r_i(t) (it reaches either edge);
///                operator i riding: g = −r_i (idle)
/// on_guard: at a turn every operator riding that edge goes inside, its z_i set to
/// V ∓ r_i(t) exactly (a state reset that removes the integration drift of ż_i = V̇);
/// at "edge<i>" operator i is set onto the edge it reached and rides it if the edge
/// pushes it (up edge rate > 0, down edge rate < 0), else stays inside on it. Every
/// event restarts the integrator. Riders of one edge leave together, so one turn guard
/// per edge suffices.
///
/// Mode convention (sticky, as the saturation's closed regions): refresh_modes() — at
/// t = 0 and after every discontinuity, e.g. a V̇ that jumped at a clock tick — keeps
/// mode +1 while the up edge's rate V̇ − λ q̇ ≥ 0 (in particular at V̇ = 0), mode −1 while
/// V̇ + λ q̇ ≤ 0; an operator inside starts riding when it is on (or beyond) an edge that
/// pushes it strictly (select_mode). The root finders report a crossing at or just past
/// the root, so the refresh after a located turn never undoes it. A turn at a clock
/// tick (V̇ jumps through 0, as behind a DAC-fed amplifier) needs no guard: the refresh
/// after the tick releases the riders. The first selection (the modes are declared
/// kUnselected) differs in one point: an operator that V(0) = v0 put on an edge rides it
/// even when the edge is at rest at t = 0 (V̇(0) = 0, e.g. an amplifier starting
/// settled), since its edge guard, a position, would leave zero only at second order and
/// escape the restart's probe of zero guards, while the turn guard, a rate, does not.
///
/// Rate-dependent option (off by default, rate_gain λ = 0): the thresholds grow with the
/// speed of the drive, as in the rate-dependent PI model of Al Janaideh, Rakheja & Su,
/// Mechatronics 19(5):656–670, 2009, whose play thresholds are r_i(t) = α·i + β·|V̇(t)|.
/// Here  r_i(t) = r_i + λ·q(t),  τ_q q̇ = |V̇| − q,  q(0) = 0  (state "q", V/s):
/// pztsim takes |V̇| through a first-order filter of time constant τ_q (rate_tau) so that
/// the thresholds stay continuous when V̇ jumps (at every DAC tick) and the edge rates
/// V̇ ∓ λ q̇ are known from (x, V̇) without V̈; τ_q → 0 gives the instantaneous law. Both
/// edges then move differently (the band r_i(t) breathes), riders of the two edges can
/// coexist, and an operator rides the up edge with ż_i = V̇ − λ q̇ (down: V̇ + λ q̇).
/// The closed-form inverse below is that of the rate-independent operator (λ = 0).
///
/// Holds: while V̇ ≡ 0 (the amplifier at a range limit) the riders stay on their edge
/// (sticky) and ż_i = 0; the amplifier's exit from the limit is an event, whose refresh
/// releases them when V turns back.
///
/// Known limits: V must be continuous (it is the amplifier's state in the stage chain):
/// refresh_modes() cannot write continuous states, so a jump of V that leaves an
/// operator outside its band is not applied to z_i (the operator then rides with an
/// offset until its next turn, whose handler sets z_i onto the edge). A source whose V̇
/// drops to exactly 0 and later leaves 0 in mid-step, with no event or tick at that
/// instant (a piecewise-linear drive with a flat piece), makes a guard leave zero in
/// mid-step, which the root finders do not see (as for bouc_wen_pzt's reversal guard):
/// the turn is located where the hold begins, and a move on in the same direction is
/// then missed. Where V sits at rest (V̇ ≈ 0 within the integration error) a turn guard
/// can fire on that error; it moves z by no more than V itself moves.
///
/// The analytic inverse (Kuhnen 2003, Eur. J. Control 9(4):407–418; Krejčí & Kuhnen
/// 2001, IEE Proc. Control Theory Appl. 148(3):185–192). With r_0 = 0, W_i = Σ_{j=0..i} w_j
/// (W_0 = w0) and y = w0·V + Σ w_i F_{r_i}[V], the inverse is again a PI operator,
///   V = w0'·y + Σ_{i=1..m} w_i'·F_{r_i'}[y],
///   r_i' = Σ_{j=0..i−1} w_j·(r_i − r_j),   w0' = 1/w0,   w_i' = 1/W_i − 1/W_{i−1} = −w_i/(W_i W_{i−1}),
/// (the inverse of the initial loading curve φ(s) = Σ_j w_j max(0, s − r_j): piecewise
/// linear with slope W_i on [r_i, r_{i+1}], so φ⁻¹ has breakpoints φ(r_i) = r_i' and
/// slopes 1/W_i), with the memories related by
///   z_i' = W_i·z_i + Σ_{j>i} w_j·z_j       (inverse_play_state)
/// so that F_{r_i'}[y] = z_i' at all times when the inverse starts from the z_i' of the
/// forward operator's initial state (both zero for z = 0). This holds for the memories
/// an input can produce from z = 0 (they have |z_i − z_j| ≤ |r_i − r_j|), such as
/// initial_play_state's. It needs w0 > 0 and every W_i > 0 (positive weights suffice);
/// then r_i' increases strictly, since r_i' − r_{i−1}' = W_{i−1}(r_i − r_{i−1}), and the
/// inverse of the inverse is the operator itself.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/block.hpp"

namespace pztsim {

/// y = w0·V + Σ w_i F_{r_i}[V] (V): the dimensionless shape of a PI operator.
struct PrandtlIshlinskiiOperator {
  double w0 = 1.0;        ///< 1, weight of the linear term
  std::vector<double> r;  ///< V, play thresholds, 0 < r_1 < … < r_m
  std::vector<double> w;  ///< 1, play weights, one per threshold
};

/// The default operator: the fit of models/prandtl_ishlinskii_fit.hpp to the default
/// Bouc-Wen stage (BoucWenParams{}, −20…120 V, 16 operators; docs/models.md lists it).
/// Computed once (thread-safe) and copied.
PrandtlIshlinskiiOperator default_prandtl_ishlinskii_operator();

/// Parameters of the PI PZT; defaults and their sources in docs/models.md.
struct PrandtlIshlinskiiParams {
  double d = 0.28e-6;  ///< m/V, piezoelectric gain (the Bouc-Wen stage's d)
  PrandtlIshlinskiiOperator op = default_prandtl_ishlinskii_operator();
  std::vector<double> z0;   ///< V, play outputs before V(0) is applied; empty: all 0
  double v0 = 0.0;          ///< V, the drive voltage at t = 0 (the amplifier's v0)
  double rate_gain = 0.0;   ///< λ, s, ≥ 0: thresholds r_i + λ q (0: rate independent)
  double rate_tau = 1e-4;   ///< τ_q, s, > 0: filter of |V̇| for the thresholds
  double z_typical = 10.0;  ///< V, > 0: typical magnitude of z_i (sets its tolerance)
};

/// Checks the operator: w0 > 0; one weight per threshold; thresholds > 0 and strictly
/// increasing; weights ≥ 0 when nonnegative_weights, else every partial sum
/// W_i = w0 + w_1 + … + w_i > 0 (the invertibility rule); all finite. Keys "w0", "r<i>",
/// "w<i>" (i = 1…m), "w" for a size mismatch, each after key_prefix.
void validate_prandtl_ishlinskii_operator(const PrandtlIshlinskiiOperator& op, const std::string& who,
                                          const std::string& key_prefix = "", bool nonnegative_weights = true);

/// Checks the parameters: the operator (nonnegative weights, at least one threshold),
/// d > 0, z0 empty or one per
/// threshold ("z0_<i>"), v0 finite, rate_gain ≥ 0, rate_tau > 0, z_typical > 0, all
/// finite. Throws SimulationError "WHO: parameter PREFIXKEY = VALUE UNIT violates RULE".
void validate_prandtl_ishlinskii(const PrandtlIshlinskiiParams& p, const std::string& who,
                                 const std::string& key_prefix = "");

/// The play update z ← max(v − r, min(v + r, z)).
double play_update(double v, double r, double z);

/// z_i(0) = play_update(v0, r_i, z0_i) (z0 empty: all 0), the initial state above.
std::vector<double> initial_play_state(const PrandtlIshlinskiiParams& p);

/// The operator on a sampled input: y_k = w0 V_k + Σ w_i z_i,k with z_i,k =
/// play_update(V_k, r_i + shift_k, z_i,k−1) (V). z holds the play outputs before the
/// first sample (size m; empty: all 0) and after the last. shift (V, empty: 0, else one
/// per sample) adds to every threshold at sample k: the rate-dependent form λ q_k.
/// Any weights (the inverse has negative ones); thresholds as the operator's rule.
std::vector<double> apply_prandtl_ishlinskii(const PrandtlIshlinskiiOperator& op, std::span<const double> v,
                                             std::vector<double>& z, std::span<const double> shift = {});
/// The same from z = 0.
std::vector<double> apply_prandtl_ishlinskii(const PrandtlIshlinskiiOperator& op, std::span<const double> v);

/// Kuhnen's closed-form inverse (above). Throws SimulationError (who
/// "invert_prandtl_ishlinskii") unless the operator passes
/// validate_prandtl_ishlinskii_operator with nonnegative_weights = false.
PrandtlIshlinskiiOperator invert_prandtl_ishlinskii(const PrandtlIshlinskiiOperator& op);

/// The inverse operator's play outputs z_i' = W_i z_i + Σ_{j>i} w_j z_j for the forward
/// play outputs z (size m).
std::vector<double> inverse_play_state(const PrandtlIshlinskiiOperator& op, std::span<const double> z);

/// The play operators in continuous time, as described above, shared by
/// prandtl_ishlinskii_pzt and its inverse feedforward
/// (controllers/prandtl_ishlinskii_compensator.hpp). Layout in the owning block:
///   states   x = [z_1 … z_m] and, when rate dependent, q at index m;
///   discrete d = [mode_1 … mode_m];
///   guards   g = [up_turn, down_turn, edge_1 … edge_m].
class PlayOperatorBank {
 public:
  enum GuardIndex : int { GuardUpTurn = 0, GuardDownTurn = 1, GuardFirstEdge = 2 };
  /// The declared initial mode: not yet selected (treated as inside until the first
  /// refresh_modes() at t = 0 selects −1, 0 or +1).
  static constexpr double kUnselected = 2.0;

  /// Thresholds as validated by validate_prandtl_ishlinskii_operator; λ ≥ 0, τ_q > 0.
  PlayOperatorBank(std::vector<double> thresholds, double rate_gain, double rate_tau);

  std::size_t size() const { return r_.size(); }
  bool rate_dependent() const { return lambda_ > 0.0; }
  std::size_t num_states() const { return r_.size() + (rate_dependent() ? 1 : 0); }
  std::size_t num_guards() const { return r_.size() + 2; }
  const std::vector<double>& thresholds() const { return r_; }

  /// r_i + λ q (V).
  double threshold(std::size_t i, ConstVec x) const;
  /// q̇ = (|V̇| − q)/τ_q (V/s²), 0 when rate independent.
  double rate_filter_derivative(ConstVec x, double vdot) const;
  /// d(V − r_i(t))/dt = V̇ − λ q̇ and d(V + r_i(t))/dt = V̇ + λ q̇ (V/s).
  double up_edge_rate(ConstVec x, double vdot) const { return vdot - lambda_ * rate_filter_derivative(x, vdot); }
  double down_edge_rate(ConstVec x, double vdot) const { return vdot + lambda_ * rate_filter_derivative(x, vdot); }

  void derivatives(ConstVec x, ConstVec d, double vdot, MutVec xdot) const;
  void guard_values(ConstVec x, ConstVec d, double v, double vdot, MutVec g) const;
  /// Applies guard `guard` (index in the layout above); writes z (state reset).
  EventEffect on_guard(int guard, MutVec x, MutVec d, double v, double vdot) const;
  /// The sticky re-selection of every operator's mode (select_mode; `initial` for an
  /// operator whose mode is still kUnselected).
  EventEffect refresh_modes(ConstVec x, MutVec d, double v, double vdot) const;
  /// The first operator (0-based) with |v − z_i| > r_i(t) beyond rounding, or −1.
  int first_outside_band(ConstVec x, double v) const;

  /// The sticky selection: keep +1 while up_rate ≥ 0 and −1 while down_rate ≤ 0;
  /// otherwise +1 if gap = v − z ≥ r and up_rate > 0, −1 if gap ≤ −r and
  /// down_rate < 0, else 0. With `initial` (the first selection, at t = 0) an operator
  /// on an edge whose rate is exactly 0 rides it (gap ≥ r and up_rate ≥ 0, or gap ≤ −r
  /// and down_rate ≤ 0).
  static int select_mode(double gap, double r, double up_rate, double down_rate, int current, bool initial = false);

 private:
  std::vector<double> r_;
  double lambda_, tau_;
};

/// Block kind "prandtl_ishlinskii_pzt".
///   inputs:   "v" (V) drive voltage; "vdot" (V/s) its exact time derivative
///   outputs:  "x" (m) free stroke x_p; "h" (m) = d·V − x_p; "z" (V, width m) the z_i
///   states:   "z1" … "zm" (V), typical z_typical, initially initial_play_state(p);
///             "q" (V/s, typical 1 V/λ, initially 0) only when rate_gain > 0
///   discrete: "mode1" … "modem" (−1, 0, +1), initially kUnselected (2), selected at t = 0
///   guards:   "up_turn", "down_turn", "edge1" … "edgem" (Rising), as above
///   parameters d (m/V), w0 (1), r<i> (V), w<i> (1), v0 (V), rate_gain (s), rate_tau (s)
/// Direct feedthrough: "v" yes (x_p has w0·d·V); "vdot" no (it enters only ż, q̇, the
/// guards and the modes).
class PrandtlIshlinskiiPzt : public Block {
 public:
  enum InputIndex : int { InputV = 0, InputVdot = 1 };

  /// Throws SimulationError naming the parameter, its value and the violated rule
  /// (validate_prandtl_ishlinskii with who = "prandtl_ishlinskii_pzt block 'NAME'").
  PrandtlIshlinskiiPzt(std::string name, PrandtlIshlinskiiParams p = {});

  std::string kind() const override { return "prandtl_ishlinskii_pzt"; }
  bool direct_feedthrough(int port) const override { return port == InputV; }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  const PrandtlIshlinskiiParams& params() const { return p_; }
  const PlayOperatorBank& plays() const { return bank_; }
  /// x_p (m) for drive v and play outputs z.
  double stroke(double v, ConstVec z) const;

 private:
  std::string who_;
  PrandtlIshlinskiiParams p_;
  PlayOperatorBank bank_;
};

}  // namespace pztsim
