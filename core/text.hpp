#pragma once
/// \file
/// Number formatting for error messages and reports.

#include <sstream>
#include <string>

namespace pztsim {

/// `v` in the shortest of fixed/scientific notation with `digits` significant digits.
inline std::string format_value(double v, int digits = 12) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

}  // namespace pztsim
