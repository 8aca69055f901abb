#include "scenarios/params.hpp"

#include "scenarios/registry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

#include "core/error.hpp"

namespace pztsim::scenario {

// ---------------------------------------------------------------------------------
// Paths
// ---------------------------------------------------------------------------------

std::vector<PathStep> parse_path(std::string_view path) {
  std::vector<PathStep> steps;
  std::size_t i = 0;
  const auto is_key_char = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  };
  if (path.empty()) throw std::invalid_argument("the path is empty");
  for (;;) {
    const std::size_t start = i;
    while (i < path.size() && is_key_char(path[i])) ++i;
    if (i == start)
      throw std::invalid_argument("expected a key at position " + std::to_string(start + 1) +
                                  " (keys use [A-Za-z0-9_])");
    steps.push_back(PathStep{std::string(path.substr(start, i - start)), std::nullopt});
    while (i < path.size() && path[i] == '[') {
      const std::size_t digits = ++i;
      while (i < path.size() && path[i] >= '0' && path[i] <= '9') ++i;
      if (i == digits || i >= path.size() || path[i] != ']' || i - digits > 9)
        throw std::invalid_argument("expected [INDEX] at position " + std::to_string(digits + 1));
      steps.push_back(PathStep{"", static_cast<std::size_t>(std::stoul(std::string(path.substr(digits, i - digits))))});
      ++i;
    }
    if (i == path.size()) break;
    if (path[i] != '.')
      throw std::invalid_argument(std::string("unexpected '") + path[i] + "' at position " + std::to_string(i + 1));
    ++i;
  }
  return steps;
}

std::string path_text(const std::vector<PathStep>& steps) {
  std::string out;
  for (const auto& st : steps) {
    if (st.index)
      out += "[" + std::to_string(*st.index) + "]";
    else {
      if (!out.empty()) out += '.';
      out += st.key;
    }
  }
  return out;
}

namespace {

std::string element(std::string_view base, std::size_t i) { return std::string(base) + "[" + std::to_string(i) + "]"; }
std::string element(std::string_view base, Eigen::Index r, Eigen::Index c) {
  return std::string(base) + "[" + std::to_string(r) + "][" + std::to_string(c) + "]";
}

// ---------------------------------------------------------------------------------
// Validation of a scenario in memory
// ---------------------------------------------------------------------------------

class Checker : public VisitorBase<Checker> {
 public:
  explicit Checker(std::string where) : where_(std::move(where)) {}

  void number(std::string_view key, double& x, Unit, const Constraint& c, std::string_view, Need = Need::optional) {
    limit(path_of(key), key, x, c);
  }
  void optional_number(std::string_view key, std::optional<double>& x, Unit, const Constraint& c, std::string_view) {
    if (x) limit(path_of(key), key, *x, c);
  }
  template <class Int>
  void integer(std::string_view key, Int& x, const Constraint& c, std::string_view) {
    if (!c.allows(static_cast<double>(x)))
      fail(path_of(key) + " = " + std::to_string(x) + " violates " + c.describe(key));
  }
  void text(std::string_view key, std::string& x, Charset cs, std::string_view, Need need = Need::optional) {
    if (x.empty() && need == Need::required) fail("missing required key '" + path_of(key) + "'");
    if (!x.empty() && !charset_allows(cs, x))
      fail(path_of(key) + " = \"" + x + "\" must match " + std::string(charset_rule(cs)));
  }
  void choice(std::string_view key, std::string& x, const Choices& options, std::string_view, Need = Need::optional) {
    if (std::find(options.begin(), options.end(), x) == options.end()) {
      std::string valid;
      for (auto o : options) {
        if (!valid.empty()) valid += ", ";
        valid += o;
      }
      fail(path_of(key) + " = \"" + x + "\": unknown " + std::string(key) + "; valid: " + valid);
    }
  }
  void numbers(std::string_view key, std::vector<double>& x, Unit, const Constraint& c, std::string_view) {
    for (std::size_t i = 0; i < x.size(); ++i) limit(element(path_of(key), i), key, x[i], c);
  }
  void texts(std::string_view key, std::vector<std::string>& x, Charset cs, std::string_view) {
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!charset_allows(cs, x[i]))
        fail(element(path_of(key), i) + " = \"" + x[i] + "\"" +
             (cs == Charset::nonempty ? std::string(" must not be empty")
                                      : " must match " + std::string(charset_rule(cs))));
  }
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view,
              Need need = Need::optional) {
    if (!x) {
      if (need == Need::required) fail("missing required key '" + path_of(key) + "'");
      return;
    }
    const std::string got = path_of(key) + " is " + std::to_string(x->rows()) + "x" + std::to_string(x->cols());
    if (x->size() == 0) fail(got + ": a matrix must not be empty");
    if (shape == Shape::square && x->rows() != x->cols()) fail(got + ": expected a square matrix");
    if (shape == Shape::column && x->cols() != 1) fail(got + ": expected a column (n x 1)");
    if (shape == Shape::row && x->rows() != 1) fail(got + ": expected a row (1 x n)");
    for (Eigen::Index r = 0; r < x->rows(); ++r)
      for (Eigen::Index c = 0; c < x->cols(); ++c)
        if (!std::isfinite((*x)(r, c))) fail(element(path_of(key), r, c) + " is not finite");
  }
  template <class F>
  void check(bool ok, std::string_view key_path, F&& message) {
    if (!ok) fail(path_of(key_path) + " " + message());
  }
  template <class Item>
  void list(std::string_view key, std::vector<Item>& items, ListRule rule, std::string_view doc,
            Need need = Need::optional) {
    if (items.size() < rule.min_size)
      fail(path_of(key) + " needs at least " + std::to_string(rule.min_size) + " entries, has " +
           std::to_string(items.size()));
    VisitorBase<Checker>::list(key, items, rule, doc, need);
  }

 private:
  void limit(const std::string& path, std::string_view key, double x, const Constraint& c) {
    if (!std::isfinite(x)) fail(path + " = " + format_number(x) + ": NaN and infinity are not allowed");
    if (!c.allows(x)) fail(path + " = " + format_number(x) + " violates " + c.describe(key));
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw ScenarioError(where_, std::nullopt, std::nullopt, message);
  }
  std::string where_;
};

