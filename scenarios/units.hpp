#pragma once
/// \file
/// Physical quantities in scenario files, and the value constraints of the schema.
///
/// A quantity is either a plain number, taken as SI (metres, seconds, Hz, rad/s, ...),
/// or a string `"VALUE UNIT"` such as `"500 nm"`, `"20 kHz"` or `"1e6 1/s^2"`; the
/// space between value and unit may be left out (`"500nm"`). Each Unit kind accepts
/// only its own unit symbols:
///
/// | kind               | SI     | accepted                                   |
/// |--------------------|--------|--------------------------------------------|
/// | Dimensionless      | 1      | a plain number only (no unit, no `%`)      |
/// | Length             | m      | `m` with a prefix                          |
/// | Time               | s      | `s` with a prefix                          |
/// | Frequency          | Hz     | `Hz` with a prefix; `1/s` (= Hz)           |
/// | AngularFrequency   | rad/s  | `rad/s` with a prefix on rad; `Hz` with a prefix (×2π); `1/s` (= rad/s) |
/// | InverseTime        | 1/s    | `1/s`                                      |
/// | InverseTimeSquared | 1/s^2  | `1/s^2`                                    |
/// | Voltage            | V      | `V` with a prefix                          |
/// | Current            | A      | `A` with a prefix                          |
/// | Capacitance        | F      | `F` with a prefix                          |
/// | LengthPerVoltage   | m/V    | `m/V` with a prefix on m (`"0.28 um/V"`)   |
/// | InverseVoltage     | 1/V    | `1/V`                                      |
/// | Velocity           | m/s    | `m/s` with a prefix on m (`"20 mm/s"`)     |
/// | Resistance         | Ohm    | `Ohm`, `Ω` (U+03A9), `Ω` (U+2126) with a prefix |
///
/// Prefixes: p (1e-12), n (1e-9), u, µ (U+00B5), μ (U+03BC) (1e-6), m (1e-3),
/// k (1e3), M (1e6), G (1e9).
///
/// A unit that the kind does not accept gets a "did you mean" when one accepted
/// spelling is close (closest_unit): first a spelling that differs only in case
/// ("hz" → "Hz", "khz" → "kHz", "uM" → "um"; of several, the one with the fewest
/// letters changed: "mhz" → "mHz", "MHZ" → "MHz"), else the closest by edit distance
/// within the limits of closest_match ("Hzz" → "Hz", "rad/sec" → "rad/s"; ties go
/// to fewer case changes, then to the order of unit_spellings).
///
/// Numbers are decimal: `[+-]digits[.digits][e[+-]digits]` (also `.5` and `5.`).
/// NaN and infinity are rejected in every spelling (`.nan`, `.inf`, `nan`, `inf`,
/// `infinity`, ...), and so is a value that overflows a double (`1e999`) or whose
/// conversion to SI is not finite.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace pztsim::scenario {

/// The physical kind of a numeric parameter.
enum class Unit {
  Dimensionless,
  Length,
  Time,
  Frequency,           ///< a frequency in Hz (not angular)
  AngularFrequency,    ///< rad/s
  InverseTime,         ///< 1/s
  InverseTimeSquared,  ///< 1/s^2
  Voltage,             ///< V
  Current,             ///< A
  Capacitance,         ///< F
  LengthPerVoltage,    ///< m/V
  InverseVoltage,      ///< 1/V
  Velocity,            ///< m/s
  Resistance,          ///< Ohm (Ω)
};

/// The SI symbol of a kind, as written in resolved files and listings ("m", "rad/s", "1";
/// "Ohm" for a resistance, in ASCII).
std::string_view si_symbol(Unit unit);
/// A short noun for messages ("a length", "an angular frequency").
std::string_view kind_name(Unit unit);
/// The accepted spellings, for messages ("m with a prefix p n u µ μ m k M G, e.g. \"500 nm\"").
std::string accepted_units(Unit unit);

/// Every unit spelling a kind accepts, in the order of the table above with the
/// unprefixed base first ("m", "pm", "nm", "um", "µm", "μm", "mm", "km", "Mm",
/// "Gm"); empty for Dimensionless.
std::vector<std::string> unit_spellings(Unit unit);

/// The accepted spelling of `unit` that `symbol` most likely means (see above), or
/// nullopt when none is close.
std::optional<std::string> closest_unit(std::string_view symbol, Unit unit);

/// A text that is not a valid quantity of the requested kind. what() is the reason
/// without the key or the position (the loader adds those).
class UnitError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Parses a plain decimal number (no unit). Throws UnitError on NaN/Inf spellings,
/// overflow, or anything that is not a number.
double parse_number(std::string_view text);

/// Parses a plain number or "VALUE UNIT" into SI for the given kind. Throws UnitError.
double parse_quantity(std::string_view text, Unit unit);

/// The SI value `si` of kind `unit` in the unit `symbol` ("um", "Hz"; empty: SI), the
/// inverse of parse_quantity: X such that parse_quantity("X symbol", unit) == si, for
/// the X of the shortest decimal text. The value in the unit's base (si divided by
/// the unit's factor, or a neighbour of that quotient that multiplies back to si) is
/// written as its shortest round-trip decimal and its power of ten shifted by the
/// prefix, as parse_quantity shifts it: a key written "15 um" comes back as exactly
/// 15, and "320 Hz" for an angular frequency as 320. Throws UnitError, as
/// parse_quantity does, for a symbol that is not of the kind.
double from_si(double si, std::string_view symbol, Unit unit);

/// True when text is written as a plain decimal number (the syntax parse_number accepts).
bool looks_like_number(std::string_view text);

/// True for the NaN and infinity spellings (YAML `.nan`, `.inf`, `-.Inf`, and `nan`,
/// `inf`, `infinity` in any case, with an optional sign).
bool is_nan_or_inf_spelling(std::string_view text);

/// The shortest text that reads back to exactly the same double: fixed notation when
/// it is at most one character longer than scientific and |x| >= 1e-4 ("0.0008",
/// "1110900"), else scientific ("1.25e-05", "1e-10").
std::string format_number(double x);

/// An allowed range for a number: optional lower and upper bounds (open or closed)
/// and optionally "not zero". The default allows every finite value.
struct Constraint {
  std::optional<double> lo, hi;
  bool lo_open = false, hi_open = false;
  bool nonzero = false;

  static Constraint any() { return {}; }
  static Constraint positive() { return {0.0, std::nullopt, true, false, false}; }
  static Constraint non_negative() { return {0.0, std::nullopt, false, false, false}; }
  static Constraint not_zero() { return {std::nullopt, std::nullopt, false, false, true}; }
  static Constraint at_least(double x) { return {x, std::nullopt, false, false, false}; }
  /// lo < x <= hi
  static Constraint open_closed(double l, double h) { return {l, h, true, false, false}; }
  /// lo < x < hi
  static Constraint open(double l, double h) { return {l, h, true, true, false}; }
  /// lo <= x <= hi
  static Constraint closed(double l, double h) { return {l, h, false, false, false}; }

  bool allows(double x) const;
  bool unconstrained() const { return !lo && !hi && !nonzero; }
  /// The rule in words with the key as its variable: "0 < zeta <= 1", "tau0 > 0",
  /// "step != 0"; empty when unconstrained.
  std::string describe(std::string_view name) const;
};

/// Text helper for "did you mean" hints: the candidate closest to word in
/// (optimal string alignment) edit distance, ignoring case, if it is close enough
/// (distance 0 — a case difference — for words of 1 or 2 characters, <= 1 up to 4
/// characters, <= 2 up to 8, else <= 3).
std::optional<std::string> closest_match(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace pztsim::scenario
