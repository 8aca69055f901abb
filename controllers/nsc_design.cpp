#include "controllers/nsc_design.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "controllers/care.hpp"
#include "controllers/nsc_closed_form.hpp"
#include "core/checks.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace pztsim::nsc {
namespace {

using Eigen::MatrixXd;
using Eigen::RowVectorXd;
using Eigen::VectorXd;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double v) { return format_value(v, 6); }

std::string num_full(double v) { return format_value(v, 17); }

struct CompanionData {
  double a1, a2, b_tilde;
};

/// The model is the 2nd-order companion form of companion_model() (exactly).
std::optional<CompanionData> as_companion(const DesignModel& m) {
  if (m.A.rows() != 2) return std::nullopt;
  if (m.A(0, 0) != 0.0 || m.A(0, 1) != 1.0 || m.B(0) != 0.0 || m.C(0) != 1.0 || m.C(1) != 0.0) {
    return std::nullopt;
  }
  return CompanionData{m.A(1, 0), m.A(1, 1), m.B(1)};
}

void validate_model(const DesignModel& m) {
  const Eigen::Index n = m.A.rows();
  if (n < 1 || m.A.cols() != n || m.B.size() != n || m.C.size() != n) {
    throw DesignError("design model has inconsistent sizes: A " + std::to_string(m.A.rows()) + "x" +
                          std::to_string(m.A.cols()) + ", B " + std::to_string(m.B.size()) + ", C " +
                          std::to_string(m.C.size()),
                      "design_model");
  }
  if (!m.A.allFinite() || !m.B.allFinite() || !m.C.allFinite()) {
    throw DesignError("design model has non-finite entries", "design_model");
  }
  // Stabilisable: every eigenvalue λ with Re λ >= 0 passes the PBH test
  // rank [A − λI, B] = n (computed on the complex matrix by its singular values).
  const Eigen::VectorXcd ev = m.A.eigenvalues();
  const double scale = std::max(m.A.cwiseAbs().maxCoeff(), 1.0);
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    if (ev(i).real() < 0.0) continue;
    Eigen::MatrixXcd pbh(n, n + 1);
    pbh.leftCols(n) = m.A.cast<std::complex<double>>() - ev(i) * Eigen::MatrixXcd::Identity(n, n);
    const double bmax = m.B.cwiseAbs().maxCoeff();
    pbh.col(n) = (bmax > 0.0 ? VectorXd(m.B * (scale / bmax)) : VectorXd(m.B)).cast<std::complex<double>>();
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXcd>(pbh).singularValues();
    if (!(sv(n - 1) > 1e-10 * sv(0))) {
      throw DesignError("design model (A, B) is not stabilisable: the mode at s = " + num(ev(i).real()) +
                            (ev(i).imag() != 0.0 ? " + " + num(ev(i).imag()) + "j" : std::string()) +
                            " 1/s (Re >= 0) cannot be moved by the input (rank [A - sI, B] < " + std::to_string(n) +
                            "): no state feedback stabilises it",
                        "design_model");
    }
  }
}

/// The steady state of a constant step y_r, from [A B; C 0]·[x_r; u_r] = [0; y_r]:
/// x_r and u_r per unit of y_r. For a Hurwitz A this is x_r = −A⁻¹B̃H, u_r = H =
/// −(C A⁻¹ B̃)⁻¹ of (4); it also covers integrating models (a double integrator
/// has u_r = 0). The system is solved after scaling its rows and columns to unit
/// largest entry, and a rank below n + 1 (relative pivot below 1e-12) means that no
/// constant input holds the output at a step: the model has a zero at s = 0.
struct SteadyState {
  VectorXd x_per_m;  ///< x_r / y_r
  double u_per_m;    ///< u_r / y_r = H
};

