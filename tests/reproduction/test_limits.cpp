// Results that look fine but are impossible are flagged: every limit of the loop is
// timed, a run that ends on a limit says so, and implausible numbers are warned of.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace test_limits {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

const std::string kChain =
    "name: t\n"
    "plant: {type: stage_chain, rest: 0 V}\n"
    "controllers:\n"
    "  - {name: nsc, type: nsc, state_source: estimated, design_model: {fit: plant}}\n"
    "cases: [-5 um]\n";

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string with_case(std::string text, const std::string& step) {
  text.replace(text.find("[-5 um]"), 7, "[" + step + "]");
  return text;
}

TEST(Limits, AStepBeyondTheLowerTravelEndsOnTheAmplifierLimitAndIsTimed) {
  // A chain resting at 0 V: -5 um needs less than v_min = -20 V. The loader
  // refuses that step (tests/scenarios/test_operating_point.cpp); a scenario built in
  // code can still ask for it, and then the run stays "ok" (it is physics, not a
  // failure) but names the limit, and the time on it is counted: checked against the
  // recorded amplifier voltage itself.
  try {
    scenario::load_scenario_text(kChain, "t.yaml");
    ADD_FAILURE() << "the loader took a step beyond the stage's reach";
  } catch (const ScenarioError& e) {
    EXPECT_TRUE(has(e.what(), "is beyond the stage's reach")) << e.what();
  }
  auto s = scenario::load_scenario_text(with_case(kChain, "-1 um"), "t.yaml");
  s.cases[0].step = -5e-6;
  const auto rec = scenario::run_one(s, s.controllers[0], s.cases[0]);
  ASSERT_EQ(rec.status, "ok") << rec.message;
  EXPECT_FALSE(rec.metrics.settled);
  EXPECT_EQ(rec.end_limit, "amplifier v_min");
  EXPECT_TRUE(has(rec.message, "amplifier at its lower limit v_min = -20 V")) << rec.message;
  const auto& tr = rec.trace;
  double on_rail = 0;
  for (std::size_t i = 0; i + 1 < tr.size(); ++i)
    if (tr.v_amp[i] <= -20.0 + 1e-9) on_rail += tr.t[i + 1] - tr.t[i];
  EXPECT_GT(on_rail, 1e-3);
  EXPECT_NEAR(rec.metrics.saturated_amp_range_s, on_rail, 2 * 10e-6);  // within a grid step at each end
  EXPECT_GE(rec.metrics.saturated_time_s, rec.metrics.saturated_amp_range_s);
  EXPECT_LE(rec.metrics.saturated_time_s, s.duration);
  // The loop has every limit, so each has a (finite) time.
  for (double t : {rec.metrics.saturated_command_s, rec.metrics.saturated_dac_s, rec.metrics.saturated_amp_slew_s})
    EXPECT_TRUE(std::isfinite(t));
}

TEST(Limits, ALinearPlantHasOnlyTheCommandClip) {
  const auto s = scenario::load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/paper_table1.yaml");
  const auto rec = scenario::run_one(s, s.controllers[0], s.cases.back());  // nsc at 10 um saturates
  ASSERT_EQ(rec.status, "ok");
  EXPECT_GT(rec.metrics.saturated_command_s, 0.0);
  EXPECT_DOUBLE_EQ(rec.metrics.saturated_time_s, rec.metrics.saturated_command_s);
  EXPECT_TRUE(std::isnan(rec.metrics.saturated_amp_range_s));
  EXPECT_TRUE(std::isnan(rec.metrics.saturated_dac_s));
  EXPECT_EQ(rec.end_limit, "");
}

