#include "controllers/state_observer.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <unsupported/Eigen/MatrixFunctions>

#include "controllers/linalg.hpp"
#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using cplx = std::complex<double>;

std::string num(double v) { return format_value(v); }

std::string shape(const MatrixXd& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); }

std::string row_text(const MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    if (i > 0) s += ", ";
    s += num(m(i));
  }
  return s + "]";
}

/// Observability of (Ad, C) through O = [C Ad; …; C Adⁿ] (full rank ⇔ observable, Ad
/// being invertible as a matrix exponential), formed in the balanced coordinates of
/// Ad (x = T z, so that SI states of very different sizes are comparable; a column
/// normalisation would instead blow rounding noise up to full rank). Returns the
/// ratio σ_min/σ_max.
double observability_ratio(const MatrixXd& Ad, const MatrixXd& C) {
  const Eigen::Index n = Ad.rows();
  const VectorXd t = balance_diagonal(Ad);
  const MatrixXd Az = t.cwiseInverse().asDiagonal() * Ad * t.asDiagonal();
  MatrixXd row = C * t.asDiagonal();
  MatrixXd O(n * C.rows(), n);
  for (Eigen::Index k = 0; k < n; ++k) {
    row = row * Az;
    O.middleRows(k * C.rows(), C.rows()) = row;
  }
  Eigen::JacobiSVD<MatrixXd> svd(O);
  const VectorXd& sv = svd.singularValues();
  if (!(sv(0) > 0.0)) return 0.0;
  return sv(sv.size() - 1) / sv(0);
}

void require_observable(const MatrixXd& Ad, const MatrixXd& C, double ts, const std::string& who) {
  const double ratio = observability_ratio(Ad, C);
  if (ratio > kObservabilityTolerance) return;
  throw_violation(who, "C", row_text(C),
                  "(Ad, C) observable, Ad = e^{A Ts} with Ts = " + num(ts) +
                      " s: the balanced observability matrix [C Ad; ...; C Ad^n] has sigma_min/sigma_max = " +
                      num(ratio) + " <= " + num(kObservabilityTolerance));
}

}  // namespace

