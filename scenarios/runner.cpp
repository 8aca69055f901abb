#include "scenarios/runner.hpp"

#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <optional>

#include "controllers/nsc_controller.hpp"
#include "controllers/pid.hpp"
#include "controllers/velocity_estimator.hpp"
#include "core/diagram.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "core/simulator.hpp"
#include "core/text.hpp"
#include "models/paper_plants.hpp"
#include "models/reference.hpp"
#include "models/saturation.hpp"
#include "models/state_space.hpp"
#include "models/transfer_function.hpp"
#include "output/hysteresis.hpp"
#include "output/metrics.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/builtin_types.hpp"
#include "scenarios/design_memo.hpp"
#include "scenarios/registry.hpp"

namespace pztsim::scenario {

std::string run_id(const ControllerSpec& c, const CaseSpec& k) { return c.name + "__" + k.name; }

nsc::DesignModel design_model_of(const NscSpec& spec) {
  const auto& m = spec.design_model;
  if (m.A && m.B && m.C) return {*m.A, m.B->col(0), m.C->row(0)};
  return nsc::companion_model(m.a1, m.a2, m.b_tilde);
}

nsc::DesignModel design_model_for(const Scenario& s, const ControllerSpec& c) {
  if (c.nsc.design_model.fit == "plant") {
    const SecondOrderFit f = fit_design_model(s, c.nsc.design_model);
    return nsc::companion_model(f.a1, f.a2, f.b_tilde);
  }
  return design_model_of(c.nsc);
}

nsc::Design design_for(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  const ControllerType* t = find_controller_type(c.type);
  if (t == nullptr || !t->design)
    throw DesignError("controller '" + c.name + "' is of type " + c.type + ", not nsc or lq");
  return t->design(s, c, k);
}

namespace {

/// The design of an nsc (switching: with interim levels) or lq controller.
nsc::Design state_feedback_design(const Scenario& s, const ControllerSpec& c, const CaseSpec& k, bool switching) {
  const NscSpec& n = c.nsc;
  nsc::DesignSpec spec;
  if (n.Q) {
    spec.Q = *n.Q;
  } else {
    spec.omega = n.omega;
    spec.zeta = n.zeta;
  }
  spec.r = n.r;
  spec.levels_only_zero = !switching;
  if (switching) {
    spec.interim_rho = n.interim_rho;
    spec.interim_count = n.interim_count;
    spec.increase_omega = n.increase_omega;
    spec.rho_margin = n.rho_margin;
    spec.rho_n = n.rho_n;
  }
  spec.warn_only = n.checks == "warn";
  // A case beyond a step: the design for its largest |r| or stair jump (case_design_level;
  // the controller follows r(t) as a sequence of set points, nsc_controller.hpp).
  return memoised_design(design_model_for(s, c), s.plant.u_bar, case_design_level(k), spec);
}

}  // namespace

nsc::Design nsc_design(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  return state_feedback_design(s, c, k, true);
}
nsc::Design lq_design(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  return state_feedback_design(s, c, k, false);
}

std::vector<output::SegmentPlan> segment_plan(const CaseSpec& k) {
  std::vector<output::SegmentPlan> plan;
  if (k.type == "staircase") {
    double t = 0, prev = 0;
    for (std::size_t i = 0; i < k.levels.size(); ++i) {
      const double d = stair_dwell(k, i);
      plan.push_back({"stair", t, t + d, prev, k.levels[i], t, t + d, 0.0});
      t += d;
      prev = k.levels[i];
    }
  } else if (k.type == "triangle") {
    const double th = 0.5 / k.line_rate, cut = k.turnaround * th;
    for (int m = 0; m < 2 * k.lines; ++m) {
      const double a = m * th, b = (m + 1) * th;
      const bool trace = m % 2 == 0;
      plan.push_back({trace ? "trace" : "retrace", a, b, trace ? 0.0 : k.amplitude, trace ? k.amplitude : 0.0, a + cut,
                      b - cut, 0.0});
    }
  } else if (k.type == "sine") {
    const double end = k.cycles / k.frequency;
    plan.push_back({"sine", 0.0, end, 0.0, k.amplitude, k.settle_cycles / k.frequency, end, k.frequency});
  }
  return plan;
}

namespace {

/// Records traces, switch events and online metrics at every sample.
class RunObserver : public Observer {
 public:
  RunObserver(const Diagram& dg, const LoopLayout& lay, output::RunRecord& rec, double step, double band, bool keep,
              double position_limit, std::vector<output::SegmentPlan> plan = {}, bool settle_on_meas = false)
      : lay_(lay),
        rec_(rec),
        metrics_(step, band, present_limits(lay)),
        meas_(settle_on_meas ? std::optional<output::OnlineMetrics>(std::in_place, step, band) : std::nullopt),
        segments_(std::move(plan), band),
        keep_(keep),
        limit_(position_limit) {
    (void)dg;
  }

