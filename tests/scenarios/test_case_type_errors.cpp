// Bad keys of the case types beyond a step (staircase, triangle, sine) are scenario
// errors: t.yaml:LINE:COL of the offending value (of the key for a key that is not
// allowed, of the case's mapping for a missing key or a rule between keys), the key
// path, the value and the rule.

#include <gtest/gtest.h>

#include <string>

#include "scenario_test_util.hpp"

namespace pztsim::scenario::testing {
namespace test_case_type_errors {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

/// A valid scenario with one case of each type beyond a step, one key per line.
const std::string kCases =
    "name: t\n"                   // line 1
    "plant:\n"                    // line 2
    "  type: model35\n"           // line 3
    "controllers:\n"              // line 4
    "  - name: pid\n"             // line 5
    "    type: pid_aw\n"          // line 6
    "    kp: 0.5\n"               // line 7
    "    ki: 400 1/s\n"           // line 8
    "cases:\n"                    // line 9
    "  - name: st\n"              // line 10, mapping at col 5
    "    type: staircase\n"       // line 11, col 11
    "    levels: [1 um, 2 um]\n"  // line 12, entries at cols 14, 20
    "    dwell: 2 ms\n"           // line 13, col 12
    "  - name: tri\n"             // line 14, mapping at col 5
    "    type: triangle\n"        // line 15, col 11
    "    amplitude: 5 um\n"       // line 16, col 16
    "    line_rate: 100 Hz\n"     // line 17, col 16
    "    lines: 1\n"              // line 18, col 12
    "    turnaround: 0.1\n"       // line 19, col 17
    "  - name: sin\n"             // line 20, mapping at col 5
    "    type: sine\n"            // line 21, col 11
    "    amplitude: 1 um\n"       // line 22, col 16
    "    frequency: 500 Hz\n"     // line 23, col 16
    "    cycles: 4\n"             // line 24, col 13
    "    settle_cycles: 1\n"      // line 25, col 20
    "duration: 10 ms\n";          // line 26, col 11

std::string at(int line, int col, const std::string& message) {
  return "t.yaml:" + std::to_string(line) + ":" + std::to_string(col) + ": error: " + message;
}

TEST(CaseTypeErrors, TheBaseScenarioLoads) {
  Scenario s;
  ASSERT_NO_THROW(s = load_scenario_text(kCases, "t.yaml"));
  ASSERT_EQ(s.cases.size(), 3u);
  EXPECT_EQ(s.cases[0].type, "staircase");
  EXPECT_EQ(s.cases[0].levels, (std::vector<double>{1e-6, 2e-6}));
  EXPECT_EQ(s.cases[0].dwell, 2e-3);
  EXPECT_EQ(s.cases[1].type, "triangle");
  EXPECT_EQ(s.cases[1].line_rate, 100.0);
  EXPECT_EQ(s.cases[2].cycles, 4);
}

TEST(CaseTypeErrors, ResolvedYamlLeavesOutTheStepTypeAndKeepsTheOthers) {
  // A file of steps resolves as it did before case types (no `type: step`), so the
  // scenario stored in its results is unchanged; the other types are written back.
  const std::string steps = resolved_yaml(load_scenario_text(kMinimal, "t.yaml"));
  EXPECT_EQ(steps.find("type: step"), std::string::npos) << steps;
  EXPECT_TRUE(contains(steps, "cases:\n  - name: \"step_500nm\"\n    step: 5e-07  # m\nduration:")) << steps;
  const Scenario s = load_scenario_text(kCases, "t.yaml");
  const std::string yaml = resolved_yaml(s);
  EXPECT_TRUE(contains(yaml, "    type: staircase\n"));
  EXPECT_TRUE(contains(yaml, "    turnaround: 0.1\n"));
  const Scenario back = load_scenario_text(yaml, "t.yaml");
  ASSERT_EQ(back.cases.size(), 3u);
  EXPECT_EQ(back.cases[0].levels, s.cases[0].levels);
  EXPECT_EQ(back.cases[1].line_rate, s.cases[1].line_rate);
  EXPECT_EQ(back.cases[2].settle_cycles, s.cases[2].settle_cycles);
  EXPECT_EQ(resolved_yaml(back), yaml);
}

TEST(CaseTypeErrors, SetOptionsReachTheNewKeys) {
  const Scenario s = load_scenario_text(kCases, "t.yaml", {"cases[1].turnaround=0.2", "cases[0].dwell=3 ms"});
  EXPECT_EQ(s.cases[1].turnaround, 0.2);
  EXPECT_EQ(s.cases[0].dwell, 3e-3);
}

TEST(CaseTypeErrors, UnknownType) {
  EXPECT_EQ(error_of(with(kCases, "type: staircase", "type: ramp")),
            at(11, 11, "cases[0].type = ramp is not a known type; valid: step, staircase, triangle, sine"));
}

TEST(CaseTypeErrors, StaircaseLevels) {
  EXPECT_EQ(error_of(with(kCases, "levels: [1 um, 2 um]", "levels: [1 um, 1 um]")),
            at(12, 20, "cases[0].levels[1] = 1e-06 m violates levels[1] != levels[0] (a stair must change the level)"));
  EXPECT_EQ(
      error_of(with(kCases, "levels: [1 um, 2 um]", "levels: [0, 2 um]")),
      at(12, 14, "cases[0].levels[0] = 0 m violates levels[0] != 0 (the rest position the staircase starts from)"));
  EXPECT_EQ(error_of(with(kCases, "levels: [1 um, 2 um]", "levels: []")),
            at(12, 13, "cases[0].levels is missing or empty: a staircase needs at least one level"));
  EXPECT_EQ(error_of(with(kCases, "levels: [1 um, 2 um]", "levels: [1 s]")),
            at(12, 14,
               "cases[0].levels[0] = \"1 s\": unit 's' is not a length; accepted: m with prefixes p n u \u00b5 "
               "\u03bc m k M G (e.g. \"500 nm\", \"12.5 um\"), or a plain number in m"));
}

TEST(CaseTypeErrors, StaircaseDwells) {
  EXPECT_EQ(error_of(with(kCases, "dwell: 2 ms", "dwell: 0")),
            at(13, 12, "cases[0].dwell = 0 s violates dwell > 0 (or give dwells, one per level)"));
  EXPECT_EQ(error_of(with(kCases, "dwell: 2 ms", "dwells: [1 ms]")),
            at(13, 13, "cases[0].dwells has 1 entries, but levels has 2: give one dwell per level"));
  EXPECT_EQ(error_of(with(kCases, "dwell: 2 ms", "dwells: [1 ms, -1 ms]")),
            at(13, 20, "cases[0].dwells[1] = \"-1 ms\" (= -0.001 s) violates dwells > 0"));
  EXPECT_EQ(error_of(with(kCases, "dwell: 2 ms\n", "dwell: 2 ms\n    dwells: [1 ms, 1 ms]\n")),
            at(14, 13, "cases[0].dwells and dwell are both given: write one of them"));
}

TEST(CaseTypeErrors, KeysOfAnotherTypeAreUnknown) {
  const std::string e = error_of(with(kCases, "dwell: 2 ms", "line_rate: 2 Hz"));
  EXPECT_TRUE(
      contains(e,
               "t.yaml:13:5: error: unknown key 'line_rate' in cases[0] (type staircase); valid keys here: name, "
               "type, levels, dwell, dwells"))
      << e;
  const std::string f = error_of(with(kCases, "type: sine\n", "type: sine\n    step: 1 um\n"));
  EXPECT_TRUE(contains(f,
                       "t.yaml:22:5: error: unknown key 'step' in cases[2] (type sine); valid keys here: name, type, "
                       "amplitude, frequency, cycles, settle_cycles"))
      << f;
}

TEST(CaseTypeErrors, Triangle) {
  EXPECT_EQ(error_of(with(kCases, "amplitude: 5 um", "amplitude: 0")),
            at(16, 16, "cases[1].amplitude = 0 violates amplitude != 0"));
  EXPECT_EQ(error_of(with(kCases, "line_rate: 100 Hz", "line_rate: -1 Hz")),
            at(17, 16, "cases[1].line_rate = \"-1 Hz\" (= -1 Hz) violates line_rate > 0"));
  EXPECT_EQ(error_of(with(kCases, "lines: 1", "lines: 0")), at(18, 12, "cases[1].lines = 0 violates lines >= 1"));
  EXPECT_EQ(error_of(with(kCases, "turnaround: 0.1", "turnaround: 0.5")),
            at(19, 17, "cases[1].turnaround = 0.5 violates 0 <= turnaround < 0.5"));
  EXPECT_EQ(error_of(with(kCases, "    line_rate: 100 Hz\n", "")),
            at(14, 5, "missing required key 'cases[1].line_rate'"));
}

TEST(CaseTypeErrors, Sine) {
  EXPECT_EQ(error_of(with(kCases, "frequency: 500 Hz", "frequency: 0")),
            at(23, 16, "cases[2].frequency = 0 violates frequency > 0"));
  EXPECT_EQ(error_of(with(kCases, "cycles: 4", "cycles: 1")), at(24, 13, "cases[2].cycles = 1 violates cycles >= 2"));
  EXPECT_EQ(error_of(with(kCases, "settle_cycles: 1", "settle_cycles: 4")),
            at(25, 20,
               "cases[2].settle_cycles = 4 violates settle_cycles < cycles = 4 (at least one whole period is "
               "measured)"));
}

TEST(CaseTypeErrors, TheReferenceMustFitInTheDuration) {
  EXPECT_EQ(error_of(with(kCases, "cycles: 4", "cycles: 6")),
            at(21, 11,
               "cases[2].type = sine (case 'sin') lasts 0.012 s, longer than duration = 0.01 s: lengthen duration "
               "or shorten the reference"));
}

TEST(CaseTypeErrors, AControllerWithoutTrackingNamesTheCaseAndItself) {
  const std::string text = with(kCases, "  - name: pid\n    type: pid_aw\n    kp: 0.5\n    ki: 400 1/s\n",
                                "  - name: fast\n    type: mpc\n    horizon: 10\n    r: 1\n");
  EXPECT_EQ(error_of(text), at(11, 11,
                               "cases[0].type = staircase (case 'st'), but controller 'fast' (mpc) follows only step "
                               "references: use a step case, or a controller that follows a staircase "
                               "(docs/controllers.md)"));
  for (const char* type : {"ptos", "cnf"}) {
    const std::string t2 =
        with(kCases, "  - name: pid\n    type: pid_aw\n    kp: 0.5\n    ki: 400 1/s\n",
             std::string("  - name: c\n    type: ") + type + "\n    omega: 1500 Hz\n    zeta: 0.7\n");
    EXPECT_TRUE(contains(error_of(t2), "follows only step references")) << type;
  }
}

TEST(CaseTypeErrors, BoundStudyAndTuneTakeStepsOnly) {
  EXPECT_EQ(error_of(kCases + "comparison: {bound: true}\n"),
            at(11, 11,
               "cases[0].type = staircase (case 'st'), but comparison.bound is true: the time-optimal bound is "
               "defined for step cases only"));
  EXPECT_TRUE(contains(error_of(kCases + "tune: {controller: pid}\n"),
                       "t.yaml:11:11: error: cases[0].type = staircase (case 'st'), but tune.controller = pid"));
}

TEST(CaseTypeErrors, OnAStageChainTheScanMustStayWithinReach) {
  const std::string text =
      "name: t\nplant: {type: stage_chain}\n"
      "controllers:\n  - {name: pid, type: pid, kp: 0.5, ki: 400 1/s, timing: sampled}\n"
      "cases:\n  - {name: big, type: triangle, amplitude: 100 um, line_rate: 100 Hz}\n"
      "duration: 10 ms\n";
  EXPECT_TRUE(contains(error_of(text),
                       "t.yaml:6:23: error: cases[0].type = triangle (case 'big') spans 0 um ... "
                       "100 um, beyond the stage's reach from rest (plant.rest = 50 V): -12.5 um "
                       "... 12.5 um"));
}

}  // namespace
}  // namespace test_case_type_errors
}  // namespace pztsim::scenario::testing
