// pztsim tune: one controller's free parameters tuned by NLopt (scenarios/tune.hpp),
// the before/after table, and the tuned scenario written with the new values patched
// into the original text (scenarios/yaml_patch.hpp).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

#include "cli/commands.hpp"
#include "cli/output_path.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/params.hpp"
#include "scenarios/preflight.hpp"
#include "scenarios/tune.hpp"
#include "scenarios/units.hpp"
#include "scenarios/yaml_patch.hpp"

namespace fs = std::filesystem;

namespace pztsim::cli {

namespace {

using scenario::Evaluation;
using scenario::TuneProblem;

std::string ms(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", s * 1e3);
  return b;
}

std::string value_text(const scenario::TuneParameter& q, double v, int digits = 4) {
  return scenario::tuned_value_text(v, q.unit, digits);
}

std::string objective_text(const TuneProblem& p, const Evaluation& e) {
  const std::string unit = " ms";
  std::string name = p.objective == "total"   ? "total settling time"
                     : p.objective == "mean"  ? "mean settling time"
                     : p.objective == "worst" ? "worst settling time"
                     : p.objective == "iae"   ? "sum of IAE/|step|"
                                              : "sum of the p95 settling times over the samples";
  return name + " " + ms(e.objective) + unit;
}

void print_table(const scenario::Scenario& s, const TuneProblem& p, const Evaluation& before, const Evaluation& after,
                 int digits) {
  std::cout << "tuned " << p.name << " (" << p.type << ") of scenario '" << s.name << "'\n";
  for (std::size_t i = 0; i < p.parameters.size(); ++i)
    std::cout << "  " << p.parameters[i].key << ": " << value_text(p.parameters[i], before.values[i], 6) << "  ->  "
              << value_text(p.parameters[i], after.values[i], digits) << "\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-16s %12s %12s %14s %14s %12s %12s\n", "case", "t_s before", "t_s after",
                "|cmd| before", "|cmd| after", "OS before", "OS after");
  std::cout << line;
  const auto ts = [&](const scenario::CaseOutcome& c) {
    return c.status != "ok" ? std::string("failed") : c.settled ? ms(c.settling_time_s) + " ms" : "not settled";
  };
  for (std::size_t k = 0; k < after.cases.size() && k < before.cases.size(); ++k) {
    const auto &b = before.cases[k], &a = after.cases[k];
    char cb[32], ca[32], ob[32], oa[32];
    std::snprintf(cb, sizeof cb, "%.4g um", b.peak_abs_command * 1e6);
    std::snprintf(ca, sizeof ca, "%.4g um", a.peak_abs_command * 1e6);
    std::snprintf(ob, sizeof ob, "%.2f %%", 100 * b.overshoot);
    std::snprintf(oa, sizeof oa, "%.2f %%", 100 * a.overshoot);
    std::snprintf(line, sizeof line, "%-16s %12s %12s %14s %14s %12s %12s\n", a.run_case.c_str(), ts(b).c_str(),
                  ts(a).c_str(), cb, ca, ob, oa);
    std::cout << line;
  }
  std::cout << "objective: " << objective_text(p, before)
            << (before.feasible ? "" : " (infeasible: " + before.why + ")") << "  ->  " << objective_text(p, after)
            << "\n";
  std::cout << "u_bar = " << scenario::format_number(s.plant.u_bar * 1e6) << " um\n";
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

int cmd_tune(const Args& a) {
  std::vector<std::string> sets = a.sets;
  if (!a.controller.empty()) sets.push_back("tune.controller=" + a.controller);
  if (!a.objective.empty()) sets.push_back("tune.objective=" + a.objective);
  const scenario::Scenario s = scenario::load_scenario(a.scenario, sets);
  if (s.tune.controller.empty()) {
    std::string names;
    for (const auto& c : s.controllers) names += (names.empty() ? "" : ", ") + c.name;
    std::cerr << s.source_file << ": error: no controller to tune: give --controller NAME or tune.controller (one of "
              << names << ")\n";
    return kExitUsage;
  }
  const TuneProblem p = scenario::compile_tune(s);  // checked at load: no ConfigIssue here
  fs::path out = a.output;
  if (!out.empty()) {
    if (out.extension() != ".yaml" && out.extension() != ".yml") {
      std::cerr << out.string() << ": error: the tuned scenario must end in .yaml or .yml\n";
      return kExitUsage;
    }
    std::error_code ec;
    if (fs::equivalent(out, a.scenario, ec)) {
      std::cerr << out.string() << ": error: is the scenario itself; the tuned scenario is written to another file\n";
      return kExitUsage;
    }
    if (const std::string why = prepare_output_directory(out); !why.empty()) {
      std::cerr << out.string() << ": error: cannot write the tuned scenario: " << why << "\n";
      return kExitUsage;
    }
  }
  if (!a.quiet) {
    std::cerr << "pztsim: tuning " << p.name << " (" << p.type << ") of '" << s.name << "': ";
    for (std::size_t i = 0; i < p.parameters.size(); ++i) {
      const auto& q = p.parameters[i];
      std::cerr << (i ? ", " : "") << q.key << " in [" << value_text(q, q.low) << ", " << value_text(q, q.high) << "]"
                << (q.log ? " log" : "");
    }
    std::cerr << (p.defaults ? " (the type's default box)" : "") << "; objective " << p.objective;
    std::vector<std::string> cons;
    if (p.no_saturation) cons.push_back("no_saturation");
    if (p.stable) cons.push_back("stable");
    if (std::isfinite(p.overshoot_max))
      cons.push_back("overshoot <= " + scenario::format_number(100 * p.overshoot_max) + " %");
    if (std::isfinite(p.command_rate_max))
      cons.push_back("command_rate <= " + scenario::format_number(p.command_rate_max) + " m/s");
    std::cerr << "; constraints:";
    for (std::size_t i = 0; i < cons.size(); ++i) std::cerr << (i ? ", " : " ") << cons[i];
    if (cons.empty()) std::cerr << " none";
    std::cerr << "; search " << p.global << " " << (p.global == "none" ? 0 : p.evaluations) << " + " << p.local << " "
              << (p.local == "none" ? 0 : p.local_evaluations) << " evaluations\n";
    if (p.type == "nsc" || p.type == "lq")
      std::cerr << "pztsim: note: the search explores omega and zeta beyond the load-time conditions (39) and (40) "
                   "with checks: warn; a tuned point beyond them is written with checks: warn\n";
  }
  scenario::TuneOptions o;
  o.threads = a.threads;
  long last_shown = 0;
  double last_t = 0;
  o.progress = [&](const scenario::TuneProgress& pr) {
    if (a.progress)
      a.progress({.done = static_cast<std::uint64_t>(pr.evaluation),
                  .total = static_cast<std::uint64_t>(pr.budget),
                  .elapsed_s = pr.elapsed_s,
                  .unit = "evaluations"});
    if (a.quiet) return;
    const long every = std::max(1L, pr.budget / 20);
    if (pr.evaluation - last_shown < every && pr.elapsed_s - last_t < 5 && pr.evaluation != pr.budget) return;
    last_shown = pr.evaluation;
    last_t = pr.elapsed_s;
    char line[200];
    std::snprintf(line, sizeof line, "  [%5ld/%ld] %-6s best %s  %.1f s\n", pr.evaluation, pr.budget, pr.phase,
                  pr.best ? (ms(pr.best->objective) + " ms").c_str() : "(none feasible yet)", pr.elapsed_s);
    std::cerr << line;
  };
  const scenario::TuneResult r = scenario::tune(s, p, o);
  if (!r.found) {
    std::cerr << s.source_file << ": error: none of the " << r.evaluations
              << " points evaluated meets the constraints; nothing written (widen the box, or relax a constraint)\n";
    return kExitRunFailed;
  }
  // The values as written: 6 significant digits, more where rounding to fewer breaks a
  // constraint or costs objective (an optimum often sits where an overshoot just
  // touches the band, and the settling time jumps there); 17 digits are the point
  // itself. The table shows the written point, evaluated again.
  Evaluation shown = r.best;
  std::vector<std::pair<std::string, std::string>> patch;
  int written_digits = 17;
  for (const int digits : {6, 9, 12, 17}) {
    std::vector<double> rounded;
    patch.clear();
    for (std::size_t i = 0; i < p.parameters.size(); ++i) {
      const std::string t = scenario::tuned_value_text(r.best.values[i], p.parameters[i].unit, digits);
      rounded.push_back(scenario::parse_quantity(t, p.parameters[i].unit));
      patch.emplace_back(p.parameters[i].key, t);
    }
    shown = scenario::evaluate_point(s, p, rounded, a.threads);
    written_digits = digits;
    if (shown.feasible && shown.objective <= r.best.objective * (1 + 1e-6)) break;
  }
  if (shown.beyond_checks) patch.emplace_back("checks", "warn");
  print_table(s, p, r.initial, shown, written_digits);
  char line[200];
  std::snprintf(line, sizeof line, "%ld evaluations in %.1f s (%.0f ms each)\n", r.evaluations, r.seconds,
                r.evaluations ? 1e3 * r.seconds / static_cast<double>(r.evaluations) : 0.0);
  std::cout << line;
  if (shown.beyond_checks)
    std::cout << "the tuned point lies beyond the load-time condition (39) or (40): it is written with checks: warn ("
              << r.beyond_checks << " of the " << r.evaluations << " points evaluated did)\n";
  else if (r.beyond_checks > 0)
    std::cout << r.beyond_checks << " of the " << r.evaluations
              << " points evaluated lay beyond (39) or (40) (explored with checks: warn); the tuned point meets both\n";
  if (out.empty()) {
    std::cout << "tuned values (give -o TUNED.yaml to write the scenario with them):\n";
    for (const auto& [k, v] : patch) std::cout << "    " << k << ": \"" << v << "\"\n";
    return kExitOk;
  }
  std::string text;
  try {
    text = scenario::patch_controller_keys(read_text(a.scenario), p.controller, patch);
  } catch (const std::exception& e) {
    std::cerr << a.scenario << ": error: " << e.what() << "; nothing written. The tuned values:\n";
    for (const auto& [k, v] : patch)
      std::cerr << "    --set 'controllers[" << p.controller << "]." << k << "=" << v << "'\n";
    return kExitRunFailed;
  }
  const fs::path tmp = fs::path(out.string() + ".partial");
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    f.close();
    if (!f) {
      std::error_code ec;
      fs::remove(tmp, ec);
      std::cerr << out.string() << ": error: cannot write\n";
      return kExitUsage;
    }
  }
  // The written file must load and hold the values shown.
  try {
    const scenario::Scenario back = scenario::load_scenario(tmp.string());
    for (std::size_t i = 0; i < p.parameters.size(); ++i) {
      const double v = scenario::get_parameter(back, p.parameters[i].path);
      if (v != shown.values[i])
        throw std::runtime_error(p.parameters[i].path + " reads back as " + scenario::format_number(v));
    }
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    std::cerr << out.string() << ": error: the patched scenario does not read back as tuned (" << e.what()
              << "); nothing written\n";
    return kExitRunFailed;
  }
  std::error_code ec;
  fs::rename(tmp, out, ec);
  if (ec) {
    fs::remove(tmp, ec);
    std::cerr << out.string() << ": error: cannot rename: " << ec.message() << "\n";
    return kExitUsage;
  }
  if (!a.quiet) std::cerr << "pztsim: wrote " << out.string() << " (the scenario with the tuned values)\n";
  return kExitOk;
}

}  // namespace pztsim::cli
