#include "scenarios/units.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numbers>
#include <system_error>

namespace pztsim::scenario {
namespace {

std::string_view trim(std::string_view s) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// Length of the longest prefix of s that is a decimal number:
// [+-] (digits [. digits?] | . digits) ([eE] [+-] digits)?   -- 0 when there is none.
std::size_t number_prefix(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t mantissa_digits = 0;
  while (i < s.size() && is_digit(s[i])) {
    ++i;
    ++mantissa_digits;
  }
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && is_digit(s[i])) {
      ++i;
      ++mantissa_digits;
    }
  }
  if (mantissa_digits == 0) return 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    std::size_t j = i + 1;
    if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
    std::size_t exp_digits = 0;
    while (j < s.size() && is_digit(s[j])) {
      ++j;
      ++exp_digits;
    }
    if (exp_digits > 0) i = j;
  }
  return i;
}

struct Prefix {
  std::string_view symbol;
  int exponent;  // the prefix is 10^exponent
};
constexpr std::array<Prefix, 9> kPrefixes{
    {{"p", -12}, {"n", -9}, {"u", -6}, {"\u00b5", -6}, {"\u03bc", -6}, {"m", -3}, {"k", 3}, {"M", 6}, {"G", 9}}};

// A unit's scale: 10^exponent × factor (the power of ten is applied to the decimal
// text, so "12.5 um" gives exactly the double 12.5e-6).
struct Scale {
  int exponent = 0;
  double factor = 1.0;
};

// The scale of "<prefix><base>" (or of base alone), or nullopt.
std::optional<Scale> prefixed(std::string_view unit, std::string_view base, double factor = 1.0) {
  if (unit == base) return Scale{0, factor};
  if (unit.size() <= base.size() || unit.substr(unit.size() - base.size()) != base) return std::nullopt;
  const std::string_view p = unit.substr(0, unit.size() - base.size());
  for (const auto& prefix : kPrefixes)
    if (prefix.symbol == p) return Scale{prefix.exponent, factor};
  return std::nullopt;
}

std::optional<Scale> unit_scale(std::string_view unit, Unit kind) {
  switch (kind) {
    case Unit::Dimensionless:
      return std::nullopt;
    case Unit::Length:
      return prefixed(unit, "m");
    case Unit::Time:
      return prefixed(unit, "s");
    case Unit::Frequency:
      if (unit == "1/s") return Scale{};
      return prefixed(unit, "Hz");
    case Unit::AngularFrequency:
      if (unit == "1/s") return Scale{};
      if (auto f = prefixed(unit, "rad/s")) return f;
      return prefixed(unit, "Hz", 2.0 * std::numbers::pi);
    case Unit::InverseTime:
      if (unit == "1/s") return Scale{};
      return std::nullopt;
    case Unit::InverseTimeSquared:
      if (unit == "1/s^2") return Scale{};
      return std::nullopt;
    case Unit::Voltage:
      return prefixed(unit, "V");
    case Unit::Current:
      return prefixed(unit, "A");
    case Unit::Capacitance:
      return prefixed(unit, "F");
    case Unit::LengthPerVoltage:
      return prefixed(unit, "m/V");
    case Unit::InverseVoltage:
      if (unit == "1/V") return Scale{};
      return std::nullopt;
    case Unit::Velocity:
      return prefixed(unit, "m/s");
    case Unit::Resistance:
      if (auto r = prefixed(unit, "Ohm")) return r;
      if (auto r = prefixed(unit, "\u03a9")) return r;
      return prefixed(unit, "\u2126");
  }
  return std::nullopt;
}

// The number text with its decimal exponent raised by `shift` ("12.5" and -6 give
// "12.5e-6"; "1.2e3" and -6 give "1.2e-3").
std::string shift_exponent(std::string_view number, int shift) {
  if (shift == 0) return std::string(number);
  const auto e = number.find_first_of("eE");
  long exponent = 0;
  if (e != std::string_view::npos) {
    std::string_view digits = number.substr(e + 1);
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), exponent);
    if (ec != std::errc() || ptr != digits.data() + digits.size() || exponent > 100000 || exponent < -100000)
      return std::string(number);  // out of any range: parse_number reports it
  }
  return std::string(number.substr(0, e)) + "e" + std::to_string(exponent + shift);
}

}  // namespace

