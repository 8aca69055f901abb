#include "controllers/velocity_estimator.hpp"

#include <cmath>
#include <numbers>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

VelocityEstimator::VelocityEstimator(std::string name, double cutoff_hz, double sample_period)
    : Block(std::move(name)), fc_(cutoff_hz), ts_(sample_period) {
  const std::string who = "velocity_estimator block '" + this->name() + "'";
  require_finite(fc_ > 0.0, who, "cutoff", fc_, "Hz", "cutoff > 0 (finite)");
  require_finite(ts_ >= 0.0, who, "sample_period", ts_, "s", "sample_period >= 0 (finite; 0 = continuous)");
  tau_ = 1.0 / (2.0 * std::numbers::pi * fc_);
  alpha_ = ts_ > 0 ? 1.0 - std::exp(-ts_ / tau_) : 0.0;
  declare_input({"y", 1, "m"});
  declare_output({"x", 2, "m, m/s"});
  declare_parameter({"cutoff", fc_, "Hz", "first-order noise filter cutoff"});
  if (ts_ > 0) {
    declare_sample_period(ts_);
    declare_discrete({"y_prev", "m", 0.0});
    declare_discrete({"v_hat", "m/s", 0.0});
    declare_discrete({"y_held", "m", 0.0});
    declare_discrete({"started", "1", 0.0});
  } else {
    declare_state({"w", "m", 1e-6, 0.0});
  }
}

void VelocityEstimator::outputs(double, ConstVec x, ConstVec d, const Inputs& u, MutVec y) const {
  if (ts_ > 0) {
    y[0] = d[2];
    y[1] = d[1];
  } else {
    const double yy = u.scalar(0);
    y[0] = yy;
    y[1] = (yy - x[0]) / tau_;
  }
}

void VelocityEstimator::derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec xdot) const {
  if (ts_ <= 0) xdot[0] = (u.scalar(0) - x[0]) / tau_;
}

EventEffect VelocityEstimator::on_tick(std::int64_t, double, MutVec, MutVec d, const Inputs& u) const {
  const double y = u.scalar(0);
  if (d[3] == 0.0) {
    d[0] = y;
    d[1] = 0.0;
    d[3] = 1.0;
  }
  const double v = (y - d[0]) / ts_;
  d[1] += alpha_ * (v - d[1]);
  d[0] = y;
  const bool changed = d[2] != y;
  d[2] = y;
  return {changed, false};
}

Mux::Mux(std::string name, int n) : Block(std::move(name)) {
  for (int i = 0; i < n; ++i) declare_input({"in" + std::to_string(i), 1, ""});
  declare_output({"y", n, ""});
}

void Mux::outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const {
  for (int i = 0; i < u.size(); ++i) y[i] = u.scalar(i);
}

}  // namespace pztsim