SteadyState steady_state(const DesignModel& m) {
  const Eigen::Index n = m.A.rows();
  MatrixXd M = MatrixXd::Zero(n + 1, n + 1);
  M.topLeftCorner(n, n) = m.A;
  M.topRightCorner(n, 1) = m.B;
  M.bottomLeftCorner(1, n) = m.C;
  VectorXd r = VectorXd::Zero(n + 1), c = VectorXd::Zero(n + 1);
  for (Eigen::Index i = 0; i <= n; ++i) {
    const double rmax = M.row(i).cwiseAbs().maxCoeff();
    r(i) = rmax > 0.0 ? 1.0 / rmax : 1.0;
  }
  const MatrixXd Mr = r.asDiagonal() * M;
  for (Eigen::Index j = 0; j <= n; ++j) {
    const double cmax = Mr.col(j).cwiseAbs().maxCoeff();
    c(j) = cmax > 0.0 ? 1.0 / cmax : 1.0;
  }
  const MatrixXd Ms = Mr * c.asDiagonal();
  Eigen::FullPivLU<MatrixXd> lu(Ms);
  lu.setThreshold(1e-12);
  if (lu.rank() < n + 1) {
    throw DesignError("the design model has no steady state for a constant step: [A B; C 0] has rank " +
                          std::to_string(lu.rank()) + " < " + std::to_string(n + 1) +
                          " (a zero of C (sI - A)^-1 B at s = 0, or an output that does not see the "
                          "input): no constant input holds y at y_r",
                      "design_model");
  }
  VectorXd rhs = VectorXd::Zero(n + 1);
  rhs(n) = r(n);
  const VectorXd z = c.asDiagonal() * lu.solve(rhs);
  return {z.head(n), z(n)};
}

/// Validated explicit Q̄: n×n, symmetric, positive definite.
MatrixXd validate_explicit_Q(const MatrixXd& Q, Eigen::Index n) {
  if (Q.rows() != n || Q.cols() != n) {
    throw DesignError("explicit Q is " + std::to_string(Q.rows()) + "x" + std::to_string(Q.cols()) + ", expected " +
                          std::to_string(n) + "x" + std::to_string(n),
                      "Q");
  }
  if (!Q.allFinite()) throw DesignError("explicit Q has non-finite entries", "Q");
  const double scale = Q.cwiseAbs().maxCoeff();
  const double asym = (Q - Q.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-12 * scale) {
    throw DesignError("explicit Q is not symmetric (max |Q - Q^T| = " + num(asym) + ")", "Q");
  }
  MatrixXd Qs = 0.5 * (Q + Q.transpose());
  Eigen::LLT<MatrixXd> llt(Qs);
  if (llt.info() != Eigen::Success || !(scale > 0.0)) {
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(Qs, Eigen::EigenvaluesOnly);
    throw DesignError("explicit Q is not positive definite (min eigenvalue " + num(es.eigenvalues().minCoeff()) + ")",
                      "Q");
  }
  return Qs;
}

