#include "scenarios/input_guard.hpp"

#include <yaml-cpp/eventhandler.h>

#include <cstdio>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "core/error.hpp"
#include "scenarios/loader.hpp"

namespace pztsim::scenario::detail {

void check_text(std::string_view text, const std::string& where) {
  const auto fail = [&](std::size_t offset, const std::string& what) {
    const auto [line, col] = line_col(text, offset);
    throw ScenarioError(
        where, line, col,
        "not a text file: " + what + " at byte offset " + std::to_string(offset) + " (a scenario is UTF-8 YAML text)");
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

std::optional<std::size_t> prescan_depth(std::string_view text, int limit) {
  std::vector<std::size_t> block;  // columns of the open block collections
  int flow = 0;
  std::size_t flow_base = 0;
  char quote = 0;
  // Inside a block scalar: skip lines indented deeper than block_scalar_owner. (A plain
  // flag and value, not std::optional: GCC 12 with -fsanitize=thread reports the
  // optional's value as maybe uninitialized.)
  bool in_block_scalar = false;
  long block_scalar_owner = 0;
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

    if (in_block_scalar) {
      if (blank || static_cast<long>(indent) > block_scalar_owner) {
        pos = end + 1;
        continue;
      }
      in_block_scalar = false;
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
        if (c == '\\')
          ++i;
        else if (c == '"')
          quote = 0;
        continue;
      }
      if (quote == '\'') {
        if (c == '\'' && i + 1 < line.size() && line[i + 1] == '\'')
          ++i;
        else if (c == '\'')
          quote = 0;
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
        in_block_scalar = true;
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

void TreeWalker::walk(const YAML::Node& n, const std::string& path, int depth) {
  if (!n.IsMap() && !n.IsSequence()) return;
  if (depth > kMaxDepth) {
    std::string shown_path = path.empty() ? std::string("the top level") : path;
    if (shown_path.size() > 80) shown_path = shown_path.substr(0, 80) + "...";
    rep_.fail(path, n.Mark(),
              "nesting deeper than " + std::to_string(kMaxDepth) + " levels at " + shown_path + " (the limit is " +
                  std::to_string(kMaxDepth) + ")");
  }
  if (++visits_ > kMaxNodeVisits)
    rep_.fail(path, n.Mark(),
              "more than " + std::to_string(kMaxNodeVisits) + " nodes counting aliases (a scenario is far smaller)");
  if (n.IsSequence()) {
    std::size_t i = 0;
    for (auto it = n.begin(); it != n.end(); ++it, ++i) walk(*it, path + "[" + std::to_string(i) + "]", depth + 1);
    return;
  }
  std::unordered_map<std::string, int> first_line;
  for (auto it = n.begin(); it != n.end(); ++it) {
    const YAML::Node key = it->first;
    if (!key.IsScalar())
      rep_.fail(path, key.Mark(),
                "a key in " + (path.empty() ? std::string("the top level") : path) + " is " + node_kind(key) +
                    "; keys must be plain strings");
    const std::string& k = key.Scalar();
    const std::string child = path.empty() ? k : path + "." + k;
    if (k == "<<" && key.Tag() != "!")
      rep_.fail(child, key.Mark(),
                "merge keys ('<<') are not supported (yaml-cpp would keep '<<' as a key): "
                "write the keys out, or use --set");
    const auto [slot, inserted] = first_line.emplace(k, key.Mark().line + 1);
    if (!inserted)
      rep_.fail(child, key.Mark(),
                "duplicate key '" + k + "' " + (path.empty() ? std::string("at the top level") : "in " + path) +
                    " (first at line " + std::to_string(slot->second) + ")");
    walk(it->second, child, depth + 1);
  }
}

namespace {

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

}  // namespace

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
        throw malformed(m.back(),
                        std::string("unexpected '") + c + "'" + (c == ',' ? " (a ',' outside [ ] or { })" : ""));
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
    throw at(root,
             "the document is null ('~' or empty): a scenario is a mapping with keys name, plant, "
             "controllers, cases");
  if (!root.IsMap())
    throw at(root, "the top level is " + node_kind(root) +
                       ": a scenario is a mapping with keys name, plant, controllers, cases");
  return root;
}

}  // namespace pztsim::scenario::detail
