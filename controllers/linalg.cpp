#include "controllers/linalg.hpp"

#include <algorithm>
#include <cmath>

namespace pztsim {

Eigen::VectorXd balance_diagonal(const Eigen::MatrixXd& X) {
  const Eigen::Index n = X.rows();
  Eigen::VectorXd t = Eigen::VectorXd::Ones(n);
  constexpr int kMaxSweeps = 64;
  constexpr int kMaxStep = 64;
  constexpr int kMaxExponent = 400;
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      double col = 0.0, row = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j == i) continue;
        const double cji = X(j, i) * t(i) / t(j);
        const double rij = X(i, j) * t(j) / t(i);
        col += cji * cji;
        row += rij * rij;
      }
      if (!(col > 0.0) || !(row > 0.0) || !std::isfinite(col) || !std::isfinite(row)) continue;
      const int e = std::clamp(static_cast<int>(std::lround(0.25 * std::log2(row / col))), -kMaxStep, kMaxStep);
      if (e != 0 && std::abs(std::ilogb(t(i)) + e) <= kMaxExponent) {
        t(i) = std::ldexp(t(i), e);
        changed = true;
      }
    }
    if (!changed) break;
  }
  return t;
}

double spectral_radius(const Eigen::MatrixXd& X) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(X, false);
  if (es.info() != Eigen::Success) return INFINITY;
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace pztsim
