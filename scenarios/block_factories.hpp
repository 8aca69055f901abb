#pragma once
/// \file
/// Builds the closed loop of one run from a scenario: the one place that maps
/// scenario `type` names to blocks (one visible table per category, no static
/// self-registration).
///
/// Plants (plant.type): model35, plant1, state_space, transfer_function.
/// Controllers (controllers[i].type): nsc, lq, pid, pid_aw.

#include <string>
#include <vector>

#include "core/diagram.hpp"
#include "output/run_record.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

/// Where the signals a run records live in the context.
struct LoopLayout {
  SignalRef y, y_meas, r, u, clipped, plant_x;
  SignalRef level{-1, 0}, xe{-1, 0}, ctrl_clipped{-1, 0};
  int mode_fixed = -1;  ///< mode written for controllers without levels
  int switch_count = -1, last_switch_t = -1, last_switch_from = -1;  ///< indices in Context::d
  std::vector<std::string> x_names, x_units, xe_names, xe_units;
};

/// Adds the blocks of the loop to `dg`, connects and finalizes it. For nsc/lq the
/// design goes into rec.design.
LoopLayout build_loop(const Scenario& s, const ControllerSpec& c, const CaseSpec& k, Diagram& dg,
                      output::RunRecord& rec);

/// The registry tables, sorted, for listings and error messages.
const std::vector<std::string>& plant_types();
const std::vector<std::string>& controller_types();

}  // namespace pztsim::scenario
