#pragma once
/// \file
/// The block: pztsim's unit of modelling (after Drake's LeafSystem, without templates).
///
/// A block declares, in its constructor, everything the simulator needs to know:
/// - named continuous states, each with a unit and a typical magnitude that sets its
///   absolute tolerance (atol_i = solver.atol_scale × typical_i);
/// - discrete states: held values of sampled blocks and modes of hybrid blocks
///   (a saturation region, an NSC level), changed only by events and clock ticks;
/// - input and output ports (vectors of a fixed width, with units), and for each
///   input whether some output depends on it directly (direct feedthrough), which
///   the diagram uses to order evaluation and find algebraic loops;
/// - parameters with units (for listings and the HDF5 file);
/// - guard functions with a crossing direction, located by the solver's root finder;
/// - an optional sample period: the block then gets on_tick() at t_k = k·Ts.
///
/// Derivatives, outputs and guards are const functions of (t, x, d, u): they never
/// change anything, so rejected trial steps and finite-difference Jacobians cannot
/// corrupt a block. All mutable state lives in the simulator's Context.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace pztsim {

using ConstVec = std::span<const double>;
using MutVec = std::span<double>;

struct StateDecl {
  std::string name;
  std::string unit;
  double typical = 1.0;  ///< typical magnitude, sets the absolute tolerance
  double initial = 0.0;
};

struct DiscreteDecl {
  std::string name;
  std::string unit;
  double initial = 0.0;
};

struct PortDecl {
  std::string name;
  int width = 1;
  std::string unit;
};

struct ParamDecl {
  std::string name;
  double value = 0.0;
  std::string unit;
  std::string doc;
};

/// Crossing directions accepted by a guard, as CVodeSetRootDirection takes them.
enum class Direction : int { Falling = -1, Either = 0, Rising = 1 };

struct GuardDecl {
  std::string name;
  Direction direction = Direction::Either;
  /// The guard's degree as a polynomial in (t, x, u) jointly at fixed discrete state,
  /// between events: 0 (constant), 1 (affine: a saturation's edge, a time) or 2
  /// (quadratic: an ellipsoid's boundary); −1, the default, for any other function.
  /// The exact solver maps the guards of a diagram whose every guard declares its
  /// degree (core/mode_map.hpp) and checks the map at a test point; like
  /// Block::affine_between_events(), a wrong declaration gives wrong results.
  int degree = -1;
};

/// Read-only view of a block's input ports during an evaluation.
class Inputs {
 public:
  Inputs(const double* signals, const int* offsets, const int* widths, int count)
      : signals_(signals), offsets_(offsets), widths_(widths), count_(count) {}
  ConstVec operator[](int port) const { return {signals_ + offsets_[port], static_cast<std::size_t>(widths_[port])}; }
  double scalar(int port) const { return signals_[offsets_[port]]; }
  int size() const { return count_; }

 private:
  const double* signals_;
  const int* offsets_;
  const int* widths_;
  int count_;
};

/// What an event handler did. `vector_field_changed` asks the simulator to restart
/// the integrator (CVodeReInit); `state_reset` says the handler wrote new continuous
/// states (which also forces a restart).
struct EventEffect {
  bool vector_field_changed = false;
  bool state_reset = false;
  EventEffect& operator|=(const EventEffect& o) {
    vector_field_changed |= o.vector_field_changed;
    state_reset |= o.state_reset;
    return *this;
  }
};

class Block {
 public:
  explicit Block(std::string name) : name_(std::move(name)) {}
  virtual ~Block() = default;
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;

  const std::string& name() const { return name_; }
  /// Registry name of the block's kind ("state_space", "saturation", "nsc", ...).
  virtual std::string kind() const = 0;

  const std::vector<StateDecl>& states() const { return states_; }
  const std::vector<DiscreteDecl>& discrete_states() const { return discrete_; }
  const std::vector<PortDecl>& inputs() const { return inputs_; }
  const std::vector<PortDecl>& outputs() const { return outputs_; }
  const std::vector<ParamDecl>& parameters() const { return params_; }
  const std::vector<GuardDecl>& guards() const { return guards_; }
  /// Sample period in seconds, 0 for a continuous block.
  double sample_period() const { return sample_period_; }

  int input_index(const std::string& port) const;
  int output_index(const std::string& port) const;

  /// True when, at fixed discrete state, the block's outputs and derivatives are
  /// affine in (t, x, u) jointly: a linear system, a saturation in a fixed region, a
  /// controller in a fixed mode, a held sample. Guards may be any function. The
  /// exact solver (core/exact_integrator.hpp) takes only diagrams whose every block
  /// says so; the default is false.
  virtual bool affine_between_events() const { return false; }

  /// True when outputs() reads neither t nor x: the outputs are a function of the
  /// discrete state d and of the input ports for which outputs_read_input() is true
  /// only (a held sample, a sampled controller, a DAC, a saturation in its mode).
  /// Between two events d is fixed, so such a block's outputs change only when one
  /// of the inputs it reads does: the diagram's evaluate_live() skips it when none of
  /// them comes, directly or through other such blocks, from a block that does not
  /// say so (Diagram::live()). A block with continuous states cannot say so
  /// (finalize() throws). The default is false.
  virtual bool outputs_held_between_events() const { return false; }
  /// Whether outputs() reads input `port` (at all, whether or not directly:
  /// a block may read an input it does not declare direct feedthrough for, such as
  /// a sampled controller's error state of a held sample). Used only for blocks whose
  /// outputs are held between events; the default, true, is always safe.
  virtual bool outputs_read_input(int port) const {
    (void)port;
    return true;
  }

  /// True when output values depend on input `port` at the same instant.
  virtual bool direct_feedthrough(int port) const {
    (void)port;
    return true;
  }

  /// Outputs y (all ports concatenated in declaration order).
  virtual void outputs(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const = 0;
  /// ẋ. Called only when the block has continuous states.
  virtual void derivatives(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const {
    (void)t, (void)x, (void)d, (void)u, (void)xdot;
  }
  /// Guard values g; a located zero crossing in the declared direction is an event.
  virtual void guard_values(double t, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const {
    (void)t, (void)x, (void)d, (void)u, (void)g;
  }
  /// Applies the located crossing of guard `guard` (direction +1 rising, -1 falling).
  virtual EventEffect on_guard(int guard, int direction, double t, MutVec x, MutVec d, const Inputs& u) const {
    (void)guard, (void)direction, (void)t, (void)x, (void)d, (void)u;
    return {};
  }
  /// Clock tick k at t = k·Ts (sampled blocks only).
  virtual EventEffect on_tick(std::int64_t k, double t, MutVec x, MutVec d, const Inputs& u) const {
    (void)k, (void)t, (void)x, (void)d, (void)u;
    return {};
  }
  /// Re-derives modes from the current values after any discontinuity (and at t = 0).
  /// A saturation re-selects its region here; an NSC level, which latches, does not.
  virtual EventEffect refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const {
    (void)t, (void)x, (void)d, (void)u;
    return {};
  }

 protected:
  int declare_state(StateDecl s);
  int declare_discrete(DiscreteDecl d);
  int declare_input(PortDecl p);
  int declare_output(PortDecl p);
  void declare_parameter(ParamDecl p);
  int declare_guard(GuardDecl g);
  void declare_sample_period(double ts);

 private:
  std::string name_;
  std::vector<StateDecl> states_;
  std::vector<DiscreteDecl> discrete_;
  std::vector<PortDecl> inputs_, outputs_;
  std::vector<ParamDecl> params_;
  std::vector<GuardDecl> guards_;
  double sample_period_ = 0.0;
};

}  // namespace pztsim
