#pragma once
// Helpers shared by the scenario tests.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.hpp"
#include "scenarios/loader.hpp"

namespace pztsim::scenario::testing {

/// A small valid scenario; tests change one line of it with `with`.
inline const std::string kMinimal =
    "name: t\n"                 // line 1
    "plant:\n"                  // line 2
    "  type: model35\n"         // line 3
    "controllers:\n"            // line 4
    "  - name: nsc\n"           // line 5
    "    type: nsc\n"           // line 6
    "    omega: 300 Hz\n"       // line 7
    "    zeta: 0.785\n"         // line 8
    "cases:\n"                  // line 9
    "  - 500 nm\n";             // line 10

/// `text` with the first occurrence of `from` replaced by `to` (the test fails when
/// `from` does not occur).
inline std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "'" << from << "' not in the text";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

/// The what() of the ScenarioError that loading `text` (as "t.yaml") throws; an
/// empty string, and a test failure, when it loads.
inline std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    load_scenario_text(text, "t.yaml", sets);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "loaded without an error:\n" << text;
  return "";
}

/// The same for a file.
inline std::string file_error_of(const std::string& path, const std::vector<std::string>& sets = {}) {
  try {
    load_scenario(path, sets);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "loaded without an error: " << path;
  return "";
}

inline std::string data_file(const std::string& name) {
  return std::string(PZTSIM_SOURCE_DIR) + "/tests/scenarios/data/" + name;
}
inline std::string example_file(const std::string& name) {
  return std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/" + name;
}

/// gtest's HasSubstr without gmock.
inline ::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << part << "' is not in:\n  " << text;
}

}  // namespace pztsim::scenario::testing
