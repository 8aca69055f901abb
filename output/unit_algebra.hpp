#pragma once
/// \file
/// Products and quotients of unit strings, for the units of derived quantities in
/// the result file (the design gains K, K_physical and the Lyapunov matrix P of
/// docs/hdf5-format.md, from the units of the design state).
///
/// Rules:
///   - A unit is written as factors joined by '*' (multiply) and '/' (divide), each
///     factor a name with an optional integer exponent "^e" (1 to 3 digits, may be
///     negative): "m", "m/s", "s^2/m^2", "m*s^-1". Every '/' divides the one factor
///     that follows it: "a/b*c" is a·c/b. "1" is the unit of a dimensionless
///     quantity and contributes nothing.
///   - A name is any text without '*', '/', '^', ' ', '(' and ')'. Repeated names
///     are combined by adding exponents; a factor whose exponent becomes 0 drops out.
///   - Results are written with the factors in order of first appearance (those of
///     the first operand first), positive exponents before '/', the negative ones
///     after it with their sign dropped, and "^e" only for e ≠ 1; the denominator
///     is parenthesised when it has more than one factor: "V*s^2/m",
///     "1/(m*V)". A result without factors is "1".
///   - A unit that does not follow these rules (e.g. "weird unit") is kept
///     literally, in parentheses: unit_quotient("m", "weird unit") ==
///     "(m)/(weird unit)", unit_inverse_product("m", "x y") == "1/((m)*(x y))".

#include <string>

namespace pztsim::output {

/// The unit of num/den: unit_quotient("m", "m/s") == "s", unit_quotient("1", "m/s") == "s/m".
std::string unit_quotient(const std::string& num, const std::string& den);

/// The unit of 1/(a·b): unit_inverse_product("m", "m/s") == "s/m^2".
std::string unit_inverse_product(const std::string& a, const std::string& b);

}  // namespace pztsim::output
