#pragma once
/// \file
/// `--set PATH=VALUE` on the YAML tree of a scenario, before it is read (internal
/// to scenarios/ except parse_set_path; the behaviour is documented in loader.hpp
/// and docs/scenario-format.md).
///
/// An option is split at its first '='; PATH (trailing blanks removed) must match
///   PATH  = KEY ( "." KEY | "[" INDEX "]" )*      KEY = [A-Za-z0-9_]+,
///   INDEX = 1 to 9 decimal digits
/// and VALUE passes the checks of a file (input_guard.hpp) and parses as at most one
/// YAML document (none: null). Applying it walks the tree along PATH from the root:
///   KEY on a mapping             descends, creating an empty mapping for a missing
///                                key, or, when the next step is an INDEX, the list
///                                that the schema declares there with its default
///                                entries (Prober; a key the schema does not declare
///                                there gets VALUE itself, and the reader reports it
///                                unknown at the option); the last KEY is set to VALUE
///   KEY on null                  turns it into a mapping first
///   KEY on a scalar or a list    fails ("not a mapping")
///   INDEX on a list              needs INDEX < size; a bare-scalar entry of a
///                                shorthand list becomes {scalar_key: scalar}
///   INDEX on anything else       fails ("not a list"), or is left to the reader
///                                (Deferred) when the key before is not in the schema
/// Every path set or created is recorded in Origins, so that errors about it are
/// reported at the option; a path set twice is an error.

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "scenarios/params.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/units.hpp"
#include "scenarios/yaml_messages.hpp"
#include "scenarios/yaml_writer.hpp"

namespace pztsim::scenario {

/// The path of a --set option "PATH=VALUE" (the text after `--set`), parsed as
/// above. Throws ScenarioError at "--set OPTION" for a missing '=' or PATH, or a
/// PATH that breaks the grammar (the message gives the position).
std::vector<PathStep> parse_set_path(std::string_view option);

namespace detail {

/// One --set option, split.
struct SetOption {
  std::string where;            ///< "--set OPTION", the position in messages
  std::string path;             ///< PATH as written, trailing blanks removed
  std::vector<PathStep> steps;  ///< PATH parsed
  std::string value;            ///< VALUE, YAML text
};

/// Splits and parses an option (the errors of parse_set_path). Throws ScenarioError.
SetOption parse_set_option(std::string_view option);

/// The lists whose entries may be bare scalars, and the key such an entry stands for.
class ShorthandCollector : public VisitorBase<ShorthandCollector> {
 public:
  std::map<std::string, std::string> keys;
  template <class Item>
  void list(std::string_view key, std::vector<Item>& items, ListRule rule, std::string_view doc,
            Need need = Need::optional) {
    if (rule.scalar_key != nullptr) keys[path_of(key)] = rule.scalar_key;
    VisitorBase<ShorthandCollector>::list(key, items, rule, doc, need);
  }
};

/// What the schema declares at the key `parent.key` (or `key` at the top level), for
/// a --set option that indexes a list the tree does not hold. The visit runs on a
/// default object and takes from the tree what the reader would read and branch on
/// (the choices, the presence of a matrix, every valid value; a value the reader
/// rejects stays the default, since the reader reports it first). If the visit
/// reaches the section `parent` and it declares `key`, declared is set, with what
/// the key is and, for a list of entries, numbers or text (or a matrix), its default
/// value as resolved_yaml writes it.
class Prober : public VisitorBase<Prober> {
 public:
  Prober(const YAML::Node& root, std::string parent, std::string key)
      : parent_(std::move(parent)), key_(std::move(key)) {
    frames_.push_back(Frame{root, nullptr});
  }

  bool declared = false;
  bool is_list = false;
  std::string what;         ///< for a key that is not a list: "a length", "a section", ...
  YAML::Node default_list;  ///< for a list: its default value (a sequence)

