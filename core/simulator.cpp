#include "core/simulator.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <memory>
#include <sstream>

#include "core/checks.hpp"
#include "core/cvode_integrator.hpp"
#include "core/error.hpp"
#include "core/exact_integrator.hpp"
#include "core/hybrid_system.hpp"
#include "core/interrupt.hpp"
#include "core/odeint_integrator.hpp"

namespace pztsim {

bool SolverOptions::validate(std::string* error) const {
  // The first rule broken, in the form of core/checks.hpp. The value and the rule are
  // written out only for a broken rule: every run checks its options.
  std::string why;
  const auto check = [&](bool ok, const char* name, const auto& value, const auto& rule) {
    if (why.empty() && !ok) why = violation_message("SolverOptions", name, value(), rule());
  };
  const auto positive = [&](const char* name, double x) {
    check(
        x > 0.0 && std::isfinite(x), name, [x] { return value_text(x); },
        [name] { return std::string(name) + " > 0 (finite)"; });
  };
  const auto at_least_one = [&](const char* name, long x) {
    check(
        x >= 1, name, [x] { return std::to_string(x); }, [name] { return std::string(name) + " >= 1"; });
  };
  check(
      method == SolverMethod::cvode || method == SolverMethod::odeint || method == SolverMethod::exact, "method",
      [this] { return std::to_string(static_cast<int>(method)); },
      [] { return std::string("method is SolverMethod::cvode, SolverMethod::odeint or SolverMethod::exact"); });
  positive("rtol", rtol);
  positive("atol_scale", atol_scale);
  check(
      max_step >= 0.0 && std::isfinite(max_step), "max_step", [this] { return value_text(max_step); },
      [] { return std::string("max_step >= 0 (finite; 0: no limit)"); });
  at_least_one("max_steps", max_steps);
  at_least_one("chatter_max_events", chatter_max_events);
  positive("chatter_window", chatter_window);
  check(
      chatter_policy == ChatterPolicy::Error || chatter_policy == ChatterPolicy::Latch, "chatter_policy",
      [this] { return std::to_string(static_cast<int>(chatter_policy)); },
      [] { return std::string("chatter_policy is ChatterPolicy::Error or ChatterPolicy::Latch"); });
  if (why.empty()) return true;
  if (error != nullptr) *error = why;
  return false;
}

namespace {

struct Clock {
  double period;
  std::int64_t next_k;  ///< index of the next tick not yet applied
  double next_time() const { return static_cast<double>(next_k) * period; }
};

class Driver {
 public:
  Driver(const Diagram& dg, Context ctx, double t_end, double grid_dt, const SolverOptions& opt, Observer* obs)
      : dg_(dg),
        ctx_(std::move(ctx)),
        t_end_(t_end),
        dt_(grid_dt),
        opt_(opt),
        obs_(obs),
        sys_(dg_, ctx_.d, ctx_.signals) {
    if (std::string why; !opt.validate(&why)) throw SimulationError("simulate: " + why);
    if (!dg_.finalized()) throw SimulationError("simulate: the diagram is not finalized");
    if (!(t_end > 0.0) || !std::isfinite(t_end)) throw SimulationError("simulate: t_end must be a finite time > 0 s");
    if (!(grid_dt > 0.0) || !std::isfinite(grid_dt))
      throw SimulationError("simulate: the output grid step must be > 0 s");
    if (static_cast<int>(ctx_.x.size()) != dg_.num_states() || static_cast<int>(ctx_.d.size()) != dg_.num_discrete() ||
        static_cast<int>(ctx_.signals.size()) != dg_.num_signals())
      throw SimulationError("simulate: the context does not match the diagram");
    for (int b = 0; b < dg_.num_blocks(); ++b) {
      const double ts = dg_.block(b).sample_period();
      if (ts <= 0) continue;
      bool known = false;
      for (const auto& c : clocks_) known |= (c.period == ts);
      if (!known) clocks_.push_back({ts, 0});
    }
    roots_.assign(std::max(1, dg_.num_guards()), 0);
    directions_ = sys_.directions();
    switch (opt.method) {
      case SolverMethod::cvode:
        integ_ = make_cvode_integrator(sys_, opt);
        break;
      case SolverMethod::odeint:
        integ_ = make_odeint_integrator(sys_, opt);
        break;
      case SolverMethod::exact:
        integ_ = make_exact_integrator(sys_, opt);
        break;
    }
  }

