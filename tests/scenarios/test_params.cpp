// Parameters by path (Monte Carlo) and the `pztsim list` description.

#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <string>

#include "scenario_test_util.hpp"
#include "scenarios/params.hpp"

namespace pztsim::scenario::testing {
namespace test_params {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

bool has(const std::vector<std::string>& v, const std::string& x) { return std::find(v.begin(), v.end(), x) != v.end(); }

std::string set_error(Scenario& s, const std::string& path, double v) {
  try {
    set_parameter(s, path, v);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "set " << path << " = " << v << " did not throw";
  return "";
}

TEST(Params, PathsOfTheExample) {
  const Scenario s = load_scenario(example_file("paper_table1.yaml"));
  const auto paths = parameter_paths(s);
  for (const char* p : {"plant.a1", "plant.u_bar", "controllers[0].omega", "controllers[0].zeta",
                        "controllers[0].design_model.b_tilde", "controllers[1].ki", "controllers[3].tt", "cases[7].step",
                        "duration", "sampling.rate", "solver.rtol", "solver.chatter.window", "output.grid",
                        "metrics.settle_band"})
    EXPECT_TRUE(has(paths, p)) << p;
  // Keys of branches not taken do not exist here.
  EXPECT_FALSE(has(paths, "plant.tau0"));
  EXPECT_FALSE(has(paths, "controllers[1].omega"));
  EXPECT_FALSE(has(paths, "controllers[0].hysteresis"));
  EXPECT_FALSE(has(paths, "controllers[2].rho_margin"));  // nsc only
  for (const auto& p : paths) EXPECT_NO_THROW(get_parameter(s, p)) << p;
}

TEST(Params, GetAndSetByPath) {
  Scenario s = load_scenario(example_file("paper_table1_plant1.yaml"));
  EXPECT_EQ(get_parameter(s, "plant.tau0"), 0.8e-3);
  EXPECT_DOUBLE_EQ(get_parameter(s, "controllers[0].omega"), 2 * std::numbers::pi * 300);
  EXPECT_EQ(get_parameter(s, "solver.max_steps"), 1e6);  // integers too
  set_parameter(s, "plant.tau0", 0.9e-3);
  EXPECT_EQ(s.plant.tau0, 0.9e-3);
  set_parameter(s, "controllers[0].omega", 2000.0);
  EXPECT_EQ(s.controllers[0].nsc.omega, 2000.0);
  set_parameter(s, "cases[2].step", 600e-9);
  EXPECT_EQ(s.cases[2].step, 600e-9);
  EXPECT_EQ(s.cases[2].name, "step_500nm");  // names are fixed at load time
  set_parameter(s, "solver.chatter.max_events", 5);
  EXPECT_EQ(s.solver.chatter.max_events, 5);

  const std::string tf = with(kMinimal, "  type: model35\n", "  type: state_space\n  A: [[0, 1], [-1, -2]]\n  B: [0, 1]\n  C: [1, 0]\n");
  Scenario ss = load_scenario_text(tf, "t.yaml");
  EXPECT_TRUE(has(parameter_paths(ss), "plant.A[1][0]"));
  set_parameter(ss, "plant.A[1][0]", -4.0);
  EXPECT_EQ((*ss.plant.A)(1, 0), -4.0);
}

TEST(Params, SetChecksTheSameRulesAndLeavesTheScenarioUnchanged) {
  Scenario s = load_scenario(example_file("paper_table1.yaml"));
  const std::string before = resolved_yaml(s);
  EXPECT_EQ(set_error(s, "plant.u_bar", -1.0), "plant.u_bar: error: plant.u_bar = -1 violates u_bar > 0");
  EXPECT_EQ(set_error(s, "controllers[0].zeta", 1.5),
            "controllers[0].zeta: error: controllers[0].zeta = 1.5 violates 0 < zeta <= 1");
  EXPECT_TRUE(contains(set_error(s, "controllers[0].omega", 2 * std::numbers::pi * 280),
                       "controllers[0].omega: error: controllers[0].zeta = 0.785 violates (40)"));
  EXPECT_EQ(set_error(s, "controllers[1].tf", 0.0),
            "controllers[1].tf: error: controllers[1].tf = 0 s violates tf > 0 when kd > 0 (kd = 7e-05 s)");
  EXPECT_EQ(set_error(s, "duration", 5e-6),
            "duration: error: output.grid = 1e-05 s violates grid <= duration (duration = 5e-06 s)");
  EXPECT_EQ(set_error(s, "solver.max_steps", 2.5), "solver.max_steps: error: solver.max_steps = 2.5: expected an integer");
  EXPECT_EQ(resolved_yaml(s), before);
}

TEST(Params, UnknownAndNonNumericPaths) {
  Scenario s = load_scenario(example_file("paper_table1.yaml"));
  EXPECT_EQ(set_error(s, "plant.u_bra", 1.0),
            "plant.u_bra: error: unknown parameter path 'plant.u_bra'; did you mean 'plant.u_bar'? (parameter_paths() "
            "lists the paths of this scenario)");
  EXPECT_EQ(set_error(s, "controllers[1].omega", 1.0).substr(0, 64),
            "controllers[1].omega: error: unknown parameter path 'controllers");
  EXPECT_EQ(set_error(s, "plant.type", 1.0), "plant.type: error: plant.type is a choice, not a number");
  EXPECT_EQ(set_error(s, "plant[", 1.0),
            "plant[: error: bad parameter path 'plant[': expected [INDEX] at position 7");
  EXPECT_THROW(get_parameter(s, "controllers[9].omega"), ScenarioError);
}

TEST(Params, ValidateAScenarioBuiltInCode) {
  Scenario s = load_scenario_text(kMinimal, "t.yaml");
  EXPECT_NO_THROW(validate(s, "code"));
  s.controllers[0].nsc.r = 0;
  try {
    validate(s, "code");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), "code: error: controllers[0].r = 0 violates r > 0");
  }
}

TEST(Params, DescribeListsEveryTypeWithUnitsDefaultsAndRules) {
  const std::string d = describe_parameters();
  for (const char* part : {"plant, type: model35", "plant, type: plant1", "plant, type: state_space",
                           "plant, type: transfer_function", "controllers[], type: nsc", "controllers[], type: lq",
                           "controllers[], type: pid", "controllers[], type: pid_aw", "0 < zeta <= 1",
                           "1884.96 rad/s (300 Hz)", "[only with switching: hysteresis]",
                           "[only with state_source: estimated]", "[only with anti_windup: back_calculation]",
                           "solver.chatter.policy", "cases[].step", "metrics.settle_band"})
    EXPECT_TRUE(contains(d, part));
  // Every row of a key sits in the same columns: the unit column of plant.tau0 and
  // of plant.u_bar start at the same offset.
  const auto col = [&](const std::string& key) {
    const auto line_start = d.find("  " + key + " ");
    const auto unit = d.find_first_not_of(' ', line_start + 2 + key.size());
    return unit - line_start;
  };
  EXPECT_EQ(col("plant.tau0"), col("plant.u_bar"));
}

}  // namespace
}  // namespace test_params
}  // namespace pztsim::scenario::testing