// ---------------------------------------------------------------------------------
// Get and set by path
// ---------------------------------------------------------------------------------

class PathAccess : public VisitorBase<PathAccess> {
 public:
  PathAccess(std::string target, std::optional<double> new_value) : target_(std::move(target)), new_value_(new_value) {}

  bool found = false;
  double value = 0;
  std::string problem;  ///< the path names a key that is not a settable number
  // Of a real-valued key found: where it is, its key, unit and rule.
  double* address = nullptr;
  std::string found_key;
  Unit unit = Unit::Dimensionless;
  Constraint rule;

  void number(std::string_view k, double& x, Unit u, const Constraint& c, std::string_view, Need = Need::optional) {
    real(path_of(k), k, x, c, u);
  }
  void optional_number(std::string_view k, std::optional<double>& x, Unit u, const Constraint& c, std::string_view) {
    if (path_of(k) != target_) return;
    if (!x) {
      found = true;
      problem = "is not set (an optional key that is not given)";
      return;
    }
    real(path_of(k), k, *x, c, u);
  }
  template <class Int>
  void integer(std::string_view key, Int& x, const Constraint& c, std::string_view) {
    if (path_of(key) != target_) return;
    found = true;
    value = static_cast<double>(x);
    if (!new_value_) return;
    const double v = *new_value_;
    if (!(std::floor(v) == v) || v < static_cast<double>(std::numeric_limits<Int>::min()) ||
        v > static_cast<double>(std::numeric_limits<Int>::max()))
      fail(target_ + " = " + format_number(v) + ": expected an integer");
    if (!c.allows(v)) fail(target_ + " = " + format_number(v) + " violates " + c.describe(key));
    x = static_cast<Int>(v);
  }
  void boolean(std::string_view key, bool&, std::string_view) { other(key, "a boolean"); }
  void text(std::string_view key, std::string&, Charset, std::string_view, Need = Need::optional) {
    other(key, "text");
  }
  void choice(std::string_view key, std::string&, const Choices&, std::string_view, Need = Need::optional) {
    other(key, "a choice");
  }
  void numbers(std::string_view k, std::vector<double>& x, Unit u, const Constraint& c, std::string_view) {
    other(k, "a list; give an entry such as " + element(path_of(k), 0));
    for (std::size_t i = 0; i < x.size(); ++i) real(element(path_of(k), i), k, x[i], c, u);
  }
  /// Text lists are not parameters: their path and entries are named as text.
  void texts(std::string_view key, std::vector<std::string>& x, Charset, std::string_view) {
    other(key, "a list of text");
    for (std::size_t i = 0; i < x.size(); ++i)
      if (element(path_of(key), i) == target_) {
        found = true;
        problem = "is text, not a number";
      }
  }
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape, std::string_view, Need = Need::optional) {
    if (!x) return;
    other(key, "a matrix; give an entry such as " + element(path_of(key), 0, 0));
    for (Eigen::Index r = 0; r < x->rows(); ++r)
      for (Eigen::Index c = 0; c < x->cols(); ++c)
        real(element(path_of(key), r, c), key, (*x)(r, c), Constraint::any(), Unit::Dimensionless);
  }

 private:
  void real(const std::string& path, std::string_view k, double& x, const Constraint& c, Unit u) {
    if (path != target_) return;
    found = true;
    value = x;
    address = &x;
    found_key = std::string(k);
    unit = u;
    rule = c;
    if (!new_value_) return;
    const double v = *new_value_;
    if (!std::isfinite(v)) fail(target_ + " = " + format_number(v) + ": NaN and infinity are not allowed");
    if (!c.allows(v)) fail(target_ + " = " + format_number(v) + " violates " + c.describe(k));
    x = v;
  }
  void other(std::string_view key, const std::string& what) {
    if (path_of(key) != target_) return;
    found = true;
    problem = "is " + what + ", not a number";
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw ScenarioError(target_, std::nullopt, std::nullopt, message);
  }
  std::string target_;
  std::optional<double> new_value_;
};

