#pragma once
/// \file
/// Reading and writing scenario files (docs/scenario-format.md).
///
/// Every error is a pztsim::ScenarioError whose what() reads
///   FILE:LINE:COL: error: MESSAGE          (1-based, the offending key or value)
///   FILE: error: MESSAGE                   (no position: cannot open, too large, empty)
///   --set PATH=VALUE: error: MESSAGE        (an error in, or caused by, a --set option)
/// and MESSAGE names the key path, the value and the rule, e.g.
///   paper_table1.yaml:38:11: error: controllers[0].zeta = 1.2 violates 0 < zeta <= 1
///
/// Before YAML parsing the loader rejects files over kMaxFileBytes, text with NUL
/// bytes, other control characters or invalid UTF-8 (with the byte offset), and
/// nesting deeper than kMaxDepth (a pre-scan, so yaml-cpp never recurses deeply);
/// after parsing it rejects duplicate keys, several documents, and again nesting
/// deeper than kMaxDepth (the root collection is level 1).

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

inline constexpr std::size_t kMaxFileBytes = std::size_t{16} * 1024 * 1024;  ///< 16 MiB
inline constexpr int kMaxDepth = 64;

/// Loads, checks and resolves a scenario file. `set_options` are "PATH=VALUE" texts
/// (the part after `--set`); each VALUE is parsed as YAML and replaces the node at
/// PATH before validation, so every check applies to it. A list on PATH that the
/// file does not write is first filled with its default entries (as resolved_yaml
/// writes them, for the types chosen by the file and the options before); a key on
/// PATH that does not exist there is reported as an unknown key at the option, also
/// before a list index. Throws ScenarioError.
Scenario load_scenario(const std::string& path, const std::vector<std::string>& set_options = {});

/// The same for a text; name_for_messages stands for the file in messages and
/// becomes source_file.
Scenario load_scenario_text(const std::string& text, const std::string& name_for_messages,
                            const std::vector<std::string>& set_options = {});

/// The fully resolved scenario as YAML: every key that applies, defaults included,
/// numbers in SI (exact, shortest round-trip form) with the unit as a comment. It
/// loads back to an equivalent Scenario. Unset optional keys (a matrix that is not
/// given, plant.gain) are left out.
std::string resolved_yaml(const Scenario& s);

/// Test support for value types that no schema key uses yet (KeyVisitor, params.hpp):
/// reads `text` as load_scenario_text does — the same input checks, positions,
/// unknown keys and --set options — but with the keys that `declare` declares
/// instead of the scenario's. `declare(v)` is called once for each visitor run (for
/// the --set options, then the reader last) and should visit a default object each
/// time; the reader's run holds what was read. Throws ScenarioError.
void read_keys(const std::string& text, const std::string& name_for_messages,
               const std::function<void(KeyVisitor&)>& declare, const std::vector<std::string>& set_options = {});

/// The keys that `declare` declares, as resolved_yaml writes them.
std::string write_keys(const std::function<void(KeyVisitor&)>& declare);

}  // namespace pztsim::scenario
