// One set of checks: what building a run checks is checked when the scenario loads
// (scenarios/preflight.hpp), at the key to blame, with a hint that works; a scenario
// that loads fails at run time only for a reason of output::kFailureReasons.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "output/run_record.hpp"
#include "scenarios/runner.hpp"
#include "scenario_test_util.hpp"

namespace pztsim::scenario::testing {
namespace test_preflight {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

namespace fs = std::filesystem;

/// Loads `text` with `sets` and runs every controller on every case (online metrics
/// only); every run must be ok.
void expect_loads_and_runs(const std::string& text, const std::vector<std::string>& sets) {
  Scenario s;
  try {
    s = load_scenario_text(text, "t.yaml", sets);
  } catch (const ScenarioError& e) {
    ADD_FAILURE() << "the hint does not validate: " << e.what();
    return;
  }
  RunOptions o;
  o.keep_traces = false;
  for (const auto& r : run_all(s, o)) EXPECT_EQ(r.status, "ok") << r.id << ": " << r.message;
}

/// The message names `key` at its start (after FILE:LINE:COL: error: ) and holds `hint`.
void expect_error_with_hint(const std::string& text, const std::string& key, const std::string& hint,
                            const std::vector<std::string>& sets = {}) {
  const std::string e = error_of(text, sets);
  EXPECT_NE(e.find("error: " + key), std::string::npos) << e;
  EXPECT_NE(e.find(hint), std::string::npos) << e;
}

const std::string kChainNsc =
    "name: t\n"
    "plant: {type: stage_chain}\n"
    "controllers:\n"
    "  - {name: nsc, type: nsc}\n"
    "cases: [1 um]\n";

const std::string kTransferFunction =
    "name: t\n"
    "plant:\n"
    "  type: transfer_function\n"
    "  num: [2e6]\n"
    "  den: [1, 3e3, 2e6]\n"
    "controllers:\n"
    "  - {name: nsc, type: nsc}\n"
    "cases: [1 um]\n";

/// A double integrator behind an actuator lag, with a 3-state design model.
const std::string kLagPlant =
    "name: t\n"
    "plant:\n"
    "  type: state_space\n"
    "  A: [[0, 1, 0], [0, 0, 1e6], [0, 0, -1e4]]\n"
    "  B: [0, 0, 1e4]\n"
    "  C: [1, 0, 0]\n";
const std::string kLagDesign = "    design_model: {A: [[0, 1, 0], [0, 0, 1e6], [0, 0, -1e4]], B: [0, 0, 1e4], C: [1, 0, 0]}\n";

TEST(Preflight, ExactStateOnAStageChainSuggestsAStateSourceThatWorks) {
  expect_error_with_hint(kChainNsc, "controllers[0].state_source = exact", "use state_source: estimated");
  expect_loads_and_runs(kChainNsc, {"controllers[0].state_source=estimated"});
  // The other suggestion of the same message works too.
  expect_loads_and_runs(kChainNsc, {"controllers[0].state_source=observer", "controllers[0].timing=sampled"});
}

TEST(Preflight, ExactStateOnATransferFunctionSuggestsAStateSourceThatWorks) {
  // A 2-state design model: estimated.
  expect_error_with_hint(kTransferFunction, "controllers[0].state_source = exact", "use state_source: estimated");
  expect_loads_and_runs(kTransferFunction, {"controllers[0].state_source=estimated"});
  // A 3-state design model (the transfer function's own realisation would do; here
  // a lagged double integrator): estimated cannot work, the hint is the observer.
  const std::string three = with(kTransferFunction, "  - {name: nsc, type: nsc}\n",
                                 "  - name: nsc\n    type: nsc\n" + kLagDesign +
                                     "    Q: [[8e10, 0, 0], [0, 2e4, 0], [0, 0, 1e9]]\n");
  expect_error_with_hint(three, "controllers[0].state_source = exact",
                         "use state_source: observer with timing: sampled");
  expect_error_with_hint(three, "controllers[0].state_source = estimated",
                         "use state_source: observer with timing: sampled",
                         {"controllers[0].state_source=estimated"});
  expect_loads_and_runs(three, {"controllers[0].state_source=observer", "controllers[0].timing=sampled"});
}

TEST(Preflight, OmegaAndZetaOnAThreeStateModelAskForQAndQWorks) {
  // The first-hour case: an LQ with its defaults (omega, zeta) on a 3-state design
  // model used to fail at run time with "design model A is not Hurwitz".
  const std::string lq = kLagPlant + "controllers:\n  - name: lq\n    type: lq\n" + kLagDesign + "cases: [1 um]\n";
  expect_error_with_hint(lq, "controllers[0].omega", "give Q explicitly");
  expect_loads_and_runs(lq, {"controllers[0].Q=[[8e10, 0, 0], [0, 2e4, 0], [0, 0, 1e9]]"});
}

TEST(Preflight, AKalmanObserverWithoutNoiseSuggestsFixesThatWork) {
  const std::string text =
      "name: t\n"
      "plant: {type: stage_chain, sensor: {noise: 0}}\n"
      "controllers:\n"
      "  - {name: nsc, type: nsc, timing: sampled, state_source: observer, design_model: {fit: plant}}\n"
      "cases: [1 um]\n";
  expect_error_with_hint(text, "controllers[0].observer.measurement_noise is not given",
                         "give observer.measurement_noise (e.g. \"1 nm\")");
  expect_loads_and_runs(text, {"controllers[0].observer={measurement_noise: 1 nm}"});
  expect_loads_and_runs(text, {"controllers[0].observer={design: luenberger}"});
}

TEST(Preflight, ContinuousClampingWithoutAnExactDerivativeSuggestsFixesThatWork) {
  const std::string text =
      "name: t\n"
      "plant:\n"
      "  type: state_space\n"
      "  A: [[0, 1], [-1e6, -2e3]]\n"
      "  B: [0, 1e6]\n"
      "  C: [1, 0]\n"
      "controllers:\n"
      "  - {name: aw, type: pid_aw, kp: 0.5, ki: 400, anti_windup: clamping}\n"
      "cases: [1 um]\n";
  expect_error_with_hint(text, "controllers[0].anti_windup = clamping", "use timing: sampled");
  expect_loads_and_runs(text, {"controllers[0].timing=sampled"});
  expect_loads_and_runs(text, {"controllers[0].anti_windup=back_calculation"});
  expect_loads_and_runs(text, {"controllers[0].anti_windup=conditional"});
}

TEST(Preflight, AStepBeyondTheActuatorIsAnErrorAtTheStep) {
  // u_s_bar = u_bar - |H y_r| <= 0 for the NSC: reported at the case, with the
  // reachable bound u_bar / |H|, and a step inside it validates.
  const std::string e = error_of(kMinimal, {"cases[0].step=13 um"});
  EXPECT_NE(e.find("--set cases[0].step=13 um: error: cases[0].step: the design of controller 'nsc'"),
            std::string::npos)
      << e;
  EXPECT_NO_THROW(load_scenario_text(kMinimal, "t.yaml", {"cases[0].step=12.8 um"}));
}

TEST(Preflight, DesignHintsWork) {
  // (40) at omega = 2 pi 280: "increase zeta or omega" (300 Hz works), or checks: warn.
  const std::string e40 = error_of(kMinimal, {"controllers[0].omega=280 Hz"});
  EXPECT_NE(e40.find("increase zeta or omega"), std::string::npos) << e40;
  expect_loads_and_runs(kMinimal, {"controllers[0].omega=300 Hz"});
  expect_loads_and_runs(kMinimal, {"controllers[0].omega=280 Hz", "controllers[0].checks=warn"});
  // rho_n below the least rho with x(0) in X_rho: "leave rho_n out".
  const std::string big = with(kMinimal, "  - 500 nm\n", "  - 10 um\n");
  expect_error_with_hint(big, "controllers[0].rho_n: the design of controller 'nsc'", "leave rho_n out",
                         {"controllers[0].rho_n=1"});
  expect_loads_and_runs(big, {});
  expect_loads_and_runs(big, {"controllers[0].rho_n=100"});
}

TEST(Preflight, TheOutputFileMustBeHdf5AlreadyWhenLoading) {
  // --set output.file=x.txt used to pass validate and fail in run (exit 2 there).
  const std::string e = error_of(kMinimal, {"output.file=x.txt"});
  EXPECT_EQ(e, "--set output.file=x.txt: error: output.file = x.txt violates file ends in .h5 (an HDF5 result "
               "file; the CSV goes beside it)");
  EXPECT_NO_THROW(load_scenario_text(kMinimal, "t.yaml", {"output.file=x.h5"}));
}

TEST(Preflight, EveryShippedScenarioValidatesAndEveryRunIsOk) {
  const fs::path dir = fs::path(PZTSIM_SOURCE_DIR) / "scenarios" / "examples";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 9u);
  for (const auto& f : files) {
    SCOPED_TRACE(f.filename().string());
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(f.string()));
    for (const auto& r : run_all(s)) {
      EXPECT_EQ(r.status, "ok") << r.id << ": " << r.message;
      EXPECT_EQ(r.failure, "") << r.id;
    }
  }
}

TEST(Preflight, ARunFailsOnlyForAReasonOfTheClosedList) {
  // Numerical limits a scenario may legitimately hit: too few steps allowed.
  for (const char* solver : {"cvode", "odeint"}) {
    SCOPED_TRACE(solver);
    const Scenario s =
        load_scenario_text(kMinimal, "t.yaml", {std::string("solver.type=") + solver, "solver.max_steps=1"});
    const auto r = run_one(s, s.controllers[0], s.cases[0]);
    EXPECT_EQ(r.status, "failed");
    EXPECT_EQ(r.failure, "too_many_steps") << r.message;
    const auto& list = output::kFailureReasons;
    EXPECT_NE(std::find(std::begin(list), std::end(list), r.failure), std::end(list));
  }
}

}  // namespace
}  // namespace test_preflight
}  // namespace pztsim::scenario::testing
