// libFuzzer target: a whole scenario text through load_scenario_text (input checks,
// YAML parsing, the schema reader and the preflight that designs every controller
// and builds every run), on arbitrary text.
//
// Normal outcome: ScenarioError, the only exception load_scenario_text documents
// (loader.hpp); a DesignError, NumericalError or any other exception escaping it
// is a finding. Invariant, from loader.hpp: a scenario that loads is written by
// resolved_yaml as YAML that loads back (with no error) to an equivalent scenario.
//
// Fuzz-only cap (the library has none): the preflight designs each controller and
// builds each controller x case loop, and `design_model: {fit: plant}` fits a model
// to the plant's frequency response; under the sanitizers the heaviest example
// (hifi_table1, two fits) takes about 1 s, and a short text with many list entries
// (flow lists, aliases) or fits could take far longer. Inputs are skipped before
// parsing when they are longer than kMaxInputBytes, hold more than kMaxEntries list
// entries or aliases outside comments (counted on the text: ',', '- ', '*'), or
// more than kMaxFits "fit" outside comments.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "fuzz_common.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/params.hpp"

namespace {

constexpr std::size_t kMaxInputBytes = 8192;
constexpr std::size_t kMaxEntries = 128;
constexpr std::size_t kMaxFits = 4;

bool too_costly(std::string_view text) {
  if (text.size() > kMaxInputBytes) return true;
  std::size_t entries = 0, fits = 0;
  bool comment = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') comment = false;
    if (c == '#') comment = true;
    if (comment) continue;
    if (text.compare(i, 3, "fit") == 0) ++fits;
    if (c == ',' || c == '*' || (c == '-' && i + 1 < text.size() && (text[i + 1] == ' ' || text[i + 1] == '\n')))
      ++entries;
  }
  return entries > kMaxEntries || fits > kMaxFits;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sc = pztsim::scenario;
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (too_costly(text)) return 0;
  sc::Scenario s;
  try {
    s = sc::load_scenario_text(text, "fuzz.yaml");
  } catch (const pztsim::ScenarioError&) {
    return 0;
  } catch (...) {
    pztsim::fuzz::unexpected_exception("load_scenario_text");
  }
  const std::string resolved = sc::resolved_yaml(s);
  try {
    const sc::Scenario back = sc::load_scenario_text(resolved, "resolved.yaml");
    pztsim::fuzz::check(sc::equivalent(s, back), "resolved_yaml loads back to an equivalent scenario", resolved);
  } catch (const pztsim::ScenarioError& e) {
    pztsim::fuzz::fail(std::string("resolved_yaml does not load back: ") + e.what() + "\n" + resolved);
  } catch (...) {
    pztsim::fuzz::unexpected_exception("load_scenario_text of resolved_yaml");
  }
  return 0;
}
