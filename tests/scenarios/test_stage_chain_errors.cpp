// Bad parameters of the stage_chain plant (and of what goes with it: the open_loop
// controller, design_model fit: plant, the new units) are scenario errors. Each test
// asserts the whole message: t.yaml:LINE:COL of the offending value (of the key for
// a key that is not allowed, of the enclosing mapping for a missing key), the key
// path, the value and the rule.

#include <gtest/gtest.h>

#include <string>

#include "scenario_test_util.hpp"

namespace pztsim::scenario::testing {
namespace test_stage_chain_errors {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

/// A valid stage_chain scenario with every chain key written out, one per line, so
/// that a test changes one line and knows the position of the value.
const std::string kChain =
    "name: t\n"                                               // line 1
    "plant:\n"                                                // line 2
    "  type: stage_chain\n"                                   // line 3
    "  amplifier:\n"                                          // line 4
    "    gain: 10\n"                                          // line 5, value at col 11
    "    bandwidth: 4.97 kHz\n"                               // line 6, col 16
    "    current_limit: 0.3 A\n"                              // line 7, col 20
    "    capacitance: 3 uF\n"                                 // line 8, col 18
    "    v_min: -20 V\n"                                      // line 9, col 12
    "    v_max: 120 V\n"                                      // line 10, col 12
    "  pzt:\n"                                                // line 11
    "    d: 0.28 um/V\n"                                      // line 12, col 8
    "    alpha: 0.32\n"                                       // line 13, col 12
    "    beta: 0.01 1/V\n"                                    // line 14, col 11
    "    gamma: 0.005 1/V\n"                                  // line 15, col 12
    "    n: 1\n"                                              // line 16, col 8
    "  flexure:\n"                                            // line 17
    "    modes:\n"                                            // line 18
    "      - frequency: 2.5 kHz\n"                            // line 19, mapping at col 9, value at col 20
    "        damping: 0.02\n"                                 // line 20, col 18
    "        gain: 0.97\n"                                    // line 21, col 15
    "      - {frequency: 8 kHz, damping: 0.02, gain: 0.03}\n"  // line 22, values at cols 21, 37, 49
    "  sensor:\n"                                             // line 23
    "    bandwidth: 4.97 kHz\n"                               // line 24, col 16
    "    noise: 4.7 nm\n"                                     // line 25, col 12
    "    adc_bits: 16\n"                                      // line 26, col 15
    "    adc_min: -15 um\n"                                   // line 27, col 14
    "    adc_max: 15 um\n"                                    // line 28, col 14
    "    delay_samples: 0\n"                                  // line 29, col 20
    "  dac:\n"                                                // line 30
    "    bits: 16\n"                                          // line 31, col 11
    "    min: -15 um\n"                                       // line 32, col 10
    "    max: 15 um\n"                                        // line 33, col 10
    "    delay_samples: 1\n"                                  // line 34, col 20
    "  inner_loop:\n"                                         // line 35
    "    type: integral_notch\n"                              // line 36, col 11
    "controllers:\n"                                          // line 37
    "  - name: pid\n"                                         // line 38
    "    type: pid\n"                                         // line 39
    "    kp: 0.5\n"                                           // line 40
    "    ki: 400 1/s\n"                                       // line 41
    "    timing: sampled\n"                                   // line 42
    "cases:\n"                                                // line 43
    "  - 500 nm\n"                                            // line 44
    "sampling:\n"                                             // line 45
    "  rate: 20 kHz\n";                                       // line 46, col 9

/// The controllers and cases of kChain replaced by one open_loop controller that
/// drives the amplifier, over two periods of its 1 Hz sine.
const std::string kOpenLoopPart =
    "controllers:\n"                                               // line 37
    "  - name: ol\n"                                               // line 38
    "    type: open_loop\n"                                        // line 39
    "    input: amplifier\n"                                       // line 40, col 12
    "    sine: {offset: 5 V, amplitude: 6.9 V, frequency: 1 Hz}\n"  // line 41, mapping at col 11
    "cases:\n"                                                     // line 42
    "  - name: sine\n"                                             // line 43, mapping at col 5
    "duration: 2 s\n";                                             // line 44, col 11

std::string open_loop_chain() {
  const auto at = kChain.find("controllers:\n");
  return kChain.substr(0, at) + kOpenLoopPart;
}

/// "t.yaml:LINE:COL: error: MESSAGE".
std::string at(int line, int col, const std::string& message) {
  return "t.yaml:" + std::to_string(line) + ":" + std::to_string(col) + ": error: " + message;
}

TEST(StageChainErrors, TheBaseScenariosLoad) {
  // Every other test breaks exactly one rule of these.
  Scenario s;
  ASSERT_NO_THROW(s = load_scenario_text(kChain, "t.yaml"));
  EXPECT_EQ(s.plant.type, "stage_chain");
  EXPECT_EQ(s.plant.chain.amplifier.c_p, 3e-6);
  EXPECT_EQ(s.plant.chain.pzt.beta, 0.01);
  ASSERT_EQ(s.plant.chain.flexure.modes.size(), 2u);
  EXPECT_EQ(s.plant.chain.flexure.modes[1].frequency_hz, 8000.0);
  EXPECT_EQ(s.sample_rate, 20e3);
  ASSERT_NO_THROW(s = load_scenario_text(open_loop_chain(), "t.yaml"));
  EXPECT_EQ(s.controllers[0].open_loop.input, "amplifier");
  EXPECT_EQ(s.controllers[0].open_loop.amplitude, 6.9);
}

// ---------------------------------------------------------------------------------
// amplifier
// ---------------------------------------------------------------------------------

TEST(StageChainErrors, AmplifierCapacitanceMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "capacitance: 3 uF", "capacitance: 0")),
            at(8, 18, "plant.amplifier.capacitance = 0 violates capacitance > 0"));
  EXPECT_EQ(error_of(with(kChain, "capacitance: 3 uF", "capacitance: -3 uF")),
            at(8, 18, "plant.amplifier.capacitance = \"-3 uF\" (= -3e-06 F) violates capacitance > 0"));
}

