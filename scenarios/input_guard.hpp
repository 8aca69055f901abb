#pragma once
/// \file
/// The checks a scenario text (or a --set value) passes before and right after YAML
/// parsing (internal to scenarios/; the limits are in loader.hpp).
///
/// Before parsing, in this order:
///   size       bytes <= kMaxFileBytes (16 MiB)
///   text       no NUL, no control character other than TAB, LF, CR, no DEL, and
///              well-formed UTF-8: lead bytes C2-DF (2 bytes), E0-EF (3), F0-F4 (4);
///              second byte A0-BF after E0 (no overlong form), 80-9F after ED (no
///              surrogate), 90-BF after F0, 80-8F after F4 (<= U+10FFFF); every
///              other continuation byte 80-BF
///   depth      prescan_depth(text, kMaxDepth) finds no point deeper than kMaxDepth,
///              a lower bound of the true nesting depth, so yaml-cpp never recurses
///              on input that the walker below would reject anyway
/// Parsing counts the documents (at most kMaxDocuments) with an event handler and
/// stops where yaml-cpp stops advancing; the tree is built only for one document.
/// After parsing, TreeWalker checks, from the root at depth 1:
///   depth <= kMaxDepth for every collection; at most kMaxNodeVisits collections
///   visited counting aliases (each alias visited again); every key a scalar; no
///   merge key '<<' (unless tagged '!'); no duplicate key in a mapping.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include <yaml-cpp/yaml.h>

#include "scenarios/yaml_messages.hpp"

namespace pztsim::scenario::detail {

inline constexpr std::size_t kMaxNodeVisits = 4'000'000;
inline constexpr std::size_t kMaxDocuments = 1000;

/// Throws ScenarioError(where) when `bytes` exceeds kMaxFileBytes; `what` names the
/// text ("the file", "the value").
void check_size(std::size_t bytes, const std::string& where, const char* what);

/// Rejects NUL bytes, control characters other than tab, LF and CR, DEL, and
/// invalid UTF-8 (overlong forms, surrogates, code points above U+10FFFF), with the
/// line, column and byte offset.
void check_text(std::string_view text, const std::string& where);

/// A conservative estimate of the nesting depth, from the text alone. Flow brackets
/// are counted exactly; block levels are counted from the indicators ("key:", "- ",
/// "? ") on the stack of open indentation columns, which never exceeds the true
/// depth. Returns the byte offset where the estimate first exceeds `limit`.
std::optional<std::size_t> prescan_depth(std::string_view text, int limit);

/// Throws ScenarioError(where) when prescan_depth finds more than kMaxDepth levels;
/// at a line and column unless the text is a --set value (`option`).
void check_depth(const std::string& text, const std::string& where, bool option);

struct Parsed {
  std::size_t documents = 0;  ///< counted up to kMaxDocuments
  YAML::Node root;            ///< the document, when there is exactly one
  YAML::Mark second;          ///< where the second document starts
};

/// Parses text as YAML. Throws ScenarioError for malformed YAML (at yaml-cpp's
/// position; for a --set value (`option`) without a position).
Parsed parse_yaml(const std::string& text, const std::string& where, bool option);

/// The document of a scenario text, after the checks before parsing and those of the
/// top level (one document, a mapping). Throws ScenarioError.
YAML::Node parse_document(const std::string& text, const std::string& where);

/// The checks after parsing (see above), reported through a Reporter.
class TreeWalker {
 public:
  explicit TreeWalker(const Reporter& rep) : rep_(rep) {}

  /// Walks n, at key path `path` and nesting level `depth` (the root is level 1).
  void walk(const YAML::Node& n, const std::string& path, int depth);

 private:
  const Reporter& rep_;
  std::size_t visits_ = 0;
};

}  // namespace pztsim::scenario::detail