namespace {

/// The scale of `symbol` for the kind, or the UnitError of parse_quantity.
Scale checked_scale(std::string_view symbol, Unit unit) {
  if (unit == Unit::Dimensionless)
    throw UnitError("takes no unit ('" + std::string(symbol) + "'): expected a plain number");
  const auto scale = unit_scale(symbol, unit);
  if (!scale) {
    const auto near = closest_unit(symbol, unit);
    throw UnitError("unit '" + std::string(symbol) + "' is not " + std::string(kind_name(unit)) +
                    "; accepted: " + accepted_units(unit) + (near ? "; did you mean '" + *near + "'?" : ""));
  }
  return *scale;
}

}  // namespace

std::string_view si_symbol(Unit unit) {
  switch (unit) {
    case Unit::Dimensionless:
      return "1";
    case Unit::Length:
      return "m";
    case Unit::Time:
      return "s";
    case Unit::Frequency:
      return "Hz";
    case Unit::AngularFrequency:
      return "rad/s";
    case Unit::InverseTime:
      return "1/s";
    case Unit::InverseTimeSquared:
      return "1/s^2";
    case Unit::Voltage:
      return "V";
    case Unit::Current:
      return "A";
    case Unit::Capacitance:
      return "F";
    case Unit::LengthPerVoltage:
      return "m/V";
    case Unit::InverseVoltage:
      return "1/V";
    case Unit::Velocity:
      return "m/s";
    case Unit::Resistance:
      return "Ohm";
  }
  return "?";
}

std::string_view kind_name(Unit unit) {
  switch (unit) {
    case Unit::Dimensionless:
      return "a dimensionless number";
    case Unit::Length:
      return "a length";
    case Unit::Time:
      return "a time";
    case Unit::Frequency:
      return "a frequency in Hz";
    case Unit::AngularFrequency:
      return "an angular frequency";
    case Unit::InverseTime:
      return "an inverse time";
    case Unit::InverseTimeSquared:
      return "an inverse time squared";
    case Unit::Voltage:
      return "a voltage";
    case Unit::Current:
      return "a current";
    case Unit::Capacitance:
      return "a capacitance";
    case Unit::LengthPerVoltage:
      return "a length per volt";
    case Unit::InverseVoltage:
      return "an inverse voltage";
    case Unit::Velocity:
      return "a velocity";
    case Unit::Resistance:
      return "a resistance";
  }
  return "a quantity";
}

std::string accepted_units(Unit unit) {
  const std::string prefixes = "prefixes p n u \u00b5 \u03bc m k M G";
  switch (unit) {
    case Unit::Dimensionless:
      return "a plain number without a unit";
    case Unit::Length:
      return "m with " + prefixes + " (e.g. \"500 nm\", \"12.5 um\"), or a plain number in m";
    case Unit::Time:
      return "s with " + prefixes + " (e.g. \"10 ms\", \"32 us\"), or a plain number in s";
    case Unit::Frequency:
      return "Hz with " + prefixes + " (e.g. \"20 kHz\"), 1/s (= Hz), or a plain number in Hz";
    case Unit::AngularFrequency:
      return "rad/s (" + prefixes +
             " on rad), Hz with a prefix (multiplied by 2 pi, e.g. \"300 Hz\"), "
             "1/s (taken as rad/s), or a plain number in rad/s";
    case Unit::InverseTime:
      return "1/s (e.g. \"17.5 1/s\"), or a plain number in 1/s";
    case Unit::InverseTimeSquared:
      return "1/s^2 (e.g. \"1e6 1/s^2\"), or a plain number in 1/s^2";
    case Unit::Voltage:
      return "V with " + prefixes + " (e.g. \"120 V\", \"500 mV\"), or a plain number in V";
    case Unit::Current:
      return "A with " + prefixes + " (e.g. \"0.3 A\", \"300 mA\"), or a plain number in A";
    case Unit::Capacitance:
      return "F with " + prefixes + " (e.g. \"3 uF\"), or a plain number in F";
    case Unit::LengthPerVoltage:
      return "m/V with " + prefixes + " on m (e.g. \"0.28 um/V\"), or a plain number in m/V";
    case Unit::InverseVoltage:
      return "1/V (e.g. \"0.01 1/V\"), or a plain number in 1/V";
    case Unit::Velocity:
      return "m/s with " + prefixes + " on m (e.g. \"20 mm/s\"), or a plain number in m/s";
    case Unit::Resistance:
      return "Ohm, \u03a9 or \u2126 with " + prefixes + " (e.g. \"10 Ohm\", \"2.2 kOhm\"), or a plain number in Ohm";
  }
  return "";
}

bool looks_like_number(std::string_view text) {
  text = trim(text);
  return !text.empty() && number_prefix(text) == text.size();
}

