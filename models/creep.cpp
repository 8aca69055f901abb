#include "models/creep.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

std::vector<CreepElement> log_law_elements(double gamma_per_decade, double t_min, double t_max, int per_decade) {
  const std::string who = "log_law_elements";
  const double g = gamma_per_decade;
  require_finite(g >= 0.0, who, "gamma_per_decade", g, "", "gamma_per_decade >= 0 (finite)");
  require_finite(t_min > 0.0, who, "t_min", t_min, "s", "t_min > 0 (finite)");
  require_finite(t_max > t_min, who, "t_max", t_max, "s", "t_max > t_min = " + value_text(t_min, "s") + " (finite)");
  require(per_decade >= 1, who, "per_decade", per_decade, "", "per_decade >= 1");
  const double tau_a = t_min * std::exp(std::numbers::egamma);
  const double tau_b = 3.0 * t_max;
  const double decades = std::log10(tau_b / tau_a);  // > 0: tau_b / tau_a = 3 t_max / (1.78 t_min) > 1.68
  const int K = std::max(1, static_cast<int>(std::ceil(per_decade * decades - 1e-9)));
  const double h = decades / K;
  std::vector<CreepElement> el;
  for (int k = 0; k <= K; ++k) {
    double w = g * h;
    if (k == 0 || k == K) w *= 0.5;
    if (k == K) w += g / std::numbers::ln10;  // the tail tau > tau_b
    el.push_back({k == K ? tau_b : tau_a * std::pow(10.0, k * h), w});
  }
  return el;
}

void validate_creep(const CreepParams& p, const std::string& who) {
  if (!(std::isfinite(p.typical) && p.typical > 0.0))
    throw_violation(who, "typical", p.typical, "m", "typical > 0 (finite)");
  for (std::size_t k = 0; k < p.elements.size(); ++k) {
    const auto& e = p.elements[k];
    const std::string element = who + ": element " + std::to_string(k + 1);
    require_finite(e.tau > 0.0, element, "tau", e.tau, "s", "tau > 0 (finite)");
    require_finite(e.weight >= 0.0, element, "w", e.weight, "", "w >= 0 (finite)");
  }
}

StateSpaceModel creep_model(const CreepParams& p) {
  validate_creep(p, "creep");
  const auto n = static_cast<Eigen::Index>(p.elements.size());
  StateSpaceModel m;
  m.A = Eigen::MatrixXd::Zero(n, n);
  m.B = Eigen::MatrixXd::Zero(n, 1);
  m.C = Eigen::MatrixXd::Ones(1, n);
  m.D = Eigen::MatrixXd::Ones(1, 1);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto& e = p.elements[static_cast<std::size_t>(k)];
    m.A(k, k) = -1.0 / e.tau;
    m.B(k, 0) = e.weight / e.tau;
  }
  return m;
}

Creep::Creep(std::string name, CreepParams params) : Block(std::move(name)), p_(std::move(params)) {
  validate_creep(p_, "creep block '" + this->name() + "'");
  for (std::size_t k = 0; k < p_.elements.size(); ++k) {
    const auto& e = p_.elements[k];
    const std::string id = std::to_string(k + 1);
    std::string z = "z", key = "element";  // built by append: GCC 12 -Wrestrict false positive
    z += id;
    key += id;
    declare_state({z, "m", p_.typical * std::max(e.weight, 1e-6), 0.0});
    declare_parameter({key + ".tau", e.tau, "s", "time constant of Kelvin-Voigt element " + id});
    declare_parameter({key + ".w", e.weight, "", "weight (k0/k) of Kelvin-Voigt element " + id});
  }
  declare_input({"x", 1, "m"});
  declare_output({"y", 1, "m"});
}

double Creep::dc_gain() const {
  double g = 1.0;
  for (const auto& e : p_.elements) g += e.weight;
  return g;
}

void Creep::outputs(double, ConstVec x, ConstVec, const Inputs& u, MutVec y) const {
  double v = u.scalar(0);
  for (std::size_t k = 0; k < p_.elements.size(); ++k) v += x[k];
  y[0] = v;
}

void Creep::derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec xdot) const {
  const double in = u.scalar(0);
  for (std::size_t k = 0; k < p_.elements.size(); ++k) {
    const auto& e = p_.elements[k];
    xdot[k] = (e.weight * in - x[k]) / e.tau;
  }
}

}  // namespace pztsim
