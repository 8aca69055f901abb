#include "controllers/dare.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "controllers/linalg.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

// SLICOT ships no header. Prototype of SB02OD (SLICOT 5.0):
//   SUBROUTINE SB02OD( DICO, JOBB, FACT, UPLO, JOBL, SORT, N, M, P, A, LDA, B, LDB,
//                      Q, LDQ, R, LDR, L, LDL, RCOND, X, LDX, ALFAR, ALFAI, BETA,
//                      S, LDS, T, LDT, U, LDU, TOL, IWORK, DWORK, LDWORK, BWORK,
//                      INFO )
// CHARACTER*1 DICO, JOBB, FACT, UPLO, JOBL, SORT; INTEGER N, M, P, LD*, LDWORK,
// INFO; DOUBLE PRECISION RCOND, TOL, arrays; LOGICAL BWORK(*) (4-byte int).
// gfortran (>= 8) appends the lengths of the six CHARACTER arguments, in order, as
// hidden trailing arguments of type size_t.
extern "C" void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo, const char* jobl,
                        const char* sort, const int* n, const int* m, const int* p, const double* a, const int* lda,
                        const double* b, const int* ldb, const double* q, const int* ldq, const double* r,
                        const int* ldr, const double* l, const int* ldl, double* rcond, double* x, const int* ldx,
                        double* alfar, double* alfai, double* beta, double* s, const int* lds, double* t,
                        const int* ldt, double* u, const int* ldu, const double* tol, int* iwork, double* dwork,
                        const int* ldwork, int* bwork, int* info, std::size_t dico_len, std::size_t jobb_len,
                        std::size_t fact_len, std::size_t uplo_len, std::size_t jobl_len, std::size_t sort_len);

namespace pztsim {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string num(double v) { return format_value(v); }

std::string shape(const MatrixXd& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); }

/// The words of one form of the equation, for its messages (see the file comment).
struct Form {
  const char* fn;        ///< "solve_dare" or "solve_filter_dare"
  const char* a;         ///< name of A (or Ad)
  const char* b;         ///< name of B (or C)
  const char* q;         ///< name of Q (or Qd)
  const char* x;         ///< name of the solution
  const char* closed;    ///< the closed-loop matrix whose eigenvalues must lie inside the unit circle
  const char* subspace;  ///< the likely cause of SB02OD INFO = 5
};

constexpr Form kControlForm{
    "solve_dare", "A", "B", "Q", "X", "A - B K", "(A, B) not stabilisable or (Q, A) not detectable"};
constexpr Form kFilterForm{
    "solve_filter_dare", "Ad", "C", "Qd", "P", "Ad - K C", "(Ad, C) not detectable or (Ad, Qd) not stabilisable"};

void require_shape(const Form& f, const MatrixXd& M, Eigen::Index rows, Eigen::Index cols, const char* name) {
  if (M.rows() != rows || M.cols() != cols)
    throw std::invalid_argument(std::string(f.fn) + ": " + name + " is " + shape(M) + ", expected " +
                                std::to_string(rows) + "x" + std::to_string(cols));
  if (!M.allFinite()) throw std::invalid_argument(std::string(f.fn) + ": " + name + " has non-finite entries");
}

/// The relative residual of the file comment and L = Aᵀ X B S_R⁻¹, computed from
/// At = Aᵀ and Bt = Bᵀ (the filter form's Ad and C).
struct Residual {
  double rel;
  MatrixXd L;  ///< n×m, Lᵀ = K (control gain); L = K_filter
};

Residual residual_of(const MatrixXd& At, const MatrixXd& Bt, const MatrixXd& Q, const MatrixXd& R, const MatrixXd& X) {
  const MatrixXd S = Bt * X * Bt.transpose() + R;
  const MatrixXd AtXB = At * X * Bt.transpose();
  const MatrixXd L = S.ldlt().solve(AtXB.transpose()).transpose();
  const MatrixXd AtXA = At * X * At.transpose();
  const MatrixXd LSL = L * S * L.transpose();
  const MatrixXd Res = AtXA - LSL + Q - X;
  const double denom = X.norm() + AtXA.norm() + LSL.norm() + Q.norm();
  const double numer = Res.norm();
  double rel = 0.0;
  if (denom > 0.0)
    rel = numer / denom;
  else if (numer != 0.0)
    rel = INFINITY;
  if (!std::isfinite(numer)) rel = INFINITY;
  return {rel, L};
}

struct RawDare {
  MatrixXd X;
  double rcond;
};

