#include "models/prandtl_ishlinskii_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/checks.hpp"
#include "core/error.hpp"

namespace pztsim {

namespace {

constexpr const char* kWho = "fit_prandtl_ishlinskii";

/// dh/dV of Bouc-Wen on a move of sign s (= sgn ΔV).
double bw_slope(const BoucWenParams& p, double h, double s) {
  const double a = std::abs(h);
  return p.alpha * p.d - p.beta * s * std::pow(a, p.n - 1.0) * h - p.gamma * std::pow(a, p.n);
}

/// n = 1, V rising by dv ≥ 0 from h: dh/dV = α d − (β ± γ) h, linear in h on each sign of h;
/// each piece is h = a/k + (h0 − a/k) e^(−k ΔV) (h0 + a ΔV for k = 0), and from h < 0 the
/// solution reaches 0 after ΔV* = ln(1 − h0 k/a)/k (−h0/a for k = 0).
double bw_rise_n1(const BoucWenParams& p, double h, double dv) {
  const double a = p.alpha * p.d;
  const auto piece = [a](double h0, double k, double du) {
    return k == 0.0 ? h0 + a * du : h0 * std::exp(-k * du) - (a / k) * std::expm1(-k * du);
  };
  if (h < 0.0) {
    const double k = p.beta - p.gamma;
    const double to_zero = k == 0.0 ? -h / a : std::log1p(-h * k / a) / k;
    if (dv <= to_zero) return piece(h, k, dv);
    dv -= to_zero;
    h = 0.0;
  }
  return piece(h, p.beta + p.gamma, dv);
}

/// h after a monotone move of V from v0 to v1 (falling is rising mirrored: h → −h).
double bw_move(const BoucWenParams& p, double h, double v0, double v1) {
  if (v1 == v0) return h;
  if (p.n == 1.0) return v1 > v0 ? bw_rise_n1(p, h, v1 - v0) : -bw_rise_n1(p, -h, v0 - v1);
  const double s = v1 > v0 ? 1.0 : -1.0;
  const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(v1 - v0) / 0.01)));
  const double dv = (v1 - v0) / steps;
  for (int k = 0; k < steps; ++k) {
    const double k1 = bw_slope(p, h, s), k2 = bw_slope(p, h + 0.5 * dv * k1, s);
    const double k3 = bw_slope(p, h + 0.5 * dv * k2, s), k4 = bw_slope(p, h + dv * k3, s);
    h += dv / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return h;
}

}  // namespace

void validate(const PrandtlIshlinskiiFitOptions& o, const std::string& who) {
  require(o.operators >= 1, who, "operators", o.operators, "", "operators >= 1");
  require_finite(true, who, "v_min", o.v_min, "V", "v_min finite");
  require_finite(o.v_max > o.v_min, who, "v_max", o.v_max, "V",
                 "v_max > v_min = " + value_text(o.v_min, "V") + " (finite)");
  require_finite(o.decay > 0.0 && o.decay < 1.0, who, "decay", o.decay, "", "0 < decay < 1");
  require(o.minor_turns >= 0, who, "minor_turns", o.minor_turns, "", "minor_turns >= 0");
  const double half = 0.5 * (o.v_max - o.v_min);
  require_finite(o.dv > 0.0 && o.dv <= half, who, "dv", o.dv, "V",
                 "0 < dv <= (v_max - v_min)/2 = " + value_text(half, "V") + " (finite)");
}

