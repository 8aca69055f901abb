#pragma once
/// \file
/// CVODE backend: BDF with Newton iteration and the SUNDIALS dense linear solver,
/// guards located by CVODE's root finder (CVodeRootInit, CVodeSetRootDirection,
/// CVodeGetRootInfo). Every handle is owned by an RAII member, every return code is
/// checked, and work counters are summed across restarts (CVodeReInit resets them).
/// Exceptions never cross the C boundary: the callbacks catch, store and return a
/// fatal status, and the error is rethrown after CVode returns.
///
/// A failure of the error test or of its cost (CV_TOO_MUCH_WORK, CV_ERR_FAILURE,
/// CV_CONV_FAILURE) names the state with the largest weighted local error
/// |e_i| w_i (CVodeGetEstLocalErrors, CVodeGetErrWeights), with its block, its value
/// and its atol; CV_TOO_MUCH_ACC names the state with the largest |y_i| w_i, whose
/// tolerance is the furthest below the rounding of its value.

#include <memory>

#include "core/hybrid_system.hpp"

namespace pztsim {

std::unique_ptr<Integrator> make_cvode_integrator(HybridSystem& system, const SolverOptions& options);

}  // namespace pztsim
