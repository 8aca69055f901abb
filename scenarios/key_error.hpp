#pragma once
/// \file
/// A ScenarioError about one key of a scenario (loader.hpp): thrown wherever the
/// loader reports at a key path (an unknown key, a value that breaks the key's rule, a
/// cross-field rule reported at one of its keys), with that path, so that callers
/// other than the program (the Python module's ScenarioError.key) need not read it
/// back from the message. what() is the same as the ScenarioError's; code that
/// catches ScenarioError sees it unchanged.

#include <optional>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace pztsim::scenario {

class ScenarioKeyError : public ScenarioError {
 public:
  ScenarioKeyError(std::string key, std::string where, std::optional<int> line, std::optional<int> col,
                   const std::string& message)
      : ScenarioError(std::move(where), line, col, message), key_(std::move(key)) {}

  /// The key path the error is about, e.g. "controllers[0].zeta" or "plant.a1".
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

}  // namespace pztsim::scenario
