#include "models/amplifier.hpp"

#include <cmath>
#include <numbers>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

namespace {

std::string who_of(const std::string& block) { return "amplifier block '" + block + "'"; }

void check_positive(const std::string& block, const char* name, double value, const char* unit) {
  require_finite(value > 0.0, who_of(block), name, value, unit, std::string(name) + " > 0 (finite)");
}

void check_finite(const std::string& block, const char* name, double value, const char* unit) {
  require_finite(true, who_of(block), name, value, unit, std::string(name) + " finite");
}

int mode_of(ConstVec d) { return static_cast<int>(d[0]); }

}  // namespace

Amplifier::Amplifier(std::string name, AmplifierParams p) : Block(std::move(name)), p_(p) {
  const std::string& n = this->name();
  check_positive(n, "gain", p.gain, "V/V");
  check_positive(n, "f_bw", p.f_bw, "Hz");
  check_positive(n, "i_max", p.i_max, "A");
  check_positive(n, "c_p", p.c_p, "F");
  check_finite(n, "v_min", p.v_min, "V");
  check_finite(n, "v_max", p.v_max, "V");
  check_finite(n, "v0", p.v0, "V");
  check_finite(n, "offset", p.offset, "V");
  require(p.v_min < p.v_max, who_of(n), "v_min", p.v_min, "V",
          "v_min < v_max (v_max = " + value_text(p.v_max, "V") + ")");
  require(p.v0 >= p.v_min && p.v0 <= p.v_max, who_of(n), "v0", p.v0, "V",
          "v_min <= v0 <= v_max (v_min = " + value_text(p.v_min, "V") + ", v_max = " + value_text(p.v_max, "V") + ")");
  require(
      p.offset >= p.v_min && p.offset <= p.v_max, who_of(n), "offset", p.offset, "V",
      "v_min <= offset <= v_max (v_min = " + value_text(p.v_min, "V") + ", v_max = " + value_text(p.v_max, "V") + ")");
  tau_ = 1.0 / (2.0 * std::numbers::pi * p.f_bw);
  slew_ = p.i_max / p.c_p;
  if (!(std::isfinite(tau_) && tau_ > 0.0 && std::isfinite(slew_) && slew_ > 0.0 && std::isfinite(tau_ * slew_) &&
        tau_ * slew_ > 0.0))
    throw_violation(
        who_of(n), "f_bw",
        value_text(p.f_bw, "Hz") + " (tau = " + value_text(tau_, "s") + ", slew = " + value_text(slew_, "V/s") + ")",
        "finite positive tau = 1/(2 pi f_bw) and slew = i_max/c_p");

  declare_state({"v", "V", 10.0, p.v0});
  declare_discrete({"mode", "", 0.0});
  declare_input({"u", 1, "V"});
  declare_output({"v", 1, "V"});
  declare_output({"vdot", 1, "V/s"});
  declare_output({"limited", 1, ""});
  declare_output({"limit_dir", 1, ""});
  declare_guard({"slew_high", Direction::Rising});
  declare_guard({"slew_low", Direction::Rising});
  declare_guard({"range_high", Direction::Rising});
  declare_guard({"range_low", Direction::Rising});
  declare_parameter({"gain", p.gain, "V/V", "small-signal gain G"});
  declare_parameter({"f_bw", p.f_bw, "Hz", "small-signal bandwidth, tau = 1/(2 pi f_bw)"});
  declare_parameter({"i_max", p.i_max, "A", "output current limit"});
  declare_parameter({"c_p", p.c_p, "F", "PZT capacitance; slew limit S = i_max/c_p"});
  declare_parameter({"v_min", p.v_min, "V", "lower output limit"});
  declare_parameter({"v_max", p.v_max, "V", "upper output limit"});
  declare_parameter({"v0", p.v0, "V", "initial output"});
  declare_parameter({"offset", p.offset, "V", "DC offset: the output at u = 0"});
}

int Amplifier::select_mode(double v, double e, int current) const {
  const double s = slew_threshold();
  const bool at_high = v >= p_.v_max, at_low = v <= p_.v_min;
  switch (current) {
    case RangeHigh:
      if (at_high && e >= 0.0) return RangeHigh;
      break;
    case RangeLow:
      if (at_low && e <= 0.0) return RangeLow;
      break;
    case SlewHigh:
      if (e >= s && !at_high) return SlewHigh;
      break;
    case SlewLow:
      if (e <= -s && !at_low) return SlewLow;
      break;
    case Linear:
      if (e >= -s && e <= s && !(at_high && e > 0.0) && !(at_low && e < 0.0)) return Linear;
      break;
    default:
      break;
  }
  if (at_high && e > 0.0) return RangeHigh;
  if (at_low && e < 0.0) return RangeLow;
  if (e > s) return SlewHigh;
  if (e < -s) return SlewLow;
  return Linear;
}

double Amplifier::rate(double e, int m) const {
  switch (m) {
    case Linear:
      return e / tau_;
    case SlewHigh:
      return slew_;
    case SlewLow:
      return -slew_;
    default:
      return 0.0;
  }
}

void Amplifier::guards_for(double v, double e, int m, MutVec g) const {
  const double s = slew_threshold();
  const bool range = m == RangeHigh || m == RangeLow;
  g[GuardSlewHigh] = range ? -s : (m == SlewHigh ? s - e : e - s);
  g[GuardSlewLow] = range ? -s : (m == SlewLow ? e + s : -e - s);
  g[GuardRangeHigh] = m == RangeHigh ? -e : v - p_.v_max;
  g[GuardRangeLow] = m == RangeLow ? e : p_.v_min - v;
}

void Amplifier::outputs(double, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const {
  const int m = mode_of(d);
  y[0] = m == RangeHigh ? p_.v_max : (m == RangeLow ? p_.v_min : x[0]);
  y[1] = rate(drive(u.scalar(0), x[0]), m);
  y[2] = m != Linear ? 1.0 : 0.0;
  y[3] = m > 0 ? 1.0 : (m < 0 ? -1.0 : 0.0);
}

void Amplifier::derivatives(double, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const {
  xdot[0] = rate(drive(u.scalar(0), x[0]), mode_of(d));
}

void Amplifier::guard_values(double, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const {
  guards_for(x[0], drive(u.scalar(0), x[0]), mode_of(d), g);
}

EventEffect Amplifier::on_guard(int guard, int, double, MutVec x, MutVec d, const Inputs&) const {
  const int m = static_cast<int>(d[0]);
  switch (guard) {
    case GuardSlewHigh:
      d[0] = m == SlewHigh ? Linear : SlewHigh;
      return {true, false};
    case GuardSlewLow:
      d[0] = m == SlewLow ? Linear : SlewLow;
      return {true, false};
    case GuardRangeHigh:
      if (m == RangeHigh) {
        d[0] = Linear;
        return {true, false};
      }
      d[0] = RangeHigh;
      x[0] = p_.v_max;  // remove the root finder's residual: the state is held exactly
      return {true, true};
    case GuardRangeLow:
      if (m == RangeLow) {
        d[0] = Linear;
        return {true, false};
      }
      d[0] = RangeLow;
      x[0] = p_.v_min;
      return {true, true};
    default:
      return {};
  }
}

EventEffect Amplifier::refresh_modes(double, ConstVec x, MutVec d, const Inputs& u) const {
  const int m = static_cast<int>(d[0]);
  const int next = select_mode(x[0], drive(u.scalar(0), x[0]), m);
  if (next == m) return {};
  d[0] = next;
  return {true, false};
}

}  // namespace pztsim
