#include "output/run_layout.hpp"

#include <cmath>

#include "output/unit_algebra.hpp"

namespace pztsim::output {

void lay_out_run(LayoutSink& r, std::size_t index, const RunRecord& run) {
  r.attr_int("index", static_cast<int>(index));
  r.attr_string("controller", run.controller);
  r.attr_string("controller_type", run.controller_type);
  r.attr_string("case", run.case_name);
  r.attr_double("step_m", run.step_m);
  r.attr_string("status", run.status);
  r.attr_string("message", run.message);
  r.attr_string("failure", run.failure);
  r.attr_string("end_limit", run.end_limit);
  r.attr_strings("warnings", run.warnings);
  r.attr_string("solver", run.solver);
  r.attr_double("wall_time_s", run.wall_time_s);

  const Trace& tr = run.trace;
  const std::size_t n = tr.t.size();
  r.doubles("t", tr.t, {n}, "s");
  r.doubles("y", tr.y, {n}, "m");
  r.doubles("y_meas", tr.y_meas, {n}, "m");
  r.doubles("r", tr.r, {n}, tr.command_unit);
  r.doubles("u", tr.u, {n}, tr.command_unit);
  if (!tr.v_amp.empty()) r.doubles("v_amp", tr.v_amp, {n}, "V");
  if (!std::isnan(run.loop_width_ratio)) r.attr_double("loop_width_ratio", run.loop_width_ratio);
  r.ints("mode", tr.mode, "1");
  r.doubles("x", tr.x, {n, tr.nx}, tr.x_units, &tr.x_names);
  if (tr.nxe > 0) r.doubles("xe", tr.xe, {n, tr.nxe}, tr.xe_units, &tr.xe_names);

  {  // events
    const auto e_group = r.group("events");
    LayoutSink& e = *e_group;
    std::vector<double> t;
    std::vector<int> from, to;
    for (const auto& ev : run.events) {
      t.push_back(ev.t);
      from.push_back(ev.from);
      to.push_back(ev.to);
    }
    e.doubles("t", t, {t.size()}, "s");
    e.ints("from", from, "1");
    e.ints("to", to, "1");
  }

  if (!run.design.empty()) {
    const auto d_group = r.group("design");
    LayoutSink& d = *d_group;
    const std::size_t levels = run.design.size();
    const auto dim = static_cast<std::size_t>(run.design.front().P.rows());
    // The design state is x_e, whose units the trace carries (unknown where no form
    // of the model makes them certain, and then so are those derived from them).
    std::vector<std::string> state_units(dim, kUnknownUnit), k_units(dim), kp_units(dim), p_units(dim * dim);
    if (tr.xe_units.size() == dim) state_units = tr.xe_units;
    const auto known = [](const std::string& u) { return u != kUnknownUnit; };
    for (std::size_t j = 0; j < dim; ++j) {
      k_units[j] = known(state_units[j]) ? unit_quotient("1", state_units[j]) : kUnknownUnit;
      kp_units[j] = known(state_units[j]) ? unit_quotient("m", state_units[j]) : kUnknownUnit;
      for (std::size_t i = 0; i < dim; ++i)
        p_units[i * dim + j] = known(state_units[i]) && known(state_units[j])
                                   ? unit_inverse_product(state_units[i], state_units[j])
                                   : kUnknownUnit;
    }
    d.attr_strings("state_units", state_units);
    d.attr_string("input_units", "m");

    std::vector<double> rho, mu, P, K, Kp;
    for (const auto& lv : run.design) {
      rho.push_back(lv.rho);
      mu.push_back(lv.mu);
      for (std::size_t i = 0; i < dim; ++i) {
        for (std::size_t j = 0; j < dim; ++j)
          P.push_back(lv.P(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
        K.push_back(lv.K(static_cast<Eigen::Index>(i)));
        Kp.push_back(lv.K_physical(static_cast<Eigen::Index>(i)));
      }
    }
    d.doubles("rho", rho, {levels}, "1");
    d.doubles("P", P, {levels, dim, dim}, p_units, nullptr);
    d.doubles("K", K, {levels, dim}, k_units, nullptr);
    d.doubles("K_physical", Kp, {levels, dim}, kp_units, nullptr);
    d.doubles("mu", mu, {levels}, "1");
  }

  {  // metrics
    const auto m_group = r.group("metrics");
    LayoutSink& m = *m_group;
    const Metrics& mt = run.metrics;
    const auto dbl = [&m](const char* name, double v, const char* units) {
      m.attr_double(name, v);
      m.attr_string(std::string("units_") + name, units);
    };
    const auto in = [&m](const char* name, int v, const char* units) {
      m.attr_int(name, v);
      m.attr_string(std::string("units_") + name, units);
    };
    dbl("settling_time_s", mt.settling_time_s, "s");
    in("settled", mt.settled ? 1 : 0, "1");
    dbl("overshoot", mt.overshoot, "1");
    dbl("iae", mt.iae, "m*s");
    dbl("peak_abs_u", mt.peak_abs_u, "m");
    dbl("peak_abs_command", mt.peak_abs_command, "m");
    dbl("peak_command_rate", mt.peak_command_rate, "m/s");
    dbl("saturated_time_s", mt.saturated_time_s, "s");
    dbl("saturated_command_s", mt.saturated_command_s, "s");
    dbl("saturated_dac_s", mt.saturated_dac_s, "s");
    dbl("saturated_amp_range_s", mt.saturated_amp_range_s, "s");
    dbl("saturated_amp_slew_s", mt.saturated_amp_slew_s, "s");
    in("switches", mt.switches, "1");
    dbl("band_m", mt.band_m, "m");
    if (mt.settle_on != "y") {  // only when asked: a file judged on y is as before
      m.attr_string("settle_on", mt.settle_on);
      dbl("settling_time_true_s", mt.settling_time_true_s, "s");
      in("settled_true", mt.settled_true ? 1 : 0, "1");
    }
  }

  if (run.case_type != "step") {
    // A case beyond a step: its type and per-segment metrics (docs/hdf5-format.md).
    r.attr_string("case_type", run.case_type);
    const auto sgl_group = r.group("segments");
    LayoutSink& sgl = *sgl_group;
    const std::size_t ns = run.segments.size();
    std::vector<int> seg_index, settled;
    std::vector<std::string> kinds;
    for (const auto& sg : run.segments) {
      seg_index.push_back(sg.index);
      settled.push_back(sg.settled ? 1 : 0);
      kinds.push_back(sg.kind);
    }
    const auto col = [&](const char* key, double SegmentMetrics::*field, const char* units) {
      std::vector<double> v;
      v.reserve(ns);
      for (const auto& sg : run.segments) v.push_back(sg.*field);
      sgl.doubles(key, v, {ns}, units);
    };
    sgl.attr_strings("kinds", kinds);
    sgl.ints("index", seg_index, "1");
    col("t_start", &SegmentMetrics::t_start, "s");
    col("t_end", &SegmentMetrics::t_end, "s");
    col("r_from", &SegmentMetrics::r_from, "m");
    col("r_to", &SegmentMetrics::r_to, "m");
    col("measure_from", &SegmentMetrics::measure_from, "s");
    col("measure_to", &SegmentMetrics::measure_to, "s");
    col("settling_time_s", &SegmentMetrics::settling_time_s, "s");
    sgl.ints("settled", settled, "1");
    col("overshoot", &SegmentMetrics::overshoot, "1");
    col("iae", &SegmentMetrics::iae, "m*s");
    col("rms_error", &SegmentMetrics::rms_error, "m");
    col("peak_error", &SegmentMetrics::peak_error, "m");
    col("gain", &SegmentMetrics::gain, "1");
    col("phase_deg", &SegmentMetrics::phase_deg, "deg");
  }

  {  // solver stats
    const auto s_group = r.group("solver_stats");
    LayoutSink& s = *s_group;
    const SolverStats& st = run.stats;
    s.attr_long("steps", st.steps);
    s.attr_long("rhs_evals", st.rhs_evals);
    s.attr_long("jac_evals", st.jac_evals);
    s.attr_long("nonlinear_iters", st.nonlinear_iters);
    s.attr_long("error_test_fails", st.error_test_fails);
    s.attr_long("root_evals", st.root_evals);
    s.attr_long("restarts", st.restarts);
    s.attr_long("guard_events", st.guard_events);
    s.attr_long("clock_ticks", st.clock_ticks);
  }
}

}  // namespace pztsim::output