TEST(StageChainErrors, AmplifierBandwidthMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "    bandwidth: 4.97 kHz\n    current", "    bandwidth: 0\n    current")),
            at(6, 16, "plant.amplifier.bandwidth = 0 violates bandwidth > 0"));
  EXPECT_EQ(error_of(with(kChain, "    bandwidth: 4.97 kHz\n    current", "    bandwidth: -5 kHz\n    current")),
            at(6, 16, "plant.amplifier.bandwidth = \"-5 kHz\" (= -5000 Hz) violates bandwidth > 0"));
}

TEST(StageChainErrors, AmplifierCurrentLimitMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "current_limit: 0.3 A", "current_limit: 0 A")),
            at(7, 20, "plant.amplifier.current_limit = \"0 A\" (= 0 A) violates current_limit > 0"));
  EXPECT_EQ(error_of(with(kChain, "current_limit: 0.3 A", "current_limit: -0.3")),
            at(7, 20, "plant.amplifier.current_limit = -0.3 violates current_limit > 0"));
}

TEST(StageChainErrors, AmplifierVMaxMustExceedVMin) {
  EXPECT_EQ(error_of(with(kChain, "v_max: 120 V", "v_max: -20 V")),
            at(10, 12, "plant.amplifier.v_max = -20 V violates v_max > v_min = -20 V"));
  EXPECT_EQ(error_of(with(with(kChain, "v_max: 120 V", "v_max: 10 V"), "v_min: -20 V", "v_min: 50 V")),
            at(10, 12, "plant.amplifier.v_max = 10 V violates v_max > v_min = 50 V"));
}

TEST(StageChainErrors, AmplifierGainMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "gain: 10\n", "gain: 0\n")),
            at(5, 11, "plant.amplifier.gain = 0 violates gain > 0"));
}

// ---------------------------------------------------------------------------------
// pzt (Bouc-Wen)
// ---------------------------------------------------------------------------------

TEST(StageChainErrors, PztBetaBelowAbsGamma) {
  const std::string small_beta = with(kChain, "beta: 0.01 1/V", "beta: 0.004 1/V");
  EXPECT_EQ(error_of(small_beta),
            at(14, 11, "plant.pzt.beta = 0.004 1/V violates beta >= |gamma| = 0.005 1/V (a bounded, passive loop)"));
  // With gamma < 0, beta < |gamma| means beta + gamma < 0 too: that rule is reported
  // first, still at beta and naming gamma.
  EXPECT_EQ(error_of(with(kChain, "gamma: 0.005 1/V", "gamma: -0.02 1/V")),
            at(14, 11, "plant.pzt.beta = 0.01 1/V violates beta + gamma > 0 (gamma = -0.02 1/V)"));
  // beta = |gamma| is allowed.
  EXPECT_NO_THROW(load_scenario_text(with(kChain, "beta: 0.01 1/V", "beta: 0.005 1/V"), "t.yaml"));
  EXPECT_NO_THROW(load_scenario_text(
      with(with(kChain, "gamma: 0.005 1/V", "gamma: -0.01 1/V"), "beta: 0.01 1/V", "beta: 0.02 1/V"), "t.yaml"));
}

