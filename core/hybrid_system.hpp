#pragma once
/// \file
/// The continuous part of a diagram as an ODE with root functions, at fixed discrete
/// state: what an integrator backend sees between two events. Internal to core/.

#include <vector>

#include "core/diagram.hpp"
#include "core/simulator.hpp"

namespace pztsim {

class HybridSystem {
 public:
  /// `signals` is the simulator's own signal vector (Context::signals): the system
  /// evaluates into it, so that a sample at the end of a step reads the evaluation of
  /// the step's guard check where it lies, without a copy. Both sides keep the cache
  /// key right: the system sets it after each of its evaluations, the simulator after
  /// each of its own (adopt()), and an evaluation interrupted by an exception leaves
  /// it unset.
  HybridSystem(const Diagram& diagram, const std::vector<double>& discrete, std::vector<double>& signals);

  /// ODE size: the number of continuous states, or 1 (a dummy state with ẋ = 0)
  /// for a diagram without any, since the integrators need at least one.
  int size() const { return n_; }
  int num_guards() const { return diagram_.num_guards(); }
  const Diagram& diagram() const { return diagram_; }

  void rhs(double t, const double* x, double* xdot);
  void guards(double t, const double* x, double* g);
  /// The guards on the signal vector as it stands, which the caller has just filled
  /// for (t, x) and announced with adopt_approximate(): no evaluation of the diagram.
  void guards_of_signals(double t, const double* x, double* g);
  /// CVodeSetRootDirection-style directions for every guard.
  std::vector<int> directions() const;
  /// Absolute tolerances: atol_scale × typical magnitude.
  std::vector<double> abs_tolerances(double atol_scale) const;

  /// Whether the signal vector holds a complete evaluation at bitwise this t, x and
  /// the current discrete state. The simulator's samples at the end of a step then
  /// reuse the evaluation its guard check made there.
  /// With `approximate_ok`, signals that an integrator computed from an affine map of
  /// (t, x) (adopt_approximate) count as well: the simulator's grid samples take them.
  bool holds_signals_at(double t, const double* x, bool approximate_ok = false) {
    return (approximate_ok || !approximate_) && cache_matches(t, x);
  }
  /// The caller is about to write the signal vector itself.
  void invalidate() { cached_ = false; }
  /// The caller has just written a complete evaluation at (t, x) and the current
  /// discrete state into the signal vector.
  void adopt(double t, const double* x);
  /// The caller has just written, at (t, x) and the current discrete state, the signals
  /// of an affine map fitted to the diagram over the current mode (the exact backend):
  /// equal to an evaluation to rounding, not bit for bit. They serve the caller's own
  /// guards (guards_of_signals) and the grid samples; every other reader of the signals
  /// at (t, x) evaluates the diagram.
  void adopt_approximate(double t, const double* x);
  /// The signal vector, for adopt_approximate()'s caller to write.
  double* signal_data() { return signals_.data(); }
  const std::vector<double>& signals() const { return signals_; }

  /// The simulator hands the blocks' event handlers their discrete state to write:
  /// it says so here each time, and until the next evaluation compares d with that of
  /// the cached one, bit for bit. Between two such calls d is known to be unchanged
  /// and is not compared again (at every step of the exact solver, every stage of an
  /// explicit Runge–Kutta method).
  void discrete_may_change() { d_verified_ = false; }

  /// A masked (latched) guard reads +1 and never crosses.
  void mask_guard(int global_guard) {
    mask_[global_guard] = 1;
    any_masked_ = true;
  }
  bool masked(int global_guard) const { return mask_[global_guard] != 0; }
  bool any_masked() const { return any_masked_; }

 private:
  /// Evaluates the diagram's outputs at (t, x, d_) into signals_, unless they were
  /// evaluated last at bitwise the same t, x and d (block outputs are pure functions
  /// of them): an explicit Runge–Kutta step ends with the derivative at its end point,
  /// and the guards are then checked at that same point. At the same d but another
  /// t or x only the diagram's live blocks are recomputed (Diagram::evaluate_live):
  /// the held ones (a DAC, a sampled controller) keep their outputs between events.
  void evaluate_outputs(double t, const double* x);
  bool cache_matches(double t, const double* x);
  /// The discrete state is bitwise that of the last evaluation.
  bool same_discrete();

  const Diagram& diagram_;
  const std::vector<double>& d_;
  std::vector<double>& signals_;  ///< the simulator's Context::signals
  std::vector<char> mask_;
  bool any_masked_ = false;
  int n_;
  bool cached_ = false;
  bool approximate_ = false;  ///< the cached signals came from adopt_approximate()
  bool d_verified_ = false;   ///< cached_d_ is bitwise d_: compared or assigned since the last discrete_may_change()
  double cached_t_ = 0.0;
  std::vector<double> cached_x_, cached_d_;
};

/// A continuous integrator that can be advanced to a target time without passing a
/// stop time, and reports located guard crossings.
class Integrator {
 public:
  virtual ~Integrator() = default;
  struct Outcome {
    double t = 0.0;
    bool root = false;
  };
  /// (Re)starts at (t, x): after construction and after every vector-field change.
  virtual void restart(double t, const double* x) = 0;
  /// Advances towards `target` (≤ `stop`); x receives the state at the returned time.
  /// On a root, roots[i] is +1/−1 for guards that crossed rising/falling, else 0.
  virtual Outcome advance(double target, double stop, double* x, int* roots) = 0;
  /// Adds the work counters not yet reported to `stats`.
  virtual void collect_stats(SimulationStats& stats) = 0;
};

}  // namespace pztsim
