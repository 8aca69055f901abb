#include "controllers/precompensator.hpp"

#include <cmath>
#include <sstream>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

void validate(const PrecompensatorParams& p, const std::string& who) {
  require_finite(p.k_i > 0.0, who, "k_i", p.k_i, "1/s", "k_i > 0 (finite)");
  require_finite(p.tau_a > 0.0, who, "tau_a", p.tau_a, "s", "tau_a > 0 (finite)");
  require_finite(p.k_p_hat > 0.0, who, "k_p_hat", p.k_p_hat, "m/V", "k_p_hat > 0 (finite)");
  require_finite(p.omega_n > 0.0, who, "omega_n", p.omega_n, "rad/s", "omega_n > 0 (finite)");
  require_finite(p.zeta_z >= 0.0, who, "zeta_z", p.zeta_z, "", "zeta_z >= 0 (finite)");
  require_finite(p.omega_p > 0.0, who, "omega_p", p.omega_p, "rad/s", "omega_p > 0 (finite)");
  require_finite(p.zeta_p > 0.0, who, "zeta_p", p.zeta_p, "", "zeta_p > 0 (finite)");
  require_finite(p.error_typical > 0.0, who, "error_typical", p.error_typical, "m", "error_typical > 0 (finite)");
  require_finite(p.t_track > 0.0, who, "t_track", p.t_track, "s", "t_track > 0 (finite)");
}

std::pair<double, double> notch_poles_from_lags(double tau_1, double tau_f) {
  require_finite(tau_1 > 0.0, "notch_poles_from_lags", "tau_1", tau_1, "s", "tau_1 > 0 (finite)");
  require_finite(tau_f > 0.0, "notch_poles_from_lags", "tau_f", tau_f, "s", "tau_f > 0 (finite)");
  const double wp = 1.0 / std::sqrt(tau_1 * tau_f);
  return {wp, wp * (tau_1 + tau_f) / 2.0};
}

namespace {

/// Output weights (c_w, c_1, c_2) of u = K (c_w w + c_1 q1 + c_2 q2), see the header.
struct NotchWeights {
  double w, q1, q2;
};
NotchWeights notch_weights(const PrecompensatorParams& p) {
  const double kappa = (p.omega_p / p.omega_n) * (p.omega_p / p.omega_n);
  return {kappa, 1.0 - kappa, kappa * 2.0 * (p.zeta_z * p.omega_n - p.zeta_p * p.omega_p) / p.omega_p};
}

}  // namespace

StateSpaceModel precompensator_model(const PrecompensatorParams& p) {
  validate(p, "precompensator_model");
  const int n = p.notch ? 4 : 2;
  const double K = p.k_i / p.k_p_hat, wp = p.omega_p;
  StateSpaceModel m;
  m.A = Eigen::MatrixXd::Zero(n, n);
  m.B = Eigen::MatrixXd::Zero(n, 1);
  m.C = Eigen::MatrixXd::Zero(1, n);
  m.D = Eigen::MatrixXd::Zero(1, 1);
  m.B(0, 0) = 1.0;            // İ = e
  m.A(1, 0) = 1.0 / p.tau_a;  // τ_a ẇ = I − w
  m.A(1, 1) = -1.0 / p.tau_a;
  m.C(0, 1) = K;
  if (p.notch) {
    const NotchWeights c = notch_weights(p);
    m.A(2, 3) = wp;  // q̇1 = ω_p q2
    m.A(3, 1) = wp;  // q̇2 = ω_p (w − q1) − 2ζ_p ω_p q2
    m.A(3, 2) = -wp;
    m.A(3, 3) = -2.0 * p.zeta_p * wp;
    m.C(0, 1) = K * c.w;
    m.C(0, 2) = K * c.q1;
    m.C(0, 3) = K * c.q2;
  }
  return m;
}

std::complex<double> precompensator_response(const PrecompensatorParams& p, double omega) {
  const std::complex<double> s(0.0, omega);
  std::complex<double> c = p.k_i / p.k_p_hat / (s * (p.tau_a * s + 1.0));
  if (p.notch) {
    const double wz = p.omega_n, wp = p.omega_p;
    c *= (s * s / (wz * wz) + 2.0 * p.zeta_z * s / wz + 1.0) / (s * s / (wp * wp) + 2.0 * p.zeta_p * s / wp + 1.0);
  }
  return c;
}