/// One SB02OD call for Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0 (L = 0),
/// stabilising.
RawDare call_sb02od(const Form& f, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  const int n = static_cast<int>(A.rows());
  const int m = static_cast<int>(B.cols());
  MatrixXd a = A, b = B, q = Q, r = R;
  MatrixXd x = MatrixXd::Zero(n, n);
  const int ldn = std::max(1, n);
  const int ldm = std::max(1, m);
  const int ld2 = std::max(1, 2 * n + m);
  const int ldu = std::max(1, 2 * n);
  const auto sz = [](int v) { return static_cast<std::size_t>(v); };
  std::vector<double> alfar(sz(2 * n + m)), alfai(alfar.size()), beta(alfar.size());
  std::vector<double> s(sz(ld2) * sz(2 * n + m)), t(sz(ld2) * sz(2 * n + m));
  std::vector<double> u(sz(ldu) * sz(2 * n));
  std::vector<int> iwork(sz(std::max({1, m, 2 * n})));
  std::vector<int> bwork(sz(std::max(1, 2 * n)));
  const int ldwork = std::max({7 * (2 * n + 1) + 16, 16 * n, 2 * n + m, 3 * m}) + 64 * (2 * n + m) + 1000;
  std::vector<double> dwork(sz(ldwork));
  double l_dummy = 0.0, rcond = 0.0;
  const int ldl = 1, p_unused = 1;
  const double tol = 0.0;
  int info = 0;
  const char dico = 'D', jobb = 'B', fact = 'N', uplo = 'U', jobl = 'Z', sort = 'S';
  sb02od_(&dico, &jobb, &fact, &uplo, &jobl, &sort, &n, &m, &p_unused, a.data(), &ldn, b.data(), &ldn, q.data(), &ldn,
          r.data(), &ldm, &l_dummy, &ldl, &rcond, x.data(), &ldn, alfar.data(), alfai.data(), beta.data(), s.data(),
          &ld2, t.data(), &ld2, u.data(), &ldu, &tol, iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, 1, 1, 1,
          1, 1, 1);
  if (info != 0) {
    std::string why;
    switch (info) {
      case 1:
        why = "the extended matrix pencil is singular";
        break;
      case 2:
        why = "the QZ algorithm failed";
        break;
      case 3:
        why = "reordering of the generalised eigenvalues failed";
        break;
      case 4:
        why = "after reordering, the leading eigenvalues are no longer stable";
        break;
      case 5:
        why = std::string(
                  "the stable deflating subspace does not have dimension n (eigenvalues on the unit "
                  "circle: ") +
              f.subspace + ")";
        break;
      case 6:
        why = "singular matrix in the computation of X (no stabilising solution)";
        break;
      default:
        why = info < 0 ? "illegal value of argument " + std::to_string(-info) : "";
    }
    throw NumericalError(std::string(f.fn) + ": SLICOT SB02OD failed with INFO = " + std::to_string(info) +
                         (why.empty() ? "" : ": " + why));
  }
  for (int k = 0; k < n; ++k) {
    const auto i = sz(k);
    const double mag = std::abs(std::complex<double>(alfar[i], alfai[i]));
    if (!(mag < std::abs(beta[i]))) {
      throw NumericalError(std::string(f.fn) +
                           ": SB02OD returned a non-stabilising solution (closed-loop "
                           "eigenvalue of modulus " +
                           num(beta[i] != 0.0 ? mag / std::abs(beta[i]) : INFINITY) + ")");
    }
  }
  return {x, rcond};
}

