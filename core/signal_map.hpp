#pragma once
/// \file
/// The exact backend's map of the signals over one mode (core/exact_integrator.hpp).
/// Internal to core/.
///
/// Between two events every block of an exact-solver diagram is affine in (t, x, u)
/// (Block::affine_between_events), so every signal is affine in
///
///   w = [x − x₀; t − t₀]      ((t₀, x₀) the mode's restart point, n_w = n_x + 1),
///   s(w) = s₀ + S w.
///
/// S is read from the restart's own probes, x₀ + s_j e_j and t₀ + τ_s (s_j the state's
/// scale), which the backend makes for its matrix M anyway, as differences over the
/// probes' actual offsets h_j (the rounded x₀ + s_j, minus x₀):
///
///   S e_j = (s(x₀ + h_j e_j) − s₀) / h_j.
///
/// A step's guard check then costs the map's product for the signals that vary and the
/// blocks' guards on them, instead of an evaluation of the diagram (the three virtual
/// calls of the paper's loop, their spans, and the NaN fill and check of their outputs).
/// A signal whose row of S is zero keeps its value bit for bit; a state passed through
/// (a row e_j of S, s₀ = x₀_j) comes out bitwise as the backend's x₀ + w.
///
/// The map is checked at a test point of the mode, w_j = (0.29 + 0.13 j) s_j,
/// w_t = 0.37 τ_s, against an evaluation there: every varying signal within 1e-9 of
/// the sum of its terms' magnitudes and its evaluated value's, every other bitwise.
/// A map that fails (a NaN, a signal that is not affine) is not used in the mode: its
/// steps evaluate the diagram.
///
/// The map agrees with an evaluation to rounding, not bit for bit, so decisions are
/// left to evaluations: the backend confirms on an evaluation every crossing that the
/// guards on the mapped signals show, and locates it on evaluations; event handlers,
/// mode refreshes and ticks read evaluated signals (HybridSystem::adopt_approximate).

#include <vector>

#include "core/hybrid_system.hpp"

namespace pztsim {

class SignalMap {
 public:
  /// `scale`: the states' scales s_j; `time_scale`: τ_s.
  SignalMap(HybridSystem& system, const std::vector<double>& scale, double time_scale);

  /// A restart at (t₀, x₀): the system has just evaluated the diagram there.
  void begin(double t0, const double* x0);
  /// The system has just evaluated the diagram at the probe (t₀, x₀ + h e_j) for
  /// j < n_x, or (t₀ + h, x₀) for j = n_x, h the probe's actual offset.
  void probe(int j, double h);
  /// After the probes: evaluates the test point and checks the map.
  void finish();

  bool usable() const { return ok_; }

  /// At w (n_w values): writes the mapped signals into the system's vector and
  /// announces them (HybridSystem::adopt_approximate at x = x₀ + w, as the backend
  /// forms it), then the blocks' guards on them into g.
  void guards(const double* w, double t, const double* x, double* g);

 private:
  HybridSystem& sys_;
  const std::vector<double>& scale_;
  double time_scale_;
  int nx_, nw_, ns_;
  double t0_ = 0.0;
  std::vector<double> x0_, xq_, w_test_;
  std::vector<double> s0_, sx_;        ///< the base signals; S column by column (ns × nw)
  std::vector<int> rows_;              ///< the signals that vary (a row of S not zero)
  std::vector<double> row_c_, row_s_;  ///< per varying signal: s₀, and its row of S
  bool ok_ = false;
};

}  // namespace pztsim