Precompensator::Precompensator(std::string name, PrecompensatorParams p) : Block(std::move(name)), p_(p), k_(0.0) {
  std::string who = "precompensator block '";
  who.append(this->name()).append("'");
  validate(p_, who);
  k_ = p_.k_i / p_.k_p_hat;

  const double typ = p_.error_typical / p_.k_i;
  declare_state({"integral", "m*s", typ, 0.0});
  declare_state({"lag", "m*s", typ, 0.0});
  if (p_.notch) {
    declare_state({"notch1", "m*s", typ, 0.0});
    declare_state({"notch2", "m*s", typ, 0.0});
  }
  declare_discrete({"hold", "", 0.0});
  declare_input({"r", 1, "m"});
  declare_input({"y", 1, "m"});
  declare_input({"limited", 1, ""});
  if (p_.limit_dir_input) declare_input({"limit_dir", 1, ""});
  if (p_.excess_input) {
    excess_port_ = p_.limit_dir_input ? 4 : 3;
    declare_input({"excess", 1, "V"});
  }
  declare_output({"u", 1, "V"});
  declare_guard({"windup", Direction::Rising});

  declare_parameter({"k_i", p_.k_i, "1/s", "integral gain"});
  declare_parameter({"tau_a", p_.tau_a, "s", "lag time constant"});
  declare_parameter({"k_p_hat", p_.k_p_hat, "m/V", "assumed stage DC gain per volt at the amplifier input"});
  declare_parameter({"omega_n", p_.omega_n, "rad/s", "notch zero (centre) frequency"});
  declare_parameter({"zeta_z", p_.zeta_z, "", "notch zero damping"});
  declare_parameter({"omega_p", p_.omega_p, "rad/s", "notch pole frequency"});
  declare_parameter({"zeta_p", p_.zeta_p, "", "notch pole damping"});
  declare_parameter({"notch", p_.notch ? 1.0 : 0.0, "", "1: notch enabled"});
  declare_parameter({"limit_dir_input", p_.limit_dir_input ? 1.0 : 0.0, "",
                     "1: saturation direction from input limit_dir, 0: from the sign of u"});
  if (p_.excess_input)
    declare_parameter({"t_track", p_.t_track, "s", "tracking anti-windup time constant on input excess"});
}

double Precompensator::command(ConstVec x) const {
  if (!p_.notch) return k_ * x[1];
  const NotchWeights c = notch_weights(p_);
  return k_ * (c.w * x[1] + c.q1 * x[2] + c.q2 * x[3]);
}

double Precompensator::windup_drive(ConstVec x, const Inputs& u) const {
  const double e = u.scalar(0) - u.scalar(1);
  const double dir = p_.limit_dir_input ? u.scalar(3) : command(x);
  return dir * e;
}

void Precompensator::outputs(double, ConstVec x, ConstVec, const Inputs&, MutVec y) const { y[0] = command(x); }

void Precompensator::derivatives(double, ConstVec x, ConstVec d, const Inputs& u, MutVec dx) const {
  const double e = u.scalar(0) - u.scalar(1);
  const double wp = p_.omega_p;
  const double track = excess_port_ >= 0 ? u.scalar(excess_port_) / (k_ * p_.t_track) : 0.0;
  dx[0] = d[0] != 0.0 ? 0.0 : e - track;
  dx[1] = (x[0] - x[1]) / p_.tau_a;
  if (p_.notch) {
    dx[2] = wp * x[3];
    dx[3] = wp * (x[1] - x[2]) - 2.0 * p_.zeta_p * wp * x[3];
  }
}

void Precompensator::guard_values(double, ConstVec x, ConstVec d, const Inputs& u, MutVec g) const {
  if (!(u.scalar(2) > 0.5)) {
    g[0] = -1.0;
    return;
  }
  const double s = windup_drive(x, u);
  g[0] = d[0] != 0.0 ? -s : s;
}

EventEffect Precompensator::on_guard(int, int, double, MutVec, MutVec d, const Inputs&) const {
  d[0] = d[0] != 0.0 ? 0.0 : 1.0;
  return {true, false};
}

EventEffect Precompensator::refresh_modes(double, ConstVec x, MutVec d, const Inputs& u) const {
  const bool hold = d[0] != 0.0;
  bool want = false;
  if (u.scalar(2) > 0.5) {
    const double s = windup_drive(x, u);
    want = hold ? s >= 0.0 : s > 0.0;
  }
  if (want == hold) return {};
  d[0] = want ? 1.0 : 0.0;
  return {true, false};
}

}  // namespace pztsim
