// The registries of plant and controller types (scenarios/registry.hpp): a
// controller type added at run time, through the registry alone, is a full citizen
// of the scenario format — it loads, validates, runs, writes and lists — and the
// tables stay sorted and refuse duplicates.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/block.hpp"
#include "models/state_space.hpp"
#include "scenario_test_util.hpp"
#include "scenarios/params.hpp"
#include "scenarios/registry.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario::testing {
namespace test_registry {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

/// u = kp (r - y): a pure proportional controller, written here and nowhere else.
class ErrorGain : public Block {
 public:
  ErrorGain(std::string name, double kp) : Block(std::move(name)), kp_(kp) {
    declare_input({"r", 1, "m"});
    declare_input({"y", 1, "m"});
    declare_output({"u", 1, "m"});
    declare_parameter({"kp", kp, "1", "proportional gain"});
  }
  std::string kind() const override { return "test_error_gain"; }
  void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override {
    y[0] = kp_ * (u.scalar(0) - u.scalar(1));
  }

 private:
  double kp_;
};

/// The parameters of the type: its own struct, not a field of ControllerSpec.
struct GainParams {
  double kp = 1.0;
};

ControllerType gain_type() {
  ControllerType t;
  t.name = "pgain";
  t.summary = "pgain (u = kp e)";
  t.schema = [](KeyVisitor& v, ControllerSpec& c) {
    GainParams& p = c.params.use<GainParams>();
    v.number("kp", p.kp, Unit::Dimensionless, Constraint::positive(), "proportional gain (m/m)", Need::required);
  };
  t.build = [](ControllerLoop& loop) {
    const GainParams* p = loop.controller().params.find<GainParams>();
    ASSERT_NE(p, nullptr);
    Diagram& dg = loop.diagram();
    loop.add_step_reference();
    dg.add(std::make_shared<ErrorGain>("controller", p->kp));
    loop.add_saturation();
    const PlantPorts& plant = loop.plant();
    dg.connect("ref", "r", "controller", "r");
    dg.connect(plant.meas_block, plant.meas_port, "controller", "y");
    dg.connect("controller", "u", "sat", "u");
    loop.close_loop();
  };
  return t;
}

/// The type is registered for one test and removed after it.
class Registry : public ::testing::Test {
 protected:
  void SetUp() override { add_controller_type(gain_type()); }
  void TearDown() override { remove_controller_type("pgain"); }
};

// First-order plant P(s) = 1 / (tau s + 1), tau = 1 ms, under u = kp (r - y):
//   tau y' = -y + kp (r - y)  =>  y(t) = r kp/(1 + kp) (1 - exp(-(1 + kp) t / tau)).
const std::string kGainScenario =
    "name: gain\n"                 // line 1
    "plant:\n"                     // line 2
    "  type: transfer_function\n"  // line 3
    "  num: [1]\n"                 // line 4
    "  den: [1e-3, 1]\n"           // line 5
    "controllers:\n"               // line 6
    "  - name: p\n"                // line 7
    "    type: pgain\n"            // line 8
    "    kp: 4\n"                  // line 9
    "cases:\n"                     // line 10
    "  - 100 nm\n"                 // line 11
    "duration: 3 ms\n"             // line 12
    "output:\n"                    // line 13
    "  grid: 20 us\n";             // line 14

TEST_F(Registry, AnAddedControllerTypeRunsAndMatchesTheClosedFormResponse) {
  const Scenario s = load_scenario_text(kGainScenario, "t.yaml");
  ASSERT_EQ(s.controllers.size(), 1u);
  ASSERT_NE(s.controllers[0].params.find<GainParams>(), nullptr);
  EXPECT_EQ(s.controllers[0].params.find<GainParams>()->kp, 4.0);
  validate(s, "code");

  const output::RunRecord r = run_one(s, s.controllers[0], s.cases[0]);
  ASSERT_EQ(r.status, "ok") << r.message;
  EXPECT_EQ(r.controller_type, "pgain");
  const double tau = 1e-3, kp = 4, step = 100e-9;
  const auto& tr = r.trace;
  ASSERT_GT(tr.t.size(), 100u);
  double worst = 0;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const double exact = step * kp / (1 + kp) * (1 - std::exp(-(1 + kp) * tr.t[i] / tau));
    worst = std::max(worst, std::abs(tr.y[i] - exact));
    EXPECT_NEAR(tr.u[i], kp * (step - tr.y[i]), 1e-12 * step) << "t = " << tr.t[i];
  }
  EXPECT_LT(worst, 1e-6 * step);
  std::cout << "[ Registry ] pgain on 1/(tau s + 1): max |y - closed form| = " << worst / step << " of the step over "
            << tr.t.size() << " samples\n";
  EXPECT_NEAR(tr.y.back(), step * kp / (1 + kp), 1e-6 * step);  // settled, with the proportional offset
}

