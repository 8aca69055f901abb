// --set PATH=VALUE options: applied to the YAML tree before validation, so the
// same checks apply, and errors name the option.

#include <gtest/gtest.h>

#include <cstddef>
#include <numbers>

#include "models/flexure.hpp"
#include "scenario_test_util.hpp"
#include "scenarios/params.hpp"

namespace pztsim::scenario::testing {
namespace test_set_options {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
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

/// A stage_chain scenario that writes no chain key: the flexure has its default modes.
const std::string kBareChain =
    "name: sc\n"
    "plant: {type: stage_chain}\n"
    "controllers:\n"
    "  - {name: pid, type: pid, kp: 0.5, ki: 400}\n"
    "cases: [\"1 um\"]\n";

TEST(SetOptions, AnUnknownKeyBeforeAListIndexIsReportedWithTheClosestKey) {
  // The option does not create a mapping 'controller' to index: the key is unknown.
  EXPECT_EQ(error_of(kMinimal, {"controller[0].omega=300 Hz"}),
            "--set controller[0].omega=300 Hz: error: unknown key 'controller' at the top level; did you mean "
            "'controllers'?");
  EXPECT_EQ(error_of(kBareChain, {"plant.amplifer[0].gain=2"}),
            "--set plant.amplifer[0].gain=2: error: unknown key 'amplifer' in plant (type stage_chain); did you "
            "mean 'amplifier'?");
  EXPECT_EQ(error_of(kBareChain, {"plant.flexure.mode[0].frequency=4kHz"}),
            "--set plant.flexure.mode[0].frequency=4kHz: error: unknown key 'mode' in plant.flexure; did you mean "
            "'modes'?");
  // Which keys exist depends on the types: model35 has no flexure.
  EXPECT_EQ(error_of(kMinimal, {"plant.flexure.modes[0].frequency=4kHz"}),
            "--set plant.flexure.modes[0].frequency=4kHz: error: unknown key 'flexure' in plant (type model35); "
            "valid keys here: type, a1, a2, b_tilde, u_bar");
  // ... also when an earlier option chose the type.
  EXPECT_EQ(error_of(kBareChain, {"plant.type=model35", "plant.flexure.modes[0].frequency=4kHz"}),
            "--set plant.flexure.modes[0].frequency=4kHz: error: unknown key 'flexure' in plant (type model35); "
            "valid keys here: type, a1, a2, b_tilde, u_bar");
  // A section that does not apply is reported as the reader reports it in a file.
  EXPECT_EQ(error_of(kMinimal, {"controllers[0].observer.x[0]=1"}),
            "--set controllers[0].observer.x[0]=1: error: controllers[0].observer is not allowed here: it applies "
            "only with state_source: observer");
}

TEST(SetOptions, AnUnknownKeyWithoutAListIndexIsReportedWithTheClosestKey) {
  EXPECT_EQ(error_of(kBareChain, {"plant.amplifer.gain=2"}),
            "--set plant.amplifer.gain=2: error: unknown key 'amplifer' in plant (type stage_chain); did you mean "
            "'amplifier'?");
  EXPECT_EQ(error_of(kMinimal, {"solver.rtoll=1e-8"}),
            "--set solver.rtoll=1e-8: error: unknown key 'rtoll' in solver; did you mean 'rtol'?");
}

TEST(SetOptions, AnUnknownKeyOfTheFileIndexedByAnOptionIsReportedInTheFile) {
  // The file's key is the error (line 11), not the option that indexes it.
  EXPECT_EQ(error_of(kMinimal + "controller:\n  omega: 1\n", {"controller[0].omega=300 Hz"}),
            "t.yaml:11:1: error: unknown key 'controller' at the top level; did you mean 'controllers'?");
}

TEST(SetOptions, AnIndexIntoAKeyThatIsNotAList) {
  EXPECT_EQ(error_of(kMinimal, {"plant.u_bar[0]=1 um"}),
            "--set plant.u_bar[0]=1 um: error: cannot set plant.u_bar[0]: plant.u_bar is a length, not a list");
  EXPECT_EQ(error_of(kMinimal, {"solver[0].rtol=1e-8"}),
            "--set solver[0].rtol=1e-8: error: cannot set solver[0].rtol: solver is a section, not a list");
  EXPECT_EQ(error_of(kMinimal, {"plant[0].u_bar=1 um"}),
            "--set plant[0].u_bar=1 um: error: cannot set plant[0].u_bar: plant is a mapping, not a list");
}

TEST(SetOptions, AListTheFileDoesNotWriteIsFirstFilledWithItsDefaultEntries) {
  const FlexureParams defaults;
  ASSERT_GE(defaults.modes.size(), 2u);
  const Scenario s = load_scenario_text(kBareChain, "sc.yaml", {"plant.flexure.modes[0].frequency=4kHz"});
  const auto& modes = s.plant.chain.flexure.modes;
  ASSERT_EQ(modes.size(), defaults.modes.size());
  EXPECT_EQ(modes[0].frequency_hz, 4000.0);
  EXPECT_EQ(modes[0].damping, defaults.modes[0].damping);
  EXPECT_EQ(modes[0].gain, defaults.modes[0].gain);
  for (std::size_t i = 1; i < modes.size(); ++i) {
    EXPECT_EQ(modes[i].frequency_hz, defaults.modes[i].frequency_hz) << i;
    EXPECT_EQ(modes[i].damping, defaults.modes[i].damping) << i;
    EXPECT_EQ(modes[i].gain, defaults.modes[i].gain) << i;
  }
  // The same as writing the default list with the one change into the file.
  Scenario expected = load_scenario_text(kBareChain, "sc.yaml");
  expected.plant.chain.flexure.modes[0].frequency_hz = 4000.0;
  EXPECT_TRUE(equivalent(s, expected));
  EXPECT_TRUE(contains(resolved_yaml(s), "      - frequency: 4000  # Hz\n"));
}

TEST(SetOptions, SeveralOptionsIntoOneDefaultListAndAfterATypeOption) {
  const Scenario s = load_scenario_text(with(kBareChain, "type: stage_chain", "type: plant1"), "t.yaml",
                                        {"plant.type=stage_chain", "plant.flexure.modes[1].damping=0.05",
                                         "plant.flexure.modes[0].gain=0.9", "plant.flexure.modes[1].gain=0.1"});
  const FlexureParams defaults;
  const auto& modes = s.plant.chain.flexure.modes;
  ASSERT_EQ(modes.size(), defaults.modes.size());
  EXPECT_EQ(modes[0].frequency_hz, defaults.modes[0].frequency_hz);
  EXPECT_EQ(modes[0].gain, 0.9);
  EXPECT_EQ(modes[1].damping, 0.05);
  EXPECT_EQ(modes[1].gain, 0.1);
}

TEST(SetOptions, AnIndexIntoADefaultListMustExist) {
  EXPECT_EQ(error_of(kBareChain, {"plant.flexure.modes[2].frequency=4kHz"}),
            "--set plant.flexure.modes[2].frequency=4kHz: error: cannot set plant.flexure.modes[2].frequency: "
            "index 2 is out of range (plant.flexure.modes has 2 entries)");
  // A list of numbers is empty by default.
  EXPECT_EQ(error_of(kMinimal, {"controllers[0].interim_rho[0]=2"}),
            "--set controllers[0].interim_rho[0]=2: error: cannot set controllers[0].interim_rho[0]: index 0 is out "
            "of range (controllers[0].interim_rho has 0 entries)");
}

TEST(SetOptions, AnErrorInADefaultListEntryNamesTheOption) {
  EXPECT_EQ(error_of(kBareChain, {"plant.flexure.modes[1].damping=-1"}),
            "--set plant.flexure.modes[1].damping=-1: error: plant.flexure.modes[1].damping = -1 violates damping > 0");
  // Replacing a whole entry of the default list: its keys are required.
  EXPECT_EQ(error_of(kBareChain, {"plant.flexure.modes[0]={frequency: 3 kHz}"}),
            "--set plant.flexure.modes[0]={frequency: 3 kHz}: error: missing required key "
            "'plant.flexure.modes[0].damping'");
}

}  // namespace
}  // namespace test_set_options
}  // namespace pztsim::scenario::testing
