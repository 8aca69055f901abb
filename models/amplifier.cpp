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
  if (!p.r_out) check_positive(n, "f_bw", p.f_bw, "Hz");  // replaced by 1/(2 pi r_out c_p) otherwise
  check_positive(n, "i_max", p.i_max, "A");
  check_positive(n, "c_p", p.c_p, "F");
  if (p.r_out) check_positive(n, "r_out", *p.r_out, "Ohm");
  if (p.i_peak)
    require_finite(*p.i_peak > p.i_max, who_of(n), "i_peak", *p.i_peak, "A",
                   "i_peak > i_max (finite; i_max = " + value_text(p.i_max, "A") + ")");
  check_positive(n, "t_peak", p.t_peak, "s");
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
  if (p.r_out) {
    tau_ = *p.r_out * p.c_p;
    p_.f_bw = 1.0 / (2.0 * std::numbers::pi * tau_);
    if (!(std::isfinite(tau_) && tau_ > 0.0 && std::isfinite(p_.f_bw) && p_.f_bw > 0.0))
      throw_violation(who_of(n), "r_out", value_text(*p.r_out, "Ohm") + " (tau = " + value_text(tau_, "s") + ")",
                      "finite positive tau = r_out c_p and f_bw = 1/(2 pi r_out c_p)");
  } else {
    tau_ = 1.0 / (2.0 * std::numbers::pi * p.f_bw);
  }
  slew_ = p.i_max / p.c_p;
  if (!(std::isfinite(tau_) && tau_ > 0.0 && std::isfinite(slew_) && slew_ > 0.0 && std::isfinite(tau_ * slew_) &&
        tau_ * slew_ > 0.0))
    throw_violation(who_of(n), p.r_out ? "r_out" : "f_bw",
                    (p.r_out ? value_text(*p.r_out, "Ohm") : value_text(p.f_bw, "Hz")) +
                        " (tau = " + value_text(tau_, "s") + ", slew = " + value_text(slew_, "V/s") + ")",
                    std::string(p.r_out ? "finite positive tau = r_out c_p" : "finite positive tau = 1/(2 pi f_bw)") +
                        " and slew = i_max/c_p");
  if (p.i_peak) {
    peak_ = true;
    slew_peak_ = *p.i_peak / p.c_p;
    budget_gain_ = 1.0 / (*p.i_peak * *p.i_peak - p.i_max * p.i_max);
    if (!(std::isfinite(slew_peak_) && std::isfinite(tau_ * slew_peak_) && std::isfinite(budget_gain_) &&
          budget_gain_ > 0.0 && std::isfinite(budget_gain_ * p.i_max * p.i_max)))
      throw_violation(who_of(n), "i_peak",
                      value_text(*p.i_peak, "A") + " (peak slew = " + value_text(slew_peak_, "V/s") +
                          ", 1/(i_peak^2 - i_max^2) = " + value_text(budget_gain_, "1/A^2") + ")",
                      "finite peak slew i_peak/c_p, tau i_peak/c_p and 1/(i_peak^2 - i_max^2) > 0");
  }

  declare_state({"v", "V", 10.0, p.v0});
  if (peak_) declare_state({"budget", "s", p.t_peak, p.t_peak});
  declare_discrete({"mode", "", 0.0});
  if (peak_) declare_discrete({"budget_level", "", static_cast<double>(BudgetFull)});
  declare_input({"u", 1, "V"});
  declare_output({"v", 1, "V"});
  declare_output({"vdot", 1, "V/s"});
  declare_output({"limited", 1, ""});
  declare_output({"limit_dir", 1, ""});
  declare_output({"at_range", 1, ""});
  declare_output({"slew_excess", 1, "V"});
  declare_guard({"slew_high", Direction::Rising});
  declare_guard({"slew_low", Direction::Rising});
  declare_guard({"range_high", Direction::Rising});
  declare_guard({"range_low", Direction::Rising});
  if (peak_) {
    declare_guard({"peak_drain", Direction::Rising});
    declare_guard({"peak_empty", Direction::Rising});
    declare_guard({"peak_full", Direction::Rising});
  }
  declare_parameter({"gain", p.gain, "V/V", "small-signal gain G"});
  if (p.r_out) {
    declare_parameter({"r_out", *p.r_out, "Ohm", "output resistance; tau = r_out c_p"});
    declare_parameter({"f_bw", p_.f_bw, "Hz", "small-signal bandwidth from r_out, 1/(2 pi r_out c_p)"});
  } else {
    declare_parameter({"f_bw", p.f_bw, "Hz", "small-signal bandwidth, tau = 1/(2 pi f_bw)"});
  }
  declare_parameter({"i_max", p.i_max, "A", "output current limit"});
  declare_parameter({"c_p", p.c_p, "F", "PZT capacitance; slew limit S = i_max/c_p"});
  declare_parameter({"v_min", p.v_min, "V", "lower output limit"});
  declare_parameter({"v_max", p.v_max, "V", "upper output limit"});
  declare_parameter({"v0", p.v0, "V", "initial output"});
  declare_parameter({"offset", p.offset, "V", "DC offset: the output at u = 0"});
  if (peak_) {
    declare_parameter({"i_peak", *p.i_peak, "A", "peak output current; slew limit i_peak/c_p while budget remains"});
    declare_parameter({"t_peak", p.t_peak, "s", "how long i_peak lasts from a full budget (I^2 t budget)"});
  }
}