  static output::Limits present_limits(const LoopLayout& lay) {
    return {lay.clipped.offset >= 0, lay.dac_clipped.offset >= 0, lay.amp_mode >= 0, lay.amp_mode >= 0};
  }

  void sample(const Diagram& dg, const Context& c, SampleKind) override {
    const double y = c.signals[lay_.y.offset];
    if (limit_ > 0 && !(std::abs(y) <= limit_))
      throw SimulationError("the position |y| = " + format_value(std::abs(y)) + " m at t = " + format_value(c.t) +
                                " s exceeds montecarlo.position_limit = " + format_value(limit_) +
                                " m: the loop is unstable",
                            FailureReason::unstable);
    const double r = c.signals[lay_.r.offset];
    const double u = c.signals[lay_.u.offset];
    bool clipped = lay_.clipped.offset >= 0 && c.signals[lay_.clipped.offset] != 0.0;
    output::Limits lim;
    int mode = lay_.mode_fixed;
    // The controller's own saturation (the NSC's sigma_s, the rivals' clip at +-u_bar).
    if (lay_.ctrl_clipped.offset >= 0) clipped = clipped || c.signals[lay_.ctrl_clipped.offset] != 0.0;
    if (lay_.level.offset >= 0) {
      mode = static_cast<int>(c.signals[lay_.level.offset]);
      const double count = c.d[lay_.switch_count];
      while (count > switches_seen_) {
        // The controller keeps its last switch; between two samples there is at most one
        // in continuous time (each is an event with its own samples) and one per tick.
        rec_.events.push_back({c.d[lay_.last_switch_t], static_cast<int>(c.d[lay_.last_switch_from]), mode});
        metrics_.add_switch();
        switches_seen_ += 1.0;
      }
    }
    lim.command = clipped;
    lim.dac = lay_.dac_clipped.offset >= 0 && c.signals[lay_.dac_clipped.offset] != 0.0;
    if (lay_.amp_mode >= 0) {
      const double m = std::abs(c.d[lay_.amp_mode]);
      lim.amp_range = m == 2.0;
      lim.amp_slew = m == 1.0;
    }
    metrics_.add(c.t, y, r, u, lim, lay_.command.offset >= 0 ? c.signals[lay_.command.offset] : u);
    if (meas_) meas_->add(c.t, c.signals[lay_.y_meas.offset], r, u, false);
    if (lay_.ref_segment.offset >= 0) segments_.add(static_cast<int>(c.signals[lay_.ref_segment.offset]), c.t, y, r);
    if (!keep_) return;
    auto& tr = rec_.trace;
    tr.t.push_back(c.t);
    tr.y.push_back(y);
    tr.y_meas.push_back(c.signals[lay_.y_meas.offset]);
    tr.r.push_back(r);
    tr.u.push_back(u);
    tr.mode.push_back(mode);
    if (lay_.v_amp.offset >= 0) tr.v_amp.push_back(c.signals[lay_.v_amp.offset]);
    for (int i = 0; i < lay_.plant_x.width; ++i) tr.x.push_back(c.signals[lay_.plant_x.offset + i]);
    for (int i = 0; i < lay_.xe.width; ++i) tr.xe.push_back(c.signals[lay_.xe.offset + i]);
    (void)dg;
  }