TEST(StageChainErrors, PztBetaPlusGammaMustBePositive) {
  // beta = -gamma: beta >= |gamma| holds, beta + gamma = 0 does not.
  const std::string text =
      with(with(kChain, "beta: 0.01 1/V", "beta: 0.005 1/V"), "gamma: 0.005 1/V", "gamma: -0.005 1/V");
  EXPECT_EQ(error_of(text), at(14, 11, "plant.pzt.beta = 0.005 1/V violates beta + gamma > 0 (gamma = -0.005 1/V)"));
  EXPECT_EQ(error_of(with(kChain, "beta: 0.01 1/V", "beta: -0.01 1/V")),
            at(14, 11, "plant.pzt.beta = -0.01 1/V violates beta + gamma > 0 (gamma = 0.005 1/V)"));
}

TEST(StageChainErrors, PztAlphaMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "alpha: 0.32", "alpha: 0")), at(13, 12, "plant.pzt.alpha = 0 violates alpha > 0"));
  EXPECT_EQ(error_of(with(kChain, "alpha: 0.32", "alpha: -0.32")),
            at(13, 12, "plant.pzt.alpha = -0.32 violates alpha > 0"));
}

TEST(StageChainErrors, PztDMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "d: 0.28 um/V", "d: 0")), at(12, 8, "plant.pzt.d = 0 violates d > 0"));
  EXPECT_EQ(error_of(with(kChain, "d: 0.28 um/V", "d: -0.28 um/V")),
            at(12, 8, "plant.pzt.d = \"-0.28 um/V\" (= -2.8e-07 m/V) violates d > 0"));
}

TEST(StageChainErrors, PztNMustBeAtLeastOne) {
  EXPECT_EQ(error_of(with(kChain, "    n: 1\n", "    n: 0.5\n")), at(16, 8, "plant.pzt.n = 0.5 violates n >= 1"));
  EXPECT_EQ(error_of(with(kChain, "    n: 1\n", "    n: 0\n")), at(16, 8, "plant.pzt.n = 0 violates n >= 1"));
}

TEST(StageChainErrors, PztAlphaOfOneOrMoreMakesTheDefaultKpHatNonPositive) {
  // k_p_hat defaults to gain * d * (1 - alpha); with alpha >= 1 and no k_p_hat the
  // inner loop's gain would be <= 0: a scenario error at alpha, nothing run.
  for (const std::string alpha : {"1", "1.2"}) {
    SCOPED_TRACE(alpha);
    const std::string e = error_of(with(kChain, "alpha: 0.32", "alpha: " + alpha));
    EXPECT_TRUE(contains(e, "t.yaml:13:12: error: plant.pzt.alpha = " + alpha + " violates alpha < 1 when "
                            "inner_loop.k_p_hat is not given"))
        << e;
  }
  // With k_p_hat given the rule does not apply.
  const std::string ok = with(with(kChain, "alpha: 0.32", "alpha: 1.2"), "  inner_loop:\n",
                              "  inner_loop:\n    k_p_hat: 1 um/V\n");
  EXPECT_NO_THROW(load_scenario_text(ok, "t.yaml"));
}

/// kChain without the line that starts with `drop` and with `from` replaced by `to`.
std::string without_line(const std::string& drop, const std::string& from, const std::string& to) {
  std::string text = kChain;
  const auto at_line = text.find(drop);
  EXPECT_NE(at_line, std::string::npos) << drop;
  if (at_line != std::string::npos) text.erase(at_line, text.find('\n', at_line) + 1 - at_line);
  return with(text, from, to);
}

TEST(StageChainErrors, CrossFieldRuleWithADefaultSidePointsAtTheWrittenValue) {
  // Only one side of a two-key rule is written, the other keeps its default: the
  // error must point at the value in the file and name it, not at the enclosing
  // section with the key that is not in the file.
  struct Case {
    std::string text, buggy, expected;  // buggy: what an earlier version printed
  };
  const Case cases[] = {
      {without_line("    v_max:", "v_min: -20 V", "v_min: 130 V"),
       at(5, 5, "plant.amplifier.v_max = 120 V violates v_max > v_min = 130 V"),
       "t.yaml:9:12: error: plant.amplifier.v_min = "},
      {without_line("    beta:", "gamma: 0.005 1/V", "gamma: 0.02 1/V"),
       at(12, 5, "plant.pzt.beta = 0.01 1/V violates beta >= |gamma| = 0.02 1/V (a bounded, passive loop)"),
       "t.yaml:14:12: error: plant.pzt.gamma = "},
      {without_line("    beta:", "gamma: 0.005 1/V", "gamma: -0.02 1/V"),
       at(12, 5, "plant.pzt.beta = 0.01 1/V violates beta + gamma > 0 (gamma = -0.02 1/V)"),
       "t.yaml:14:12: error: plant.pzt.gamma = "},
      {without_line("    adc_max:", "adc_min: -15 um", "adc_min: 20 um"),
       at(24, 5, "plant.sensor.adc_max = 1.5e-05 m violates adc_max > adc_min = 2e-05 m"),
       "t.yaml:27:14: error: plant.sensor.adc_min = "},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e, c.buggy);
    EXPECT_TRUE(contains(e, c.expected)) << e;
  }
}

