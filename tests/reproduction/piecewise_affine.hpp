#pragma once
// An independent simulator for piecewise-affine closed loops, used as the reference
// for the paper's loops: in each mode m the dynamics are ẋ = A_m x + b_m, solved
// exactly with the matrix exponential of the augmented matrix [[A_m, b_m], [0, 0]];
// mode changes are located by scanning the exact solution on a fine time grid and
// bisecting each sign change of the guard functions to 1e-15 s. It shares no code
// with pztsim's simulator, its integrators or its event machinery.
#include <Eigen/Dense>
#include <functional>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

namespace pztsim::reference {

struct PiecewiseAffine {
  /// Dynamics of mode m: ẋ = A x + b.
  std::function<void(int mode, Eigen::MatrixXd& A, Eigen::VectorXd& b)> dynamics;
  /// Guard values in mode m at x; a sign change of any entry ends the mode.
  std::function<Eigen::VectorXd(int mode, const Eigen::VectorXd& x)> guards;
  /// The mode entered after guard `g` changed sign at x.
  std::function<int(int mode, int g, const Eigen::VectorXd& x)> next_mode;
};

struct Sample {
  double t;
  Eigen::VectorXd x;
  int mode;
};

struct Switch {
  double t;
  int from, to;
  Eigen::VectorXd x;
};

class ExactSolver {
 public:
  ExactSolver(PiecewiseAffine sys, double scan_dt) : sys_(std::move(sys)), scan_(scan_dt) {}

  /// Runs from x0 in mode m0 to t_end, returning the state at every grid time k·dt.
  std::vector<Sample> run(Eigen::VectorXd x0, int m0, double t_end, double dt) {
    std::vector<Sample> out;
    double t = 0;
    Eigen::VectorXd x = x0;
    int m = m0;
    set_mode(m);
    long k = 0;
    out.push_back({0.0, x, m});
    k = 1;
    int guard_count = 0;
    while (t < t_end - 1e-15) {
      const double t_next_grid = std::min(static_cast<double>(k) * dt, t_end);
      // Scan in sub-steps for a guard sign change.
      bool switched = false;
      double ta = t;
      Eigen::VectorXd ga = sys_.guards(m, x);
      while (ta < t_next_grid - 1e-18) {
        const double tb = std::min(ta + scan_, t_next_grid);
        const Eigen::VectorXd xb = propagate(x, tb - t);
        const Eigen::VectorXd gb = sys_.guards(m, xb);
        int g = -1;
        for (int i = 0; i < ga.size(); ++i)
          if ((ga[i] > 0) != (gb[i] > 0) && ga[i] != 0) g = (g < 0 ? i : g);
        if (g >= 0) {
          // Bisect: find the earliest sign change among all guards in [ta, tb].
          double lo = ta, hi = tb;
          for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
            const double mid = 0.5 * (lo + hi);
            const Eigen::VectorXd gm = sys_.guards(m, propagate(x, mid - t));
            bool changed = false;
            for (int i = 0; i < ga.size(); ++i) changed |= (ga[i] > 0) != (gm[i] > 0) && ga[i] != 0;
            if (changed) hi = mid; else lo = mid;
          }
          const Eigen::VectorXd xs = propagate(x, hi - t);
          const Eigen::VectorXd gs = sys_.guards(m, xs);
          for (int i = 0; i < ga.size(); ++i)
            if ((ga[i] > 0) != (gs[i] > 0) && ga[i] != 0) { g = i; break; }
          const int m2 = sys_.next_mode(m, g, xs);
          switches.push_back({hi, m, m2, xs});
          t = hi;
          x = xs;
          m = m2;
          set_mode(m);
          switched = true;
          if (++guard_count > 100000) return out;
          break;
        }
        ta = tb;
        ga = gb;
      }
      if (switched) continue;
      x = propagate(x, t_next_grid - t);
      t = t_next_grid;
      out.push_back({t, x, m});
      ++k;
    }
    return out;
  }

  /// The exact state at time s after the current mode's start point x.
  Eigen::VectorXd propagate(const Eigen::VectorXd& x, double s) const {
    const int n = static_cast<int>(x.size());
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 1, n + 1);
    M.topLeftCorner(n, n) = A_ * s;
    M.topRightCorner(n, 1) = b_ * s;
    const Eigen::MatrixXd E = M.exp();
    return E.topLeftCorner(n, n) * x + E.topRightCorner(n, 1);
  }

  std::vector<Switch> switches;

 private:
  void set_mode(int m) { sys_.dynamics(m, A_, b_); }
  PiecewiseAffine sys_;
  double scan_;
  Eigen::MatrixXd A_;
  Eigen::VectorXd b_;
};

/// Settling time of samples (t, e) against band δ with linear interpolation of the
/// last entry into the band; NaN when the last sample is outside.
inline double settling_time(const std::vector<double>& t, const std::vector<double>& e, double band) {
  if (std::abs(e.back()) > band) return std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = e.size(); i-- > 0;)
    if (std::abs(e[i]) > band) {
      const double a = std::abs(e[i]), b = std::abs(e[i + 1]);
      return t[i] + (t[i + 1] - t[i]) * (a - band) / (a - b);
    }
  return t.front();
}

}  // namespace pztsim::reference
