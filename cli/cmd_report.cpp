// pztsim report: the analysis of a study file (output/study_report.hpp) as markdown
// on stdout and in DIR/report.md (or a self-contained DIR/report.html), with the
// plots of output/plot_report.py beside it, or as JSON (--json).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "cli/bound_json.hpp"
#include "cli/commands.hpp"
#include "cli/json_writer.hpp"
#include "cli/python_script.hpp"
#include "core/error.hpp"
#include "output/result_kind.hpp"
#include "output/study_report.hpp"
#include "output/study_writer.hpp"
#include "scenarios/bound.hpp"
#include "scenarios/loader.hpp"

namespace fs = std::filesystem;

namespace pztsim::cli {

namespace {

using output::StudyReport;

/// The time-optimal bound of the study's scenario as written (its nominal point).
struct NominalBound {
  bool present = false;
  scenario::ScenarioBounds bounds;
  double tolerance = 0;  ///< s, the grid tolerance asked for

  const scenario::CaseBound* find(const std::string& run_case) const {
    for (const auto& c : bounds.cases)
      if (c.case_name == run_case) return &c;
    return nullptr;
  }
};

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

/// A leading '-' as the minus sign U+2212.
std::string minus(std::string t) {
  if (!t.empty() && t[0] == '-') t.replace(0, 1, "−");
  return t;
}

/// A time in ms, 4 significant digits.
std::string ms(double s) {
  if (s == std::numeric_limits<double>::infinity()) return "∞";
  if (s == -std::numeric_limits<double>::infinity()) return "−∞";
  return minus(fmt("%.4g", s * 1e3));
}

/// A spec as the report shows it: a dimensionless bound without its unit "1".
std::string spec_text(const std::string& t) {
  if (t.size() > 2 && t.compare(t.size() - 2, 2, " 1") == 0) return t.substr(0, t.size() - 2);
  return t;
}

std::string estimate_ms(const PercentileEstimate& e) { return e.censored ? "> " + ms(e.value) : ms(e.value); }

std::string interval_ms(const Interval& i) { return "[" + ms(i.lower) + ", " + ms(i.upper) + "]"; }

std::string percent(double f) { return fmt("%.2f", 100 * f); }

std::string correlation_text(const Correlation& c) {
  if (std::isnan(c.r)) return "-";
  std::string s = minus(fmt("%+.3f", c.r));
  if (!std::isnan(c.p_value) && c.p_value < 0.001)
    s += " ***";
  else if (!std::isnan(c.p_value) && c.p_value < 0.01)
    s += " **";
  else if (!std::isnan(c.p_value) && c.p_value < 0.05)
    s += " *";
  return s;
}

const output::Sensitivity* find_sensitivity(const StudyReport& r, const std::string& controller,
                                            const std::string& run_case, std::uint32_t segment,
                                            const std::string& metric) {
  for (const auto& s : r.sensitivity)
    if (s.controller == controller && s.run_case == run_case && s.segment == segment && s.metric == metric) return &s;
  return nullptr;
}

/// Parameters ordered by the largest |PRCC| of settling time over the groups.
std::vector<std::size_t> parameter_ranking(const StudyReport& r) {
  const std::size_t np = r.table->layout.parameter_columns.size();
  std::vector<double> score(np, 0.0);
  for (const auto& s : r.sensitivity)
    if (s.metric == "settling_time_s")
      for (std::size_t j = 0; j < np && j < s.prcc.size(); ++j)
        if (!std::isnan(s.prcc[j].r)) score[j] = std::max(score[j], std::abs(s.prcc[j].r));
  std::vector<std::size_t> order(np);
  for (std::size_t j = 0; j < np; ++j) order[j] = j;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return score[a] > score[b]; });
  return order;
}