// ---------------------------------------------------------------------------------
// sensor
// ---------------------------------------------------------------------------------

TEST(StageChainErrors, SensorBandwidthMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "    bandwidth: 4.97 kHz\n    noise", "    bandwidth: 0 Hz\n    noise")),
            at(24, 16, "plant.sensor.bandwidth = \"0 Hz\" (= 0 Hz) violates bandwidth > 0"));
}

TEST(StageChainErrors, SensorNoiseMustNotBeNegative) {
  EXPECT_EQ(error_of(with(kChain, "noise: 4.7 nm", "noise: -1 nm")),
            at(25, 12, "plant.sensor.noise = \"-1 nm\" (= -1e-09 m) violates noise >= 0"));
  EXPECT_NO_THROW(load_scenario_text(with(kChain, "noise: 4.7 nm", "noise: 0 m"), "t.yaml"));
}

TEST(StageChainErrors, SensorAdcBitsFromOneToThirtyTwo) {
  EXPECT_EQ(error_of(with(kChain, "adc_bits: 16", "adc_bits: 33")),
            at(26, 15, "plant.sensor.adc_bits = 33 violates 1 <= adc_bits <= 32"));
  EXPECT_EQ(error_of(with(kChain, "adc_bits: 16", "adc_bits: 0")),
            at(26, 15, "plant.sensor.adc_bits = 0 violates 1 <= adc_bits <= 32"));
  EXPECT_EQ(error_of(with(kChain, "adc_bits: 16", "adc_bits: 12.5")),
            at(26, 15, "plant.sensor.adc_bits = 12.5: expected an integer in [-2147483648, 2147483647]"));
}

TEST(StageChainErrors, SensorAdcMaxMustExceedAdcMin) {
  EXPECT_EQ(error_of(with(kChain, "adc_max: 15 um", "adc_max: -15 um")),
            at(28, 14, "plant.sensor.adc_max = -1.5e-05 m violates adc_max > adc_min = -1.5e-05 m"));
  EXPECT_EQ(error_of(with(kChain, "adc_max: 15 um", "adc_max: -20 um")),
            at(28, 14, "plant.sensor.adc_max = -2e-05 m violates adc_max > adc_min = -1.5e-05 m"));
}

TEST(StageChainErrors, SensorDelaySamplesAtMostSixtyFour) {
  EXPECT_EQ(error_of(with(kChain, "delay_samples: 0", "delay_samples: 65")),
            at(29, 20, "plant.sensor.delay_samples = 65 violates 0 <= delay_samples <= 64"));
  EXPECT_NO_THROW(load_scenario_text(with(kChain, "delay_samples: 0", "delay_samples: 64"), "t.yaml"));
}

// ---------------------------------------------------------------------------------
// flexure
// ---------------------------------------------------------------------------------

TEST(StageChainErrors, FlexureModeDampingMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "damping: 0.02\n", "damping: 0\n")),
            at(20, 18, "plant.flexure.modes[0].damping = 0 violates damping > 0"));
  EXPECT_EQ(error_of(with(kChain, "damping: 0.02, gain", "damping: -0.02, gain")),
            at(22, 37, "plant.flexure.modes[1].damping = -0.02 violates damping > 0"));
}

TEST(StageChainErrors, FlexureModeFrequencyMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "frequency: 8 kHz", "frequency: 0 Hz")),
            at(22, 21, "plant.flexure.modes[1].frequency = \"0 Hz\" (= 0 Hz) violates frequency > 0"));
  EXPECT_EQ(error_of(with(kChain, "frequency: 2.5 kHz", "frequency: -2.5 kHz")),
            at(19, 20, "plant.flexure.modes[0].frequency = \"-2.5 kHz\" (= -2500 Hz) violates frequency > 0"));
}