  SimulationResult run() {
    ctx_.t = 0.0;
    evaluate_all();
    refresh_modes();
    apply_due_ticks();
    sample(SampleKind::Grid);
    std::int64_t j = 1;
    restart();

    while (!same_instant(ctx_.t, t_end_) && ctx_.t < t_end_) {
      // A safe point: nothing of this step is done yet.
      throw_if_interrupted();
      double t_grid = static_cast<double>(j) * dt_;
      if (t_grid > t_end_ || same_instant(t_grid, t_end_)) t_grid = t_end_;
      const double t_tick = next_tick();
      double t_stop = std::min(t_tick, t_end_);
      if (same_instant(t_stop, t_end_)) t_stop = t_end_;
      double target = std::min(t_grid, t_stop);
      if (same_instant(target, t_stop)) target = t_stop;

      const auto out = integ_->advance(target, t_stop, ctx_.x.data(), roots_.data());
      ctx_.t = out.t;
      signals_t_ = kStale;  // x moved
      EventEffect effect;
      bool sampled_pair = false;
      if (out.root) {
        evaluate_here();
        sample(SampleKind::EventBefore);
        effect |= apply_guards();
        sampled_pair = true;
      }
      const bool at_tick = same_instant(ctx_.t, t_tick);
      if (at_tick) {
        ctx_.t = t_tick;
        // The integrator stopped here: bring the signals up to date before the
        // sampled blocks read them (after an event they already are).
        if (!out.root) evaluate_here();
        effect |= apply_due_ticks();
      }
      // After a tick alone, apply_due_ticks() has just refreshed the modes: a pass that
      // changed nothing would change nothing again (every block would see the same t,
      // x, d and inputs), and its effect is in `effect` already.
      if (out.root || (at_tick && !clean_refresh_)) effect |= refresh_modes();
      if (sampled_pair) sample(SampleKind::EventAfter);
      if (same_instant(ctx_.t, t_grid)) {
        if (!sampled_pair) {
          ctx_.t = t_grid;
          if (!at_tick) evaluate_here(true);
          sample(SampleKind::Grid);
        }
        ++j;
      }
      if (effect.vector_field_changed || effect.state_reset || (out.root && at_tick)) {
        restart();
        ++stats_.restarts;
      }
    }
    // A restart at the end may have evaluated the diagram elsewhere (its probes and
    // the exact solver's differences): the result holds the signals of the end state.
    evaluate_here();
    integ_->collect_stats(stats_);
    return {std::move(ctx_), stats_, std::move(warnings_)};
  }

 private:
  /// The signals at the integrator's stopping point: the evaluation of its last guard
  /// check when that was at this very (t, x, d) (the system evaluates into ctx_.signals),
  /// else a fresh one (bitwise the same). With `approximate_ok` (a grid sample, which
  /// only records them) the exact backend's affine map of the signals counts too: equal
  /// to the evaluation to rounding (HybridSystem::adopt_approximate).
  void evaluate_here(bool approximate_ok = false) {
    if (!sys_.holds_signals_at(ctx_.t, ctx_.x.data(), approximate_ok)) evaluate_complete();
    signals_t_ = ctx_.t;
  }

  /// Every output at the current (t, x, d).
  void evaluate_all() {
    evaluate_complete();
    signals_t_ = ctx_.t;
  }

  /// A complete evaluation into ctx_.signals, which the system then knows as its own
  /// (it shares the vector).
  void evaluate_complete() {
    sys_.invalidate();
    dg_.evaluate(ctx_);
    sys_.adopt(ctx_.t, ctx_.x.data());
  }

  /// The signals after a handler changed block b's x or d alone. When they were
  /// complete at bitwise this t (signals_t_: every evaluation sets it, the integrator's
  /// moves of x clear it), only b and the blocks after it in evaluation order change
  /// (Diagram::evaluate_from, bitwise the full evaluation); else all are evaluated.
  void evaluate_after(int b) {
    sys_.invalidate();
    if (std::bit_cast<std::uint64_t>(signals_t_) == std::bit_cast<std::uint64_t>(ctx_.t))
      dg_.evaluate_from(b, ctx_);
    else
      dg_.evaluate(ctx_);
    sys_.adopt(ctx_.t, ctx_.x.data());
    signals_t_ = ctx_.t;
  }

