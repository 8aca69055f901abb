#include "core/exact_integrator.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "core/error.hpp"
#include "core/guard_crossing.hpp"
#include "core/mode_map.hpp"

namespace pztsim {

int first_non_affine_block(const Diagram& diagram) {
  for (int b = 0; b < diagram.num_blocks(); ++b)
    if (!diagram.block(b).affine_between_events()) return b;
  return -1;
}

namespace {

constexpr double kTimeScale = 1e-3;  ///< τ_s, s: the time difference that reads c = ∂f/∂t

class ExactIntegrator final : public Integrator {
 public:
  ExactIntegrator(HybridSystem& system, const SolverOptions& options)
      : sys_(system),
        n_(system.size()),
        nx_(system.diagram().num_states()),
        ng_(system.num_guards()),
        m_(n_ + 2),
        options_(options),
        scale_(system.abs_tolerances(1.0)),
        dir_(system.directions()),
        M_(Eigen::MatrixXd::Zero(m_, m_)),
        z_(m_),
        zt_(m_),
        z_root_(m_),
        z_loc_(m_),
        x0_(n_),
        xt_(n_),
        f0_(n_),
        fi_(n_),
        g_lo_(ng_),
        g_hi_(ng_),
        g_tmp_(ng_) {
    if (const int b = first_non_affine_block(system.diagram()); b >= 0) {
      const Block& blk = system.diagram().block(b);
      throw SimulationError("solver exact: block '" + blk.name() + "' (" + blk.kind() +
                            ") is not affine between events; the exact solver takes loops of linear blocks, "
                            "saturations and switching controllers only: use cvode or odeint");
    }
  }

  void restart(double t, const double* x) override {
    t0_ = t;
    for (int i = 0; i < n_; ++i) x0_[i] = i < nx_ ? x[i] : 0.0;
    // f₀, the columns of A and c (see the header).
    // M is formed in scaled coordinates, w̃_i = w_i / s_i and s̃ = s / τ_s, so that
    // its entries are of the sizes of the states' own rates: the exponential's
    // rounding is relative to ‖M h‖, and unscaled, a state of 1e-12 (an integral of
    // the error) would drown in the rounding of one of 1e6 (a plant's a1).
    // The same probes give the map of the signals and guards over the mode (core/mode_map.hpp).
    sys_.rhs(t, x0_.data(), f0_.data());
    if (ng_ > 0) maps_.begin(t, x0_.data());
    M_.setZero();
    for (int j = 0; j < n_; ++j) {
      xt_ = x0_;
      xt_[j] += scale_[j];
      sys_.rhs(t, xt_.data(), fi_.data());
      for (int i = 0; i < n_; ++i) M_(i, j) = (fi_[i] - f0_[i]) / scale_[i];
      if (ng_ > 0 && j < nx_) maps_.probe(j, t, xt_.data(), xt_[j] - x0_[j]);
    }
    sys_.rhs(t + kTimeScale, x0_.data(), fi_.data());
    for (int i = 0; i < n_; ++i) {
      M_(i, n_) = (fi_[i] - f0_[i]) / scale_[i];
      M_(i, n_ + 1) = f0_[i] / scale_[i];
    }
    M_(n_, n_ + 1) = 1.0 / kTimeScale;
    rhs_evals_ += n_ + 2;
    if (ng_ > 0) {
      maps_.probe(nx_, t + kTimeScale, x0_.data(), (t + kTimeScale) - t);
      maps_.finish();
      ++rhs_evals_;  // the map's test point
    }
    // h_max from the spectral radius of A.
    h_max_ = std::numeric_limits<double>::infinity();
    if (ng_ > 0) {
      const Eigen::MatrixXd A = M_.topLeftCorner(n_, n_);  // similar to A: the same eigenvalues
      const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
      if (rho > 0 && std::isfinite(rho)) h_max_ = 0.5 / rho;
    }
    if (options_.max_step > 0) h_max_ = std::min(h_max_, options_.max_step);
    for (auto& e : cache_) e.h = -1.0;
    z_.setZero();
    z_[m_ - 1] = 1.0;
    t_ = t;
    if (ng_ > 0) guards_at(z_, t_, g_lo_);
    ++restarts_;
  }

