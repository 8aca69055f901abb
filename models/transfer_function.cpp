#include "models/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "core/error.hpp"

namespace pztsim {

namespace {

using cd = std::complex<double>;

std::string list(const std::vector<double>& v) {
  std::ostringstream os;
  os.precision(12);
  os << "[";
  for (std::size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
  os << "]";
  return os.str();
}

cd horner(const std::vector<double>& c, cd s) {
  cd v = 0.0;
  for (double a : c) v = v * s + a;
  return v;
}

/// Σ |c_k| |s|^power: the scale of the rounding error of horner(c, s).
double abs_horner(const std::vector<double>& c, double abs_s) {
  double v = 0.0;
  for (double a : c) v = v * abs_s + std::abs(a);
  return v;
}

std::vector<double> multiply(const std::vector<double>& p, const std::vector<double>& q) {
  std::vector<double> r(p.size() + q.size() - 1, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < q.size(); ++j) r[i + j] += p[i] * q[j];
  return r;
}

/// Monic polynomial with the given roots; complex roots must pair with their conjugate.
std::vector<double> poly_from_roots(const std::vector<cd>& roots, const char* what) {
  std::vector<double> p{1.0};
  std::vector<bool> used(roots.size(), false);
  for (std::size_t i = 0; i < roots.size(); ++i) {
    const cd r = roots[i];
    if (!std::isfinite(r.real()) || !std::isfinite(r.imag())) {
      std::ostringstream os;
      os << "transfer function: " << what << " " << i + 1 << " = " << r << " is not finite";
      throw SimulationError(os.str());
    }
  }
  for (std::size_t i = 0; i < roots.size(); ++i) {
    if (used[i]) continue;
    const cd r = roots[i];
    used[i] = true;
    if (r.imag() == 0.0) {
      p = multiply(p, {1.0, -r.real()});
      continue;
    }
    std::size_t match = roots.size();
    for (std::size_t j = i + 1; j < roots.size(); ++j)
      if (!used[j] && std::abs(roots[j] - std::conj(r)) <= 1e-12 * std::abs(r)) {
        match = j;
        break;
      }
    if (match == roots.size()) {
      std::ostringstream os;
      os.precision(12);
      os << "transfer function: complex " << what << " " << r << " has no complex-conjugate partner " << std::conj(r)
         << " in the list, so the coefficients would not be real";
      throw SimulationError(os.str());
    }
    used[match] = true;
    p = multiply(p, {1.0, -2.0 * r.real(), std::norm(r)});
  }
  return p;
}

/// Diagonal balancing by powers of two (Parlett–Reinsch, as in LAPACK dgebal):
/// returns T with T⁻¹ A T better balanced; the scaling is exact in floating point.
Eigen::VectorXd balancing_scale(Eigen::MatrixXd A) {
  const auto n = A.rows();
  Eigen::VectorXd t = Eigen::VectorXd::Ones(n);
  for (int sweep = 0; sweep < 200; ++sweep) {
    bool done = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0, r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j)
        if (j != i) {
          c += std::abs(A(j, i));
          r += std::abs(A(i, j));
        }
      if (c == 0.0 || r == 0.0) continue;
      const double s = c + r;
      double f = 1.0;
      double g = r / 2.0;
      while (c < g) {
        f *= 2.0;
        c *= 4.0;
      }
      g = r * 2.0;
      while (c >= g) {
        f /= 2.0;
        c /= 4.0;
      }
      if ((c + r) / f < 0.95 * s) {
        done = false;
        t(i) *= f;
        A.row(i) /= f;
        A.col(i) *= f;
      }
    }
    if (done) break;
  }
  return t;
}

}  // namespace

TransferFunction::TransferFunction(std::vector<double> num, std::vector<double> den)
    : num_(std::move(num)), den_(std::move(den)) {}

