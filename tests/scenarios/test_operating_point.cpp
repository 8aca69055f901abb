// The stage chain's operating point (plant.rest, plant.pzt.h0): a stage that rests
// at mid-travel answers steps of both signs, and the keys' bad values are scenario
// errors naming the file, line, column, key, value and rule.

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

#include "scenario_test_util.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario::testing {
namespace test_operating_point {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

// hifi_table1.yaml's NSC (sampled, estimated state, noise) on the default stage,
// which rests at 50 V demagnetised (h0 = 0): every step of the scenario and its
// mirror image settle and stay, and the two settling times are within 10 % of each
// other at each size. At rest 0 V the −5 µm step ends on the amplifier's
// v_min (the virgin stage has about −4 µm of negative travel), which is what
// plant.rest is for.
TEST(OperatingPoint, StepsOfBothSignsSettleAboutAMidTravelRest) {
  // The scenario's own cases, and each with its sign flipped (the acceptance).
  Scenario s = load_scenario(example_file("hifi_table1.yaml"));
  s.controllers.resize(1);
  ASSERT_EQ(s.controllers[0].type, "nsc");
  const std::size_t n = s.cases.size();
  ASSERT_EQ(n, 8u);
  for (std::size_t i = 0; i < n; ++i) {
    CaseSpec down = s.cases[i];
    ASSERT_GT(down.step, 0.0);
    down.step = -down.step;
    down.name = default_case_name(down.step);
    s.cases.push_back(down);
  }
  const auto runs = run_all(s);
  ASSERT_EQ(runs.size(), 2 * n);
  const double band = s.settle_band;
  for (const auto& r : runs) {
    SCOPED_TRACE(r.case_name);
    EXPECT_EQ(r.status, "ok") << r.message;
    EXPECT_TRUE(r.metrics.settled);
    // ... and stays: every sample of the last 1 ms inside the band, from the trace.
    const auto& tr = r.trace;
    std::size_t inside = 0;
    for (std::size_t k = 0; k < tr.t.size(); ++k) {
      if (tr.t[k] < s.duration - 1e-3) continue;
      EXPECT_LE(std::abs(tr.y[k] - tr.r[k]), band) << "t = " << tr.t[k];
      ++inside;
    }
    EXPECT_GT(inside, 10u);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double up = runs[i].metrics.settling_time_s, down = runs[n + i].metrics.settling_time_s;
    std::cout << "  settling: " << runs[i].case_name << " " << up * 1e3 << " ms, " << runs[n + i].case_name << " "
              << down * 1e3 << " ms\n";
    EXPECT_LT(std::abs(down - up), 0.1 * std::max(down, up)) << runs[i].case_name;
  }

  // At rest 0 V the virgin stage holds only about -4 um: the step is a scenario error.
  Scenario defaults = load_scenario(example_file("hifi_table1.yaml"));
  EXPECT_EQ(defaults.plant.chain.rest, 50.0);
  EXPECT_EQ(defaults.plant.chain.preload.type, "demagnetised");
  EXPECT_EQ(rest_h0(defaults.plant.chain), 0.0);
  EXPECT_EQ(file_error_of(example_file("hifi_table1.yaml"), {"plant.rest=0 V", "cases=[-5 um]"}),
            "--set cases=[-5 um]: error: cases[0].step = -5e-06 m is beyond the stage's reach: from rest (plant.rest "
            "= 0 V) it holds -4.052 um ... 12.5 um, and the lower end is set by plant.amplifier.v_min = -20 V (the "
            "stroke there from rest)");
}

// The travel at the amplifier's range limits, from the exact Bouc-Wen solution for
// n = 1 (h >= 0 rising: dh/dV = alpha d - (beta + gamma) h; h <= 0 falling from 0:
// the mirror image), at rest 0 V on the virgin curve: x(V) = d V - h(V).
TEST(OperatingPoint, TheTravelAtTheRangeLimitsMatchesTheExactSolution) {
  const Scenario s = load_scenario_text(
      "name: t\nplant: {type: stage_chain, rest: 0 V, u_bar: 40 um, dac: {min: -40 um, max: 40 um}, "
      "sensor: {adc_min: -40 um, adc_max: 40 um}}\n"
      "controllers:\n  - {name: pid, type: pid, kp: 0.5, ki: 400 1/s, timing: sampled}\ncases: [1 um]\n",
      "t.yaml");
  const StageTravel t = stage_travel(s.plant.chain, s.plant.u_bar);
  const double d = 0.28e-6, k = 0.015, h_inf = 0.32 * d / k;
  EXPECT_NEAR(t.hi, d * 120 - h_inf * -std::expm1(-k * 120), 1e-12);
  EXPECT_NEAR(t.lo, -(d * 20 - h_inf * -std::expm1(-k * 20)), 1e-12);
  EXPECT_EQ(t.hi_limit, "amplifier.v_max = 120 V (the stroke there from rest)");
}

// A preload's turning points, and the h they leave: each piece of the history by
// the path function (checked against the exact solution in test_bouc_wen.cpp).
TEST(OperatingPoint, APreloadSetsTheStateAtRest) {
  PreloadSpec sine;
  sine.type = "sine";
  sine.amplitude = 60;
  sine.cycles = 3;
  sine.decay = true;
  EXPECT_EQ(preload_path(sine, 50), (std::vector<double>{0, 50, 110, -10, 90, 10, 70, 30, 50}));
  PreloadSpec path;
  path.type = "path";
  path.voltages = {80};
  EXPECT_EQ(preload_path(path, 50), (std::vector<double>{0, 80, 50}));
  EXPECT_EQ(preload_path(PreloadSpec{}, 50), (std::vector<double>{0, 50}));

  const Scenario s = load_scenario_text(
      "name: t\nplant: {type: stage_chain, rest: 50 V, preload: {type: path, voltages: [80 V]}}\n"
      "controllers:\n  - {name: pid, type: pid, kp: 0.5, ki: 400 1/s, timing: sampled}\ncases: [1 um]\n",
      "t.yaml");
  const BoucWenParams p;
  EXPECT_EQ(rest_h0(s.plant.chain), bouc_wen_h_after(p, bouc_wen_h_after(p, 0, 0, 80), 80, 50));
  // A conditioning sine centres the state: steps of both signs then settle within
  // 10 % of each other on hifi_table1 (the acceptance, at rest 50 V).
  Scenario h = load_scenario(example_file("hifi_table1.yaml"),
                             {"plant.rest=50 V", "plant.preload={type: sine, amplitude: 60 V, cycles: 8, decay: true}",
                              "cases=[-1 um, 1 um, -5 um, 5 um, -10 um, 10 um]"});
  h.controllers.resize(1);
  const auto runs = run_all(h);
  ASSERT_EQ(runs.size(), 6u);
  for (std::size_t i = 0; i < runs.size(); i += 2) {
    ASSERT_TRUE(runs[i].metrics.settled && runs[i + 1].metrics.settled) << runs[i].case_name;
    const double down = runs[i].metrics.settling_time_s, up = runs[i + 1].metrics.settling_time_s;
    EXPECT_LT(std::abs(down - up), 0.1 * std::max(down, up)) << runs[i].case_name;
  }
}

// With the inverse-Bouc-Wen feedforward the stage is linear about any rest: on the
// virgin curve at 50 V (h0 = 3.15 um) the two signs agree within 2 % (the copy
// starts at h0 and subtracts it, so it does not move the rest).
TEST(OperatingPoint, TheFeedforwardLinearisesAboutTheRest) {
  const std::vector<std::string> sets = {"plant.rest=50 V", "plant.inner_loop.feedforward=inverse_bouc_wen",
                                         "cases=[-5 um, 5 um]"};
  Scenario s = load_scenario(example_file("hifi_table1.yaml"), sets);
  s.controllers.resize(1);
  const auto runs = run_all(s);
  ASSERT_EQ(runs.size(), 2u);
  for (const auto& r : runs) {
    SCOPED_TRACE(r.case_name);
    EXPECT_EQ(r.status, "ok") << r.message;
    EXPECT_TRUE(r.metrics.settled);
  }
  const double down = runs[0].metrics.settling_time_s, up = runs[1].metrics.settling_time_s;
  EXPECT_LT(std::abs(down - up), 0.02 * std::max(down, up)) << down << " s against " << up << " s";
}

const std::string kChain =
    "name: t\n"              // line 1
    "plant:\n"               // line 2
    "  type: stage_chain\n"  // line 3
    "  rest: 50 V\n"         // line 4, value at col 9
    "  pzt:\n"               // line 5
    "    h0: 1 um\n"         // line 6, col 9
    "controllers:\n"         // line 7
    "  - {name: pid, type: pid, kp: 0.5, ki: 400 1/s, timing: sampled}\n"
    "cases:\n"
    "  - 500 nm\n";

TEST(OperatingPoint, TheKeysLoadAndTheirBadValuesAreErrors) {
  const Scenario s = load_scenario_text(kChain, "t.yaml");
  EXPECT_EQ(s.plant.chain.rest, 50.0);
  EXPECT_EQ(s.plant.chain.h0.value_or(0), 1e-6);
  EXPECT_EQ(rest_h0(s.plant.chain), 1e-6);
  EXPECT_EQ(error_of(with(kChain, "rest: 50 V", "rest: 130 V")),
            "t.yaml:4:9: error: plant.rest = 130 V violates amplifier.v_min <= rest <= amplifier.v_max (-20 V ... "
            "120 V)");
  EXPECT_EQ(error_of(with(kChain, "h0: 1 um", "h0: -7 um")),
            "t.yaml:6:9: error: plant.pzt.h0 = -7e-06 m violates |h0| <= (alpha d/(beta + gamma))^(1/n) = "
            "5.973333333333334e-06 m (the bound of the Bouc-Wen state)");
  EXPECT_EQ(error_of(with(kChain, "rest: 50 V", "rest: fifty")).substr(0, 28), "t.yaml:4:9: error: plant.res");
  EXPECT_EQ(error_of(with(kChain, "    h0: 1 um\n", "    h0: 1 um\n  preload: {type: path, voltages: [80 V]}\n")),
            "t.yaml:6:9: error: plant.pzt.h0 = 1e-06 m and preload.type = path both set the hysteretic state at "
            "rest: give one");
  const std::string pre = with(kChain, "  pzt:\n    h0: 1 um\n", "  preload:\n    type: sine\n    amplitude: 80 V\n");
  EXPECT_EQ(error_of(pre),
            "t.yaml:7:16: error: plant.preload.amplitude = 80 V violates amplifier.v_min <= rest +- "
            "amplitude <= amplifier.v_max (rest = 50 V, -20 V ... 120 V)");
  EXPECT_EQ(error_of(with(pre, "amplitude: 80 V", "amplitude: 10 V\n    voltages: [1 V]")),
            "t.yaml:8:5: error: plant.preload.voltages is not allowed here: it applies only with type: path");
  EXPECT_EQ(error_of(with(with(pre, "amplitude: 80 V", "voltages: [10 V, 130 V]"), "type: sine", "type: path")),
            "t.yaml:7:22: error: plant.preload.voltages[1] = 130 V violates amplifier.v_min <= voltage <= "
            "amplifier.v_max (-20 V ... 120 V)");
  // Without h0 or a preload the stage is demagnetised at rest: h0 = 0.
  const Scenario demag = load_scenario_text(with(kChain, "  pzt:\n    h0: 1 um\n", ""), "t.yaml");
  EXPECT_FALSE(demag.plant.chain.h0.has_value());
  EXPECT_EQ(rest_h0(demag.plant.chain), 0.0);
  // With preload type none it rests on its virgin curve: h after 0 -> 50 V.
  const Scenario virgin =
      load_scenario_text(with(kChain, "  pzt:\n    h0: 1 um\n", "  preload: {type: none}\n"), "t.yaml");
  EXPECT_FALSE(virgin.plant.chain.h0.has_value());
  const double k = 0.010 + 0.005, h_inf = 0.32 * 0.28e-6 / k;  // n = 1, h >= 0: dh/dV = alpha d - (beta + gamma) h
  EXPECT_NEAR(rest_h0(virgin.plant.chain), h_inf * -std::expm1(-k * 50.0), 1e-14);
}

}  // namespace
}  // namespace test_operating_point
}  // namespace pztsim::scenario::testing