  Outcome advance(double target, double stop, double* x, int* roots) override {
    const double t_end = std::min(target, stop);
    long steps_here = 0;
    while (t_ < t_end) {
      if (++steps_here > options_.max_steps)
        throw SimulationError("exact: more than " + std::to_string(options_.max_steps) + " steps before t = " +
                                  std::to_string(target) + " s (h_max = " + std::to_string(h_max_) + " s)",
                              FailureReason::too_many_steps);
      double t_next = t_ + h_max_;
      if (!(t_next < t_end) || same_instant(t_next, t_end)) t_next = t_end;
      const double h = t_next - t_;
      multiply(exponential(h), z_, zt_);
      zt_[n_] = (t_next - t0_) / kTimeScale;
      ++steps_;
      if (ng_ > 0) {
        if (maps_.signals_mapped()) {
          // The guards of the mode's map; a crossing they show is confirmed on an
          // evaluation of the diagram, which then decides (core/mode_map.hpp).
          mapped_guards_at(zt_, t_next, g_hi_);
          if (any_crossing()) guards_at(zt_, t_next, g_hi_);
        } else {
          guards_at(zt_, t_next, g_hi_);
        }
        double t_root = 0;
        if (any_crossing() && find_root(h, t_root, roots)) {
          z_ = z_root_;
          t_ = t_root;
          guards_at(z_, t_, g_lo_);
          state_out(z_, x);
          return {t_, true};
        }
        std::swap(g_lo_, g_hi_);
        maps_.step_taken();
      }
      z_.swap(zt_);
      t_ = t_next;
    }
    state_out(z_, x);
    return {t_, false};
  }

  void collect_stats(SimulationStats& s) override {
    s.steps += steps_;
    s.rhs_evals += rhs_evals_;
    s.root_evals += root_evals_;
    s.mapped_signals += mapped_signals_;
    s.mapped_guards += mapped_guards_;
    steps_ = rhs_evals_ = root_evals_ = mapped_signals_ = mapped_guards_ = 0;
  }

 private:
  /// e^{M h}, cached for the step lengths in use (the grid step, a tick interval,
  /// h_max): two lengths within 1e-13 relative share one exponential; the time
  /// component is set from the clock after each step, so no drift accumulates. The
  /// entry used last is tried first: within an output interval every step but the
  /// last has the same length.
  const Eigen::MatrixXd& exponential(double h) {
    const auto same = [h](const Entry& e) { return e.h > 0 && std::abs(e.h - h) <= 1e-13 * h; };
    if (same(cache_[last_])) return cache_[last_].E;
    for (std::size_t i = 0; i < cache_.size(); ++i)
      if (same(cache_[i])) {
        last_ = i;
        return cache_[i].E;
      }
    last_ = next_++ % cache_.size();
    Entry& e = cache_[last_];
    e.h = h;
    e.E = (M_ * h).exp();
    return e.E;
  }

  /// out = E z for the small m × m matrices of these loops (m = states + 2), without
  /// the set-up of a general matrix-vector product: unrolled for m ≤ 8, the columns
  /// summed in order.
  void multiply(const Eigen::MatrixXd& E, const Eigen::VectorXd& z, Eigen::VectorXd& out) const {
    switch (m_) {
      case 3:
        return multiply_fixed<3>(E.data(), z.data(), out.data());
      case 4:
        return multiply_fixed<4>(E.data(), z.data(), out.data());
      case 5:
        return multiply_fixed<5>(E.data(), z.data(), out.data());
      case 6:
        return multiply_fixed<6>(E.data(), z.data(), out.data());
      case 7:
        return multiply_fixed<7>(E.data(), z.data(), out.data());
      case 8:
        return multiply_fixed<8>(E.data(), z.data(), out.data());
      default:
        break;
    }
    const double* e = E.data();
    double* __restrict o = out.data();
    const double z0 = z[0];
    for (int i = 0; i < m_; ++i) o[i] = e[i] * z0;
    for (int j = 1; j < m_; ++j) {
      const double zj = z[j];
      const double* __restrict col = e + static_cast<std::ptrdiff_t>(j) * m_;
      for (int i = 0; i < m_; ++i) o[i] += col[i] * zj;
    }
  }
  template <int M>
  static void multiply_fixed(const double* __restrict e, const double* __restrict z, double* __restrict o) {
    double acc[M];
    for (int i = 0; i < M; ++i) acc[i] = e[i] * z[0];
    for (int j = 1; j < M; ++j)
      for (int i = 0; i < M; ++i) acc[i] += e[j * M + i] * z[j];
    for (int i = 0; i < M; ++i) o[i] = acc[i];
  }

  /// Whether some guard changed sign between the step's ends in a direction it
  /// accepts (the common case, none, costs one pass and no writes).
  bool any_crossing() const {
    for (int k = 0; k < ng_; ++k)
      if (crossing(k, g_lo_[k], g_hi_[k]) != 0) return true;
    return false;
  }