/// Real-valued paths (and, separately, integer paths).
class Lister : public VisitorBase<Lister> {
 public:
  std::vector<std::string> reals, integers;
  void number(std::string_view key, double&, Unit, const Constraint&, std::string_view, Need = Need::optional) {
    reals.push_back(path_of(key));
  }
  void optional_number(std::string_view key, std::optional<double>& x, Unit, const Constraint&, std::string_view) {
    if (x) reals.push_back(path_of(key));
  }
  template <class Int>
  void integer(std::string_view key, Int&, const Constraint&, std::string_view) {
    integers.push_back(path_of(key));
  }
  void numbers(std::string_view key, std::vector<double>& x, Unit, const Constraint&, std::string_view) {
    for (std::size_t i = 0; i < x.size(); ++i) reals.push_back(element(path_of(key), i));
  }
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape, std::string_view, Need = Need::optional) {
    if (!x) return;
    for (Eigen::Index r = 0; r < x->rows(); ++r)
      for (Eigen::Index c = 0; c < x->cols(); ++c) reals.push_back(element(path_of(key), r, c));
  }
};

/// Every visited value as "path=value" (exact numbers), for equivalent().
class Flattener : public VisitorBase<Flattener> {
 public:
  std::vector<std::string> items;
  void number(std::string_view key, double& x, Unit, const Constraint&, std::string_view, Need = Need::optional) {
    add(key, format_number(x));
  }
  void optional_number(std::string_view key, std::optional<double>& x, Unit, const Constraint&, std::string_view) {
    add(key, x ? format_number(*x) : "~");
  }
  template <class Int>
  void integer(std::string_view key, Int& x, const Constraint&, std::string_view) {
    add(key, std::to_string(x));
  }
  void boolean(std::string_view key, bool& x, std::string_view) { add(key, x ? "true" : "false"); }
  void text(std::string_view key, std::string& x, Charset, std::string_view, Need = Need::optional) {
    add(key, "\"" + x + "\"");
  }
  void choice(std::string_view key, std::string& x, const Choices&, std::string_view, Need = Need::optional) {
    add(key, x);
  }
  void numbers(std::string_view key, std::vector<double>& x, Unit, const Constraint&, std::string_view) {
    std::string v = "[";
    for (double d : x) v += format_number(d) + ",";
    add(key, v + "]");
  }
  void texts(std::string_view key, std::vector<std::string>& x, Charset, std::string_view) {
    std::string v = "[";
    for (const auto& t : x) v += std::to_string(t.size()) + ":" + t + ",";  // lengths keep it unambiguous
    add(key, v + "]");
  }
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape, std::string_view, Need = Need::optional) {
    if (!x) {
      add(key, "~");
      return;
    }
    std::string v = std::to_string(x->rows()) + "x" + std::to_string(x->cols()) + ":";
    for (Eigen::Index r = 0; r < x->rows(); ++r)
      for (Eigen::Index c = 0; c < x->cols(); ++c) v += format_number((*x)(r, c)) + ",";
    add(key, v);
  }
  template <class Item>
  void list(std::string_view key, std::vector<Item>& items_, ListRule rule, std::string_view doc,
            Need need = Need::optional) {
    add(key, "#" + std::to_string(items_.size()));
    VisitorBase<Flattener>::list(key, items_, rule, doc, need);
  }

 private:
  void add(std::string_view key, const std::string& v) { items.push_back(path_of(key) + "=" + v); }
};

