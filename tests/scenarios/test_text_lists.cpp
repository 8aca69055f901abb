// The "list of text" value type, v.texts(key, std::vector<std::string>&, Charset,
// doc): read by the loader's reader, written by the resolved-YAML writer, set by
// --set and described for `pztsim list`. No schema key uses it yet, so the tests
// declare keys of their own (read_keys, write_keys, describe_keys).

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.hpp"
#include "scenario_test_util.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/params.hpp"

namespace pztsim::scenario::testing {
namespace test_text_lists {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

/// Names and units of a state vector, as a state_space plant will declare them.
struct StateLabels {
  std::string title;
  std::vector<std::string> names{"position", "velocity"};
  std::vector<std::string> units;
};

template <class V>
void visit(V& v, StateLabels& l) {
  v.text("title", l.title, Charset::any, "free text");
  v.section("plant", [&] {
    v.texts("state_names", l.names, Charset::identifier, "names of the states");
    v.texts("state_units", l.units, Charset::nonempty, "units of the states");
  }, "the plant");
}

/// What the reader reads from `text` (the reader's run is the last call of declare).
StateLabels read(const std::string& text, const std::vector<std::string>& sets = {}) {
  StateLabels out;
  read_keys(text, "t.yaml", [&](KeyVisitor& v) {
    out = StateLabels{};
    visit(v, out);
  }, sets);
  return out;
}

std::string read_error(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    read(text, sets);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "read without an error:\n" << text;
  return "";
}

std::string written(StateLabels l) {
  return write_keys([&](KeyVisitor& v) { visit(v, l); });
}

using Texts = std::vector<std::string>;

TEST(TextLists, FlowAndBlockListsAreRead) {
  const StateLabels l = read(
      "plant:\n"
      "  state_names: [position, velocity, current]\n"
      "  state_units:\n"
      "    - m\n"
      "    - m/s\n"
      "    - \"A\"\n");
  EXPECT_EQ(l.names, (Texts{"position", "velocity", "current"}));
  EXPECT_EQ(l.units, (Texts{"m", "m/s", "A"}));
}

TEST(TextLists, EmptyListAndDefault) {
  const StateLabels empty = read("plant: {state_names: []}\n");
  EXPECT_TRUE(empty.names.empty());
  const StateLabels unwritten = read("title: x\n");
  EXPECT_EQ(unwritten.names, StateLabels{}.names);
  EXPECT_TRUE(unwritten.units.empty());
}

TEST(TextLists, ErrorsNameTheKeyOrTheEntry) {
  EXPECT_EQ(read_error("plant:\n  state_names: position\n"),
            "t.yaml:2:16: error: plant.state_names: expected a list of text such as [a, b], got a scalar "
            "\"position\"");
  EXPECT_EQ(read_error("plant:\n  state_names: {a: 1}\n"),
            "t.yaml:2:16: error: plant.state_names: expected a list of text such as [a, b], got a mapping");
  EXPECT_EQ(read_error("plant:\n  state_names:\n"),
            "t.yaml:2:3: error: plant.state_names has no value (write [] for an empty list)");
  EXPECT_EQ(read_error("plant:\n  state_units: [m, [s], A]\n"),
            "t.yaml:2:20: error: plant.state_units[1]: expected a string, got a list");
  EXPECT_EQ(read_error("plant:\n  state_units: [m, ~]\n"),
            "t.yaml:2:20: error: plant.state_units[1] has no value: expected a string");
  EXPECT_EQ(read_error("plant:\n  state_units: [m, \"\", A]\n"),
            "t.yaml:2:20: error: plant.state_units[1] = \"\" must not be empty");
  EXPECT_EQ(read_error("plant:\n  state_names: [x, \"a b\"]\n"),
            "t.yaml:2:20: error: plant.state_names[1] = \"a b\" must match [A-Za-z0-9_]+");
  EXPECT_EQ(read_error("plant:\n  state_name: [x]\n"),
            "t.yaml:2:3: error: unknown key 'state_name' in plant; did you mean 'state_names'?");
}

TEST(TextLists, WrittenAsAFlowListQuotedWhereYamlNeedsIt) {
  StateLabels l;
  l.units = {"m", "m/s", "1/s^2", "A"};
  EXPECT_TRUE(contains(written(l), "\n  state_names: [position, velocity]\n"));
  EXPECT_TRUE(contains(written(l), "\n  state_units: [m, m/s, 1/s^2, A]\n"));
  l.units = {"a, b", "null", "~", "-", "x: y", "#", "[m]", "\"q\"", " lead", "\u00b5m", "it's"};
  EXPECT_TRUE(contains(written(l), "  state_units: [\"a, b\", \"null\", \"~\", \"-\", \"x: y\", \"#\", \"[m]\", "
                                   "\"\\\"q\\\"\", \" lead\", \"\u00b5m\", \"it's\"]\n"));
  l.names.clear();
  EXPECT_TRUE(contains(written(l), "\n  state_names: []\n"));
}

TEST(TextLists, WrittenListsReadBackIdentically) {
  StateLabels l;
  l.title = "labels";
  l.names = {"q1", "v1", "x_2"};
  l.units = {"m", "m/s", "1/s^2", "true", "1e3", "yes", "a, b", "null", "Null", "~", "-", "-x", "x: y", "#c", "a #b",
             "{m}", "'m'", "\"m\"", " lead", "trail ", "\u00b5m", "tab\there", "new\nline", "back\\slash", "&a",
             "*a", "!t", "%p", "@", "`", "|", ">", "?", ".5"};
  const std::string yaml = written(l);
  const StateLabels back = read(yaml);
  EXPECT_EQ(back.title, l.title);
  EXPECT_EQ(back.names, l.names);
  EXPECT_EQ(back.units, l.units) << yaml;
  EXPECT_EQ(written(back), yaml);
}

TEST(TextLists, SetTakesAYamlListOrOneEntry) {
  EXPECT_EQ(read("title: x\n", {"plant.state_units=[m, m/s, A]"}).units, (Texts{"m", "m/s", "A"}));
  EXPECT_EQ(read("plant: {state_units: [m]}\n", {"plant.state_units=[]"}).units, Texts{});
  EXPECT_EQ(read("plant: {state_units: [m, s]}\n", {"plant.state_units[1]=m/s"}).units, (Texts{"m", "m/s"}));
  // An entry of a list the file does not write: the default list with that entry changed.
  EXPECT_EQ(read("title: x\n", {"plant.state_names[1]=speed"}).names, (Texts{"position", "speed"}));
  EXPECT_EQ(read_error("title: x\n", {"plant.state_names[2]=current"}),
            "--set plant.state_names[2]=current: error: cannot set plant.state_names[2]: index 2 is out of range "
            "(plant.state_names has 2 entries)");
  EXPECT_EQ(read_error("title: x\n", {"plant.state_names=position"}),
            "--set plant.state_names=position: error: plant.state_names: expected a list of text such as [a, b], "
            "got a scalar \"position\"");
  EXPECT_EQ(read_error("title: x\n", {"plant.state_units=[m, \"\"]"}),
            "--set plant.state_units=[m, \"\"]: error: plant.state_units[1] = \"\" must not be empty");
  EXPECT_EQ(read_error("title: x\n", {"plant.state_unit=[m]"}),
            "--set plant.state_unit=[m]: error: unknown key 'state_unit' in plant; did you mean 'state_units'?");
}

TEST(TextLists, DescribedAsListOfText) {
  const std::vector<std::string> rows = describe_keys([](KeyVisitor& v) {
    StateLabels l;
    visit(v, l);
  });
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1],
            "plant.state_names | list of text | [position, velocity] | each [A-Za-z0-9_]+ | names of the states");
  EXPECT_EQ(rows[2], "plant.state_units | list of text | [] | each non-empty text | units of the states");
}

}  // namespace
}  // namespace test_text_lists
}  // namespace pztsim::scenario::testing