TEST_F(Registry, BadAndMissingValuesOfAnAddedKeyAreErrorsAtTheirPosition) {
  EXPECT_EQ(error_of(with(kGainScenario, "    kp: 4\n", "    kp: -2\n")),
            "t.yaml:9:9: error: controllers[0].kp = -2 violates kp > 0");
  EXPECT_EQ(error_of(with(kGainScenario, "    kp: 4\n", "")),
            "t.yaml:7:5: error: missing required key 'controllers[0].kp'");
  // A key the type does not declare is an unknown key, with the valid ones listed.
  EXPECT_EQ(error_of(with(kGainScenario, "    kp: 4\n", "    kp: 4\n    ki: 1\n")),
            "t.yaml:10:5: error: unknown key 'ki' in controllers[0] (type pgain); valid keys here: name, type, kp");
}

TEST_F(Registry, TheAddedTypeIsListedAfterTheBuiltInOnesInMessagesAndSortedInTables) {
  EXPECT_EQ(error_of(with(kMinimal, "    type: nsc\n", "    type: hinf\n")),
            "t.yaml:6:11: error: controllers[0].type = hinf is not a known type; valid: nsc, lq, pid, pid_aw, "
            "open_loop, mpc, ptos, cnf, time_optimal, pgain");
  const auto names = controller_types();
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  EXPECT_EQ(names, (std::vector<std::string>{"cnf", "lq", "mpc", "nsc", "open_loop", "pgain", "pid", "pid_aw", "ptos",
                                             "time_optimal"}));
  const auto& table = controller_type_table();
  EXPECT_TRUE(std::is_sorted(table.begin(), table.end(),
                             [](const ControllerType& a, const ControllerType& b) { return a.name < b.name; }));
  // pztsim list: a group of its own, with its key.
  const std::string listing = describe_parameters();
  EXPECT_TRUE(contains(listing, "controllers[], type: pgain\n"));
  EXPECT_TRUE(contains(listing, "controllers[].kp"));
  EXPECT_TRUE(contains(listing, "pgain (u = kp e)"));
}

TEST_F(Registry, TheAddedKeysTakePartInPathsSetWriteAndEquivalence) {
  Scenario s = load_scenario_text(kGainScenario, "t.yaml");
  const auto paths = parameter_paths(s);
  EXPECT_NE(std::find(paths.begin(), paths.end(), "controllers[0].kp"), paths.end());
  EXPECT_EQ(get_parameter(s, "controllers[0].kp"), 4.0);
  set_parameter(s, "controllers[0].kp", 2.5);
  EXPECT_EQ(s.controllers[0].params.find<GainParams>()->kp, 2.5);
  EXPECT_THROW(set_parameter(s, "controllers[0].kp", -1.0), ScenarioError);
  EXPECT_EQ(s.controllers[0].params.find<GainParams>()->kp, 2.5);  // unchanged

  const std::string yaml = resolved_yaml(s);
  EXPECT_TRUE(contains(yaml, "kp: 2.5"));
  const Scenario back = load_scenario_text(yaml, "resolved.yaml");
  EXPECT_TRUE(equivalent(s, back));
  const Scenario original = load_scenario_text(kGainScenario, "t.yaml");
  EXPECT_FALSE(equivalent(s, original));  // kp differs: the held parameters are compared
  const Scenario via_set = load_scenario_text(kGainScenario, "t.yaml", {"controllers[0].kp=2.5"});
  EXPECT_TRUE(equivalent(s, via_set));
}

