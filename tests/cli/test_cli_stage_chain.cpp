// `pztsim run` and `pztsim validate` on stage_chain scenarios: a bad chain parameter
// is a scenario error (exit 2, FILE:LINE:COL on the output, nothing run, no file
// written); the shipped stage_chain examples validate.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli/cli_test_util.hpp"

namespace test_cli_stage_chain {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace fs = std::filesystem;

namespace {

using namespace pztsim::cli_test;

/// `text` with the first occurrence of `from` replaced by `to`.
std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "'" << from << "' not in the text";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

/// A short valid stage_chain scenario (a 2 ms PID run).
const std::string kChain =
    "name: chain\n"                                           // line 1
    "plant:\n"                                                // line 2
    "  type: stage_chain\n"                                   // line 3
    "  amplifier:\n"                                          // line 4
    "    capacitance: 3 uF\n"                                 // line 5, value at col 18
    "  pzt:\n"                                                // line 6
    "    beta: 0.01 1/V\n"                                    // line 7, col 11
    "    gamma: 0.005 1/V\n"                                  // line 8
    "  flexure:\n"                                            // line 9
    "    modes:\n"                                            // line 10
    "      - {frequency: 2.5 kHz, damping: 0.02, gain: 0.97}\n"  // line 11, damping at col 39
    "      - {frequency: 8 kHz, damping: 0.02, gain: 0.03}\n"  // line 12
    "  sensor:\n"                                             // line 13
    "    adc_bits: 16\n"                                      // line 14, col 15
    "controllers:\n"                                          // line 15
    "  - name: pid\n"                                         // line 16
    "    type: pid\n"                                         // line 17
    "    kp: 0.5\n"                                           // line 18
    "    ki: 400 1/s\n"                                       // line 19
    "    timing: sampled\n"                                   // line 20
    "cases: [500 nm]\n"                                       // line 21
    "duration: 2 ms\n"                                        // line 22
    "sampling:\n"                                             // line 23
    "  rate: 20 kHz\n";                                       // line 24, col 9

struct BadChain {
  const char* label;
  std::string text;
  std::string expect;  ///< the whole output after "FILE"
};

TEST(CliStageChain, BadChainParametersExitTwoWithPositionAndNoOutput) {
  const std::vector<BadChain> cases = {
      {"capacitance 0", with(kChain, "capacitance: 3 uF", "capacitance: 0"),
       ":5:18: error: plant.amplifier.capacitance = 0 violates capacitance > 0\n"},
      {"beta < |gamma|", with(kChain, "beta: 0.01 1/V", "beta: 0.004 1/V"),
       ":7:11: error: plant.pzt.beta = 0.004 1/V violates beta >= |gamma| = 0.005 1/V (a bounded, passive loop)\n"},
      {"adc_bits 33", with(kChain, "adc_bits: 16", "adc_bits: 33"),
       ":14:15: error: plant.sensor.adc_bits = 33 violates 1 <= adc_bits <= 32\n"},
      {"mode damping 0", with(kChain, "2.5 kHz, damping: 0.02", "2.5 kHz, damping: 0"),
       ":11:39: error: plant.flexure.modes[0].damping = 0 violates damping > 0\n"},
      {"sampling rate 0", with(kChain, "rate: 20 kHz", "rate: 0 Hz"),
       ":24:9: error: sampling.rate = \"0 Hz\" (= 0 Hz) violates rate > 0\n"},
      {"pzt model unknown", with(kChain, "    beta: 0.01 1/V\n", "    model: preisach\n"),
       ":7:12: error: plant.pzt.model = preisach is not a known model; valid: bouc_wen, prandtl_ishlinskii\n"},
      {"pi rate_tau 0", with(kChain, "    beta: 0.01 1/V\n", "    model: prandtl_ishlinskii\n    rate_tau: 0 s\n"),
       ":8:15: error: plant.pzt.rate_tau = \"0 s\" (= 0 s) violates rate_tau > 0\n"},
      {"analog_noise < 0", with(kChain, "    adc_bits: 16\n", "    analog_noise: -1 nm\n"),
       ":14:19: error: plant.sensor.analog_noise = \"-1 nm\" (= -1e-09 m) violates analog_noise >= 0\n"},
      {"noise_rate low", with(kChain, "    adc_bits: 16\n", "    drift_rate: 1 nm/s\n    noise_rate: 10 kHz\n"),
       ":15:17: error: plant.sensor.noise_rate = 10000 Hz violates noise_rate >= 10 bandwidth = 49700 Hz (well above "
       "the sensor bandwidth)\n"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    TempDir d;
    const std::string file = (d / "bad.yaml").string();
    write(file, c.text);
    const Result r = run("run " + file + " -o " + (d / "out.h5").string());
    EXPECT_EQ(r.code, 2) << r.out;
    // The error and nothing else: no progress, no table.
    EXPECT_EQ(r.out, file + c.expect);
    EXPECT_FALSE(fs::exists(d / "out.h5"));
    EXPECT_FALSE(fs::exists(d / "out.h5.partial"));
    EXPECT_FALSE(fs::exists(d / "out.csv"));
    EXPECT_EQ(d.names(), std::vector<std::string>{"bad.yaml"});
    // validate reports the same error with the same exit code.
    const Result v = run("validate " + file);
    EXPECT_EQ(v.code, 2) << v.out;
    EXPECT_EQ(v.out, file + c.expect);
  }
}

TEST(CliStageChain, TheBaseScenarioValidates) {
  // The bad scenarios above differ from this one in one value each.
  TempDir d;
  const std::string file = (d / "chain.yaml").string();
  write(file, kChain);
  const Result r = run("validate " + file);
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out, file + ": ok: scenario 'chain', 1 controllers, 1 cases, plant stage_chain\n");
}

TEST(CliStageChain, ShippedStageChainExamplesValidate) {
  for (const char* name : {"hifi_table1.yaml", "hifi_table1_model35.yaml", "hysteresis_loop.yaml", "hifi_bode.yaml"}) {
    SCOPED_TRACE(name);
    const Result r = run("validate " + example(name));
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find(example(name) + ": ok: scenario '"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("plant stage_chain"), std::string::npos) << r.out;
  }
}

}  // namespace

}  // namespace test_cli_stage_chain