// ---------------------------------------------------------------------------------
// The parameter listing
// ---------------------------------------------------------------------------------

struct Row {
  std::string path, type, def, rule, doc;
};

std::string short_number(double x) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string with_unit(double x, Unit unit) {
  std::string s = short_number(x);
  if (unit != Unit::Dimensionless) s += " " + std::string(si_symbol(unit));
  if (unit == Unit::AngularFrequency) s += " (" + short_number(x / (2 * std::numbers::pi)) + " Hz)";
  return s;
}

class Describer : public VisitorBase<Describer> {
 public:
  explicit Describer(const std::map<std::string, std::string>& overrides) : overrides_(overrides) {
    generic_index_ = true;
  }
  std::vector<Row> rows;
  std::vector<std::pair<std::string, std::vector<std::string>>> choices;  ///< path, options (current first)

  void number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view doc,
              Need need = Need::optional) {
    add(key, std::string(si_symbol(unit)), need == Need::required ? "(required)" : with_unit(x, unit), c.describe(key),
        doc);
  }
  void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                       std::string_view doc) {
    add(key, std::string(si_symbol(unit)), x ? with_unit(*x, unit) : "(not given)", c.describe(key), doc);
  }
  template <class Int>
  void integer(std::string_view key, Int& x, const Constraint& c, std::string_view doc) {
    add(key, "integer", std::to_string(x), c.describe(key), doc);
  }
  void boolean(std::string_view key, bool& x, std::string_view doc) {
    add(key, "boolean", x ? "true" : "false", "", doc);
  }
  void text(std::string_view key, std::string& x, Charset cs, std::string_view doc, Need need = Need::optional) {
    add(key, "text",
        need == Need::required ? "(required)"
        : x.empty()            ? "\"\""
                               : "\"" + x + "\"",
        cs == Charset::any ? "" : std::string(charset_rule(cs)), doc);
  }
  void choice(std::string_view key, std::string& x, const Choices& options, std::string_view doc,
              Need need = Need::optional) {
    const auto it = overrides_.find(path_of(key));
    if (it != overrides_.end()) x = it->second;
    std::string all;
    std::vector<std::string> opts;
    for (auto o : options) {
      if (!all.empty()) all += '|';
      all += o;
      opts.emplace_back(o);
    }
    choices.emplace_back(path_of(key), opts);
    values_[path_of(key)] = x;
    add(key, all, need == Need::required ? "(required)" : x, "", doc);
  }
  /// The value a choice had in the run.
  static std::string last_value(const Describer& d, const std::string& path) {
    const auto it = d.values_.find(path);
    return it == d.values_.end() ? std::string() : it->second;
  }
  void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& c, std::string_view doc) {
    std::string def = "[";
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (i) def += ", ";
      def += short_number(x[i]);
    }
    add(key, "list of " + std::string(si_symbol(unit)), def + "]", c.describe(std::string(key) + "[i]"), doc);
  }
  void texts(std::string_view key, std::vector<std::string>& x, Charset cs, std::string_view doc) {
    std::string def = "[";
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (i) def += ", ";
      def += x[i];
    }
    add(key, "list of text", def + "]", cs == Charset::any ? "" : "each " + std::string(charset_rule(cs)), doc);
  }
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view doc,
              Need need = Need::optional) {
    const char* shape_text = shape == Shape::square ? "n x n" : shape == Shape::column ? "n x 1" : "1 x n";
    add(key, "matrix", need == Need::required ? "(required)" : x ? "(given)" : "(not given)", shape_text, doc);
  }

 private:
  void add(std::string_view key, std::string type, std::string def, std::string rule, std::string_view doc) {
    rows.push_back(Row{path_of(key), std::move(type), std::move(def), std::move(rule), std::string(doc)});
  }
  const std::map<std::string, std::string>& overrides_;
  std::map<std::string, std::string> values_;
};

