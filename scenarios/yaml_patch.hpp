#pragma once
/// \file
/// Changes the values of a few keys of one controller in a scenario's own text, so that
/// its comments, order and layout survive (`pztsim tune -o`).
///
/// For controllers[i] of the document, each (key, value) pair:
///   - a key the entry has: its scalar value is replaced where it stands, keeping its
///     quotes ("…" or '…'); a plain value that gains a space (a unit) is double-quoted;
///     a comment after it stays;
///   - a key it lacks: in a block mapping, a new line `key: value` is inserted after the
///     line of the entry's first key, at that key's indentation; in a flow mapping
///     ({name: a, kp: 1}), `, key: value` is added after its last value.
/// Positions come from yaml-cpp's marks (line and column); the text at each position
/// is checked to hold the scalar yaml-cpp read, so a document it cannot patch in place
/// (a value on a continuation line, an alias, a block scalar) is refused with the reason
/// rather than written wrongly. The caller should load the result back to check it.
///
/// Errors: std::runtime_error "cannot patch controllers[i].KEY in place: REASON".

#include <string>
#include <utility>
#include <vector>

namespace pztsim::scenario {

std::string patch_controller_keys(const std::string& text, std::size_t controller,
                                  const std::vector<std::pair<std::string, std::string>>& key_values);

}  // namespace pztsim::scenario
