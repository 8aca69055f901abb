// pztsim bound: the time-optimal lower bound on settling time of every case
// (scenarios/bound.hpp), as a table or JSON.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>

#include "cli/bound_json.hpp"
#include "cli/commands.hpp"
#include "cli/file_info.hpp"
#include "cli/output_path.hpp"
#include "core/error.hpp"
#include "output/hdf5_writer.hpp"
#include "output/result_kind.hpp"
#include "scenarios/bound.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/units.hpp"

namespace pztsim::cli {
namespace {

std::string microseconds(double s) {
  if (std::isnan(s)) return "unreachable";
  char b[32];
  std::snprintf(b, sizeof b, "%.2f us", s * 1e6);
  return b;
}

std::string micrometres(double m) {
  char b[32];
  if (std::abs(m) < 1e-6)
    std::snprintf(b, sizeof b, "%.4g nm", m * 1e9);
  else
    std::snprintf(b, sizeof b, "%.4g um", m * 1e6);
  return b;
}

}  // namespace

int cmd_bound(const Args& a) {
  const scenario::Scenario s = scenario::load_scenario(a.scenario, a.sets);
  scenario::BoundOptions o;
  if (!a.tolerance.empty()) {
    try {
      o.tolerance = scenario::parse_quantity(a.tolerance, scenario::Unit::Time);
    } catch (const std::exception& e) {
      throw ScenarioError("--tolerance", std::nullopt, std::nullopt,
                          "= " + a.tolerance + ": " + e.what() + " (a time such as \"1 us\" or 1e-6)");
    }
    if (!(o.tolerance > 0) || !std::isfinite(o.tolerance))
      throw ScenarioError("--tolerance", std::nullopt, std::nullopt, "= " + a.tolerance + " must be a time > 0");
  }
  namespace fs = std::filesystem;
  const fs::path out = a.output;
  if (!a.output.empty()) {
    if (const std::string e = runs_output_error(out); !e.empty()) {
      std::cerr << e << "\n";
      return kExitUsage;
    }
  }
  o.keep_trajectory = !a.output.empty();  // the runs of -o replay the inputs
  o.threads = a.threads != 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t done = 0;
  if ((!a.quiet && !a.json) || a.progress)
    o.progress = [&](const scenario::CaseBound& b) {
      ++done;
      if (a.progress)
        a.progress({.done = done,
                    .total = s.cases.size(),
                    .elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                    .unit = "cases"});
      if (a.quiet || a.json) return;
      std::cerr << "bound: " << done << "/" << s.cases.size() << " " << b.case_name << " "
                << microseconds(b.result.t_star) << (b.cached ? " (cached)" : "") << "\n";
    };
  const scenario::ScenarioBounds sb = scenario::scenario_bounds(s, o);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bool all_converged = true;
  for (const auto& c : sb.cases) all_converged = all_converged && (c.result.converged || !c.result.reachable);

  if (a.json) {
    Json j;
    j.begin_object();
    j.member("scenario", s.name);
    bound_members(j, sb);
    j.member("seconds", seconds);
    j.end_object();
    std::cout << j.str() << "\n";
  } else {
    std::printf("time-optimal bound of %s: the least settling time into +-%s of any controller with |u| <= %s\n",
                s.name.c_str(), micrometres(sb.band).c_str(), micrometres(sb.u_bar).c_str());
    std::printf("on the %s, from rest, staying in the band to the end of the run (%.4g ms)%s\n", sb.basis.c_str(),
                sb.duration * 1e3, sb.certified ? "" : ";\nNOT a bound of the plant itself, which is nonlinear");
    std::printf("\n%-16s %10s %14s %11s %11s %5s\n", "case", "step", "T*", "grid", "change", "LPs");
    for (const auto& c : sb.cases) {
      const auto& r = c.result;
      std::printf("%-16s %10s %14s %11s %11s %5d%s\n", c.case_name.c_str(), micrometres(c.step).c_str(),
                  microseconds(r.t_star).c_str(), microseconds(r.h).c_str(), microseconds(r.change).c_str(),
                  r.lp_solves,
                  r.reachable && !r.converged ? "  (not converged)"
                  : c.cached                  ? "  (cached)"
                                              : "");
    }
    std::printf(
        "\ntolerance %s: the grid is halved until T* changes by less and the grid is finer;\n"
        "%zu cases in %.2f s%s\n",
        microseconds(o.tolerance).c_str(), sb.cases.size(), seconds,
        scenario::bound_cache_directory().empty()
            ? ""
            : (" (cache: " + (scenario::bound_cache_directory() / "bounds").string() + ")").c_str());
  }
  if (!a.output.empty()) {
    // The optimal inputs played back open loop through the plant, written as runs
    // of a time_optimal controller named "bound" (the bounds are cached: no LP again).
    scenario::Scenario runs_of = s;
    scenario::ControllerSpec c;
    c.name = "bound";
    c.type = "time_optimal";
    c.time_optimal.tolerance = o.tolerance;
    runs_of.controllers = {c};
    runs_of.baseline = c.name;
    const auto runs = scenario::run_all(runs_of);
    output::write_hdf5(out, file_info(s, s.source_file), runs);
    if (!a.quiet && !a.json) std::cerr << "pztsim: wrote " << out.string() << "\n";
  }
  return all_converged ? kExitOk : kExitRunFailed;
}

}  // namespace pztsim::cli
