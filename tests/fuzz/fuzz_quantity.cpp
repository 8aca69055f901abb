// libFuzzer target: the quantity parser of scenarios/units.hpp (parse_quantity,
// parse_number) on arbitrary text, for every Unit kind.
//
// Normal outcomes: a value, or UnitError (documented). Invariants checked on every
// value, from the contract in units.hpp and from the C library:
//   - the value is finite (NaN, infinity and overflow are rejected);
//   - for Dimensionless the text is a plain decimal number (looks_like_number) and
//     the value equals std::strtod of the trimmed text (a conversion that shares no
//     code with the parser);
//   - a text that is not a plain number ends with one of unit_spellings(kind), and
//     Dimensionless accepts no such text.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz_common.hpp"
#include "scenarios/units.hpp"

namespace {

using pztsim::scenario::Unit;

constexpr Unit kUnits[] = {Unit::Dimensionless,
                           Unit::Length,
                           Unit::Time,
                           Unit::Frequency,
                           Unit::AngularFrequency,
                           Unit::InverseTime,
                           Unit::InverseTimeSquared,
                           Unit::Voltage,
                           Unit::Current,
                           Unit::Capacitance,
                           Unit::LengthPerVoltage,
                           Unit::InverseVoltage,
                           Unit::Velocity,
                           Unit::Resistance};

std::string_view trimmed(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

void check_value(std::string_view text, Unit unit, double si) {
  namespace sc = pztsim::scenario;
  const std::string shown(text);
  pztsim::fuzz::check(std::isfinite(si), "parse_quantity returns a finite value", shown);
  const std::string_view t = trimmed(text);
  if (sc::looks_like_number(t)) {
    const std::string copy(t);
    char* end = nullptr;
    const double c = std::strtod(copy.c_str(), &end);
    pztsim::fuzz::check(end == copy.c_str() + copy.size(), "strtod reads all of a plain number", shown);
    pztsim::fuzz::check(c == si, "a plain number is its strtod value", shown);
    return;
  }
  pztsim::fuzz::check(unit != Unit::Dimensionless, "Dimensionless takes plain numbers only", shown);
  bool spelled = false;
  for (const auto& u : sc::unit_spellings(unit))
    spelled = spelled || (t.size() > u.size() && t.substr(t.size() - u.size()) == u);
  pztsim::fuzz::check(spelled, "a value with a unit ends with an accepted spelling", shown);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const Unit unit : kUnits) {
    try {
      check_value(text, unit, pztsim::scenario::parse_quantity(text, unit));
    } catch (const pztsim::scenario::UnitError&) {
    } catch (...) {
      pztsim::fuzz::unexpected_exception("parse_quantity");
    }
  }
  try {
    const double x = pztsim::scenario::parse_number(text);
    pztsim::fuzz::check(std::isfinite(x), "parse_number returns a finite value", std::string(text));
  } catch (const pztsim::scenario::UnitError&) {
  } catch (...) {
    pztsim::fuzz::unexpected_exception("parse_number");
  }
  return 0;
}
