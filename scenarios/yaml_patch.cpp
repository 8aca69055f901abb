#include "scenarios/yaml_patch.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <stdexcept>

namespace pztsim::scenario {

namespace {

struct Edit {
  std::size_t begin = 0, end = 0;  ///< byte range replaced (begin = end: an insertion)
  std::string text;
};

std::vector<std::size_t> line_starts(const std::string& t) {
  std::vector<std::size_t> v = {0};
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] == '\n') v.push_back(i + 1);
  return v;
}

/// The end of the scalar that starts at `b` (its closing quote included).
std::size_t scalar_end(const std::string& t, std::size_t b, bool flow) {
  if (t[b] == '"') {
    for (std::size_t i = b + 1; i < t.size(); ++i) {
      if (t[i] == '\\') {
        ++i;
        continue;
      }
      if (t[i] == '"') return i + 1;
      if (t[i] == '\n') break;
    }
    return std::string::npos;
  }
  if (t[b] == '\'') {
    for (std::size_t i = b + 1; i < t.size(); ++i) {
      if (t[i] == '\'' && i + 1 < t.size() && t[i + 1] == '\'') {
        ++i;
        continue;
      }
      if (t[i] == '\'') return i + 1;
      if (t[i] == '\n') break;
    }
    return std::string::npos;
  }
  std::size_t i = b;
  while (i < t.size() && t[i] != '\n' && t[i] != '\r' &&
         !(t[i] == '#' && i > b && (t[i - 1] == ' ' || t[i - 1] == '\t')) &&
         !(flow && (t[i] == ',' || t[i] == '}' || t[i] == ']')))
    ++i;
  while (i > b && (t[i - 1] == ' ' || t[i - 1] == '\t')) --i;
  return i;
}

bool plain_safe(const std::string& v) { return !v.empty() && v.find_first_of(" :#,{}[]\"'") == std::string::npos; }

}  // namespace

std::string patch_controller_keys(const std::string& text, std::size_t controller,
                                  const std::vector<std::pair<std::string, std::string>>& key_values) {
  const std::string who = "controllers[" + std::to_string(controller) + "]";
  const auto refuse = [&](const std::string& key, const std::string& why) -> std::runtime_error {
    return std::runtime_error("cannot patch " + who + "." + key + " in place: " + why);
  };
  const YAML::Node root = YAML::Load(text);
  const YAML::Node list = root["controllers"];
  if (!list || !list.IsSequence() || controller >= list.size()) throw refuse("", "no such list entry");
  const YAML::Node entry = list[controller];
  if (!entry.IsMap() || entry.size() == 0) throw refuse("", "the entry is not a mapping");
  const bool flow = entry.Style() == YAML::EmitterStyle::Flow;
  const std::vector<std::size_t> starts = line_starts(text);
  const auto offset = [&](const YAML::Mark& m) -> std::size_t {
    if (m.line < 0 || static_cast<std::size_t>(m.line) >= starts.size() || m.column < 0) return std::string::npos;
    return starts[static_cast<std::size_t>(m.line)] + static_cast<std::size_t>(m.column);
  };
  std::vector<Edit> edits;
  // Where a new key goes: after the line of the first key (block), or after the last
  // value (flow).
  std::size_t insert_at = std::string::npos;
  std::string indent;
  {
    if (flow) {
      YAML::const_iterator last = entry.begin();
      for (auto it = entry.begin(); it != entry.end(); ++it) last = it;
      const std::size_t b = offset(last->second.Mark());
      if (b == std::string::npos || b >= text.size()) throw refuse("", "no position for the last value");
      insert_at = last->second.IsScalar() ? scalar_end(text, b, true) : std::string::npos;
    } else {
      const YAML::Mark m = entry.begin()->first.Mark();
      const std::size_t line = static_cast<std::size_t>(m.line);
      insert_at = line + 1 < starts.size() ? starts[line + 1] : text.size();
      indent.assign(static_cast<std::size_t>(std::max(0, m.column)), ' ');
    }
  }
  std::string inserted;
  for (const auto& [key, value] : key_values) {
    const YAML::Node v = entry[key];
    if (!v) {
      if (insert_at == std::string::npos) throw refuse(key, "no place to add the key");
      const std::string shown = plain_safe(value) ? value : "\"" + value + "\"";
      if (flow)
        inserted += ", " + key + ": " + shown;
      else
        inserted += indent + key + ": " + shown + "   # tuned by pztsim tune\n";
      continue;
    }
    if (!v.IsScalar()) throw refuse(key, "its value is not a scalar");
    const std::size_t b = offset(v.Mark());
    if (b == std::string::npos || b >= text.size()) throw refuse(key, "no position for its value");
    const std::size_t e = scalar_end(text, b, flow);
    if (e == std::string::npos) throw refuse(key, "its quoted value does not close on its line");
    // The text there must be what yaml-cpp read.
    std::string seen = text.substr(b, e - b);
    if (!seen.empty() && (seen.front() == '"' || seen.front() == '\'')) seen = seen.substr(1, seen.size() - 2);
    if (seen != v.Scalar()) throw refuse(key, "the value read (" + v.Scalar() + ") is not the text at its position");
    const char q = text[b] == '"' || text[b] == '\'' ? text[b] : 0;
    std::string shown =
        q ? std::string(1, q) + value + std::string(1, q) : (plain_safe(value) ? value : "\"" + value + "\"");
    edits.push_back({b, e, shown});
  }
  if (!inserted.empty()) edits.push_back({insert_at, insert_at, inserted});
  std::sort(edits.begin(), edits.end(), [](const Edit& a, const Edit& b) { return a.begin > b.begin; });
  std::string out = text;
  for (const Edit& ed : edits) out.replace(ed.begin, ed.end - ed.begin, ed.text);
  return out;
}

}  // namespace pztsim::scenario
