// output/unit_algebra: the units of quotients and inverse products, against units
// derived by hand from the rules atop output/unit_algebra.hpp.
#include <gtest/gtest.h>

#include <string>

#include "output/unit_algebra.hpp"

namespace pztsim::output {
namespace test_unit_algebra {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

TEST(UnitAlgebra, QuotientsCancelAndCollectExponents) {
  EXPECT_EQ(unit_quotient("m/s", "s"), "m/s^2");  // velocity per time: acceleration
  EXPECT_EQ(unit_quotient("m", "m/s"), "s");
  EXPECT_EQ(unit_quotient("m", "m"), "1");
  EXPECT_EQ(unit_quotient("m/s", "m/s"), "1");
  EXPECT_EQ(unit_quotient("m*s", "s"), "m");
  EXPECT_EQ(unit_quotient("m^3", "m^2"), "m");
  EXPECT_EQ(unit_quotient("m^2", "m^2"), "1");
  EXPECT_EQ(unit_quotient("m", "1"), "m");
  EXPECT_EQ(unit_quotient("1", "1"), "1");
}

TEST(UnitAlgebra, InversesGoBelowTheLine) {
  EXPECT_EQ(unit_quotient("1", "m/s"), "s/m");
  EXPECT_EQ(unit_quotient("1", "m"), "1/m");
  EXPECT_EQ(unit_quotient("V", "m/s^2"), "V*s^2/m");
  EXPECT_EQ(unit_quotient("1", "s^-1"), "s");  // a negative exponent in the operand
}

TEST(UnitAlgebra, InverseProducts) {
  EXPECT_EQ(unit_inverse_product("m", "m"), "1/m^2");
  EXPECT_EQ(unit_inverse_product("m", "m/s"), "s/m^2");      // P entry (position, velocity)
  EXPECT_EQ(unit_inverse_product("m/s", "m/s"), "s^2/m^2");  // P entry (velocity, velocity)
  EXPECT_EQ(unit_inverse_product("m", "V"), "1/(m*V)");      // two factors below: parenthesised
  EXPECT_EQ(unit_inverse_product("1", "1"), "1");
  EXPECT_EQ(unit_inverse_product("s^-1", "1"), "s");
}

TEST(UnitAlgebra, FactorsKeepTheOrderOfFirstAppearance) {
  EXPECT_EQ(unit_quotient("V*m", "s*A"), "V*m/(s*A)");
  EXPECT_EQ(unit_quotient("s*V", "m"), "s*V/m");
  EXPECT_EQ(unit_inverse_product("V", "m"), "1/(V*m)");
  // Every '/' divides the one factor after it: a/b*c = a*c/b.
  EXPECT_EQ(unit_quotient("a/b*c", "1"), "a*c/b");
}

TEST(UnitAlgebra, RoundTrips) {
  // Units as the functions write them come back unchanged.
  for (const std::string u : {"m", "m/s", "m/s^2", "s^2/m^2", "V*s^2/m", "1/m", "m*s", "1"}) {
    EXPECT_EQ(unit_quotient(u, "1"), u);
  }
  // 1/(1/u) = u, and 1/(u*v) = (1/u)/v, for units with one factor above the line
  // (so that 1/u has one factor below it and is not parenthesised).
  for (const std::string u : {"m", "m/s", "m/s^2", "s^2/m^2", "1/m", "1"}) {
    SCOPED_TRACE(u);
    EXPECT_EQ(unit_quotient("1", unit_quotient("1", u)), u);
    for (const std::string v : {"s", "m/s", "V", "m^2"}) {
      SCOPED_TRACE(v);
      EXPECT_EQ(unit_inverse_product(u, v), unit_quotient(unit_quotient("1", u), v));
    }
  }
  // (u/v)/(1/v) = u for units of one factor (with more, the order of the factors
  // may change: (m*s)/(m/s) = s^2, then s^2/(s/m) = s*m).
  EXPECT_EQ(unit_quotient(unit_quotient("m*s", "m/s"), unit_quotient("1", "m/s")), "s*m");
  for (const std::string u : {"m", "V", "m^2", "1"}) {
    for (const std::string v : {"s", "m/s", "V", "m^2"}) {
      EXPECT_EQ(unit_quotient(unit_quotient(u, v), unit_quotient("1", v)), u) << u << " / " << v;
    }
  }
}

TEST(UnitAlgebra, WhatItCannotParseIsKeptLiterally) {
  EXPECT_EQ(unit_quotient("m", "weird unit"), "(m)/(weird unit)");
  EXPECT_EQ(unit_inverse_product("m", "x y"), "1/((m)*(x y))");
  EXPECT_EQ(unit_quotient("", "m"), "()/(m)");
  EXPECT_EQ(unit_quotient("m^", "s"), "(m^)/(s)");         // exponent without digits
  EXPECT_EQ(unit_quotient("m^1000", "s"), "(m^1000)/(s)");  // more than three digits
  EXPECT_EQ(unit_quotient("m/", "s"), "(m/)/(s)");
  EXPECT_EQ(unit_quotient("m**s", "s"), "(m**s)/(s)");
  // A parenthesised result is not a factor list again.
  EXPECT_EQ(unit_quotient(unit_inverse_product("m", "V"), "s"), "(1/(m*V))/(s)");
}

}  // namespace
}  // namespace test_unit_algebra
}  // namespace pztsim::output
