#include "scenarios/loader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <unordered_map>
#include <utility>

#include "core/error.hpp"
#include "scenarios/params.hpp"
#include "scenarios/preflight.hpp"

namespace pztsim::scenario {
namespace {

// ---------------------------------------------------------------------------------
// Positions and error reporting
// ---------------------------------------------------------------------------------

/// Paths whose nodes came from a --set option (or were created for one), with the
/// option text that stands for the position in messages.
using Origins = std::vector<std::pair<std::string, std::string>>;

bool path_within(const std::string& path, const std::string& prefix) {
  if (path == prefix) return true;
  if (prefix.empty()) return false;
  if (path.size() <= prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return false;
  const char c = path[prefix.size()];
  return c == '.' || c == '[';
}

class Reporter {
 public:
  Reporter(std::string file, const Origins& origins) : file_(std::move(file)), origins_(&origins) {}

  /// Throws the error for a key path: at the --set option the node came from, else
  /// at the mark in the file (no position when the mark is null).
  [[noreturn]] void fail(const std::string& path, const YAML::Mark& mark, const std::string& message) const {
    const std::string* where = nullptr;
    std::size_t best = 0;
    for (const auto& [p, option] : *origins_)
      if (path_within(path, p) && (where == nullptr || p.size() >= best)) {
        where = &option;
        best = p.size();
      }
    if (where != nullptr) throw ScenarioError(*where, std::nullopt, std::nullopt, message);
    if (!mark.is_null()) throw ScenarioError(file_, mark.line + 1, mark.column + 1, message);
    throw ScenarioError(file_, std::nullopt, std::nullopt, message);
  }
  const std::string& file() const { return file_; }
  /// True when the error for `path` would be reported at a --set option.
  bool from_option(const std::string& path) const {
    for (const auto& [p, option] : *origins_)
      if (path_within(path, p)) return true;
    return false;
  }
  /// " (with --set A, --set B)" for the options applied, or "".
  std::string options_note() const {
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

 private:
  std::string file_;
  const Origins* origins_;
};

std::string node_kind(const YAML::Node& n) {
  if (n.IsMap()) return "a mapping";
  if (n.IsSequence()) return "a list";
  if (n.IsNull()) return "null";
  if (n.IsScalar()) return "a scalar";
  return "nothing";
}

/// A string for messages: double-quoted, escaped, cut after 80 bytes.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  std::size_t n = 0;
  for (char c : s) {
    if (++n > 80) {
      out += "...";
      break;
    }
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// The value as the user wrote it: numbers and NaN/Inf spellings plain, other text quoted.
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

// ---------------------------------------------------------------------------------
// Checks before parsing
// ---------------------------------------------------------------------------------

/// Rejects NUL bytes, control characters other than tab, LF and CR, DEL, and
/// invalid UTF-8 (overlong forms, surrogates, code points above U+10FFFF).
void check_text(std::string_view text, const std::string& where) {
  const auto fail = [&](std::size_t offset, const std::string& what) {
    const auto [line, col] = line_col(text, offset);
    throw ScenarioError(where, line, col,
                        "not a text file: " + what + " at byte offset " + std::to_string(offset) +
                            " (a scenario is UTF-8 YAML text)");
  };
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = byte(i);
    if (c == 0) fail(i, "NUL byte");
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "0x%02x", static_cast<unsigned>(c));
        fail(i, std::string("control character ") + buf);
      }
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xbf;
    if (c >= 0xc2 && c <= 0xdf) {
      len = 2;
    } else if (c >= 0xe0 && c <= 0xef) {
      len = 3;
      if (c == 0xe0) lo = 0xa0;
      if (c == 0xed) hi = 0x9f;
    } else if (c >= 0xf0 && c <= 0xf4) {
      len = 4;
      if (c == 0xf0) lo = 0x90;
      if (c == 0xf4) hi = 0x8f;
    } else {
      fail(i, "invalid UTF-8");
    }
    if (i + len > text.size()) fail(i, "invalid UTF-8 (truncated sequence)");
    for (std::size_t k = 1; k < len; ++k) {
      const unsigned char b = byte(i + k);
      const unsigned char l = k == 1 ? lo : 0x80, h = k == 1 ? hi : 0xbf;
      if (b < l || b > h) fail(i, "invalid UTF-8");
    }
    i += len;
  }
}

/// A conservative estimate of the nesting depth, from the text alone, so that
/// yaml-cpp never recurses on deeply nested input. Flow brackets are counted
/// exactly; block levels are counted from the indicators ("key:", "- ", "? ") on
/// the stack of open indentation columns, which never exceeds the true depth.
/// Returns the byte offset where the estimate first exceeds `limit`.
std::optional<std::size_t> prescan_depth(std::string_view text, int limit) {
  std::vector<std::size_t> block;  // columns of the open block collections
  int flow = 0;
  std::size_t flow_base = 0;
  char quote = 0;
  std::optional<long> block_scalar_owner;  // skip lines indented deeper than this column
  const auto lim = static_cast<std::size_t>(limit);

  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    const auto is_blank = [](char ch) { return ch == ' ' || ch == '\t' || ch == '\r'; };
    std::size_t indent = 0;
    while (indent < line.size() && line[indent] == ' ') ++indent;
    std::size_t content = indent;
    while (content < line.size() && is_blank(line[content])) ++content;
    const bool blank = content >= line.size();

    if (block_scalar_owner) {
      if (blank || static_cast<long>(indent) > *block_scalar_owner) {
        pos = end + 1;
        continue;
      }
      block_scalar_owner.reset();
    }
    std::size_t i = 0;
    if (quote == 0 && flow == 0) {
      if (blank || line[content] == '#') {
        pos = end + 1;
        continue;
      }
      if (indent == 0 && (line.substr(0, 3) == "---" || line.substr(0, 3) == "...") &&
          (line.size() == 3 || is_blank(line[3]))) {
        block.clear();
        i = 3;
      } else if (indent == 0 && line[0] == '%') {
        pos = end + 1;
        continue;
      } else {
        while (!block.empty() && block.back() >= indent) block.pop_back();
        i = indent;
      }
    }
    bool token_start = true;
    std::size_t token_col = i;
    for (; i < line.size(); ++i) {
      const char c = line[i];
      const bool next_blank = i + 1 >= line.size() || is_blank(line[i + 1]);
      if (quote == '"') {
        if (c == '\\') ++i;
        else if (c == '"') quote = 0;
        continue;
      }
      if (quote == '\'') {
        if (c == '\'' && i + 1 < line.size() && line[i + 1] == '\'') ++i;
        else if (c == '\'') quote = 0;
        continue;
      }
      if (is_blank(c)) {
        if (flow > 0) token_start = true;
        continue;
      }
      if (c == '#' && (i == 0 || is_blank(line[i - 1]))) break;
      if ((c == '"' || c == '\'') && token_start) {
        quote = c;
        token_col = i;
        token_start = false;
        continue;
      }
      if ((c == '[' || c == '{') && (token_start || flow > 0)) {
        if (flow == 0) flow_base = block.size();
        ++flow;
        if (flow_base + static_cast<std::size_t>(flow) > lim) return pos + i;
        token_start = true;
        continue;
      }
      if ((c == ']' || c == '}') && flow > 0) {
        --flow;
        continue;
      }
      if (flow > 0) {
        token_start = c == ',' || c == ':';
        continue;
      }
      if ((c == '!' || c == '&') && token_start) {
        // a tag or an anchor ends at a blank or a flow indicator: a bracket right
        // after it still opens a collection ("![[[" nests)
        while (i + 1 < line.size() && !is_blank(line[i + 1]) &&
               std::string_view("[]{},").find(line[i + 1]) == std::string_view::npos)
          ++i;
        continue;
      }
      if ((c == '-' || c == '?') && token_start && next_blank) {
        block.push_back(i);
        if (block.size() > lim) return pos + i;
        token_start = true;
        continue;
      }
      if (c == ':' && next_blank) {
        if (block.empty() || block.back() < token_col) {
          block.push_back(token_col);
          if (block.size() > lim) return pos + token_col;
        }
        token_start = true;
        continue;
      }
      if ((c == '|' || c == '>') && token_start) {
        block_scalar_owner = block.empty() ? -1L : static_cast<long>(block.back());
        break;
      }
      if (token_start) token_col = i;
      token_start = false;
    }
    if (end == text.size()) break;
    pos = end + 1;
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------
// Checks after parsing: depth, duplicate keys, key kinds, alias blow-up
// ---------------------------------------------------------------------------------

constexpr std::size_t kMaxNodeVisits = 4'000'000;

class TreeWalker {
 public:
  explicit TreeWalker(const Reporter& rep) : rep_(rep) {}

  void walk(const YAML::Node& n, const std::string& path, int depth) {
    if (!n.IsMap() && !n.IsSequence()) return;
    if (depth > kMaxDepth) {
      std::string shown_path = path.empty() ? std::string("the top level") : path;
      if (shown_path.size() > 80) shown_path = shown_path.substr(0, 80) + "...";
      rep_.fail(path, n.Mark(), "nesting deeper than " + std::to_string(kMaxDepth) + " levels at " + shown_path +
                                    " (the limit is " + std::to_string(kMaxDepth) + ")");
    }
    if (++visits_ > kMaxNodeVisits)
      rep_.fail(path, n.Mark(), "more than " + std::to_string(kMaxNodeVisits) +
                                    " nodes counting aliases (a scenario is far smaller)");
    if (n.IsSequence()) {
      std::size_t i = 0;
      for (auto it = n.begin(); it != n.end(); ++it, ++i) walk(*it, path + "[" + std::to_string(i) + "]", depth + 1);
      return;
    }
    std::unordered_map<std::string, int> first_line;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const YAML::Node key = it->first;
      if (!key.IsScalar())
        rep_.fail(path, key.Mark(), "a key in " + (path.empty() ? std::string("the top level") : path) +
                                        " is " + node_kind(key) + "; keys must be plain strings");
      const std::string& k = key.Scalar();
      const std::string child = path.empty() ? k : path + "." + k;
      if (k == "<<" && key.Tag() != "!")
        rep_.fail(child, key.Mark(), "merge keys ('<<') are not supported (yaml-cpp would keep '<<' as a key): "
                                     "write the keys out, or use --set");
      const auto [slot, inserted] = first_line.emplace(k, key.Mark().line + 1);
      if (!inserted)
        rep_.fail(child, key.Mark(), "duplicate key '" + k + "' " +
                                         (path.empty() ? std::string("at the top level") : "in " + path) +
                                         " (first at line " + std::to_string(slot->second) + ")");
      walk(it->second, child, depth + 1);
    }
  }

 private:
  const Reporter& rep_;
  std::size_t visits_ = 0;
};

// ---------------------------------------------------------------------------------
// The reading visitor
// ---------------------------------------------------------------------------------

class Reader : public VisitorBase<Reader> {
 public:
  Reader(const Reporter& rep, const YAML::Node& root) : rep_(rep) {
    frames_.push_back(Frame{root, true, root.Mark(), "", {}, nullptr});
    record("", root.Mark());
  }

