#include "controllers/model_fit.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {

SecondOrderFit fit_second_order(const std::vector<double>& omega, const std::vector<std::complex<double>>& g,
                                double g0) {
  using cd = std::complex<double>;
  if (omega.size() != g.size() || omega.size() < 2)
    throw DesignError("fit_second_order: needs at least 2 frequency points (and as many responses), got " +
                      std::to_string(omega.size()) + " and " + std::to_string(g.size()));
  if (!std::isfinite(g0) || g0 == 0.0)
    throw_violation<DesignError>("fit_second_order", "g0", g0, "", "g0 != 0 (finite; the DC gain G0)");
  const std::size_t n = omega.size();
  for (std::size_t k = 0; k < n; ++k)
    if (!(omega[k] > 0) || !std::isfinite(omega[k]) || !std::isfinite(g[k].real()) || !std::isfinite(g[k].imag()) ||
        g[k] == cd(0.0))
      throw DesignError("fit_second_order: point " + std::to_string(k) + " (omega = " + format_value(omega[k]) +
                        " rad/s) is not a finite, non-zero response at omega > 0");
  SecondOrderFit fit;
  fit.dc_gain = g0;
  std::vector<double> w(n);
  for (std::size_t k = 0; k < n; ++k) w[k] = 1.0 / std::abs(g[k] * omega[k] * omega[k]);
  double c0 = 0, c1 = 0;
  for (int it = 1; it <= 20; ++it) {  // Sanathanan–Koerner: a start for the minimisation below
    // Rows: real and imaginary parts of w_k [ (G_k − G0)  s_k G_k ] [c0; c1] = −w_k s_k² G_k.
    Eigen::MatrixXd M(2 * n, 2);
    Eigen::VectorXd rhs(2 * n);
    for (std::size_t k = 0; k < n; ++k) {
      const cd s(0.0, omega[k]);
      const cd col0 = (g[k] - g0) * w[k], col1 = s * g[k] * w[k], r = -s * s * g[k] * w[k];
      M(2 * k, 0) = col0.real();
      M(2 * k + 1, 0) = col0.imag();
      M(2 * k, 1) = col1.real();
      M(2 * k + 1, 1) = col1.imag();
      rhs(2 * k) = r.real();
      rhs(2 * k + 1) = r.imag();
    }
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(M);
    if (qr.rank() < 2) throw DesignError("fit_second_order: the least-squares problem is singular");
    const Eigen::Vector2d c = qr.solve(rhs);
    const double change = std::abs(c(0) - c0) / std::abs(c(0)) + std::abs(c(1) - c1) / std::abs(c(1));
    c0 = c(0);
    c1 = c(1);
    fit.iterations = it;
    for (std::size_t k = 0; k < n; ++k) {
      const cd s(0.0, omega[k]);
      w[k] = 1.0 / std::abs(g[k] * (s * s + c1 * s + c0));
    }
    if (change < 1e-12) break;
  }
  if (!(c0 > 0) || !(c1 > 0))
    throw DesignError("fit_second_order: the fitted model s^2 + " + format_value(c1) + " s + " + format_value(c0) +
                      " is not stable (needs both coefficients > 0)");
  // Levenberg–Marquardt on the relative output error r_k = 1 − M(s_k)/G_k in the
  // parameters p = (ln c0, ln c1) (which keeps both positive), from the SK point.
  const auto residuals = [&](double q0, double q1, Eigen::VectorXd& r, Eigen::MatrixXd* J) {
    r.resize(static_cast<Eigen::Index>(2 * n));
    if (J) J->resize(static_cast<Eigen::Index>(2 * n), 2);
    for (std::size_t k = 0; k < n; ++k) {
      const cd s(0.0, omega[k]);
      const cd D = s * s + q1 * s + q0;
      const cd m = q0 * g0 / D;
      const cd rk = 1.0 - m / g[k];
      const auto i = static_cast<Eigen::Index>(2 * k);
      r(i) = rk.real();
      r(i + 1) = rk.imag();
      if (J) {
        const cd d0 = -q0 * g0 * (s * s + q1 * s) / (D * D) / g[k];  // ∂r/∂ln c0
        const cd d1 = q1 * q0 * g0 * s / (D * D) / g[k];             // ∂r/∂ln c1
        (*J)(i, 0) = d0.real();
        (*J)(i + 1, 0) = d0.imag();
        (*J)(i, 1) = d1.real();
        (*J)(i + 1, 1) = d1.imag();
      }
    }
  };
  Eigen::VectorXd r, r_try;
  Eigen::MatrixXd J;
  residuals(c0, c1, r, &J);
  double cost = r.squaredNorm(), lambda = 1e-3;
  for (int it = 0; it < 200; ++it) {
    const Eigen::Matrix2d H = J.transpose() * J;
    const Eigen::Vector2d grad = J.transpose() * r;
    Eigen::Matrix2d A = H;
    A.diagonal() *= 1.0 + lambda;
    const Eigen::Vector2d step = A.ldlt().solve(-grad);
    const double t0 = c0 * std::exp(step(0)), t1 = c1 * std::exp(step(1));
    residuals(t0, t1, r_try, nullptr);
    const double c_try = r_try.squaredNorm();
    if (c_try < cost) {
      c0 = t0;
      c1 = t1;
      const double gain = cost - c_try;
      cost = c_try;
      residuals(c0, c1, r, &J);
      lambda = std::max(lambda / 3.0, 1e-12);
      ++fit.iterations;
      if (gain <= 1e-15 * cost && step.norm() < 1e-12) break;
    } else {
      lambda *= 4.0;
      if (lambda > 1e12) break;
    }
    if (step.norm() < 1e-13) break;
  }
  fit.a1 = -c0;
  fit.a2 = -c1;
  fit.b_tilde = c0 * g0;
  for (std::size_t k = 0; k < n; ++k) {
    const cd s(0.0, omega[k]);
    const cd m = fit.b_tilde / (s * s + c1 * s + c0);
    fit.max_rel_error = std::max(fit.max_rel_error, std::abs(m - g[k]) / std::abs(g[k]));
  }
  return fit;
}

}  // namespace pztsim
