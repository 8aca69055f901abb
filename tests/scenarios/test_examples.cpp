// The example scenarios load with the intended values, and resolved_yaml
// round-trips them (and a scenario using every plant and controller type).

#include <gtest/gtest.h>

#include <filesystem>

#include <numbers>
#include <string>

#include "scenario_test_util.hpp"
#include "scenarios/params.hpp"

namespace pztsim::scenario::testing {
namespace test_examples {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

const ControllerSpec& controller(const Scenario& s, const std::string& name) {
  for (const auto& c : s.controllers)
    if (c.name == name) return c;
  throw std::runtime_error("no controller " + name);
}

void expect_common_loop(const Scenario& s) {
  EXPECT_EQ(s.plant.u_bar, 12.5e-6);
  ASSERT_EQ(s.controllers.size(), 4u);
  const auto& nsc = controller(s, "nsc");
  EXPECT_EQ(nsc.type, "nsc");
  EXPECT_EQ(nsc.nsc.timing, "continuous");
  EXPECT_EQ(nsc.nsc.state_source, "exact");
  EXPECT_EQ(nsc.nsc.switching, NscSwitching::LatchInward);
  EXPECT_DOUBLE_EQ(nsc.nsc.omega, kTwoPi * 300);
  EXPECT_EQ(nsc.nsc.zeta, 0.785);
  EXPECT_FALSE(nsc.nsc.design_model.A.has_value());
  EXPECT_EQ(nsc.nsc.design_model.a1, -1.1109e6);
  const auto& pid = controller(s, "pid53");
  EXPECT_EQ(pid.type, "pid");
  EXPECT_EQ(pid.pid.kp, 0.42);
  EXPECT_EQ(pid.pid.ki, 17.5);
  EXPECT_EQ(pid.pid.kd, 7e-5);
  EXPECT_EQ(pid.pid.tf, 6.36e-5);
  const auto& lq = controller(s, "lq");
  EXPECT_EQ(lq.type, "lq");
  EXPECT_DOUBLE_EQ(lq.nsc.omega, kTwoPi * 300);
  const auto& aw = controller(s, "pid_aw");
  EXPECT_EQ(aw.type, "pid_aw");
  EXPECT_EQ(aw.pid.anti_windup, AntiWindup::BackCalculation);
  // The gains tuned in docs/reproduction.md, as written in the file.
  EXPECT_DOUBLE_EQ(aw.pid.kp, 0.5184);
  EXPECT_DOUBLE_EQ(aw.pid.ki, 483.4);
  EXPECT_DOUBLE_EQ(aw.pid.kd, 1.091e-5);
  EXPECT_DOUBLE_EQ(aw.pid.tf, 5.011e-5);
  EXPECT_DOUBLE_EQ(aw.pid.tt, 2.722e-3);
  EXPECT_DOUBLE_EQ(tracking_time(aw.pid), 2.722e-3);

  const double steps[] = {50e-9, 100e-9, 500e-9, 1e-6, 3e-6, 5e-6, 8e-6, 10e-6};
  const char* names[] = {"step_50nm",   "step_100nm",  "step_500nm",  "step_1000nm",
                         "step_3000nm", "step_5000nm", "step_8000nm", "step_10000nm"};
  ASSERT_EQ(s.cases.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(s.cases[i].step, steps[i]);
    EXPECT_EQ(s.cases[i].name, names[i]);
  }
  EXPECT_EQ(s.duration, 10e-3);
  EXPECT_EQ(s.sample_rate, 20e3);
  EXPECT_EQ(s.solver.type, SolverMethod::exact);
  EXPECT_EQ(s.output.grid, 10e-6);
  EXPECT_EQ(s.settle_band, 30e-9);
  EXPECT_EQ(s.baseline, "pid_aw");
}

TEST(Examples, PaperTable1Loads) {
  const std::string path = example_file("paper_table1.yaml");
  const Scenario s = load_scenario(path);
  EXPECT_EQ(s.name, "paper_table1");
  EXPECT_FALSE(s.description.empty());
  EXPECT_EQ(s.source_file, path);
  EXPECT_EQ(s.plant.type, "model35");
  EXPECT_EQ(s.plant.model35.a1, -1.1109e6);
  EXPECT_EQ(s.plant.model35.a2, -1.9227e3);
  EXPECT_EQ(s.plant.model35.b_tilde, 1.1409e6);
  EXPECT_EQ(s.output.file, "results/paper_table1.h5");
  expect_common_loop(s);
}

TEST(Examples, PaperTable1Plant1Loads) {
  const Scenario s = load_scenario(example_file("paper_table1_plant1.yaml"));
  EXPECT_EQ(s.name, "paper_table1_plant1");
  EXPECT_EQ(s.plant.type, "plant1");
  EXPECT_EQ(s.plant.tau0, 0.8e-3);
  EXPECT_EQ(s.plant.tau1, 32e-6);
  expect_common_loop(s);
}

void expect_round_trip(const Scenario& s) {
  const std::string yaml = resolved_yaml(s);
  const Scenario back = load_scenario_text(yaml, s.source_file);
  EXPECT_TRUE(equivalent(s, back)) << yaml;
  EXPECT_EQ(resolved_yaml(back), yaml);
  EXPECT_EQ(back.source_file, s.source_file);
}

TEST(Examples, ResolvedYamlRoundTripsBothExamples) {
  for (const char* f : {"paper_table1.yaml", "paper_table1_plant1.yaml"}) {
    SCOPED_TRACE(f);
    const Scenario s = load_scenario(example_file(f));
    expect_round_trip(s);
    const std::string yaml = resolved_yaml(s);
    EXPECT_TRUE(contains(yaml, "  u_bar: 1.25e-05  # m\n"));
    EXPECT_TRUE(contains(yaml, "    omega: 1884.9555921538758  # rad/s (300 Hz)\n"));
    EXPECT_TRUE(contains(yaml, "  type: exact\n"));  // both run the exact solver (no tolerance)
  }
}

// Every shipped example, the studies too (whose optional distribution arguments are
// empty texts until given), loads back from its resolved YAML. Found by fuzz_schema.
TEST(Examples, ResolvedYamlRoundTripsEveryShippedExample) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples")) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().filename().string());
    expect_round_trip(load_scenario(e.path().string()));
    ++n;
  }
  EXPECT_GE(n, 10);
}

