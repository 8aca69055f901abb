#include "output/hdf5_reader.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "output/h5.hpp"
#include "output/hdf5_writer.hpp"

namespace pztsim::output {
namespace {

using h5::check;
using h5::Id;
using h5::Loc;
using h5::make;

Id open_file(const std::filesystem::path& file) { return h5::open_file(file.string()); }

// --- the values the format allows (docs/hdf5-format.md, "What the reader checks") ---

std::string num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

/// The numbers an object may hold: finite and within [lo, hi] (lo excluded when
/// lo_open; hi exceeded by at most `slack`, for sums that may round above it), or
/// NaN where the format says so.
struct Range {
  double lo = -kMaxMagnitude;
  double hi = kMaxMagnitude;
  bool nan = false;
  bool lo_open = false;
  double slack = 0;

  bool holds(double v) const {
    if (std::isnan(v)) return nan;
    return (lo_open ? v > lo : v >= lo) && v <= hi + slack && std::abs(v) <= kMaxMagnitude;
  }
  std::string describe() const {
    std::string s = nan ? "NaN or a finite number" : "a finite number";
    if (lo == -kMaxMagnitude && hi == kMaxMagnitude) return s + " of magnitude at most " + num(kMaxMagnitude);
    if (hi == kMaxMagnitude) return s + (lo_open ? " > " : " >= ") + num(lo) + " (at most " + num(kMaxMagnitude) + ")";
    return s + " in " + (lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + "]";
  }
};

Range any_finite() { return {}; }
Range at_least(double lo) { return {lo, kMaxMagnitude, false, false}; }
Range between(double lo, double hi, double slack = 0) { return {lo, hi, false, false, slack}; }
Range or_nan(Range r) {
  r.nan = true;
  return r;
}

/// Every value of the dataset `name` below `at` (row-major, `cols` columns) in `r`.
void check_values(const Loc& at, const std::string& name, const std::vector<double>& v, const Range& r,
                  std::size_t cols = 1) {
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (r.holds(v[k])) continue;
    const std::string where = cols > 1 ? " at row " + std::to_string(k / cols) + ", column " + std::to_string(k % cols)
                                       : " at index " + std::to_string(k);
    throw OutputError(at.what(name) + " holds " + num(v[k]) + where + ", expected " + r.describe());
  }
}

double checked(const Loc& at, const std::string& name, double v, const Range& r) {
  if (!r.holds(v)) throw OutputError(at.what_attr(name) + " is " + num(v) + ", expected " + r.describe());
  return v;
}

void check_ints(const Loc& at, const std::string& name, const std::vector<int>& v, int lo, int hi,
                const std::string& why) {
  for (std::size_t k = 0; k < v.size(); ++k)
    if (v[k] < lo || v[k] > hi)
      throw OutputError(at.what(name) + " holds " + std::to_string(v[k]) + " at index " + std::to_string(k) +
                        ", expected " + why);
}

std::string one_of(const Loc& at, const std::string& name, const std::string& v,
                   std::initializer_list<const char*> allowed) {
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return v;
    list += (list.empty() ? "" : ", ") + std::string(*a == '\0' ? "''" : a);
  }
  throw OutputError(at.what_attr(name) + " is '" + v + "', expected one of: " + list);
}

/// "A in 'file' has 3 rows, B has 4": a length that must agree with another's.
[[noreturn]] void length_mismatch(const Loc& at, const std::string& name, std::size_t n, const Loc& ref_at,
                                  const std::string& ref, std::size_t n_ref, const char* what = "rows") {
  throw OutputError(at.what(name) + " has " + std::to_string(n) + " " + what + ", " + ref_at.child(ref) + " has " +
                    std::to_string(n_ref));
}

void read_state(const Loc& run, const std::string& name, std::size_t n_rows, std::size_t& dim,
                std::vector<std::string>& names, std::vector<std::string>& units, std::vector<double>& values) {
  std::vector<hsize_t> dims;
  Id d;
  values = run.read_doubles(name, 2, dims, &d);
  if (dims[0] != n_rows) length_mismatch(run, name, static_cast<std::size_t>(dims[0]), run, "t", n_rows);
  dim = static_cast<std::size_t>(dims[1]);
  check_values(run, name, values, any_finite(), dim);
  const Loc ds = run.at(d, name);
  names = ds.read_strings("names");
  units = ds.read_strings("units");
  for (const auto& [attr, list] : {std::pair<const char*, const std::vector<std::string>*>{"names", &names},
                                   std::pair<const char*, const std::vector<std::string>*>{"units", &units}})
    if (list->size() != dim)
      throw OutputError(ds.what_attr(attr) + " holds " + std::to_string(list->size()) + " strings for " +
                        std::to_string(dim) + " columns");
}

RunRecord read_run(const Loc& runs, const std::string& name) {
  RunRecord rec;
  rec.id = name;
  Id g = runs.open_group(name);
  const Loc r = runs.at(g, name);
  rec.controller = r.read_string("controller");
  rec.controller_type = r.read_string("controller_type");
  rec.case_name = r.read_string("case");
  rec.step_m = checked(r, "step_m", r.read_double("step_m"), any_finite());
  rec.status = one_of(r, "status", r.read_string("status"), {"ok", "failed"});
  rec.message = r.read_string("message");
  if (r.has_attr("failure")) {
    rec.failure = r.read_string("failure");
    if (rec.status == "ok")
      one_of(r, "failure", rec.failure, {""});
    else
      one_of(r, "failure", rec.failure,
             {"", kFailureReasons[0], kFailureReasons[1], kFailureReasons[2], kFailureReasons[3], kFailureReasons[4],
              kFailureReasons[5]});
  }
  if (r.has_attr("end_limit"))
    rec.end_limit = one_of(r, "end_limit", r.read_string("end_limit"),
                           {"", "command clip", "DAC range", "amplifier v_min", "amplifier v_max", "amplifier slew"});
  if (r.has_attr("warnings")) rec.warnings = r.read_strings("warnings");
  rec.solver = one_of(r, "solver", r.read_string("solver"), {"cvode", "odeint", "exact"});
  if (r.has_attr("case_type"))
    rec.case_type = one_of(r, "case_type", r.read_string("case_type"), {"step", "staircase", "triangle", "sine"});
  rec.wall_time_s = checked(r, "wall_time_s", r.read_double("wall_time_s"), at_least(0));
  if (r.has_attr("loop_width_ratio")) {
    rec.loop_width_ratio = checked(r, "loop_width_ratio", r.read_double("loop_width_ratio"), between(0, 1));
    if (rec.controller_type != "open_loop")
      throw OutputError(r.what_attr("loop_width_ratio") + " exists, but controller_type is '" + rec.controller_type +
                        "' (only open_loop runs measure a hysteresis loop)");
  }

  Trace& tr = rec.trace;
  tr.t = r.read_doubles1("t");
  tr.y = r.read_doubles1("y");
  tr.y_meas = r.read_doubles1("y_meas");
  tr.r = r.read_doubles1("r");
  tr.u = r.read_doubles1("u");
  tr.mode = r.read_ints1("mode");
  {
    Id rd = r.open_dataset("r");
    tr.command_unit = one_of(r.at(rd, "r"), "units", r.at(rd, "r").read_string("units"), {"m", "V"});
  }
  if (r.has_link("v_amp")) tr.v_amp = r.read_doubles1("v_amp");
  const std::size_t n = tr.t.size();
  if (r.has_link("v_amp") && tr.v_amp.size() != n) length_mismatch(r, "v_amp", tr.v_amp.size(), r, "t", n);
  for (const auto& [col, v] : {std::pair<const char*, std::size_t>{"y", tr.y.size()},
                               {"y_meas", tr.y_meas.size()},
                               {"r", tr.r.size()},
                               {"u", tr.u.size()},
                               {"mode", tr.mode.size()}})
    if (v != n) length_mismatch(r, col, v, r, "t", n);
  if (tr.command_unit == "V" && n > 0 && tr.v_amp.empty())
    throw OutputError(r.what("v_amp") +
                      " is missing: r is in V (an amplifier drive), which only stage_chain runs "
                      "have, and they record v_amp");
  check_values(r, "t", tr.t, at_least(0));
  for (std::size_t k = 1; k < n; ++k)
    if (!(tr.t[k] >= tr.t[k - 1]))
      throw OutputError(r.what("t") + " holds " + num(tr.t[k - 1]) + " then " + num(tr.t[k]) + " at index " +
                        std::to_string(k) + ", expected nondecreasing times");
  check_values(r, "y", tr.y, any_finite());
  check_values(r, "y_meas", tr.y_meas, any_finite());
  check_values(r, "r", tr.r, any_finite());
  check_values(r, "u", tr.u, any_finite());
  check_values(r, "v_amp", tr.v_amp, any_finite());
  read_state(r, "x", n, tr.nx, tr.x_names, tr.x_units, tr.x);
  if (r.has_link("xe")) read_state(r, "xe", n, tr.nxe, tr.xe_names, tr.xe_units, tr.xe);

  if (r.has_link("design")) {
    Id dg = r.open_group("design");
    const Loc d = r.at(dg, "design");
    const auto rho = d.read_doubles1("rho");
    const auto mu = d.read_doubles1("mu");
    std::vector<hsize_t> pd, kd, kpd;
    const auto P = d.read_doubles("P", 3, pd);
    const auto K = d.read_doubles("K", 2, kd);
    const auto Kp = d.read_doubles("K_physical", 2, kpd);
    const std::size_t levels = rho.size();
    const auto dim = static_cast<std::size_t>(pd[1]);
    // Shapes: rho (L), mu (L), P (L, n, n), K and K_physical (L, n), with L and n
    // from rho and the rows of P.
    const auto shape = [](const std::vector<hsize_t>& extent) {
      std::string s;
      for (const hsize_t x : extent) s += (s.empty() ? "" : ", ") + std::to_string(x);
      return "(" + s + ")";
    };
    const std::string want_l = ", expected (L) with L = " + std::to_string(levels) + " from " + d.child("rho");
    const std::string want_ln = ", expected (L, n) = (" + std::to_string(levels) + ", " + std::to_string(dim) +
                                ") from " + d.child("rho") + " and " + d.child("P");
    if (mu.size() != levels)
      throw OutputError(d.what("mu") + " has shape (" + std::to_string(mu.size()) + ")" + want_l);
    if (pd[0] != levels || pd[2] != dim)
      throw OutputError(d.what("P") + " has shape " + shape(pd) +
                        ", expected (L, n, n) with L = " + std::to_string(levels) + " from " + d.child("rho"));
    if (kd[0] != levels || kd[1] != dim) throw OutputError(d.what("K") + " has shape " + shape(kd) + want_ln);
    if (kpd[0] != levels || kpd[1] != dim)
      throw OutputError(d.what("K_physical") + " has shape " + shape(kpd) + want_ln);
    if (levels == 0) throw OutputError(d.what("rho") + " is empty: a design has at least one level");
    check_values(d, "rho", rho, at_least(0));
    check_values(d, "mu", mu, at_least(0));
    check_values(d, "P", P, any_finite(), dim * dim);
    check_values(d, "K", K, any_finite(), dim);
    check_values(d, "K_physical", Kp, any_finite(), dim);
    const auto ei = [](std::size_t i) { return static_cast<Eigen::Index>(i); };
    for (std::size_t l = 0; l < levels; ++l) {
      LevelDesign lv;
      lv.rho = rho[l];
      lv.mu = mu[l];
      lv.P.resize(ei(dim), ei(dim));
      lv.K.resize(ei(dim));
      lv.K_physical.resize(ei(dim));
      for (std::size_t i = 0; i < dim; ++i) {
        for (std::size_t j = 0; j < dim; ++j) lv.P(ei(i), ei(j)) = P[(l * dim + i) * dim + j];
        lv.K(ei(i)) = K[l * dim + i];
        lv.K_physical(ei(i)) = Kp[l * dim + i];
      }
      rec.design.push_back(std::move(lv));
    }
  }
  // The gains of the design act on xe: a run with a design and samples records it,
  // one column per state of the design.
  if (!rec.design.empty() && n > 0) {
    const auto dim = static_cast<std::size_t>(rec.design.front().P.rows());
    if (!r.has_link("xe"))
      throw OutputError(r.what("xe") + " is missing: the run has " + r.child("design") +
                        ", whose gains act on the state xe");
    if (tr.nxe != dim)
      throw OutputError(r.what("xe") + " has " + std::to_string(tr.nxe) + " columns, " + r.child("design/P") + " is " +
                        std::to_string(dim) + "x" + std::to_string(dim) + " (xe is the design state)");
  }
  // The active level: 0 … L−1 of the design's L levels (−1 where none is active
  // yet); without a design, 0 (lq) or −1.
  const int top_level = rec.design.empty() ? 0 : static_cast<int>(rec.design.size()) - 1;
  const std::string levels_are = rec.design.empty()
                                     ? "-1 or 0 (the run has no " + r.child("design") + ")"
                                     : "a level in [-1, " + std::to_string(top_level) + "] (" + r.child("design") +
                                           " has " + std::to_string(rec.design.size()) + " levels)";
  check_ints(r, "mode", tr.mode, -1, top_level, levels_are);

  if (r.has_link("segments")) {
    // A case beyond a step: the per-segment metrics (columns of equal length).
    Id seg_group = r.open_group("segments");
    const Loc g_seg = r.at(seg_group, "segments");
    const std::vector<int> index = g_seg.read_ints1("index"), settled = g_seg.read_ints1("settled");
    const std::vector<std::string> kinds =
        g_seg.has_attr("kinds") ? g_seg.read_strings("kinds") : std::vector<std::string>{};
    const auto col = [&](const char* key) {
      std::vector<double> v = g_seg.read_doubles1(key);
      if (v.size() != index.size())
        throw OutputError(g_seg.child(key) + " has " + std::to_string(v.size()) + " entries, but index has " +
                          std::to_string(index.size()));
      return v;
    };
    const auto t_start = col("t_start"), t_end = col("t_end"), r_from = col("r_from"), r_to = col("r_to"),
               mf = col("measure_from"), mto = col("measure_to"), ts = col("settling_time_s"), os = col("overshoot"),
               iae = col("iae"), rms = col("rms_error"), peak = col("peak_error"), gain = col("gain"),
               phase = col("phase_deg");
    if (settled.size() != index.size() || kinds.size() != index.size())
      throw OutputError(r.child("segments") + ": settled and kinds must have one entry per segment");
    for (std::size_t k = 0; k < index.size(); ++k)
      rec.segments.push_back({index[k], kinds[k], t_start[k], t_end[k], r_from[k], r_to[k], mf[k], mto[k], ts[k],
                              settled[k] == 1, os[k], iae[k], rms[k], peak[k], gain[k], phase[k]});
  }
  if (r.has_link("events")) {
    Id eg = r.open_group("events");
    const Loc e = r.at(eg, "events");
    const auto t = e.read_doubles1("t");
    const auto from = e.read_ints1("from");
    const auto to = e.read_ints1("to");
    if (from.size() != t.size()) length_mismatch(e, "from", from.size(), e, "t", t.size(), "entries");
    if (to.size() != t.size()) length_mismatch(e, "to", to.size(), e, "t", t.size(), "entries");
    if (!t.empty() && (rec.design.empty() || n == 0))
      throw OutputError(e.what("t") + " holds " + std::to_string(t.size()) + " level switches, but the run has " +
                        (n == 0 ? "no samples" : "no " + r.child("design")));
    if (n > 0) check_values(e, "t", t, between(tr.t.front(), tr.t.back()));
    for (std::size_t k = 1; k < t.size(); ++k)
      if (!(t[k] >= t[k - 1]))
        throw OutputError(e.what("t") + " holds " + num(t[k - 1]) + " then " + num(t[k]) + " at index " +
                          std::to_string(k) + ", expected nondecreasing times");
    const std::string level = "a level in [0, " + std::to_string(top_level) + "] (" + r.child("design") + " has " +
                              std::to_string(rec.design.size()) + " levels)";
    check_ints(e, "from", from, 0, top_level, level);
    check_ints(e, "to", to, 0, top_level, level);
    for (std::size_t k = 0; k < t.size(); ++k) rec.events.push_back({t[k], from[k], to[k]});
  }

  {
    Id mg = r.open_group("metrics");
    const Loc m = r.at(mg, "metrics");
    Metrics& mt = rec.metrics;
    // Times the metrics add up lie within the run's samples (up to rounding).
    const double span = n > 0 ? tr.t.back() - tr.t.front() : 0.0;
    const double slack = 1e-9 * (n > 0 ? std::max(std::abs(tr.t.back()), span) : 0.0);
    const int settled = m.read_int("settled");
    if (settled != 0 && settled != 1)
      throw OutputError(m.what_attr("settled") + " is " + std::to_string(settled) + ", expected 0 or 1");
    mt.settled = settled == 1;
    if (mt.settled && n == 0) throw OutputError(m.what_attr("settled") + " is 1, but the run has no samples");
    const Range ts = mt.settled ? between(tr.t.front(), tr.t.back(), slack) : Range{0, 0, true, false};
    mt.settling_time_s = m.read_double("settling_time_s");
    if (!mt.settled && !std::isnan(mt.settling_time_s))
      throw OutputError(m.what_attr("settling_time_s") + " is " + num(mt.settling_time_s) +
                        ", expected NaN: the run has not settled (settled = 0)");
    if (mt.settled) checked(m, "settling_time_s", mt.settling_time_s, ts);
    // NaN only where the format has it: without samples, for the overshoot of an
    // open_loop run, and for the IAE and peak input of a run whose u is in V; a
    // failed run may keep NaN metrics.
    const bool measured = n > 0 && rec.status == "ok";
    const bool in_m = tr.command_unit == "m";
    const Range nonneg = at_least(0);
    mt.overshoot =
        checked(m, "overshoot", m.read_double("overshoot"),
                measured && rec.controller_type != "open_loop" && rec.case_type == "step" ? nonneg : or_nan(nonneg));
    mt.iae = checked(m, "iae", m.read_double("iae"), measured && in_m ? nonneg : or_nan(nonneg));
    mt.peak_abs_u = checked(m, "peak_abs_u", m.read_double("peak_abs_u"), measured && in_m ? nonneg : or_nan(nonneg));
    // Absent from files of earlier versions: NaN.
    if (m.has_attr("peak_abs_command"))
      mt.peak_abs_command = checked(m, "peak_abs_command", m.read_double("peak_abs_command"), or_nan(nonneg));
    if (m.has_attr("peak_command_rate"))
      mt.peak_command_rate = checked(m, "peak_command_rate", m.read_double("peak_command_rate"), or_nan(nonneg));
    const Range time_on = or_nan(between(0, span, slack));
    mt.saturated_time_s = checked(m, "saturated_time_s", m.read_double("saturated_time_s"), time_on);
    const std::pair<const char*, double*> limits[] = {{"saturated_command_s", &mt.saturated_command_s},
                                                      {"saturated_dac_s", &mt.saturated_dac_s},
                                                      {"saturated_amp_range_s", &mt.saturated_amp_range_s},
                                                      {"saturated_amp_slew_s", &mt.saturated_amp_slew_s}};
    for (const auto& [key, field] : limits) {
      if (!m.has_attr(key)) continue;
      *field = checked(m, key, m.read_double(key), time_on);
      // saturated_time_s is the union of the times on each limit: no shorter than any.
      if (!std::isnan(*field) && !(mt.saturated_time_s >= *field - slack))
        throw OutputError(m.what_attr("saturated_time_s") + " is " + num(mt.saturated_time_s) +
                          ", expected the union of the times on each limit, at least " + key + " = " + num(*field));
    }
    mt.switches = m.read_int("switches");
    if (mt.switches != static_cast<int>(rec.events.size()))
      throw OutputError(m.what_attr("switches") + " is " + std::to_string(mt.switches) + ", but " + r.child("events") +
                        " holds " + std::to_string(rec.events.size()) + " level switches");
    if (m.has_attr("band_m"))
      mt.band_m = checked(m, "band_m", m.read_double("band_m"), or_nan(Range{0, kMaxMagnitude, false, true}));
    if (m.has_attr("settle_on")) {
      mt.settle_on = one_of(m, "settle_on", m.read_string("settle_on"), {"y", "y_meas"});
      const int st = m.read_int("settled_true");
      if (st != 0 && st != 1)
        throw OutputError(m.what_attr("settled_true") + " is " + std::to_string(st) + ", expected 0 or 1");
      mt.settled_true = st == 1;
      mt.settling_time_true_s = m.read_double("settling_time_true_s");
      if (mt.settled_true && n == 0)
        throw OutputError(m.what_attr("settled_true") + " is 1, but the run has no samples");
      if (!mt.settled_true && !std::isnan(mt.settling_time_true_s))
        throw OutputError(m.what_attr("settling_time_true_s") + " is " + num(mt.settling_time_true_s) +
                          ", expected NaN: the true position has not settled (settled_true = 0)");
      if (mt.settled_true)
        checked(m, "settling_time_true_s", mt.settling_time_true_s, between(tr.t.front(), tr.t.back(), slack));
    }
  }

  if (r.has_link("solver_stats")) {
    Id sg = r.open_group("solver_stats");
    const Loc s = r.at(sg, "solver_stats");
    SolverStats& st = rec.stats;
    const std::pair<const char*, long*> fields[] = {
        {"steps", &st.steps},
        {"rhs_evals", &st.rhs_evals},
        {"jac_evals", &st.jac_evals},
        {"nonlinear_iters", &st.nonlinear_iters},
        {"error_test_fails", &st.error_test_fails},
        {"root_evals", &st.root_evals},
        {"restarts", &st.restarts},
        {"guard_events", &st.guard_events},
        {"clock_ticks", &st.clock_ticks},
    };
    for (const auto& [field, dst] : fields) {
      if (!s.has_attr(field)) continue;
      *dst = s.read_long(field);
      if (*dst < 0) throw OutputError(s.what_attr(field) + " is " + std::to_string(*dst) + ", expected a count >= 0");
    }
  }
  return rec;
}

// --- bode files -----------------------------------------------------------------

FrequencyCurve read_curve(const Loc& bode, const std::string& name, bool with_residual) {
  Id g = bode.open_group(name);
  const Loc c = bode.at(g, name);
  FrequencyCurve out;
  out.description = c.read_string("description");
  out.f_hz = c.read_doubles1("f");
  out.mag_db = c.read_doubles1("mag_db");
  out.phase_deg = c.read_doubles1("phase_deg");
  if (with_residual) out.residual = c.read_doubles1("residual");
  const std::size_t k = out.f_hz.size();
  for (const auto& [col, v] :
       {std::pair<const char*, std::size_t>{"mag_db", out.mag_db.size()}, {"phase_deg", out.phase_deg.size()}})
    if (v != k) length_mismatch(c, col, v, c, "f", k, "entries");
  if (with_residual && out.residual.size() != k)
    length_mismatch(c, "residual", out.residual.size(), c, "f", k, "entries");
  if (k == 0) throw OutputError(c.what("f") + " is empty, expected at least one frequency");
  check_values(c, "f", out.f_hz, Range{0, kMaxMagnitude, false, true});
  for (std::size_t i = 1; i < k; ++i)
    if (!(out.f_hz[i] > out.f_hz[i - 1]))
      throw OutputError(c.what("f") + " holds " + num(out.f_hz[i - 1]) + " then " + num(out.f_hz[i]) + " at index " +
                        std::to_string(i) + ", expected increasing frequencies");
  // 20 log10 |G| of a double |G|: from the smallest subnormal to the largest double.
  static const double kMinDb = 20 * std::log10(std::numeric_limits<double>::denorm_min());
  static const double kMaxDb = 20 * std::log10(std::numeric_limits<double>::max());
  check_values(c, "mag_db", out.mag_db, between(kMinDb, kMaxDb));
  check_values(c, "phase_deg", out.phase_deg, any_finite());
  if (with_residual) check_values(c, "residual", out.residual, at_least(0));
  return out;
}

/// Names of the links of `g`, in creation order when it is tracked, else by name.
std::vector<std::string> link_names(const Loc& g, const std::string& w) {
  Id gcpl = make(H5Gget_create_plist(g.id()), H5Pclose, "H5Gget_create_plist", w);
  unsigned flags = 0;
  check(H5Pget_link_creation_order(gcpl.get(), &flags), "H5Pget_link_creation_order", w);
  const H5_index_t index = (flags & H5P_CRT_ORDER_TRACKED) != 0 ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  H5G_info_t info;
  check(H5Gget_info(g.id(), &info), "H5Gget_info", w);
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(g.id(), ".", index, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) h5::fail("H5Lget_name_by_idx", w);
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    if (H5Lget_name_by_idx(g.id(), ".", index, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT) < 0)
      h5::fail("H5Lget_name_by_idx", w);
    name.resize(static_cast<std::size_t>(len));
    names.push_back(std::move(name));
  }
  return names;
}

}  // namespace

