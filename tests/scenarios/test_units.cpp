// Quantities "VALUE UNIT": each Unit kind accepts only its own units.

#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "scenario_test_util.hpp"
#include "scenarios/units.hpp"

namespace pztsim::scenario::testing {
namespace test_units {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

std::string unit_error(const std::string& text, Unit unit) {
  try {
    parse_quantity(text, unit);
  } catch (const UnitError& e) {
    return e.what();
  }
  ADD_FAILURE() << "'" << text << "' parsed";
  return "";
}

TEST(Units, PlainNumbersAreSi) {
  EXPECT_EQ(parse_quantity("1.25e-5", Unit::Length), 1.25e-5);
  EXPECT_EQ(parse_quantity("+3", Unit::Time), 3.0);
  EXPECT_EQ(parse_quantity(".5", Unit::Dimensionless), 0.5);
  EXPECT_EQ(parse_quantity("5.", Unit::Dimensionless), 5.0);
  EXPECT_EQ(parse_quantity("1885", Unit::AngularFrequency), 1885.0);  // rad/s, not Hz
  EXPECT_EQ(parse_quantity("20000", Unit::Frequency), 20000.0);
}

TEST(Units, EachKindWithPrefixesGivesTheExactDecimal) {
  EXPECT_EQ(parse_quantity("500 nm", Unit::Length), 500e-9);
  EXPECT_EQ(parse_quantity("12.5 um", Unit::Length), 12.5e-6);
  EXPECT_EQ(parse_quantity("1 mm", Unit::Length), 1e-3);
  EXPECT_EQ(parse_quantity("3 pm", Unit::Length), 3e-12);
  EXPECT_EQ(parse_quantity("10 ms", Unit::Time), 10e-3);
  EXPECT_EQ(parse_quantity("32 us", Unit::Time), 32e-6);
  EXPECT_EQ(parse_quantity("0.8e-3 s", Unit::Time), 0.8e-3);
  EXPECT_EQ(parse_quantity("1.2e3 us", Unit::Time), 1.2e-3);
  EXPECT_EQ(parse_quantity("20 kHz", Unit::Frequency), 20e3);
  EXPECT_EQ(parse_quantity("2 MHz", Unit::Frequency), 2e6);
  EXPECT_EQ(parse_quantity("2000 1/s", Unit::Frequency), 2000.0);
  EXPECT_EQ(parse_quantity("1885 rad/s", Unit::AngularFrequency), 1885.0);
  EXPECT_EQ(parse_quantity("2 krad/s", Unit::AngularFrequency), 2000.0);
  EXPECT_EQ(parse_quantity("100 1/s", Unit::AngularFrequency), 100.0);
  EXPECT_EQ(parse_quantity("17.5 1/s", Unit::InverseTime), 17.5);
  EXPECT_EQ(parse_quantity("1e6 1/s^2", Unit::InverseTimeSquared), 1e6);
  EXPECT_EQ(parse_quantity("-1.1109e6 1/s^2", Unit::InverseTimeSquared), -1.1109e6);
  EXPECT_EQ(parse_quantity("500nm", Unit::Length), 500e-9);  // the space may be left out
}

TEST(Units, MicroInThreeSpellings) {
  const double expected = 12.5e-6;
  EXPECT_EQ(parse_quantity("12.5 um", Unit::Length), expected);
  EXPECT_EQ(parse_quantity("12.5 \u00b5m", Unit::Length), expected);  // U+00B5 MICRO SIGN
  EXPECT_EQ(parse_quantity("12.5 \u03bcm", Unit::Length), expected);  // U+03BC GREEK SMALL LETTER MU
  EXPECT_EQ(parse_quantity("32 \u00b5s", Unit::Time), 32e-6);
}

TEST(Units, HertzIsMultipliedByTwoPiForAngularFrequencies) {
  EXPECT_DOUBLE_EQ(parse_quantity("300 Hz", Unit::AngularFrequency), kTwoPi * 300);
  EXPECT_DOUBLE_EQ(parse_quantity("1 kHz", Unit::AngularFrequency), kTwoPi * 1000);
  // ... and not for a frequency in Hz.
  EXPECT_EQ(parse_quantity("300 Hz", Unit::Frequency), 300.0);
  // In a scenario: omega "300 Hz" is 2 pi 300 rad/s, velocity_filter "2 kHz" is 2000 Hz.
  const std::string text =
      with(kMinimal, "    zeta: 0.785\n", "    zeta: 0.785\n    state_source: estimated\n    velocity_filter: 2 kHz\n");
  const Scenario s = load_scenario_text(text, "t.yaml");
  EXPECT_DOUBLE_EQ(s.controllers[0].nsc.omega, kTwoPi * 300);
  EXPECT_EQ(s.controllers[0].nsc.velocity_filter_hz, 2000.0);
}

TEST(Units, WrongUnitsNameTheKindAndTheAcceptedUnits) {
  EXPECT_EQ(unit_error("300 m", Unit::AngularFrequency),
            "unit 'm' is not an angular frequency; accepted: rad/s (prefixes p n u \u00b5 \u03bc m k M G on rad), Hz "
            "with a prefix (multiplied by 2 pi, e.g. \"300 Hz\"), 1/s (taken as rad/s), or a plain number in rad/s");
  EXPECT_EQ(unit_error("17.5 Hz", Unit::InverseTime),
            "unit 'Hz' is not an inverse time; accepted: 1/s (e.g. \"17.5 1/s\"), or a plain number in 1/s");
  EXPECT_EQ(unit_error("1 rad/s", Unit::Frequency).substr(0, 35), "unit 'rad/s' is not a frequency in ");
  EXPECT_EQ(unit_error("5 s", Unit::Length).substr(0, 28), "unit 's' is not a length; ac");
  EXPECT_EQ(unit_error("1e6 1/s", Unit::InverseTimeSquared).substr(0, 45),
            "unit '1/s' is not an inverse time squared; ac");
  EXPECT_EQ(unit_error("0.5 %", Unit::Dimensionless), "takes no unit ('%'): expected a plain number");
  EXPECT_EQ(unit_error("0x10", Unit::Dimensionless), "is not a number");
  EXPECT_EQ(unit_error("5 xm", Unit::Length).substr(0, 26), "unit 'xm' is not a length;");
  EXPECT_EQ(error_of(with(kMinimal, "  - 500 nm", "  - 5 s")),
            "t.yaml:10:5: error: cases[0].step = \"5 s\": unit 's' is not a length; accepted: m with prefixes p n u "
            "\u00b5 \u03bc m k M G (e.g. \"500 nm\", \"12.5 um\"), or a plain number in m");
}

TEST(Units, EverySpellingOfAKindIsAccepted) {
  for (const Unit unit :
       {Unit::Length, Unit::Time, Unit::Frequency, Unit::AngularFrequency, Unit::InverseTime, Unit::InverseTimeSquared,
        Unit::Voltage, Unit::Current, Unit::Capacitance, Unit::LengthPerVoltage, Unit::InverseVoltage}) {
    const std::vector<std::string> spellings = unit_spellings(unit);
    ASSERT_FALSE(spellings.empty());
    EXPECT_EQ(spellings.front(), si_symbol(unit));  // the unprefixed SI unit first
    for (const auto& s : spellings) EXPECT_NO_THROW(parse_quantity("2 " + s, unit)) << s;
  }
  EXPECT_TRUE(unit_spellings(Unit::Dimensionless).empty());
  // m with the 9 prefixes (three spellings of micro)
  EXPECT_EQ(unit_spellings(Unit::Length).size(), 10u);
  // rad/s and Hz with prefixes, and 1/s
  EXPECT_EQ(unit_spellings(Unit::AngularFrequency).size(), 21u);
}

// Resistance (amplifier.output_resistance): Ohm, the Greek capital omega and the ohm
// sign, each with the prefixes; listed as "Ohm" (ASCII) in resolved files.
TEST(Units, ResistanceInOhmWithPrefixesAndTheOmegaSymbols) {
  EXPECT_EQ(parse_quantity("10", Unit::Resistance), 10.0);
  EXPECT_EQ(parse_quantity("10 Ohm", Unit::Resistance), 10.0);
  EXPECT_EQ(parse_quantity("2.2 kOhm", Unit::Resistance), 2.2e3);
  EXPECT_EQ(parse_quantity("4.7MOhm", Unit::Resistance), 4.7e6);
  EXPECT_EQ(parse_quantity("50 mOhm", Unit::Resistance), 50e-3);
  EXPECT_EQ(parse_quantity("10 \u03a9", Unit::Resistance), 10.0);  // GREEK CAPITAL LETTER OMEGA
  EXPECT_EQ(parse_quantity("10 \u2126", Unit::Resistance), 10.0);  // OHM SIGN
  EXPECT_EQ(parse_quantity("1.5 k\u03a9", Unit::Resistance), 1.5e3);
  EXPECT_EQ(parse_quantity("3 \u00b5\u2126", Unit::Resistance), 3e-6);
  EXPECT_EQ(si_symbol(Unit::Resistance), "Ohm");
  EXPECT_EQ(kind_name(Unit::Resistance), "a resistance");
  const std::vector<std::string> spellings = unit_spellings(Unit::Resistance);
  ASSERT_EQ(spellings.size(), 30u);  // three symbols, each bare and with the 9 prefixes
  EXPECT_EQ(spellings.front(), "Ohm");
  for (const auto& sp : spellings) EXPECT_NO_THROW(parse_quantity("2 " + sp, Unit::Resistance)) << sp;
  EXPECT_EQ(unit_error("10 V", Unit::Resistance),
            "unit 'V' is not a resistance; accepted: Ohm, \u03a9 or \u2126 with prefixes p n u \u00b5 \u03bc m k M G "
            "(e.g. \"10 Ohm\", \"2.2 kOhm\"), or a plain number in Ohm");
  const auto hint = [](const std::string& text) {
    const std::string e = unit_error(text, Unit::Resistance);
    const auto at = e.find("; did you mean ");
    return at == std::string::npos ? std::string() : e.substr(at);
  };
  EXPECT_EQ(hint("10 ohm"), "; did you mean 'Ohm'?");
  EXPECT_EQ(hint("2 kohm"), "; did you mean 'kOhm'?");
  EXPECT_EQ(hint("2 Ohms"), "; did you mean 'Ohm'?");
  EXPECT_EQ(hint("2 KOhm"), "; did you mean 'kOhm'?");
  EXPECT_EQ(hint("2 A"), "");
}

TEST(Units, AUnitInTheWrongCaseSuggestsTheAcceptedSpelling) {
  const auto hint = [](const std::string& text, Unit unit) {
    const std::string e = unit_error(text, unit);
    const auto at = e.find("; did you mean ");
    return at == std::string::npos ? std::string() : e.substr(at);
  };
  EXPECT_EQ(hint("300 hz", Unit::AngularFrequency), "; did you mean 'Hz'?");
  EXPECT_EQ(hint("300 RAD/S", Unit::AngularFrequency), "; did you mean 'rad/s'?");
  EXPECT_EQ(hint("300 hz", Unit::Frequency), "; did you mean 'Hz'?");
  EXPECT_EQ(hint("20 khz", Unit::Frequency), "; did you mean 'kHz'?");
  EXPECT_EQ(hint("20 KHZ", Unit::Frequency), "; did you mean 'kHz'?");  // K is no prefix
  EXPECT_EQ(hint("12.5 uM", Unit::Length), "; did you mean 'um'?");
  EXPECT_EQ(hint("500 NM", Unit::Length), "; did you mean 'nm'?");
  EXPECT_EQ(hint("10 S", Unit::Time), "; did you mean 's'?");
  EXPECT_EQ(hint("32 US", Unit::Time), "; did you mean 'us'?");
  EXPECT_EQ(hint("120 v", Unit::Voltage), "; did you mean 'V'?");
  EXPECT_EQ(hint("500 mv", Unit::Voltage), "; did you mean 'mV'?");
  EXPECT_EQ(hint("0.3 a", Unit::Current), "; did you mean 'A'?");
  EXPECT_EQ(hint("3 uf", Unit::Capacitance), "; did you mean 'uF'?");
  EXPECT_EQ(hint("0.28 um/v", Unit::LengthPerVoltage), "; did you mean 'um/V'?");
  EXPECT_EQ(hint("17.5 1/S", Unit::InverseTime), "; did you mean '1/s'?");
  // Of two spellings that differ only in case, the one with fewer letters changed:
  // "mS" is one change from ms (milli) and two from Ms (mega).
  EXPECT_EQ(hint("10 mS", Unit::Time), "; did you mean 'ms'?");
  EXPECT_EQ(hint("2 mhz", Unit::Frequency), "; did you mean 'mHz'?");
  EXPECT_EQ(hint("2 MHZ", Unit::Frequency), "; did you mean 'MHz'?");
  // Otherwise a small edit, within the limits of closest_match.
  EXPECT_EQ(hint("300 Hzz", Unit::Frequency), "; did you mean 'Hz'?");
  EXPECT_EQ(hint("300 rad/sec", Unit::AngularFrequency), "; did you mean 'rad/s'?");
  EXPECT_EQ(hint("1e6 1/s2", Unit::InverseTimeSquared), "; did you mean '1/s^2'?");
  // No hint for a unit of another kind or one that is not close.
  EXPECT_EQ(hint("300 m", Unit::AngularFrequency), "");
  EXPECT_EQ(hint("5 s", Unit::Length), "");
  EXPECT_EQ(hint("5 xm", Unit::Length), "");
  EXPECT_EQ(hint("0.28 um", Unit::LengthPerVoltage), "");
  EXPECT_EQ(hint("12.5 apples", Unit::Length), "");
  EXPECT_EQ(closest_unit("hz", Unit::Dimensionless), std::nullopt);
}

TEST(Units, TheSuggestionEndsTheMessageOfTheLoaderAndOfSet) {
  const std::string omega =
      "controllers[0].omega = \"300 hz\": unit 'hz' is not an angular frequency; accepted: rad/s (prefixes p n u "
      "\u00b5 \u03bc m k M G on rad), Hz with a prefix (multiplied by 2 pi, e.g. \"300 Hz\"), 1/s (taken as rad/s), "
      "or a plain number in rad/s; did you mean 'Hz'?";
  EXPECT_EQ(error_of(with(kMinimal, "omega: 300 Hz", "omega: 300 hz")), "t.yaml:7:12: error: " + omega);
  EXPECT_EQ(error_of(kMinimal, {"controllers[0].omega=300 hz"}), "--set controllers[0].omega=300 hz: error: " + omega);
  EXPECT_EQ(error_of(kMinimal, {"cases[0].step=500 NM"}),
            "--set cases[0].step=500 NM: error: cases[0].step = \"500 NM\": unit 'NM' is not a length; accepted: m "
            "with prefixes p n u \u00b5 \u03bc m k M G (e.g. \"500 nm\", \"12.5 um\"), or a plain number in m; did you "
            "mean 'nm'?");
}

TEST(Units, NonFiniteAndNonNumbers) {
  for (const char* t : {"nan", "NaN", ".nan", "inf", "-inf", "+.inf", "Infinity", "nan m"})
    EXPECT_EQ(unit_error(t, Unit::Length), "NaN and infinity are not allowed") << t;
  EXPECT_EQ(unit_error("1e999", Unit::Length), "overflows a double (not finite)");
  EXPECT_EQ(unit_error("1e999 nm", Unit::Length), "overflows a double (not finite)");
  EXPECT_EQ(unit_error("1e308 GHz", Unit::Frequency), "overflows a double (not finite)");
  EXPECT_EQ(unit_error("1e308 Hz", Unit::AngularFrequency), "overflows a double when converted to rad/s");
  EXPECT_EQ(unit_error("", Unit::Time).substr(0, 15), "is not a number");
  EXPECT_EQ(unit_error("fast", Unit::Time).substr(0, 15), "is not a number");
  EXPECT_EQ(unit_error("1,5 um", Unit::Length).substr(0, 12), "unit ',5 um'");
}

TEST(Units, FormatNumberRoundTrips) {
  for (double x : {0.0, 1e-10, 12.5e-6, 2 * std::numbers::pi * 300, -1.1109e6, 6.36e-5, 1e300}) {
    EXPECT_EQ(parse_number(format_number(x)), x) << format_number(x);
  }
  EXPECT_EQ(format_number(0.0008), "0.0008");
  EXPECT_EQ(format_number(1e-10), "1e-10");
  EXPECT_EQ(format_number(-1.1109e6), "-1110900");
}

TEST(Units, ConstraintText) {
  EXPECT_EQ(Constraint::open_closed(0, 1).describe("zeta"), "0 < zeta <= 1");
  EXPECT_EQ(Constraint::closed(1e-14, 1e-2).describe("rtol"), "1e-14 <= rtol <= 0.01");
  EXPECT_EQ(Constraint::positive().describe("tau0"), "tau0 > 0");
  EXPECT_EQ(Constraint::not_zero().describe("step"), "step != 0");
  EXPECT_FALSE(Constraint::open(0, 1).allows(1.0));
  EXPECT_FALSE(Constraint::any().allows(std::numeric_limits<double>::quiet_NaN()));
}

// from_si inverts parse_quantity: every value written with a unit comes back as the
// number written, exactly; the independent reference is the decimal text itself
// (parse_number of the number alone).
TEST(Units, FromSiGivesBackTheNumberWritten) {
  struct Case {
    const char* symbol;
    Unit unit;
  };
  const Case cases[] = {{"um", Unit::Length},
                        {"nm", Unit::Length},
                        {"mm", Unit::Length},
                        {"m", Unit::Length},
                        {"ms", Unit::Time},
                        {"us", Unit::Time},
                        {"Hz", Unit::Frequency},
                        {"kHz", Unit::Frequency},
                        {"Hz", Unit::AngularFrequency},
                        {"kHz", Unit::AngularFrequency},
                        {"mV", Unit::Voltage},
                        {"uF", Unit::Capacitance}};
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> mantissa(1, 999999), exponent(-4, 4);
  int checked = 0;
  for (const auto& c : cases)
    for (int i = 0; i < 2000; ++i) {
      char text[40];
      std::snprintf(text, sizeof text, "%de%d", mantissa(rng), exponent(rng));
      const double written = parse_number(text);
      const double si = parse_quantity(std::string(text) + " " + c.symbol, c.unit);
      ASSERT_EQ(from_si(si, c.symbol, c.unit), written) << text << " " << c.symbol;
      ++checked;
    }
  EXPECT_EQ(checked, 24000);
  EXPECT_EQ(from_si(1.5e-5, "um", Unit::Length), 15.0);
  EXPECT_EQ(from_si(1.5e-5, "", Unit::Length), 1.5e-5);  // no unit: SI
  EXPECT_THROW(from_si(1.0, "Hz", Unit::Length), UnitError);
  EXPECT_THROW(from_si(1.0, "um", Unit::Dimensionless), UnitError);
}

}  // namespace
}  // namespace test_units
}  // namespace pztsim::scenario::testing