TransferFunction TransferFunction::from_coefficients(std::vector<double> num, std::vector<double> den) {
  if (num.empty() || den.empty())
    throw SimulationError("transfer function: numerator " + list(num) + " and denominator " + list(den) +
                          " must both have at least one coefficient");
  for (double v : num)
    if (!std::isfinite(v)) throw SimulationError("transfer function: numerator " + list(num) + " is not finite");
  for (double v : den)
    if (!std::isfinite(v)) throw SimulationError("transfer function: denominator " + list(den) + " is not finite");
  if (den.front() == 0.0)
    throw SimulationError("transfer function: the leading denominator coefficient is 0 in " + list(den) +
                          " (write the denominator without leading zeros)");
  const std::vector<double> given = num;
  while (num.size() > 1 && num.front() == 0.0) num.erase(num.begin());
  if (num.size() > den.size())
    throw SimulationError("transfer function: improper, numerator degree " + std::to_string(num.size() - 1) +
                          " > denominator degree " + std::to_string(den.size() - 1) + " (num " + list(given) +
                          ", den " + list(den) + ")");
  const double a0 = den.front();
  for (double& v : den) v /= a0;
  for (double& v : num) v /= a0;
  num.insert(num.begin(), den.size() - num.size(), 0.0);
  return TransferFunction(std::move(num), std::move(den));
}

TransferFunction TransferFunction::from_zpk(const std::vector<std::complex<double>>& zeros,
                                            const std::vector<std::complex<double>>& poles, double gain) {
  if (!std::isfinite(gain))
    throw SimulationError("transfer function: gain k = " + std::to_string(gain) + " is not finite");
  if (zeros.size() > poles.size())
    throw SimulationError("transfer function: improper, " + std::to_string(zeros.size()) + " zeros > " +
                          std::to_string(poles.size()) + " poles");
  std::vector<double> num = poly_from_roots(zeros, "zero");
  const std::vector<double> den = poly_from_roots(poles, "pole");
  for (double& v : num) v *= gain;
  return from_coefficients(std::move(num), den);
}

std::complex<double> TransferFunction::evaluate(std::complex<double> s) const {
  return horner(num_, s) / horner(den_, s);
}

double TransferFunction::characteristic_frequency() const {
  double w = 0.0;
  for (std::size_t k = 1; k < den_.size(); ++k)
    w = std::max(w, std::pow(std::abs(den_[k]), 1.0 / static_cast<double>(k)));
  return w > 0.0 ? w : 1.0;
}