  double next_tick() const {
    double t = std::numeric_limits<double>::infinity();
    for (const auto& c : clocks_) t = std::min(t, c.next_time());
    return t;
  }

  /// Restarts the integrator at the current instant. Guards that are exactly zero
  /// there are probed first: a root finder takes a guard's sign from just after the
  /// start and so never sees such a guard leave zero. Each one is evaluated at
  /// t + δ on the Euler predictor x + δ f(t, x) (δ = 10⁻⁶ of the grid step); one that
  /// has left zero in an accepted direction is applied as an event at this instant.
  /// A guard is probed once per instant, so a handler that leaves it at zero cannot
  /// loop.
  void restart() {
    std::vector<int> probed;
    for (int round = 0; round <= dg_.num_guards(); ++round) {
      if (!probe_zero_guards(probed)) break;
      evaluate_all();
      sample(SampleKind::EventBefore);
      apply_guards();
      refresh_modes();
      sample(SampleKind::EventAfter);
    }
    integ_->restart(ctx_.t, ctx_.x.data());
    signals_t_ = kStale;  // the probes and the restart evaluated the diagram elsewhere
  }

  /// Fills roots_ with the zero guards that leave zero in an accepted direction.
  bool probe_zero_guards(std::vector<int>& probed) {
    const int ng = dg_.num_guards();
    if (ng == 0) return false;
    guard_buf_.resize(ng);
    sys_.guards(ctx_.t, ctx_.x.data(), guard_buf_.data());
    std::vector<int> zero;
    for (int i = 0; i < ng; ++i)
      if (guard_buf_[i] == 0.0 && !sys_.masked(i) && std::find(probed.begin(), probed.end(), i) == probed.end())
        zero.push_back(i);
    if (zero.empty()) return false;
    const double delta = 1e-6 * dt_;
    std::vector<double> xdot(static_cast<std::size_t>(sys_.size())), x1 = ctx_.x;
    sys_.rhs(ctx_.t, ctx_.x.data(), xdot.data());
    for (std::size_t i = 0; i < x1.size(); ++i) x1[i] += delta * xdot[i];
    sys_.guards(ctx_.t + delta, x1.data(), guard_buf_.data());
    std::fill(roots_.begin(), roots_.end(), 0);
    bool any = false;
    for (int i : zero) {
      probed.push_back(i);
      const int d = guard_buf_[i] > 0 ? 1 : (guard_buf_[i] < 0 ? -1 : 0);
      if (d != 0 && (directions_[i] == 0 || directions_[i] == d)) {
        roots_[i] = d;
        any = true;
      }
    }
    return any;
  }

  void sample(SampleKind kind) {
    if (obs_) obs_->sample(dg_, ctx_, kind);
  }

  MutVec x_of(int b) { return {ctx_.x.data() + dg_.state_offset(b), dg_.block(b).states().size()}; }
  /// Block b's discrete state, for a handler to write (the evaluation cache then
  /// compares d again).
  MutVec d_of(int b) {
    sys_.discrete_may_change();
    return {ctx_.d.data() + dg_.discrete_offset(b), dg_.block(b).discrete_states().size()};
  }

  EventEffect apply_guards() {
    EventEffect effect;
    for (int b : dg_.order()) {
      const Block& blk = dg_.block(b);
      const int off = dg_.guard_offset(b);
      for (std::size_t k = 0; k < blk.guards().size(); ++k) {
        const int dir = roots_[off + k];
        if (dir == 0 || sys_.masked(off + static_cast<int>(k))) continue;
        if (obs_) obs_->guard_event(dg_, ctx_, b, static_cast<int>(k), dir);
        ++stats_.guard_events;
        effect |=
            blk.on_guard(static_cast<int>(k), dir, ctx_.t, x_of(b), d_of(b), dg_.inputs_of(b, ctx_.signals.data()));
        evaluate_all();
        check_chatter(b, static_cast<int>(k));
      }
    }
    return effect;
  }

  EventEffect apply_due_ticks() {
    EventEffect effect;
    const double t = ctx_.t;
    bool any = false;
    for (auto& c : clocks_) {
      if (!same_instant(c.next_time(), t) && c.next_time() > t) continue;
      any = true;
      for (int b : dg_.order()) {
        const Block& blk = dg_.block(b);
        if (blk.sample_period() != c.period) continue;
        const Snapshot before = snapshot(b, true);
        effect |= blk.on_tick(c.next_k, t, x_of(b), d_of(b), dg_.inputs_of(b, ctx_.signals.data()));
        if (changed_since(before)) evaluate_after(b);
      }
      ++c.next_k;
      ++stats_.clock_ticks;
    }
    if (any) effect |= refresh_modes();
    return effect;
  }