/// Q̄ = r·diag(q1, q2) from (36)–(38), after checking (39) and (40). With
/// `warn_only` a violated (39) or (40) is appended to `violations` instead of
/// thrown (design option checks: warn): (39)–(40) are sufficient for Q̄ > 0, and
/// the CARE may still have a stabilising solution with a slightly indefinite Q̄.
MatrixXd pole_placement_Q(const CompanionData& c, double b, double omega, double zeta, double r, bool warn_only,
                          std::vector<std::string>* violations) {
  const auto violated = [&](const std::string& message, const char* parameter) {
    if (!warn_only) throw DesignError(message, parameter);
    if (violations) violations->push_back(message);
  };
  if (!std::isfinite(omega) || !(omega > 0.0)) {
    throw DesignError(violation_message("", "omega", value_text(omega, "rad/s"), "omega > 0 (finite)"), "omega");
  }
  if (!(omega > std::sqrt(std::abs(c.a1)))) {
    violated(violation_message("", "omega", value_text(omega, "rad/s"),
                               "(39): omega > sqrt|a1| = " + value_text(std::sqrt(std::abs(c.a1)), "rad/s") +
                                   " (q1 of (37) is <= 0)"),
             "omega");
  }
  const double bound = closed_form::eq40_zeta_squared_bound(omega, c.a1, c.a2);
  if (!std::isfinite(zeta) || !(zeta > 0.0) || !(zeta <= 1.0)) {
    throw DesignError(violation_message("", "zeta", value_text(zeta), "(40): 0 < zeta <= 1"), "zeta");
  }
  if (!(zeta * zeta > bound)) {
    violated(violation_message("", "zeta", value_text(zeta),
                               "(40): zeta^2 > (2 a1 + a2^2)/(4 omega^2) + 0.5 = " + value_text(bound) +
                                   " (zeta^2 = " + value_text(zeta * zeta) + ", omega = " + value_text(omega, "rad/s") +
                                   "; q2 of (38) is <= 0)"),
             "zeta");
  }
  MatrixXd Q = MatrixXd::Zero(2, 2);
  Q(0, 0) = r * closed_form::q1(omega, c.a1, b);
  Q(1, 1) = r * closed_form::q2(omega, zeta, c.a1, c.a2, b);
  return Q;
}

struct LevelSolve {
  Level level;
  double residual;
};

LevelSolve make_level(const MatrixXd& A, const VectorXd& Bn, const MatrixXd& Q, double r, double rho, double u_s_bar) {
  const double k1 = closed_form::sector_mid(rho);
  const double k0 = closed_form::sector_ratio(rho);
  const double one_minus_k0_sq = 4.0 * (1.0 + rho) / ((2.0 + rho) * (2.0 + rho));
  const double one_minus_k0 = 2.0 / (2.0 + rho);
  // (21) is the CARE with R = r/(1−κ₀²): G = B R⁻¹ Bᵀ.
  const MatrixXd G = (one_minus_k0_sq / r) * (Bn * Bn.transpose());
  const CareSolution s = solve_care(A, G, Q);
  Level L;
  L.rho = rho;
  L.P = s.P;
  L.K = (-1.0 / (k1 * r)) * (Bn.transpose() * s.P);  // (23)
  L.K_physical = u_s_bar * L.K;
  const double btpb = Bn.dot(s.P * Bn);
  L.mu = r / (one_minus_k0 * std::sqrt(btpb));  // (24)
  L.sector_mid = k1;
  L.sector_ratio = k0;
  return {std::move(L), s.residual_rel};
}

/// x0ᵀ P x0 / μ² − 1: positive outside X, negative strictly inside.
double relative_guard(const Level& L, const VectorXd& x0) { return x0.dot(L.P * x0) / (L.mu * L.mu) - 1.0; }

/// Smallest generalised eigenvalue λ of M v = λ N v (N ≻ 0), computed on the
/// diagonally scaled pair D M D, D N D with D = diag(N_ii^-1/2) (same eigenvalues).
double min_generalised_eigenvalue(const MatrixXd& M, const MatrixXd& N) {
  const VectorXd d = N.diagonal().cwiseSqrt().cwiseInverse();
  const MatrixXd Ms = d.asDiagonal() * M * d.asDiagonal();
  const MatrixXd Ns = d.asDiagonal() * N * d.asDiagonal();
  Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> ges(0.5 * (Ms + Ms.transpose()), 0.5 * (Ns + Ns.transpose()),
                                                         Eigen::EigenvaluesOnly | Eigen::Ax_lBx);
  if (ges.info() != Eigen::Success) return kNaN;
  return ges.eigenvalues().minCoeff();
}