std::string json_report(const StudyReport& r, const std::string& file, const NominalBound& nb) {
  const output::StudyTable& t = *r.table;
  const output::StudyLayout& L = t.layout;
  Json j;
  j.begin_object();
  j.member("file", file);
  j.member("scenario_file", t.file.scenario_file);
  j.member("software_version", t.file.software_version);
  j.member("method", t.method);
  j.member("design", t.design);
  j.key("seed");
  j.raw(std::to_string(t.seed));  // exact: a seed may exceed 2^53
  j.member("samples", static_cast<double>(t.samples));
  j.member("samples_done", static_cast<double>(t.samples_done));
  j.member("complete", t.complete);
  j.member("stopped_early", t.stopped_early);
  j.member("duration_s", r.duration_s);
  j.member("confidence", 0.95);
  j.member("controllers", L.controllers);
  {
    // The cells as people read them ("case", or "case #j" for stair j): one per group
    // of each controller, in table order.
    std::vector<std::string> cells;
    Eigen::VectorXd censor(static_cast<Eigen::Index>(L.cases.size()));
    for (std::size_t k = 0; k < L.cases.size(); ++k) {
      cells.push_back(L.cell_label(k));
      censor(static_cast<Eigen::Index>(k)) = L.censor_time(k, r.duration_s);
    }
    j.member("cases", cells);
    std::vector<std::string> kinds;
    for (std::size_t k = 0; k < L.cases.size(); ++k) kinds.push_back(L.kind(k));
    j.member("cell_kinds", kinds);
    // s, per cell: where a run that did not settle is censored (a stair: its end).
    j.member("censor_s", censor);
  }
  j.key("parameters");
  j.begin_array();
  for (std::size_t p = 0; p < L.parameter_columns.size(); ++p) {
    j.begin_object();
    j.member("path", L.parameter_paths[p]);
    j.member("column", L.parameter_columns[p]);
    j.member("unit", L.parameter_units[p]);
    j.member("distribution", L.parameter_distributions[p]);
    j.end_object();
  }
  j.end_array();
  j.key("parameter_ranking");
  j.begin_array();
  for (const std::size_t p : parameter_ranking(r)) j.value(L.parameter_columns[p]);
  j.end_array();
  j.key("specs");
  j.begin_array();
  for (std::size_t s = 0; s < L.spec_names.size(); ++s) {
    j.begin_object();
    j.member("name", L.spec_names[s]);
    j.member("text", L.spec_texts[s]);
    j.end_object();
  }
  j.end_array();
  const auto interval = [&](const Interval& i) {
    j.member("lower", i.lower);
    j.member("upper", i.upper);
  };
  j.key("bound");
  if (!nb.present) {
    j.null();
  } else {
    j.begin_object();
    bound_members(j, nb.bounds);
    j.end_object();
  }
  j.key("groups");
  j.begin_array();
  for (const auto& g : r.groups) {
    j.begin_object();
    j.member("controller", g.controller);
    j.member("case", g.run_case);
    j.member("segment", static_cast<double>(g.segment));
    j.member("runs", static_cast<double>(g.runs));
    j.member("settled", static_cast<double>(g.settled));
    j.member("not_settled", static_cast<double>(g.not_settled));
    j.member("failed", static_cast<double>(g.failed));
    j.member("invalid_parameters", static_cast<double>(g.invalid));
    j.member("unstable", static_cast<double>(g.unstable));
    j.member("tracking", g.tracking);
    if (g.tracking) {  // m, and a sine's gain and phase (degrees)
      j.member("rms_error_p50", g.rms_p50);
      j.member("rms_error_p95", g.rms_p95);
      j.member("rms_error_max", g.rms_max);
      j.member("peak_error_p50", g.peak_p50);
      j.member("peak_error_p95", g.peak_p95);
      j.member("peak_error_max", g.peak_max);
      j.member("gain_p50", g.gain_p50);
      j.member("phase_deg_p50", g.phase_p50);
    }
    j.key("percentiles");
    j.begin_array();
    for (const auto& p : g.percentiles) {
      j.begin_object();
      j.member("p", p.p);
      j.member("value", p.estimate.value);
      j.member("censored", p.estimate.censored);
      interval(p.interval);
      j.end_object();
    }
    j.end_array();
    j.key("max");
    j.begin_object();
    j.member("value", g.max.value);
    j.member("censored", g.max.censored);
    j.end_object();
    j.key("mean");
    j.begin_object();
    j.member("value", g.mean);
    j.member("lower_bound", g.mean_is_lower_bound);
    j.end_object();
    j.key("specs");
    j.begin_array();
    for (std::size_t s = 0; s < g.specs.size(); ++s) {
      j.begin_object();
      j.member("name", L.spec_names[s]);
      j.member("passed", static_cast<double>(g.specs[s].passed));
      j.member("rate", g.runs ? static_cast<double>(g.specs[s].passed) / static_cast<double>(g.runs) : 0.0);
      interval(g.specs[s].wilson);
      j.end_object();
    }
    j.end_array();
    j.key("reasons");
    j.begin_array();
    for (const auto& [why, n] : g.reasons) {
      j.begin_object();
      j.member("reason", why);
      j.member("count", static_cast<double>(n));
      j.end_object();
    }
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.key("paired");
  j.begin_array();
  for (const auto& d : r.paired) {
    j.begin_object();
    j.member("case", d.run_case);
    j.member("segment", static_cast<double>(d.segment));
    j.member("a", d.a);
    j.member("b", d.b);
    j.member("pairs", static_cast<double>(d.pairs));
    j.member("a_faster", static_cast<double>(d.a_faster));
    j.member("b_faster", static_cast<double>(d.b_faster));
    j.member("ties", static_cast<double>(d.ties));
    j.member("both_settled", static_cast<double>(d.both_settled));
    j.member("median", d.median);
    interval(d.interval);
    j.end_object();
  }
  j.end_array();
  j.key("worst");
  j.begin_array();
  for (std::size_t c = 0; c < r.worst.size(); ++c) {
    j.begin_object();
    j.member("controller", L.controllers[c]);
    j.key("samples");
    j.begin_array();
    for (const auto& w : r.worst[c]) {
      j.begin_object();
      j.member("sample", static_cast<double>(w.sample));
      j.member("settling_time_s", w.key);  // null: a run failed or did not settle
      j.member("why", w.why);
      j.member("replay", output::replay_command(t, w.sample));
      j.end_object();
    }
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.key("sensitivity");
  j.begin_array();
  for (const auto& s : r.sensitivity) {
    j.begin_object();
    j.member("controller", s.controller);
    j.member("case", s.run_case);
    j.member("segment", static_cast<double>(s.segment));
    j.member("metric", s.metric);
    j.member("rows", static_cast<double>(s.rows));
    for (const char* which : {"spearman", "prcc"}) {
      const auto& v = std::string(which) == "spearman" ? s.spearman : s.prcc;
      j.key(which);
      j.begin_array();
      for (std::size_t p = 0; p < v.size(); ++p) {
        j.begin_object();
        j.member("parameter", L.parameter_columns[p]);
        j.member("r", v[p].r);
        j.member("p_value", v[p].p_value);
        j.member("dof", static_cast<double>(v[p].dof));
        j.end_object();
      }
      j.end_array();
    }
    j.end_object();
  }
  j.end_array();
  j.key("sobol");
  j.begin_array();
  for (const auto& s : r.sobol) {
    j.begin_object();
    j.member("controller", s.controller);
    j.member("case", s.run_case);
    j.member("segment", static_cast<double>(s.segment));
    j.member("metric", s.metric);
    j.member("base_points", static_cast<double>(s.base_points));
    j.member("dropped", static_cast<double>(s.dropped));
    j.member("variance", s.variance);
    j.member("why", s.why);
    j.key("indices");
    j.begin_array();
    for (std::size_t p = 0; p < s.index.size(); ++p) {
      const SobolIndex& x = s.index[p];
      j.begin_object();
      j.member("parameter", L.parameter_columns[p]);
      j.member("first", x.first);
      j.member("first_lower", x.first_interval.lower);
      j.member("first_upper", x.first_interval.upper);
      j.member("total", x.total);
      j.member("total_lower", x.total_interval.lower);
      j.member("total_upper", x.total_interval.upper);
      j.end_object();
    }
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.key("convergence");
  j.begin_array();
  for (std::size_t g = 0; g < r.convergence.size(); ++g) {
    j.begin_object();
    j.member("controller", r.groups[g].controller);
    j.member("case", r.groups[g].run_case);
    j.member("segment", static_cast<double>(r.groups[g].segment));
    j.key("points");
    j.begin_array();
    for (const auto& p : r.convergence[g]) {
      j.begin_object();
      j.member("samples", static_cast<double>(p.samples));
      j.member("p95", p.p95.estimate.value);
      j.member("p95_censored", p.p95.estimate.censored);
      interval(p.p95.interval);
      j.key("pass");
      j.begin_array();
      for (const auto& [rate, w] : p.pass) {
        j.begin_object();
        j.member("rate", rate);
        interval(w);
        j.end_object();
      }
      j.end_array();
      j.end_object();
    }
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.end_object();
  return j.str() + "\n";
}

/// A markdown table row.
std::string row(const std::vector<std::string>& cells) {
  std::string s = "|";
  for (const auto& c : cells) s += " " + c + " |";
  return s + "\n";
}

std::string rule(std::size_t n) {
  std::string s = "|";
  for (std::size_t i = 0; i < n; ++i) s += "---|";
  return s + "\n";
}

/// The section of the bound at the nominal point: T* per case and each group's
/// percentiles as multiples of it.
std::string bound_section(const StudyReport& r, const NominalBound& nb) {
  std::ostringstream o;
  const scenario::ScenarioBounds& b = nb.bounds;
  o << "## The time-optimal bound at the nominal point\n\n"
    << "T* is the least settling time into the ±" << fmt("%.4g", b.band * 1e9) << " nm band that any controller "
    << "could reach on the " << b.basis << " of the scenario as written (before the perturbations) with |u| ≤ "
    << fmt("%.4g", b.u_bar * 1e6) << " µm, staying in the band to the end of the run (pztsim bound, docs/bound.md). "
    << (b.certified ? ""
                    : "The plant is the nonlinear stage chain, which has no certified bound: this is the bound of "
                      "that design model, NOT of the stage itself. ")
    << "A perturbed plant has its own bound, lower or higher, so a sample may settle faster than the nominal T*; "
       "the ratios say how far each controller's distribution stays from the physical limit of the nominal "
       "stage. A ratio of a censored percentile is a lower bound (>).\n\n";
  o << row({"case", "step", "T* (ms)", "grid (µs)", "tolerance (µs)"}) << rule(5);
  for (const auto& c : b.cases)
    o << row({c.case_name, fmt("%.4g", c.step * 1e6) + " µm",
              c.result.reachable ? ms(c.result.t_star) + (c.result.converged ? "" : " (not converged)") : "unreachable",
              fmt("%.3g", c.result.h * 1e6), fmt("%.3g", c.result.tolerance * 1e6)});
  o << "\n" << row({"controller", "case", "p5 / T*", "p50 / T*", "p95 / T*"}) << rule(5);
  for (const auto& g : r.groups) {
    const scenario::CaseBound* c = nb.find(g.run_case);
    std::vector<std::string> cells = {g.controller, output::cell_text(g.run_case, g.segment)};
    for (std::size_t i = 0; i < 3; ++i) {
      if (c == nullptr || !c->result.reachable || !(c->result.t_star > 0) || i >= g.percentiles.size()) {
        cells.push_back("-");
        continue;
      }
      const PercentileEstimate& e = g.percentiles[i].estimate;
      cells.push_back((e.censored ? "> " : "") + fmt("%.3g", e.value / c->result.t_star) + "×");
    }
    o << row(cells);
  }
  o << "\n";
  return o.str();
}

std::string markdown_report(const StudyReport& r, const std::string& file, const std::vector<std::string>& pngs,
                            const NominalBound& nb) {
  const output::StudyTable& t = *r.table;
  const output::StudyLayout& L = t.layout;
  std::ostringstream o;
  const std::string T = ms(r.duration_s) + " ms";
  const bool stairs = std::any_of(L.segments.begin(), L.segments.end(), [](std::uint32_t j) { return j > 0; });
  o << "# Study report: " << file << "\n\n";
  o << "- scenario file: `" << t.file.scenario_file << "`, written by pztsim " << t.file.software_version << " at "
    << t.file.created_utc << "\n";
  o << "- " << t.samples_done << " of " << t.samples << " samples"
    << (t.complete ? (t.stopped_early ? " (stopped early by montecarlo.stop.width)" : " (complete)")
                   : " (**partial**: the study was interrupted; resume it with --resume)")
    << ", method " << t.method << ", seed " << t.seed << ", controllers designed " << t.design << "\n";
  o << "- " << L.controllers.size() << " controller" << (L.controllers.size() == 1 ? "" : "s") << " × "
    << L.cases.size() << " case" << (L.cases.size() == 1 ? "" : "s")
    << (stairs ? " (a case per step, and per stair of a staircase)" : "") << "; each run lasts " << T << "\n\n";
  if (!L.parameter_columns.empty()) {
    o << "Perturbed parameters:\n\n" << row({"parameter", "column", "distribution", "unit"}) << rule(4);
    for (std::size_t p = 0; p < L.parameter_columns.size(); ++p)
      o << row({"`" + L.parameter_paths[p] + "`", "`" + L.parameter_columns[p] + "`", L.parameter_distributions[p],
                L.parameter_units[p]});
    o << "\n";
  }

  bool any_settling = false, any_tracking = false;
  for (const auto& g : r.groups) (g.tracking ? any_tracking : any_settling) = true;
  if (any_settling)
    o << "## Settling time\n\n"
      << "Per controller and case (a staircase: per stair, \"case #j\", its settling time from the stair's start), in "
         "ms. Percentiles are Hyndman and Fan's definition 7 (NumPy's and R's default); "
         "each has its distribution-free 95 % interval from order statistics. A run that did not settle, or "
         "failed, counts as settling after the end of the run (censored at "
      << T << "): a percentile that reaches such runs reads \"> " << T << "\". The mean counts them at " << T
      << " and is then a lower bound (≥)."
      << (stairs ? " A stair that did not settle is censored at the end of the stair instead (its dwell)." : "")
      << "\n\n";
  if (any_settling)
    o << row({"controller", "case", "runs", "settled", "not settled", "failed / invalid / unstable", "p5 [95 % CI]",
              "p50 [95 % CI]", "p95 [95 % CI]", "max", "mean"})
      << rule(11);
  for (const auto& g : r.groups) {
    if (g.tracking) continue;
    std::vector<std::string> c = {
        g.controller,
        output::cell_text(g.run_case, g.segment),
        std::to_string(g.runs),
        std::to_string(g.settled),
        std::to_string(g.not_settled),
        std::to_string(g.failed) + " / " + std::to_string(g.invalid) + " / " + std::to_string(g.unstable)};
    if (g.percentiles.empty()) {
      c.insert(c.end(), 5, "-");
    } else {
      for (const auto& p : g.percentiles) c.push_back(estimate_ms(p.estimate) + " " + interval_ms(p.interval));
      c.push_back(estimate_ms(g.max));
      c.push_back((g.mean_is_lower_bound ? "≥ " : "") + ms(g.mean));
    }
    o << row(c);
  }
  if (any_settling) o << "\n";
  if (any_tracking) {
    const auto nm = [](double v) { return std::isfinite(v) ? fmt("%.4g", v * 1e9) : std::string("-"); };
    const auto num = [](double v, const char* f) { return std::isfinite(v) ? fmt(f, v) : std::string("-"); };
    o << "## Tracking error\n\n"
      << "Per controller and segment of a triangle scan (its traces and retraces, \"case #j\") or a sine: the rms and "
         "the peak of y − r over the segment's measured window (the linear part of a line, the whole periods after "
         "the settle-in cycles of a sine), in nm, over the runs of status ok; a sine's gain |Y|/|R| and phase at its "
         "frequency (medians). Percentiles are definition 7.\n\n"
      << row({"controller", "case", "runs", "failed / invalid / unstable", "rms p50", "rms p95", "rms max", "peak p50",
              "peak p95", "peak max", "gain p50", "phase p50 (°)"})
      << rule(12);
    for (const auto& g : r.groups) {
      if (!g.tracking) continue;
      o << row({g.controller, output::cell_text(g.run_case, g.segment), std::to_string(g.runs),
                std::to_string(g.failed) + " / " + std::to_string(g.invalid) + " / " + std::to_string(g.unstable),
                nm(g.rms_p50), nm(g.rms_p95), nm(g.rms_max), nm(g.peak_p50), nm(g.peak_p95), nm(g.peak_max),
                num(g.gain_p50, "%.4g"), num(g.phase_p50, "%.3g")});
    }
    o << "\n";
  }
  if (nb.present) o << bound_section(r, nb);
  bool any_failure = false;
  for (const auto& g : r.groups) any_failure |= !g.reasons.empty();
  if (any_failure) {
    o << "Failed runs, by reason:\n\n" << row({"controller", "case", "runs", "status: reason"}) << rule(4);
    for (const auto& g : r.groups)
      for (const auto& [why, n] : g.reasons)
        o << row({g.controller, output::cell_text(g.run_case, g.segment), std::to_string(n), why});
    o << "\n";
  }

  if (!L.spec_names.empty()) {
    o << "## Specifications\n\n"
      << "The probability that a run passes each spec, with its 95 % Wilson score interval. A run that did not "
         "settle, or failed, fails every spec.\n\n"
      << row({"controller", "case", "spec", "passed", "P(pass) %", "95 % Wilson %"}) << rule(6);
    for (const auto& g : r.groups)
      for (std::size_t s = 0; s < g.specs.size(); ++s)
        o << row({g.controller, output::cell_text(g.run_case, g.segment), "`" + spec_text(L.spec_texts[s]) + "`",
                  std::to_string(g.specs[s].passed) + " / " + std::to_string(g.runs),
                  g.runs ? percent(static_cast<double>(g.specs[s].passed) / static_cast<double>(g.runs)) : "-",
                  "[" + percent(g.specs[s].wilson.lower) + ", " + percent(g.specs[s].wilson.upper) + "]"});
    o << "\n";
  }

  if (!r.paired.empty()) {
    o << "## Paired differences\n\n"
      << "Every controller met the same plant and noise in each sample (common random numbers), so the "
         "controllers are compared sample by sample. \"A faster\" counts the samples where A settles before B (a "
         "run that settled beats one that did not); ties are samples where neither settled or both settled at "
         "the same time. The median of t_A − t_B (ms) is over the samples where both settled, with its "
         "distribution-free 95 % interval; negative: A is faster.\n\n"
      << row({"case", "A", "B", "samples", "A faster", "B faster", "ties", "both settled",
              "median t_A − t_B [95 % CI]"})
      << rule(9);
    for (const auto& d : r.paired) {
      const auto frac = [&](std::uint64_t k) {
        return std::to_string(k) + " (" +
               (d.pairs ? percent(static_cast<double>(k) / static_cast<double>(d.pairs)) : "-") + " %)";
      };
      o << row({output::cell_text(d.run_case, d.segment), d.a, d.b, std::to_string(d.pairs), frac(d.a_faster),
                frac(d.b_faster), frac(d.ties), std::to_string(d.both_settled),
                d.both_settled ? minus(fmt("%+.4g", d.median * 1e3)) + " " + interval_ms(d.interval) : "-"});
    }
    o << "\n";
  }

  o << "## Worst samples\n\n"
    << "Per controller, the samples with the longest settling time over the cases (one that failed or did not "
       "settle first). Each line's command reruns that sample alone with full traces.\n\n";
  for (std::size_t c = 0; c < r.worst.size(); ++c) {
    if (r.worst[c].empty()) continue;
    o << "**" << L.controllers[c] << "**\n\n" << row({"sample", "settling (worst case)", "why"}) << rule(3);
    // A stair is censored at its own end: "not settled" says it without a time.
    const std::string censored = stairs ? std::string("not settled") : "> " + T;
    for (const auto& w : r.worst[c])
      o << row(
          {std::to_string(w.sample), std::isinf(w.key) ? censored : ms(w.key) + " ms", w.why.empty() ? "-" : w.why});
    o << "\n```\n";
    for (const auto& w : r.worst[c]) o << output::replay_command(t, w.sample) << "\n";
    o << "```\n\n";
  }

  if (!L.parameter_columns.empty()) {
    o << "## Sensitivity\n\n"
      << "Rank correlation of each parameter with each metric over the runs that ran (status ok; a run that did "
         "not settle enters the settling time at "
      << T
      << "): the partial rank correlation (PRCC, the other parameters partialled out), then Spearman's ρ in "
         "brackets. * p < 0.05, ** p < 0.01, *** p < 0.001 (two-sided t test). Parameters ranked by their largest "
         "|PRCC| with the settling time.\n\n";
    const std::vector<std::size_t> order = parameter_ranking(r);
    for (const auto& g : r.groups) {
      o << "**" << g.controller << ", " << output::cell_text(g.run_case, g.segment) << "**";
      const std::uint64_t censored = g.runs - g.settled;
      if (g.runs > 0 && 2 * censored > g.runs)
        o << " (" << percent(static_cast<double>(censored) / static_cast<double>(g.runs))
          << " % of the runs did not settle: their settling times tie at the end of the run, and its correlations "
             "mostly tell settled runs from unsettled ones)";
      o << "\n\n";
      std::vector<std::string> head = {"parameter"};
      for (const auto& m : r.metrics) head.push_back("`" + m + "`");
      o << row(head) << rule(head.size());
      for (const std::size_t p : order) {
        std::vector<std::string> c = {"`" + L.parameter_columns[p] + "`"};
        for (const auto& m : r.metrics) {
          const output::Sensitivity* s = find_sensitivity(r, g.controller, g.run_case, g.segment, m);
          c.push_back(s == nullptr || p >= s->prcc.size()
                          ? "-"
                          : correlation_text(s->prcc[p]) + " (" + correlation_text(s->spearman[p]) + ")");
        }
        o << row(c);
      }
      o << "\n";
    }
  }

  if (!r.sobol.empty()) {
    o << "## Variance-based sensitivity (Sobol indices)\n\n"
      << "First-order S (Saltelli et al. 2010) and total ST (Jansen 1999) indices from the Saltelli design of "
         "the study, with 95 % percentile-bootstrap intervals (1000 resamples of the base points). S is the share "
         "of the metric's variance that the parameter explains alone, ST the share it takes part in (with its "
         "interactions); ST − S large means interactions, ST ≈ 0 a parameter that can be fixed. A run that did not "
         "settle enters the settling time at "
      << T << "; a base point with a run that failed is left out.\n\n";
    for (const auto& s : r.sobol) {
      o << "**" << s.controller << ", " << output::cell_text(s.run_case, s.segment) << ", `" << s.metric << "`** ("
        << s.base_points << " base points"
        << (s.dropped ? ", " + std::to_string(s.dropped) + " left out" : std::string()) << ")\n\n";
      if (s.index.empty()) {
        o << s.why << "\n\n";
        continue;
      }
      o << row({"parameter", "S [95 % CI]", "ST [95 % CI]"}) << rule(3);
      for (std::size_t p = 0; p < s.index.size(); ++p) {
        const SobolIndex& x = s.index[p];
        o << row({"`" + L.parameter_columns[p] + "`",
                  fmt("%.3f", x.first) + " [" + fmt("%.3f", x.first_interval.lower) + ", " +
                      fmt("%.3f", x.first_interval.upper) + "]",
                  fmt("%.3f", x.total) + " [" + fmt("%.3f", x.total_interval.lower) + ", " +
                      fmt("%.3f", x.total_interval.upper) + "]"});
      }
      o << "\n";
    }
  }

  if (!pngs.empty()) {
    o << "## Plots\n\n";
    for (const auto& p : pngs) o << "![" << p << "](" << p << ")\n\n";
  }
  return o.str();
}

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += k[(v >> 6) & 63];
    out += k[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else
      o += c;
  }
  return o;
}

/// Inline markdown of the report: `code` and **bold**.
std::string html_inline(const std::string& s) {
  std::string e = html_escape(s), o;
  bool code = false, bold = false;
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (e[i] == '`') {
      o += code ? "</code>" : "<code>";
      code = !code;
    } else if (!code && e.compare(i, 2, "**") == 0) {
      o += bold ? "</strong>" : "<strong>";
      bold = !bold;
      ++i;
    } else {
      o += e[i];
    }
  }
  return o;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// The markdown of markdown_report as one HTML page, the PNGs inlined.
std::string html_report(const std::string& md, const fs::path& dir) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>pztsim study report</title><style>"
       "body{font-family:sans-serif;max-width:80em;margin:2em auto;padding:0 1em}"
       "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}"
       "th{background:#eee}pre{background:#f6f6f6;padding:0.5em;overflow-x:auto}img{max-width:100%}"
       "</style></head><body>\n";
  std::istringstream in(md);
  std::string line;
  bool table = false, header = false, pre = false, list = false;
  while (std::getline(in, line)) {
    if (line.rfind("```", 0) == 0) {
      o << (pre ? "</pre>\n" : "<pre>");
      pre = !pre;
      continue;
    }
    if (pre) {
      o << html_escape(line) << "\n";
      continue;
    }
    const bool is_row = !line.empty() && line[0] == '|';
    if (!is_row && table) {
      o << "</table>\n";
      table = false;
    }
    const bool is_item = line.rfind("- ", 0) == 0;
    if (!is_item && list) {
      o << "</ul>\n";
      list = false;
    }
    if (is_row) {
      if (line.rfind("|---", 0) == 0) continue;
      if (!table) {
        o << "<table>\n";
        table = header = true;
      }
      o << "<tr>";
      std::size_t a = 1;
      while (a < line.size()) {
        const std::size_t b = line.find(" |", a);
        if (b == std::string::npos) break;
        std::string cell = line.substr(a, b - a);
        if (!cell.empty() && cell[0] == ' ') cell.erase(0, 1);
        o << (header ? "<th>" : "<td>") << html_inline(cell) << (header ? "</th>" : "</td>");
        a = b + 2;
      }
      o << "</tr>\n";
      header = false;
    } else if (line.rfind("## ", 0) == 0) {
      o << "<h2>" << html_inline(line.substr(3)) << "</h2>\n";
    } else if (line.rfind("# ", 0) == 0) {
      o << "<h1>" << html_inline(line.substr(2)) << "</h1>\n";
    } else if (line.rfind("![", 0) == 0) {
      const std::size_t open = line.find("](");
      const std::string name = line.substr(open + 2, line.size() - open - 3);
      o << "<p><img alt=\"" << html_escape(name) << "\" src=\"data:image/png;base64," << base64(read_file(dir / name))
        << "\"></p>\n";
    } else if (is_item) {
      if (!list) o << "<ul>\n";
      list = true;
      o << "<li>" << html_inline(line.substr(2)) << "</li>\n";
    } else if (!line.empty()) {
      o << "<p>" << html_inline(line) << "</p>\n";
    }
  }
  if (table) o << "</table>\n";
  if (list) o << "</ul>\n";
  o << "</body></html>\n";
  return o.str();
}

/// Writes `text` to `p` through p.partial and a rename; "" or the reason it failed.
std::string write_atomically(const fs::path& p, const std::string& text) {
  fs::path tmp = p;
  tmp += ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return "cannot write " + tmp.string();
    }
  }
  std::error_code ec;
  fs::rename(tmp, p, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return "cannot rename " + tmp.string() + " to " + p.string() + ": " + ec.message();
  }
  return "";
}

