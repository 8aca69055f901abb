#include "scenarios/preflight.hpp"

#include <atomic>

#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/exact_integrator.hpp"
#include "core/parallel.hpp"
#include "output/run_record.hpp"
#include "scenarios/block_factories.hpp"

namespace pztsim::scenario {

std::string controller_path(std::size_t i) { return "controllers[" + std::to_string(i) + "]"; }
std::string case_path(std::size_t k) { return "cases[" + std::to_string(k) + "]"; }

namespace {

/// The key a design input of nsc::design stands for (DesignError::parameter()).
std::string design_key(const std::string& parameter, std::size_t ci, std::size_t ki, const CaseSpec& k) {
  // A case beyond a step is designed for its largest |r| or stair jump: its levels or
  // amplitude are to blame.
  if (parameter == "step")
    return case_path(ki) + (k.type == "step" ? ".step" : k.type == "staircase" ? ".levels" : ".amplitude");
  if (parameter == "u_bar") return "plant.u_bar";
  if (parameter == "sample_period") return "sampling.rate";
  // The design model's coefficients (ptos, cnf: the companion form's a1, a2, b_tilde).
  if (parameter == "a1" || parameter == "a2" || parameter == "b_tilde")
    return controller_path(ci) + ".design_model." + parameter;
  if (parameter.empty()) return controller_path(ci);
  return controller_path(ci) + "." + parameter;
}

}  // namespace

namespace {
std::atomic<unsigned> check_threads{0};
}  // namespace

void set_check_threads(unsigned threads) { check_threads = threads; }

void check_buildable(const Scenario& s) {
  // The loops are independent; on several threads the error reported is still that of
  // the first run in order that cannot be built (core/parallel.hpp).
  const std::size_t nk = s.cases.size();
  parallel_for(s.controllers.size() * nk, check_threads.load(), [&](std::size_t i) {
    const std::size_t ci = i / nk, ki = i % nk;
    const ControllerSpec& c = s.controllers[ci];
    const CaseSpec& k = s.cases[ki];
    const std::string run = "controller '" + c.name + "' on case '" + k.name + "'";
    try {
      Diagram dg;
      output::RunRecord rec;
      build_loop(s, c, k, dg, rec);
      if (s.solver.type == SolverMethod::exact) {
        if (const int b = first_non_affine_block(dg); b >= 0)
          throw ConfigIssue("solver.type", "solver.type = exact, but block '" + dg.block(b).name() + "' (" +
                                               dg.block(b).kind() + ") of " + run +
                                               " is not affine between events: the exact solver takes loops of "
                                               "linear blocks, saturations and switching controllers only "
                                               "(docs/performance.md); use cvode or odeint");
      }
    } catch (const ConfigIssue&) {
      throw;
    } catch (const DesignError& e) {
      const std::string key = design_key(e.parameter(), ci, ki, k);
      throw ConfigIssue(key, key + ": the design of " + run + " fails: " + e.what());
    } catch (const std::exception& e) {
      const std::string key = controller_path(ci);
      throw ConfigIssue(key, key + ": the loop of " + run + " cannot be built: " + e.what());
    }
  });
}

}  // namespace pztsim::scenario
