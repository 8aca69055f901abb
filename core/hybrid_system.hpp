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
  HybridSystem(const Diagram& diagram, const std::vector<double>& discrete);

  /// ODE size: the number of continuous states, or 1 (a dummy state with ẋ = 0)
  /// for a diagram without any, since the integrators need at least one.
  int size() const { return n_; }
  int num_guards() const { return diagram_.num_guards(); }
  const Diagram& diagram() const { return diagram_; }

  void rhs(double t, const double* x, double* xdot);
  void guards(double t, const double* x, double* g);
  /// CVodeSetRootDirection-style directions for every guard.
  std::vector<int> directions() const;
  /// Absolute tolerances: atol_scale × typical magnitude.
  std::vector<double> abs_tolerances(double atol_scale) const;

  /// Copies the diagram's signals into `signals` when the last evaluation was at
  /// bitwise this t, x and the current discrete state, and returns true; else false
  /// (nothing copied). The simulator's samples at the end of a step then reuse the
  /// evaluation its guard check made there.
  bool cached_signals(double t, const double* x, double* signals) const;

  /// While a DiscreteFrozen scope is open the caller promises that the discrete state
  /// does not change (an integrator's advance(), where only the blocks' const
  /// functions run): evaluate_outputs() then compares it with that of the cached
  /// evaluation only until one evaluation has succeeded, not at every stage.
  class DiscreteFrozen {
   public:
    explicit DiscreteFrozen(HybridSystem& s) : s_(s) {
      s_.frozen_ = true;
      s_.d_known_same_ = false;
    }
    ~DiscreteFrozen() {
      s_.frozen_ = false;
      s_.d_known_same_ = false;
    }
    DiscreteFrozen(const DiscreteFrozen&) = delete;
    DiscreteFrozen& operator=(const DiscreteFrozen&) = delete;

   private:
    HybridSystem& s_;
  };

  /// A masked (latched) guard reads +1 and never crosses.
  void mask_guard(int global_guard) {
    mask_[global_guard] = 1;
    any_masked_ = true;
  }
  bool masked(int global_guard) const { return mask_[global_guard] != 0; }

 private:
  /// Evaluates the diagram's outputs at (t, x, d_) into signals_, unless they were
  /// evaluated last at bitwise the same t, x and d (block outputs are pure functions
  /// of them): an explicit Runge–Kutta step ends with the derivative at its end point,
  /// and the guards are then checked at that same point. At the same d but another
  /// t or x only the diagram's live blocks are recomputed (Diagram::evaluate_live):
  /// the held ones (a DAC, a sampled controller) keep their outputs between events.
  void evaluate_outputs(double t, const double* x);
  bool cache_matches(double t, const double* x) const;
  /// The discrete state is bitwise that of the last evaluation.
  bool same_discrete() const;

  const Diagram& diagram_;
  const std::vector<double>& d_;
  std::vector<double> signals_;
  std::vector<char> mask_;
  bool any_masked_ = false;
  int n_;
  bool cached_ = false;
  bool frozen_ = false;        ///< a DiscreteFrozen scope is open
  bool d_known_same_ = false;  ///< frozen_, and cached_d_ is bitwise d_ (checked or assigned in the scope)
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