bool is_nan_or_inf_spelling(std::string_view text) {
  text = trim(text);
  if (!text.empty() && (text.front() == '+' || text.front() == '-')) text.remove_prefix(1);
  if (!text.empty() && text.front() == '.') text.remove_prefix(1);
  std::string lower;
  for (char c : text) lower += static_cast<char>((c >= 'A' && c <= 'Z') ? c - 'A' + 'a' : c);
  return lower == "nan" || lower == "inf" || lower == "infinity";
}

double parse_number(std::string_view text) {
  text = trim(text);
  if (is_nan_or_inf_spelling(text)) throw UnitError("NaN and infinity are not allowed");
  if (text.empty()) throw UnitError("is empty, not a number");
  if (number_prefix(text) != text.size()) throw UnitError("is not a number");
  std::string_view digits = text;
  if (digits.front() == '+') digits.remove_prefix(1);
  double value = 0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec == std::errc::result_out_of_range) {
    const auto e = digits.find_first_of("eE");
    const bool tiny = e != std::string_view::npos && e + 1 < digits.size() && digits[e + 1] == '-';
    throw UnitError(tiny ? "underflows a double (too close to zero)" : "overflows a double (not finite)");
  }
  if (ec != std::errc() || ptr != digits.data() + digits.size()) throw UnitError("is not a number");
  if (!std::isfinite(value)) throw UnitError("is not a finite number");
  return value;
}

double parse_quantity(std::string_view text, Unit unit) {
  text = trim(text);
  if (is_nan_or_inf_spelling(text)) throw UnitError("NaN and infinity are not allowed");
  const std::size_t n = number_prefix(text);
  if (n == 0) {
    const std::string_view first = text.substr(0, text.find(' '));
    if (is_nan_or_inf_spelling(first)) throw UnitError("NaN and infinity are not allowed");
    throw UnitError("is not a number; expected " + std::string(kind_name(unit)) + ": " + accepted_units(unit));
  }
  const std::string_view number = text.substr(0, n);
  const std::string_view symbol = trim(text.substr(n));
  if (symbol.empty()) return parse_number(number);
  if (unit == Unit::Dimensionless) {
    if (n < text.size() && text[n] != ' ' && text[n] != '\t') throw UnitError("is not a number");
    throw UnitError("takes no unit ('" + std::string(symbol) + "'): expected a plain number");
  }
  const Scale scale = checked_scale(symbol, unit);
  parse_number(number);  // reports NaN, overflow and syntax on the text as written
  const double si = parse_number(shift_exponent(number, scale.exponent)) * scale.factor;
  if (!std::isfinite(si)) throw UnitError("overflows a double when converted to " + std::string(si_symbol(unit)));
  return si;
}

double from_si(double si, std::string_view symbol, Unit unit) {
  symbol = trim(symbol);
  if (symbol.empty()) return si;
  const Scale scale = checked_scale(symbol, unit);
  // The value in the unit's base: the quotient, or the neighbour of it that
  // multiplies back to si exactly (parse_quantity multiplies by the factor), with
  // the shortest text.
  const double q = si / scale.factor;
  std::string best;
  for (const double c : {q, std::nextafter(q, -HUGE_VAL), std::nextafter(q, HUGE_VAL)}) {
    if (c * scale.factor != si) continue;
    char buf[40];
    const auto r = std::to_chars(buf, buf + sizeof buf, c);
    std::string text(buf, r.ptr);
    if (best.empty() || text.size() < best.size()) best = std::move(text);
  }
  if (best.empty()) {
    char buf[40];
    best.assign(buf, std::to_chars(buf, buf + sizeof buf, q).ptr);
  }
  return parse_number(shift_exponent(best, -scale.exponent));
}

std::string format_number(double x) {
  // The shortest round-trip text in fixed and in scientific notation; fixed when it
  // is at most one character longer and |x| >= 1e-4 ("0.0008", "1110900", but
  // "1.25e-05" and "1e-10").
  std::array<char, 400> fixed{}, sci{};
  const auto f = std::to_chars(fixed.data(), fixed.data() + fixed.size(), x, std::chars_format::fixed);
  const auto e = std::to_chars(sci.data(), sci.data() + sci.size(), x, std::chars_format::scientific);
  if (e.ec != std::errc()) return "?";
  const auto f_len = static_cast<std::size_t>(f.ptr - fixed.data());
  const auto e_len = static_cast<std::size_t>(e.ptr - sci.data());
  if (f.ec == std::errc() && f_len <= e_len + 1 && (x == 0 || std::abs(x) >= 1e-4))
    return std::string(fixed.data(), f_len);
  return std::string(sci.data(), e_len);
}

