#include "scenarios/set_option.hpp"

#include <stdexcept>

#include "core/error.hpp"
#include "scenarios/input_guard.hpp"

namespace pztsim::scenario {

std::vector<PathStep> parse_set_path(std::string_view option) { return detail::parse_set_option(option).steps; }

namespace detail {

SetOption parse_set_option(std::string_view option) {
  SetOption out;
  out.where = "--set " + std::string(option);
  const auto fail = [&](const std::string& msg) { throw ScenarioError(out.where, std::nullopt, std::nullopt, msg); };
  const auto eq = option.find('=');
  if (eq == std::string_view::npos || eq == 0) fail("expected PATH=VALUE, e.g. --set plant.u_bar=\"10 um\"");
  out.path = std::string(option.substr(0, eq));
  while (!out.path.empty() && out.path.back() == ' ') out.path.pop_back();
  out.value = std::string(option.substr(eq + 1));
  try {
    out.steps = parse_path(out.path);
  } catch (const std::invalid_argument& e) {
    fail("bad path '" + out.path + "': " + e.what());
  }
  return out;
}

void Prober::number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view, Need) {
  note(key, std::string(kind_name(unit)));
  if (const auto q = quantity(key, unit, c)) x = *q;
}

void Prober::optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                             std::string_view) {
  note(key, std::string(kind_name(unit)));
  if (const auto q = quantity(key, unit, c)) x = *q;
}

void Prober::boolean(std::string_view key, bool& x, std::string_view) {
  note(key, "a boolean");
  if (const auto n = scalar(key); n && (n->Scalar() == "true" || n->Scalar() == "false")) x = n->Scalar() == "true";
}

void Prober::text(std::string_view key, std::string& x, Charset cs, std::string_view, Need) {
  note(key, "text");
  if (const auto n = scalar(key); n && charset_allows(cs, n->Scalar())) x = n->Scalar();
}

void Prober::choice(std::string_view key, std::string& x, const Choices& options, std::string_view, Need) {
  note(key, "a choice");
  if (const auto n = scalar(key); n && std::find(options.begin(), options.end(), n->Scalar()) != options.end())
    x = n->Scalar();
}

void Prober::numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& c, std::string_view) {
  note_list(key, [&](Writer& w) { w.numbers(key, x, unit, c, ""); });
  const auto n = find(key);
  if (!n || !n->IsSequence()) return;
  std::vector<double> out;
  for (auto it = n->begin(); it != n->end(); ++it) {
    const auto q = it->IsScalar() ? parsed(it->Scalar(), unit, c) : std::nullopt;
    if (!q) return;
    out.push_back(*q);
  }
  x = std::move(out);
}

void Prober::texts(std::string_view key, std::vector<std::string>& x, Charset cs, std::string_view) {
  note_list(key, [&](Writer& w) { w.texts(key, x, cs, ""); });
  const auto n = find(key);
  if (!n || !n->IsSequence()) return;
  std::vector<std::string> out;
  for (auto it = n->begin(); it != n->end(); ++it) {
    if (!it->IsScalar() || !charset_allows(cs, it->Scalar())) return;
    out.push_back(it->Scalar());
  }
  x = std::move(out);
}

void Prober::matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view, Need) {
  note_list(key, [&](Writer& w) { w.matrix(key, x, shape, ""); });
  // the visit functions branch on whether a matrix is given, not on its entries
  if (const auto n = find(key); n && !n->IsNull()) x = Eigen::MatrixXd::Zero(1, 1);
}

bool Prober::is_target(std::string_view key) const { return current_path() == parent_ && key == key_; }

void Prober::note(std::string_view key, std::string kind) {
  if (!is_target(key)) return;
  declared = true;
  what = std::move(kind);
}

std::optional<YAML::Node> Prober::find(std::string_view key) const {
  const Frame& fr = frames_.back();
  if (fr.scalar_key != nullptr) return key == fr.scalar_key ? std::optional(fr.node) : std::nullopt;
  if (!fr.node.IsMap()) return std::nullopt;
  for (auto it = fr.node.begin(); it != fr.node.end(); ++it)
    if (it->first.Scalar() == key) return it->second;
  return std::nullopt;
}

std::optional<YAML::Node> Prober::scalar(std::string_view key) const {
  const auto n = find(key);
  return n && n->IsScalar() ? n : std::nullopt;
}

std::optional<double> Prober::parsed(const std::string& text, Unit unit, const Constraint& c) {
  try {
    const double si = parse_quantity(text, unit);
    if (c.allows(si)) return si;
  } catch (const UnitError&) {
  }
  return std::nullopt;
}

std::optional<double> Prober::quantity(std::string_view key, Unit unit, const Constraint& c) const {
  const auto n = scalar(key);
  return n ? parsed(n->Scalar(), unit, c) : std::nullopt;
}

