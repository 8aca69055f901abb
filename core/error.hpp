#pragma once
/// \file
/// Error types shared by every pztsim library.
///
/// Two kinds of failure are kept apart (after Ceres and Drake):
/// - what a user can cause (a bad scenario, a design that cannot be met):
///   ScenarioError and DesignError, always checked, with the values in the text;
/// - what goes wrong numerically or inside the simulator: NumericalError and
///   SimulationError, which name the call or the event that failed.

#include <optional>
#include <stdexcept>
#include <string>

namespace pztsim {

/// A scenario the user wrote breaks a rule. what() reads
/// `FILE:LINE:COL: error: MESSAGE` when the position is known, otherwise
/// `FILE: error: MESSAGE` (or `OPTION: error: MESSAGE` for a --set option).
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string where, std::optional<int> line, std::optional<int> col,
                const std::string& message)
      : std::runtime_error(format(where, line, col, message)),
        where_(std::move(where)), line_(line), col_(col), message_(message) {}

  const std::string& where() const { return where_; }
  std::optional<int> line() const { return line_; }
  std::optional<int> col() const { return col_; }
  const std::string& message() const { return message_; }

  static std::string format(const std::string& where, std::optional<int> line,
                            std::optional<int> col, const std::string& message) {
    std::string s = where;
    if (line) {
      s += ":" + std::to_string(*line);
      if (col) s += ":" + std::to_string(*col);
    }
    return s + ": error: " + message;
  }

 private:
  std::string where_;
  std::optional<int> line_, col_;
  std::string message_;
};

/// A controller design that cannot be carried out with the given data
/// (for example ū_s ≤ 0 or Q̄ not positive definite).
class DesignError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A numerical routine failed (SLICOT, LAPACK, a residual check).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The simulation could not go on (a SUNDIALS failure, chattering, a bad diagram).
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace pztsim
