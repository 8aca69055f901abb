#pragma once
/// \file
/// PID with a filtered derivative on the error, continuous or sampled, with optional
/// anti-windup (Åström & Hägglund's three classic laws).
///
///   u = kp e + ki ∫e dt + kd s/(tf s + 1) e,   e = r − y   (all in m; kp in 1, ki in
///   1/s, kd and tf in s, as in the paper's (53): the gains are the same in µm and m).
///
/// Output "u" is always the UNSATURATED command; a separate Saturation block clips it.
/// The anti-windup variants (kind "pid_aw") know the limit ū of that actuator only to
/// decide how to integrate. Zero initial state: integral 0 and derivative filter 0, so
/// a reference step e(0) at t = 0 gives the derivative kick u(0) = (kp + kd/tf) e(0).
///
/// ## Continuous timing
/// States (in this order): "integral" I (m·s), then "filter" w (m) only when kd > 0.
///   D = (kd/tf)(e − w),  tf ẇ = e − w   (w = e/(tf s + 1), so D = kd s w)
///   u = kp e + ki I_eff + D
///   İ = e                            (anti_windup none; I_eff = I)
/// Anti-windup, with σ the saturation at ±ū:
/// - back_calculation: İ = e + (σ(u) − u)/(ki T_t). This is Åström's
///   d(ki I)/dt = ki e + (σ(u) − u)/T_t written for the state I = ∫… (m·s); T_t is the
///   tracking time constant.
/// - conditional: İ = 0 while the command is saturated (σ(u) ≠ u) AND e has the sign
///   that drives further into that limit (e > 0 at +ū, e < 0 at −ū); else İ = e.
/// - clamping: the effective integral I_eff is kept in the e-dependent interval
///     [L(e), U(e)] = [(−ū − kp e)/ki, (ū − kp e)/ki],
///   i.e. the proportional-plus-integral part v = kp e + ki I_eff stays within ±ū
///   (the derivative term is not clamped). This is the projection of İ = e onto that
///   moving interval: clamped at U while the free integration pushes outward
///   (v̇_free = ki e + kp ė ≥ 0), released when it pulls inward. Deciding that needs ė,
///   so this variant alone has a third input "ydot" (m/s): the exact derivative of the
///   signal on "y" (Plant1/Model35 output "ydot"); ė = −ydot, the reference being
///   piecewise constant between its events. Implementation: I_eff = I − L with a
///   discrete offset L (m·s) and a clamp mode c ∈ {−1, 0, +1}:
///     c = 0:  İ = e,  I_eff = I − L;
///     c = ±1: I_eff = U(e) resp. L(e) exactly (v = ±ū), and İ = (kp/ki)·ydot, which
///             keeps I − L on the moving bound so that it carries the value across a
///             later jump of e (refresh_modes re-projects it onto the new interval);
///   on every switch L is reset so that I_eff is continuous. After a discontinuity
///   (refresh_modes) the tracked I − L is projected onto the interval of the new e;
///   in a clamped mode a difference from the bound below 1e-6 of the integral's scale
///   is taken as tracking error, not as a jump of e, and leaves the clamp as it is.
/// Guards (pid_aw, continuous), all Rising, with the Saturation block's mode-dependent
/// sign convention so that "rising" means "leaving the current region":
/// - back_calculation: "upper_edge", "lower_edge" on u ∓ ū with discrete "sat_mode";
/// - conditional: the same, plus "error_sign" (e crossing 0 while saturated; −1 while
///   linear) with discrete "hold" (1 while the integrator is stopped);
/// - clamping: "upper_clamp" (c = 0: v − ū; c = +1: −v̇_free), "lower_clamp"
///   (c = 0: −v − ū; c = −1: v̇_free), discrete "clamp_mode" and "clamp_offset".
/// The regions are closed and the modes sticky, as in saturation.hpp; refresh_modes()
/// re-selects them after every discontinuity (a reference step, a sensor sample).
///
/// ## Sampled timing (period Ts, tick k at t_k = k Ts)
/// No continuous states. Discrete states: "integral" I_k (m·s), "filter" w_k (m, only
/// when kd > 0), "u" (m, the held output). At tick k, from the inputs at t_k (no extra
/// delay), with e_k = r(t_k) − y(t_k):
///   [clamping only: I_k ← clamp(I_k, L(e_k), U(e_k))]
///   D_k = (kd/tf)(e_k − w_k)
///   u_k = kp e_k + ki I_k + D_k                       (held until t_{k+1})
///   w_{k+1} = a w_k + (1 − a) e_k,  a = exp(−Ts/tf)
///   I_{k+1} = I_k + Ts e_k                            (forward Euler)
/// Discretisation choices:
/// - derivative: the exact ZOH (step-invariant) discretisation of kd s/(tf s + 1): w is
///   the continuous filter driven by the held e, sampled, so D_k equals the continuous
///   D at t_k for a held error, and the kick u_0 = (kp + kd/tf) e_0 is the continuous one.
/// - integral: forward Euler, I_k = Ts Σ_{j<k} e_j, the exact integral of the held e;
///   u_k does not contain e_k in its integral term.
/// So without anti-windup the sampled PID is exactly the continuous one driven by
/// the zero-order-held error, read at the ticks.
/// Anti-windup, once per tick, with σ(u_k) the saturation of the command just issued:
/// - back_calculation: I_{k+1} = I_k + Ts (e_k + (σ(u_k) − u_k)/(ki T_t)) (forward Euler
///   of the continuous law; needs T_t > Ts/2, else the correction overshoots);
/// - conditional: I_{k+1} = I_k when u_k > ū and e_k > 0, or u_k < −ū and e_k < 0;
/// - clamping: I_{k+1} = clamp(I_k + Ts e_k, L(e_k), U(e_k)), together with the clamp at
///   the next tick: exactly the continuous projection for the held error, and
///   kp e_k + ki I_k ∈ [−ū, ū] for every I_k used in an output.
///
/// ## Validation (SimulationError naming the block, the parameter and its value)
/// kp, ki, kd ≥ 0 and finite; tf > 0 when kd > 0 (tf ≥ 0 otherwise); Ts > 0 when
/// sampled; for pid_aw: ki > 0, ū > 0, and T_t > 0 for back_calculation (T_t > Ts/2
/// when sampled).