std::vector<RunRecord> read_hdf5(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  const std::string f = file.string();
  Id fid = open_file(file);
  const Loc root(fid.get(), "/", f);
  h5::check_format_version(root);
  Id rg = root.open_group("runs");
  const Loc runs = root.at(rg, "runs");
  std::vector<RunRecord> out;
  for (const auto& name : link_names(runs, root.what("runs"))) out.push_back(read_run(runs, name));
  return out;
}

FileInfo read_file_info(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  const std::string f = file.string();
  Id fid = open_file(file);
  const Loc root(fid.get(), "/", f);
  FileInfo info;
  info.software_version = root.read_string("software_version");
  info.scenario_yaml = root.read_string("scenario");
  info.scenario_file = root.read_string("scenario_file");
  info.created_utc = root.read_string("created_utc");
  return info;
}

BodeRecord read_bode_hdf5(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  const std::string f = file.string();
  Id fid = open_file(file);
  const Loc root(fid.get(), "/", f);
  h5::check_format_version(root);
  Id bg = root.open_group("bode");
  const Loc b = root.at(bg, "bode");
  BodeRecord rec;
  rec.input = b.read_string("input");
  rec.output = b.read_string("output");
  rec.operating_point = b.read_string("operating_point");
  rec.reference = one_of(b, "reference", b.read_string("reference"), {"none", "plant1"});
  rec.linearized = read_curve(b, "linearized", false);
  const bool sweep = b.has_link("sweep");
  if (sweep) rec.sweep = read_curve(b, "sweep", true);
  const bool model1 = rec.reference == "plant1";
  if (model1) {
    rec.model1 = read_curve(b, "model1", false);
    if (rec.model1.f_hz != rec.linearized.f_hz)
      throw OutputError(b.what("model1/f") + " differs from " + b.child("linearized/f") +
                        " (model (1) is evaluated on the frequencies of the linearised plant)");
  } else if (b.has_link("model1")) {
    throw OutputError(b.what("model1") +
                      " exists, but attribute reference is 'none' (model1 is written only "
                      "with reference 'plant1')");
  }
  // The numbers of docs/hdf5-format.md: (name, range, present when).
  struct Number {
    const char* name;
    Range range;
    enum { kAlways, kMaybe, kWithSweep, kWithModel1 } when;
  };
  const Range positive{0, kMaxMagnitude, false, true};
  const Number numbers[] = {
      {"dc_gain_db", any_finite(), Number::kMaybe},
      {"bandwidth_3db_hz", positive, Number::kMaybe},
      {"peak_db", any_finite(), Number::kAlways},
      {"peak_hz", positive, Number::kAlways},
      {"max_db_linearized_vs_model1_to_2kHz", at_least(0), Number::kWithModel1},
      {"max_deg_linearized_vs_model1_to_1kHz", at_least(0), Number::kWithModel1},
      {"sweep_amplitude_m", any_finite(), Number::kWithSweep},
      {"max_db_sweep_vs_linearized", at_least(0), Number::kWithSweep},
      {"max_deg_sweep_vs_linearized", at_least(0), Number::kWithSweep},
      {"max_sweep_residual", at_least(0), Number::kWithSweep},
  };
  for (const auto& nb : numbers) {
    const bool required = nb.when == Number::kAlways || (nb.when == Number::kWithSweep && sweep) ||
                          (nb.when == Number::kWithModel1 && model1);
    const bool allowed = nb.when == Number::kAlways || nb.when == Number::kMaybe || required;
    const bool present = b.has_attr(nb.name);
    if (required && !present)
      throw OutputError(b.what_attr(nb.name) + " is missing" +
                        (nb.when == Number::kWithSweep    ? " (the file has a sweep)"
                         : nb.when == Number::kWithModel1 ? " (the file has model1)"
                                                          : ""));
    if (!present) continue;
    if (!allowed)
      throw OutputError(b.what_attr(nb.name) + " exists without " +
                        (nb.when == Number::kWithSweep ? b.child("sweep") : b.child("model1")));
    rec.numbers.emplace_back(nb.name, checked(b, nb.name, b.read_double(nb.name), nb.range));
  }
  return rec;
}

int read_format_version(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  const std::string f = file.string();
  Id fid = open_file(file);
  return Loc(fid.get(), "/", f).read_int("format_version");
}

}  // namespace pztsim::output