/// Smallest eigenvalue of the unit-diagonal scaling D P D, D = diag(P_ii^-1/2).
double min_scaled_eigenvalue(const MatrixXd& P) {
  if (!(P.diagonal().minCoeff() > 0.0)) {
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(P, Eigen::EigenvaluesOnly);
    return es.eigenvalues().minCoeff();
  }
  const VectorXd d = P.diagonal().cwiseSqrt().cwiseInverse();
  const MatrixXd S = d.asDiagonal() * P * d.asDiagonal();
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(0.5 * (S + S.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff();
}

}  // namespace

DesignModel companion_model(double a1, double a2, double b_tilde) {
  DesignModel m;
  m.A.resize(2, 2);
  m.A << 0.0, 1.0, a1, a2;
  m.B.resize(2);
  m.B << 0.0, b_tilde;
  m.C.resize(2);
  m.C << 1.0, 0.0;
  return m;
}

double level_guard(const Level& level, const VectorXd& x_e) { return x_e.dot(level.P * x_e) - level.mu * level.mu; }

double find_root_bracketed(const std::function<double(double)>& f, double lo, double hi, double rel_tol,
                           double abs_tol) {
  double a = lo, b = hi;
  double fa = f(a), fb = f(b);
  if (fa == 0.0) return a;
  if (fb == 0.0) return b;
  if (!(fa * fb < 0.0)) {
    throw std::invalid_argument("find_root_bracketed: f(" + num(lo) + ") = " + num(fa) + " and f(" + num(hi) +
                                ") = " + num(fb) + " do not bracket a sign change");
  }
  // True function values at the two ends (fa, fb are modified by the Illinois rule).
  double ta = fa, tb = fb;
  double width_ref = std::abs(b - a);
  int steps_since_halving = 0;
  constexpr int kMaxIterations = 1000;
  for (int it = 0; it < kMaxIterations; ++it) {
    const double width = std::abs(b - a);
    const double tol = rel_tol * std::max(std::abs(a), std::abs(b)) + abs_tol;
    if (width <= tol) break;
    const double left = std::min(a, b), right = std::max(a, b);
    double c;
    const bool bisect = steps_since_halving >= 3;
    if (bisect) {
      c = 0.5 * (a + b);
    } else {
      c = b - fb * (b - a) / (fb - fa);  // regula falsi on the (modified) end values
      if (!(c > left && c < right)) c = 0.5 * (a + b);
    }
    if (!(c > left && c < right)) break;  // the bracket cannot be split further
    const double fc = f(c);
    if (fc == 0.0) return c;
    if ((fc > 0.0) == (fb > 0.0)) {
      // c replaces b; a is retained again: halve its weight (Illinois).
      b = c;
      fb = fc;
      tb = fc;
      if (!bisect) fa *= 0.5;
    } else {
      a = b;
      fa = fb;
      ta = tb;
      b = c;
      fb = fc;
      tb = fc;
    }
    const double new_width = std::abs(b - a);
    if (new_width <= 0.5 * width_ref) {
      width_ref = new_width;
      steps_since_halving = 0;
    } else {
      ++steps_since_halving;
    }
  }
  return std::abs(ta) < std::abs(tb) ? a : b;
}

Design design(const DesignModel& model, double u_bar, double y_r, const DesignSpec& spec) {
  validate_model(model);
  const Eigen::Index n = model.A.rows();
  const MatrixXd& A = model.A;
  const VectorXd& Bt = model.B;

  if (!std::isfinite(u_bar) || !(u_bar > 0.0)) {
    throw DesignError(
        violation_message("", "u_bar", value_text(u_bar, "m"), "u_bar > 0 (finite; the input saturation level)"));
  }
  if (!std::isfinite(y_r)) throw DesignError("step y_r = " + num(y_r) + " is not finite");
  if (!std::isfinite(spec.r) || !(spec.r > 0.0)) {
    throw DesignError(violation_message("", "r", value_text(spec.r), "r > 0 (finite)"));
  }
  if (!(spec.rho_margin >= 0.0) || !std::isfinite(spec.rho_margin)) {
    throw DesignError(violation_message("", "rho_margin", value_text(spec.rho_margin), "rho_margin >= 0 (finite)"));
  }
  if (spec.interim_count < 0) {
    throw DesignError(violation_message("", "interim_count", std::to_string(spec.interim_count), "interim_count >= 0"));
  }
  if (spec.interim_count > 0 && !spec.interim_rho.empty()) {
    throw DesignError("give either interim_rho or interim_count, not both");
  }

  // (4), (5), (7), (34), with the feedforward from the steady-state equations.
  const SteadyState ss = steady_state(model);
  Design d;
  d.step = y_r;
  d.H = ss.u_per_m;
  d.u_bar = u_bar;
  d.u_s_bar = u_bar - std::abs(d.H * y_r);
  if (!(d.u_s_bar > 0.0)) {
    throw DesignError("u_s_bar = u_bar - |H y_r| = " + num(d.u_s_bar) + " <= 0 (5): u_bar = " + num(u_bar) +
                          " m, H = " + num(d.H) + ", y_r = " + num(y_r) + " m, |H y_r| = " + num(std::abs(d.H * y_r)) +
                          " m; the step is beyond the actuator range (|y_r| < " + num(u_bar / std::abs(d.H)) +
                          " m is reachable)",
                      "step");
  }
  d.r = spec.r;
  d.B = Bt * d.u_s_bar;
  const VectorXd Bn = d.B.col(0);
  d.x_r = ss.x_per_m * y_r;
  d.x0 = -d.x_r;  // x_p0 = 0
  d.rho_star = kNaN;

  // Q̄.
  const std::optional<CompanionData> comp = as_companion(model);
  const bool from_omega = spec.omega.has_value() || spec.zeta.has_value();
  double omega = kNaN, zeta = kNaN;
  std::vector<std::string> violations;  // (39), (40) with checks: warn
  if (from_omega) {
    if (spec.Q) throw DesignError("give either Q or omega/zeta, not both", "Q");
    if (!spec.omega || !spec.zeta) {
      throw DesignError("Q from (36)-(38) needs both omega and zeta", spec.omega ? "zeta" : "omega");
    }
    if (!comp) {
      throw DesignError(
          "omega/zeta (Q from (36)-(38)) apply to the 2nd-order companion "
          "model [[0,1],[a1,a2]], B=[0;b], C=[1,0] only; give Q explicitly "
          "for this " +
              std::to_string(n) + "-state model",
          "omega");
    }
    omega = *spec.omega;
    zeta = *spec.zeta;
    d.Q = pole_placement_Q(*comp, comp->b_tilde * d.u_s_bar, omega, zeta, spec.r, spec.warn_only, &violations);
  } else if (spec.Q) {
    d.Q = validate_explicit_Q(*spec.Q, n);
  } else {
    throw DesignError("no weighting given: set omega and zeta, or Q", "omega");
  }
  if (spec.increase_omega) {
    if (!from_omega) throw DesignError("increase_omega needs omega/zeta, not an explicit Q", "increase_omega");
    if (!(spec.omega_growth > 1.0) || !std::isfinite(spec.omega_growth)) {
      throw DesignError(
          violation_message("", "omega_growth", value_text(spec.omega_growth), "omega_growth > 1 (finite)"),
          "increase_omega");
    }
    if (spec.omega_max_iterations < 0) {
      throw DesignError(violation_message("", "omega_max_iterations", std::to_string(spec.omega_max_iterations),
                                          "omega_max_iterations >= 0"),
                        "increase_omega");
    }
  }
  if (spec.rho_n && !(std::isfinite(*spec.rho_n) && *spec.rho_n > 0.0)) {
    throw DesignError(violation_message("", "rho_n", value_text(*spec.rho_n), "rho_n > 0 (finite)"), "rho_n");
  }

  std::vector<double> residuals;

  // Level 0 and (49), with the optional "increase ω until (49) holds" loop.
  LevelSolve level0 = make_level(A, Bn, d.Q, spec.r, 0.0, d.u_s_bar);
  double g0 = relative_guard(level0.level, d.x0);
  int omega_iterations = 0;
  const double omega_initial = omega;
  if (spec.increase_omega) {
    while (!(g0 > 0.0)) {
      if (omega_iterations >= spec.omega_max_iterations) {
        throw DesignError("(49) x0' P0 x0 > mu0^2 still fails after " + std::to_string(omega_iterations) +
                              " increases of omega (from " + num(omega_initial) + " to " + num(omega) +
                              " rad/s, factor " + num(spec.omega_growth) + "); y_r = " + num(y_r) + " m",
                          "increase_omega");
      }
      omega *= spec.omega_growth;
      ++omega_iterations;
      violations.clear();
      d.Q = pole_placement_Q(*comp, comp->b_tilde * d.u_s_bar, omega, zeta, spec.r, spec.warn_only, &violations);
      level0 = make_level(A, Bn, d.Q, spec.r, 0.0, d.u_s_bar);
      g0 = relative_guard(level0.level, d.x0);
    }
  }
  d.omega = omega;
  d.zeta = zeta;
  const bool eq49 = g0 > 0.0;
  const double V0 = d.x0.dot(level0.level.P * d.x0);
  const double mu0sq = level0.level.mu * level0.level.mu;

  d.levels.push_back(level0.level);
  residuals.push_back(level0.residual);

  std::string levels_note;
  if (spec.levels_only_zero) {
    levels_note = "; levels_only_zero: the lq baseline, level 0 only";
  } else if (!eq49 && !spec.rho_n) {
    levels_note = "; x(0) lies inside X_0: the NSC is the single LQ gain K_0, no switching";
  } else {
    double rho_N = 0.0;
    LevelSolve levelN;
    if (spec.rho_n) {
      // ρ_N given (step 5 allows any ρ_N at or above the least one): x0 must lie inside X_N.
      rho_N = *spec.rho_n;
      levelN = make_level(A, Bn, d.Q, spec.r, rho_N, d.u_s_bar);
      if (!(level_guard(levelN.level, d.x0) < 0.0)) {
        throw DesignError("rho_n = " + num_full(rho_N) + ": x(0) = -x_r lies outside X_N (x0' P x0 / mu^2 - 1 = " +
                              num(relative_guard(levelN.level, d.x0)) +
                              "): rho_n must be at least the least rho with x(0) in X_rho; leave rho_n out to "
                              "have it computed",
                          "rho_n");
      }
      if (!eq49) levels_note = "; x(0) lies inside X_0: the outer level rho_n is never used";
    } else {
      // ρ_N: least root of f(ρ) = x0ᵀP̄_ρx0/μ_ρ² − 1 by bracketing.
      const auto f = [&](double rho) {
        return relative_guard(make_level(A, Bn, d.Q, spec.r, rho, d.u_s_bar).level, d.x0);
      };
      double lo = 0.0, hi = 0.125;
      double fhi = f(hi);
      while (fhi > 0.0) {
        lo = hi;
        hi *= 2.0;
        if (hi > 1e12) {
          throw DesignError(
              "x(0) = -x_r lies outside every invariant set X_rho up to rho = 1e12 (x0' P_rho x0 > "
              "mu_rho^2): the step y_r = " +
                  num(y_r) +
                  " m cannot be reached with the saturated input (for an unstable design model the "
                  "sets X_rho stay bounded)",
              "step");
        }
        fhi = f(hi);
      }
      d.rho_star = find_root_bracketed(f, lo, hi, 1e-13);
      rho_N = d.rho_star * (1.0 + spec.rho_margin) + kRhoAbsoluteFloor;
      levelN = make_level(A, Bn, d.Q, spec.r, rho_N, d.u_s_bar);
      if (!(level_guard(levelN.level, d.x0) < 0.0)) {
        throw DesignError("rho_N = " + num_full(rho_N) + " (root " + num_full(d.rho_star) +
                              "): x0 is not strictly inside X_N (x0' P x0 / mu^2 - 1 = " +
                              num(relative_guard(levelN.level, d.x0)) + "); increase rho_margin",
                          "rho_margin");
      }
    }

    // Interim levels.
    std::vector<double> interim = spec.interim_rho;
    for (int k = 1; k <= spec.interim_count; ++k) {
      interim.push_back(rho_N * static_cast<double>(k) / static_cast<double>(spec.interim_count + 1));
    }
    std::sort(interim.begin(), interim.end());
    const char* interim_key = spec.interim_count > 0 ? "interim_count" : "interim_rho";
    for (std::size_t k = 0; k < interim.size(); ++k) {
      const double rho = interim[k];
      if (!(rho > 0.0 && rho < rho_N)) {
        throw DesignError("interim rho = " + num_full(rho) + " is not strictly inside (0, rho_N) = (0, " +
                              num_full(rho_N) + ") for y_r = " + num(y_r) + " m",
                          interim_key);
      }
      if (k > 0 && !(rho > interim[k - 1])) {
        throw DesignError("interim rho = " + num_full(rho) + " is given twice", interim_key);
      }
    }
    for (const double rho : interim) {
      LevelSolve L = make_level(A, Bn, d.Q, spec.r, rho, d.u_s_bar);
      d.levels.push_back(L.level);
      residuals.push_back(L.residual);
    }
    d.levels.push_back(levelN.level);
    residuals.push_back(levelN.residual);
  }
  if (!eq49 && !spec.levels_only_zero && !spec.rho_n && (!spec.interim_rho.empty() || spec.interim_count > 0)) {
    levels_note += " (interim levels ignored)";
  }

  d.initial_level = static_cast<int>(d.levels.size()) - 1;
  for (std::size_t i = 0; i < d.levels.size(); ++i) {
    if (level_guard(d.levels[i], d.x0) <= 0.0) {
      d.initial_level = static_cast<int>(i);
      break;
    }
  }

  // ---- checks ----
  auto add = [&d](std::string name, bool passed, std::string detail,
                  Check::Severity severity = Check::Severity::required) {
    d.checks.push_back({std::move(name), passed, std::move(detail), severity});
  };
  if (from_omega) {
    const double sq = std::sqrt(std::abs(comp->a1));
    const double bound = closed_form::eq40_zeta_squared_bound(omega, comp->a1, comp->a2);
    const bool ok39 = omega > sq, ok40 = zeta * zeta > bound;
    const char* warned = " (checks: warn: allowed; Q-bar is not positive definite)";
    add("eq39_omega", ok39,
        "omega = " + num(omega) + (ok39 ? " > " : " <= ") + "sqrt|a1| = " + num(sq) + (ok39 ? "" : warned),
        ok39 ? Check::Severity::required : Check::Severity::warning);
    add("eq40_zeta", ok40,
        "zeta^2 = " + num(zeta * zeta) + (ok40 ? " > " : " <= ") + "(2 a1 + a2^2)/(4 omega^2) + 0.5 = " + num(bound) +
            ", zeta <= 1; q2 = " + num(d.Q(1, 1)) + (ok40 ? "" : warned),
        ok40 ? Check::Severity::required : Check::Severity::warning);
  } else {
    add("eq39_omega", true, "not applicable: explicit Q");
    add("eq40_zeta", true, "not applicable: explicit Q");
  }
  {
    std::string det = "x0' P0 x0 = " + num(V0) + (eq49 ? " > " : " <= ") + "mu0^2 = " + num(mu0sq);
    if (spec.increase_omega) {
      det += "; omega increased " + std::to_string(omega_iterations) + " times from " + num(omega_initial) + " to " +
             num(omega) + " rad/s";
    }
    add("eq49_x0_outside_X0", eq49, det + levels_note, Check::Severity::info);
  }
  {
    const double worst = *std::max_element(residuals.begin(), residuals.end());
    add("riccati_residual", worst <= kCareResidualTolerance,
        "max relative residual " + num(worst) + " over " + std::to_string(residuals.size()) + " levels (tolerance " +
            num(kCareResidualTolerance) + ")");
  }
  {
    bool ok = true;
    double worst = std::numeric_limits<double>::infinity();
    for (const Level& L : d.levels) {
      Eigen::LLT<MatrixXd> llt(L.P);
      const double e = min_scaled_eigenvalue(L.P);
      ok = ok && llt.info() == Eigen::Success && e > 0.0;
      worst = std::min(worst, e);
    }
    add("P_positive_definite", ok, "min eigenvalue of the unit-diagonal scaled P over levels " + num(worst));
  }
  if (d.levels.size() < 2) {
    add("eq30_P_increasing", true, "not applicable: single level");
    add("lemma1_nested", true, "not applicable: single level");
  } else {
    double worst30 = std::numeric_limits<double>::infinity();
    double worst_nest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i + 1 < d.levels.size(); ++i) {
      const Level& Li = d.levels[i];
      const Level& Lj = d.levels[i + 1];
      worst30 = std::min(worst30, min_generalised_eigenvalue(Lj.P - Li.P, Li.P));
      const MatrixXd Ei = Li.P / (Li.mu * Li.mu);
      const MatrixXd Ej = Lj.P / (Lj.mu * Lj.mu);
      worst_nest = std::min(worst_nest, min_generalised_eigenvalue(Ei - Ej, Ei));
    }
    add("eq30_P_increasing", worst30 > -kMatrixOrderTolerance,
        "min generalised eigenvalue of (P_{i+1} - P_i, P_i) = " + num(worst30));
    add("lemma1_nested", worst_nest >= -kMatrixOrderTolerance,
        "min generalised eigenvalue of (P_i/mu_i^2 - P_{i+1}/mu_{i+1}^2, P_i/mu_i^2) = " + num(worst_nest));
  }
  if (comp && d.Q(0, 1) == 0.0 && d.Q(1, 0) == 0.0) {
    const closed_form::Companion cm{comp->a1, comp->a2, comp->b_tilde * d.u_s_bar};
    double worst = 0.0;
    for (const Level& L : d.levels) {
      const Eigen::Matrix2d Pc = closed_form::P(cm, d.Q(0, 0), d.Q(1, 1), L.rho, spec.r);
      for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 2; ++j) {
          worst = std::max(worst, std::abs(L.P(i, j) - Pc(i, j)) / std::sqrt(Pc(i, i) * Pc(j, j)));
        }
      }
      const Eigen::RowVector2d Kc = closed_form::K(cm, Pc, L.rho, spec.r);
      for (int j = 0; j < 2; ++j) {
        worst = std::max(worst, std::abs(L.K(j) - Kc(j)) / std::abs(Kc(j)));
      }
      const double muc = std::sqrt(closed_form::mu_squared(cm, Pc, L.rho, spec.r));
      worst = std::max(worst, std::abs(L.mu - muc) / muc);
    }
    add("closed_form_41_48", worst <= kClosedFormTolerance,
        "max relative difference CARE vs (41)-(48) over P, K, mu: " + num(worst) + " (tolerance " +
            num(kClosedFormTolerance) + ")");
  } else {
    add("closed_form_41_48", true,
        comp ? "not applicable: Q not diagonal" : "not applicable: not a 2nd-order companion model");
  }
  {
    const Level& LN = d.levels.back();
    const double g = relative_guard(LN, d.x0);
    std::string det = "x0' P_N x0 / mu_N^2 - 1 = " + num(g) + " at rho_N = " + num_full(LN.rho);
    if (spec.levels_only_zero) det += " (lq baseline: reports whether x0 is inside X_0)";
    add("x0_inside_XN", level_guard(LN, d.x0) < 0.0, det,
        spec.levels_only_zero ? Check::Severity::info : Check::Severity::required);
  }
  return d;
}

}  // namespace pztsim::nsc