TEST(StageChainErrors, FlexureModesMustNotBeEmpty) {
  const std::string modes =
      "    modes:\n"
      "      - frequency: 2.5 kHz\n"
      "        damping: 0.02\n"
      "        gain: 0.97\n"
      "      - {frequency: 8 kHz, damping: 0.02, gain: 0.03}\n";
  EXPECT_EQ(error_of(with(kChain, modes, "    modes: []\n")),
            at(18, 12, "plant.flexure.modes needs at least 1 entry, has 0"));
}

TEST(StageChainErrors, FlexureModeMissingARequiredKey) {
  EXPECT_EQ(error_of(with(kChain, "        gain: 0.97\n", "")),
            at(19, 9, "missing required key 'plant.flexure.modes[0].gain'"));
  EXPECT_EQ(error_of(with(kChain, "{frequency: 8 kHz, damping: 0.02, ", "{frequency: 8 kHz, ")),
            at(22, 9, "missing required key 'plant.flexure.modes[1].damping'"));
  EXPECT_EQ(error_of(with(kChain, "      - frequency: 2.5 kHz\n        damping", "      - damping")),
            at(19, 9, "missing required key 'plant.flexure.modes[0].frequency'"));
}

// ---------------------------------------------------------------------------------
// dac, sampling
// ---------------------------------------------------------------------------------

TEST(StageChainErrors, DacBitsAtMostThirtyTwo) {
  EXPECT_EQ(error_of(with(kChain, "    bits: 16\n", "    bits: 33\n")),
            at(31, 11, "plant.dac.bits = 33 violates 1 <= bits <= 32"));
  EXPECT_EQ(error_of(with(kChain, "    max: 15 um\n", "    max: -15 um\n")),
            at(33, 10, "plant.dac.max = -1.5e-05 m violates max > min = -1.5e-05 m"));
  EXPECT_EQ(error_of(with(kChain, "delay_samples: 1", "delay_samples: 65")),
            at(34, 20, "plant.dac.delay_samples = 65 violates 0 <= delay_samples <= 64"));
}

TEST(StageChainErrors, SamplingRateMustBePositive) {
  EXPECT_EQ(error_of(with(kChain, "rate: 20 kHz", "rate: 0")), at(46, 9, "sampling.rate = 0 violates rate > 0"));
  EXPECT_EQ(error_of(with(kChain, "rate: 20 kHz", "rate: -20 kHz")),
            at(46, 9, "sampling.rate = \"-20 kHz\" (= -20000 Hz) violates rate > 0"));
}

// ---------------------------------------------------------------------------------
// units of the new kinds
// ---------------------------------------------------------------------------------

const std::string kPrefixes = "prefixes p n u \u00b5 \u03bc m k M G";

TEST(StageChainErrors, WrongUnitNamesTheAcceptedUnits) {
  EXPECT_EQ(error_of(with(kChain, "capacitance: 3 uF", "capacitance: 3 um")),
            at(8, 18, "plant.amplifier.capacitance = \"3 um\": unit 'um' is not a capacitance; accepted: F with " +
                          kPrefixes + " (e.g. \"3 uF\"), or a plain number in F"));
  EXPECT_EQ(error_of(with(kChain, "current_limit: 0.3 A", "current_limit: 0.3 V")),
            at(7, 20, "plant.amplifier.current_limit = \"0.3 V\": unit 'V' is not a current; accepted: A with " +
                          kPrefixes + " (e.g. \"0.3 A\", \"300 mA\"), or a plain number in A"));
  EXPECT_EQ(error_of(with(kChain, "v_max: 120 V", "v_max: 120 mA")),
            at(10, 12, "plant.amplifier.v_max = \"120 mA\": unit 'mA' is not a voltage; accepted: V with " +
                           kPrefixes + " (e.g. \"120 V\", \"500 mV\"), or a plain number in V"));
  EXPECT_EQ(error_of(with(kChain, "d: 0.28 um/V", "d: 0.28 um")),
            at(12, 8, "plant.pzt.d = \"0.28 um\": unit 'um' is not a length per volt; accepted: m/V with " +
                          kPrefixes + " on m (e.g. \"0.28 um/V\"), or a plain number in m/V"));
  EXPECT_EQ(error_of(with(kChain, "beta: 0.01 1/V", "beta: 0.01 V")),
            at(14, 11, "plant.pzt.beta = \"0.01 V\": unit 'V' is not an inverse voltage; accepted: 1/V "
                       "(e.g. \"0.01 1/V\"), or a plain number in 1/V"));
  EXPECT_EQ(error_of(with(kChain, "noise: 4.7 nm", "noise: 4.7 nV")),
            at(25, 12, "plant.sensor.noise = \"4.7 nV\": unit 'nV' is not a length; accepted: m with " + kPrefixes +
                           " (e.g. \"500 nm\", \"12.5 um\"), or a plain number in m"));
  // The accepted spellings convert exactly.
  const Scenario s = load_scenario_text(
      with(with(with(with(kChain, "capacitance: 3 uF", "capacitance: 3000 nF"), "current_limit: 0.3 A",
                     "current_limit: 300 mA"),
                "d: 0.28 um/V", "d: 280 nm/V"),
           "v_max: 120 V", "v_max: 0.12 kV"),
      "t.yaml");
  EXPECT_DOUBLE_EQ(s.plant.chain.amplifier.c_p, 3e-6);
  EXPECT_DOUBLE_EQ(s.plant.chain.amplifier.i_max, 0.3);
  EXPECT_DOUBLE_EQ(s.plant.chain.pzt.d, 0.28e-6);
  EXPECT_DOUBLE_EQ(s.plant.chain.amplifier.v_max, 120);
}

