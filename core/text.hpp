#pragma once
/// \file
/// Number formatting for error messages and reports.

#include <charconv>
#include <sstream>
#include <string>
#include <system_error>

namespace pztsim {

/// `v` in the shortest of fixed/scientific notation with `digits` significant digits:
/// printf's %.{digits}g, which is what an ostream with that precision writes, made by
/// std::to_chars without a stream (the designs format dozens of these per run).
inline std::string format_value(double v, int digits = 12) {
  char buf[128];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits);
  if (r.ec == std::errc{}) return std::string(buf, r.ptr);
  std::ostringstream os;  // more digits than the buffer holds
  os.precision(digits);
  os << v;
  return os.str();
}

}  // namespace pztsim
