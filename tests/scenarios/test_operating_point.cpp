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
namespace {

// hifi_table1.yaml's NSC (sampled, estimated state, noise) on a stage resting at
// 50 V with h0 = 0: −5 µm and +5 µm both settle and stay, within 10 % of each
// other. At rest 0 V the −5 µm step ends on the amplifier's v_min (the virgin stage
// has about −4 µm of negative travel), which is what plant.rest is for.
TEST(OperatingPoint, StepsOfBothSignsSettleAboutAMidTravelRest) {
  const std::vector<std::string> sets = {"plant.rest=50 V", "plant.pzt.h0=0 m", "cases=[-5 um, 5 um]"};
  Scenario s = load_scenario(example_file("hifi_table1.yaml"), sets);
  s.controllers.resize(1);
  ASSERT_EQ(s.controllers[0].type, "nsc");
  const auto runs = run_all(s);
  ASSERT_EQ(runs.size(), 2u);
  for (const auto& r : runs) {
    SCOPED_TRACE(r.case_name);
    EXPECT_EQ(r.status, "ok") << r.message;
    EXPECT_TRUE(r.metrics.settled);
  }
  const double down = runs[0].metrics.settling_time_s, up = runs[1].metrics.settling_time_s;
  std::cout << "  settling: -5 um " << down * 1e3 << " ms, +5 um " << up * 1e3 << " ms\n";
  EXPECT_LT(std::abs(down - up), 0.1 * std::max(down, up)) << down << " s against " << up << " s";

  Scenario at_zero = load_scenario(example_file("hifi_table1.yaml"), {"cases=[-5 um]"});
  at_zero.controllers.resize(1);
  EXPECT_FALSE(run_all(at_zero).at(0).metrics.settled) << "the virgin stage at 0 V cannot reach -5 um";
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
  // Without h0 the stage rests on its virgin curve: h after 0 -> 50 V.
  const Scenario virgin = load_scenario_text(with(kChain, "  pzt:\n    h0: 1 um\n", ""), "t.yaml");
  EXPECT_FALSE(virgin.plant.chain.h0.has_value());
  const double k = 0.010 + 0.005, h_inf = 0.32 * 0.28e-6 / k;  // n = 1, h >= 0: dh/dV = alpha d - (beta + gamma) h
  EXPECT_NEAR(rest_h0(virgin.plant.chain), h_inf * -std::expm1(-k * 50.0), 1e-14);
}

}  // namespace
}  // namespace pztsim::scenario::testing