// ---------------------------------------------------------------------------------
// amplifier: peak current and output resistance
// ---------------------------------------------------------------------------------

/// kChain with `lines` (each "    key: value\n") written after current_limit (line 7):
/// the first of them is line 8.
std::string with_after_current_limit(const std::string& lines) {
  return with(kChain, "    current_limit: 0.3 A\n", "    current_limit: 0.3 A\n" + lines);
}

TEST(StageChainErrors, AmplifierPeakCurrentMustExceedTheCurrentLimit) {
  EXPECT_EQ(error_of(with_after_current_limit("    peak_current: 0.2 A\n")),
            at(8, 19, "plant.amplifier.peak_current = 0.2 A violates peak_current > current_limit = 0.3 A"));
  EXPECT_EQ(error_of(with_after_current_limit("    peak_current: 300 mA\n")),
            at(8, 19, "plant.amplifier.peak_current = 0.3 A violates peak_current > current_limit = 0.3 A"));
  EXPECT_EQ(error_of(with_after_current_limit("    peak_current: 0\n")),
            at(8, 19, "plant.amplifier.peak_current = 0 violates peak_current > 0"));
  EXPECT_EQ(error_of(with_after_current_limit("    peak_current: 2 V\n")),
            at(8, 19, "plant.amplifier.peak_current = \"2 V\": unit 'V' is not a current; accepted: A with " +
                          kPrefixes + " (e.g. \"0.3 A\", \"300 mA\"), or a plain number in A"));
  // Written on the command line: the same rule, at --set.
  EXPECT_EQ(error_of(kChain, {"plant.amplifier.peak_current=0.1 A"}),
            "--set plant.amplifier.peak_current=0.1 A: error: plant.amplifier.peak_current = 0.1 A violates "
            "peak_current > current_limit = 0.3 A");
}

TEST(StageChainErrors, AmplifierPeakDurationMustBePositiveAndNeedsAPeakCurrent) {
  EXPECT_EQ(error_of(with_after_current_limit("    peak_current: 2 A\n    peak_duration: 0 ms\n")),
            at(9, 20, "plant.amplifier.peak_duration = \"0 ms\" (= 0 s) violates peak_duration > 0"));
  EXPECT_EQ(error_of(with_after_current_limit("    peak_current: 2 A\n    peak_duration: -5e-3\n")),
            at(9, 20, "plant.amplifier.peak_duration = -5e-3 violates peak_duration > 0"));
  EXPECT_EQ(error_of(with_after_current_limit("    peak_duration: 5 ms\n")),
            at(8, 5, "plant.amplifier.peak_duration is not allowed here: it applies only with peak_current"));
}

TEST(StageChainErrors, AmplifierOutputResistanceMustBePositiveAndExcludesTheBandwidth) {
  // kChain writes bandwidth (line 6): output_resistance there instead.
  const auto resistance = [](const std::string& value) {
    return with(kChain, "    bandwidth: 4.97 kHz\n    current", "    output_resistance: " + value + "\n    current");
  };
  EXPECT_EQ(error_of(resistance("-10 Ohm")),
            at(6, 24, "plant.amplifier.output_resistance = \"-10 Ohm\" (= -10 Ohm) violates output_resistance > 0"));
  EXPECT_EQ(error_of(resistance("0")), at(6, 24, "plant.amplifier.output_resistance = 0 violates output_resistance > 0"));
  EXPECT_EQ(error_of(resistance("10 V")),
            at(6, 24,
               "plant.amplifier.output_resistance = \"10 V\": unit 'V' is not a resistance; accepted: Ohm, \u03a9 or "
               "\u2126 with " +
                   kPrefixes + " (e.g. \"10 Ohm\", \"2.2 kOhm\"), or a plain number in Ohm"));
  EXPECT_EQ(error_of(resistance("10 ohm")),
            at(6, 24,
               "plant.amplifier.output_resistance = \"10 ohm\": unit 'ohm' is not a resistance; accepted: Ohm, \u03a9 "
               "or \u2126 with " +
                   kPrefixes + " (e.g. \"10 Ohm\", \"2.2 kOhm\"), or a plain number in Ohm; did you mean 'Ohm'?"));
  // Both: the bandwidth is the one not allowed.
  EXPECT_EQ(error_of(with_after_current_limit("    output_resistance: 10 Ohm\n")),
            at(6, 5,
               "plant.amplifier.bandwidth is not allowed here: output_resistance is given and sets the bandwidth "
               "1/(2 pi R_out C_p)"));
}

