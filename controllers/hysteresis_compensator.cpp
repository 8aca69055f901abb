#include "controllers/hysteresis_compensator.hpp"

#include <cmath>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

void validate(const HysteresisCompensatorParams& p, const std::string& who) {
  // The model's rules are those of bouc_wen_pzt, reported as parameters "model.<name>".
  validate_bouc_wen(p.model, who, "model.");
  if (!(p.amp_gain > 0.0) || !std::isfinite(p.amp_gain))
    throw_violation(who, "amp_gain", p.amp_gain, "V/V", "amp_gain > 0 (finite)");
  if (!(p.h_typical > 0.0) || !std::isfinite(p.h_typical))
    throw_violation(who, "h_typical", p.h_typical, "m", "h_typical > 0 (finite)");
  if (!std::isfinite(p.h_ref)) throw_violation(who, "h_ref", p.h_ref, "m", "h_ref finite");
  const double hb = BoucWenPzt::h_bound(p.model);
  if (!std::isfinite(p.h0) || !(std::abs(p.h0) <= hb))
    throw_violation(who, "h0", p.h0, "m",
                    "|h0| <= (alpha d/(beta + gamma))^(1/n) = " + format_value(hb) + " m (finite)");
}

HysteresisCompensator::HysteresisCompensator(std::string name, HysteresisCompensatorParams p)
    : Block(std::move(name)), p_(p) {
  std::string who = "hysteresis_compensator block '";
  who.append(this->name()).append("'");
  validate(p_, who);

  declare_state({"h", "m", p_.h_typical, p_.h0});
  declare_discrete({"dir", "", 1.0});
  declare_input({"u_lin", 1, "V"});
  declare_input({"v", 1, "V"});
  declare_input({"vdot", 1, "V/s"});
  declare_output({"u", 1, "V"});
  declare_output({"h", 1, "m"});
  declare_guard({"vdot_reversal", Direction::Rising});

  declare_parameter({"d", p_.model.d, "m/V", "model piezoelectric gain d"});
  declare_parameter({"alpha", p_.model.alpha, "1", "model Bouc-Wen hysteresis gain alpha"});
  declare_parameter({"beta", p_.model.beta, "1/V", "model Bouc-Wen shape beta, 1/(V m^(n-1))"});
  declare_parameter({"gamma", p_.model.gamma, "1/V", "model Bouc-Wen shape gamma, 1/(V m^(n-1))"});
  declare_parameter({"n", p_.model.n, "1", "model Bouc-Wen smoothness exponent"});
  declare_parameter({"amp_gain", p_.amp_gain, "V/V", "amplifier gain assumed by the inverse"});
  declare_parameter({"h0", p_.h0, "m", "initial model hysteresis state"});
  declare_parameter({"h_ref", p_.h_ref, "m", "model hysteresis state at rest, subtracted in u"});
}

void HysteresisCompensator::outputs(double, ConstVec x, ConstVec, const Inputs& u, MutVec y) const {
  y[0] = u.scalar(InputULin) + compensation(x[0]);
  y[1] = x[0];
}

void HysteresisCompensator::derivatives(double, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const {
  const int s = d[0] < 0.0 ? -1 : 1;
  xdot[0] = BoucWenPzt::h_rate(p_.model, x[0], u.scalar(InputVdot), s);
}

void HysteresisCompensator::guard_values(double, ConstVec, ConstVec d, const Inputs& u, MutVec g) const {
  const double s = d[0] < 0.0 ? -1.0 : 1.0;
  g[0] = -s * u.scalar(InputVdot);
}

EventEffect HysteresisCompensator::on_guard(int, int, double, MutVec, MutVec d, const Inputs&) const {
  d[0] = d[0] < 0.0 ? 1.0 : -1.0;
  return {true, false};
}

EventEffect HysteresisCompensator::refresh_modes(double, ConstVec, MutVec d, const Inputs& u) const {
  const int s = d[0] < 0.0 ? -1 : 1;
  const int next = BoucWenPzt::select_direction(u.scalar(InputVdot), s);
  if (next == s && d[0] == static_cast<double>(s)) return {};
  d[0] = next;
  return {true, false};
}

}  // namespace pztsim
