#include "controllers/prandtl_ishlinskii_compensator.hpp"

#include <cmath>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

namespace {

PrandtlIshlinskiiCompensatorParams checked(PrandtlIshlinskiiCompensatorParams p, const std::string& who) {
  validate(p, who);
  return p;
}

std::string indexed(const char* name, std::size_t i) {
  std::string s = name;  // built by append: GCC 12 -Wrestrict false positive
  s.append(std::to_string(i + 1));
  return s;
}

}  // namespace

void validate(const PrandtlIshlinskiiCompensatorParams& p, const std::string& who) {
  // The model's rules are those of prandtl_ishlinskii_pzt, reported as "model.<name>".
  validate_prandtl_ishlinskii(p.model, who, "model.");
  require(p.model.rate_gain == 0.0, who, "model.rate_gain", p.model.rate_gain, "s",
          "model.rate_gain = 0 (the closed-form inverse is that of the rate-independent operator)");
  require_finite(p.amp_gain > 0.0, who, "amp_gain", p.amp_gain, "V/V", "amp_gain > 0 (finite)");
  require_finite(true, who, "offset", p.offset, "V", "offset finite");
  require_finite(true, who, "y_ref", p.y_ref, "V", "y_ref finite");
}

PrandtlIshlinskiiCompensator::PrandtlIshlinskiiCompensator(std::string name, PrandtlIshlinskiiCompensatorParams p)
    : Block(std::move(name)),
      who_("prandtl_ishlinskii_compensator block '" + this->name() + "'"),
      p_(checked(std::move(p), who_)),
      inverse_(invert_prandtl_ishlinskii(p_.model.op)),
      bank_(p_.model.op.r, 0.0, p_.model.rate_tau) {
  const std::size_t m = p_.model.op.r.size();
  const std::vector<double> z_init = initial_play_state(p_.model);
  for (std::size_t i = 0; i < m; ++i) declare_state({indexed("z", i), "V", p_.model.z_typical, z_init[i]});
  for (std::size_t i = 0; i < m; ++i) declare_discrete({indexed("mode", i), "", PlayOperatorBank::kUnselected});
  declare_input({"u_lin", 1, "V"});
  declare_input({"v", 1, "V"});
  declare_input({"vdot", 1, "V/s"});
  declare_output({"u", 1, "V"});
  declare_output({"h", 1, "m"});
  declare_guard({"up_turn", Direction::Rising});
  declare_guard({"down_turn", Direction::Rising});
  for (std::size_t i = 0; i < m; ++i) declare_guard({indexed("edge", i), Direction::Rising});

  declare_parameter({"d", p_.model.d, "m/V", "model piezoelectric gain d"});
  declare_parameter({"w0", p_.model.op.w0, "1", "model weight of the linear term"});
  for (std::size_t i = 0; i < m; ++i) {
    const std::string id = std::to_string(i + 1);
    declare_parameter({indexed("r", i), p_.model.op.r[i], "V", "model threshold of play operator " + id});
    declare_parameter({indexed("w", i), p_.model.op.w[i], "1", "model weight of play operator " + id});
  }
  declare_parameter({"v0", p_.model.v0, "V", "drive voltage at t = 0 (the amplifier's v0)"});
  declare_parameter({"amp_gain", p_.amp_gain, "V/V", "amplifier gain assumed by the inverse"});
  declare_parameter({"offset", p_.offset, "V", "amplifier offset, the voltage at rest"});
  declare_parameter({"y_ref", p_.y_ref, "V", "model output at rest, the target at u_lin = 0"});
}

double PrandtlIshlinskiiCompensator::command_voltage(double y, ConstVec z) const {
  const auto& op = p_.model.op;
  const std::size_t m = op.r.size();
  // ẑ_i' = Ŵ_i ẑ_i + Σ_{j>i} ŵ_j ẑ_j, from the last operator down (inverse_play_state).
  double w_sum = op.w0, tail = 0.0, v = inverse_.w0 * y;
  for (std::size_t i = 0; i < m; ++i) w_sum += op.w[i];
  for (std::size_t k = m; k-- > 0;) {
    const double zi = w_sum * z[k] + tail;
    v += inverse_.w[k] * play_update(y, inverse_.r[k], zi);
    tail += op.w[k] * z[k];
    w_sum -= op.w[k];
  }
  return v;
}

void PrandtlIshlinskiiCompensator::outputs(double, ConstVec x, ConstVec, const Inputs& u, MutVec y) const {
  const double lin = p_.amp_gain * u.scalar(InputULin);
  const double v_star = command_voltage(p_.y_ref + lin, x);
  y[0] = (v_star - p_.offset) / p_.amp_gain;
  y[1] = p_.model.d * (v_star - p_.offset - lin);
}

void PrandtlIshlinskiiCompensator::derivatives(double, ConstVec x, ConstVec d, const Inputs& u, MutVec xdot) const {
  bank_.derivatives(x, d, u.scalar(InputVdot), xdot);
}

void PrandtlIshlinskiiCompensator::guard_values(double, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const {
  bank_.guard_values(x, d, u.scalar(InputV), u.scalar(InputVdot), g);
}

EventEffect PrandtlIshlinskiiCompensator::on_guard(int guard, int, double, MutVec x, MutVec d, const Inputs& u) const {
  return bank_.on_guard(guard, x, d, u.scalar(InputV), u.scalar(InputVdot));
}

EventEffect PrandtlIshlinskiiCompensator::refresh_modes(double t, ConstVec x, MutVec d, const Inputs& u) const {
  const double v = u.scalar(InputV);
  if (t == 0.0) {
    if (const int i = bank_.first_outside_band(x, v); i >= 0) {
      const auto k = static_cast<std::size_t>(i);
      throw_violation(who_, "model.v0", p_.model.v0, "V",
                      "model.v0 = V(0) = " + value_text(v, "V") + " (play operator " + std::to_string(i + 1) +
                          ": |V(0) - z(0)| = " + value_text(std::abs(v - x[k]), "V") +
                          " exceeds r = " + value_text(bank_.threshold(k, x), "V") + ")");
    }
  }
  return bank_.refresh_modes(x, d, v, u.scalar(InputVdot));
}

}  // namespace pztsim