TEST(StageChainErrors, AmplifierPeakAndOutputResistanceLoadAndRoundTrip) {
  const std::string text =
      with(with_after_current_limit("    peak_current: 2 A\n    peak_duration: 5 ms\n"),
           "    bandwidth: 4.97 kHz\n    current", "    output_resistance: \"10.5 \u03a9\"\n    current");
  const Scenario s = load_scenario_text(text, "t.yaml");
  const auto& a = s.plant.chain.amplifier;
  ASSERT_TRUE(a.i_peak.has_value());
  EXPECT_EQ(*a.i_peak, 2.0);
  EXPECT_EQ(a.t_peak, 5e-3);
  ASSERT_TRUE(a.r_out.has_value());
  EXPECT_EQ(*a.r_out, 10.5);
  const std::string yaml = resolved_yaml(s);
  EXPECT_TRUE(contains(yaml,
                       "  amplifier:\n    gain: 10\n    output_resistance: 10.5  # Ohm\n    current_limit: 0.3  # A\n"
                       "    peak_current: 2  # A\n    peak_duration: 0.005  # s\n    capacitance: 3e-06  # F\n"))
      << yaml;  // no bandwidth
  const Scenario back = load_scenario_text(yaml, "resolved.yaml");
  EXPECT_EQ(back.plant.chain.amplifier.i_peak, a.i_peak);
  EXPECT_EQ(back.plant.chain.amplifier.t_peak, a.t_peak);
  EXPECT_EQ(back.plant.chain.amplifier.r_out, a.r_out);
  // Without them (kChain): none in the resolved file, the defaults kept.
  const Scenario d = load_scenario_text(kChain, "t.yaml");
  EXPECT_FALSE(d.plant.chain.amplifier.i_peak.has_value());
  EXPECT_FALSE(d.plant.chain.amplifier.r_out.has_value());
  EXPECT_EQ(d.plant.chain.amplifier.t_peak, 5e-3);
  const std::string plain = resolved_yaml(d);
  EXPECT_FALSE(contains(plain, "peak_")) << plain;
  EXPECT_FALSE(contains(plain, "output_resistance")) << plain;
  EXPECT_TRUE(contains(plain,
                       "  amplifier:\n    gain: 10\n    bandwidth: 4970  # Hz\n    current_limit: 0.3  # A\n"
                       "    capacitance: 3e-06  # F\n"))
      << plain;
}

// ---------------------------------------------------------------------------------
// inner_loop
// ---------------------------------------------------------------------------------

TEST(StageChainErrors, InnerLoopUnknownType) {
  EXPECT_EQ(error_of(with(kChain, "type: integral_notch", "type: pi")),
            at(36, 11, "plant.inner_loop.type = pi is not a known type; valid: integral_notch, integral_irc, none"));
  EXPECT_EQ(error_of(with(kChain, "type: integral_notch", "type: integral-notch")),
            at(36, 11, "plant.inner_loop.type = integral-notch is not a known type; valid: integral_notch, integral_irc, none; "
                       "did you mean 'integral_notch'?"));
}

TEST(StageChainErrors, InnerLoopKeysOfIntegralNotchAreExcludedWithTypeNone) {
  EXPECT_EQ(error_of(with(kChain, "    type: integral_notch\n", "    type: none\n    k_i: 100 1/s\n")),
            at(37, 5, "plant.inner_loop.k_i is not allowed here: it applies only with type: integral_notch or integral_irc"));
  EXPECT_EQ(error_of(with(kChain, "    type: integral_notch\n", "    type: none\n    notch: {enabled: false}\n")),
            at(37, 5, "plant.inner_loop.notch is not allowed here: it applies only with type: integral_notch"));
  // k_p_hat applies to both types.
  EXPECT_NO_THROW(
      load_scenario_text(with(kChain, "    type: integral_notch\n", "    type: none\n    k_p_hat: 1.9 um/V\n"), "t.yaml"));
}