TEST(Plausibility, AStepInsideTheBandIsFlagged) {
  const std::string text = "name: t\nplant: {type: model35}\ncontrollers:\n  - {name: nsc, type: nsc}\n"
                           "cases: [12.5 nm, 500 nm]\n";
  const auto s = scenario::load_scenario_text(text, "t.yaml");
  const auto small = scenario::run_one(s, s.controllers[0], s.cases[0]);
  ASSERT_EQ(small.warnings.size(), 1u);
  EXPECT_TRUE(has(small.warnings[0], "step of 12.5 nm is not larger than the settling band of +-30 nm"))
      << small.warnings[0];
  EXPECT_EQ(small.metrics.settling_time_s, 0.0);  // what the warning explains
  EXPECT_TRUE(scenario::run_one(s, s.controllers[0], s.cases[1]).warnings.empty());
}

TEST(Plausibility, ACommandBoundBeyondAnyTravelIsFlagged) {
  // 12.5 mm on the chain: more than ten times d max|v| = 0.28 um/V * 120 V = 33.6 um.
  const auto chain = scenario::load_scenario_text(kChain, "t.yaml", {"plant.u_bar=12.5 mm", "cases[0].step=1 um"});
  const auto w = scenario::plausibility_warnings(chain, chain.controllers[0], chain.cases[0]);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_TRUE(has(w[0], "more than ten times the stage's reachable travel (at most d max|v| = 33.6 um)")) << w[0];
  // 25 um (within ten times) is not flagged.
  const auto ok = scenario::load_scenario_text(kChain, "t.yaml", {"plant.u_bar=25 um", "cases[0].step=1 um"});
  EXPECT_TRUE(scenario::plausibility_warnings(ok, ok.controllers[0], ok.cases[0]).empty());
  // A bare 12.5 on a linear plant is 12.5 m.
  const auto bare = scenario::load_scenario_text(
      "name: t\nplant: {type: model35, u_bar: 12.5}\ncontrollers:\n  - {name: p, type: pid, kp: 0.5, ki: 400}\n"
      "cases: [1 um]\n",
      "t.yaml");
  const auto wb = scenario::plausibility_warnings(bare, bare.controllers[0], bare.cases[0]);
  ASSERT_EQ(wb.size(), 1u);
  EXPECT_TRUE(has(wb[0], "plant.u_bar = 12.5 m is more than 1 cm")) << wb[0];
}

}  // namespace

TEST(Limits, TheSlewLimitOfTheLargeStackBindsAtLocatedEventsWithoutSliding) {
  // scenarios/examples/slew_limited.yaml: a 20 uF stack, S = 0.3 A / 20 uF = 15 V/ms.
  // The NSC's 10 um step spends a measurable time on the slew limit, and the time
  // counted as slewing is the time the recorded v_amp rises at S (checked on the
  // trace itself, independently of the mode flags). The slew is entered and left at
  // a few located events: a clamp of the inner loop's integrator at the slew limit
  // made the loop slide along the threshold, about 3000 located events in this run
  // (controllers/compensated_stage.hpp).
  const auto s = scenario::load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/slew_limited.yaml");
  const auto& nsc = s.controllers[0];
  ASSERT_EQ(nsc.name, "nsc");
  const auto& big = s.cases[1];
  ASSERT_DOUBLE_EQ(big.step, 10e-6);
  const auto rec = scenario::run_one(s, nsc, big);
  ASSERT_EQ(rec.status, "ok") << rec.message;
  EXPECT_TRUE(rec.metrics.settled);
  EXPECT_LT(rec.metrics.overshoot, 0.01);
  const double S = 0.3 / 20e-6;
  const auto& tr = rec.trace;
  double at_slew = 0;
  for (std::size_t i = 0; i + 1 < tr.size(); ++i) {
    const double dt = tr.t[i + 1] - tr.t[i];
    if (dt > 0 && std::abs((tr.v_amp[i + 1] - tr.v_amp[i]) / dt - S) < 1e-6 * S) at_slew += dt;
  }
  EXPECT_GT(at_slew, 1e-3);
  EXPECT_GT(rec.metrics.saturated_amp_slew_s, 1e-3);
  EXPECT_NEAR(rec.metrics.saturated_amp_slew_s, at_slew, 3 * 25e-6);  // a grid step (25 us) at each end, and one inside
  EXPECT_LT(rec.stats.guard_events, 200);
}

}  // namespace test_limits
