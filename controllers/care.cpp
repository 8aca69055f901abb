#include "controllers/care.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/text.hpp"

// SLICOT ships no header. Prototype of SB02MD (SLICOT 5.0):
//   SUBROUTINE SB02MD( DICO, HINV, UPLO, SCAL, SORT, N, A, LDA, G, LDG, Q, LDQ,
//                      RCOND, WR, WI, S, LDS, U, LDU, IWORK, DWORK, LDWORK,
//                      BWORK, INFO )
// CHARACTER*1 DICO, HINV, UPLO, SCAL, SORT; INTEGER N, LD*, LDWORK, INFO;
// DOUBLE PRECISION RCOND, arrays; LOGICAL BWORK(*) (default kind = 4-byte int).
// gfortran (>= 8) appends the lengths of the five CHARACTER arguments, in order,
// as hidden trailing arguments of type size_t.
extern "C" void sb02md_(const char* dico, const char* hinv, const char* uplo, const char* scal, const char* sort,
                        const int* n, double* a, const int* lda, double* g, const int* ldg, double* q, const int* ldq,
                        double* rcond, double* wr, double* wi, double* s, const int* lds, double* u, const int* ldu,
                        int* iwork, double* dwork, const int* ldwork, int* bwork, int* info, std::size_t dico_len,
                        std::size_t hinv_len, std::size_t uplo_len, std::size_t scal_len, std::size_t sort_len);

namespace pztsim {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string num(double v) { return format_value(v, 6); }

void require_square(const MatrixXd& M, Eigen::Index n, const char* name) {
  if (M.rows() != n || M.cols() != n) {
    throw std::invalid_argument(std::string("solve_care: ") + name + " is " + std::to_string(M.rows()) + "x" +
                                std::to_string(M.cols()) + ", expected " + std::to_string(n) + "x" + std::to_string(n));
  }
  if (!M.allFinite()) {
    throw std::invalid_argument(std::string("solve_care: ") + name + " has non-finite entries");
  }
}

/// Diagonal t (powers of two) balancing the Hamiltonian [[A,−G],[−Q,−Aᵀ]] under
/// x = diag(t) z. Scaling t_i by f multiplies the off-diagonal entries of column i
/// of A and the entries of row/column i of Q by f, and those of row i of A and
/// row/column i of G by 1/f (the costate half mirrors this), so f = (r/c)^(1/4)
/// equalises the two squared norms c (grow with t_i) and r (shrink with t_i).
VectorXd hamiltonian_balance(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q) {
  const Eigen::Index n = A.rows();
  VectorXd t = VectorXd::Ones(n);
  constexpr int kMaxSweeps = 100;
  constexpr int kMaxStepExponent = 64;  // at most a factor 2^64 per step
  constexpr int kMaxExponent = 400;     // t_i stays within 2^±400
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0;
      double r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j != i) {
          const double a_ji = A(j, i) * t(i) / t(j);
          const double a_ij = A(i, j) * t(j) / t(i);
          c += a_ji * a_ji;
          r += a_ij * a_ij;
        }
        const double q_ji = Q(j, i) * t(i) * t(j);
        const double g_ij = G(i, j) / (t(i) * t(j));
        c += q_ji * q_ji;
        r += g_ij * g_ij;
      }
      if (!(c > 0.0) || !(r > 0.0)) continue;
      const int e =
          std::clamp(static_cast<int>(std::lround(0.25 * std::log2(r / c))), -kMaxStepExponent, kMaxStepExponent);
      const int current = std::ilogb(t(i));
      if (e != 0 && std::abs(current + e) <= kMaxExponent) {
        t(i) = std::ldexp(t(i), e);
        changed = true;
      }
    }
    if (!changed) break;
  }
  return t;
}

double relative_residual(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, const MatrixXd& P) {
  const MatrixXd AtP = A.transpose() * P;
  const MatrixXd PGP = P * G * P;
  const MatrixXd Res = AtP + AtP.transpose() + Q - PGP;
  const double denom = Q.norm() + 2.0 * AtP.norm() + PGP.norm();
  const double num_ = Res.norm();
  if (denom == 0.0) return num_ == 0.0 ? 0.0 : INFINITY;
  return num_ / denom;
}

struct RawSolution {
  MatrixXd P;
  double rcond;
};