int Amplifier::select_mode(double v, double e, int current, double s) const {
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

double Amplifier::rate(double e, int m, int level) const {
  switch (m) {
    case Linear:
      return e / tau_;
    case SlewHigh:
      return slew_rate(level);
    case SlewLow:
      return -slew_rate(level);
    default:
      return 0.0;
  }
}

double Amplifier::budget_rate(double e, int m, int level) const {
  if (!peak_ || level != BudgetPartial) return 0.0;  // held full or empty
  const double i_max2 = p_.i_max * p_.i_max;
  switch (m) {
    case SlewHigh:
    case SlewLow:
      return -1.0;  // i = ±I_pk
    case Linear: {
      const double i = p_.c_p * e / tau_;
      return (i_max2 - i * i) * budget_gain_;
    }
    default:
      return i_max2 * budget_gain_;  // a range mode: i = 0
  }
}

void Amplifier::mode_guards(double v, double e, int m, double s, MutVec g) const {
  const bool range = m == RangeHigh || m == RangeLow;
  g[GuardSlewHigh] = range ? -s : (m == SlewHigh ? s - e : e - s);
  g[GuardSlewLow] = range ? -s : (m == SlewLow ? e + s : -e - s);
  g[GuardRangeHigh] = m == RangeHigh ? -e : v - p_.v_max;
  g[GuardRangeLow] = m == RangeLow ? e : p_.v_min - v;
}

void Amplifier::guards_for(double v, double e, int m, MutVec g) const {
  mode_guards(v, e, m, slew_threshold(BudgetFull), g);
}

void Amplifier::guards_for(double v, double e, double b, int m, int level, MutVec g) const {
  mode_guards(v, e, m, slew_threshold(level), g);
  const double s = slew_threshold();
  g[GuardPeakDrain] = level == BudgetFull && m == Linear ? std::abs(e) - s : -s;
  g[GuardPeakEmpty] = level == BudgetPartial ? -b : -p_.t_peak;
  g[GuardPeakFull] = level == BudgetPartial ? b - p_.t_peak : -p_.t_peak;
}

std::pair<int, int> Amplifier::select(double v, double e, double b, int mode, int level) const {
  if (!peak_) return {select_mode(v, e, mode), BudgetFull};
  const double s = slew_threshold();
  const int m_pk = select_mode(v, e, mode, slew_threshold(BudgetFull));  // m': the mode with budget
  const int m_avg = select_mode(v, e, mode, s);                          // m'': the mode with none
  const bool range = m_pk == RangeHigh || m_pk == RangeLow;
  const bool at_most_avg = range || (m_pk == Linear && std::abs(e) <= s);  // |i| <= I_max
  const bool below_avg = range || (m_pk == Linear && std::abs(e) < s);     // |i| < I_max
  const bool above_avg = !at_most_avg;                                     // |i| > I_max
  const bool slewing_avg = m_avg == SlewHigh || m_avg == SlewLow;
  const bool full = b >= p_.t_peak, empty = b <= 0.0;
  switch (level) {
    case BudgetFull:
      if (full && at_most_avg) return {m_pk, BudgetFull};
      break;
    case BudgetPartial:
      if (!(full && below_avg) && !(empty && above_avg)) return {m_pk, BudgetPartial};
      break;
    case BudgetEmpty:
      if (empty && slewing_avg) return {m_avg, BudgetEmpty};
      break;
    default:
      break;
  }
  if (empty) return {m_avg, slewing_avg ? BudgetEmpty : BudgetPartial};
  if (full) return {m_pk, at_most_avg ? BudgetFull : BudgetPartial};
  return {m_pk, BudgetPartial};
}

void Amplifier::outputs(double, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const {
  const int m = mode_of(d);
  y[0] = m == RangeHigh ? p_.v_max : (m == RangeLow ? p_.v_min : x[0]);
  y[1] = rate(drive(u.scalar(0), x[0]), m, level_of(d));
  y[2] = m != Linear ? 1.0 : 0.0;
  y[3] = m > 0 ? 1.0 : (m < 0 ? -1.0 : 0.0);
  y[4] = m == RangeHigh || m == RangeLow ? 1.0 : 0.0;
  // The drive beyond the slew threshold, referred to the input: 0 at the threshold, so
  // continuous where a slew starts or ends.
  if (m == SlewHigh || m == SlewLow) {
    const double s = slew_threshold(level_of(d));
    const double e = drive(u.scalar(0), x[0]);
    y[5] = (m == SlewHigh ? e - s : e + s) / p_.gain;
  } else {
    y[5] = 0.0;
  }
}

void Amplifier::derivatives(double, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const {
  const double e = drive(u.scalar(0), x[0]);
  const int m = mode_of(d), level = level_of(d);
  xdot[0] = rate(e, m, level);
  if (peak_) xdot[1] = budget_rate(e, m, level);
}

void Amplifier::guard_values(double, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const {
  const double e = drive(u.scalar(0), x[0]);
  if (peak_)
    guards_for(x[0], e, x[1], mode_of(d), level_of(d), g);
  else
    guards_for(x[0], e, mode_of(d), g);
}

EventEffect Amplifier::on_guard(int guard, int, double, MutVec x, MutVec d, const Inputs& u) const {
  const int m = static_cast<int>(d[0]);
  // Leaving a slew at the average current, or reaching a range limit: the current drops
  // to I_max or below and an empty budget starts to refill.
  const auto refill = [&] {
    if (peak_ && static_cast<int>(d[1]) == BudgetEmpty) d[1] = BudgetPartial;
  };
  // Entering a slew: the current is above I_max (never from a full budget, whose
  // peak_drain comes first at |e| = s < s_pk; kept consistent all the same).
  const auto draw = [&] {
    if (peak_ && static_cast<int>(d[1]) == BudgetFull) d[1] = BudgetPartial;
  };
  switch (guard) {
    case GuardSlewHigh:
      if (m == SlewHigh) {
        d[0] = Linear;
        refill();
      } else {
        d[0] = SlewHigh;
        draw();
      }
      return {true, false};
    case GuardSlewLow:
      if (m == SlewLow) {
        d[0] = Linear;
        refill();
      } else {
        d[0] = SlewLow;
        draw();
      }
      return {true, false};
    case GuardRangeHigh:
      if (m == RangeHigh) {
        d[0] = Linear;
        return {true, false};
      }
      d[0] = RangeHigh;
      x[0] = p_.v_max;  // remove the root finder's residual: the state is held exactly
      refill();
      return {true, true};
    case GuardRangeLow:
      if (m == RangeLow) {
        d[0] = Linear;
        return {true, false};
      }
      d[0] = RangeLow;
      x[0] = p_.v_min;
      refill();
      return {true, true};
    case GuardPeakDrain:
      d[1] = BudgetPartial;
      return {true, false};
    case GuardPeakEmpty: {
      x[1] = 0.0;  // held exactly: no negative residual of the root finder
      const int next = select_mode(x[0], drive(u.scalar(0), x[0]), m, slew_threshold());
      d[0] = next;
      d[1] = next == SlewHigh || next == SlewLow ? BudgetEmpty : BudgetPartial;
      return {true, true};
    }
    case GuardPeakFull:
      x[1] = p_.t_peak;
      d[1] = BudgetFull;
      return {true, true};
    default:
      return {};
  }
}

EventEffect Amplifier::refresh_modes(double, ConstVec x, MutVec d, const Inputs& u) const {
  const int m = static_cast<int>(d[0]);
  if (!peak_) {
    const int next = select_mode(x[0], drive(u.scalar(0), x[0]), m);
    if (next == m) return {};
    d[0] = next;
    return {true, false};
  }
  const int level = static_cast<int>(d[1]);
  const auto [next, next_level] = select(x[0], drive(u.scalar(0), x[0]), x[1], m, level);
  if (next == m && next_level == level) return {};
  d[0] = next;
  d[1] = next_level;
  return {true, false};
}

}  // namespace pztsim
