#pragma once
/// \file
/// The exact backend's map of one mode (core/exact_integrator.hpp): the signals and
/// the guards as polynomials of the state and time. Internal to core/.
///
/// Between two events every block of an exact-solver diagram is affine in (t, x, u)
/// (Block::affine_between_events), so every signal is affine in
///
///   w = [x − x₀; t − t₀]      ((t₀, x₀) the mode's restart point, n_w = n_x + 1),
///   s(w) = s₀ + S w,
///
/// and a guard that declares its degree (GuardDecl::degree; its inputs are affine in
/// w) is a polynomial of that degree in w:
///
///   g(w) = g₀ + b·w + Σ_{j≤l} q_jl w_j w_l      (q = 0 for degree 1, b = 0 too for 0).
///
/// Both are read from evaluations at probe points, as differences over the probes'
/// actual offsets h_j (the rounded x₀ + s_j minus x₀, s_j the state's scale; τ_s for t):
/// - S, and b of the guards of degree ≤ 1: from the restart's own probes x₀ + s_j e_j
///   and t₀ + τ_s, which the backend makes for its matrix M anyway:
///   S e_j = (s(h_j e_j) − s₀) / h_j;
/// - for degree 2 also −h_j e_j (b_j and q_jj from the two one-sided differences) and
///   h_j e_j + h_l e_l (q_jl): n_w (n_w + 1) / 2 more evaluations, made once the mode
///   has lasted 4 times that many steps, so that the short modes of a sampled loop
///   (a tick every few steps) do not pay for them; until then the blocks compute the
///   guards on the mapped signals.
/// A signal whose row of S is zero keeps its value bit for bit; a state passed through
/// (a row e_j of S, s₀ = x₀_j) comes out bitwise as the backend's x₀ + w.
///
/// A step's guard check then costs the two maps' products, instead of an evaluation of
/// the diagram and a call per guarded block (the paper's NSC loop: three virtual calls
/// for the outputs, their spans and the NaN fill and check, and three for the guards).
///
/// Each map is checked at a test point of the mode, w_j = (0.29 + 0.13 j) s_j,
/// w_t = 0.37 τ_s, against an evaluation there: every varying signal and every guard
/// within 1e-9 of the sum of its terms' magnitudes and its evaluated value's (every
/// other signal bitwise). A map that fails (a NaN, a signal that is not affine, a
/// guard not of its declared degree) is not used in the mode: its steps evaluate the
/// diagram, or call the blocks' guards.
///
/// The maps agree with evaluations to rounding, not bit for bit, so decisions are left
/// to evaluations: the backend confirms on an evaluation every crossing the mapped
/// guards show at a step's end, which the step then keeps (so a crossing is ruled out
/// on the evaluation too), and locates it on evaluations; event handlers, mode
/// refreshes and ticks read evaluated signals (HybridSystem::adopt_approximate). A
/// guard that the map leaves a rounding short of zero where the evaluation has it just
/// past is caught at the next step's end, at a time within rounding of this one's.

#include <vector>

#include "core/hybrid_system.hpp"

namespace pztsim {

class ModeMap {
 public:
  /// `scale`: the states' scales s_j; `time_scale`: τ_s.
  ModeMap(HybridSystem& system, const std::vector<double>& scale, double time_scale);

  /// A restart at (t₀, x₀): the system has just evaluated the diagram there.
  void begin(double t0, const double* x0);
  /// The system has just evaluated the diagram at the probe (t, x): (t₀, x₀ + h e_j)
  /// for j < n_x, or (t₀ + h, x₀) for j = n_x, h the probe's actual offset.
  void probe(int j, double t, const double* x, double h);
  /// After the probes: evaluates the test point and checks the signals' map; fits the
  /// guards' map now when none is quadratic.
  void finish();

  bool signals_mapped() const { return signals_ok_; }
  bool guards_mapped() const { return guards_ok_; }

  /// A step of the mode has ended: fits the quadratic guards at the step where they
  /// start to pay.
  void step_taken() {
    if (++steps_ == fit_at_) fit_quadratic();
  }

  /// At w (n_w values): writes the mapped signals into the system's vector and announces
  /// them (HybridSystem::adopt_approximate at x = x₀ + w, as the backend forms it), then
  /// the guards into g: mapped once fitted (masks applied), else the blocks' on the
  /// mapped signals.
  void guards(const double* w, double t, const double* x, double* g);

 private:
  /// The guards' coefficients from the probes made (with fit_quadratic()'s for the
  /// quadratic guards), checked at the test point.
  void fit();
  void fit_quadratic();
  /// Evaluates the diagram and its guards at (t₀ + w_t, x₀ + w_x) into g; w then holds
  /// the point's actual offsets (after the rounding of x₀ + w).
  void evaluate_at(std::vector<double>& w, std::vector<double>& g);
  void map_guards(const double* w, double* g) const;

  HybridSystem& sys_;
  const std::vector<double>& scale_;
  double time_scale_;
  int nx_, nw_, nq_, ns_, ng_;
  std::vector<int> degree_;  ///< per guard, as declared
  bool all_declared_ = true, any_quadratic_ = false;

  double t0_ = 0.0;
  std::vector<double> x0_, xq_;
  // Signals: the base values and S column by column (ns × nw), then the varying rows.
  std::vector<double> s0_, sx_;
  std::vector<int> rows_;              ///< the signals that vary (a row of S not zero)
  std::vector<double> row_c_, row_s_;  ///< per varying signal: s₀, and its row of S
  // Guards: at the base; at the probes +h_j (nw × ng) and their offsets; at −h_j and
  // the mixed probes (fit_quadratic); at the test point w_test_.
  std::vector<double> g0_, gp_, hp_, gm_, hm_, gmix_, w_test_, g_test_, wq_, gq_;
  std::vector<double> gc_, gb_, gq_coef_;  ///< per guard: g₀, b (ng × nw), q (ng × nq)
  std::vector<int> quadratic_;             ///< the guards with a q that is not zero
  bool signals_ok_ = false, guards_ok_ = false;
  long steps_ = 0, fit_at_ = -1;
};

}  // namespace pztsim
