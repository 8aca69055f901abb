// --set PATH=VALUE options: applied to the YAML tree before validation, so the
// same checks apply, and errors name the option.

#include <gtest/gtest.h>

#include <numbers>

#include "scenario_test_util.hpp"

namespace pztsim::scenario::testing {
namespace {

TEST(SetOptions, OverrideValuesWithUnits) {
  const Scenario s = load_scenario_text(kMinimal, "t.yaml",
                                        {"plant.u_bar=10 um", "controllers[0].omega=\"320 Hz\"", "cases[0].step=-2 um",
                                         "output.file=out/x.h5", "solver.chatter.window=2 us", "seed=42"});
  EXPECT_EQ(s.plant.u_bar, 10e-6);
  EXPECT_DOUBLE_EQ(s.controllers[0].nsc.omega, 2 * std::numbers::pi * 320);
  ASSERT_EQ(s.cases.size(), 1u);
  EXPECT_EQ(s.cases[0].step, -2e-6);
  EXPECT_EQ(s.cases[0].name, "step_-2000nm");
  EXPECT_EQ(s.output.file, "out/x.h5");
  EXPECT_EQ(s.solver.chatter.window, 2e-6);
  EXPECT_EQ(s.seed, 42u);
}

TEST(SetOptions, ShorthandCaseEntryCanBeNamed) {
  const Scenario s = load_scenario_text(kMinimal, "t.yaml", {"cases[0].name=half_um"});
  EXPECT_EQ(s.cases[0].name, "half_um");
  EXPECT_EQ(s.cases[0].step, 500e-9);
}

TEST(SetOptions, ChangingTheTypeMakesTheOtherTypesKeysUnknown) {
  const Scenario s = load_scenario_text(kMinimal, "t.yaml", {"plant.type=plant1", "plant.tau0=1 ms"});
  EXPECT_EQ(s.plant.type, "plant1");
  EXPECT_EQ(s.plant.tau0, 1e-3);
  const std::string text = with(kMinimal, "  type: model35\n", "  type: model35\n  a1: -1e6\n");
  EXPECT_EQ(error_of(text, {"plant.type=plant1"}),
            "t.yaml:4:3: error: unknown key 'a1' in plant (type plant1); valid keys here: type, tau0, tau1, u_bar");
}

TEST(SetOptions, UnknownPathNamesTheOption) {
  EXPECT_EQ(error_of(kMinimal, {"controllers[0].omgea=3"}),
            "--set controllers[0].omgea=3: error: unknown key 'omgea' in controllers[0] (type nsc); did you mean "
            "'omega'?");
  EXPECT_EQ(error_of(kMinimal, {"solver.rtl=1e-8"}),
            "--set solver.rtl=1e-8: error: unknown key 'rtl' in solver; did you mean 'rtol'?");
  EXPECT_TRUE(contains(error_of(kMinimal, {"foo.bar=3"}),
                       "--set foo.bar=3: error: unknown key 'foo' at the top level; valid keys here: name,"));
  EXPECT_EQ(error_of(kMinimal, {"controllers[3].omega=3"}),
            "--set controllers[3].omega=3: error: cannot set controllers[3].omega: index 3 is out of range "
            "(controllers has 1 entry)");
  EXPECT_EQ(error_of(kMinimal, {"name.x=3"}),
            "--set name.x=3: error: cannot set name.x: name is a scalar, not a mapping");
}

TEST(SetOptions, BadValuesNameTheOption) {
  EXPECT_EQ(error_of(kMinimal, {"plant.u_bar=-1"}), "--set plant.u_bar=-1: error: plant.u_bar = -1 violates u_bar > 0");
  EXPECT_EQ(error_of(kMinimal, {"plant.u_bar=10 apples"}),
            "--set plant.u_bar=10 apples: error: plant.u_bar = \"10 apples\": unit 'apples' is not a length; "
            "accepted: m with prefixes p n u \u00b5 \u03bc m k M G (e.g. \"500 nm\", \"12.5 um\"), or a plain "
            "number in m");
  EXPECT_EQ(error_of(kMinimal, {"controllers[0].zeta=.nan"}),
            "--set controllers[0].zeta=.nan: error: controllers[0].zeta = .nan: NaN and infinity are not allowed");
  // A cross-field rule broken by the option is reported at the option.
  EXPECT_TRUE(contains(error_of(kMinimal, {"controllers[0].zeta=0.7"}),
                       "--set controllers[0].zeta=0.7: error: controllers[0].zeta = 0.7 violates (40)"));
  // ... and one that names a key of the file says which options were applied.
  EXPECT_TRUE(contains(error_of(kMinimal, {"controllers[0].omega=280 Hz"}),
                       "t.yaml:8:11: error: controllers[0].zeta = 0.785 violates (40)"));
  EXPECT_TRUE(contains(error_of(kMinimal, {"controllers[0].omega=280 Hz"}),
                       "increase zeta or omega (with --set controllers[0].omega=280 Hz)"));
  EXPECT_EQ(error_of(kMinimal, {"plant.u_bar"}),
            "--set plant.u_bar: error: expected PATH=VALUE, e.g. --set plant.u_bar=\"10 um\"");
  EXPECT_EQ(error_of(kMinimal, {"plant..u_bar=1"}),
            "--set plant..u_bar=1: error: bad path 'plant..u_bar': expected a key at position 7 (keys use "
            "[A-Za-z0-9_])");
  EXPECT_EQ(error_of(kMinimal, {"plant.u_bar=[1"}),
            "--set plant.u_bar=[1: error: malformed YAML value: end of sequence flow not found");
  EXPECT_EQ(error_of(kMinimal, {"plant.u_bar=1 um", "plant.u_bar=2 um"}),
            "--set plant.u_bar=2 um: error: plant.u_bar is set twice (also by --set plant.u_bar=1 um)");
  EXPECT_TRUE(contains(error_of(kMinimal, {"plant.u_bar=" + std::string(100, '[')}),
                       "--set plant.u_bar=" + std::string(100, '[') + ": error: nesting deeper than 64 levels"));
}

}  // namespace
}  // namespace pztsim::scenario::testing