bool Constraint::allows(double x) const {
  if (!std::isfinite(x)) return false;
  if (nonzero && x == 0) return false;
  if (lo && (lo_open ? !(x > *lo) : !(x >= *lo))) return false;
  if (hi && (hi_open ? !(x < *hi) : !(x <= *hi))) return false;
  return true;
}

std::string Constraint::describe(std::string_view name) const {
  std::string s;
  const std::string key(name);
  if (lo && hi) {
    s = format_number(*lo) + (lo_open ? " < " : " <= ") + key + (hi_open ? " < " : " <= ") + format_number(*hi);
  } else if (lo) {
    s = key + (lo_open ? " > " : " >= ") + format_number(*lo);
  } else if (hi) {
    s = key + (hi_open ? " < " : " <= ") + format_number(*hi);
  }
  if (nonzero) s += s.empty() ? key + " != 0" : " and " + key + " != 0";
  return s;
}

namespace {

/// Optimal string alignment distance; with ignore_case, letters that differ only in
/// case are equal.
std::size_t edit_distance(std::string_view a, std::string_view b, bool ignore_case = true) {
  const auto lower = [ignore_case](char c) {
    return (ignore_case && c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
  };
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1, 0));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

/// The difference of the lengths: a lower bound of the edit distance.
std::size_t length_gap(std::string_view a, std::string_view b) {
  return a.size() > b.size() ? a.size() - b.size() : b.size() - a.size();
}

/// The edit distance up to which closest_match suggests a word.
std::size_t match_limit(std::string_view word) {
  return word.size() <= 2 ? 0 : word.size() <= 4 ? 1 : word.size() <= 8 ? 2 : 3;
}

}  // namespace

std::optional<std::string> closest_match(std::string_view word, const std::vector<std::string>& candidates) {
  if (word.size() > 200) return std::nullopt;
  const std::size_t limit = match_limit(word);
  std::optional<std::string> best;
  std::size_t best_d = limit + 1;
  for (const auto& c : candidates) {
    if (c.size() > 200 || length_gap(word, c) > limit) continue;  // the distance is at least the gap
    const std::size_t dist = edit_distance(word, c);
    if (dist < best_d) {
      best_d = dist;
      best = c;
    }
  }
  return best;
}

std::vector<std::string> unit_spellings(Unit unit) {
  std::vector<std::string> out;
  const auto with_prefixes = [&](std::string_view base) {
    out.emplace_back(base);
    for (const auto& prefix : kPrefixes) out.push_back(std::string(prefix.symbol) + std::string(base));
  };
  switch (unit) {
    case Unit::Dimensionless:
      break;
    case Unit::Length:
      with_prefixes("m");
      break;
    case Unit::Time:
      with_prefixes("s");
      break;
    case Unit::Frequency:
      with_prefixes("Hz");
      out.emplace_back("1/s");
      break;
    case Unit::AngularFrequency:
      with_prefixes("rad/s");
      with_prefixes("Hz");
      out.emplace_back("1/s");
      break;
    case Unit::InverseTime:
      out.emplace_back("1/s");
      break;
    case Unit::InverseTimeSquared:
      out.emplace_back("1/s^2");
      break;
    case Unit::Voltage:
      with_prefixes("V");
      break;
    case Unit::Current:
      with_prefixes("A");
      break;
    case Unit::Capacitance:
      with_prefixes("F");
      break;
    case Unit::LengthPerVoltage:
      with_prefixes("m/V");
      break;
    case Unit::InverseVoltage:
      out.emplace_back("1/V");
      break;
    case Unit::Velocity:
      with_prefixes("m/s");
      break;
    case Unit::Resistance:
      with_prefixes("Ohm");
      with_prefixes("\u03a9");
      with_prefixes("\u2126");
      break;
  }
  return out;
}

std::optional<std::string> closest_unit(std::string_view symbol, Unit unit) {
  if (symbol.size() > 200) return std::nullopt;
  // Ranked by (distance ignoring case, distance with case): a spelling that differs
  // only in case has distance 0 and is preferred to any other.
  const std::size_t limit = match_limit(symbol);
  std::optional<std::string> best;
  std::pair<std::size_t, std::size_t> best_rank{limit + 1, 0};
  for (const auto& spelling : unit_spellings(unit)) {
    if (length_gap(symbol, spelling) > limit) continue;  // the distance is at least the gap
    const std::pair rank{edit_distance(symbol, spelling), edit_distance(symbol, spelling, false)};
    if (rank.first <= limit && (!best || rank < best_rank)) {
      best_rank = rank;
      best = spelling;
    }
  }
  return best;
}

}  // namespace pztsim::scenario
