#include "scenarios/yaml_reader.hpp"

#include <algorithm>

namespace pztsim::scenario::detail {

void Reader::finish() {
  check_unknown();
  if (pending_) fail_at(pending_->path, pending_->path + " " + pending_->message);
}

void Reader::fail_at(const std::string& path, const std::string& message) const {
  std::string p = path;
  YAML::Mark mark;
  for (;;) {
    const auto it = marks_.find(p);
    if (it != marks_.end()) {
      mark = it->second;
      break;
    }
    const auto cut = p.find_last_of(".[");
    if (cut == std::string::npos) {
      if (!p.empty()) {
        p.clear();
        continue;
      }
      break;
    }
    p.resize(cut);
  }
  const std::string note = rep_.from_option(path) ? "" : rep_.options_note();
  rep_.fail(path, mark, message + note);
}

void Reader::number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view, Need need) {
  const auto f = lookup(key);
  if (!f) {
    if (need == Need::required) missing(key);
    return;
  }
  x = read_quantity(path_of(key), key, f->key, f->value, unit, c);
}

void Reader::optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                             std::string_view) {
  const auto f = lookup(key);
  if (f) x = read_quantity(path_of(key), key, f->key, f->value, unit, c);
}

void Reader::boolean(std::string_view key, bool& x, std::string_view) {
  const auto f = lookup(key);
  if (!f) return;
  const std::string path = path_of(key);
  expect_scalar(path, f->key, f->value, "expected true or false");
  const std::string& s = f->value.Scalar();
  if (s != "true" && s != "false")
    rep_.fail(path, f->value.Mark(), path + " = " + shown(f->value) + ": expected true or false");
  x = s == "true";
  record(path, f->value.Mark());
}

void Reader::text(std::string_view key, std::string& x, Charset cs, std::string_view, Need need) {
  const auto f = lookup(key);
  if (!f) {
    if (need == Need::required) missing(key);
    return;
  }
  const std::string path = path_of(key);
  expect_scalar(path, f->key, f->value, "expected a string");
  const std::string& s = f->value.Scalar();
  check_charset(path, f->value, cs);
  x = s;
  record(path, f->value.Mark());
}

void Reader::choice(std::string_view key, std::string& x, const Choices& options, std::string_view, Need need) {
  std::vector<std::string> valid(options.begin(), options.end());
  const auto f = lookup(key);
  if (!f) {
    if (need == Need::required) missing(key, " (one of: " + join(valid) + ")");
    return;
  }
  const std::string path = path_of(key);
  expect_scalar(path, f->key, f->value, "expected one of: " + join(valid));
  const std::string& s = f->value.Scalar();
  if (std::find(valid.begin(), valid.end(), s) == valid.end()) {
    const auto near = closest_match(s, valid);
    rep_.fail(path, f->value.Mark(),
              path + " = " + (charset_allows(Charset::label, s) ? s : quoted(s)) + " is not a known " +
                  std::string(key) + "; valid: " + join(valid) + (near ? "; did you mean '" + *near + "'?" : ""));
  }
  x = s;
  record(path, f->value.Mark());
}

void Reader::numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& c, std::string_view) {
  scalar_list(key, x, "a list of numbers such as [1, 2]",
              [&](const std::string& entry, const YAML::Node& n) { return read_quantity(entry, key, n, n, unit, c); });
}

void Reader::texts(std::string_view key, std::vector<std::string>& x, Charset cs, std::string_view) {
  scalar_list(key, x, "a list of text such as [a, b]", [&](const std::string& entry, const YAML::Node& n) {
    expect_scalar(entry, n, n, "expected a string");
    check_charset(entry, n, cs);
    record(entry, n.Mark());
    return n.Scalar();
  });
}

