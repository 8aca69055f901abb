// pztsim run: every controller x case, HDF5 + CSV, the comparison table.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "cli/api.hpp"
#include "cli/commands.hpp"
#include "cli/file_info.hpp"
#include "cli/output_path.hpp"
#include "core/interrupt.hpp"
#include "output/comparison.hpp"
#include "output/hdf5_writer.hpp"
#include "output/result_kind.hpp"
#include "pztsim/version.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/registry.hpp"
#include "scenarios/runner.hpp"

namespace fs = std::filesystem;

namespace pztsim::cli {
namespace {

std::vector<std::string> controller_names(const scenario::Scenario& s) {
  std::vector<std::string> v;
  for (const auto& c : s.controllers) v.push_back(c.name);
  return v;
}
std::vector<std::string> case_names(const scenario::Scenario& s) {
  std::vector<std::string> v;
  for (const auto& k : s.cases) v.push_back(k.name);
  return v;
}

}  // namespace

int cmd_run(const Args& a) {
  const scenario::Scenario loaded = scenario::load_scenario(a.scenario, a.sets);
  const scenario::Scenario s = with_bound(loaded);
  fs::path out = a.output.empty() ? fs::path(s.output.file) : fs::path(a.output);
  if (const std::string e = runs_output_error(out); !e.empty()) {
    std::cerr << e << "\n";
    return kExitUsage;
  }

  scenario::RunOptions opt;
  opt.threads = a.threads;  // 0: every core
  const auto total = s.controllers.size() * s.cases.size();
  if (!a.quiet)
    std::cerr << "pztsim: " << s.name << ": " << s.controllers.size() << " controllers x " << s.cases.size()
              << " cases = " << total << " runs, " << s.duration * 1e3 << " ms each, solver " << s.solver.type << "\n";
  opt.progress = [&](std::size_t i, std::size_t n, const output::RunRecord& r) {
    if (!a.quiet) {
      char line[256];
      std::snprintf(line, sizeof line, "  [%2zu/%zu] %-10s %-14s %-6s %7.1f ms wall\n", i, n, r.controller.c_str(),
                    r.case_name.c_str(), r.status.c_str(), r.wall_time_s * 1e3);
      std::cerr << line;
    }
    // Failures and warnings are not progress: -q does not silence them.
    std::cerr << output::run_report(r);
    // Between two runs: a safe point.
    throw_if_interrupted();
  };
  const auto runs = scenario::run_all(s, opt);

  // The file's scenario is the one written (comparison.bound adds its run again).
  const output::FileInfo info = file_info(loaded, loaded.source_file);
  output::write_hdf5(out, info, runs);

  auto table = output::make_comparison(runs, controller_names(s), case_names(s), s.baseline);
  table.scenario = s.name;
  table.seed = s.seed;
  fs::path csv = out;
  csv.replace_extension(".csv");
  output::write_csv(table, csv);
  // Cases beyond a step: their segments in FILE_segments.csv (docs/hdf5-format.md).
  fs::path seg_csv = out;
  seg_csv.replace_filename(out.stem().string() + "_segments.csv");
  const bool wrote_segments = output::write_segment_csv(runs, controller_names(s), case_names(s), seg_csv);
  std::cout << output::format_table(table);
  std::cout << output::format_segment_table(runs, controller_names(s), case_names(s));
  for (const auto& r : runs)
    if (!std::isnan(r.loop_width_ratio)) {
      char line[256];
      std::snprintf(line, sizeof line,
                    "%s on %s: hysteresis loop width %.2f %% of the span (last period, y against %s)\n",
                    r.controller.c_str(), r.case_name.c_str(), 100 * r.loop_width_ratio,
                    r.trace.command_unit == "V" ? "v_amp" : "r");
      std::cout << line;
    }
  if (!a.quiet)
    std::cerr << "pztsim: wrote " << out.string() << " and " << csv.string()
              << (wrote_segments ? " and " + seg_csv.string() : std::string()) << "\n";
  if (const int status = interrupt_after_output(out.string() + " and " + csv.string() + " written")) return status;

  bool failed = false;
  for (const auto& r : runs) failed |= r.status != "ok";
  return failed ? kExitRunFailed : kExitOk;
}

int cmd_validate(const Args& a) {
  const scenario::Scenario s = scenario::load_scenario(a.scenario, a.sets);
  const std::vector<ScenarioWarning> seen = scenario_warnings(s);
  for (const auto& w : seen)
    std::cerr << s.source_file << ": warning: " << w.controller << " on " << w.case_name << ": " << w.text << "\n";
  std::cout << s.source_file << ": ok: scenario '" << s.name << "', " << s.controllers.size() << " controllers, "
            << s.cases.size() << " cases, plant " << s.plant.type
            << (seen.empty() ? "" : ", " + std::to_string(seen.size()) + " warning" + (seen.size() == 1 ? "" : "s"))
            << "\n";
  return kExitOk;
}

}  // namespace pztsim::cli
