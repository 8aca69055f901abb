// pztsim tune's problem and evaluation (scenarios/tune.hpp) and the in-place patch of
// the tuned values (scenarios/yaml_patch.hpp): positioned errors for bad tune
// sections, the stability constraint against the Routh–Hurwitz condition of a PI on
// model (35), the no-saturation constraint against the PID's derivative kick worked
// out by hand, and patches that keep the file's text.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "scenarios/loader.hpp"
#include "scenarios/params.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/study.hpp"
#include "scenarios/tune.hpp"
#include "scenarios/yaml_patch.hpp"
#include "tests/scenarios/scenario_test_util.hpp"

namespace test_tune {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim::scenario;
using namespace pztsim::scenario::testing;

namespace {

// Model (35) with a1 = −1e6 1/s², a2 = −2000 1/s, b = 1e6 1/s², a PI (kd = 0).
const std::string kPi =
    "name: t\n"                                                                    // 1
    "plant: {type: model35, a1: -1e6, a2: -2000, b_tilde: 1e6, u_bar: 12.5 um}\n"  // 2
    "controllers:\n"                                                               // 3
    "  - name: pi\n"                                                               // 4
    "    type: pid\n"                                                              // 5
    "    kp: 0.5\n"                                                                // 6
    "    ki: \"100 1/s\"   # a comment that stays\n"                               // 7
    "cases:\n"                                                                     // 8
    "  - 1 um\n"                                                                   // 9
    "duration: 2 ms\n"                                                             // 10
    "tune:\n"                                                                      // 11
    "  controller: pi\n"                                                           // 12
    "  parameters:\n"                                                              // 13
    "    - {key: kp, low: 0.01, high: 10}\n"                                       // 14
    "    - {key: ki, low: \"1 1/s\", high: \"1e5 1/s\"}\n";                        // 15

TEST(Tune, BadSectionsAreErrorsAtTheKey) {
  EXPECT_NE(error_of(with(kPi, "{key: kp,", "{key: kq,")).find("t.yaml:14:"), std::string::npos);
  EXPECT_NE(error_of(with(kPi, "{key: kp,", "{key: kq,")).find("tune.parameters[0].key = kq"), std::string::npos);
  const std::string order = error_of(with(kPi, "low: 0.01, high: 10", "low: 3, high: 2"));
  EXPECT_NE(order.find("t.yaml:14:"), std::string::npos) << order;
  EXPECT_NE(order.find("violates low < high"), std::string::npos) << order;
  const std::string obj = error_of(kPi + "  objective: fastest\n");
  EXPECT_NE(obj.find("t.yaml:16:"), std::string::npos) << obj;
  EXPECT_NE(obj.find("valid: total, mean, worst, iae, p95"), std::string::npos) << obj;
  const std::string cons = error_of(kPi + "  constraints: {settles: true}\n");
  EXPECT_NE(cons.find("unknown key 'settles' in tune.constraints"), std::string::npos) << cons;
  const std::string who = error_of(with(kPi, "  controller: pi\n", "  controller: pd\n"));
  EXPECT_NE(who.find("t.yaml:12:"), std::string::npos) << who;
  EXPECT_NE(who.find("names no controller of the scenario (pi)"), std::string::npos) << who;
  const std::string unit = error_of(with(kPi, "low: \"1 1/s\"", "low: \"1 Hz\""));
  EXPECT_NE(unit.find("t.yaml:15:"), std::string::npos) << unit;
  const std::string neg = error_of(with(kPi, "low: 0.01, high: 10", "low: -1, high: 10"));
  EXPECT_NE(neg.find("violates kp >= 0"), std::string::npos) << neg;
  const std::string twice = error_of(with(kPi, "{key: ki,", "{key: kp,"));
  EXPECT_NE(twice.find("is tuned twice"), std::string::npos) << twice;
  const std::string p95 = error_of(kPi + "  objective: p95\n");
  EXPECT_NE(p95.find("no montecarlo.parameters"), std::string::npos) << p95;
}

TEST(Tune, TheDefaultBoxIsTheTypesAndTheFilesValuesAreOnlyTheBefore) {
  const Scenario s = load_scenario_text(
      with(kPi,
           "  parameters:\n    - {key: kp, low: 0.01, high: 10}\n    - {key: ki, low: \"1 1/s\", high: \"1e5 1/s\"}\n",
           ""),
      "t.yaml");
  const TuneProblem p = compile_tune(s);
  EXPECT_TRUE(p.defaults);
  ASSERT_EQ(p.parameters.size(), 4u);  // kp, ki, kd, tf
  EXPECT_EQ(p.parameters[0].path, "controllers[0].kp");
  EXPECT_EQ(p.parameters[0].initial, 0.5);
  EXPECT_TRUE(p.parameters[1].log);
  // z ↔ x: the log scale's midpoint is the geometric mean.
  const std::vector<double> mid(4, 0.5);
  EXPECT_NEAR(p.values(mid)[0], std::sqrt(0.01 * 10.0), 1e-12);
  EXPECT_NEAR(p.unit_point(p.values(mid))[1], 0.5, 1e-12);
}

// The PI on model (35): characteristic polynomial of the loop
//   s³ − a2 s² + (−a1 + b kp) s + b ki,
// stable (Routh–Hurwitz, all coefficients positive) iff (−a2)(−a1 + b kp) > b ki:
// with kp = 0.5, ki < 2000·1.5e6/1e6 = 3000 1/s.
TEST(Tune, TheStabilityConstraintIsRouthHurwitzForAPiOnModel35) {
  const Scenario s = load_scenario_text(kPi + "  constraints: {stable: true}\n", "t.yaml");
  const TuneProblem p = compile_tune(s);
  const Evaluation below = evaluate_point(s, p, std::vector<double>{0.5, 2900.0});
  const Evaluation above = evaluate_point(s, p, std::vector<double>{0.5, 3100.0});
  EXPECT_EQ(below.why.find("unstable"), std::string::npos) << below.why;
  EXPECT_NE(above.why.find("the loop on the linearised plant is unstable"), std::string::npos) << above.why;
  EXPECT_FALSE(above.feasible);
}

// A PID's command at the step is (kp + kd/tf)·s (the derivative kick, zero initial
// state), its largest in a response without overshoot of the command: with a 1 µm step,
// kp = 2 and kd/tf = 10, the kick is 12 µm < 12.5 µm; kd/tf = 11 gives 13 µm > ū.
TEST(Tune, NoSaturationComparesThePeakCommandBeforeTheClipWithUBar) {
  std::string text = with(kPi, "    kp: 0.5\n", "    kp: 2\n    kd: 1e-4 s\n    tf: 1e-5 s\n");
  text = with(
      text, "  parameters:\n    - {key: kp, low: 0.01, high: 10}\n    - {key: ki, low: \"1 1/s\", high: \"1e5 1/s\"}\n",
      "  parameters:\n    - {key: kd, low: 1e-7, high: 1e-3}\n");
  const Scenario s = load_scenario_text(text + "  constraints: {no_saturation: true, stable: false}\n", "t.yaml");
  const TuneProblem p = compile_tune(s);
  const Evaluation ok = evaluate_point(s, p, std::vector<double>{1.0e-4});
  ASSERT_EQ(ok.cases.size(), 1u);
  EXPECT_NEAR(ok.cases[0].peak_abs_command, 12e-6, 1e-12);
  EXPECT_TRUE(ok.feasible) << ok.why;
  const Evaluation over = evaluate_point(s, p, std::vector<double>{1.1e-4});
  EXPECT_NEAR(over.cases[0].peak_abs_command, 13e-6, 1e-12);
  EXPECT_FALSE(over.feasible);
  EXPECT_NE(over.why.find("saturates"), std::string::npos) << over.why;
  EXPECT_GT(over.penalised, over.objective);
}

TEST(Tune, TheObjectiveIsTheSettlingTimeOfTheRunAndAnUnsettledRunCostsAtLeastT) {
  const Scenario s = load_scenario_text(kPi, "t.yaml");
  const TuneProblem p = compile_tune(s);
  const Evaluation e = evaluate_point(s, p, std::vector<double>{0.5, 100.0});
  ASSERT_EQ(e.cases.size(), 1u);
  // This slow PI does not settle into 30 nm within 2 ms: its cost is T (1 + ln(|e(T)|/δ)) ≥ T.
  EXPECT_FALSE(e.cases[0].settled);
  EXPECT_GE(e.objective, 2e-3);
  EXPECT_LE(e.objective, 20e-3);
}

// Objective p95: Σ over the cases of the 95th percentile (definition 7) of the run
// costs over the study's first `samples` samples. Recomputed here by drawing each
// sample's a1 from the plan, running it alone, and interpolating by hand.
TEST(Tune, TheP95ObjectiveIsThePercentileOfTheSamplesRunOneByOne) {
  const std::string text = kPi +
                           "  objective: p95\n"
                           "  samples: 9\n"
                           "metrics: {settle_band: 300 nm}\n"
                           "montecarlo:\n"
                           "  samples: 9\n"
                           "  seed: 5\n"
                           "  parameters:\n"
                           "    - {path: plant.a1, distribution: normal, sigma: \"20 %\"}\n";
  const Scenario s = load_scenario_text(
      with(with(text, "  - 1 um\n", "  - 1 um\n  - 2 um\n"), "duration: 2 ms", "duration: 10 ms"), "t.yaml");
  const TuneProblem p = compile_tune(s);
  const std::vector<double> x = {2.0, 3000.0};
  const Evaluation e = evaluate_point(s, p, x);
  const StudyPlan plan = compile_study(s);
  double expected = 0;
  for (std::size_t k = 0; k < s.cases.size(); ++k) {
    std::vector<double> cost;
    for (std::uint64_t i = 0; i < 9; ++i) {
      Scenario one = s;
      set_parameter(one, "controllers[0].kp", x[0]);
      set_parameter(one, "controllers[0].ki", x[1]);
      double a1 = 0;
      plan.draw(i, std::span<double>(&a1, 1));
      set_parameter(one, "plant.a1", a1);
      RunOptions ro;
      ro.keep_traces = false;
      const auto r = run_one(one, one.controllers[0], one.cases[k], ro);
      cost.push_back(r.status != "ok" ? 11 * s.duration : r.metrics.settled ? r.metrics.settling_time_s : s.duration);
    }
    std::sort(cost.begin(), cost.end());
    const double h = 8 * 0.95;  // (n − 1) p/100
    const auto lo = static_cast<std::size_t>(h);
    expected += cost[lo] + (h - static_cast<double>(lo)) * (cost[lo + 1] - cost[lo]);
  }
  EXPECT_NEAR(e.objective, expected, 1e-15);
  EXPECT_LT(expected, 2 * s.duration) << "some samples settle: the percentile is not the censored T alone";
}

TEST(YamlPatch, ReplacesValuesInPlaceAndKeepsCommentsAndQuotes) {
  const std::string out =
      patch_controller_keys(kPi, 0, {{"kp", "0.75"}, {"ki", "250 1/s"}, {"kd", "2e-05 s"}, {"tf", "1e-05 s"}});
  EXPECT_NE(out.find("    kp: 0.75\n"), std::string::npos) << out;
  EXPECT_NE(out.find("    ki: \"250 1/s\"   # a comment that stays\n"), std::string::npos) << out;
  // kd is not in the entry: a new line after the entry's first key, at its indentation.
  EXPECT_NE(out.find("  - name: pi\n    kd: \"2e-05 s\"   # tuned by pztsim tune\n    tf: \"1e-05 s\"   # tuned by "
                     "pztsim tune\n    type: pid\n"),
            std::string::npos)
      << out;
  const Scenario back = load_scenario_text(out, "t.yaml");
  EXPECT_EQ(get_parameter(back, "controllers[0].kp"), 0.75);
  EXPECT_EQ(get_parameter(back, "controllers[0].ki"), 250.0);
  EXPECT_EQ(get_parameter(back, "controllers[0].kd"), 2e-5);
}

TEST(YamlPatch, AFlowMappingGetsTheKeyAfterItsLastValue) {
  const std::string text =
      "name: t\nplant: {type: model35}\ncontrollers:\n  - {name: p, type: pid, kp: 1}\ncases: [1 um]\n";
  const std::string out = patch_controller_keys(text, 0, {{"kp", "2"}, {"ki", "30 1/s"}});
  EXPECT_NE(out.find("  - {name: p, type: pid, kp: 2, ki: \"30 1/s\"}\n"), std::string::npos) << out;
  EXPECT_EQ(get_parameter(load_scenario_text(out, "t.yaml"), "controllers[0].ki"), 30.0);
  EXPECT_THROW(patch_controller_keys(text, 3, {{"kp", "2"}}), std::runtime_error);
}

}  // namespace

}  // namespace test_tune
