#pragma once
/// \file
/// Boost.Odeint backend: a Dormand–Prince 5(4) stepper with dense output
/// (runge_kutta_dopri5 through make_dense_output). Guards are checked at the end of
/// every step (clipped to the stop time) and a crossing is located on the step's
/// dense output by the Illinois method to a few ulps of t. Tolerances act on the
/// states scaled by their typical magnitudes, so one scalar atol = atol_scale gives
/// each state the absolute tolerance the CVODE backend gives it. A step may run past
/// the stop time (a clock tick): the state at the tick comes from the dense output,
/// and the simulator restarts the stepper there when the tick changes the field.
/// Its purpose is an independent cross-check of the CVODE backend.
///
/// A failure (more than max_steps steps in an output interval, no step size that
/// meets the tolerances) names the state with the largest weighted error estimate
/// of a step of the current size from the current state, with its block, its value
/// and its atol, as the CVODE backend does.

#include <memory>

#include "core/hybrid_system.hpp"

namespace pztsim {

std::unique_ptr<Integrator> make_odeint_integrator(HybridSystem& system, const SolverOptions& options);

}  // namespace pztsim