void Reader::matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view, Need need) {
  const auto f = lookup(key);
  if (!f) {
    if (need == Need::required) missing(key);
    return;
  }
  const std::string path = path_of(key);
  const YAML::Node& v = f->value;
  const YAML::Mark mark = v.Mark();
  if (v.IsNull()) rep_.fail(path, f->key.Mark(), path + " has no value");
  const std::string example = " (a list of rows such as [[0, 1], [-1, -2]])";
  Eigen::MatrixXd m;
  const auto entry = [&](const YAML::Node& e, Eigen::Index r, Eigen::Index col) {
    return read_quantity(path + "[" + std::to_string(r) + "][" + std::to_string(col) + "]", key, e, e,
                         Unit::Dimensionless, Constraint::any());
  };
  if (v.IsScalar()) {
    m.resize(1, 1);
    m(0, 0) = entry(v, 0, 0);
  } else if (v.IsSequence()) {
    const auto n = static_cast<Eigen::Index>(v.size());
    if (n == 0) rep_.fail(path, mark, path + " is empty: expected a matrix" + example);
    bool all_scalar = true, all_rows = true;
    for (auto it = v.begin(); it != v.end(); ++it) {
      all_scalar = all_scalar && it->IsScalar();
      all_rows = all_rows && it->IsSequence();
    }
    if (all_scalar) {
      if (shape == Shape::square && n != 1)
        rep_.fail(path, mark,
                  path + " is a flat list of " + std::to_string(n) + " numbers: expected a square matrix" + example);
      m.resize(shape == Shape::column ? n : 1, shape == Shape::column ? 1 : n);
      for (Eigen::Index i = 0; i < n; ++i) {
        const auto r = shape == Shape::column ? i : 0, col = shape == Shape::column ? 0 : i;
        m(r, col) = entry(v[static_cast<std::size_t>(i)], r, col);
      }
    } else if (all_rows) {
      const auto cols = static_cast<Eigen::Index>(v[0].size());
      m.resize(n, cols);
      for (Eigen::Index r = 0; r < n; ++r) {
        const YAML::Node row = v[static_cast<std::size_t>(r)];
        if (static_cast<Eigen::Index>(row.size()) != cols || cols == 0)
          rep_.fail(path, row.Mark(),
                    path + " row " + std::to_string(r) + " has " + std::to_string(row.size()) +
                        " entries but row 0 has " + std::to_string(cols) + ": rows must be non-empty and equally long");
        for (Eigen::Index col = 0; col < cols; ++col) {
          const YAML::Node e = row[static_cast<std::size_t>(col)];
          if (!e.IsScalar())
            rep_.fail(path, e.Mark(),
                      path + "[" + std::to_string(r) + "][" + std::to_string(col) + "]: expected a number, got " +
                          node_kind(e));
          m(r, col) = entry(e, r, col);
        }
      }
    } else {
      rep_.fail(path, mark, path + " mixes numbers and lists: expected a matrix" + example);
    }
  } else {
    rep_.fail(path, mark, path + ": expected a matrix" + example + ", got " + node_kind(v));
  }
  const std::string got = path + " is " + std::to_string(m.rows()) + "x" + std::to_string(m.cols());
  if (shape == Shape::square && m.rows() != m.cols()) rep_.fail(path, mark, got + ": expected a square matrix");
  if (shape == Shape::column && m.cols() != 1) rep_.fail(path, mark, got + ": expected a column (n x 1)");
  if (shape == Shape::row && m.rows() != 1) rep_.fail(path, mark, got + ": expected a row (1 x n)");
  x = std::move(m);
  record(path, mark);
}

void Reader::excluded(std::string_view key, std::string_view reason) {
  const Frame& fr = frames_.back();
  if (!fr.present || fr.scalar_key != nullptr) return;
  for (auto it = fr.node.begin(); it != fr.node.end(); ++it)
    if (it->first.Scalar() == key)
      rep_.fail(path_of(key), it->first.Mark(), path_of(key) + " is not allowed here: " + std::string(reason));
}

void Reader::push_frame(std::string_view key, const std::string& suffix, const YAML::Node& node, bool present,
                        const YAML::Mark& mark, const char* scalar_key) {
  enter(key, suffix);
  frames_.push_back(Frame{node, present, mark, current_path(), {}, scalar_key});
}