// ---------------------------------------------------------------------------------
// the open_loop controller
// ---------------------------------------------------------------------------------

TEST(StageChainErrors, OpenLoopAmplifierInputNeedsAStageChain) {
  const std::string text =
      "name: t\n"                                                   // line 1
      "plant:\n"                                                    // line 2
      "  type: model35\n"                                           // line 3
      "controllers:\n"                                              // line 4
      "  - name: ol\n"                                              // line 5
      "    type: open_loop\n"                                       // line 6
      "    input: amplifier\n"                                      // line 7, col 12
      "    sine: {offset: 5 V, amplitude: 6.9 V, frequency: 1 Hz}\n"  // line 8
      "cases:\n"                                                    // line 9
      "  - name: sine\n"                                            // line 10
      "duration: 2 s\n";                                            // line 11
  EXPECT_EQ(error_of(text),
            at(7, 12, "controllers[0].input = amplifier needs plant.type stage_chain (plant.type is model35)"));
  EXPECT_NO_THROW(load_scenario_text(
      with(with(text, "input: amplifier", "input: position"), "{offset: 5 V, amplitude: 6.9 V,",
           "{offset: 5 um, amplitude: 6.9 um,"),
      "t.yaml"));
}

TEST(StageChainErrors, OpenLoopCaseMustNotHaveAStep) {
  EXPECT_EQ(error_of(with(open_loop_chain(), "  - name: sine\n", "  - 500 nm\n")),
            at(43, 5, "cases[0].step = 5e-07 m, but controller 'ol' is open_loop (driven by its sine): leave step "
                      "out of its cases"));
  EXPECT_EQ(error_of(with(open_loop_chain(), "  - name: sine\n", "  - name: sine\n    step: 1 um\n")),
            at(44, 11, "cases[0].step = 1e-06 m, but controller 'ol' is open_loop (driven by its sine): leave step "
                       "out of its cases"));
}

TEST(StageChainErrors, OpenLoopDurationOfAtLeastTwoPeriods) {
  EXPECT_EQ(error_of(with(open_loop_chain(), "duration: 2 s", "duration: 1.5 s")),
            at(44, 11, "duration = 1.5 s is shorter than two periods of controller 'ol' (sine frequency 1 Hz): the "
                       "hysteresis loop is measured over the last of at least two periods"));
  EXPECT_NO_THROW(load_scenario_text(
      with(with(open_loop_chain(), "frequency: 1 Hz", "frequency: 1 kHz"), "duration: 2 s", "duration: 2 ms"),
      "t.yaml"));
}

TEST(StageChainErrors, OpenLoopSineNeedsAnAmplitude) {
  EXPECT_EQ(error_of(with(open_loop_chain(), "amplitude: 6.9 V, ", "")),
            at(41, 11, "missing required key 'controllers[0].sine.amplitude'"));
  EXPECT_EQ(error_of(with(open_loop_chain(), "amplitude: 6.9 V", "amplitude: 0 V")),
            at(41, 36, "controllers[0].sine.amplitude = \"0 V\" (= 0 V) violates amplitude != 0"));
  EXPECT_EQ(error_of(with(open_loop_chain(), "offset: 5 V", "offset: 5 um")),
            at(41, 20, "controllers[0].sine.offset = \"5 um\": unit 'um' is not a voltage; accepted: V with " +
                           kPrefixes + " (e.g. \"120 V\", \"500 mV\"), or a plain number in V"));
}

// ---------------------------------------------------------------------------------
// design_model fit: plant
// ---------------------------------------------------------------------------------

TEST(StageChainErrors, DesignModelFitPlantExcludesA1) {
  const std::string nsc =
      "controllers:\n"                                    // line 37
      "  - name: nsc\n"                                   // line 38
      "    type: nsc\n"                                   // line 39
      "    timing: sampled\n"                             // line 40
      "    design_model: {fit: plant, a1: -1e6}\n"        // line 41, key a1 at col 32
      "    state_source: estimated\n"
      "cases:\n";                                         // line 42
  const std::string text = with(kChain, "controllers:\n  - name: pid\n    type: pid\n    kp: 0.5\n    ki: 400 1/s\n"
                                        "    timing: sampled\ncases:\n",
                                nsc);
  EXPECT_EQ(error_of(text),
            at(41, 32, "controllers[0].design_model.a1 is not allowed here: fit: plant computes the design model "
                       "from the plant"));
  EXPECT_NO_THROW(load_scenario_text(with(text, ", a1: -1e6}", "}"), "t.yaml"));
}

}  // namespace
}  // namespace test_stage_chain_errors
}  // namespace pztsim::scenario::testing