StateSpaceModel TransferFunction::realise(CanonicalForm form) const {
  const int n = order();
  const double d = num_.front();
  StateSpaceModel m;
  m.A = Eigen::MatrixXd::Zero(n, n);
  m.B = Eigen::MatrixXd::Zero(n, 1);
  m.C = Eigen::MatrixXd::Zero(1, n);
  m.D = Eigen::MatrixXd::Constant(1, 1, d);
  // c_i = β_i − β_0 α_i, i = 1..n.
  std::vector<double> c(static_cast<std::size_t>(n) + 1, 0.0);
  for (int i = 1; i <= n; ++i) c[i] = num_[i] - d * den_[i];
  if (n > 0) {
    // Controllable: x_k = w^(k−1); row n: −α_n … −α_1.
    for (int k = 0; k + 1 < n; ++k) m.A(k, k + 1) = 1.0;
    for (int k = 0; k < n; ++k) m.A(n - 1, k) = -den_[n - k];
    m.B(n - 1, 0) = 1.0;
    for (int k = 0; k < n; ++k) m.C(0, k) = c[n - k];
    if (form == CanonicalForm::Observable) {
      Eigen::MatrixXd At = m.A.transpose();
      Eigen::MatrixXd Bt = m.C.transpose();
      Eigen::MatrixXd Ct = m.B.transpose();
      m.A = std::move(At);
      m.B = std::move(Bt);
      m.C = std::move(Ct);
    }
  }

  // The check, on an exactly balanced copy.
  StateSpaceModel bal = m;
  if (n > 0) {
    const Eigen::VectorXd t = balancing_scale(m.A);
    for (int i = 0; i < n; ++i) {
      bal.A.row(i) /= t(i);
      bal.A.col(i) *= t(i);
      bal.B.row(i) /= t(i);
      bal.C.col(i) *= t(i);
    }
  }
  const double wc = characteristic_frequency();
  std::vector<cd> points;
  if (den_.back() != 0.0 && num_.back() != 0.0) points.push_back(0.0);
  constexpr int kSweep = 41;
  std::vector<cd> sweep;
  for (int i = 0; i < kSweep; ++i) {
    const double w = wc * std::pow(10.0, -3.0 + 5.0 * i / (kSweep - 1.0));
    const cd s(0.0, w);
    const double cn = abs_horner(num_, w), cdn = abs_horner(den_, w);
    const double vn = std::abs(horner(num_, s)), vd = std::abs(horner(den_, s));
    const bool num_ok = cn == 0.0 || cn <= 1e4 * vn;
    if (num_ok && cdn <= 1e4 * vd) sweep.push_back(s);
  }
  // At most 8 of the usable sweep points, spread over the sweep.
  const std::size_t take = std::min<std::size_t>(8, sweep.size());
  for (std::size_t i = 0; i < take; ++i) points.push_back(sweep[take > 1 ? i * (sweep.size() - 1) / (take - 1) : 0]);
  if (points.size() < 3)
    throw SimulationError("transfer function: cannot check the realisation of num " + list(num_) + " / den " +
                          list(den_) + ": fewer than 3 well-conditioned test frequencies");
  for (const cd s : points) {
    const cd want = evaluate(s);
    const cd got = bal.frequency_response(s)(0, 0);
    if (!(std::abs(got - want) <= 1e-9 * std::abs(want))) {
      std::ostringstream os;
      os.precision(15);
      os << "transfer function: the " << (form == CanonicalForm::Controllable ? "controllable" : "observable")
         << " realisation of num " << list(num_) << " / den " << list(den_) << " fails its check at s = " << s
         << ": C(sI-A)^-1 B + D = " << got << ", N(s)/D(s) = " << want;
      throw SimulationError(os.str());
    }
  }
  return m;
}

std::shared_ptr<StateSpace> make_transfer_function_block(std::string name, const TransferFunction& tf,
                                                         const TransferFunctionOptions& options) {
  StateSpaceModel m = tf.realise(options.form);
  const int n = tf.order();
  StateSpaceOptions so;
  so.input_unit = options.input_unit;
  so.output_unit = options.output_unit;
  if (!options.states.empty()) {
    so.states = options.states;
  } else {
    double wmin = 0.0;
    if (n > 0) {
      // Poles: eigenvalues of the (controllable) companion matrix.
      const Eigen::MatrixXd Ac = tf.realise(CanonicalForm::Controllable).A;
      const Eigen::VectorXcd p = Eigen::EigenSolver<Eigen::MatrixXd>(Ac, false).eigenvalues();
      for (Eigen::Index i = 0; i < p.size(); ++i) {
        const double a = std::abs(p(i));
        if (a > 0.0 && (wmin == 0.0 || a < wmin)) wmin = a;
      }
    }
    if (!(wmin > 0.0) || !std::isfinite(wmin)) wmin = 1.0;
    const double an = tf.denominator().back();
    const double x1 = options.input_typical / (an != 0.0 ? std::abs(an) : std::pow(wmin, n));
    so.states.clear();
    for (int k = 1; k <= n; ++k) {
      const double typical = options.form == CanonicalForm::Controllable
                                 ? x1 * std::pow(wmin, k - 1)
                                 : options.output_typical * std::pow(wmin, n - k);
      std::string id = "x";  // not "x" + to_string(): GCC 12 -Wrestrict false positive
      id += std::to_string(k);
      so.states.push_back({std::move(id), "", typical, 0.0});
    }
  }
  return std::make_shared<StateSpace>(std::move(name), std::move(m), std::move(so));
}

}  // namespace pztsim
