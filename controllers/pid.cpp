#include "controllers/pid.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "models/saturation.hpp"

namespace pztsim {

namespace {

std::string num(double v) { return format_value(v); }

const char* aw_name(AntiWindup a) {
  switch (a) {
    case AntiWindup::None:
      return "none";
    case AntiWindup::BackCalculation:
      return "back_calculation";
    case AntiWindup::Conditional:
      return "conditional";
    case AntiWindup::Clamping:
      return "clamping";
  }
  return "?";
}

}  // namespace

PidConfig paper_pid53() {
  PidConfig c;
  c.kp = 0.42;
  c.ki = 17.5;
  c.kd = 7e-5;
  c.tf = 6.36e-5;
  return c;
}

Pid::Pid(std::string name, PidConfig config) : Block(std::move(name)), cfg_(config) {
  const bool aw = cfg_.anti_windup != AntiWindup::None;
  const std::string who = std::string(aw ? "pid_aw" : "pid") + " block '" + this->name() + "'";
  require(std::isfinite(cfg_.kp) && cfg_.kp >= 0.0, who, "kp", cfg_.kp, "", "kp >= 0 (finite)");
  require(std::isfinite(cfg_.ki) && cfg_.ki >= 0.0, who, "ki", cfg_.ki, "1/s", "ki >= 0 (finite)");
  require(std::isfinite(cfg_.kd) && cfg_.kd >= 0.0, who, "kd", cfg_.kd, "s", "kd >= 0 (finite)");
  require(std::isfinite(cfg_.tf) && cfg_.tf >= 0.0, who, "tf", cfg_.tf, "s", "tf >= 0 (finite)");
  if (cfg_.kd > 0.0)
    require(cfg_.tf > 0.0, who, "tf", cfg_.tf, "s", "tf > 0 when kd > 0 (kd = " + num(cfg_.kd) + " s)");
  require(std::isfinite(cfg_.error_typical) && cfg_.error_typical > 0.0, who, "error_typical", cfg_.error_typical, "m",
          "error_typical > 0");
  if (!continuous())
    require(std::isfinite(cfg_.ts) && cfg_.ts > 0.0, who, "ts", cfg_.ts, "s", "ts > 0 for sampled timing");
  if (aw) {
    require(cfg_.ki > 0.0, who, "ki", cfg_.ki, "1/s",
            std::string("ki > 0 for pid_aw (") + aw_name(cfg_.anti_windup) + " acts on the integral)");
    require(std::isfinite(cfg_.u_bar) && cfg_.u_bar > 0.0, who, "u_bar", cfg_.u_bar, "m", "u_bar > 0 for pid_aw");
    if (cfg_.anti_windup == AntiWindup::BackCalculation) {
      require(std::isfinite(cfg_.tracking_time) && cfg_.tracking_time > 0.0, who, "tracking_time", cfg_.tracking_time,
              "s", "tracking_time > 0 for back_calculation");
      if (!continuous())
        require(cfg_.tracking_time > 0.5 * cfg_.ts, who, "tracking_time", cfg_.tracking_time, "s",
                "tracking_time > ts/2 = " + num(0.5 * cfg_.ts) +
                    " s for sampled back_calculation (forward Euler of the tracking loop)");
    }
  }

  const double e_typ = cfg_.error_typical;
  const double i_typ = cfg_.ki > 0.0 ? e_typ / cfg_.ki : e_typ * 1.0;
  declare_input({"r", 1, "m"});
  declare_input({"y", 1, "m"});
  if (continuous()) {
    declare_state({"integral", "m*s", i_typ, 0.0});
    if (has_filter()) declare_state({"filter", "m", e_typ, 0.0});
    switch (cfg_.anti_windup) {
      case AntiWindup::None:
        break;
      case AntiWindup::BackCalculation:
      case AntiWindup::Conditional:
        d_sat_ = declare_discrete({"sat_mode", "", 0.0});
        declare_guard({"upper_edge", Direction::Rising, 1});  // affine in the command
        declare_guard({"lower_edge", Direction::Rising, 1});
        if (cfg_.anti_windup == AntiWindup::Conditional) {
          d_hold_ = declare_discrete({"hold", "", 0.0});
          declare_guard({"error_sign", Direction::Rising, 1});  // ±e
        }
        break;
      case AntiWindup::Clamping:
        d_clamp_ = declare_discrete({"clamp_mode", "", 0.0});
        d_offset_ = declare_discrete({"clamp_offset", "m*s", 0.0});
        declare_guard({"upper_clamp", Direction::Rising, 1});  // v or the push rate: affine
        declare_guard({"lower_clamp", Direction::Rising, 1});
        declare_input({"ydot", 1, "m/s"});
        break;
    }
  } else {
    declare_sample_period(cfg_.ts);
    d_int_ = declare_discrete({"integral", "m*s", 0.0});
    if (has_filter()) d_filt_ = declare_discrete({"filter", "m", 0.0});
    d_u_ = declare_discrete({"u", "m", 0.0});
    if (has_filter()) a_ = std::exp(-cfg_.ts / cfg_.tf);
  }
  declare_output({"u", 1, "m"});

  declare_parameter({"kp", cfg_.kp, "1", "proportional gain"});
  declare_parameter({"ki", cfg_.ki, "1/s", "integral gain"});
  declare_parameter({"kd", cfg_.kd, "s", "derivative gain"});
  declare_parameter({"tf", cfg_.tf, "s", "derivative filter time constant"});
  if (!continuous()) declare_parameter({"ts", cfg_.ts, "s", "sample period"});
  if (aw) {
    declare_parameter({"u_bar", cfg_.u_bar, "m",
                       std::string("actuator limit of the ") + aw_name(cfg_.anti_windup) + " anti-windup law"});
    if (cfg_.anti_windup == AntiWindup::BackCalculation)
      declare_parameter({"tracking_time", cfg_.tracking_time, "s", "back-calculation tracking time constant T_t"});
  }
}

bool Pid::direct_feedthrough(int port) const {
  if (!continuous() || port > 1) return false;
  return cfg_.kp > 0.0 || cfg_.kd > 0.0;
}

double Pid::effective_integral(double e, ConstVec x, ConstVec d) const {
  if (cfg_.anti_windup != AntiWindup::Clamping) return x[0];
  const int c = static_cast<int>(d[d_clamp_]);
  if (c == 1) return upper_bound(e);
  if (c == -1) return lower_bound(e);
  return x[0] - d[d_offset_];
}

double Pid::command(ConstVec x, ConstVec d, const Inputs& u) const {
  // Without kp and kd the output does not depend on the inputs at this instant (no
  // direct feedthrough), so they may not be evaluated yet: e must not be read (a NaN
  // input times kp = 0 would still be NaN). e enters only through kp and kd then.
  const double e = cfg_.kp > 0.0 || cfg_.kd > 0.0 ? error(u) : 0.0;
  const double w = has_filter() ? x[1] : 0.0;
  return cfg_.kp * e + cfg_.ki * effective_integral(e, x, d) + derivative_term(e, w);
}

double Pid::push_rate(double e, const Inputs& u) const { return cfg_.ki * e - cfg_.kp * u.scalar(2); }

void Pid::outputs(double, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const {
  y[0] = continuous() ? command(x, d, u) : d[d_u_];
}

void Pid::derivatives(double, ConstVec x, ConstVec d, const Inputs& u, MutVec dx) const {
  const double e = error(u);
  switch (cfg_.anti_windup) {
    case AntiWindup::None:
      dx[0] = e;
      break;
    case AntiWindup::BackCalculation: {
      const double uc = command(x, d, u);
      const int m = static_cast<int>(d[d_sat_]);
      dx[0] = e + (Saturation::through_mode(uc, cfg_.u_bar, m) - uc) / (cfg_.ki * cfg_.tracking_time);
      break;
    }
    case AntiWindup::Conditional:
      dx[0] = d[d_hold_] != 0.0 ? 0.0 : e;
      break;
    case AntiWindup::Clamping:
      dx[0] = d[d_clamp_] != 0.0 ? cfg_.kp / cfg_.ki * u.scalar(2) : e;
      break;
  }
  if (has_filter()) dx[1] = (e - x[1]) / cfg_.tf;
}

void Pid::guard_values(double, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const {
  const double e = error(u);
  switch (cfg_.anti_windup) {
    case AntiWindup::None:
      break;
    case AntiWindup::BackCalculation:
    case AntiWindup::Conditional: {
      const double uc = command(x, d, u);
      const int m = static_cast<int>(d[d_sat_]);
      g[0] = Saturation::upper_edge(uc, cfg_.u_bar, m);
      g[1] = Saturation::lower_edge(uc, cfg_.u_bar, m);
      if (cfg_.anti_windup == AntiWindup::Conditional) {
        const bool hold = d[d_hold_] != 0.0;
        // Saturated at m = ±1: the integrator holds while m·e > 0.
        g[2] = m == 0 ? -1.0 : (hold ? -m * e : m * e);
      }
      break;
    }
    case AntiWindup::Clamping: {
      const int c = static_cast<int>(d[d_clamp_]);
      if (c == 0) {
        const double v = cfg_.kp * e + cfg_.ki * (x[0] - d[d_offset_]);
        g[0] = v - cfg_.u_bar;
        g[1] = -v - cfg_.u_bar;
      } else {
        const double p = push_rate(e, u);
        g[0] = c == 1 ? -p : -1.0;
        g[1] = c == -1 ? p : -1.0;
      }
      break;
    }
  }
}

EventEffect Pid::on_guard(int guard, int, double, MutVec x, MutVec d, const Inputs& u) const {
  const double e = error(u);
  if (cfg_.anti_windup == AntiWindup::Clamping) {
    const int c = static_cast<int>(d[d_clamp_]);
    if (guard == 0) {
      d[d_offset_] = x[0] - upper_bound(e);
      d[d_clamp_] = c == 1 ? 0.0 : 1.0;
    } else {
      d[d_offset_] = x[0] - lower_bound(e);
      d[d_clamp_] = c == -1 ? 0.0 : -1.0;
    }
    return {true, false};
  }
  if (guard == 2) {  // conditional: e crossed 0 while saturated
    d[d_hold_] = d[d_hold_] != 0.0 ? 0.0 : 1.0;
    return {true, false};
  }
  const int m = static_cast<int>(d[d_sat_]);
  const int next = guard == 0 ? (m == 1 ? 0 : 1) : (m == -1 ? 0 : -1);
  d[d_sat_] = next;
  if (cfg_.anti_windup == AntiWindup::Conditional) d[d_hold_] = next * e > 0.0 ? 1.0 : 0.0;
  return {true, false};
}

EventEffect Pid::refresh_modes(double, ConstVec x, MutVec d, const Inputs& u) const {
  if (!continuous() || cfg_.anti_windup == AntiWindup::None) return {};
  const double e = error(u);
  EventEffect effect;
  if (cfg_.anti_windup == AntiWindup::Clamping) {
    const int c = static_cast<int>(d[d_clamp_]);
    const double L0 = d[d_offset_];
    const double ub = upper_bound(e), lb = lower_bound(e);
    double j = x[0] - L0;  // the tracked effective integral
    // In a clamped mode I − L tracks the bound by integration; a difference at the
    // level of that tracking error is not a jump of e.
    const double tol = 1e-6 * (std::max({std::abs(j), std::abs(ub), std::abs(lb)}) + cfg_.error_typical / cfg_.ki);
    if (c == 1 && std::abs(j - ub) <= tol) j = ub;
    if (c == -1 && std::abs(j - lb) <= tol) j = lb;
    const double p = push_rate(e, u);
    int next = 0;
    double L = L0;
    if (j >= ub) {
      L = x[0] - ub;
      next = (c == 1 ? p >= 0.0 : p > 0.0) ? 1 : 0;
    } else if (j <= lb) {
      L = x[0] - lb;
      next = (c == -1 ? p <= 0.0 : p < 0.0) ? -1 : 0;
    }
    d[d_clamp_] = next;
    d[d_offset_] = L;
    // While clamped the output uses the bound itself, so L only matters when free.
    if (next != c || (next == 0 && L != L0)) effect.vector_field_changed = true;
    return effect;
  }
  const int m = static_cast<int>(d[d_sat_]);
  const int next = Saturation::select_mode(command(x, d, u), cfg_.u_bar, m);
  if (next != m) {
    d[d_sat_] = next;
    effect.vector_field_changed = true;
  }
  if (cfg_.anti_windup == AntiWindup::Conditional) {
    const bool hold = d[d_hold_] != 0.0;
    bool want = false;
    if (next != 0) {
      const double s = next * e;
      want = next != m ? s > 0.0 : (hold ? s >= 0.0 : s > 0.0);
    }
    if (want != hold) {
      d[d_hold_] = want ? 1.0 : 0.0;
      effect.vector_field_changed = true;
    }
  }
  return effect;
}

EventEffect Pid::on_tick(std::int64_t, double, MutVec, MutVec d, const Inputs& u) const {
  const double e = error(u);
  const double ts = cfg_.ts, ub = cfg_.u_bar;
  double I = d[d_int_];
  const double w = has_filter() ? d[d_filt_] : 0.0;
  if (cfg_.anti_windup == AntiWindup::Clamping) I = std::clamp(I, lower_bound(e), upper_bound(e));
  const double uc = cfg_.kp * e + cfg_.ki * I + derivative_term(e, w);
  double next = I + ts * e;
  switch (cfg_.anti_windup) {
    case AntiWindup::None:
      break;
    case AntiWindup::BackCalculation: {
      const double us = std::clamp(uc, -ub, ub);
      next = I + ts * (e + (us - uc) / (cfg_.ki * cfg_.tracking_time));
      break;
    }
    case AntiWindup::Conditional:
      if ((uc > ub && e > 0.0) || (uc < -ub && e < 0.0)) next = I;
      break;
    case AntiWindup::Clamping:
      next = std::clamp(next, lower_bound(e), upper_bound(e));
      break;
  }
  d[d_int_] = next;
  if (has_filter()) d[d_filt_] = a_ * w + (1.0 - a_) * e;
  const bool changed = d[d_u_] != uc;
  d[d_u_] = uc;
  return {changed, false};
}

}  // namespace pztsim
