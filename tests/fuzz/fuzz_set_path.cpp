// libFuzzer target: the --set option parser (parse_set_path, scenarios/set_option.hpp)
// on arbitrary text, and applying the option to the YAML tree of a small scenario.
//
// Normal outcome: ScenarioError (the only exception either function documents).
// Invariants, from the path grammar and the --set rules in set_option.hpp and
// loader.hpp:
//   - a parsed path is non-empty, starts with a key, every key is non-empty and of
//     [A-Za-z0-9_], and its canonical text parses back to the same steps;
//   - when the option applies to the tree, applying it twice in one run fails with
//     "is set twice" (a path is set at most once);
//   - the tree after applying still passes the after-parse checks (apply_options
//     runs TreeWalker and must not throw anything but ScenarioError).

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "fuzz_common.hpp"
#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/set_option.hpp"
#include "scenarios/yaml_messages.hpp"

namespace {

namespace sc = pztsim::scenario;

// A small scenario with a shorthand case list, an explicit case and a section.
constexpr const char* kTree =
    "name: t\n"
    "plant:\n"
    "  type: model35\n"
    "controllers:\n"
    "  - name: nsc\n"
    "    type: nsc\n"
    "    omega: 300 Hz\n"
    "    zeta: 0.785\n"
    "cases:\n"
    "  - 500 nm\n"
    "  - {name: big, step: 1 um}\n"
    "solver:\n"
    "  rtol: 1e-8\n";

bool key_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
}

bool same_steps(const std::vector<sc::PathStep>& a, const std::vector<sc::PathStep>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].key != b[i].key || a[i].index != b[i].index) return false;
  return true;
}

/// Applies the options to a fresh tree; true when they apply without an option
/// left to the reader.
bool apply(const std::vector<std::string>& options) {
  YAML::Node root = YAML::Load(kTree);
  sc::detail::Origins origins;
  const sc::detail::Reporter rep("t.yaml", origins);
  const auto declare = [](auto& v) {
    sc::Scenario fresh;
    sc::visit(v, fresh);
  };
  return sc::detail::apply_options(root, options, origins, rep, sc::detail::schema_visits(declare)).empty();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string option(reinterpret_cast<const char*>(data), size);
  std::vector<sc::PathStep> steps;
  try {
    steps = sc::parse_set_path(option);
  } catch (const pztsim::ScenarioError&) {
    return 0;
  } catch (...) {
    pztsim::fuzz::unexpected_exception("parse_set_path");
  }
  pztsim::fuzz::check(!steps.empty() && !steps.front().index, "a path starts with a key", option);
  for (const auto& st : steps) {
    if (st.index) continue;
    bool ok = !st.key.empty();
    for (char c : st.key) ok = ok && key_char(c);
    pztsim::fuzz::check(ok, "keys are non-empty [A-Za-z0-9_]", option);
  }
  const std::string canonical = sc::path_text(steps);
  try {
    pztsim::fuzz::check(same_steps(sc::parse_path(canonical), steps), "the canonical text parses back", canonical);
  } catch (const std::invalid_argument& e) {
    pztsim::fuzz::fail("the canonical text " + canonical + " does not parse: " + e.what());
  }

  bool applied = false;
  try {
    applied = apply({option});
  } catch (const pztsim::ScenarioError&) {
    return 0;
  } catch (...) {
    pztsim::fuzz::unexpected_exception("apply_options");
  }
  if (!applied) return 0;
  try {
    apply({option, option});
    pztsim::fuzz::fail("an option applied twice did not fail: " + option);
  } catch (const pztsim::ScenarioError& e) {
    pztsim::fuzz::check(e.message().find(" is set twice (also by --set ") != std::string::npos,
                        "the second of two equal options is 'set twice'", e.what());
  } catch (...) {
    pztsim::fuzz::unexpected_exception("apply_options");
  }
  return 0;
}