  /// After visit(reader, scenario): unknown keys at the top level, then the first
  /// failed cross-field rule.
  void finish() {
    check_unknown();
    if (pending_) fail_at(pending_->path, pending_->path + " " + pending_->message);
  }

  /// Reports `message` at the key `path` (or, when the file does not write it, at the
  /// nearest enclosing key that it writes); a rule broken by a --set option may name
  /// a key of the file, so the options applied are appended then.
  [[noreturn]] void fail_at(const std::string& path, const std::string& message) const {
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

  void number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view,
              Need need = Need::optional) {
    const auto f = lookup(key);
    if (!f) {
      if (need == Need::required) missing(key);
      return;
    }
    x = read_quantity(path_of(key), key, f->key, f->value, unit, c);
  }

  void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                       std::string_view) {
    const auto f = lookup(key);
    if (f) x = read_quantity(path_of(key), key, f->key, f->value, unit, c);
  }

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
    if (is_nan_or_inf_spelling(s)) rep_.fail(path, mark, path + " = " + shown(f->value) + ": NaN and infinity are not allowed");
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

  void boolean(std::string_view key, bool& x, std::string_view) {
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

  void text(std::string_view key, std::string& x, Charset cs, std::string_view, Need need = Need::optional) {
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

  void choice(std::string_view key, std::string& x, Choices options,
              std::string_view, Need need = Need::optional) {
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

  void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& c, std::string_view) {
    scalar_list(key, x, "a list of numbers such as [1, 2]", [&](const std::string& entry, const YAML::Node& n) {
      return read_quantity(entry, key, n, n, unit, c);
    });
  }

  void texts(std::string_view key, std::vector<std::string>& x, Charset cs, std::string_view) {
    scalar_list(key, x, "a list of text such as [a, b]", [&](const std::string& entry, const YAML::Node& n) {
      expect_scalar(entry, n, n, "expected a string");
      check_charset(entry, n, cs);
      record(entry, n.Mark());
      return n.Scalar();
    });
  }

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
              Need need = Need::optional) {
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
          rep_.fail(path, mark, path + " is a flat list of " + std::to_string(n) + " numbers: expected a square matrix" + example);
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
            rep_.fail(path, row.Mark(), path + " row " + std::to_string(r) + " has " + std::to_string(row.size()) +
                                            " entries but row 0 has " + std::to_string(cols) +
                                            ": rows must be non-empty and equally long");
          for (Eigen::Index col = 0; col < cols; ++col) {
            const YAML::Node e = row[static_cast<std::size_t>(col)];
            if (!e.IsScalar())
              rep_.fail(path, e.Mark(), path + "[" + std::to_string(r) + "][" + std::to_string(col) +
                                            "]: expected a number, got " + node_kind(e));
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

  void excluded(std::string_view key, std::string_view reason) {
    const Frame& fr = frames_.back();
    if (!fr.present || fr.scalar_key != nullptr) return;
    for (auto it = fr.node.begin(); it != fr.node.end(); ++it)
      if (it->first.Scalar() == key)
        rep_.fail(path_of(key), it->first.Mark(), path_of(key) + " is not allowed here: " + std::string(reason));
  }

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
      rep_.fail(path, v.Mark(), path + " needs at least " + std::to_string(rule.min_size) + " entr" +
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
                  const YAML::Mark& mark, const char* scalar_key) {
    enter(key, suffix);
    frames_.push_back(Frame{node, present, mark, current_path(), {}, scalar_key});
  }
  void pop_frame() {
    frames_.pop_back();
    leave();
  }

  void record(const std::string& path, const YAML::Mark& mark) {
    if (!mark.is_null()) marks_[path] = mark;
  }

  std::optional<Found> lookup(std::string_view key) {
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

  void expect_scalar(const std::string& path, const YAML::Node& key, const YAML::Node& value,
                     const std::string& expectation) {
    if (value.IsNull()) rep_.fail(path, key.Mark(), path + " has no value: " + expectation);
    if (!value.IsScalar()) rep_.fail(path, value.Mark(), path + ": " + expectation + ", got " + node_kind(value));
  }

  /// A text value (of a key or a list entry) must use the characters of its Charset.
  void check_charset(const std::string& path, const YAML::Node& value, Charset cs) {
    const std::string& s = value.Scalar();
    if (!charset_allows(cs, s))
      rep_.fail(path, value.Mark(),
                path + " = " + quoted(s) +
                    (cs == Charset::nonempty ? std::string(" must not be empty")
                                             : " must match " + std::string(charset_rule(cs))));
  }

  double read_quantity(const std::string& path, std::string_view key, const YAML::Node& key_node,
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

  [[noreturn]] void missing(std::string_view key, const std::string& extra = "") {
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

  void check_unknown() {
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

  const Reporter& rep_;
  std::vector<Frame> frames_;
  std::map<std::string, YAML::Mark> marks_;
  std::optional<Pending> pending_;
};

// ---------------------------------------------------------------------------------
// The writing visitor
// ---------------------------------------------------------------------------------

std::string yaml_quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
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

/// A text as an entry of a flow list: plain when that reads back as the same string
/// (a letter, digit or '_' first, then also . / + ^ -, and no null spelling:
/// `position`, `m/s`, `1/s^2`), else double-quoted.
std::string flow_scalar(const std::string& s) {
  const auto word = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  };
  bool plain = !s.empty() && word(s.front()) && s != "null" && s != "Null" && s != "NULL";
  for (char c : s) plain = plain && (word(c) || c == '.' || c == '/' || c == '+' || c == '^' || c == '-');
  return plain ? s : yaml_quoted(s);
}

std::string unit_comment(Unit unit, double x) {
  if (unit == Unit::Dimensionless) return "";
  std::string c = "  # " + std::string(si_symbol(unit));
  if (unit == Unit::AngularFrequency) {
    char buf[48];
    std::snprintf(buf, sizeof buf, " (%.6g Hz)", x / (2 * std::numbers::pi));
    c += buf;
  }
  return c;
}

std::string list_text(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += format_number(v[i]);
  }
  return out + "]";
}

class Writer : public VisitorBase<Writer> {
 public:
  std::string out;

  void number(std::string_view key, double& x, Unit unit, const Constraint&, std::string_view, Need = Need::optional) {
    line(std::string(key) + ": " + format_number(x) + unit_comment(unit, x));
  }
  void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint&,
                       std::string_view) {
    if (x) line(std::string(key) + ": " + format_number(*x) + unit_comment(unit, *x));
  }
  template <class Int>
  void integer(std::string_view key, Int& x, const Constraint&, std::string_view) {
    line(std::string(key) + ": " + std::to_string(x));
  }
  void boolean(std::string_view key, bool& x, std::string_view) {
    line(std::string(key) + ": " + (x ? "true" : "false"));
  }
  void text(std::string_view key, std::string& x, Charset, std::string_view, Need = Need::optional) {
    line(std::string(key) + ": " + yaml_quoted(x));
  }
  void choice(std::string_view key, std::string& x, Choices, std::string_view,
              Need = Need::optional) {
    line(std::string(key) + ": " + x);
  }
  void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint&, std::string_view) {
    line(std::string(key) + ": " + list_text(x) + (x.empty() ? "" : unit_comment(unit, x.front())));
  }
  void texts(std::string_view key, std::vector<std::string>& x, Charset, std::string_view) {
    std::string l = "[";
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (i) l += ", ";
      l += flow_scalar(x[i]);
    }
    line(std::string(key) + ": " + l + "]");
  }
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape, std::string_view,
              Need = Need::optional) {
    if (!x) return;
    std::string m = "[";
    for (Eigen::Index r = 0; r < x->rows(); ++r) {
      std::vector<double> row(static_cast<std::size_t>(x->cols()));
      for (Eigen::Index c = 0; c < x->cols(); ++c) row[static_cast<std::size_t>(c)] = (*x)(r, c);
      if (r) m += ", ";
      m += list_text(row);
    }
    line(std::string(key) + ": " + m + "]");
  }

  template <class F>
  void section(std::string_view key, F&& body, std::string_view, Need = Need::optional) {
    const std::size_t before = out.size();
    const bool dash = dash_;
    line(std::string(key) + ":");
    const std::size_t header_end = out.size();
    indent_ += 2;
    enter(key);
    body();
    leave();
    indent_ -= 2;
    if (out.size() == header_end) {
      out.resize(before);
      dash_ = dash;
      line(std::string(key) + ": {}");
    }
  }

  template <class Item>
  void list(std::string_view key, std::vector<Item>& items, ListRule, std::string_view, Need = Need::optional) {
    if (items.empty()) {
      line(std::string(key) + ": []");
      return;
    }
    line(std::string(key) + ":");
    for (std::size_t i = 0; i < items.size(); ++i) {
      indent_ += 4;
      dash_ = true;
      enter(key, index_text(i));
      visit(*this, items[i]);
      leave();
      if (dash_) line("{}");
      indent_ -= 4;
    }
  }

 private:
  void line(const std::string& s) {
    if (dash_) {
      out += std::string(static_cast<std::size_t>(indent_ - 2), ' ') + "- " + s + "\n";
      dash_ = false;
    } else {
      out += std::string(static_cast<std::size_t>(indent_), ' ') + s + "\n";
    }
  }
  int indent_ = 0;
  bool dash_ = false;
};

// ---------------------------------------------------------------------------------
// --set
// ---------------------------------------------------------------------------------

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

/// The YAML of one key as the resolved-YAML writer writes it; an empty list when it
/// writes nothing (a matrix that is not given).
template <class F>
YAML::Node written(std::string_view key, F&& write) {
  Writer w;
  write(w);
  if (w.out.empty()) return YAML::Node(YAML::NodeType::Sequence);
  const YAML::Node doc = YAML::Load(w.out);
  return doc[std::string(key)];
}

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

