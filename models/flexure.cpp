#include "models/flexure.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

namespace {

double omega(const FlexureMode& m) { return 2.0 * std::numbers::pi * m.frequency_hz; }

}  // namespace

void validate_flexure(const FlexureParams& p, const std::string& who) {
  if (p.modes.empty()) throw SimulationError(who + ": modes: at least one mode is required (got none)");
  if (!(std::isfinite(p.typical) && p.typical > 0.0))
    throw_violation(who, "typical", p.typical, "m", "typical > 0 (finite)");
  for (std::size_t i = 0; i < p.modes.size(); ++i) {
    const auto& m = p.modes[i];
    const std::string mode = who + ": mode " + std::to_string(i + 1);
    require_finite(m.frequency_hz > 0.0, mode, "f", m.frequency_hz, "Hz", "f > 0 (finite)");
    require_finite(m.damping > 0.0, mode, "zeta", m.damping, "", "zeta > 0 (finite)");
    require_finite(true, mode, "g", m.gain, "", "g finite");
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