/// The solver of the file comment on checked inputs (A n×n, B n×m, Q n×n, R m×m, all
/// finite, n, m ≥ 1).
DareSolution solve_checked(const Form& f, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  const Eigen::Index n = A.rows();
  const MatrixXd Qs = 0.5 * (Q + Q.transpose());
  const MatrixXd Rs = 0.5 * (R + R.transpose());
  if (Eigen::LLT<MatrixXd>(Rs).info() != Eigen::Success)
    throw std::invalid_argument(std::string(f.fn) + ": R is not symmetric positive definite");
  const MatrixXd At = A.transpose();
  const MatrixXd Bt = B.transpose();

  // The equation is homogeneous in (X, Q, R): solve for X/ρ with (Q/ρ, R/ρ).
  const double rho = Rs.diagonal().maxCoeff();
  const MatrixXd Qn = Qs / rho, Rn = Rs / rho;

  // x = S z: A_z = S⁻¹ A S, B_z = S⁻¹ B, Q_z = S Q S, X = S⁻¹ X_z S⁻¹.
  const auto solve_scaled = [&](const VectorXd& s) {
    const VectorXd si = s.cwiseInverse();
    const MatrixXd Az = si.asDiagonal() * A * s.asDiagonal();
    const MatrixXd Bz = si.asDiagonal() * B;
    const MatrixXd Qz = s.asDiagonal() * Qn * s.asDiagonal();
    const RawDare raw = call_sb02od(f, Az, Bz, Qz, Rn);
    MatrixXd X = rho * (si.asDiagonal() * raw.X * si.asDiagonal());
    X = 0.5 * (X + X.transpose()).eval();
    if (!X.allFinite()) throw NumericalError(std::string(f.fn) + ": SB02OD returned non-finite " + f.x);
    return DareSolution{X, residual_of(At, Bt, Qs, Rs, X).rel, raw.rcond};
  };

  const VectorXd s0 = balance_diagonal(A);
  DareSolution best = solve_scaled(s0);
  // Refinement: rescale so that the solution has a diagonal of order one.
  VectorXd s1 = s0;
  bool refine = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double xii = best.X(i, i) / rho;
    if (xii > 0.0 && std::isfinite(xii)) {
      s1(i) = std::ldexp(1.0, -static_cast<int>(std::lround(0.5 * std::log2(xii))));
      refine = refine || s1(i) != s0(i);
    }
  }
  if (refine) {
    try {
      DareSolution second = solve_scaled(s1);
      if (second.residual_rel <= best.residual_rel) best = second;
    } catch (const NumericalError&) {
      // keep the first solution; it is checked below
    }
  }

  if (!(best.residual_rel <= kDareResidualTolerance))
    throw NumericalError(std::string(f.fn) + ": relative Riccati residual " + num(best.residual_rel) +
                         " exceeds tolerance " + num(kDareResidualTolerance));
  // Aᵀ − L Bᵀ = (A − B K)ᵀ: the same eigenvalues.
  const Residual check = residual_of(At, Bt, Qs, Rs, best.X);
  const double rad = spectral_radius(At - check.L * Bt);
  if (!(rad < 1.0))
    throw NumericalError(std::string(f.fn) + ": the solution is not stabilising (spectral radius of " + f.closed +
                         " = " + num(rad) + ")");
  // Positive semidefinite, judged on the unit-diagonal scaling.
  VectorXd dsc(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double xii = best.X(i, i);
    if (xii < 0.0 && -xii > 1e-9 * best.X.diagonal().cwiseAbs().maxCoeff())
      throw NumericalError(std::string(f.fn) + ": " + f.x + " has a negative diagonal entry " + num(xii));
    dsc(i) = xii > 0.0 ? 1.0 / std::sqrt(xii) : 1.0;
  }
  const MatrixXd Xn = dsc.asDiagonal() * best.X * dsc.asDiagonal();
  const double min_eig = Eigen::SelfAdjointEigenSolver<MatrixXd>(Xn, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
  if (min_eig < -1e-9)
    throw NumericalError(std::string(f.fn) + ": " + f.x +
                         " not positive semidefinite (min eigenvalue of the unit-diagonal "
                         "scaling " +
                         num(min_eig) + ")");
  return best;
}

}  // namespace

DareSolution solve_dare(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R) {
  const Form& f = kControlForm;
  const Eigen::Index n = A.rows();
  if (n < 1) throw std::invalid_argument("solve_dare: A is empty");
  require_shape(f, A, n, n, f.a);
  const Eigen::Index m = B.cols();
  if (m < 1) throw std::invalid_argument("solve_dare: B has no columns");
  require_shape(f, B, n, m, f.b);
  require_shape(f, Q, n, n, f.q);
  require_shape(f, R, m, m, "R");
  return solve_checked(f, A, B, Q, R);
}

DareSolution solve_filter_dare(const MatrixXd& Ad, const MatrixXd& C, const MatrixXd& Qd, const MatrixXd& R) {
  const Form& f = kFilterForm;
  const Eigen::Index n = Ad.rows();
  if (n < 1) throw std::invalid_argument("solve_filter_dare: Ad is empty");
  require_shape(f, Ad, n, n, f.a);
  const Eigen::Index p = C.rows();
  if (p < 1) throw std::invalid_argument("solve_filter_dare: C has no rows");
  require_shape(f, C, p, n, f.b);
  require_shape(f, Qd, n, n, f.q);
  require_shape(f, R, p, p, "R");
  return solve_checked(f, Ad.transpose(), C.transpose(), Qd, R);
}

MatrixXd dare_gain(const MatrixXd& A, const MatrixXd& B, const MatrixXd& R, const MatrixXd& X) {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (n < 1 || A.cols() != n || B.rows() != n || m < 1 || R.rows() != m || R.cols() != m || X.rows() != n ||
      X.cols() != n)
    throw std::invalid_argument("dare_gain: A is " + shape(A) + ", B " + shape(B) + ", R " + shape(R) + ", X " +
                                shape(X) + "; expected n x n, n x m, m x m and n x n");
  const MatrixXd S = R + B.transpose() * X * B;
  return S.ldlt().solve(B.transpose() * X * A);
}

}  // namespace pztsim