bool has_prefix(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

/// Rows of one group: the run with `base` overrides, then every combination of the
/// other choices inside the group, so that keys of a branch (switching: hysteresis)
/// appear. A key that exists only for one value of a choice is marked with it
/// ("[only with switching: hysteresis]"). keep(path) selects the group's rows.
template <class Keep>
std::vector<Row> explore(const std::map<std::string, std::string>& base, Keep keep) {
  using Overrides = std::map<std::string, std::string>;
  std::vector<Row> out;
  std::map<Overrides, std::set<std::string>> present;  // the rows of each run
  std::vector<std::pair<std::string, std::vector<std::string>>> base_choices;
  std::map<std::string, std::string> base_values;
  std::deque<Overrides> queue{base};
  std::set<Overrides> done{base};
  const auto short_key = [](const std::string& path) { return path.substr(path.find_last_of('.') + 1); };
  // The choices of the tune section change no key of it: exploring their values (5
  // objectives × 3 global × 4 local methods × 3 scales) would multiply the runs for no
  // new row.
  const auto explorable = [&](const std::string& path) {
    return keep(path) && short_key(path) != "type" && path.rfind("tune.", 0) != 0;
  };
  while (!queue.empty()) {
    const Overrides overrides = queue.front();
    queue.pop_front();
    Scenario s;
    s.controllers.resize(1);
    s.cases.resize(1);
    s.montecarlo.parameters.resize(1);
    s.montecarlo.specs.resize(1);
    s.tune.parameters.resize(1);
    Describer d(overrides);
    visit(d, s);
    std::string condition;
    for (const auto& [k, v] : overrides)
      if (!base.count(k)) {
        if (!condition.empty()) condition += ", ";
        condition += short_key(k) + ": " + v;
      }
    auto& rows_here = present[overrides];
    std::size_t insert_at = 0;
    for (auto& row : d.rows) {
      if (!keep(row.path)) continue;
      const bool seen = std::any_of(out.begin(), out.end(), [&](const Row& r) { return r.path == row.path; });
      rows_here.insert(row.path);
      if (seen) {
        for (std::size_t i = 0; i < out.size(); ++i)
          if (out[i].path == row.path) insert_at = i + 1;
        continue;
      }
      if (!condition.empty()) row.doc += " [only with " + condition + "]";
      out.insert(out.begin() + static_cast<std::ptrdiff_t>(insert_at), row);
      ++insert_at;
    }
    for (const auto& [path, options] : d.choices) {
      if (!explorable(path) || overrides.count(path)) continue;
      if (overrides == base) {
        base_choices.emplace_back(path, options);
        base_values[path] = Describer::last_value(d, path);
      }
      for (const auto& o : options) {
        auto next = overrides;
        next[path] = o;
        if (done.insert(next).second) queue.push_back(next);
      }
    }
  }
  // Rows of the base run that every other value of one choice removes.
  for (const auto& [path, options] : base_choices) {
    const std::string& value = base_values[path];
    for (auto& row : out) {
      if (!present[base].count(row.path) || row.path == path) continue;
      bool only_default = options.size() > 1;
      for (const auto& o : options) {
        if (o == value) continue;
        auto variant = base;
        variant[path] = o;
        if (present[variant].count(row.path)) only_default = false;
      }
      if (only_default) row.doc += " [only with " + short_key(path) + ": " + value + "]";
    }
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------
// Public functions
// ---------------------------------------------------------------------------------

void validate(const Scenario& s, const std::string& where) {
  Scenario copy = s;
  Checker c(where);
  visit(c, copy);
}

std::vector<std::string> parameter_paths(const Scenario& s) {
  Scenario copy = s;
  Lister l;
  visit(l, copy);
  return l.reals;
}

namespace {
[[noreturn]] void unknown_path(const Scenario& s, const std::string& path) {
  Scenario copy = s;
  Lister l;
  visit(l, copy);
  std::vector<std::string> all = l.reals;
  all.insert(all.end(), l.integers.begin(), l.integers.end());
  const auto near = closest_match(path, all);
  throw ScenarioError(path, std::nullopt, std::nullopt,
                      "unknown parameter path '" + path + "'" + (near ? "; did you mean '" + *near + "'?" : "") +
                          " (parameter_paths() lists the paths of this scenario)");
}

std::string canonical_path(const std::string& path) {
  try {
    return path_text(parse_path(path));
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(path, std::nullopt, std::nullopt, "bad parameter path '" + path + "': " + e.what());
  }
}
}  // namespace

double get_parameter(const Scenario& s, const std::string& path) {
  const std::string target = canonical_path(path);
  Scenario copy = s;
  PathAccess a(target, std::nullopt);
  visit(a, copy);
  if (!a.found) unknown_path(s, target);
  if (!a.problem.empty()) throw ScenarioError(path, std::nullopt, std::nullopt, target + " " + a.problem);
  return a.value;
}

void set_parameter(Scenario& s, const std::string& path, double value_si) {
  const std::string target = canonical_path(path);
  Scenario copy = s;
  PathAccess a(target, value_si);
  visit(a, copy);
  if (!a.found) unknown_path(s, target);
  if (!a.problem.empty()) throw ScenarioError(path, std::nullopt, std::nullopt, target + " " + a.problem);
  validate(copy, path);
  s = std::move(copy);
}

std::optional<std::string> first_violation(Scenario& s) {
  try {
    Checker c("");
    visit(c, s);
  } catch (const ScenarioError& e) {
    return e.message();
  }
  return std::nullopt;
}

std::optional<std::string> ParameterBinding::violation(double v) const {
  if (!std::isfinite(v)) return path + " = " + format_number(v) + ": NaN and infinity are not allowed";
  if (!rule.allows(v)) return path + " = " + format_number(v) + " violates " + rule.describe(key);
  return std::nullopt;
}

ParameterBinding bind_parameter(Scenario& s, const std::string& path) {
  const std::string target = canonical_path(path);
  PathAccess a(target, std::nullopt);
  visit(a, s);
  if (!a.found) unknown_path(s, target);
  if (!a.problem.empty() || a.address == nullptr)
    throw ScenarioError(path, std::nullopt, std::nullopt,
                        target + " " + (a.problem.empty() ? "is not a number" : a.problem));
  return ParameterBinding{target, a.found_key, a.unit, a.rule, a.address};
}

bool equivalent(const Scenario& a, const Scenario& b) {
  Scenario ca = a, cb = b;
  Flattener fa, fb;
  visit(fa, ca);
  visit(fb, cb);
  return fa.items == fb.items;
}

std::vector<std::string> describe_keys(const std::function<void(KeyVisitor&)>& declare) {
  const std::map<std::string, std::string> no_overrides;
  Describer d(no_overrides);
  KeyVisitorFor<Describer> k(d);
  declare(k);
  std::vector<std::string> out;
  for (const auto& r : d.rows) out.push_back(r.path + " | " + r.type + " | " + r.def + " | " + r.rule + " | " + r.doc);
  return out;
}

std::string describe_parameters() {
  struct Group {
    std::string title;
    std::vector<Row> rows;
  };
  std::vector<Group> groups;
  const auto top = [](const std::string& p) { return !has_prefix(p, "plant.") && !has_prefix(p, "controllers[]."); };
  groups.push_back(
      {"Top level and sections", explore({{"plant.type", "model35"}, {"controllers[].type", "nsc"}}, top)});
  for (const std::string& t : plant_types())
    groups.push_back(
        {std::string("plant, type: ") + t, explore({{"plant.type", t}, {"controllers[].type", "nsc"}},
                                                   [](const std::string& p) { return has_prefix(p, "plant."); })});
  for (const std::string& t : controller_types())
    groups.push_back({std::string("controllers[], type: ") + t,
                      explore({{"plant.type", "model35"}, {"controllers[].type", t}},
                              [](const std::string& p) { return has_prefix(p, "controllers[]."); })});

  const Row header{"KEY", "UNIT/TYPE", "DEFAULT", "RULE", "MEANING"};
  std::size_t w[4] = {header.path.size(), header.type.size(), header.def.size(), header.rule.size()};
  for (const auto& g : groups)
    for (const auto& r : g.rows) {
      w[0] = std::max(w[0], r.path.size());
      w[1] = std::max(w[1], r.type.size());
      w[2] = std::max(w[2], r.def.size());
      w[3] = std::max(w[3], r.rule.size());
    }
  const auto pad = [](const std::string& s, std::size_t n) { return s + std::string(n - s.size() + 2, ' '); };
  const auto line = [&](const Row& r) {
    return "  " + pad(r.path, w[0]) + pad(r.type, w[1]) + pad(r.def, w[2]) + pad(r.rule, w[3]) + r.doc + "\n";
  };
  std::string out =
      "Scenario keys (docs/scenario-format.md). Defaults are SI; a quantity may also be written\n"
      "\"VALUE UNIT\" (\"500 nm\", \"300 Hz\" for rad/s, \"20 kHz\"). [] stands for a list index.\n";
  for (const auto& g : groups) {
    out += "\n" + g.title + "\n" + line(header);
    for (const auto& r : g.rows) out += line(r);
  }
  return out;
}

}  // namespace pztsim::scenario