std::optional<Reader::Found> Reader::lookup(std::string_view key) {
  Frame& fr = frames_.back();
  fr.known.emplace_back(key);
  if (!fr.present) return std::nullopt;
  if (fr.scalar_key != nullptr) {
    if (key == fr.scalar_key) return Found{fr.node, fr.node};
    return std::nullopt;
  }
  for (auto it = fr.node.begin(); it != fr.node.end(); ++it)
    if (it->first.Scalar() == key) return Found{it->first, it->second};
  return std::nullopt;
}

void Reader::expect_scalar(const std::string& path, const YAML::Node& key, const YAML::Node& value,
                           const std::string& expectation) {
  if (value.IsNull()) rep_.fail(path, key.Mark(), path + " has no value: " + expectation);
  if (!value.IsScalar()) rep_.fail(path, value.Mark(), path + ": " + expectation + ", got " + node_kind(value));
}

void Reader::check_charset(const std::string& path, const YAML::Node& value, Charset cs) {
  const std::string& s = value.Scalar();
  if (!charset_allows(cs, s))
    rep_.fail(path, value.Mark(),
              path + " = " + quoted(s) +
                  (cs == Charset::nonempty ? std::string(" must not be empty")
                                           : " must match " + std::string(charset_rule(cs))));
}

double Reader::read_quantity(const std::string& path, std::string_view key, const YAML::Node& key_node,
                             const YAML::Node& value, Unit unit, const Constraint& c) {
  expect_scalar(path, key_node, value,
                "expected " + std::string(kind_name(unit)) +
                    (unit == Unit::Dimensionless ? std::string() : " (a number or a string \"value unit\")"));
  const std::string& s = value.Scalar();
  double si = 0;
  try {
    si = parse_quantity(s, unit);
  } catch (const UnitError& e) {
    rep_.fail(path, value.Mark(), path + " = " + shown(value) + ": " + e.what());
  }
  if (!c.allows(si)) {
    const std::string note =
        looks_like_number(s) ? "" : " (= " + format_number(si) + " " + std::string(si_symbol(unit)) + ")";
    rep_.fail(path, value.Mark(), path + " = " + shown(value) + note + " violates " + c.describe(key));
  }
  record(path, value.Mark());
  return si;
}

void Reader::missing(std::string_view key, const std::string& extra) {
  const Frame& fr = frames_.back();
  const std::string path = path_of(key);
  const std::string text = "missing required key '" + path + "'" + extra;
  if (fr.present && fr.scalar_key == nullptr)
    for (auto it = fr.node.begin(); it != fr.node.end(); ++it) {
      const std::string& k = it->first.Scalar();
      if (k != key && closest_match(key, {k}))
        rep_.fail(path, it->first.Mark(), text + "; found '" + k + "': did you mean '" + std::string(key) + "'?");
    }
  rep_.fail(path, fr.mark, text);
}

void Reader::check_unknown() {
  const Frame& fr = frames_.back();
  if (!fr.present || fr.scalar_key != nullptr) return;
  for (auto it = fr.node.begin(); it != fr.node.end(); ++it) {
    const std::string& k = it->first.Scalar();
    if (std::find(fr.known.begin(), fr.known.end(), k) != fr.known.end()) continue;
    std::string where = fr.path.empty() ? "at the top level" : "in " + fr.path;
    for (auto jt = fr.node.begin(); jt != fr.node.end(); ++jt)
      if (jt->first.Scalar() == "type" && jt->second.IsScalar()) where += " (type " + jt->second.Scalar() + ")";
    const auto near = closest_match(k, fr.known);
    rep_.fail(path_of(k), it->first.Mark(),
              "unknown key '" + k + "' " + where +
                  (near ? "; did you mean '" + *near + "'?" : "; valid keys here: " + join(fr.known)));
  }
}

}  // namespace pztsim::scenario::detail