/// One SB02MD call on the given (already scaled) data.
RawSolution call_sb02md(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q, char scal) {
  const int n = static_cast<int>(A.rows());
  // Column-major working copies; SB02MD may overwrite A and G and returns X in Q.
  MatrixXd a = A, g = G, q = Q;
  const int ld = std::max(1, n);
  const int ld2 = std::max(1, 2 * n);
  std::vector<double> wr(static_cast<std::size_t>(2 * n + 1)), wi(wr.size());
  std::vector<double> s(static_cast<std::size_t>(ld2) * static_cast<std::size_t>(2 * n + 1));
  std::vector<double> u(s.size());
  std::vector<int> iwork(static_cast<std::size_t>(2 * n + 1));
  std::vector<int> bwork(static_cast<std::size_t>(2 * n + 1));
  const int ldwork = std::max(2, 6 * n) + 64 * 2 * n;  // generous: DGEES likes more
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  double rcond = 0.0;
  int info = 0;
  const char dico = 'C', hinv = 'D', uplo = 'U', sort = 'S';
  sb02md_(&dico, &hinv, &uplo, &scal, &sort, &n, a.data(), &ld, g.data(), &ld, q.data(), &ld, &rcond, wr.data(),
          wi.data(), s.data(), &ld2, u.data(), &ld2, iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, 1, 1, 1,
          1, 1);
  if (info != 0) {
    std::string why;
    switch (info) {
      case 2:
        why = "the Hamiltonian cannot be reduced to real Schur form";
        break;
      case 3:
        why = "the real Schur form of the Hamiltonian cannot be ordered";
        break;
      case 4:
        why =
            "the Hamiltonian has fewer than n stable eigenvalues (eigenvalues on the "
            "imaginary axis: (A,G) not stabilisable or (Q,A) not detectable)";
        break;
      case 5:
        why =
            "the linear system for X is singular (U11 singular: no stabilising "
            "solution)";
        break;
      default:
        why = info < 0 ? "illegal value of argument " + std::to_string(-info) : "";
    }
    throw NumericalError("solve_care: SLICOT SB02MD failed with INFO = " + std::to_string(info) +
                         (why.empty() ? "" : ": " + why));
  }
  for (int k = 0; k < n; ++k) {
    if (!(wr[static_cast<std::size_t>(k)] < 0.0)) {
      throw NumericalError(
          "solve_care: SB02MD returned a non-stabilising solution "
          "(closed-loop eigenvalue " +
          num(wr[static_cast<std::size_t>(k)]) + " + " + num(wi[static_cast<std::size_t>(k)]) + "i)");
    }
  }
  return {q, rcond};
}

}  // namespace

CareSolution solve_care(const MatrixXd& A, const MatrixXd& G, const MatrixXd& Q) {
  const Eigen::Index n = A.rows();
  if (n < 1) throw std::invalid_argument("solve_care: A is empty");
  require_square(A, n, "A");
  require_square(G, n, "G");
  require_square(Q, n, "Q");

  // Symmetric copies from the upper triangles (what SB02MD reads with UPLO='U').
  const MatrixXd Gs = G.triangularView<Eigen::Upper>().toDenseMatrix() +
                      G.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().transpose();
  const MatrixXd Qs = Q.triangularView<Eigen::Upper>().toDenseMatrix() +
                      Q.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().transpose();

  const VectorXd t = hamiltonian_balance(A, Gs, Qs);
  const VectorXd t_inv = t.cwiseInverse();
  const MatrixXd Az = t_inv.asDiagonal() * A * t.asDiagonal();
  const MatrixXd Gz = t_inv.asDiagonal() * Gs * t_inv.asDiagonal();
  const MatrixXd Qz = t.asDiagonal() * Qs * t.asDiagonal();

  RawSolution raw = call_sb02md(Az, Gz, Qz, 'G');
  MatrixXd P = t_inv.asDiagonal() * raw.P * t_inv.asDiagonal();
  P = 0.5 * (P + P.transpose()).eval();
  if (!P.allFinite()) throw NumericalError("solve_care: SB02MD returned non-finite P");

  const double res = relative_residual(A, Gs, Qs, P);
  if (!(res <= kCareResidualTolerance)) {
    throw NumericalError("solve_care: relative Riccati residual " + num(res) + " exceeds tolerance " +
                         num(kCareResidualTolerance));
  }

  // Positive definiteness: Cholesky (insensitive to the diagonal scaling of P).
  Eigen::LLT<MatrixXd> llt(P);
  if (llt.info() != Eigen::Success) {
    // Report the eigenvalue of the scaled matrix Tᵀ P T (its sign is what matters
    // and it is meaningful for badly scaled P) together with the unscaled one.
    const MatrixXd Pz = t.asDiagonal() * P * t.asDiagonal();
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(P, Eigen::EigenvaluesOnly);
    Eigen::SelfAdjointEigenSolver<MatrixXd> esz(Pz, Eigen::EigenvaluesOnly);
    throw NumericalError("solve_care: P not positive definite (min eigenvalue " + num(es.eigenvalues().minCoeff()) +
                         ", of the balanced Tᵀ P T " + num(esz.eigenvalues().minCoeff()) + ")");
  }
  return {P, res, raw.rcond};
}

CareSolution solve_care(const MatrixXd& A, const MatrixXd& B, const MatrixXd& R, const MatrixXd& Q) {
  if (B.rows() != A.rows()) {
    throw std::invalid_argument("solve_care: B has " + std::to_string(B.rows()) + " rows, A has " +
                                std::to_string(A.rows()));
  }
  require_square(R, B.cols(), "R");
  if (!B.allFinite()) throw std::invalid_argument("solve_care: B has non-finite entries");
  Eigen::LLT<MatrixXd> llt(0.5 * (R + R.transpose()));
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("solve_care: R is not symmetric positive definite");
  }
  const MatrixXd RinvBt = llt.solve(B.transpose());
  MatrixXd G = B * RinvBt;
  G = 0.5 * (G + G.transpose()).eval();
  return solve_care(A, G, Q);
}

}  // namespace pztsim
