#pragma once
/// \file
/// The hybrid simulator: continuous integration between events, with guard
/// crossings, clock ticks and output-grid samples handled in one loop.
///
/// Time base
/// - Output grid: t_j = j·Δt (j = 0, 1, ...) while t_j < t_end, plus t_end itself.
/// - Clocks: one per distinct sample period Ts; tick k fires at t_k = k·Ts, computed
///   from the integer k, never by accumulation. Tick 0 fires at t = 0.
/// - Two instants closer than 16 ulps of their magnitude are the same instant (a
///   grid point and a tick computed as j·Δt and k·Ts that agree to rounding).
///
/// Order of everything that happens at one instant t (documented, deterministic)
/// 1. located guard crossings: the "before" sample is recorded, then the handlers
///    run in block evaluation order (Diagram::order()), and within a block in
///    ascending guard index; outputs are re-evaluated after each handler;
/// 2. clock ticks of all clocks due at t, in block evaluation order, with outputs
///    re-evaluated after each block, so a sampled block downstream sees the new
///    value of a sampled block upstream in the same tick;
/// 3. refresh_modes() of every block, in evaluation order, with outputs
///    re-evaluated after each block; in 2 and 3 a re-evaluation after a block whose
///    x and d the handler left bitwise unchanged is skipped (outputs are pure
///    functions of t, x, d and the inputs: it would give the same signals);
/// 4. samples: an event gives an "after" sample at the same t; a tick is not
///    sampled on its own; a grid point gives one sample, taken after steps 1–3
///    (values are right-continuous), and none when an event pair was recorded at t.
/// The integrator is restarted (CVodeReInit, or a new Odeint step sequence) after
/// an instant at which some handler reported a changed vector field or a state
/// reset, and only then.
///
/// A guard that is exactly zero at a restart (an input sitting on a saturation
/// limit, say) and leaves zero in an accepted direction is invisible to the root
/// finders, which take a guard's sign from just after the start. At every restart
/// the simulator probes such guards at t + δ on the Euler predictor (δ = 10⁻⁶ of the
/// grid step); one that leaves zero in an accepted direction is applied as an event
/// at the restart instant (with its own before/after pair of samples). Each guard is
/// probed once per instant, so a handler that leaves it at zero cannot loop.
///
/// Chattering: more than `chatter_max_events` guard events within `chatter_window`
/// seconds is either an error naming the guard, the time and the state, or (policy
/// latch) the offending guard is disabled for the rest of the run — its block stays
/// in the mode it is in — and a warning is returned.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "core/diagram.hpp"
#include "core/enum_names.hpp"

namespace pztsim {

/// What to do with a guard that fires too often (see above).
enum class ChatterPolicy { Error, Latch };
/// Their names in scenario files (solver.chatter.policy).
inline constexpr EnumNames<ChatterPolicy, 2> kChatterPolicyNames{{ChatterPolicy::Error, ChatterPolicy::Latch},
                                                                 {"error", "latch"}};

/// The integrator between events.
enum class SolverMethod {
  cvode,   ///< SUNDIALS CVODE: BDF, Newton iteration, dense linear solver
  odeint,  ///< Boost.Odeint: Dormand–Prince 5(4) with dense output
  exact,   ///< matrix exponentials between events, for loops affine between events
};
/// Their names in scenario files (solver.type), run records and HDF5 attributes.
inline constexpr EnumNames<SolverMethod, 3> kSolverMethodNames{
    {SolverMethod::cvode, SolverMethod::odeint, SolverMethod::exact}, {"cvode", "odeint", "exact"}};
inline std::ostream& operator<<(std::ostream& os, SolverMethod m) { return os << kSolverMethodNames.name(m); }

/// Options of simulate(). validate() states the rules; simulate() checks them before
/// anything else, so a caller in C++ (without the scenario layer, whose schema has
/// rules of its own, e.g. rtol in [1e-14, 1e-2]) gets a message naming the option,
/// its value and the rule instead of a failure deep inside an integrator.
struct SolverOptions {
  SolverMethod method = SolverMethod::cvode;
  double rtol = 1e-9;            ///< > 0, finite
  double atol_scale = 1e-6;      ///< > 0, finite: atol_i = atol_scale × typical magnitude of state i
  double max_step = 0.0;         ///< s, >= 0, finite; 0 = no limit
  long max_steps = 1000000;      ///< >= 1, per output interval
  int chatter_max_events = 100;  ///< >= 1
  double chatter_window = 1e-6;  ///< s, > 0, finite
  ChatterPolicy chatter_policy = ChatterPolicy::Error;

  /// True when every option keeps its rule. Otherwise false, and *error (when not
  /// null) is set to "SolverOptions: parameter OPTION = VALUE violates RULE" for the first
  /// option, in the order of the members above, that breaks its rule.
  bool validate(std::string* error = nullptr) const;
};

struct SimulationStats {
  long steps = 0, rhs_evals = 0, jac_evals = 0, nonlinear_iters = 0, error_test_fails = 0, root_evals = 0, restarts = 0,
       guard_events = 0, clock_ticks = 0;
  /// The exact backend's guard checks on its mode maps (core/mode_map.hpp): with the
  /// signals mapped, and of those, with the guards mapped too.
  long mapped_signals = 0, mapped_guards = 0;
};

enum class SampleKind { Grid, EventBefore, EventAfter };

/// Receives samples and events as the run goes: a trace recorder, online metrics, or both.
class Observer {
 public:
  virtual ~Observer() = default;
  virtual void sample(const Diagram& diagram, const Context& ctx, SampleKind kind) = 0;
  /// Called for each located guard crossing, before its handler runs.
  virtual void guard_event(const Diagram& diagram, const Context& ctx, int block, int guard, int direction) {
    (void)diagram, (void)ctx, (void)block, (void)guard, (void)direction;
  }
};

struct SimulationResult {
  Context final_context;
  SimulationStats stats;
  std::vector<std::string> warnings;
};

/// Runs the diagram from `ctx` (normally diagram.make_context()) to t_end.
/// Throws SimulationError on options that fail SolverOptions::validate() (reason
/// internal, the message that validate() gives), on solver failure or chattering
/// (policy error), and Interrupted (core/interrupt.hpp) at the start of a step of
/// its loop once SIGINT or SIGTERM has arrived (when the program installed the
/// handlers).
SimulationResult simulate(const Diagram& diagram, Context ctx, double t_end, double grid_dt,
                          const SolverOptions& options, Observer* observer = nullptr);

/// Two times are the same instant when they differ by at most 16 ulps of their magnitude.
/// (Inline: the integrators ask it at every step.)
/// (Equal times, the common case, answer first; an infinite time is the same instant
/// only as itself, and a NaN as none: m is then not finite, or the difference NaN.)
inline bool same_instant(double a, double b) {
  if (a == b) return true;
  const double m = std::max(std::abs(a), std::abs(b));
  return m <= std::numeric_limits<double>::max() &&
         std::abs(a - b) <= 16.0 * std::numeric_limits<double>::epsilon() * m;
}

}  // namespace pztsim