std::vector<double> conditioning_signal(const PrandtlIshlinskiiFitOptions& o, std::size_t* first_fitted) {
  validate(o, kWho);
  const double c = 0.5 * (o.v_min + o.v_max), half = 0.5 * (o.v_max - o.v_min);
  std::vector<double> turns{o.v_max, o.v_min, o.v_max, o.v_min};
  double amplitude = half;
  for (int k = 1; k <= o.minor_turns; ++k) {
    amplitude *= o.decay;
    turns.push_back(k % 2 == 1 ? c + amplitude : c - amplitude);
  }
  std::vector<double> v{c};
  for (std::size_t i = 0; i < turns.size(); ++i) {
    const double a = v.back(), b = turns[i];
    const int n = std::max(1, static_cast<int>(std::ceil(std::abs(b - a) / o.dv)));
    for (int k = 1; k <= n; ++k) v.push_back(k == n ? b : a + (b - a) * k / n);
    if (i == 1 && first_fitted != nullptr) *first_fitted = v.size() - 1;
  }
  return v;
}

std::vector<double> bouc_wen_stroke(const BoucWenParams& p, std::span<const double> v, double h0) {
  std::vector<double> x(v.size());
  double h = h0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (k > 0) h = bw_move(p, h, v[k - 1], v[k]);
    x[k] = p.d * v[k] - h;
  }
  return x;
}

PrandtlIshlinskiiFit fit_prandtl_ishlinskii(const BoucWenParams& bw, const PrandtlIshlinskiiFitOptions& o) {
  validate_bouc_wen(bw, kWho);
  PrandtlIshlinskiiFit fit;
  fit.d = bw.d;
  fit.v = conditioning_signal(o, &fit.first_fitted);
  const auto m = static_cast<std::size_t>(o.operators);
  const double c = 0.5 * (o.v_min + o.v_max), half = 0.5 * (o.v_max - o.v_min);

  PrandtlIshlinskiiOperator shape;
  shape.w0 = 1.0;
  for (std::size_t i = 0; i < m; ++i) shape.r.push_back((static_cast<double>(i) + 0.5) * half / o.operators);
  shape.w.assign(m, 0.0);

  // The play outputs along the whole signal (from z = c), the rows from first_fitted on.
  const std::size_t rows = fit.v.size() - fit.first_fitted;
  Eigen::MatrixXd A(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(m + 1));
  Eigen::VectorXd b(static_cast<Eigen::Index>(rows));
  const std::vector<double> x_bw = bouc_wen_stroke(bw, fit.v);
  std::vector<double> z(m, c);
  for (std::size_t k = 0; k < fit.v.size(); ++k) {
    for (std::size_t i = 0; i < m; ++i) z[i] = play_update(fit.v[k], shape.r[i], z[i]);
    if (k < fit.first_fitted) continue;
    const auto row = static_cast<Eigen::Index>(k - fit.first_fitted);
    A(row, 0) = fit.v[k];
    for (std::size_t i = 0; i < m; ++i) A(row, static_cast<Eigen::Index>(i + 1)) = z[i];
    b(row) = x_bw[k] / bw.d;
  }
  const Eigen::VectorXd w = nonnegative_least_squares(A, b);
  if (!(w(0) > 0.0))
    throw NumericalError(std::string(kWho) + ": the fitted linear weight w0 = " + format_value(w(0)) +
                         " is not > 0 (the operator would not be invertible)");
  fit.op = shape;
  fit.op.w0 = w(0);
  for (std::size_t i = 0; i < m; ++i) fit.op.w[i] = w(static_cast<Eigen::Index>(i + 1));

  const Eigen::VectorXd residual = bw.d * (A * w - b);
  fit.rms_error = std::sqrt(residual.squaredNorm() / static_cast<double>(rows));
  fit.max_error = residual.cwiseAbs().maxCoeff();
  return fit;
}

PrandtlIshlinskiiParams prandtl_ishlinskii_params(const PrandtlIshlinskiiFit& fit) {
  PrandtlIshlinskiiParams p;
  p.d = fit.d;
  p.op = fit.op;
  return p;
}

PrandtlIshlinskiiOperator default_prandtl_ishlinskii_operator() {
  static const PrandtlIshlinskiiOperator op = fit_prandtl_ishlinskii(BoucWenParams{}).op;
  return op;
}

