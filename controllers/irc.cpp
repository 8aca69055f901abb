#include "controllers/irc.hpp"

#include <cmath>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

void validate(const IrcParams& p, const std::string& who) {
  require_finite(p.k_dc > 0.0, who, "k_dc", p.k_dc, "m/V", "k_dc > 0 (finite)");
  require_finite(p.d_f > 1.0, who, "d_f", p.d_f, "", "d_f > 1 (finite): the feedthrough must exceed the DC gain");
  require_finite(p.k > 0.0, who, "k", p.k, "V/(m*s)", "k > 0 (finite)");
  require_finite(p.u_typical > 0.0, who, "u_typical", p.u_typical, "V", "u_typical > 0 (finite)");
}

IrcDesign irc_design(double k_dc, double omega1, double d_f) {
  const std::string who = "irc_design";
  require_finite(k_dc > 0.0, who, "k_dc", k_dc, "m/V", "k_dc > 0 (finite)");
  require_finite(omega1 > 0.0, who, "omega1", omega1, "rad/s", "omega1 > 0 (finite)");
  require_finite(d_f > 1.0, who, "d_f", d_f, "", "d_f > 1 (finite): the feedthrough must exceed the DC gain");
  IrcDesign r;
  const double w = omega1, z = w * std::sqrt(1.0 - 1.0 / d_f);
  r.omega_z = z;
  r.loop_gain = w * std::sqrt(w / z);
  r.k = r.loop_gain / (d_f * k_dc);
  r.zeta = (w - z) / (2.0 * z);
  r.omega_c = std::sqrt(z * w);
  r.real_pole = -std::sqrt(z * w);
  r.dc_factor = d_f / (d_f - 1.0);
  return r;
}

IrcParams irc_params(double k_dc, double omega1, double d_f) {
  IrcParams p;
  p.k_dc = k_dc;
  p.d_f = d_f;
  p.k = irc_design(k_dc, omega1, d_f).k;
  return p;
}

Irc::Irc(std::string name, IrcParams p) : Block(std::move(name)), p_(p) {
  std::string who = "irc block '";
  who.append(this->name()).append("'");
  validate(p_, who);
  declare_state({"u_d", "V", p_.u_typical, 0.0});
  declare_input({"y", 1, "m"});
  declare_input({"u_r", 1, "V"});
  declare_output({"u", 1, "V"});
  declare_output({"u_d", 1, "V"});
  declare_parameter({"k_dc", p_.k_dc, "m/V", "stage DC gain from the amplifier input to y"});
  declare_parameter({"d_f", p_.d_f, "", "feedthrough D_f relative to k_dc (> 1)"});
  declare_parameter({"k", p_.k, "V/(m*s)", "integral gain on y - D_f k_dc u_d"});
}

void Irc::outputs(double, ConstVec x, ConstVec, const Inputs& u, MutVec y) const {
  y[0] = u.scalar(InputUr) + x[0];
  y[1] = x[0];
}

void Irc::derivatives(double, ConstVec x, ConstVec, const Inputs& u, MutVec xdot) const {
  xdot[0] = p_.k * (u.scalar(InputY) - p_.d_f * p_.k_dc * x[0]);
}

}  // namespace pztsim