ZohDiscretisation zoh_discretise(const MatrixXd& A, const MatrixXd& B, double ts) {
  const Eigen::Index n = A.rows();
  if (n < 1 || A.cols() != n)
    throw std::invalid_argument("zoh_discretise: A is " + shape(A) + ", expected square and non-empty");
  if (B.rows() != n || B.cols() < 1)
    throw std::invalid_argument("zoh_discretise: B is " + shape(B) + ", expected " + std::to_string(n) + "xm, m >= 1");
  if (!A.allFinite() || !B.allFinite()) throw std::invalid_argument("zoh_discretise: A or B has non-finite entries");
  if (!(ts > 0.0) || !std::isfinite(ts))
    throw_violation<std::invalid_argument>("zoh_discretise", "ts", ts, "s", "ts > 0 (finite)");
  const Eigen::Index m = B.cols();
  MatrixXd G = MatrixXd::Zero(n + m, n + m);
  G.topLeftCorner(n, n) = A * ts;
  G.topRightCorner(n, m) = B * ts;
  // exp(G) = T exp(T⁻¹ G T) T⁻¹ with T diagonal (powers of two: exact).
  const VectorXd t = balance_diagonal(G);
  const MatrixXd Gz = t.cwiseInverse().asDiagonal() * G * t.asDiagonal();
  const MatrixXd Ez = Gz.exp();
  const MatrixXd E = t.asDiagonal() * Ez * t.cwiseInverse().asDiagonal();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

std::vector<cplx> observer_discrete_poles(int n, double ts, const StateObserverOptions& opt, const std::string& who) {
  require_finite(ts > 0.0, who, "ts", ts, "s", "ts > 0 (finite)");
  std::vector<cplx> s;
  if (!opt.poles.empty()) {
    if (static_cast<int>(opt.poles.size()) != n)
      throw_violation(who, "poles", std::to_string(opt.poles.size()) + " poles",
                      "one pole per state (n = " + std::to_string(n) + ")");
    for (std::size_t i = 0; i < opt.poles.size(); ++i) {
      const cplx p = opt.poles[i];
      if (!(std::isfinite(p.real()) && std::isfinite(p.imag()) && p.real() < 0.0))
        throw_violation(who, "poles[" + std::to_string(i) + "]", num(p.real()) + " + " + num(p.imag()) + "i rad/s",
                        "Re < 0 (finite)");
    }
    // Closed under conjugation: match every pole with a distinct conjugate partner.
    std::vector<bool> used(opt.poles.size(), false);
    for (std::size_t i = 0; i < opt.poles.size(); ++i) {
      if (used[i]) continue;
      const cplx p = opt.poles[i];
      const double tol = 1e-12 * std::abs(p);
      if (std::abs(p.imag()) <= tol) {
        used[i] = true;
        continue;
      }
      bool found = false;
      for (std::size_t j = i + 1; j < opt.poles.size() && !found; ++j)
        if (!used[j] && std::abs(opt.poles[j] - std::conj(p)) <= tol) used[j] = found = true;
      if (!found)
        throw_violation(who, "poles[" + std::to_string(i) + "]", num(p.real()) + " + " + num(p.imag()) + "i rad/s",
                        "the pole set closed under complex conjugation");
      used[i] = true;
    }
    s = opt.poles;
  } else {
    require_finite(opt.omega_o > 0.0, who, "omega_o", opt.omega_o, "rad/s", "omega_o > 0 (finite)");
    require_finite(opt.zeta_o > 0.0, who, "zeta_o", opt.zeta_o, "", "zeta_o > 0 (finite)");
    const double w = opt.omega_o, z = opt.zeta_o;
    if (n == 1) {
      s = {cplx(-w, 0.0)};
    } else if (n == 2) {
      if (z < 1.0) {
        const double wd = w * std::sqrt(1.0 - z * z);
        s = {cplx(-z * w, wd), cplx(-z * w, -wd)};
      } else {
        const double far = -w * (z + std::sqrt(z * z - 1.0));  // no cancellation
        s = {cplx(w * w / far, 0.0), cplx(far, 0.0)};          // s1 s2 = ω²
      }
    } else {
      throw_violation(who, "poles", "(none)",
                      "explicit poles for a model of order n = " + std::to_string(n) +
                          " (omega_o, zeta_o define the poles for n <= 2 only)");
    }
  }
  std::vector<cplx> zs;
  zs.reserve(s.size());
  for (const cplx& si : s) zs.push_back(std::exp(si * ts));
  return zs;
}

MatrixXd current_estimator_gain(const MatrixXd& Ad, const MatrixXd& C, const std::vector<cplx>& z,
                                const std::string& who) {
  const Eigen::Index n = Ad.rows();
  if (n < 1 || Ad.cols() != n || C.rows() != 1 || C.cols() != n || static_cast<Eigen::Index>(z.size()) != n)
    throw std::invalid_argument("current_estimator_gain: Ad is " + shape(Ad) + ", C is " + shape(C) + ", " +
                                std::to_string(z.size()) + " poles; expected n x n, 1 x n and n poles");
  const double ratio = observability_ratio(Ad, C);
  if (!(ratio > kObservabilityTolerance))
    throw_violation(who, "C", row_text(C),
                    "(Ad, C) observable: the balanced observability matrix [C Ad; ...; C Ad^n] has "
                    "sigma_min/sigma_max = " +
                        num(ratio) + " <= " + num(kObservabilityTolerance));

  // φ(z) = Π (z − z_i) = zⁿ + c_1 zⁿ⁻¹ + … + c_n, real for a conjugate-closed set.
  std::vector<cplx> coef{cplx(1.0, 0.0)};
  for (const cplx& zi : z) {
    std::vector<cplx> next(coef.size() + 1, cplx(0.0, 0.0));
    for (std::size_t k = 0; k < coef.size(); ++k) {
      next[k] += coef[k];
      next[k + 1] -= coef[k] * zi;
    }
    coef = std::move(next);
  }

  // Work in balanced coordinates x = T x_z (exact power-of-two scaling).
  const VectorXd t = balance_diagonal(Ad);
  const MatrixXd Az = t.cwiseInverse().asDiagonal() * Ad * t.asDiagonal();
  const MatrixXd Cz = C * t.asDiagonal();
  MatrixXd O(n, n);
  MatrixXd row = Cz;
  for (Eigen::Index k = 0; k < n; ++k) {
    row = row * Az;
    O.row(k) = row;
  }
  const MatrixXd I = MatrixXd::Identity(n, n);
  MatrixXd phi = I;
  for (std::size_t k = 1; k < coef.size(); ++k) phi = (phi * Az + coef[k].real() * I).eval();
  VectorXd en = VectorXd::Zero(n);
  en(n - 1) = 1.0;
  const VectorXd w = O.fullPivLu().solve(en);
  const VectorXd Mz = phi * w;
  return t.asDiagonal() * Mz;
}

StateObserverDesign design_state_observer(const StateSpaceModel& model, double ts, const StateObserverOptions& opt,
                                          const std::string& who) {
  require_finite(ts > 0.0, who, "ts", ts, "s", "ts > 0 (finite)");
  const Eigen::Index n = model.A.rows();
  if (n < 1 || model.A.cols() != n) throw_violation(who, "A", shape(model.A), "A is n x n with n >= 1");
  if (model.B.rows() != n || model.B.cols() != 1)
    throw_violation(who, "B", shape(model.B), "B is n x 1 (n = " + std::to_string(n) + ")");
  if (model.C.rows() != 1 || model.C.cols() != n)
    throw_violation(who, "C", shape(model.C), "C is 1 x n (n = " + std::to_string(n) + ")");
  if (model.D.size() != 0 && !(model.D.rows() == 1 && model.D.cols() == 1 && model.D(0, 0) == 0.0))
    throw_violation(who, "D", model.D.size() == 1 ? num(model.D(0, 0)) : shape(model.D), "D = 0 (1x1) or empty");
  if (!model.A.allFinite()) throw_violation(who, "A", "(non-finite entries)", "all entries finite");
  if (!model.B.allFinite()) throw_violation(who, "B", "(non-finite entries)", "all entries finite");
  if (!model.C.allFinite()) throw_violation(who, "C", "(non-finite entries)", "all entries finite");
  const bool kalman = opt.design == ObserverDesign::Kalman;
  if (kalman) {
    require_finite(opt.q >= 0.0, who, "q", opt.q, "m^2", "q >= 0 (finite)");
    require_finite(opt.r > 0.0, who, "r", opt.r, "m^2", "r > 0 (finite)");
  }

  StateObserverDesign d;
  d.ts = ts;
  d.options = opt;
  const ZohDiscretisation zoh = zoh_discretise(model.A, model.B, ts);
  if (!zoh.Ad.allFinite() || !zoh.Bd.allFinite()) throw_violation(who, "ts", num(ts) + " s", "e^{A Ts} finite");
  d.Ad = zoh.Ad;
  d.Bd = zoh.Bd;
  d.C = model.C;
  require_observable(d.Ad, d.C, ts, who);
  const MatrixXd I = MatrixXd::Identity(n, n);

  if (kalman) {
    d.Qd = opt.q * (d.Bd * d.Bd.transpose());
    const MatrixXd R = MatrixXd::Constant(1, 1, opt.r);
    try {
      const DareSolution sol = solve_filter_dare(d.Ad, d.C, d.Qd, R);
      d.P = sol.X;
      d.dare_residual = sol.residual_rel;
    } catch (const NumericalError& e) {
      throw_violation(who, "q", num(opt.q) + " m^2 (r = " + num(opt.r) + " m^2)",
                      std::string("a stabilising solution of the filter Riccati equation exists (") + e.what() + ")");
    }
    const double s = (d.C * d.P * d.C.transpose())(0, 0) + opt.r;
    d.M = d.P * d.C.transpose() / s;
    d.P_post = (I - d.M * d.C) * d.P;
    d.P_post = 0.5 * (d.P_post + d.P_post.transpose()).eval();
  } else {
    const std::vector<cplx> z = observer_discrete_poles(static_cast<int>(n), ts, opt, who);
    d.M = current_estimator_gain(d.Ad, d.C, z, who);
  }
  d.Phi = (I - d.M * d.C) * d.Ad;
  if (!d.M.allFinite()) throw_violation(who, "M", "(non-finite entries)", "a finite observer gain");
  const double rad = spectral_radius(d.Phi);
  if (!(rad < 1.0))
    throw_violation(who, kalman ? "q" : "poles", kalman ? num(opt.q) + " m^2" : "(see omega_o, zeta_o, poles)",
                    "error dynamics (I - M C) Ad Schur stable (spectral radius " + num(rad) + " >= 1)");
  return d;
}

namespace {

std::string block_who(const std::string& name) {
  std::string who = "state observer block '";
  who.append(name).append("'");
  return who;
}

}  // namespace

StateObserver::StateObserver(const std::string& name, const StateSpaceModel& model, double ts,
                             const StateObserverOptions& options)
    : StateObserver(name, design_state_observer(model, ts, options, block_who(name))) {}

StateObserver::StateObserver(std::string name, StateObserverDesign design)
    : Block(std::move(name)), des_(std::move(design)), n_(static_cast<int>(des_.Ad.rows())) {
  const std::string who = block_who(this->name());
  require_finite(des_.ts > 0.0, who, "ts", des_.ts, "s", "ts > 0 (finite)");
  const Eigen::Index n = des_.Ad.rows();
  if (n < 1 || des_.Ad.cols() != n) throw_violation(who, "Ad", shape(des_.Ad), "Ad is n x n with n >= 1");
  if (des_.Bd.rows() != n || des_.Bd.cols() != 1)
    throw_violation(who, "Bd", shape(des_.Bd), "Bd is n x 1 (n = " + std::to_string(n) + ")");
  if (des_.C.rows() != 1 || des_.C.cols() != n)
    throw_violation(who, "C", shape(des_.C), "C is 1 x n (n = " + std::to_string(n) + ")");
  if (des_.M.rows() != n || des_.M.cols() != 1)
    throw_violation(who, "M", shape(des_.M), "M is n x 1 (n = " + std::to_string(n) + ")");
  for (const auto& [key, m] :
       {std::pair<const char*, const MatrixXd*>{"Ad", &des_.Ad}, {"Bd", &des_.Bd}, {"C", &des_.C}, {"M", &des_.M}})
    if (!m->allFinite()) throw_violation(who, key, "(non-finite entries)", "all entries finite");
  const double ts = des_.ts;
  const StateObserverOptions& opt = des_.options;

  declare_sample_period(ts);
  declare_input({"y", 1, "m"});
  declare_input({"u", 1, "m"});
  declare_output({"x", n_, ""});
  declare_output({"y_hat", 1, "m"});
  for (int i = 0; i < n_; ++i) declare_discrete({"x_hat_" + std::to_string(i + 1), "", 0.0});
  declare_discrete({"u_prev", "m", 0.0});

  declare_parameter({"ts", ts, "s", "sample period"});
  const bool kalman = opt.design == ObserverDesign::Kalman;
  declare_parameter({"design", kalman ? 0.0 : 1.0, "", "0: steady-state Kalman, 1: Luenberger (pole placement)"});
  if (kalman) {
    declare_parameter({"q", opt.q, "m^2", "variance of the held input disturbance, Qd = q Bd Bd^T"});
    declare_parameter({"r", opt.r, "m^2", "measurement noise variance"});
  } else if (opt.poles.empty()) {
    declare_parameter({"omega_o", opt.omega_o, "rad/s", "observer natural frequency"});
    declare_parameter({"zeta_o", opt.zeta_o, "", "observer damping"});
  }
  for (int i = 0; i < n_; ++i)
    declare_parameter(
        {"M_" + std::to_string(i + 1), des_.M(i, 0), "", "current-estimator gain, entry " + std::to_string(i + 1)});
}

void StateObserver::outputs(double, ConstVec, ConstVec d, const Inputs&, MutVec y) const {
  double yh = 0.0;
  for (int i = 0; i < n_; ++i) {
    y[i] = d[i];
    yh += des_.C(0, i) * d[i];
  }
  y[n_] = yh;
}

EventEffect StateObserver::on_tick(std::int64_t, double, MutVec, MutVec d, const Inputs& u) const {
  const auto n = static_cast<std::size_t>(n_);
  std::vector<double> xbar(n, 0.0);
  const double u_prev =
      des_.options.input_timing == StateObserverOptions::InputTiming::AppliedBeforeTick ? u.scalar(1) : d[n];
  double ybar = 0.0;
  for (int i = 0; i < n_; ++i) {
    double v = des_.Bd(i, 0) * u_prev;
    for (int j = 0; j < n_; ++j) v += des_.Ad(i, j) * d[j];
    xbar[static_cast<std::size_t>(i)] = v;
  }
  for (int i = 0; i < n_; ++i) ybar += des_.C(0, i) * xbar[static_cast<std::size_t>(i)];
  const double innovation = u.scalar(0) - ybar;
  bool changed = false;
  for (int i = 0; i < n_; ++i) {
    const double v = xbar[static_cast<std::size_t>(i)] + des_.M(i, 0) * innovation;
    changed = changed || v != d[i];
    d[i] = v;
  }
  d[n] = u.scalar(1);
  return {changed, false};
}

}  // namespace pztsim
