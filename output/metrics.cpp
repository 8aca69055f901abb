#include "output/metrics.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pztsim::output {

namespace {
/// std::fmax, inline: the larger of a and b, a NaN operand ignored. For a != NaN != b
/// it returns a > b ? a : b, as glibc's fmax does (so also for +0 and -0); it runs at
/// every sample, where the library call cost as much as the rest of add().
inline double max_ignoring_nan(double a, double b) {
  if (std::isnan(a)) return b;
  if (std::isnan(b)) return a;
  return a > b ? a : b;
}
}  // namespace

OnlineMetrics::OnlineMetrics(double step_m, double band_m, Limits present)
    : step_(step_m), band_(band_m), present_(present) {
  if (!(std::isfinite(band_m) && band_m > 0)) {
    std::ostringstream s;
    s << "OnlineMetrics: the settling band must be positive and finite, got " << band_m;
    throw std::invalid_argument(s.str());
  }
  if (!std::isfinite(step_m)) {
    std::ostringstream s;
    s << "OnlineMetrics: the step must be finite, got " << step_m;
    throw std::invalid_argument(s.str());
  }
}

void OnlineMetrics::add(double t, double y, double r, double u, Limits limits, double command) {
  if (!std::isfinite(t)) {
    std::ostringstream s;
    s << "OnlineMetrics::add: sample " << n_ << " has a non-finite time " << t;
    throw std::invalid_argument(s.str());
  }
  if (n_ > 0 && t < t_prev_) {
    std::ostringstream s;
    s.precision(17);
    s << "OnlineMetrics::add: sample " << n_ << " at t = " << t
      << " s comes before the previous sample at t = " << t_prev_ << " s";
    throw std::invalid_argument(s.str());
  }

  const double e = y - r;
  const bool inside = std::abs(e) <= band_;  // false for NaN

  if (n_ == 0) {
    if (inside) entry_t_ = t;
  } else {
    const double dt = t - t_prev_;
    // IAE over [t_prev, t] with e linear, split at a zero crossing.
    const double a = std::abs(e_prev_), b = std::abs(e);
    if ((e_prev_ >= 0) == (e >= 0) || a + b == 0) {
      iae_ += dt * (a + b) / 2;
    } else {
      iae_ += dt * (a * a + b * b) / (2 * (a + b));
    }
    if (dt > 0 && std::isfinite(command) && std::isfinite(c_prev_))
      peak_rate_ = max_ignoring_nan(peak_rate_, std::abs(command - c_prev_) / dt);
    if (lim_prev_.any()) sat_time_ += dt;
    if (lim_prev_.command) sat_command_ += dt;
    if (lim_prev_.dac) sat_dac_ += dt;
    if (lim_prev_.amp_range) sat_amp_range_ += dt;
    if (lim_prev_.amp_slew) sat_amp_slew_ += dt;

    if (inside && !inside_prev_) {
      // Entry into the band between the last sample outside and this one.
      if (std::isfinite(e_prev_) && e != e_prev_) {
        const double edge = e_prev_ > 0 ? band_ : -band_;
        double s = (edge - e_prev_) / (e - e_prev_);
        if (s < 0) s = 0;
        if (s > 1) s = 1;
        entry_t_ = t_prev_ + dt * s;
      } else {
        entry_t_ = t;
      }
    }
  }

  // Overshoot and peak input (a NaN operand ignored).
  const double sgn = step_ > 0 ? 1.0 : (step_ < 0 ? -1.0 : 0.0);
  if (sgn != 0) max_dev_ = max_ignoring_nan(max_dev_, (y - step_) * sgn);
  peak_u_ = max_ignoring_nan(peak_u_, std::abs(u));
  peak_command_ = max_ignoring_nan(peak_command_, std::abs(command));
  c_prev_ = command;

  t_prev_ = t;
  e_prev_ = e;
  lim_prev_ = limits;
  inside_prev_ = inside;
  ++n_;
}

Metrics OnlineMetrics::finish() const {
  Metrics m;
  m.switches = switches_;
  m.band_m = band_;
  if (n_ == 0) return m;

  m.settled = inside_prev_;
  m.settling_time_s = inside_prev_ ? entry_t_ : NaN;
  if (step_ == 0) {
    m.overshoot = 0;
  } else if (std::isfinite(max_dev_)) {
    m.overshoot = std::fmax(0.0, max_dev_ / std::abs(step_));
  }  // else: every y was NaN, overshoot stays NaN
  m.iae = iae_;
  m.peak_abs_u = peak_u_;
  m.final_error_m = e_prev_;
  m.peak_abs_command = peak_command_;
  m.peak_command_rate = n_ > 1 ? (std::isnan(peak_rate_) ? 0.0 : peak_rate_) : NaN;
  m.saturated_time_s = sat_time_;
  m.saturated_command_s = present_.command ? sat_command_ : NaN;
  m.saturated_dac_s = present_.dac ? sat_dac_ : NaN;
  m.saturated_amp_range_s = present_.amp_range ? sat_amp_range_ : NaN;
  m.saturated_amp_slew_s = present_.amp_slew ? sat_amp_slew_ : NaN;
  return m;
}

}  // namespace pztsim::output
