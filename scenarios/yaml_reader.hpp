#pragma once
/// \file
/// The reading visitor: reads a parsed YAML tree into the keys that the visit
/// functions of scenario.hpp declare (internal to scenarios/; the file format is
/// docs/scenario-format.md, the error format loader.hpp).
///
/// For each key the visit declares in the current section, the Reader looks it up in
/// the mapping there (or, for a shorthand list entry that is a bare scalar, takes the
/// scalar for its scalar_key); a key that the file does not write keeps its default,
/// a required one is reported missing. A value is checked against its kind
///   number    parse_quantity(text, unit) (units.hpp), then Constraint::allows
///   integer   [+]digits exactly, or a decimal number that is integral, |x| <= 2^53,
///             inside the range of the type; then Constraint::allows
///   boolean   exactly `true` or `false`
///   text      charset_allows(charset, text)
///   choice    one of the options
///   numbers, texts   a list of entries each checked as above
///   matrix    a scalar (1x1), a flat list (a row, or a column for Shape::column), or
///             a list of equally long non-empty rows; then the Shape
/// and written to the object. After a section, its keys that were not declared are
/// reported unknown; after the whole visit (finish), the first cross-field rule
/// (check, check_pair) that failed. Every message names the key path and the value
/// as written (shown()), at the position of yaml_messages.hpp.

#include <charconv>
#include <cmath>
#include <limits>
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

namespace pztsim::scenario::detail {

class Reader : public VisitorBase<Reader> {
 public:
  Reader(const Reporter& rep, const YAML::Node& root) : rep_(rep) {
    frames_.push_back(Frame{root, true, root.Mark(), "", {}, nullptr});
    record("", root.Mark());
  }

  /// After visit(reader, scenario): unknown keys at the top level, then the first
  /// failed cross-field rule.
  void finish();

  /// Reports `message` at the key `path` (or, when the file does not write it, at the
  /// nearest enclosing key that it writes); a rule broken by a --set option may name
  /// a key of the file, so the options applied are appended then.
  [[noreturn]] void fail_at(const std::string& path, const std::string& message) const;

  void number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view,
              Need need = Need::optional);

