#include "models/flexure.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

namespace {

std::string num(double v) { return format_value(v); }

double omega(const FlexureMode& m) { return 2.0 * std::numbers::pi * m.frequency_hz; }

}  // namespace

void validate_flexure(const FlexureParams& p, const std::string& who) {
  if (p.modes.empty()) throw SimulationError(who + ": modes: at least one mode is required (got none)");
  if (!(std::isfinite(p.typical) && p.typical > 0.0))
    throw SimulationError(who + ": typical = " + num(p.typical) + " violates typical > 0 m (finite)");
  for (std::size_t i = 0; i < p.modes.size(); ++i) {
    const auto& m = p.modes[i];
    const auto fail = [&](const std::string& key, double value, const std::string& rule) {
      throw SimulationError(who + ": mode " + std::to_string(i + 1) + ": " + key + " = " + num(value) +
                            " violates " + rule);
    };
    if (!(std::isfinite(m.frequency_hz) && m.frequency_hz > 0.0)) fail("f", m.frequency_hz, "f > 0 Hz (finite)");
    if (!(std::isfinite(m.damping) && m.damping > 0.0)) fail("zeta", m.damping, "zeta > 0 (finite)");
    if (!std::isfinite(m.gain)) fail("g", m.gain, "g finite");
  }
}

StateSpaceModel flexure_model(const FlexureParams& p) {
  validate_flexure(p, "flexure");
  const auto n = static_cast<Eigen::Index>(2 * p.modes.size());
  StateSpaceModel m;
  m.A = Eigen::MatrixXd::Zero(n, n);
  m.B = Eigen::MatrixXd::Zero(n, 1);
  m.C = Eigen::MatrixXd::Zero(1, n);
  m.D = Eigen::MatrixXd::Zero(1, 1);
  for (std::size_t i = 0; i < p.modes.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(2 * i);
    const double w = omega(p.modes[i]);
    m.A(k, k + 1) = 1.0;
    m.A(k + 1, k) = -w * w;
    m.A(k + 1, k + 1) = -2.0 * p.modes[i].damping * w;
    m.B(k + 1, 0) = p.modes[i].gain * w * w;
    m.C(0, k) = 1.0;
  }
  return m;
}

Flexure::Flexure(std::string name, FlexureParams params) : Block(std::move(name)), p_(std::move(params)) {
  validate_flexure(p_, "flexure block '" + this->name() + "'");
  for (std::size_t i = 0; i < p_.modes.size(); ++i) {
    const auto& m = p_.modes[i];
    const double w = omega(m);
    w_.push_back(w);
    const std::string id = std::to_string(i + 1);
    std::string q = "q", v = "v", key = "mode";  // built by append: GCC 12 -Wrestrict false positive
    q += id;
    v += id;
    key += id;
    declare_state({q, "m", p_.typical, 0.0});
    declare_state({v, "m/s", p_.typical * w, 0.0});
    declare_parameter({key + ".f", m.frequency_hz, "Hz", "natural frequency of mode " + id});
    declare_parameter({key + ".zeta", m.damping, "", "damping ratio of mode " + id});
    declare_parameter({key + ".g", m.gain, "", "modal gain (share of the DC gain) of mode " + id});
  }
  declare_input({"x", 1, "m"});
  declare_output({"y", 1, "m"});
  declare_output({"ydot", 1, "m/s"});
}

double Flexure::dc_gain() const {
  double g = 0.0;
  for (const auto& m : p_.modes) g += m.gain;
  return g;
}

void Flexure::outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const {
  double pos = 0.0, vel = 0.0;
  for (std::size_t i = 0; i < w_.size(); ++i) {
    pos += x[2 * i];
    vel += x[2 * i + 1];
  }
  y[0] = pos;
  y[1] = vel;
}

void Flexure::derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec xdot) const {
  const double in = u.scalar(0);
  for (std::size_t i = 0; i < w_.size(); ++i) {
    const double w = w_[i];
    const auto& m = p_.modes[i];
    const double q = x[2 * i], v = x[2 * i + 1];
    xdot[2 * i] = v;
    xdot[2 * i + 1] = w * w * (m.gain * in - q) - 2.0 * m.damping * w * v;
  }
}

}  // namespace pztsim
