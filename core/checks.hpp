#pragma once
/// \file
/// The one form of a rejected parameter, for every block, model and design routine:
///
///   WHO: parameter KEY = VALUE[ UNIT] violates RULE
///
///   WHO    the block or function ("saturation block 'sat'", "log_law_elements",
///          "creep block 'c': element 2"); the message starts at KEY when empty;
///   KEY    the parameter's name as the block declares it ("u_bar", "poles[1]");
///   VALUE  a number in format_value (core/text.hpp: 12 significant digits, the
///          shorter of fixed and scientific notation, "nan"/"inf"), or a text where
///          the value is not one number (a shape "2x3", a list "[1, 0]");
///   UNIT   appended after one space when not empty;
///   RULE   what the value must satisfy ("u_bar > 0 (finite)"; numbers in it in
///          format_value too, with their unit).
///
/// throw_violation throws it (SimulationError unless another error type is named:
/// DesignError for a design input, std::invalid_argument for a programming error);
/// require(ok, ...) throws it unless ok; require_finite(ok, ...) also when the value is
/// not finite.

#include <cmath>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

/// VALUE[ UNIT] of the form above for a number.
inline std::string value_text(double value, std::string_view unit = {}) {
  std::string s = format_value(value);
  if (!unit.empty()) s.append(" ").append(unit);
  return s;
}

/// "WHO: parameter KEY = VALUE violates RULE" (value already formatted, unit included).
inline std::string violation_message(std::string_view who, std::string_view key, std::string_view value,
                                     std::string_view rule) {
  std::string s;
  if (!who.empty()) s.append(who).append(": ");
  s.append("parameter ").append(key).append(" = ").append(value).append(" violates ").append(rule);
  return s;
}

/// Throws Error(violation_message(who, key, value, rule)) for a value given as text.
template <class Error = SimulationError>
[[noreturn]] void throw_violation(std::string_view who, std::string_view key, std::string_view value,
                                  std::string_view rule) {
  throw Error(violation_message(who, key, value, rule));
}

/// Throws Error(violation_message(who, key, value_text(value, unit), rule)).
template <class Error = SimulationError>
[[noreturn]] void throw_violation(std::string_view who, std::string_view key, double value, std::string_view unit,
                                  std::string_view rule) {
  throw Error(violation_message(who, key, value_text(value, unit), rule));
}

/// throw_violation<Error>(who, key, value, unit, rule) unless ok.
template <class Error = SimulationError>
void require(bool ok, std::string_view who, std::string_view key, double value, std::string_view unit,
             std::string_view rule) {
  if (!ok) throw_violation<Error>(who, key, value, unit, rule);
}

/// require, the value finite as well: NaN and ±∞ are rejected whatever ok says.
template <class Error = SimulationError>
void require_finite(bool ok, std::string_view who, std::string_view key, double value, std::string_view unit,
                    std::string_view rule) {
  if (!(ok && std::isfinite(value))) throw_violation<Error>(who, key, value, unit, rule);
}

}  // namespace pztsim