Eigen::VectorXd nonnegative_least_squares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  if (A.rows() != b.size() || A.cols() == 0)
    throw NumericalError("nonnegative_least_squares: A is " + std::to_string(A.rows()) + "x" +
                         std::to_string(A.cols()) + " and b has " + std::to_string(b.size()) + " rows");
  const Eigen::Index n = A.cols();
  const double a_norm = A.cwiseAbs().colwise().sum().maxCoeff();
  const double b_norm = b.cwiseAbs().maxCoeff();
  const double tol = 10.0 * std::numeric_limits<double>::epsilon() * static_cast<double>(std::max(A.rows(), n)) *
                     a_norm * std::max(b_norm, std::numeric_limits<double>::min());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<bool> passive(static_cast<std::size_t>(n), false), excluded(static_cast<std::size_t>(n), false);
  const long max_solves = 30 * static_cast<long>(n) + 30;
  long solves = 0;

  // Least squares on the passive columns; zeros elsewhere.
  const auto passive_solution = [&]() {
    std::vector<Eigen::Index> idx;
    for (Eigen::Index j = 0; j < n; ++j)
      if (passive[static_cast<std::size_t>(j)]) idx.push_back(j);
    Eigen::MatrixXd Ap(A.rows(), static_cast<Eigen::Index>(idx.size()));
    for (std::size_t c = 0; c < idx.size(); ++c) Ap.col(static_cast<Eigen::Index>(c)) = A.col(idx[c]);
    const Eigen::VectorXd sp = Ap.colPivHouseholderQr().solve(b);
    Eigen::VectorXd s = Eigen::VectorXd::Zero(n);
    for (std::size_t c = 0; c < idx.size(); ++c) s(idx[c]) = sp(static_cast<Eigen::Index>(c));
    if (++solves > max_solves)
      throw NumericalError("nonnegative_least_squares: no convergence after " + std::to_string(max_solves) +
                           " passive least-squares solves");
    return s;
  };

  Eigen::VectorXd grad = A.transpose() * (b - A * x);
  for (;;) {
    // The active index with the largest gradient, if it exceeds the tolerance.
    Eigen::Index entering = -1;
    double best = tol;
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto u = static_cast<std::size_t>(j);
      if (!passive[u] && !excluded[u] && grad(j) > best) {
        best = grad(j);
        entering = j;
      }
    }
    if (entering < 0) break;
    passive[static_cast<std::size_t>(entering)] = true;
    bool added = true;
    for (bool first = true;; first = false) {
      const Eigen::VectorXd s = passive_solution();
      bool feasible = true;
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<std::size_t>(j)] && !(s(j) > 0.0)) feasible = false;
      if (feasible) {
        x = s;
        break;
      }
      // The entering index itself non-positive at once: its gradient was rounding
      // noise. Keep it out until x changes (a guard against cycling that exact
      // arithmetic never needs).
      if (first && !(s(entering) > 0.0)) {
        passive[static_cast<std::size_t>(entering)] = false;
        excluded[static_cast<std::size_t>(entering)] = true;
        added = false;
        break;
      }
      // Step from x towards s until the first passive component reaches 0; that one
      // (and any other that reached 0) leaves the passive set.
      double alpha = 1.0;
      Eigen::Index leaving = -1;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (!passive[static_cast<std::size_t>(j)] || s(j) > 0.0) continue;
        const double a = x(j) / (x(j) - s(j));
        if (leaving < 0 || a < alpha) {
          alpha = a;
          leaving = j;
        }
      }
      x += alpha * (s - x);
      x(leaving) = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        const auto u = static_cast<std::size_t>(j);
        if (passive[u] && x(j) <= 0.0) {
          x(j) = 0.0;
          passive[u] = false;
        }
      }
    }
    if (added) std::fill(excluded.begin(), excluded.end(), false);
    grad = A.transpose() * (b - A * x);
  }
  return x;
}

}  // namespace pztsim
