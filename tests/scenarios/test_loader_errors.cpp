// Error messages of the scenario loader: one test per error class, asserting the
// FILE:LINE:COL position, the key path, the value and the rule.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "scenario_test_util.hpp"

namespace pztsim::scenario::testing {
namespace test_loader_errors {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

TEST(LoaderErrors, UnknownKeySuggestsTheClosestKey) {
  const std::string path = data_file("unknown_key.yaml");
  EXPECT_EQ(file_error_of(path),
            path + ":8:5: error: unknown key 'omgea' in controllers[0] (type nsc); did you mean 'omega'?");
}

TEST(LoaderErrors, KeyOfAnotherTypeIsUnknownAndListsTheValidKeys) {
  const std::string text = with(kMinimal, "    type: nsc\n", "    type: pid\n    kp: 1\n");
  EXPECT_EQ(error_of(text),
            "t.yaml:8:5: error: unknown key 'omega' in controllers[0] (type pid); "
            "valid keys here: name, type, kp, ki, kd, tf, timing");
}

TEST(LoaderErrors, DuplicateKeyReportsTheSecondAndTheFirstLine) {
  const std::string path = data_file("duplicate_key.yaml");
  EXPECT_EQ(file_error_of(path), path + ":10:5: error: duplicate key 'zeta' in controllers[0] (first at line 9)");
}

TEST(LoaderErrors, WrongNodeKinds) {
  const std::string path = data_file("wrong_type.yaml");
  EXPECT_EQ(file_error_of(path),
            path + ":4:10: error: plant.u_bar: expected a length (a number or a string \"value unit\"), got a list");
  EXPECT_EQ(error_of(with(kMinimal, "name: t", "name: {a: 1}")),
            "t.yaml:1:7: error: name: expected a string, got a mapping");
  EXPECT_EQ(error_of(with(kMinimal, "zeta: 0.785", "zeta: [1, 2]")),
            "t.yaml:8:11: error: controllers[0].zeta: expected a dimensionless number, got a list");
  EXPECT_EQ(error_of(with(kMinimal, "  - 500 nm", "  - [500 nm]")),
            "t.yaml:10:5: error: cases[0]: expected a mapping or a bare step value, got a list");
  EXPECT_EQ(error_of(kMinimal + "solver: fast\n"),
            "t.yaml:11:9: error: solver: expected a mapping (a section of keys), got a scalar");
  EXPECT_EQ(error_of(with(kMinimal, "    zeta: 0.785\n", "    zeta: 0.785\n    increase_omega: yes\n")),
            "t.yaml:9:21: error: controllers[0].increase_omega = \"yes\": expected true or false");
  EXPECT_EQ(error_of(with(kMinimal, "zeta: 0.785", "zeta:")),
            "t.yaml:8:5: error: controllers[0].zeta has no value: expected a dimensionless number");
}

TEST(LoaderErrors, NanAndInfinityInEverySpelling) {
  for (const std::string v : {".nan", ".NaN", ".NAN", ".inf", "-.inf", "+.inf", ".Inf", "nan", "NaN", "inf", "infinity",
                              "\"inf\"", "\"-Infinity\"", "\"nan um\""}) {
    SCOPED_TRACE(v);
    const std::string shown = v.front() == '"' ? v : v;
    EXPECT_EQ(error_of(with(kMinimal, "  type: model35\n", "  type: model35\n  u_bar: " + v + "\n")),
              "t.yaml:4:10: error: plant.u_bar = " + shown + ": NaN and infinity are not allowed");
  }
  EXPECT_EQ(error_of(with(kMinimal, "  type: model35\n", "  type: model35\n  u_bar: 1e999\n")),
            "t.yaml:4:10: error: plant.u_bar = 1e999: overflows a double (not finite)");
  EXPECT_EQ(error_of(with(kMinimal, "  type: model35\n", "  type: model35\n  u_bar: 1e300 Gm\n")),
            "t.yaml:4:10: error: plant.u_bar = \"1e300 Gm\": overflows a double (not finite)");
}

TEST(LoaderErrors, WordsWhereNumbersBelong) {
  EXPECT_EQ(error_of(with(kMinimal, "  type: model35\n", "  type: plant1\n  tau0: fast\n")),
            "t.yaml:4:9: error: plant.tau0 = \"fast\": is not a number; expected a time: s with prefixes "
            "p n u \u00b5 \u03bc m k M G (e.g. \"10 ms\", \"32 us\"), or a plain number in s");
  EXPECT_EQ(error_of(with(kMinimal, "  type: model35\n", "  type: model35\n  u_bar: 12.5 apples\n")),
            "t.yaml:4:10: error: plant.u_bar = \"12.5 apples\": unit 'apples' is not a length; accepted: m with "
            "prefixes p n u \u00b5 \u03bc m k M G (e.g. \"500 nm\", \"12.5 um\"), or a plain number in m");
  EXPECT_TRUE(contains(error_of(with(kMinimal, "zeta: 0.785", "zeta: 0x10")),
                       "t.yaml:8:11: error: controllers[0].zeta = \"0x10\": is not a number"));
}

TEST(LoaderErrors, OutOfRangeValues) {
  EXPECT_EQ(error_of(with(kMinimal, "  type: model35\n", "  type: plant1\n  tau0: 0 ms\n")),
            "t.yaml:4:9: error: plant.tau0 = \"0 ms\" (= 0 s) violates tau0 > 0");
  EXPECT_EQ(error_of(with(kMinimal, "  type: model35\n", "  type: plant1\n  tau1: -32e-6\n")),
            "t.yaml:4:9: error: plant.tau1 = -32e-6 violates tau1 > 0");
  EXPECT_EQ(error_of(with(kMinimal, "  type: model35\n", "  type: model35\n  u_bar: 0\n")),
            "t.yaml:4:10: error: plant.u_bar = 0 violates u_bar > 0");
  EXPECT_EQ(error_of(with(kMinimal, "zeta: 0.785", "zeta: 1.2")),
            "t.yaml:8:11: error: controllers[0].zeta = 1.2 violates 0 < zeta <= 1");
  EXPECT_EQ(error_of(kMinimal + "solver: {rtol: 0.1}\n"),
            "t.yaml:11:16: error: solver.rtol = 0.1 violates 1e-14 <= rtol <= 0.01");
  EXPECT_EQ(error_of(with(kMinimal, "  - 500 nm", "  - 0 nm")),
            "t.yaml:10:5: error: cases[0].step is 0 or missing, but controller 'nsc' (nsc) needs a step != 0");
  EXPECT_EQ(error_of(kMinimal + "seed: -1\n"),
            "t.yaml:11:7: error: seed = -1: expected an integer in [0, 18446744073709551615]");
}

TEST(LoaderErrors, Condition40OnZetaNamesTheBound) {
  const std::string path = data_file("zeta_eq40.yaml");
  EXPECT_EQ(file_error_of(path),
            path +
                ":9:11: error: controllers[0].zeta = 0.785 violates (40) zeta^2 > (2 a1 + a2^2)/(4 omega^2) + 0.5"
                " = 0.619138 (zeta^2 = 0.616225, omega = 1759.29 rad/s = 280 Hz, a1 = -1110900, a2 = -1922.7):"
                " increase zeta or omega");
}

TEST(LoaderErrors, Condition39OnOmegaNamesTheBound) {
  EXPECT_EQ(error_of(with(kMinimal, "omega: 300 Hz", "omega: 100 Hz")),
            "t.yaml:7:12: error: controllers[0].omega = 628.319 rad/s = 100 Hz violates (39) omega > sqrt(|a1|)"
            " = 1053.99 rad/s (a1 = -1110900 1/s^2)");
  // Not checked when Q is given, nor for a general design model.
  const std::string q = with(kMinimal, "    omega: 300 Hz\n    zeta: 0.785\n", "    Q: [[10, 0], [0, 1e-8]]\n");
  EXPECT_NO_THROW(load_scenario_text(q, "t.yaml"));
}

TEST(LoaderErrors, UnknownTypeListsTheValidTypes) {
  EXPECT_EQ(error_of(with(kMinimal, "type: model35", "type: plant2")),
            "t.yaml:3:9: error: plant.type = plant2 is not a known type; valid: model35, plant1, state_space, "
            "transfer_function, stage_chain; did you mean 'plant1'?");
  EXPECT_EQ(error_of(with(kMinimal, "type: nsc", "type: hinf")),
            "t.yaml:6:11: error: controllers[0].type = hinf is not a known type; valid: nsc, lq, pid, pid_aw, "
            "open_loop, mpc, ptos, cnf, time_optimal");
}

TEST(LoaderErrors, RivalControllersNameTheKeyTheValueAndTheRule) {
  const std::string nsc_keys = "    type: nsc\n    omega: 300 Hz\n    zeta: 0.785\n";
  auto err = [&](const std::string& keys) { return error_of(with(kMinimal, nsc_keys, keys)); };
  EXPECT_EQ(err("    type: mpc\n    horizon: 0\n"),
            "t.yaml:7:14: error: controllers[0].horizon = 0 violates horizon > 0");
  EXPECT_EQ(err("    type: mpc\n    horizon: 500\n"),
            "t.yaml:7:14: error: controllers[0].horizon = 500 violates horizon <= 200 (the dense QP is meant for short "
            "horizons)");
  EXPECT_EQ(err("    type: mpc\n    rate_bound: -1 m/s\n"),
            "t.yaml:7:17: error: controllers[0].rate_bound = \"-1 m/s\" (= -1 m/s) violates rate_bound > 0");
  EXPECT_EQ(err("    type: mpc\n    Q: [[1, 0], [0, -1]]\n"),
            "t.yaml:7:8: error: controllers[0].Q is not positive definite");
  EXPECT_EQ(err("    type: mpc\n    timing: continuous\n"),
            "t.yaml:7:5: error: controllers[0].timing is not allowed here: this controller is always sampled at "
            "sampling.rate");
  EXPECT_EQ(err("    type: ptos\n    alpha: 1.5\n"),
            "t.yaml:7:12: error: controllers[0].alpha = 1.5 violates 0 < alpha < 1");
  EXPECT_EQ(err("    type: ptos\n    omega: 0 Hz\n"),
            "t.yaml:7:12: error: controllers[0].omega = \"0 Hz\" (= 0 rad/s) violates omega > 0");
  EXPECT_EQ(err("    type: cnf\n    zeta: 2\n"), "t.yaml:7:11: error: controllers[0].zeta = 2 violates 0 < zeta <= 1");
  EXPECT_EQ(err("    type: cnf\n    beta: -1\n"), "t.yaml:7:11: error: controllers[0].beta = -1 violates beta >= 0");
  // A design model that PTOS cannot use fails at the key, with the reason.
  const std::string third =
      "    type: ptos\n    design_model:\n      A: [[0, 1, 0], [0, 0, 1], [-1, -1, -1]]\n      B: [[0], [0], [1]]\n"
      "      C: [[1, 0, 0]]\n";
  EXPECT_NE(err(third).find("t.yaml:8:7: error: controllers[0].design_model: the design of controller 'nsc' on case "
                            "'step_500nm' fails: ptos design: the design model must be the 2nd-order companion form"),
            std::string::npos)
      << err(third);
}

TEST(LoaderErrors, MissingRequiredKeys) {
  EXPECT_EQ(error_of(with(kMinimal, "name: t\n", "")), "t.yaml:1:1: error: missing required key 'name'");
  EXPECT_EQ(error_of(with(kMinimal, "    type: nsc", "    tpye: nsc")),
            "t.yaml:6:5: error: missing required key 'controllers[0].type' (one of: nsc, lq, pid, pid_aw, open_loop, "
            "mpc, ptos, cnf, time_optimal); "
            "found 'tpye': did you mean 'type'?");
  EXPECT_EQ(error_of(with(kMinimal, "cases:\n  - 500 nm\n", "cases: []\n")),
            "t.yaml:9:8: error: cases needs at least 1 entry, has 0");
  EXPECT_EQ(error_of(with(kMinimal, "  - 500 nm", "  - {name: big}")),
            "t.yaml:10:5: error: cases[0].step is 0 or missing, but controller 'nsc' (nsc) needs a step != 0");
}

TEST(LoaderErrors, MalformedYamlCarriesTheParserPosition) {
  const std::string path = data_file("malformed.yaml");
  const std::string e = file_error_of(path);
  EXPECT_TRUE(contains(e, path + ":5:")) << e;
  EXPECT_TRUE(contains(e, ": error: malformed YAML: "));
  EXPECT_EQ(error_of("a: [1, 2\nb: 3\n"), "t.yaml:2:2: error: malformed YAML: end of sequence flow not found");
  // yaml-cpp 0.7's LoadAll never returns on these (empty documents forever).
  EXPECT_EQ(error_of(","), "t.yaml:1:1: error: malformed YAML: unexpected ',' (a ',' outside [ ] or { })");
  EXPECT_EQ(error_of("- a\n,\n"), "t.yaml:2:1: error: malformed YAML: unexpected ',' (a ',' outside [ ] or { })");
  EXPECT_EQ(error_of(kMinimal, {"plant.u_bar=- 1\n,"}),
            "--set plant.u_bar=- 1\n,: error: malformed YAML value: unexpected ',' (a ',' outside [ ] or { })");
}

TEST(LoaderErrors, EmptyCommentsOnlyAndNullDocuments) {
  EXPECT_EQ(file_error_of(data_file("empty.yaml")),
            data_file("empty.yaml") +
                ": error: the file is empty: a scenario is a mapping with keys name, plant, controllers, cases");
  EXPECT_EQ(file_error_of(data_file("comments_only.yaml")),
            data_file("comments_only.yaml") +
                ": error: the file holds no YAML document (only comments): a scenario is a mapping with keys "
                "name, plant, controllers, cases");
  EXPECT_EQ(file_error_of(data_file("null_document.yaml")),
            data_file("null_document.yaml") +
                ":1:1: error: the document is null ('~' or empty): a scenario is a mapping with keys name, plant, "
                "controllers, cases");
  EXPECT_EQ(error_of("- 1\n"),
            "t.yaml:1:1: error: the top level is a list: a scenario is a mapping with keys name, plant, "
            "controllers, cases");
  EXPECT_EQ(error_of(kMinimal + "---\nname: second\n"),
            "t.yaml:11:1: error: the file holds 2 YAML documents (separated by ---); a scenario is one document");
}

TEST(LoaderErrors, BinaryJunkIsRejectedWithAByteOffset) {
  EXPECT_EQ(file_error_of(data_file("binary_junk.bin")),
            data_file("binary_junk.bin") +
                ":2:1: error: not a text file: control character 0x7f at byte offset 11 (a scenario is UTF-8 YAML "
                "text)");
  EXPECT_EQ(file_error_of(data_file("invalid_utf8.yaml")),
            data_file("invalid_utf8.yaml") +
                ":2:18: error: not a text file: invalid UTF-8 at byte offset 25 (a scenario is UTF-8 YAML text)");
  EXPECT_EQ(error_of(std::string("name: t\0\0\n", 10)),
            "t.yaml:1:8: error: not a text file: NUL byte at byte offset 7 (a scenario is UTF-8 YAML text)");
  // Valid UTF-8 (µ, μ, a BOM-free accent) is text.
  EXPECT_NO_THROW(load_scenario_text(with(kMinimal, "name: t\n", "name: t\ndescription: caf\u00e9 \u00b5m\n"), "t"));
}

TEST(LoaderErrors, FileOverSixteenMebibytesIsRejectedBeforeReading) {
  const auto dir = std::filesystem::temp_directory_path() / "pztsim_test_scenarios";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "huge.yaml").string();
  {
    std::ofstream f(path, std::ios::binary);
    f << kMinimal;
    f << std::string(kMaxFileBytes + 1 - kMinimal.size(), '#');
  }
  EXPECT_EQ(file_error_of(path),
            path + ": error: the file is 16777217 bytes, more than the limit of 16 MiB (16777216 bytes)");
  std::filesystem::remove(path);
  EXPECT_EQ(error_of(std::string(kMaxFileBytes + 1, ' ')),
            "t.yaml: error: the file is 16777217 bytes, more than the limit of 16 MiB (16777216 bytes)");
}

std::string nested_block(int levels) {
  // levels - 1 keys opening nested mappings below the root mapping: `levels` in all.
  std::string text;
  for (int i = 0; i + 1 < levels; ++i) text += std::string(static_cast<std::size_t>(i), ' ') + "k:\n";
  return text + std::string(static_cast<std::size_t>(levels - 1), ' ') + "x: 1\n";
}

TEST(LoaderErrors, BlockNestingDeeperThan64) {
  EXPECT_EQ(error_of(nested_block(65)),
            "t.yaml:65:65: error: nesting deeper than 64 levels (the limit is 64), at byte offset 2272");
  // 64 levels pass the depth checks and fail on the schema instead.
  EXPECT_EQ(error_of(nested_block(64)), "t.yaml:1:1: error: missing required key 'name'");
}

TEST(LoaderErrors, FlowNestingDeeperThan64) {
  EXPECT_EQ(error_of("a: " + std::string(64, '[') + std::string(64, ']') + "\n"),
            "t.yaml:1:67: error: nesting deeper than 64 levels (the limit is 64), at byte offset 66");
  EXPECT_EQ(error_of(std::string(64, '[') + std::string(64, ']')),
            "t.yaml:1:1: error: the top level is a list: a scenario is a mapping with keys name, plant, controllers, "
            "cases");
  // Hidden behind a tag, an alias cycle, and after the parser (a deep --set value).
  EXPECT_TRUE(contains(error_of("a: !t" + std::string(70, '[') + "\n"), "nesting deeper than 64 levels"));
  EXPECT_TRUE(contains(error_of("a: &x [*x]\n"), "t.yaml:1:4: error: nesting deeper than 64 levels at a[0][0][0]"));
}

TEST(LoaderErrors, BlockNestingTheTextScanUnderestimatesIsCaughtAfterParsing) {
  // "- k:" lines at the indentation of their parent key add two levels each.
  const auto text = [](int lines) {
    std::string t = "k:\n";
    for (int m = 0; m < lines; ++m) t += std::string(static_cast<std::size_t>(2 * m), ' ') + "- k:\n";
    return t + std::string(static_cast<std::size_t>(2 * lines), ' ') + "x\n";
  };
  EXPECT_TRUE(contains(error_of(text(32)), "t.yaml:33:65: error: nesting deeper than 64 levels at k[0].k[0].k[0]"));
  EXPECT_EQ(error_of(text(31)), "t.yaml:1:1: error: missing required key 'name'");  // 63 levels
}

TEST(LoaderErrors, HundredThousandBracketsDoNotCrash) {
  EXPECT_EQ(error_of(std::string(100000, '[')),
            "t.yaml:1:65: error: nesting deeper than 64 levels (the limit is 64), at byte offset 64");
  EXPECT_TRUE(contains(error_of(std::string(100000, '{')), "nesting deeper than 64 levels"));
  std::string dashes;
  for (int i = 0; i < 100000; ++i) dashes += "- ";
  EXPECT_TRUE(contains(error_of(dashes + "x\n"), "t.yaml:1:129: error: nesting deeper than 64 levels"));
}

TEST(LoaderErrors, MissingFile) {
  EXPECT_EQ(file_error_of("no/such/dir/scenario.yaml"),
            "no/such/dir/scenario.yaml: error: cannot open: No such file or directory");
  EXPECT_EQ(file_error_of(std::string(PZTSIM_SOURCE_DIR) + "/tests/scenarios/data"),
            std::string(PZTSIM_SOURCE_DIR) + "/tests/scenarios/data: error: cannot open: Is a directory");
}

TEST(LoaderErrors, CrossFieldRules) {
  EXPECT_EQ(error_of(kMinimal + "comparison: {baseline: nssc}\n"),
            "t.yaml:11:24: error: comparison.baseline = nssc names no controller; did you mean 'nsc'? "
            "(controllers: nsc)");
  EXPECT_EQ(error_of(with(kMinimal, "cases:", "  - name: nsc\n    type: lq\ncases:")),
            "t.yaml:9:11: error: controllers[1].name = nsc is used twice (also controllers[0].name)");
  EXPECT_EQ(error_of(with(kMinimal, "  - 500 nm", "  - 500 nm\n  - 0.5 um")),
            "t.yaml:11:5: error: cases[1].name = step_500nm is used twice (also cases[0]): give the cases "
            "distinct names");
  EXPECT_EQ(error_of(kMinimal + "output: {grid: 20 ms}\n"),
            "t.yaml:11:16: error: output.grid = 0.02 s violates grid <= duration (duration = 0.01 s)");
  EXPECT_EQ(error_of(with(kMinimal, "    type: nsc\n    omega: 300 Hz\n    zeta: 0.785\n",
                          "    type: pid\n    kp: 1\n    kd: 1 ms\n")),
            "t.yaml:5:5: error: controllers[0].tf = 0 s violates tf > 0 when kd > 0 (kd = 0.001 s)");
  EXPECT_EQ(
      error_of(with(kMinimal, "    zeta: 0.785\n", "    zeta: 0.785\n    interim_count: 2\n    interim_rho: [3]\n")),
      "t.yaml:9:20: error: controllers[0].interim_count = 2 is given together with interim_rho: use one of them");
  EXPECT_EQ(error_of(with(kMinimal, "    zeta: 0.785\n", "    zeta: 0.785\n    hysteresis: 0.1\n")),
            "t.yaml:9:5: error: controllers[0].hysteresis is not allowed here: it applies only with switching: "
            "hysteresis");
  EXPECT_EQ(error_of(with(kMinimal, "    zeta: 0.785\n", "    zeta: 0.785\n    Q: [[1, 0], [0, 1]]\n")),
            "t.yaml:7:5: error: controllers[0].omega is not allowed here: Q is given (omega and zeta only "
            "parameterise Q-bar)");
  EXPECT_EQ(error_of(with(kMinimal, "    omega: 300 Hz\n    zeta: 0.785\n", "    Q: [[1, 2], [0, 1]]\n")),
            "t.yaml:7:8: error: controllers[0].Q is not symmetric (max |Q - Q^T| = 2)");
}

TEST(LoaderErrors, MergeKeysAreRejectedNotIgnored) {
  const std::string text =
      with(kMinimal, "  - name: nsc\n", "  - &first {name: other, type: lq}\n  - <<: *first\n    name: nsc\n");
  EXPECT_EQ(error_of(text),
            "t.yaml:6:5: error: merge keys ('<<') are not supported (yaml-cpp would keep '<<' as a key): write the "
            "keys out, or use --set");
  // Plain anchors and aliases work.
  const Scenario s =
      load_scenario_text(with(kMinimal, "  - 500 nm", "  - &half 500 nm\n  - {name: again, step: *half}"), "t");
  EXPECT_EQ(s.cases[1].step, 500e-9);
}

TEST(LoaderErrors, ExampleFilePositions) {
  // The message quoted in docs/scenario-format.md and loader.hpp.
  std::ifstream f(example_file("paper_table1.yaml"));
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  try {
    load_scenario_text(with(text, "    zeta: 0.785\n", "    zeta: 1.2\n"), "paper_table1.yaml");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              "paper_table1.yaml:38:11: error: controllers[0].zeta = 1.2 violates 0 < zeta <= 1");
    EXPECT_EQ(e.where(), "paper_table1.yaml");
    EXPECT_EQ(e.line(), 38);
    EXPECT_EQ(e.col(), 11);
  }
}

