#include "models/bouc_wen.hpp"

#include <cmath>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

void validate_bouc_wen(const BoucWenParams& p, const std::string& who, const std::string& key_prefix) {
  const auto key = [&](const char* name) { return key_prefix + name; };
  const struct {
    const char* name;
    double value;
    const char* unit;
  } all[] = {
      {"d", p.d, "m/V"}, {"alpha", p.alpha, ""}, {"beta", p.beta, "1/V"}, {"gamma", p.gamma, "1/V"}, {"n", p.n, ""}};
  for (const auto& e : all)
    require(std::isfinite(e.value), who, key(e.name), e.value, e.unit, std::string(e.name) + " finite");
  require(p.d > 0.0, who, key("d"), p.d, "m/V", "d > 0");
  require(p.alpha > 0.0, who, key("alpha"), p.alpha, "", "alpha > 0");
  require(p.n >= 1.0, who, key("n"), p.n, "", "n >= 1");
  require(p.beta + p.gamma > 0.0, who, key("beta"), p.beta, "1/V",
          "beta + gamma > 0 (gamma = " + value_text(p.gamma, "1/V") + ")");
  require(p.beta >= std::abs(p.gamma), who, key("beta"), p.beta, "1/V",
          "beta >= |gamma| (gamma = " + value_text(p.gamma, "1/V") + ")");
}

BoucWenPzt::BoucWenPzt(std::string name, BoucWenParams p) : Block(std::move(name)), p_(p) {
  validate_bouc_wen(p_, "bouc_wen_pzt block '" + this->name() + "'");
  declare_state({"h", "m", 1e-6, 0.0});
  declare_discrete({"dir", "", 1.0});
  declare_input({"v", 1, "V"});
  declare_input({"vdot", 1, "V/s"});
  declare_output({"x", 1, "m"});
  declare_output({"h", 1, "m"});
  declare_guard({"vdot_reversal", Direction::Rising});
  declare_parameter({"d", p_.d, "m/V", "piezoelectric gain of x_p = d V - h"});
  declare_parameter({"alpha", p_.alpha, "1", "Bouc-Wen hysteresis gain (> 0)"});
  declare_parameter({"beta", p_.beta, "1/V", "Bouc-Wen shape beta, 1/(V m^(n-1)) (beta >= |gamma|)"});
  declare_parameter({"gamma", p_.gamma, "1/V", "Bouc-Wen shape gamma, 1/(V m^(n-1)) (beta + gamma > 0)"});
  declare_parameter({"n", p_.n, "1", "Bouc-Wen smoothness exponent (>= 1)"});
}

double BoucWenPzt::h_bound(const BoucWenParams& p) { return std::pow(p.alpha * p.d / (p.beta + p.gamma), 1.0 / p.n); }

double BoucWenPzt::h_rate(const BoucWenParams& p, double h, double vdot, int s) {
  const double a = std::abs(h);
  // |h|^(n−1) h and |h|^n; for n = 1 exactly these are h and |h| (no pow(0, 0)).
  const double hn1h = p.n == 1.0 ? h : std::pow(a, p.n - 1.0) * h;
  const double hn = p.n == 1.0 ? a : std::pow(a, p.n);
  const double abs_vdot = static_cast<double>(s) * vdot;
  return p.alpha * p.d * vdot - p.beta * abs_vdot * hn1h - p.gamma * vdot * hn;
}

int BoucWenPzt::select_direction(double vdot, int current) {
  if (static_cast<double>(current) * vdot >= 0.0) return current;
  return vdot > 0.0 ? 1 : -1;
}

void BoucWenPzt::outputs(double, ConstVec x, ConstVec, const Inputs& u, MutVec y) const {
  y[0] = p_.d * u.scalar(0) - x[0];
  y[1] = x[0];
}

void BoucWenPzt::derivatives(double, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const {
  const int s = d[0] < 0.0 ? -1 : 1;
  xdot[0] = h_rate(p_, x[0], u.scalar(1), s);
}

void BoucWenPzt::guard_values(double, ConstVec, ConstVec d, const Inputs& u, MutVec g) const {
  const double s = d[0] < 0.0 ? -1.0 : 1.0;
  g[0] = -s * u.scalar(1);
}

EventEffect BoucWenPzt::on_guard(int, int, double, MutVec, MutVec d, const Inputs&) const {
  d[0] = d[0] < 0.0 ? 1.0 : -1.0;
  return {true, false};
}

EventEffect BoucWenPzt::refresh_modes(double, ConstVec, MutVec d, const Inputs& u) const {
  const int s = d[0] < 0.0 ? -1 : 1;
  const int next = select_direction(u.scalar(1), s);
  if (next == s && d[0] == static_cast<double>(s)) return {};
  d[0] = next;
  return {true, false};
}

}  // namespace pztsim