TEST(Examples, ResolvedYamlRoundTripsEveryType) {
  const std::string text = R"(name: every-type
description: "quotes \" and \\ and a
  line break"
plant:
  type: state_space
  A: [[0, 1], [-1.1109e6, -1922.7]]
  B: [0, 1.1409e6]
  C: [[1, 0]]
  D: 0
controllers:
  - {name: n1, type: nsc, omega: 2 kHz, zeta: 0.9, interim_rho: [2, 5.5], switching: hysteresis,
     hysteresis: 0.05, timing: sampled, state_source: estimated, velocity_filter: 3 kHz, increase_omega: true}
  - name: n2
    type: nsc
    design_model: {A: [[0, 1], [-2, -3]], B: [0, 2], C: [1, 0]}
    Q: [[4, 1], [1, 3]]
    interim_count: 3
  - {name: l, type: lq, r: 2, design_model: {a1: -2e6, a2: -3e3, b_tilde: 2e6}, omega: 600 Hz}
  - {name: p, type: pid, kp: 0.5, ki: 100 1/s, timing: sampled}
  - {name: a, type: pid_aw, ki: 10, anti_windup: clamping, timing: sampled}
cases:
  - {name: up, step: 1 um}
  - -3 um
duration: 5 ms
sampling: {rate: 40 kHz}
solver: {type: odeint, rtol: 1e-8, atol_scale: 0.5, max_step: 1 us, max_steps: 5000,
         chatter: {max_events: 7, window: 3 us, policy: latch}}
output: {file: "out dir/x.h5", grid: 5 us}
metrics: {settle_band: 10 nm}
comparison: {baseline: p}
seed: 18446744073709551615
)";
  const Scenario s = load_scenario_text(text, "every.yaml");
  EXPECT_EQ(s.description, "quotes \" and \\ and a line break");
  EXPECT_EQ(s.plant.B->rows(), 2);
  EXPECT_EQ((*s.plant.D)(0, 0), 0.0);
  EXPECT_EQ(s.controllers[1].nsc.Q->rows(), 2);
  EXPECT_EQ(s.cases[1].name, "step_-3000nm");
  EXPECT_EQ(s.seed, 18446744073709551615u);
  expect_round_trip(s);

  const std::string tf = with(kMinimal, "  type: model35\n",
                              "  type: transfer_function\n  zeros: []\n  poles: [-1000, -2000]\n  gain: 2e6\n");
  expect_round_trip(load_scenario_text(tf, "tf.yaml", {"controllers[0].state_source=estimated"}));
  const std::string tf2 =
      with(kMinimal, "  type: model35\n", "  type: transfer_function\n  num: [1]\n  den: [1e-3, 1]\n");
  expect_round_trip(load_scenario_text(tf2, "tf2.yaml", {"controllers[0].state_source=estimated"}));
}

}  // namespace
}  // namespace test_examples
}  // namespace pztsim::scenario::testing
