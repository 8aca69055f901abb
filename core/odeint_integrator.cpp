#include "core/odeint_integrator.hpp"

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.hpp"
#include "core/guard_crossing.hpp"
#include "core/limiting_state.hpp"

namespace pztsim {
namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;
using Stepper = odeint::runge_kutta_dopri5<State>;
using Dense = odeint::dense_output_runge_kutta<odeint::controlled_runge_kutta<Stepper>>;

class OdeintIntegrator final : public Integrator {
 public:
  OdeintIntegrator(HybridSystem& system, const SolverOptions& options)
      : sys_(system),
        n_(system.size()),
        nx_(system.diagram().num_states()),
        ng_(system.num_guards()),
        options_(options),
        scale_(system.abs_tolerances(1.0)),
        dir_(system.directions()),
        z_(n_),
        zt_(n_),
        xt_(n_),
        xg_(n_),
        g_lo_(ng_),
        g_hi_(ng_),
        g_tmp_(ng_) {
    const double max_dt = options.max_step > 0 ? options.max_step : std::numeric_limits<double>::max();
    dense_ = std::make_unique<Dense>(odeint::make_dense_output(options.atol_scale, options.rtol, max_dt, Stepper()));
  }

  void restart(double t, const double* x) override {
    for (int i = 0; i < n_; ++i) z_[i] = (i < nx_ ? x[i] : 0.0) / scale_[i];
    // The first step: the last accepted step before this restart (the time scales of
    // the system do not change at an event or a tick; the error controller shrinks the
    // step if the new vector field needs it), or a small fraction of the time scale
    // at the very first start; the controller grows it. No longer, though, than the
    // step the controller proposed after the first step of the previous restart: the
    // transient that follows a tick or an event (a new held command) is faster than
    // the flow before it, and a first step of the flow's size is mostly rejected
    // (on hifi_table1 a rejection at every second restart, 15 % of all evaluations).
    double h0 = last_dt_ > 0 ? last_dt_ : 1e-9;
    if (first_proposal_ > 0) h0 = std::min(h0, first_proposal_);
    if (options_.max_step > 0) h0 = std::min(h0, options_.max_step);
    dense_->initialize(z_, t, h0);
    first_step_ = true;
    t_lo_ = t;
    guards_at_state(t, z_, g_lo_);
    ++restarts_;
  }

  Outcome advance(double target, double stop, double* x, int* roots) override {
    long steps_here = 0;
    while (true) {
      const double t_cur = dense_->current_time();
      const double t_check = std::min(t_cur, std::min(target, stop));
      bool checked_target = false;  // zt_ and g_lo_ hold the state and guards at target
      if (t_check > t_lo_ && ng_ > 0) {
        interpolate(t_check, zt_);
        guards_at_state(t_check, zt_, g_hi_);
        double t_root = 0;
        if (find_root(t_lo_, t_check, t_root, roots)) {
          interpolate(t_root, zt_);
          guards_at_state(t_root, zt_, g_lo_);
          t_lo_ = t_root;
          unscale(zt_, x);
          return {t_root, true};
        }
        std::swap(g_lo_, g_hi_);
        t_lo_ = t_check;
        checked_target = t_check == target;
      }
      if (t_cur >= target) {
        if (!checked_target) {
          interpolate(target, zt_);
          if (ng_ > 0) guards_at_state(target, zt_, g_lo_);
        }
        t_lo_ = target;
        unscale(zt_, x);
        return {target, false};
      }
      if (++steps_here > options_.max_steps)
        throw SimulationError("odeint: more than " + std::to_string(options_.max_steps) +
                                  " steps before t = " + std::to_string(target) + " s" + limiting_state(),
                              FailureReason::too_many_steps);
      auto sysfn = [this](const State& z, State& dz, double t) { this->rhs_scaled(z, dz, t); };
      try {
        dense_->do_step(sysfn);
      } catch (const odeint::step_adjustment_error& e) {
        // The controller found no step that meets the tolerances (500 tries).
        throw SimulationError(
            "odeint: step failed at t = " + std::to_string(t_cur) + " s: " + e.what() + limiting_state(),
            FailureReason::solver_error);
      }
      ++steps_;
      last_dt_ = dense_->current_time() - dense_->previous_time();
      if (first_step_) first_proposal_ = dense_->current_time_step();
      first_step_ = false;
      if (!std::isfinite(dense_->current_time()) || dense_->current_time() <= t_cur)
        throw SimulationError("odeint: step failed at t = " + std::to_string(t_cur) + " s" + limiting_state(),
                              FailureReason::solver_error);
    }
  }

  void collect_stats(SimulationStats& s) override {
    s.steps += steps_;
    s.rhs_evals += rhs_evals_;
    s.root_evals += root_evals_;
    steps_ = rhs_evals_ = root_evals_ = 0;
  }

