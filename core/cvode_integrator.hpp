#pragma once
/// \file
/// CVODE backend: BDF with Newton iteration and the SUNDIALS dense linear solver,
/// guards located by CVODE's root finder (CVodeRootInit, CVodeSetRootDirection,
/// CVodeGetRootInfo). Every handle is owned by an RAII member, every return code is
/// checked, and work counters are summed across restarts (CVodeReInit resets them).
/// Exceptions never cross the C boundary: the callbacks catch, store and return a
/// fatal status, and the error is rethrown after CVode returns.

#include <memory>

#include "core/hybrid_system.hpp"

namespace pztsim {

std::unique_ptr<Integrator> make_cvode_integrator(HybridSystem& system, const SolverOptions& options);

}  // namespace pztsim
