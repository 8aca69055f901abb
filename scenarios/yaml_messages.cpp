#include "scenarios/yaml_messages.hpp"

#include <algorithm>
#include <cstdio>
#include <optional>

#include "scenarios/key_error.hpp"
#include "scenarios/units.hpp"

namespace pztsim::scenario::detail {

bool path_within(const std::string& path, const std::string& prefix) {
  if (path == prefix) return true;
  if (prefix.empty()) return false;
  if (path.size() <= prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return false;
  const char c = path[prefix.size()];
  return c == '.' || c == '[';
}

void Reporter::fail(const std::string& path, const YAML::Mark& mark, const std::string& message) const {
  const std::string* where = nullptr;
  std::size_t best = 0;
  for (const auto& [p, option] : *origins_)
    if (path_within(path, p) && (where == nullptr || p.size() >= best)) {
      where = &option;
      best = p.size();
    }
  if (where != nullptr) throw ScenarioKeyError(path, *where, std::nullopt, std::nullopt, message);
  if (!mark.is_null()) throw ScenarioKeyError(path, file_, mark.line + 1, mark.column + 1, message);
  throw ScenarioKeyError(path, file_, std::nullopt, std::nullopt, message);
}

bool Reporter::from_option(const std::string& path) const {
  for (const auto& [p, option] : *origins_)
    if (path_within(path, p)) return true;
  return false;
}

std::string Reporter::options_note() const {
  std::vector<std::string> seen;
  for (const auto& [p, option] : *origins_)
    if (std::find(seen.begin(), seen.end(), option) == seen.end()) seen.push_back(option);
  std::string note;
  for (const auto& o : seen) {
    note += note.empty() ? " (with " : ", ";
    note += o;
  }
  return note.empty() ? note : note + ")";
}

std::string double_quoted(std::string_view s, std::size_t max_bytes) {
  std::string out = "\"";
  std::size_t n = 0;
  for (const char c : s) {
    if (n++ == max_bytes) {
      out += "...";
      break;
    }
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(u));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string quoted(std::string_view s) { return double_quoted(s, 80); }

std::string node_kind(const YAML::Node& n) {
  if (n.IsMap()) return "a mapping";
  if (n.IsSequence()) return "a list";
  if (n.IsNull()) return "null";
  if (n.IsScalar()) return "a scalar";
  return "nothing";
}

std::string shown(const YAML::Node& n) {
  if (!n.IsScalar()) return node_kind(n);
  const std::string& s = n.Scalar();
  const bool plain = n.Tag() != "!";
  if (plain && (looks_like_number(s) || is_nan_or_inf_spelling(s))) return s;
  return quoted(s);
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) {
    if (!out.empty()) out += ", ";
    out += s;
  }
  return out;
}

std::pair<int, int> line_col(std::string_view text, std::size_t offset) {
  int line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i)
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  return {line, static_cast<int>(offset - line_start) + 1};
}

ScenarioError yaml_error(const std::string& where, const YAML::Exception& e) {
  if (e.mark.is_null()) return ScenarioError(where, std::nullopt, std::nullopt, e.msg);
  return ScenarioError(where, e.mark.line + 1, e.mark.column + 1, e.msg);
}

}  // namespace pztsim::scenario::detail