namespace {

/// The Prober's answer for the key of steps[i] (its section: the steps before it),
/// with the tree as it stands.
Prober probe(const YAML::Node& root, const std::vector<PathStep>& steps, std::size_t i, const SchemaVisits& schema) {
  const std::vector<PathStep> parent(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(i));
  Prober p(root, path_text(parent), steps[i].key);
  schema.probe(p);
  return p;
}

bool has_key(const YAML::Node& map, const std::string& key) {
  for (auto it = map.begin(); it != map.end(); ++it)
    if (it->first.Scalar() == key) return true;
  return false;
}

/// Applies one --set option to the tree.
void apply_set(YAML::Node& root, const std::string& option, Origins& origins,
               std::map<std::string, std::string>& set_paths, const std::map<std::string, std::string>& shorthand,
               const SchemaVisits& schema, std::vector<Deferred>& deferred) {
  const SetOption parsed_option = parse_set_option(option);
  const std::string& where = parsed_option.where;
  const auto fail = [&](const std::string& msg) { throw ScenarioError(where, std::nullopt, std::nullopt, msg); };
  const std::vector<PathStep>& steps = parsed_option.steps;
  const std::string& value_text = parsed_option.value;
  const std::string canonical = path_text(steps);
  const auto [previous, first_time] = set_paths.emplace(canonical, where);
  if (!first_time) fail(canonical + " is set twice (also by " + previous->second + ")");

  check_size(value_text.size(), where, "the value");
  check_text(value_text, where);
  check_depth(value_text, where, true);
  const Parsed parsed = parse_yaml(value_text, where, true);
  if (parsed.documents > 1) fail("the value holds " + std::to_string(parsed.documents) + " YAML documents");
  const YAML::Node value = parsed.documents == 0 ? YAML::Node(YAML::NodeType::Null) : parsed.root;

  YAML::Node cur;
  cur.reset(root);
  std::string walked;
  std::vector<std::string> created;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const PathStep& st = steps[i];
    const bool last = i + 1 == steps.size();
    const std::string here =
        st.index ? walked + "[" + std::to_string(*st.index) + "]" : (walked.empty() ? st.key : walked + "." + st.key);
    if (!st.index) {
      if (!cur.IsMap()) {
        if (!cur.IsNull())
          fail("cannot set " + canonical + ": " + walked + " is " + node_kind(cur) + ", not a mapping");
        cur = YAML::Node(YAML::NodeType::Map);
      }
      if (last) {
        cur[st.key] = value;
      } else {
        if (!has_key(cur, st.key)) {
          if (steps[i + 1].index) {
            // A list the tree does not hold is first filled with its default entries.
            const Prober p = probe(root, steps, i, schema);
            if (!p.declared) {
              // No such key here (unknown, or in a section that does not apply): the
              // value goes in as it is and the reader reports the key at this option.
              cur[st.key] = value;
              created.push_back(here);
              break;
            }
            if (!p.is_list) fail("cannot set " + canonical + ": " + here + " is " + p.what + ", not a list");
            cur[st.key] = p.default_list;
          } else {
            cur[st.key] = YAML::Node(YAML::NodeType::Map);
          }
          created.push_back(here);
        }
        YAML::Node next = cur[st.key];
        cur.reset(next);
      }
    } else {
      if (!cur.IsSequence()) {
        const std::string message =
            "cannot set " + canonical + ": " + walked + " is " + node_kind(cur) + ", not a list";
        if (!steps[i - 1].index && !probe(root, steps, i - 1, schema).declared) {
          deferred.push_back(Deferred{where, message});
          return;
        }
        fail(message);
      }
      if (*st.index >= cur.size())
        fail("cannot set " + canonical + ": index " + std::to_string(*st.index) + " is out of range (" + walked +
             " has " + std::to_string(cur.size()) + (cur.size() == 1 ? " entry)" : " entries)"));
      if (last) {
        cur[*st.index] = value;
      } else {
        YAML::Node next = cur[*st.index];
        const auto sh = shorthand.find(walked);
        if (next.IsScalar() && sh != shorthand.end() && !steps[i + 1].index) {
          if (i + 2 == steps.size() && steps[i + 1].key == sh->second) {
            cur[*st.index] = value;
            break;
          }
          YAML::Node entry(YAML::NodeType::Map);
          entry[sh->second] = next;
          cur[*st.index] = entry;
          next.reset(cur[*st.index]);
        }
        cur.reset(next);
      }
    }
    walked = here;
  }
  origins.emplace_back(canonical, where);
  for (const auto& c : created) origins.emplace_back(c, where);
}

}  // namespace

std::vector<Deferred> apply_options(YAML::Node& root, const std::vector<std::string>& set_options, Origins& origins,
                                    const Reporter& rep, const SchemaVisits& schema) {
  std::vector<Deferred> deferred;
  if (set_options.empty()) return deferred;
  ShorthandCollector sc;
  schema.shorthands(sc);
  std::map<std::string, std::string> set_paths;
  for (const auto& option : set_options) apply_set(root, option, origins, set_paths, sc.keys, schema, deferred);
  TreeWalker(rep).walk(root, "", 1);
  return deferred;
}

void check_deferred(const std::vector<Deferred>& deferred) {
  if (!deferred.empty())
    throw ScenarioError(deferred.front().where, std::nullopt, std::nullopt, deferred.front().message);
}

}  // namespace detail
}  // namespace pztsim::scenario