/// The PNGs plot_report.py may draw, in the order the report shows them.
const std::vector<std::string> kPlots = {"settling_cdf.png", "tornado.png", "scatter.png",
                                         "convergence.png",  "grid.png",    "sobol.png"};

/// The bound of the study's scenario as written, when it asks for it
/// (comparison.bound: true) or --bound does; kExitOk, or the exit status of an error
/// already printed.
int nominal_bound(const Args& a, const output::StudyTable& table, NominalBound& nb) {
  scenario::Scenario s;
  try {
    s = scenario::load_scenario_text(table.file.scenario_yaml, a.file + " (its scenario)");
  } catch (const ScenarioError& e) {
    // A study of another version of pztsim may not load here: the report does not
    // need the scenario, only the bound does.
    if (a.bound) {
      std::cerr << "pztsim report: error: --bound: the study's scenario does not load: " << e.what() << "\n";
      return kExitUsage;
    }
    std::cerr << "pztsim report: warning: the study's scenario does not load, so no bound is computed even if "
                 "it asks for one: "
              << e.what() << "\n";
    return kExitOk;
  }
  if (!a.bound && !s.bound) return kExitOk;
  scenario::BoundOptions o;
  o.threads = a.threads != 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  nb.tolerance = o.tolerance;
  std::size_t done = 0;
  if (!a.quiet && !a.json) {
    std::cerr << "pztsim report: the time-optimal bound at the nominal point, " << s.cases.size() << " case"
              << (s.cases.size() == 1 ? "" : "s") << " (cached across runs; pztsim bound, docs/bound.md)\n";
    o.progress = [&](const scenario::CaseBound& b) {
      std::cerr << "bound: " << ++done << "/" << s.cases.size() << " " << b.case_name << " "
                << (b.result.reachable ? ms(b.result.t_star) + " ms" : "unreachable") << (b.cached ? " (cached)" : "")
                << "\n";
    };
  }
  try {
    nb.bounds = scenario::scenario_bounds(s, o);
  } catch (const ScenarioError& e) {
    std::cerr << a.file << ": error: " << (a.bound ? "--bound" : "comparison.bound: true") << ": " << e.what() << "\n";
    return kExitUsage;
  }
  nb.present = true;
  return kExitOk;
}

}  // namespace

