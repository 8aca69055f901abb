#include "controllers/nsc_closed_form.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "controllers/nsc_design.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim::nsc::closed_form {
namespace {

std::string num(double v) { return format_value(v, 6); }

}  // namespace

double sector_mid(double rho) { return (2.0 + rho) / (2.0 * (1.0 + rho)); }
double sector_halfwidth(double rho) { return rho / (2.0 * (1.0 + rho)); }
double sector_ratio(double rho) { return rho / (2.0 + rho); }

double q1(double omega, double a1, double b) {
  const double w2 = omega * omega;
  return (w2 * w2 - a1 * a1) / (b * b);
}

double q2(double omega, double zeta, double a1, double a2, double b) {
  const double w2 = omega * omega;
  return (4.0 * zeta * zeta * w2 - 2.0 * w2 - 2.0 * a1 - a2 * a2) / (b * b);
}

double eq40_zeta_squared_bound(double omega, double a1, double a2) {
  return (2.0 * a1 + a2 * a2) / (4.0 * omega * omega) + 0.5;
}

Eigen::Matrix2d P(const Companion& m, double q1_, double q2_, double rho, double r) {
  // 1 − κ₀² = 4(1+ρ)/(2+ρ)², written without cancellation for large ρ.
  const double one_minus_k0_sq = 4.0 * (1.0 + rho) / ((2.0 + rho) * (2.0 + rho));
  const double beta = m.b * m.b * one_minus_k0_sq / r;
  // (1,1) entry of (21): β p2² − 2 a1 p2 − q1 = 0 (see the header for the derivation);
  // for q1 of (37) the discriminant is (1−κ₀²)ω⁴ + κ₀²a1², the corrected (43).
  const double p2 = (m.a1 + std::sqrt(m.a1 * m.a1 + beta * q1_)) / beta;
  // (2,2) entry: β p3² − 2 a2 p3 − (2 p2 + q2) = 0, (44).
  const double p3 = (m.a2 + std::sqrt(m.a2 * m.a2 + beta * (2.0 * p2 + q2_))) / beta;
  // (1,2) entry, (42).
  const double p1 = beta * p2 * p3 - m.a2 * p2 - m.a1 * p3;
  Eigen::Matrix2d out;
  out << p1, p2, p2, p3;
  return out;
}

Eigen::Matrix2d P_omega_zeta(const Companion& m, double omega, double zeta, double rho, double r) {
  return P(m, r * q1(omega, m.a1, m.b), r * q2(omega, zeta, m.a1, m.a2, m.b), rho, r);
}

Eigen::RowVector2d K(const Companion& m, const Eigen::Matrix2d& P_, double rho, double r) {
  const double s = -m.b / (sector_mid(rho) * r);
  return Eigen::RowVector2d(s * P_(0, 1), s * P_(1, 1));
}

double mu_squared(const Companion& m, const Eigen::Matrix2d& P_, double rho, double r) {
  const double one_minus_k0 = 2.0 / (2.0 + rho);  // 1 − κ₀
  return r * r / (one_minus_k0 * one_minus_k0 * m.b * m.b * P_(1, 1));
}

double eq48_mu0_squared(double omega, double zeta, double a2) { return 1.0 / (a2 + 2.0 * zeta * omega); }

double eq49_lhs(const Companion& m, double omega, double zeta, double y_r) {
  return y_r * y_r * (2.0 * zeta * omega * omega * omega - m.a1 * m.a2) - m.b * m.b / (m.a2 + 2.0 * zeta * omega);
}

double eq50_residual(const Companion& m, double omega, double zeta, double y_r, double rho) {
  const Eigen::Matrix2d Pr = P_omega_zeta(m, omega, zeta, rho);
  return (rho + 2.0) / (2.0 * std::abs(m.b) * std::sqrt(Pr(0, 0) * Pr(1, 1))) - std::abs(y_r);
}

double eq50_rho_N(const Companion& m, double omega, double zeta, double y_r) {
  const auto h = [&](double rho) { return eq50_residual(m, omega, zeta, y_r, rho); };
  if (!(h(0.0) < 0.0)) {
    throw DesignError("eq50_rho_N: (49) does not hold (y_r = " + num(y_r) +
                      " m, x(0) inside X_0), so (50) has no root rho > 0");
  }
  double lo = 0.0;
  double hi = 0.125;
  while (!(h(hi) >= 0.0)) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e15) throw NumericalError("eq50_rho_N: no bracket for (50) below rho = 1e15");
  }
  return find_root_bracketed(h, lo, hi);
}

}  // namespace pztsim::nsc::closed_form