  /// The metrics; with settle_on y_meas the settling judged on y_meas, and the true
  /// position's kept beside it.
  output::Metrics finish() const {
    output::Metrics m = metrics_.finish();
    if (!meas_) return m;
    const output::Metrics on_meas = meas_->finish();
    m.settle_on = "y_meas";
    m.settling_time_true_s = m.settling_time_s;
    m.settled_true = m.settled;
    m.settling_time_s = on_meas.settling_time_s;
    m.settled = on_meas.settled;
    return m;
  }
  std::vector<output::SegmentMetrics> segments() const { return segments_.finish(); }

 private:
  const LoopLayout& lay_;
  output::RunRecord& rec_;
  output::OnlineMetrics metrics_;
  std::optional<output::OnlineMetrics> meas_;  ///< fed y_meas, with settle_on y_meas
  output::SegmentTracker segments_;
  bool keep_;
  double limit_;
  double switches_seen_ = 0;
};

SolverOptions solver_options(const SolverSpec& s) {
  SolverOptions o;
  o.method = s.type;
  o.rtol = s.rtol;
  o.atol_scale = s.atol_scale;
  o.max_step = s.max_step;
  o.max_steps = s.max_steps;
  o.chatter_max_events = s.chatter.max_events;
  o.chatter_window = s.chatter.window;
  o.chatter_policy = s.chatter.policy;
  return o;
}

/// The limit the run ends on ("" for none), nearest the stage first, with a sentence.
std::pair<std::string, std::string> end_limit(const LoopLayout& lay, const Context& c, const output::Metrics& m,
                                              double duration) {
  const auto ms = [](double t) { return format_value(t * 1e3, 4) + " ms"; };
  const std::string of_run = " of the " + ms(duration) + " run";
  if (lay.amp_mode >= 0) {
    const double mode = c.d[lay.amp_mode];
    if (mode == 2.0 || mode == -2.0) {
      const bool low = mode < 0;
      return {low ? "amplifier v_min" : "amplifier v_max",
              std::string("the run ends with the amplifier at its ") + (low ? "lower" : "upper") + " limit " +
                  (low ? "v_min = " + format_value(lay.amp_v_min) : "v_max = " + format_value(lay.amp_v_max)) +
                  " V (on its range limits for " + ms(m.saturated_amp_range_s) + of_run +
                  "): the position it asks for is beyond the stage's travel"};
    }
    if (mode == 1.0 || mode == -1.0)
      return {"amplifier slew", "the run ends with the amplifier at its slew-rate (current) limit (on it for " +
                                    ms(m.saturated_amp_slew_s) + of_run + ")"};
  }
  if (lay.dac_clipped.offset >= 0 && c.signals[lay.dac_clipped.offset] != 0.0)
    return {"DAC range", "the run ends with the DAC at the end of its range (for " + ms(m.saturated_dac_s) + of_run +
                             "): plant.dac.min/max bound the command"};
  bool clipped = lay.clipped.offset >= 0 && c.signals[lay.clipped.offset] != 0.0;
  if (lay.ctrl_clipped.offset >= 0) clipped = clipped || c.signals[lay.ctrl_clipped.offset] != 0.0;
  if (clipped)
    return {"command clip", "the run ends with the command clipped at +-u_bar (clipped for " +
                                ms(m.saturated_command_s) + of_run + ")"};
  return {"", ""};
}

}  // namespace

std::vector<std::string> plausibility_warnings(const Scenario& s, const ControllerSpec& c, const CaseSpec& k) {
  std::vector<std::string> w;
  const auto um = [](double x) { return format_value(x * 1e6, 4) + " um"; };
  if (controller_needs_step(c.type) && k.step != 0 && std::abs(k.step) <= s.settle_band)
    w.push_back("the step of " + format_value(k.step * 1e9, 4) + " nm is not larger than the settling band of +-" +
                format_value(s.settle_band * 1e9, 4) +
                " nm: the run is inside the band from its start and counts as settled at t = 0");
  if (is_stage_chain(s.plant)) {
    const StageChainSpec& ch = s.plant.chain;
    double g = 0;
    for (const auto& mode : ch.flexure.modes) g += mode.gain;
    const double travel = ch.pzt.d * std::max(std::abs(ch.amplifier.v_min), std::abs(ch.amplifier.v_max)) * std::abs(g);
    if (s.plant.u_bar > 10 * travel)
      w.push_back("plant.u_bar = " + format_value(s.plant.u_bar) +
                  " m is more than ten times the stage's reachable "
                  "travel (at most d max|v| = " +
                  um(travel) +
                  "): the command clip never acts; is the unit right "
                  "(e.g. \"12.5 um\")?");
  } else if (s.plant.u_bar > 1e-2) {
    w.push_back("plant.u_bar = " + format_value(s.plant.u_bar) +
                " m is more than 1 cm, far beyond the travel of a "
                "nanopositioning stage: is the unit right (a bare number is in metres; e.g. \"12.5 um\")?");
  }
  return w;
}

namespace {

/// One run; the controller as designed in *designed, or, for nullptr, designed on s.
output::RunRecord run_designed(const Scenario& s, const ControllerSpec& c, const CaseSpec& k, const RunOptions& options,
                               const DesignedController* designed) {
  output::RunRecord rec;
  rec.id = run_id(c, k);
  rec.controller = c.name;
  rec.controller_type = c.type;
  rec.case_name = k.name;
  rec.step_m = k.step;
  rec.case_type = k.type;
  rec.solver = std::string(kSolverMethodNames.name(s.solver.type));
  const auto t0 = std::chrono::steady_clock::now();
  rec.warnings = plausibility_warnings(s, c, k);
  try {
    std::optional<DesignedController> own;
    if (designed == nullptr) designed = &own.emplace(design_controller(s, c, k));
    Diagram dg;
    LoopLayout lay = build_loop(s, *designed, k, dg, rec);
    auto& tr = rec.trace;
    tr.nx = static_cast<std::size_t>(lay.plant_x.width);
    tr.x_names = lay.x_names;
    tr.x_units = lay.x_units;
    tr.nxe = static_cast<std::size_t>(lay.xe.width);
    tr.xe_names = lay.xe_names;
    tr.xe_units = lay.xe_units;
    tr.command_unit = lay.command_unit;
    RunObserver obs(dg, lay, rec, k.step, s.settle_band, options.keep_traces, options.position_limit, segment_plan(k),
                    s.settle_on == "y_meas");
    if (options.keep_traces) {
      // The grid's samples and room for a few event pairs, so that the trace's vectors
      // are allocated once rather than grown by doubling (each growth touches fresh
      // pages, and page faults were a fifth of `pztsim run`'s time: docs/performance.md).
      const auto n = static_cast<std::size_t>(std::ceil(s.duration / s.output.grid)) + 1 + 32;
      auto& t = rec.trace;
      for (auto* v : {&t.t, &t.y, &t.y_meas, &t.r, &t.u}) v->reserve(n);
      t.mode.reserve(n);
      if (lay.v_amp.offset >= 0) t.v_amp.reserve(n);
      t.x.reserve(n * static_cast<std::size_t>(lay.plant_x.width));
      t.xe.reserve(n * static_cast<std::size_t>(lay.xe.width));
    }
    auto res = simulate(dg, dg.make_context(), s.duration, s.output.grid, solver_options(s.solver), &obs);
    rec.metrics = obs.finish();
    if (k.type != "step") {
      // The settling time and overshoot of a reference beyond a step are the segments'
      // (per stair); the run keeps its IAE, peaks and times on the limits.
      rec.segments = obs.segments();
      rec.metrics.settling_time_s = output::NaN;
      rec.metrics.settled = false;
      rec.metrics.overshoot = output::NaN;
    }
    if (lay.drive_period > 0) {
      // An open-loop sine has no step to settle to: settling time and overshoot are
      // left out (NaN). A drive in volts has no position reference at all, so the
      // tracking metrics would mix units: IAE and peak |u| are left out too. The loop
      // width is the measure of these runs.
      rec.metrics.settling_time_s = output::NaN;
      rec.metrics.settled = false;
      rec.metrics.overshoot = output::NaN;
      if (lay.command_unit != "m")
        rec.metrics.iae = rec.metrics.peak_abs_u = rec.metrics.peak_abs_command = rec.metrics.peak_command_rate =
            output::NaN;
    }
    rec.stats = {res.stats.steps,           res.stats.rhs_evals,        res.stats.jac_evals,
                 res.stats.nonlinear_iters, res.stats.error_test_fails, res.stats.root_evals,
                 res.stats.restarts,        res.stats.guard_events,     res.stats.clock_ticks};
    if (lay.drive_period > 0 && options.keep_traces) {
      if (s.duration < 2 * lay.drive_period)
        throw SimulationError("controller '" + c.name + "': the run lasts " + format_value(s.duration) +
                              " s, less than two periods of the drive (" + format_value(lay.drive_period) +
                              " s): the loop is measured over the last period");
      std::vector<double> xs, ys;
      for (std::size_t i = 0; i < tr.t.size(); ++i)
        if (tr.t[i] >= s.duration - lay.drive_period * (1 + 1e-12))
          xs.push_back(lay.command_unit == "V" ? tr.v_amp[i] : tr.r[i]), ys.push_back(tr.y[i]);
      rec.loop_width_ratio = output::loop_width(xs, ys).ratio;
    }
    for (const auto& w : res.warnings) rec.warnings.push_back(w);
    const auto [limit, sentence] = end_limit(lay, res.final_context, rec.metrics, s.duration);
    rec.end_limit = limit;
    for (const auto& w : rec.warnings) rec.message += (rec.message.empty() ? "" : "; ") + w;
    if (!limit.empty()) rec.message += (rec.message.empty() ? "" : "; ") + sentence;
  } catch (const SimulationError& e) {
    rec.status = "failed";
    rec.failure = failure_reason_name(e.reason());
    rec.message = e.what();
  } catch (const std::exception& e) {
    rec.status = "failed";
    rec.failure = failure_reason_name(FailureReason::internal);
    rec.message = e.what();
  }
  rec.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rec;
}

}  // namespace

output::RunRecord run_one(const Scenario& s, const ControllerSpec& c, const CaseSpec& k, const RunOptions& options) {
  return run_designed(s, c, k, options, nullptr);
}

output::RunRecord run_one(const Scenario& plant, const DesignedController& d, const CaseSpec& k,
                          const RunOptions& options) {
  return run_designed(plant, d.spec, k, options, &d);
}

std::vector<output::RunRecord> run_all(const Scenario& s, const RunOptions& options) {
  const std::size_t nk = s.cases.size();
  const std::size_t total = s.controllers.size() * nk;
  std::vector<output::RunRecord> out(total);
  // Runs are independent: on several threads each writes its own slot, and the
  // progress is reported in run order (core/parallel.hpp), so neither the records nor
  // the output depend on the thread count.
  std::vector<char> done(total, 0);
  std::size_t reported = 0;
  std::mutex mu;
  parallel_for(total, options.threads, [&](std::size_t i) {
    output::RunRecord r = run_one(s, s.controllers[i / nk], s.cases[i % nk], options);
    const std::lock_guard<std::mutex> lock(mu);
    out[i] = std::move(r);
    done[i] = 1;
    while (reported < total && done[reported] != 0) {
      ++reported;
      if (options.progress) options.progress(reported, total, out[reported - 1]);
    }
  });
  return out;
}

}  // namespace pztsim::scenario