  void number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view,
              Need = Need::optional) {
    note(key, std::string(kind_name(unit)));
    if (const auto q = quantity(key, unit, c)) x = *q;
  }
  void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                       std::string_view) {
    note(key, std::string(kind_name(unit)));
    if (const auto q = quantity(key, unit, c)) x = *q;
  }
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
  void boolean(std::string_view key, bool& x, std::string_view) {
    note(key, "a boolean");
    if (const auto n = scalar(key); n && (n->Scalar() == "true" || n->Scalar() == "false")) x = n->Scalar() == "true";
  }
  void text(std::string_view key, std::string& x, Charset cs, std::string_view, Need = Need::optional) {
    note(key, "text");
    if (const auto n = scalar(key); n && charset_allows(cs, n->Scalar())) x = n->Scalar();
  }
  void choice(std::string_view key, std::string& x, Choices options,
              std::string_view, Need = Need::optional) {
    note(key, "a choice");
    if (const auto n = scalar(key); n && std::find(options.begin(), options.end(), n->Scalar()) != options.end())
      x = n->Scalar();
  }
  void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& c, std::string_view) {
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
  void texts(std::string_view key, std::vector<std::string>& x, Charset cs, std::string_view) {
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
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view,
              Need = Need::optional) {
    note_list(key, [&](Writer& w) { w.matrix(key, x, shape, ""); });
    // the visit functions branch on whether a matrix is given, not on its entries
    if (const auto n = find(key); n && !n->IsNull()) x = Eigen::MatrixXd::Zero(1, 1);
  }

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

  bool is_target(std::string_view key) const { return current_path() == parent_ && key == key_; }
  void note(std::string_view key, std::string kind) {
    if (!is_target(key)) return;
    declared = true;
    what = std::move(kind);
  }
  template <class F>
  void note_list(std::string_view key, F&& write) {
    if (!is_target(key)) return;
    declared = true;
    is_list = true;
    default_list = written(key, write);
  }

  std::optional<YAML::Node> find(std::string_view key) const {
    const Frame& fr = frames_.back();
    if (fr.scalar_key != nullptr) return key == fr.scalar_key ? std::optional(fr.node) : std::nullopt;
    if (!fr.node.IsMap()) return std::nullopt;
    for (auto it = fr.node.begin(); it != fr.node.end(); ++it)
      if (it->first.Scalar() == key) return it->second;
    return std::nullopt;
  }
  std::optional<YAML::Node> scalar(std::string_view key) const {
    const auto n = find(key);
    return n && n->IsScalar() ? n : std::nullopt;
  }
  static std::optional<double> parsed(const std::string& text, Unit unit, const Constraint& c) {
    try {
      const double si = parse_quantity(text, unit);
      if (c.allows(si)) return si;
    } catch (const UnitError&) {
    }
    return std::nullopt;
  }
  std::optional<double> quantity(std::string_view key, Unit unit, const Constraint& c) const {
    const auto n = scalar(key);
    return n ? parsed(n->Scalar(), unit, c) : std::nullopt;
  }

  std::string parent_, key_;
  std::vector<Frame> frames_;
};

