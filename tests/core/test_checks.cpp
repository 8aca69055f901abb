// The one form of a rejected parameter (core/checks.hpp):
//   WHO: parameter KEY = VALUE[ UNIT] violates RULE
// with VALUE in 12 significant digits, and the error type the caller names.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace test_checks {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using namespace pztsim;

template <class Error, class F>
std::string message_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  } catch (...) {
    return "(another exception type)";
  }
  return "(no exception)";
}

TEST(Checks, ValueText) {
  EXPECT_EQ(value_text(0.0), "0");
  EXPECT_EQ(value_text(-1e-6, "m"), "-1e-06 m");
  EXPECT_EQ(value_text(2.5, "1/V"), "2.5 1/V");
  // 12 significant digits: 1/3 and 2π, rounded.
  EXPECT_EQ(value_text(1.0 / 3.0), "0.333333333333");
  EXPECT_EQ(value_text(6.283185307179586, "rad/s"), "6.28318530718 rad/s");
  EXPECT_EQ(value_text(123456789012345.0), "1.23456789012e+14");
  EXPECT_EQ(value_text(std::nan(""), "s"), "nan s");
  EXPECT_EQ(value_text(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(Checks, MessageForm) {
  EXPECT_EQ(violation_message("saturation block 'sat'", "u_bar", "0 m", "u_bar > 0 (finite)"),
            "saturation block 'sat': parameter u_bar = 0 m violates u_bar > 0 (finite)");
  EXPECT_EQ(violation_message("", "zeta", "1.2", "(40): 0 < zeta <= 1"),
            "parameter zeta = 1.2 violates (40): 0 < zeta <= 1");
}

TEST(Checks, ThrowsTheNamedType) {
  EXPECT_EQ(message_of<SimulationError>([] { throw_violation("f", "ts", -1.0, "s", "ts > 0"); }),
            "f: parameter ts = -1 s violates ts > 0");
  EXPECT_EQ(message_of<DesignError>([] { throw_violation<DesignError>("g", "g0", 0.0, "", "g0 != 0"); }),
            "g: parameter g0 = 0 violates g0 != 0");
  EXPECT_EQ(message_of<std::invalid_argument>(
                [] { throw_violation<std::invalid_argument>("h", "shape", "2x3", "square"); }),
            "h: parameter shape = 2x3 violates square");
  // A SimulationError from a block is an internal failure of the run.
  try {
    throw_violation("b", "k", 1.0, "", "k > 2");
  } catch (const SimulationError& e) {
    EXPECT_EQ(e.reason(), FailureReason::internal);
  }
}

TEST(Checks, RequireAndRequireFinite) {
  EXPECT_NO_THROW(require(true, "w", "k", std::nan(""), "", "k > 0"));  // require trusts ok
  EXPECT_EQ(message_of<SimulationError>([] { require(false, "w", "k", 3.0, "Hz", "k > 4 Hz"); }),
            "w: parameter k = 3 Hz violates k > 4 Hz");
  EXPECT_NO_THROW(require_finite(true, "w", "k", 1.0, "", "k finite"));
  EXPECT_EQ(message_of<SimulationError>([] { require_finite(true, "w", "k", INFINITY, "m", "k finite"); }),
            "w: parameter k = inf m violates k finite");
  EXPECT_EQ(message_of<SimulationError>(
                [] { require_finite(std::nan("") > 0.0, "w", "k", std::nan(""), "", "k > 0 (finite)"); }),
            "w: parameter k = nan violates k > 0 (finite)");
  EXPECT_EQ(message_of<DesignError>([] { require_finite<DesignError>(false, "", "r", -1.0, "", "r > 0"); }),
            "parameter r = -1 violates r > 0");
}

}  // namespace

}  // namespace test_checks