  EventEffect refresh_modes() {
    EventEffect effect;
    clean_refresh_ = true;
    for (int b : dg_.order()) {
      const Block& blk = dg_.block(b);
      const Snapshot before = snapshot(b, false);
      effect |= blk.refresh_modes(ctx_.t, dg_.x_of(b, ctx_.x.data()), d_of(b), dg_.inputs_of(b, ctx_.signals.data()));
      if (changed_since(before)) {
        evaluate_after(b);
        clean_refresh_ = false;
      }
    }
    return effect;
  }

  /// Outputs are pure functions of (t, x, d, u): after a handler that left block b's
  /// x and d bitwise as they were, the signals are still up to date and need no
  /// evaluation. A snapshot holds b's discrete (and, with `states`, continuous) values.
  struct Snapshot {
    int block;
    bool states;
  };
  Snapshot snapshot(int b, bool states) {
    const MutVec d = d_of(b);
    snap_.assign(d.begin(), d.end());
    if (states) {
      const MutVec x = x_of(b);
      snap_.insert(snap_.end(), x.begin(), x.end());
    }
    return {b, states};
  }
  /// Bitwise equality (a NaN equals itself, −0 differs from +0): "changed nothing".
  static bool same_bits(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
  }
  bool changed_since(const Snapshot& s) {
    const MutVec d = d_of(s.block);
    if (!std::equal(d.begin(), d.end(), snap_.begin(), snap_.begin() + static_cast<std::ptrdiff_t>(d.size()),
                    same_bits))
      return true;
    if (!s.states) return false;
    const MutVec x = x_of(s.block);
    return !std::equal(x.begin(), x.end(), snap_.begin() + static_cast<std::ptrdiff_t>(d.size()), snap_.end(),
                       same_bits);
  }

  void check_chatter(int b, int k) {
    recent_.push_back(ctx_.t);
    while (!recent_.empty() && recent_.front() < ctx_.t - opt_.chatter_window) recent_.pop_front();
    if (static_cast<int>(recent_.size()) <= opt_.chatter_max_events) return;
    const Block& blk = dg_.block(b);
    std::ostringstream msg;
    msg.precision(12);
    msg << "chattering: " << recent_.size() << " guard events within " << opt_.chatter_window << " s (limit "
        << opt_.chatter_max_events << "), last by guard '" << blk.name() << "." << blk.guards()[k].name
        << "' at t = " << ctx_.t << " s; state x = [";
    for (std::size_t i = 0; i < ctx_.x.size(); ++i) msg << (i ? ", " : "") << ctx_.x[i];
    msg << "]";
    if (opt_.chatter_policy == ChatterPolicy::Error) throw SimulationError(msg.str(), FailureReason::chattering);
    sys_.mask_guard(dg_.guard_offset(b) + k);
    warnings_.push_back(msg.str() + "; guard latched (disabled) for the rest of the run");
    recent_.clear();
  }

  const Diagram& dg_;
  Context ctx_;
  double t_end_, dt_;
  SolverOptions opt_;
  Observer* obs_;
  HybridSystem sys_;
  std::unique_ptr<Integrator> integ_;
  std::vector<Clock> clocks_;
  std::vector<int> roots_;
  std::vector<int> directions_;
  std::vector<double> guard_buf_;
  std::vector<double> snap_;    ///< scratch of snapshot()
  bool clean_refresh_ = false;  ///< the last refresh_modes() pass changed no discrete state
  /// The t at which ctx_.signals were last made complete (an evaluation at the current
  /// x and d), kStale after the integrator moved x.
  static constexpr double kStale = std::numeric_limits<double>::quiet_NaN();
  double signals_t_ = kStale;
  std::deque<double> recent_;
  SimulationStats stats_;
  std::vector<std::string> warnings_;
};

}  // namespace

SimulationResult simulate(const Diagram& diagram, Context ctx, double t_end, double grid_dt,
                          const SolverOptions& options, Observer* observer) {
  Driver driver(diagram, std::move(ctx), t_end, grid_dt, options, observer);
  return driver.run();
}

}  // namespace pztsim