  /// The guards at z from the mode's map (core/mode_map.hpp), the signals too.
  void mapped_guards_at(const Eigen::VectorXd& z, double t, std::vector<double>& g) {
    for (int i = 0; i < nx_; ++i) {
      w_[i] = z[i] * scale_[i];
      xt_[i] = x0_[i] + w_[i];
    }
    w_[nx_] = t - t0_;
    ++mapped_signals_;
    if (maps_.guards_mapped()) ++mapped_guards_;
    maps_.guards(w_.data(), t, xt_.data(), g.data());
    ++root_evals_;
  }

  void state_out(const Eigen::VectorXd& z, double* x) const {
    for (int i = 0; i < nx_; ++i) x[i] = x0_[i] + z[i] * scale_[i];
  }
  void guards_at(const Eigen::VectorXd& z, double t, std::vector<double>& g) {
    for (int i = 0; i < n_; ++i) xt_[i] = x0_[i] + z[i] * scale_[i];
    sys_.guards(t, xt_.data(), g.data());
    ++root_evals_;
  }
  int crossing(int k, double a, double b) const { return guard_crossing(dir_[k], a, b); }
  /// The state at t_ + τ on the exact solution from z_.
  void state_at(double tau, Eigen::VectorXd& z) {
    multiply((M_ * tau).exp(), z_, z);
    z[n_] = (t_ + tau - t0_) / kTimeScale;
  }
  /// The earliest crossing within the step (t_, t_ + h]: its time on the far side in
  /// t_root and its state in z_root_, every guard crossed by then in roots.
  bool find_root(double h, double& t_root, int* roots) {
    double best = std::numeric_limits<double>::infinity();
    dirs_.assign(static_cast<std::size_t>(ng_), 0);
    for (int k = 0; k < ng_; ++k) {
      const int d = crossing(k, g_lo_[k], g_hi_[k]);
      if (d == 0) continue;
      dirs_[k] = d;
      best = std::min(best, locate(k, h));
    }
    if (!std::isfinite(best)) return false;
    if (best == h) {
      z_root_ = zt_;
    } else {
      state_at(best, z_root_);
    }
    guards_at(z_root_, t_ + best, g_tmp_);
    for (int k = 0; k < ng_; ++k) {
      roots[k] = 0;
      if (dirs_[k] != 0 && crossing(k, g_lo_[k], g_tmp_[k]) == dirs_[k]) roots[k] = dirs_[k];
    }
    t_root = best == h ? t_ + h : t_ + best;
    return true;
  }
  /// The crossing of guard k on τ ∈ (0, h] of the exact solution (core/guard_crossing.hpp).
  double locate(int k, double h) {
    const auto guard = [&](double c) {
      state_at(c, z_loc_);
      guards_at(z_loc_, t_ + c, g_loc_);
      return g_loc_[k];
    };
    return locate_crossing(guard, dir_[k], 0.0, g_lo_[k], h, g_hi_[k], t_);
  }

  struct Entry {
    double h = -1.0;
    Eigen::MatrixXd E;
  };

  HybridSystem& sys_;
  int n_, nx_, ng_, m_;
  SolverOptions options_;
  std::vector<double> scale_;
  std::vector<int> dir_;
  Eigen::MatrixXd M_;
  Eigen::VectorXd z_, zt_, z_root_, z_loc_;
  std::vector<double> x0_, xt_, f0_, fi_;
  std::vector<double> g_lo_, g_hi_, g_tmp_;
  std::vector<double> g_loc_ = std::vector<double>(static_cast<std::size_t>(ng_));
  std::vector<int> dirs_;
  ModeMap maps_{sys_, scale_, kTimeScale};
  std::vector<double> w_ = std::vector<double>(static_cast<std::size_t>(nx_) + 1);  ///< the map's [x − x₀; t − t₀]
  std::array<Entry, 4> cache_;
  std::size_t next_ = 0, last_ = 0;
  double t0_ = 0.0, t_ = 0.0, h_max_ = 0.0;
  long steps_ = 0, rhs_evals_ = 0, root_evals_ = 0, restarts_ = 0, mapped_signals_ = 0, mapped_guards_ = 0;
};

}  // namespace

std::unique_ptr<Integrator> make_exact_integrator(HybridSystem& system, const SolverOptions& options) {
  return std::make_unique<ExactIntegrator>(system, options);
}

}  // namespace pztsim
