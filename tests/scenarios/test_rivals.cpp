// The rivals of the NSC (mpc, ptos, cnf) in scenarios: the shoot-out settles every
// step on model (35), the MPC keeps its command within the bound it was given
// (its QP's constraint, checked on the loop's recorded command), and the sampled
// and observer-fed variants build and settle.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "scenario_test_util.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario::testing {
namespace test_rivals {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

TEST(Rivals, ShootoutSettlesEveryStepWithEveryController) {
  const Scenario s = load_scenario(example_file("shootout.yaml"));
  const auto runs = run_all(s);
  ASSERT_EQ(runs.size(), s.controllers.size() * s.cases.size());
  int rivals = 0;
  for (const auto& r : runs) {
    SCOPED_TRACE(r.controller + " " + r.case_name);
    EXPECT_EQ(r.status, "ok") << r.message;
    EXPECT_TRUE(r.metrics.settled);
    if (r.controller_type == "mpc" || r.controller_type == "ptos" || r.controller_type == "cnf") ++rivals;
    // The MPC's QP bounds its own command: the clip never acts on it.
    if (r.controller_type == "mpc") {
      EXPECT_LE(r.metrics.peak_abs_command, s.plant.u_bar * (1 + 1e-12));
    }
  }
  EXPECT_EQ(rivals, 3 * static_cast<int>(s.cases.size()));
}

TEST(Rivals, SampledAndEstimatedStateVariantsSettle) {
  // PTOS and CNF sampled at 20 kHz on the estimated state, MPC on a Kalman observer.
  const std::string text =
      "name: t\nplant:\n  type: model35\n  u_bar: 12.5 um\n"
      "controllers:\n"
      "  - {name: ptos, type: ptos, timing: sampled, state_source: estimated}\n"
      "  - {name: cnf, type: cnf, timing: sampled, state_source: estimated}\n"
      "  - {name: mpc, type: mpc, state_source: observer, observer: {measurement_noise: 1 nm}}\n"
      "cases:\n  - 5 um\n";
  const Scenario s = load_scenario_text(text, "t.yaml");
  for (const auto& r : run_all(s)) {
    SCOPED_TRACE(r.controller);
    EXPECT_EQ(r.status, "ok") << r.message;
    EXPECT_TRUE(r.metrics.settled);
    EXPECT_LT(r.metrics.settling_time_s, 6e-3);
  }
}

}  // namespace
}  // namespace test_rivals
}  // namespace pztsim::scenario::testing