  void number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view, Need = Need::optional);
  void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                       std::string_view);
  template <class Int>
  void integer(std::string_view key, Int& x, const Constraint& c, std::string_view) {
    note(key, "an integer");
    const auto n = scalar(key);
    if (!n) return;
    std::string_view t = n->Scalar();
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    Int v{};
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec == std::errc() && ptr == t.data() + t.size() && c.allows(static_cast<double>(v))) x = v;
  }
  void boolean(std::string_view key, bool& x, std::string_view);
  void text(std::string_view key, std::string& x, Charset cs, std::string_view, Need = Need::optional);
  void choice(std::string_view key, std::string& x, const Choices& options, std::string_view, Need = Need::optional);
  void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& c, std::string_view);
  void texts(std::string_view key, std::vector<std::string>& x, Charset cs, std::string_view);
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view,
              Need = Need::optional);

  template <class F>
  void section(std::string_view key, F&& body, std::string_view, Need = Need::optional) {
    note(key, "a section");
    const auto n = find(key);
    enter(key);
    frames_.push_back(Frame{n && n->IsMap() ? *n : YAML::Node(), nullptr});
    body();
    frames_.pop_back();
    leave();
  }
  template <class Item>
  void list(std::string_view key, std::vector<Item>& items, ListRule rule, std::string_view, Need = Need::optional) {
    note_list(key, [&](Writer& w) { w.list(key, items, rule, ""); });
    const auto n = find(key);
    std::vector<YAML::Node> entries;
    if (n && n->IsSequence()) {
      for (auto it = n->begin(); it != n->end(); ++it) entries.push_back(*it);
      items.assign(entries.size(), Item{});
    }
    for (std::size_t i = 0; i < items.size(); ++i) {
      enter(key, index_text(i));
      const YAML::Node e = i < entries.size() ? entries[i] : YAML::Node();
      if (e.IsScalar() && rule.scalar_key != nullptr)
        frames_.push_back(Frame{e, rule.scalar_key});
      else
        frames_.push_back(Frame{e.IsMap() ? e : YAML::Node(), nullptr});
      visit(self(), items[i]);
      frames_.pop_back();
      leave();
    }
  }

 private:
  struct Frame {
    YAML::Node node;         ///< the mapping, or the scalar of a shorthand entry; else null
    const char* scalar_key;  ///< the key a shorthand entry stands for
  };

  bool is_target(std::string_view key) const;
  void note(std::string_view key, std::string kind);
  template <class F>
  void note_list(std::string_view key, F&& write) {
    if (!is_target(key)) return;
    declared = true;
    is_list = true;
    default_list = written(key, write);
  }

  std::optional<YAML::Node> find(std::string_view key) const;
  std::optional<YAML::Node> scalar(std::string_view key) const;
  static std::optional<double> parsed(const std::string& text, Unit unit, const Constraint& c);
  std::optional<double> quantity(std::string_view key, Unit unit, const Constraint& c) const;

  std::string parent_, key_;
  std::vector<Frame> frames_;
};

/// The visits of a default object of the schema that applying options needs: with
/// a ShorthandCollector and with a Prober (the scenario, or the keys of read_keys).
struct SchemaVisits {
  std::function<void(ShorthandCollector&)> shorthands;
  std::function<void(Prober&)> probe;
};

/// SchemaVisits that call declare(v); declare must outlive them.
template <class Declare>
SchemaVisits schema_visits(const Declare& declare) {
  return SchemaVisits{[&declare](ShorthandCollector& v) { declare(v); }, [&declare](Prober& v) { declare(v); }};
}

/// An option left to the reader: it indexes a node of the file that is not a list,
/// under a key that the schema does not declare there, so the reader reports that
/// key of the file (unknown, or not allowed here); `message` stands if it does not.
struct Deferred {
  std::string where, message;
};

/// Applies the --set options in order to root, then checks the tree again
/// (TreeWalker); returns the options left to the reader. Throws ScenarioError.
std::vector<Deferred> apply_options(YAML::Node& root, const std::vector<std::string>& set_options, Origins& origins,
                                    const Reporter& rep, const SchemaVisits& schema);

/// When the reader has found no error, an option left to it still fails.
void check_deferred(const std::vector<Deferred>& deferred);

}  // namespace detail
}  // namespace pztsim::scenario