#include <string>

#include "core/block.hpp"

namespace pztsim {

enum class PidTiming { Continuous, Sampled };
enum class AntiWindup { None, BackCalculation, Conditional, Clamping };

struct PidConfig {
  double kp = 0.0;  ///< 1 (m/m)
  double ki = 0.0;  ///< 1/s
  double kd = 0.0;  ///< s
  double tf = 0.0;  ///< s, derivative filter time constant
  PidTiming timing = PidTiming::Continuous;
  double ts = 0.0;  ///< s, sample period (sampled timing only)
  AntiWindup anti_windup = AntiWindup::None;
  double u_bar = 0.0;          ///< m, actuator limit assumed by the anti-windup law
  double tracking_time = 0.0;  ///< s, T_t of back_calculation
  /// Typical |e| (m). Sets the typical magnitudes (absolute tolerances) of the
  /// continuous states: filter: error_typical; integral: error_typical/ki (so that
  /// ki·I is of the size of e), or error_typical × 1 s when ki = 0.
  double error_typical = 1e-6;
};

/// The PID (53) of the paper as printed: kp = 0.42, ki = 17.5 1/s, kd = 7e-5 s,
/// tf = 6.36e-5 s, continuous, no anti-windup.
PidConfig paper_pid53();

/// Block kind "pid" (anti_windup None) or "pid_aw".
///   inputs:  "r" (m), "y" (m) [, "ydot" (m/s): continuous clamping only]
///   output:  "u" (m), the unsaturated command
///   states, discrete states and guards: see above.
/// Continuous: direct feedthrough from r and y when kp > 0 or kd > 0. Sampled: none
/// (the output is the held value), so a sampled PID breaks algebraic loops.
class Pid : public Block {
 public:
  Pid(std::string name, PidConfig config);

  std::string kind() const override { return cfg_.anti_windup == AntiWindup::None ? "pid" : "pid_aw"; }
  bool affine_between_events() const override { return true; }
  bool direct_feedthrough(int port) const override;
  /// Sampled: u is the held command (a discrete state).
  bool outputs_held_between_events() const override { return !continuous(); }
  bool outputs_read_input(int) const override { return continuous(); }
  using Block::outputs;  // the port list, hidden by the override below
  void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const override;
  void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const override;
  void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const override;
  EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const override;
  EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const override;

  const PidConfig& config() const { return cfg_; }
  /// exp(−Ts/tf), the sampled filter pole (0 when kd = 0).
  double filter_pole() const { return a_; }

 private:
  bool continuous() const { return cfg_.timing == PidTiming::Continuous; }
  bool has_filter() const { return cfg_.kd > 0.0; }
  double error(const Inputs& u) const { return u.scalar(0) - u.scalar(1); }
  double derivative_term(double e, double w) const { return has_filter() ? cfg_.kd / cfg_.tf * (e - w) : 0.0; }
  /// Continuous: the effective integral and the command, from (x, d, inputs).
  double effective_integral(double e, ConstVec x, ConstVec d) const;
  double command(ConstVec x, ConstVec d, const Inputs& u) const;
  /// Continuous clamping: v̇_free = ki e + kp ė with ė = −ydot.
  double push_rate(double e, const Inputs& u) const;
  double upper_bound(double e) const { return (cfg_.u_bar - cfg_.kp * e) / cfg_.ki; }
  double lower_bound(double e) const { return (-cfg_.u_bar - cfg_.kp * e) / cfg_.ki; }

  PidConfig cfg_;
  double a_ = 0.0;
  // Discrete-state indices (−1 when absent).
  int d_sat_ = -1, d_hold_ = -1, d_clamp_ = -1, d_offset_ = -1;
  int d_int_ = -1, d_filt_ = -1, d_u_ = -1;
};

}  // namespace pztsim