TEST(LoaderErrors, StateSpaceAndTransferFunctionShapes) {
  const auto plant = [](const std::string& body) { return with(kMinimal, "  type: model35\n", body); };
  EXPECT_EQ(error_of(plant("  type: state_space\n  A: [[0, 1], [-1, -2]]\n  B: [0, 1, 2]\n  C: [1, 0]\n")),
            "t.yaml:5:6: error: plant.B is 3x1 but A is 2x2: B must be 2x1");
  EXPECT_EQ(error_of(plant("  type: state_space\n  A: [[0, 1], [-1]]\n  B: [0, 1]\n  C: [1, 0]\n")),
            "t.yaml:4:15: error: plant.A row 1 has 1 entries but row 0 has 2: rows must be non-empty and equally "
            "long");
  EXPECT_EQ(error_of(plant("  type: state_space\n  A: [[0, 1], [-1, -2]]\n  C: [1, 0]\n")),
            "t.yaml:3:3: error: missing required key 'plant.B'");
  EXPECT_EQ(error_of(plant("  type: transfer_function\n  num: [1, 2, 3]\n  den: [1, 2]\n")),
            "t.yaml:4:8: error: plant.num has degree 2 > degree 1 of den: the transfer function must be proper");
  EXPECT_EQ(error_of(plant("  type: transfer_function\n  num: [1]\n  den: [0, 1, 2]\n")),
            "t.yaml:5:8: error: plant.den has leading coefficient 0");
  EXPECT_EQ(error_of(plant("  type: transfer_function\n  num: [1]\n  den: [1, 2]\n  gain: 3\n")),
            "t.yaml:6:9: error: plant.gain is given together with num/den: write one form only, num/den or "
            "zeros/poles/gain");
  EXPECT_EQ(error_of(plant("  type: transfer_function\n  zeros: [-1]\n  poles: [-2]\n")),
            "t.yaml:3:3: error: plant.gain is missing: the zeros/poles form needs gain");
  // The canonical-form states of a transfer function are not the design model's [y, dy/dt]:
  // the NSC needs the state source its hint names.
  const std::string tf = plant("  type: transfer_function\n  num: [0, 0, 2e6]\n  den: [1, 3e3, 2e6]\n");
  EXPECT_NE(error_of(tf).find("state_source = exact needs the plant to hold the design model's state"),
            std::string::npos);
  EXPECT_NO_THROW(load_scenario_text(tf, "t", {"controllers[0].state_source=estimated"}));
}

}  // namespace
}  // namespace test_loader_errors
}  // namespace pztsim::scenario::testing
