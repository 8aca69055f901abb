#pragma once
/// \file
/// What the program's commands and the Python module (python/module.cpp) share, so
/// that `pztsim.run` and `pztsim.design` do what `pztsim run` and `pztsim design` do.
///
/// with_bound: the scenario that `pztsim run` runs, its comparison.bound run added.
///
/// scenario_warnings: the warnings `pztsim validate` prints (cli/cmd_design.cpp).
///
/// design_report: the report of `pztsim design` (cli/cmd_design.cpp) for a loaded
/// scenario.
/// With `json`, `out` receives one JSON object (a line):
///   {"designs": [...], "rival_designs": [...], "controllers": [...]}
/// the NSC/LQ design of every nsc/lq controller for every case, the designs of every
/// mpc/ptos/cnf controller per case, and the design model (and observer) of every
/// nsc/lq controller, numbers in SI; without, the same as text. A design that fails
/// is left out and its error, naming the controller and the case, goes to `err` as
///   SCENARIO_FILE: error: design of controller 'NAME' for case 'CASE' failed: WHY

#include <ostream>
#include <string>
#include <vector>

#include "scenarios/scenario.hpp"

namespace pztsim::cli {

/// The scenario with the bound's run added (comparison.bound): a time_optimal
/// controller named "bound" (or "time_optimal_bound" when a controller is named so).
inline scenario::Scenario with_bound(scenario::Scenario s) {
  if (!s.bound) return s;
  scenario::ControllerSpec c;
  c.name = "bound";
  for (const auto& other : s.controllers)
    if (other.name == c.name) c.name = "time_optimal_bound";
  c.type = "time_optimal";
  s.controllers.push_back(c);
  return s;
}

/// A warning about a scenario that loads: `text` for controller `controller` on case
/// `case_name`, the first run it concerns.
struct ScenarioWarning {
  std::string controller, case_name, text;
};

/// The warnings each run would store (scenarios/runner.hpp: plausibility_warnings, and
/// the design checks that checks: warn relaxes, as "design: NAME: DETAIL"), each
/// distinct text once, in the order of the controllers, then of the cases. Each design
/// is made (memoised, as for the runs).
std::vector<ScenarioWarning> scenario_warnings(const scenario::Scenario& s);

/// Writes the report; returns kExitOk (0), or kExitRunFailed (1) when a design failed.
int design_report(const scenario::Scenario& s, bool json, std::ostream& out, std::ostream& err);

}  // namespace pztsim::cli
