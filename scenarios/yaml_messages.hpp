#pragma once
/// \file
/// How the scenario loader shows what it read in its messages (internal to
/// scenarios/; the public contract is in loader.hpp).
///
/// Positions: an error about the key path P is reported
///   at the --set option O            when P lies within a path that O set or created
///                                     (the longest such path wins; the later option
///                                     of two on the same path),
///   at FILE:LINE:COL                  else, when the node has a mark (1-based),
///   at FILE                           else.
/// "P lies within Q" means P == Q, or P starts with Q followed by '.' or '['.
///
/// Text: double_quoted(s) is the one escaping of strings, used by the messages and by
/// the resolved-YAML writer alike. It writes s between double quotes with
///   " -> \"   \ -> \\   LF -> \n   TAB -> \t   CR -> \r
///   other bytes < 0x20 and DEL (0x7f) -> \xHH (two lower-case hex digits)
/// and every other byte as it is, so the result is a YAML double-quoted scalar that
/// reads back as s. With max_bytes, only the first max_bytes bytes of s are written,
/// followed by "..." inside the quotes (messages cut long values after 80 bytes).

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/error.hpp"

namespace pztsim::scenario::detail {

/// Paths whose nodes came from a --set option (or were created for one), with the
/// option text that stands for the position in messages.
using Origins = std::vector<std::pair<std::string, std::string>>;

/// True when `path` is `prefix` or lies below it (the next character is '.' or '[').
bool path_within(const std::string& path, const std::string& prefix);

/// Throws the ScenarioErrors of one scenario text, at the position of the rules above.
class Reporter {
 public:
  Reporter(std::string file, const Origins& origins) : file_(std::move(file)), origins_(&origins) {}

  /// Throws the error for a key path: at the --set option the node came from, else
  /// at the mark in the file (no position when the mark is null).
  [[noreturn]] void fail(const std::string& path, const YAML::Mark& mark, const std::string& message) const;
  const std::string& file() const { return file_; }
  /// True when the error for `path` would be reported at a --set option.
  bool from_option(const std::string& path) const;
  /// " (with --set A, --set B)" for the options applied, or "".
  std::string options_note() const;

 private:
  std::string file_;
  const Origins* origins_;
};

/// The escaping described above.
std::string double_quoted(std::string_view s, std::size_t max_bytes = std::numeric_limits<std::size_t>::max());

/// A string for messages: double_quoted, cut after 80 bytes.
std::string quoted(std::string_view s);

/// "a mapping", "a list", "null", "a scalar" or "nothing".
std::string node_kind(const YAML::Node& n);

/// The value as the user wrote it: numbers and NaN/Inf spellings plain (unless
/// tagged '!'), other text quoted, a collection by its kind.
std::string shown(const YAML::Node& n);

/// The items separated by ", ".
std::string join(const std::vector<std::string>& items);

/// The 1-based line and column of a byte offset (the column counts bytes).
std::pair<int, int> line_col(std::string_view text, std::size_t offset);

/// A yaml-cpp exception as a ScenarioError at its mark (no position when null).
ScenarioError yaml_error(const std::string& where, const YAML::Exception& e);

}  // namespace pztsim::scenario::detail
