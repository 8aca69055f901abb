#include "models/bouc_wen.hpp"

#include <algorithm>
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

BoucWenPzt::BoucWenPzt(std::string name, BoucWenParams p, double h0) : Block(std::move(name)), p_(p), h0_(h0) {
  const std::string who = "bouc_wen_pzt block '" + this->name() + "'";
  validate_bouc_wen(p_, who);
  const double hb = h_bound(p_);
  require(std::isfinite(h0) && std::abs(h0) <= hb, who, "h0", h0, "m",
          "|h0| <= (alpha d/(beta + gamma))^(1/n) = " + value_text(hb, "m") + " (finite)");
  declare_state({"h", "m", 1e-6, h0});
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
  declare_parameter({"h0", h0_, "m", "initial hysteretic state"});
}

double bouc_wen_h_after(const BoucWenParams& p, double h_start, double v_from, double v_to) {
  const double span = v_to - v_from;
  if (span == 0.0) return h_start;
  const int s = span > 0 ? 1 : -1;
  const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(span) / 0.01)));
  const double dv = span / steps;
  // dh/dV = ḣ / V̇ with V̇ = s (any positive speed: the path equation is rate independent).
  const auto f = [&](double h) { return BoucWenPzt::h_rate(p, h, static_cast<double>(s), s) * s; };
  double h = h_start;
  for (int i = 0; i < steps; ++i) {
    const double k1 = f(h), k2 = f(h + 0.5 * dv * k1), k3 = f(h + 0.5 * dv * k2), k4 = f(h + dv * k3);
    h += dv / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return h;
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
