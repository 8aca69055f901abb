// The parts of the scenario loader on their own: the --set path parser
// (parse_set_path) and the one string escaping that messages and resolved YAML share.

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "scenario_test_util.hpp"
#include "scenarios/params.hpp"
#include "scenarios/set_option.hpp"

namespace pztsim::scenario::testing {
namespace test_loader_parts {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

std::string set_path_error(const std::string& option) {
  try {
    parse_set_path(option);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "parsed without an error: " << option;
  return "";
}

TEST(SetPath, KeysAndIndicesInOrder) {
  const std::vector<PathStep> steps = parse_set_path("controllers[12].Q[0][3].x_1=[1, 2]");
  ASSERT_EQ(steps.size(), 6u);
  EXPECT_EQ(steps[0].key, "controllers");
  EXPECT_FALSE(steps[0].index);
  EXPECT_EQ(steps[1].index, 12u);
  EXPECT_EQ(steps[2].key, "Q");
  EXPECT_EQ(steps[3].index, 0u);
  EXPECT_EQ(steps[4].index, 3u);
  EXPECT_EQ(steps[5].key, "x_1");
}

TEST(SetPath, SplitsAtTheFirstEqualsSignAndDropsTrailingBlanks) {
  const std::vector<PathStep> steps = parse_set_path("plant.u_bar  =a=b");
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_EQ(steps[1].key, "u_bar");
}

TEST(SetPath, IndicesHaveAtMostNineDigits) {
  EXPECT_EQ(parse_set_path("cases[999999999]=1").at(1).index, 999999999u);
  EXPECT_EQ(set_path_error("cases[1000000000]=1"),
            "--set cases[1000000000]=1: error: bad path 'cases[1000000000]': expected [INDEX] at position 7");
}

TEST(SetPath, ErrorsNameTheOptionAndThePosition) {
  EXPECT_EQ(set_path_error("seed"), "--set seed: error: expected PATH=VALUE, e.g. --set plant.u_bar=\"10 um\"");
  EXPECT_EQ(set_path_error("=3"), "--set =3: error: expected PATH=VALUE, e.g. --set plant.u_bar=\"10 um\"");
  EXPECT_EQ(set_path_error("a..b=1"),
            "--set a..b=1: error: bad path 'a..b': expected a key at position 3 (keys use [A-Za-z0-9_])");
  EXPECT_EQ(set_path_error("a[x]=1"), "--set a[x]=1: error: bad path 'a[x]': expected [INDEX] at position 3");
  EXPECT_EQ(set_path_error("a-b=1"), "--set a-b=1: error: bad path 'a-b': unexpected '-' at position 2");
  EXPECT_EQ(set_path_error(" a=1"),
            "--set  a=1: error: bad path ' a': expected a key at position 1 (keys use [A-Za-z0-9_])");
}

TEST(SetPath, LoadReportsTheSameErrors) {
  EXPECT_EQ(error_of(kMinimal, {"a..b=1"}), set_path_error("a..b=1"));
}

/// The double-quoted value between the first '= ' and ' must match' of a message.
std::string quoted_value(const std::string& message) {
  const auto from = message.find("= \"");
  const auto to = message.rfind("\" must match");
  if (from == std::string::npos || to == std::string::npos) return "";
  return message.substr(from + 2, to + 1 - (from + 2));
}

TEST(Escaping, MessagesShowTextAsYamlThatReadsBackToIt) {
  // The value holds CR, DEL, TAB, LF, a quote and a backslash (YAML escapes in the file).
  const std::string written = R"("a\rb\x7fc\td\ne\"f\\g")";
  const std::string message = error_of(with(kMinimal, "  - name: nsc", "  - name: " + written));
  const std::string shown = quoted_value(message);
  EXPECT_EQ(shown, R"("a\rb\x7fc\td\ne\"f\\g")") << message;
  EXPECT_EQ(YAML::Load(shown).as<std::string>(), std::string("a\rb\x7f" "c\td\ne\"f\\g"));
}

TEST(Escaping, MessagesCutLongTextAfterEightyBytes) {
  const std::string long_name(100, 'x');
  const std::string message = error_of(with(kMinimal, "  - name: nsc", "  - name: \"" + long_name + "!\""));
  EXPECT_TRUE(contains(message, "= \"" + std::string(80, 'x') + "...\" must match")) << message;
}

TEST(Escaping, ResolvedYamlWritesControlCharactersThatReadBack) {
  const std::string description = "line 1\r\nline 2\x7f\x01\t\"end\\";
  const Scenario s = load_scenario_text(with(kMinimal, "name: t\n", "name: t\ndescription: \"line 1\\r\\nline 2\\x7f\\x01\\t\\\"end\\\\\"\n"),
                                        "t.yaml");
  ASSERT_EQ(s.description, description);
  const std::string yaml = resolved_yaml(s);
  EXPECT_TRUE(contains(yaml, R"(description: "line 1\r\nline 2\x7f\x01\t\"end\\")"));
  EXPECT_EQ(load_scenario_text(yaml, "resolved.yaml").description, description);
}

}  // namespace
}  // namespace test_loader_parts
}  // namespace pztsim::scenario::testing