 private:
  /// The state that limits the step (core/limiting_state.hpp): one Dormand–Prince
  /// step of the current step size from the current state gives the error estimate
  /// e_i, weighted as Odeint's error checker does, w_i = 1 / (atol_scale + rtol
  /// (|z_i| + h |ż_i|)) on the scaled states z_i = x_i / typical_i. Empty when the
  /// estimate cannot be formed (the vector field fails there: that error is the one
  /// reported by the step itself).
  std::string limiting_state() {
    const double t = dense_->current_time();
    const double h = dense_->current_time_step();
    const State z = dense_->current_state();
    State dz(n_), z1(n_), dz1(n_), err(n_);
    std::vector<double> w(n_);
    try {
      auto sysfn = [this](const State& zz, State& d, double tt) { this->rhs_scaled(zz, d, tt); };
      rhs_scaled(z, dz, t);
      Stepper().do_step(sysfn, z, dz, t, z1, dz1, h, err);
    } catch (const std::exception&) {
      return "";
    }
    for (int i = 0; i < n_; ++i)
      w[i] = 1.0 / (options_.atol_scale + options_.rtol * (std::abs(z[i]) + std::abs(h) * std::abs(dz[i])));
    const int i = largest_weighted(err.data(), w.data(), nx_);
    if (i < 0) return "";
    return step_limit_note(sys_.diagram(), err.data(), w.data(), nx_, i, z[i] * scale_[i],
                           options_.atol_scale * scale_[i]);
  }

  void rhs_scaled(const State& z, State& dz, double t) {
    for (int i = 0; i < n_; ++i) xt_[i] = z[i] * scale_[i];
    sys_.rhs(t, xt_.data(), dz.data());
    for (int i = 0; i < n_; ++i) dz[i] /= scale_[i];
    ++rhs_evals_;
  }
  void interpolate(double t, State& z) const {
    if (t == dense_->current_time())
      z = dense_->current_state();
    else
      dense_->calc_state(t, z);
  }
  void unscale(const State& z, double* x) const {
    for (int i = 0; i < nx_; ++i) x[i] = z[i] * scale_[i];
  }
  void guards_at_state(double t, const State& z, std::vector<double>& g) {
    if (ng_ == 0) return;
    State& xs = xg_;
    for (int i = 0; i < n_; ++i) xs[i] = z[i] * scale_[i];
    sys_.guards(t, xs.data(), g.data());
    ++root_evals_;
  }
  int crossing(int k, double a, double b) const { return guard_crossing(dir_[k], a, b); }
  /// Finds the earliest crossing in (t0, t1]; returns the time on the far side.
  bool find_root(double t0, double t1, double& t_root, int* roots) {
    double best = std::numeric_limits<double>::infinity();
    std::vector<int>& dirs = dirs_;
    dirs.assign(static_cast<std::size_t>(ng_), 0);
    for (int k = 0; k < ng_; ++k) {
      const int d = crossing(k, g_lo_[k], g_hi_[k]);
      if (d == 0) continue;
      dirs[k] = d;
      best = std::min(best, locate(k, t0, g_lo_[k], t1, g_hi_[k]));
    }
    if (!std::isfinite(best)) return false;
    // Report every guard that has crossed by `best` (simultaneous within tolerance).
    interpolate(best, zt_);
    guards_at_state(best, zt_, g_tmp_);
    for (int k = 0; k < ng_; ++k) {
      roots[k] = 0;
      if (dirs[k] != 0 && crossing(k, g_lo_[k], g_tmp_[k]) == dirs[k]) roots[k] = dirs[k];
    }
    t_root = best;
    return true;
  }
  /// The crossing of guard k on the dense output (core/guard_crossing.hpp).
  double locate(int k, double a, double ga, double b, double gb) {
    State& z = z_locate_;
    std::vector<double>& g = g_locate_;
    z.resize(static_cast<std::size_t>(n_));
    g.resize(static_cast<std::size_t>(ng_));
    const auto guard = [&](double c) {
      interpolate(c, z);
      guards_at_state(c, z, g);
      return g[k];
    };
    return locate_crossing(guard, dir_[k], a, ga, b, gb);
  }

  HybridSystem& sys_;
  int n_, nx_, ng_;
  SolverOptions options_;
  std::vector<double> scale_;
  std::vector<int> dir_;
  State z_, zt_, xt_, xg_;
  std::vector<double> g_lo_, g_hi_, g_tmp_;
  // Scratch of find_root and locate, kept so that the step loop does not allocate.
  std::vector<int> dirs_;
  State z_locate_;
  std::vector<double> g_locate_;
  double t_lo_ = 0.0;
  double last_dt_ = 0.0;         ///< the last accepted step, s (0 before the first)
  double first_proposal_ = 0.0;  ///< the step proposed after the first step of the last restart, s
  bool first_step_ = false;      ///< no step taken since the last restart
  std::unique_ptr<Dense> dense_;
  long steps_ = 0, rhs_evals_ = 0, root_evals_ = 0, restarts_ = 0;
};

}  // namespace

std::unique_ptr<Integrator> make_odeint_integrator(HybridSystem& system, const SolverOptions& options) {
  return std::make_unique<OdeintIntegrator>(system, options);
}

}  // namespace pztsim