  void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                       std::string_view);

  template <class Int>
  void integer(std::string_view key, Int& x, const Constraint& c, std::string_view) {
    const auto f = lookup(key);
    if (!f) return;
    const std::string path = path_of(key);
    expect_scalar(path, f->key, f->value, "expected an integer");
    const std::string& s = f->value.Scalar();
    const YAML::Mark mark = f->value.Mark();
    const std::string range = "[" + std::to_string(std::numeric_limits<Int>::min()) + ", " +
                              std::to_string(std::numeric_limits<Int>::max()) + "]";
    if (is_nan_or_inf_spelling(s))
      rep_.fail(path, mark, path + " = " + shown(f->value) + ": NaN and infinity are not allowed");
    Int v{};
    std::string_view d = s;
    if (!d.empty() && d.front() == '+') d.remove_prefix(1);
    const auto [ptr, ec] = std::from_chars(d.data(), d.data() + d.size(), v);
    if (ec != std::errc() || ptr != d.data() + d.size()) {
      if (!looks_like_number(s)) rep_.fail(path, mark, path + " = " + shown(f->value) + ": expected an integer");
      double dv = 0;
      try {
        dv = parse_number(s);
      } catch (const UnitError& e) {
        rep_.fail(path, mark, path + " = " + shown(f->value) + ": " + e.what());
      }
      const bool integral = std::floor(dv) == dv && std::abs(dv) <= 9007199254740992.0;
      if (!integral || dv < static_cast<double>(std::numeric_limits<Int>::min()) ||
          dv > static_cast<double>(std::numeric_limits<Int>::max()))
        rep_.fail(path, mark, path + " = " + shown(f->value) + ": expected an integer in " + range);
      v = static_cast<Int>(dv);
    }
    if (!c.allows(static_cast<double>(v))) rep_.fail(path, mark, path + " = " + s + " violates " + c.describe(key));
    x = v;
    record(path, mark);
  }

  void boolean(std::string_view key, bool& x, std::string_view);

  void text(std::string_view key, std::string& x, Charset cs, std::string_view, Need need = Need::optional);

  void choice(std::string_view key, std::string& x, const Choices& options, std::string_view,
              Need need = Need::optional);

  void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& c, std::string_view);

  void texts(std::string_view key, std::vector<std::string>& x, Charset cs, std::string_view);

  /// The list under `key` (`what` names what it should be), each entry read by
  /// read(entry path, node).
  template <class T, class Read>
  void scalar_list(std::string_view key, std::vector<T>& x, const char* what, Read&& read) {
    const auto f = lookup(key);
    if (!f) return;
    const std::string path = path_of(key);
    if (f->value.IsNull()) rep_.fail(path, f->key.Mark(), path + " has no value (write [] for an empty list)");
    if (!f->value.IsSequence())
      rep_.fail(path, f->value.Mark(),
                path + ": expected " + what + ", got " + node_kind(f->value) +
                    (f->value.IsScalar() ? " " + shown(f->value) : ""));
    std::vector<T> out;
    std::size_t i = 0;
    for (auto it = f->value.begin(); it != f->value.end(); ++it, ++i)
      out.push_back(read(path + "[" + std::to_string(i) + "]", *it));
    x = std::move(out);
    record(path, f->value.Mark());
  }

  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view,
              Need need = Need::optional);

  void excluded(std::string_view key, std::string_view reason);

  template <class F>
  void check(bool ok, std::string_view key_path, F&& message) {
    if (!ok && !pending_) pending_ = Pending{path_of(key_path), message()};
  }
  template <class F, class G>
  void check_pair(bool ok, std::string_view key_a, F&& message_a, std::string_view key_b, G&& message_b) {
    if (ok || pending_) return;
    const std::string a = path_of(key_a), b = path_of(key_b);
    if (marks_.count(a) == 0 && marks_.count(b) != 0)
      pending_ = Pending{b, message_b()};
    else
      pending_ = Pending{a, message_a()};
  }

  template <class F>
  void section(std::string_view key, F&& body, std::string_view, Need need = Need::optional) {
    const auto f = lookup(key);
    const std::string path = path_of(key);
    if (!f) {
      if (need == Need::required) missing(key);
      push_frame(key, "", YAML::Node(), false, frames_.back().mark, nullptr);
      body();
      pop_frame();
      return;
    }
    if (f->value.IsNull()) rep_.fail(path, f->key.Mark(), path + " has no value (write {} for an empty section)");
    if (!f->value.IsMap())
      rep_.fail(path, f->value.Mark(), path + ": expected a mapping (a section of keys), got " + node_kind(f->value));
    record(path, f->value.Mark());
    push_frame(key, "", f->value, true, f->value.Mark(), nullptr);
    body();
    check_unknown();
    pop_frame();
  }

  template <class Item>
  void list(std::string_view key, std::vector<Item>& items, ListRule rule, std::string_view,
            Need need = Need::optional) {
    const auto f = lookup(key);
    const std::string path = path_of(key);
    if (!f) {
      if (need == Need::required) missing(key);
      return;
    }
    const YAML::Node& v = f->value;
    if (v.IsNull()) rep_.fail(path, f->key.Mark(), path + " has no value (expected a list)");
    if (!v.IsSequence()) rep_.fail(path, v.Mark(), path + ": expected a list, got " + node_kind(v));
    if (v.size() < rule.min_size)
      rep_.fail(path, v.Mark(),
                path + " needs at least " + std::to_string(rule.min_size) + " entr" +
                    (rule.min_size == 1 ? "y" : "ies") + ", has " + std::to_string(v.size()));
    record(path, v.Mark());
    items.assign(v.size(), Item{});
    for (std::size_t i = 0; i < items.size(); ++i) {
      const YAML::Node item = v[i];
      const std::string suffix = "[" + std::to_string(i) + "]";
      const std::string ipath = path + suffix;
      record(ipath, item.Mark());
      if (item.IsMap()) {
        push_frame(key, suffix, item, true, item.Mark(), nullptr);
        visit(*this, items[i]);
        check_unknown();
        pop_frame();
      } else if (item.IsScalar() && rule.scalar_key != nullptr) {
        push_frame(key, suffix, item, true, item.Mark(), rule.scalar_key);
        visit(*this, items[i]);
        pop_frame();
      } else {
        rep_.fail(ipath, item.Mark(),
                  ipath + ": expected a mapping" +
                      (rule.scalar_key ? " or a bare " + std::string(rule.scalar_key) + " value" : std::string()) +
                      ", got " + node_kind(item));
      }
    }
  }

 private:
  struct Frame {
    YAML::Node node;  ///< the mapping (or the scalar of a shorthand entry); undefined when absent
    bool present;
    YAML::Mark mark;
    std::string path;
    std::vector<std::string> known;
    const char* scalar_key;  ///< a bare scalar entry standing for this key
  };
  struct Found {
    YAML::Node key, value;
  };
  struct Pending {
    std::string path, message;
  };

  void push_frame(std::string_view key, const std::string& suffix, const YAML::Node& node, bool present,
                  const YAML::Mark& mark, const char* scalar_key);
  void pop_frame() {
    frames_.pop_back();
    leave();
  }

  void record(const std::string& path, const YAML::Mark& mark) {
    if (!mark.is_null()) marks_[path] = mark;
  }

  std::optional<Found> lookup(std::string_view key);

  void expect_scalar(const std::string& path, const YAML::Node& key, const YAML::Node& value,
                     const std::string& expectation);

  /// A text value (of a key or a list entry) must use the characters of its Charset.
  void check_charset(const std::string& path, const YAML::Node& value, Charset cs);

  double read_quantity(const std::string& path, std::string_view key, const YAML::Node& key_node,
                       const YAML::Node& value, Unit unit, const Constraint& c);

  [[noreturn]] void missing(std::string_view key, const std::string& extra = "");

  void check_unknown();

  const Reporter& rep_;
  std::vector<Frame> frames_;
  std::map<std::string, YAML::Mark> marks_;
  std::optional<Pending> pending_;
};

}  // namespace pztsim::scenario::detail