/// A plant type added at run time: P(s) = k / (tau s + 1), its own keys tau and k.
struct LagParams {
  double tau = 1e-3;
  double k = 1.0;
};

PlantType lag_type() {
  PlantType t;
  t.name = "first_order";
  t.schema = [](KeyVisitor& v, PlantSpec& p) {
    LagParams& q = p.params.use<LagParams>();
    v.number("tau", q.tau, Unit::Time, Constraint::positive(), "time constant");
    v.number("k", q.k, Unit::Dimensionless, Constraint::not_zero(), "DC gain");
  };
  t.build = [](const PlantBuild& b, Diagram& dg) {
    const LagParams* q = b.scenario.plant.params.find<LagParams>();
    if (q == nullptr) throw std::logic_error("first_order plant without its parameters");
    // x' = -x/tau + (k/tau) u, y = x.
    Eigen::MatrixXd A(1, 1), B(1, 1), C(1, 1), D = Eigen::MatrixXd::Zero(1, 1);
    A << -1.0 / q->tau;
    B << q->k / q->tau;
    C << 1.0;
    dg.add(std::make_shared<StateSpace>("plant", A, B, C, D));
    PlantPorts ports;
    ports.order = 1;
    ports.names = {"x1"};
    ports.units = {"m"};
    return ports;
  };
  return t;
}

TEST(RegistryPlants, AnAddedPlantTypeRunsUnderABuiltInControllerAndMatchesTheClosedForm) {
  add_plant_type(lag_type());
  const std::string text =
      "name: lag\n"
      "plant:\n"
      "  type: first_order\n"
      "  tau: 2 ms\n"
      "  k: 0.5\n"
      "controllers:\n"
      "  - name: p\n"
      "    type: pid\n"
      "    kp: 6\n"
      "cases:\n"
      "  - 200 nm\n"
      "duration: 4 ms\n";
  const Scenario s = load_scenario_text(text, "t.yaml");
  const output::RunRecord r = run_one(s, s.controllers[0], s.cases[0]);
  EXPECT_EQ(r.status, "ok") << r.message;
  // tau y' = -y + k kp (r - y)  =>  y = r k kp/(1 + k kp) (1 - exp(-(1 + k kp) t / tau)).
  const double tau = 2e-3, k = 0.5, kp = 6, step = 200e-9, g = k * kp;
  double worst = 0;
  for (std::size_t i = 0; i < r.trace.t.size(); ++i)
    worst =
        std::max(worst, std::abs(r.trace.y[i] - step * g / (1 + g) * (1 - std::exp(-(1 + g) * r.trace.t[i] / tau))));
  EXPECT_GT(r.trace.t.size(), 100u);
  EXPECT_LT(worst, 1e-6 * step);
  std::cout << "[ Registry ] pid on first_order: max |y - closed form| = " << worst / step << " of the step\n";
  EXPECT_EQ(error_of(with(text, "  k: 0.5\n", "  k: 0\n")), "t.yaml:5:6: error: plant.k = 0 violates k != 0");
  EXPECT_EQ(error_of(with(text, "  type: first_order\n", "  type: first_ordr\n")),
            "t.yaml:3:9: error: plant.type = first_ordr is not a known type; valid: model35, plant1, state_space, "
            "transfer_function, stage_chain, first_order; did you mean 'first_order'?");
  remove_plant_type("first_order");
}