/// The Prober's answer for the key of steps[i] (its section: the steps before it),
/// with the tree as it stands.
template <class Declare>
Prober probe(const YAML::Node& root, const std::vector<PathStep>& steps, std::size_t i, const Declare& declare) {
  const std::vector<PathStep> parent(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(i));
  Prober p(root, path_text(parent), steps[i].key);
  declare(p);
  return p;
}

/// Records where each document starts. Counting documents this way (instead of
/// YAML::LoadAll) lets the loader stop when yaml-cpp 0.7's parser no longer
/// advances: on a ',' outside a flow collection LoadAll returns empty documents
/// at the same position forever, until memory runs out.
class DocumentStarts : public YAML::EventHandler {
 public:
  std::vector<YAML::Mark> marks;
  void OnDocumentStart(const YAML::Mark& mark) override { marks.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

struct Parsed {
  std::size_t documents = 0;  ///< counted up to kMaxDocuments
  YAML::Node root;            ///< the document, when there is exactly one
  YAML::Mark second;          ///< where the second document starts
};
constexpr std::size_t kMaxDocuments = 1000;

/// Parses text as YAML. Throws ScenarioError for malformed YAML (at yaml-cpp's
/// position; for a --set value without a position).
Parsed parse_yaml(const std::string& text, const std::string& where, bool option) {
  const std::string what = option ? "malformed YAML value: " : "malformed YAML: ";
  const auto malformed = [&](const YAML::Mark& mark, const std::string& msg) {
    if (option || mark.is_null()) return ScenarioError(where, std::nullopt, std::nullopt, what + msg);
    return ScenarioError(where, mark.line + 1, mark.column + 1, what + msg);
  };
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    DocumentStarts starts;
    while (starts.marks.size() < kMaxDocuments && parser.HandleNextDocument(starts)) {
      const auto& m = starts.marks;
      if (m.size() >= 2 && m[m.size() - 1].pos == m[m.size() - 2].pos) {
        const auto pos = static_cast<std::size_t>(m.back().pos);
        const char c = pos < text.size() ? text[pos] : '?';
        throw malformed(m.back(), std::string("unexpected '") + c + "'" +
                                      (c == ',' ? " (a ',' outside [ ] or { })" : ""));
      }
    }
    Parsed p;
    p.documents = starts.marks.size();
    if (p.documents > 1) p.second = starts.marks[1];
    if (p.documents == 1) p.root = YAML::Load(text);
    return p;
  } catch (const YAML::ParserException& e) {
    throw malformed(e.mark, e.msg);
  } catch (const YAML::Exception& e) {
    throw malformed(e.mark, e.msg);
  }
}

void check_size(std::size_t bytes, const std::string& where, const char* what) {
  if (bytes > kMaxFileBytes)
    throw ScenarioError(where, std::nullopt, std::nullopt,
                        std::string(what) + " is " + std::to_string(bytes) + " bytes, more than the limit of 16 MiB (" +
                            std::to_string(kMaxFileBytes) + " bytes)");
}

void check_depth(const std::string& text, const std::string& where, bool option) {
  if (const auto offset = prescan_depth(text, kMaxDepth)) {
    const std::string msg = "nesting deeper than " + std::to_string(kMaxDepth) + " levels (the limit is " +
                            std::to_string(kMaxDepth) + "), at byte offset " + std::to_string(*offset);
    if (option) throw ScenarioError(where, std::nullopt, std::nullopt, msg);
    const auto [line, col] = line_col(text, *offset);
    throw ScenarioError(where, line, col, msg);
  }
}

bool has_key(const YAML::Node& map, const std::string& key) {
  for (auto it = map.begin(); it != map.end(); ++it)
    if (it->first.Scalar() == key) return true;
  return false;
}

/// An option left to the reader: it indexes a node of the file that is not a list,
/// under a key that the schema does not declare there, so the reader reports that
/// key of the file (unknown, or not allowed here); `message` stands if it does not.
struct Deferred {
  std::string where, message;
};

/// Applies one --set option to the tree. `declare(v)` visits a default object with
/// the visitor v (the scenario, or the keys of read_keys).
template <class Declare>
void apply_set(YAML::Node& root, const std::string& option, Origins& origins,
               std::map<std::string, std::string>& set_paths, const std::map<std::string, std::string>& shorthand,
               const Declare& declare, std::vector<Deferred>& deferred) {
  const std::string where = "--set " + option;
  const auto fail = [&](const std::string& msg) { throw ScenarioError(where, std::nullopt, std::nullopt, msg); };
  const auto eq = option.find('=');
  if (eq == std::string::npos || eq == 0) fail("expected PATH=VALUE, e.g. --set plant.u_bar=\"10 um\"");
  std::string path_str = option.substr(0, eq);
  while (!path_str.empty() && path_str.back() == ' ') path_str.pop_back();
  const std::string value_text = option.substr(eq + 1);
  std::vector<PathStep> steps;
  try {
    steps = parse_path(path_str);
  } catch (const std::invalid_argument& e) {
    fail("bad path '" + path_str + "': " + e.what());
  }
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
    const std::string here = st.index ? walked + "[" + std::to_string(*st.index) + "]"
                                      : (walked.empty() ? st.key : walked + "." + st.key);
    if (!st.index) {
      if (!cur.IsMap()) {
        if (!cur.IsNull()) fail("cannot set " + canonical + ": " + walked + " is " + node_kind(cur) + ", not a mapping");
        cur = YAML::Node(YAML::NodeType::Map);
      }
      if (last) {
        cur[st.key] = value;
      } else {
        if (!has_key(cur, st.key)) {
          if (steps[i + 1].index) {
            // A list the tree does not hold is first filled with its default entries.
            const Prober p = probe(root, steps, i, declare);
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
        if (!steps[i - 1].index && !probe(root, steps, i - 1, declare).declared) {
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

// ---------------------------------------------------------------------------------
// Loading
// ---------------------------------------------------------------------------------

/// The document of a scenario text, after the checks before parsing and those of the
/// top level (one document, a mapping).
YAML::Node parse_document(const std::string& text, const std::string& where) {
  check_size(text.size(), where, "the file");
  check_text(text, where);
  check_depth(text, where, false);
  const Parsed parsed = parse_yaml(text, where, false);
  if (parsed.documents == 0) {
    const bool blank = text.find_first_not_of(" \t\r\n") == std::string::npos;
    throw ScenarioError(where, std::nullopt, std::nullopt,
                        blank ? "the file is empty: a scenario is a mapping with keys name, plant, controllers, cases"
                              : "the file holds no YAML document (only comments): a scenario is a mapping with "
                                "keys name, plant, controllers, cases");
  }
  const auto at_mark = [&](const YAML::Mark& m, const std::string& msg) {
    if (m.is_null()) return ScenarioError(where, std::nullopt, std::nullopt, msg);
    return ScenarioError(where, m.line + 1, m.column + 1, msg);
  };
  const auto at = [&](const YAML::Node& n, const std::string& msg) { return at_mark(n.Mark(), msg); };
  if (parsed.documents > 1)
    throw at_mark(parsed.second, "the file holds " + std::string(parsed.documents >= kMaxDocuments ? "at least " : "") +
                                     std::to_string(parsed.documents) +
                                     " YAML documents (separated by ---); a scenario is one document");
  YAML::Node root = parsed.root;
  if (root.IsNull())
    throw at(root, "the document is null ('~' or empty): a scenario is a mapping with keys name, plant, "
                   "controllers, cases");
  if (!root.IsMap())
    throw at(root, "the top level is " + node_kind(root) +
                       ": a scenario is a mapping with keys name, plant, controllers, cases");
  return root;
}

/// Applies the --set options in order (and checks the tree again); returns the
/// options left to the reader. `declare` as for apply_set.
template <class Declare>
std::vector<Deferred> apply_options(YAML::Node& root, const std::vector<std::string>& set_options, Origins& origins,
                                    const Reporter& rep, const Declare& declare) {
  std::vector<Deferred> deferred;
  if (set_options.empty()) return deferred;
  ShorthandCollector sc;
  declare(sc);
  std::map<std::string, std::string> set_paths;
  for (const auto& option : set_options) apply_set(root, option, origins, set_paths, sc.keys, declare, deferred);
  TreeWalker(rep).walk(root, "", 1);
  return deferred;
}

/// When the reader has found no error, an option left to it still fails.
void check_deferred(const std::vector<Deferred>& deferred) {
  if (!deferred.empty())
    throw ScenarioError(deferred.front().where, std::nullopt, std::nullopt, deferred.front().message);
}

ScenarioError yaml_error(const std::string& where, const YAML::Exception& e) {
  if (e.mark.is_null()) return ScenarioError(where, std::nullopt, std::nullopt, e.msg);
  return ScenarioError(where, e.mark.line + 1, e.mark.column + 1, e.msg);
}

Scenario load_text(const std::string& text, const std::string& where, const std::vector<std::string>& set_options) {
  YAML::Node root = parse_document(text, where);
  Origins origins;
  const Reporter rep(where, origins);
  try {
    TreeWalker(rep).walk(root, "", 1);
    const auto declare = [](auto& v) {
      Scenario fresh;
      visit(v, fresh);
    };
    const std::vector<Deferred> deferred = apply_options(root, set_options, origins, rep, declare);
    Scenario s;
    Reader reader(rep, root);
    visit(reader, s);
    reader.finish();
    check_deferred(deferred);
    s.source_file = where;
    // What building the runs checks (the designs, the state sources, the loops) is
    // checked here too, so that a scenario that loads fails at run time only for a
    // numerical or physical reason (scenarios/preflight.hpp).
    try {
      check_buildable(s);
    } catch (const ConfigIssue& e) {
      reader.fail_at(e.key_path(), e.what());
    }
    return s;
  } catch (const YAML::Exception& e) {
    throw yaml_error(where, e);
  }
}

/// KeyVisitor calls of a test's `declare`, forwarded to the visitor v.
template <class V>
void declare_with(V& v, const std::function<void(KeyVisitor&)>& declare) {
  KeyVisitorFor<V> k(v);
  declare(k);
}

/// The file's text, checking that it can be opened, is not a directory and is not
/// larger than the limit before reading it.
std::string read_file(const std::string& path) {
  const auto error_text = [](int err) { return std::error_code(err, std::generic_category()).message(); };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw ScenarioError(path, std::nullopt, std::nullopt, "cannot open: " + error_text(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw ScenarioError(path, std::nullopt, std::nullopt, "cannot open: " + error_text(errno));
  if (S_ISDIR(st.st_mode)) throw ScenarioError(path, std::nullopt, std::nullopt, "cannot open: " + error_text(EISDIR));
  if (S_ISREG(st.st_mode)) check_size(static_cast<std::size_t>(st.st_size), path, "the file");
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ScenarioError(path, std::nullopt, std::nullopt, "cannot read: " + error_text(errno));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    check_size(text.size(), path, "the file");
  }
  return text;
}

}  // namespace

Scenario load_scenario(const std::string& path, const std::vector<std::string>& set_options) {
  return load_text(read_file(path), path, set_options);
}

Scenario load_scenario_text(const std::string& text, const std::string& name_for_messages,
                            const std::vector<std::string>& set_options) {
  return load_text(text, name_for_messages, set_options);
}

void read_keys(const std::string& text, const std::string& name_for_messages,
               const std::function<void(KeyVisitor&)>& declare, const std::vector<std::string>& set_options) {
  const std::string& where = name_for_messages;
  YAML::Node root = parse_document(text, where);
  Origins origins;
  const Reporter rep(where, origins);
  try {
    TreeWalker(rep).walk(root, "", 1);
    const auto each = [&](auto& v) { declare_with(v, declare); };
    const std::vector<Deferred> deferred = apply_options(root, set_options, origins, rep, each);
    Reader reader(rep, root);
    declare_with(reader, declare);
    reader.finish();
    check_deferred(deferred);
  } catch (const YAML::Exception& e) {
    throw yaml_error(where, e);
  }
}

std::string write_keys(const std::function<void(KeyVisitor&)>& declare) {
  Writer w;
  declare_with(w, declare);
  return w.out;
}

std::string resolved_yaml(const Scenario& s) {
  Scenario copy = s;
  Writer w;
  std::string source;
  for (char c : s.source_file) source += static_cast<unsigned char>(c) < 0x20 ? '?' : c;
  w.out = "# Resolved scenario: every key that applies, with defaults. Numbers are SI\n"
          "# (the unit is in the comment); it loads back to the same scenario.\n";
  if (!source.empty()) w.out += "# Source: " + source + "\n";
  visit(w, copy);
  return w.out;
}

}  // namespace pztsim::scenario