int cmd_report(const Args& a) {
  const fs::path in(a.file);
  std::error_code ec;
  if (!fs::exists(in, ec)) {
    std::cerr << a.file << ": error: cannot open: No such file or directory\n";
    return kExitUsage;
  }
  const std::string kind = output::result_file_kind(in);
  if (kind != "montecarlo") {
    std::cerr << a.file << ": error: "
              << (kind == "runs"    ? "a run file of pztsim run, not a study (pztsim report reads the file of "
                                      "pztsim montecarlo; the comparison table of runs is in pztsim run's output)"
                  : kind == "bode"  ? "a frequency response of pztsim bode, not a study (pztsim report reads the "
                                      "file of pztsim montecarlo)"
                  : kind == "other" ? "an HDF5 file with no /montecarlo group: not a study file of pztsim montecarlo"
                                    : "not a readable HDF5 file (damaged, or not HDF5): pztsim report reads the "
                                      "study file of pztsim montecarlo")
              << "\n";
    return kExitUsage;
  }
  if (a.format != "md" && a.format != "html") {
    std::cerr << "pztsim report: error: --format " << a.format << ": expected md or html\n";
    return kExitUsage;
  }
  output::StudyTable table;
  StudyReport rep;
  try {
    table = output::read_study(in);
    rep = output::make_report(table);
  } catch (const output::OutputError& e) {
    std::cerr << a.file << ": error: cannot read the study: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << a.file << ": error: cannot analyse the study: " << e.what() << "\n";
    return kExitUsage;
  }
  if (table.samples_done == 0) {
    std::cerr << a.file << ": error: the study holds no sample yet (samples_done = 0): nothing to report\n";
    return kExitUsage;
  }
  NominalBound nb;
  if (const int rc = nominal_bound(a, table, nb); rc != kExitOk) return rc;
  const std::string json = json_report(rep, a.file, nb);
  if (a.json) {
    std::cout << json;
    return kExitOk;
  }

  fs::path dir = a.output;
  if (dir.empty()) {
    dir = in;
    dir.replace_extension();
    dir += "_report";
  }
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) {
    std::cerr << dir.string() << ": error: cannot create the report directory" << (ec ? ": " + ec.message() : "")
              << "\n";
    return kExitUsage;
  }
  std::vector<std::string> pngs;
  if (!a.no_png) {
    if (const std::string why = plot_script_problem("plot_report.py"); !why.empty()) {
      std::cerr << "pztsim report: error: " << why << " (or give --no-plots)\n";
      return kExitRunFailed;
    }
    const fs::path data = dir / ".report_data.json";
    if (const std::string why = write_atomically(data, json); !why.empty()) {
      std::cerr << "pztsim report: error: " << why << "\n";
      return kExitUsage;
    }
    for (const auto& p : kPlots) fs::remove(dir / p, ec);  // none left from an earlier report
    fs::remove(dir / "report.md", ec);
    fs::remove(dir / "report.html", ec);
    const int rc = run_plot_script("plot_report.py", {in.string(), data.string(), dir.string()});
    fs::remove(data, ec);
    if (rc != 0) {
      for (const auto& p : kPlots) fs::remove(dir / p, ec);
      std::cerr << "pztsim report: error: output/plot_report.py failed (exit " << rc
                << "); no report written (give --no-plots for the tables alone)\n";
      return kExitRunFailed;
    }
    for (const auto& p : kPlots)
      if (fs::exists(dir / p, ec)) pngs.push_back(p);
  }
  const std::string md = markdown_report(rep, a.file, pngs, nb);
  std::cout << md;
  const fs::path out = dir / (a.format == "html" ? "report.html" : "report.md");
  if (const std::string why = write_atomically(out, a.format == "html" ? html_report(md, dir) : md); !why.empty()) {
    std::cerr << "pztsim report: error: " << why << "\n";
    return kExitUsage;
  }
  if (!a.quiet) {
    std::cerr << "pztsim: wrote " << out.string();
    if (!pngs.empty()) std::cerr << " and " << pngs.size() << " plot" << (pngs.size() == 1 ? "" : "s");
    std::cerr << "\n";
  }
  return kExitOk;
}

}  // namespace pztsim::cli