TEST(RegistryTables, BuiltInTablesAreSortedAndRefuseDuplicatesAndBadRows) {
  EXPECT_EQ(plant_types(),
            (std::vector<std::string>{"model35", "plant1", "stage_chain", "state_space", "transfer_function"}));
  EXPECT_EQ(controller_types(), (std::vector<std::string>{"cnf", "lq", "mpc", "nsc", "open_loop", "pid", "pid_aw",
                                                          "ptos", "time_optimal"}));
  ControllerType dup = gain_type();
  dup.name = "nsc";
  EXPECT_THROW(add_controller_type(dup), std::invalid_argument);
  ControllerType bad = gain_type();
  bad.name = "has space";
  EXPECT_THROW(add_controller_type(bad), std::invalid_argument);
  ControllerType no_build = gain_type();
  no_build.build = nullptr;
  EXPECT_THROW(add_controller_type(no_build), std::invalid_argument);
  EXPECT_THROW(remove_controller_type("nsc"), std::invalid_argument);
  EXPECT_THROW(remove_controller_type("not_there"), std::invalid_argument);
  add_controller_type(gain_type());
  EXPECT_THROW(add_controller_type(gain_type()), std::invalid_argument);
  remove_controller_type("pgain");
  EXPECT_EQ(controller_types(), (std::vector<std::string>{"cnf", "lq", "mpc", "nsc", "open_loop", "pid", "pid_aw",
                                                          "ptos", "time_optimal"}));
  // The flags the runner and the CLI ask.
  EXPECT_FALSE(controller_needs_step("open_loop"));
  EXPECT_TRUE(controller_needs_step("pid"));
  EXPECT_TRUE(static_cast<bool>(find_controller_type("nsc")->design));
  EXPECT_FALSE(static_cast<bool>(find_controller_type("pid")->design));
  EXPECT_TRUE(find_plant_type("stage_chain")->stage_chain);
  EXPECT_FALSE(find_plant_type("model35")->stage_chain);
}

TEST(RegistryTables, TypeParamsCopiesAreIndependent) {
  TypeParams a;
  EXPECT_TRUE(a.empty());
  a.use<GainParams>().kp = 3;
  TypeParams b = a;
  b.use<GainParams>().kp = 5;
  EXPECT_EQ(a.find<GainParams>()->kp, 3.0);
  EXPECT_EQ(b.find<GainParams>()->kp, 5.0);
  EXPECT_EQ(a.find<double>(), nullptr);
}

TEST(EnumChoices, SolverTypeAndChatterPolicyAreParsedIntoTheCoreEnums) {
  const Scenario s =
      load_scenario_text(kMinimal + "solver:\n  type: odeint\n  chatter:\n    policy: latch\n", "t.yaml");
  EXPECT_EQ(s.solver.type, SolverMethod::odeint);
  EXPECT_EQ(s.solver.chatter.policy, ChatterPolicy::Latch);
  const std::string yaml = resolved_yaml(s);
  EXPECT_TRUE(contains(yaml, "type: odeint"));
  EXPECT_TRUE(contains(yaml, "policy: latch"));
  EXPECT_EQ(error_of(kMinimal + "solver:\n  type: rk4\n"),
            "t.yaml:12:9: error: solver.type = rk4 is not a known type; valid: cvode, odeint, exact");
  EXPECT_EQ(error_of(kMinimal + "solver:\n  chatter:\n    policy: ignore\n"),
            "t.yaml:13:13: error: solver.chatter.policy = ignore is not a known policy; valid: error, latch");
}

// The exact solver has no tolerance: one written beside it is an error at its key,
// not ignored; without one the scenario loads and names the solver in its YAML.
TEST(EnumChoices, ExactSolverTakesNoToleranceAndSaysWhere) {
  const Scenario s = load_scenario_text(kMinimal + "solver:\n  type: exact\n", "t.yaml");
  EXPECT_EQ(s.solver.type, SolverMethod::exact);
  EXPECT_TRUE(contains(resolved_yaml(s), "type: exact"));
  EXPECT_EQ(error_of(kMinimal + "solver:\n  type: exact\n  rtol: 1e-10\n"),
            "t.yaml:13:9: error: solver.rtol = 1e-10, but solver.type = exact has no tolerance (it is exact to "
            "rounding): leave rtol out, or use cvode or odeint");
  EXPECT_EQ(error_of(kMinimal + "solver:\n  type: exact\n  atol_scale: 1e-12\n"),
            "t.yaml:13:15: error: solver.atol_scale = 1e-12, but solver.type = exact has no tolerance (it is exact "
            "to rounding): leave atol_scale out, or use cvode or odeint");
}

}  // namespace
}  // namespace test_registry
}  // namespace pztsim::scenario::testing
