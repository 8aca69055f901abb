// pztsim: the command-line program.
//
//   pztsim run SCENARIO [-o FILE.h5] [--threads T] [--set PATH=VALUE]... [-q]
//   pztsim design SCENARIO [--json] [--set PATH=VALUE]...
//   pztsim bode SCENARIO [-o FILE.h5] [--no-png] [--set PATH=VALUE]... [-q]
//   pztsim plot FILE.h5 [-o FILE.png] [--cases NAME...]
//   pztsim montecarlo SCENARIO [-n N] [--seed S] [--threads T] [-o FILE.h5] [--resume] [--replay K] [--set
//   PATH=VALUE]... [-q]
//   pztsim bound SCENARIO [--json] [--tolerance T] [-o FILE.h5] [--threads T] [--set PATH=VALUE]... [-q]
//   pztsim validate SCENARIO [--set PATH=VALUE]... pztsim list
//
// Exit codes: 0 success; 1 when any run failed (the file is still written, with
// each run's status) or the output could not be written (nothing is written); 2 for
// a usage or scenario error (nothing is written); 130 / 143 when interrupted by
// SIGINT / SIGTERM (run and bode: no file is left half-written).

#include <hdf5.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "core/interrupt.hpp"
#include "pztsim/version.hpp"
#include "scenarios/bound.hpp"
#include "scenarios/params.hpp"
#include "scenarios/preflight.hpp"
#include "scenarios/registry.hpp"
#include "scenarios/units.hpp"

using namespace pztsim;
using namespace pztsim::cli;

namespace pztsim::cli {

int cmd_list() {
  std::cout << "plant types:      ";
  for (const auto& t : scenario::plant_types()) std::cout << t << " ";
  std::cout << "\ncontroller types: ";
  for (const auto& t : scenario::controller_types()) std::cout << t << " ";
  std::cout << "\n\n" << scenario::describe_parameters();
  return kExitOk;
}

}  // namespace pztsim::cli

namespace {

constexpr const char* kNoCacheHelp =
    "compute the time-optimal bounds again and keep them out of the cache on disk ($PZTSIM_CACHE_DIR, else "
    "~/.cache/pztsim; PZTSIM_CACHE_DIR=off turns it off)";

/// The first argument that is not an option, when it names no subcommand: CLI11
/// would only say "A subcommand is required".
int unknown_subcommand(const std::string& word, const std::vector<std::string>& names) {
  const auto near = scenario::closest_match(word, names);
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  std::cerr << "pztsim: error: unknown command '" << word << "'" << (near ? "; did you mean '" + *near + "'?" : "")
            << " (commands: " << list << "; pztsim --help lists them)\n";
  return kExitUsage;
}

int dispatch(int argc, char** argv) {
  // No HDF5 clean-up at exit: every file is closed by its owner before then, and
  // after a failed H5Fclose (a full disk) HDF5 1.10 crashes in that clean-up
  // (H5F__close_cb from H5_term_library) on the file it could not close. Must come
  // before any other HDF5 call.
  if (H5dont_atexit() < 0) std::cerr << "pztsim: warning: H5dont_atexit failed\n";
  CLI::App app{"pztsim: simulation of fast PZT nanopositioning control (nested switching control, PID, LQ)"};
  app.set_version_flag("--version", std::string("pztsim ") + kVersion);
  app.require_subcommand(1);
  Args a;

  auto* run = app.add_subcommand("run", "run every controller x case, write HDF5 + CSV, print the comparison table");
  run->add_option("scenario", a.scenario, "scenario file (YAML)")->required();
  run->add_option("-o,--output", a.output, "output HDF5 file (default: the scenario's output.file)");
  run->add_option("--set", a.sets, "override a scenario key: PATH=VALUE, e.g. plant.u_bar=\"10 um\"");
  run->add_flag("--no-cache", a.no_cache, kNoCacheHelp);
  run->add_option("--threads", a.threads,
                  "runs, and the designs checked when the scenario loads, in parallel (default: all cores); the file "
                  "does not depend on it");
  run->add_flag("-q,--quiet", a.quiet, "no progress output (errors and failed runs are still reported)");

  auto* design =
      app.add_subcommand("design", "report the design of every model-based controller (nsc, lq, observers) per case");
  design->add_option("scenario", a.scenario, "scenario file (YAML)")->required();
  design->add_flag("--json", a.json, "one JSON object {\"designs\": [...]}, SI units");
  design->add_option("--set", a.sets, "override a scenario key: PATH=VALUE");

  auto* bode = app.add_subcommand("bode", "frequency response of the plant: linearised and swept");
  bode->add_option("scenario", a.scenario, "scenario file (YAML); its bode section sets the frequencies")->required();
  bode->add_option("-o,--output", a.output,
                   "output HDF5 file (default: the scenario's output.file with _bode before .h5); PNG beside it");
  bode->add_option("--set", a.sets, "override a scenario key: PATH=VALUE, e.g. bode.amplitude=\"50 nm\"");
  bode->add_flag("--no-png", a.no_png, "do not draw the PNG");
  bode->add_flag("-q,--quiet", a.quiet, "no progress output");

  auto* plot = app.add_subcommand(
      "plot",
      "draw a result file as a PNG: responses to steps, staircases, triangles and sines, hysteresis loops (open_loop "
      "runs) or a bode file");
  plot->add_option("file", a.file, "result file written by pztsim run or pztsim bode (.h5)")->required();
  plot->add_option("-o,--output", a.output, "PNG to write (default: FILE with .png)");
  plot->add_option("--cases", a.cases,
                   "case names to draw, steps or cases beyond a step (default: up to three "
                   "representative steps and the first case of each other type)");

  auto* mc = app.add_subcommand(
      "montecarlo", "a robustness study: the scenario's montecarlo section, every sample x controller x case, to HDF5");
  mc->add_option("scenario", a.scenario, "scenario file (YAML) with a montecarlo section")->required();
  mc->add_option("-n,--samples", a.samples, "number of samples (default montecarlo.samples; not for a grid)");
  mc->add_option("--seed", a.seed, "seed of the draws and the sensor noise (default montecarlo.seed)");
  mc->add_option("--threads", a.threads, "worker threads (default: all cores); the table does not depend on it");
  mc->add_option("-o,--output", a.output, "output HDF5 file (default: the scenario's output.file)");
  mc->add_flag("--resume", a.resume,
               "continue the study in FILE from its journal (FILE.journal) or from FILE itself: after an interrupt, "
               "a crash, or to a larger -n");
  auto* replay_opt =
      mc->add_option("--replay", a.replay,
                     "run sample K alone with full traces and write it as pztsim run does (default FILE_sampleK.h5)");
  replay_opt->excludes("--resume");
  mc->add_option("--set", a.sets, "override a scenario key: PATH=VALUE, e.g. montecarlo.samples=200");
  mc->add_flag("-q,--quiet", a.quiet, "no progress output");

  auto* report = app.add_subcommand(
      "report",
      "analyse a study file of pztsim montecarlo: percentiles, spec probabilities, paired differences, "
      "sensitivities and plots");
  report->add_option("file", a.file, "study file written by pztsim montecarlo (.h5), also a partial one")->required();
  report->add_option("-o,--output", a.output,
                     "directory for report.md (or report.html) and the PNGs (default: FILE without .h5, then _report)");
  report->add_option("--format", a.format, "md (report.md and PNGs) or html (one self-contained report.html)")
      ->check(CLI::IsMember({"md", "html"}));
  report->add_flag("--json", a.json, "print every number of the report as one JSON object, and write nothing");
  report->add_flag("--no-plots", a.no_png, "write the tables only (no Python needed)");
  report->add_flag("--bound", a.bound,
                   "add the time-optimal bound at the nominal point (as comparison.bound: true in the scenario)");
  report->add_flag("--no-cache", a.no_cache, kNoCacheHelp);
  report->add_flag("-q,--quiet", a.quiet, "no progress output");

  auto* tune = app.add_subcommand(
      "tune",
      "tune one controller's free parameters (NLopt) under the scenario's tune section; write the tuned scenario");
  tune->add_option("scenario", a.scenario, "scenario file (YAML)")->required();
  tune->add_option("--controller", a.controller, "the controller to tune (default tune.controller)");
  tune->add_option("--objective", a.objective, "total, mean, worst, iae or p95 (default tune.objective)");
  tune->add_option("-o,--output", a.output, "write the tuned scenario (.yaml): the file's text with the new values");
  tune->add_option("--threads", a.threads, "worker threads (default: all cores); the result does not depend on it");
  tune->add_option("--set", a.sets, "override a scenario key: PATH=VALUE, e.g. tune.search.evaluations=300");
  tune->add_flag("-q,--quiet", a.quiet, "no progress output");

  auto* bound = app.add_subcommand(
      "bound", "the time-optimal lower bound on settling time of every case: no controller can settle faster");
  bound->add_option("scenario", a.scenario, "scenario file (YAML) with a linear plant (or nsc/lq design models)")
      ->required();
  bound->add_flag("--json", a.json, "one JSON object {\"bounds\": [...]}, SI units");
  bound->add_option("--tolerance", a.tolerance, "stop refining the grid when T* changes by less (default 1 us)");
  bound->add_option("-o,--output", a.output,
                    "also write the optimal inputs played back through the plant as runs (.h5, controller 'bound')");
  bound->add_option("--threads", a.threads, "cases in parallel (default: all cores); the result does not depend on it");
  bound->add_option("--set", a.sets, "override a scenario key: PATH=VALUE");
  bound->add_flag("--no-cache", a.no_cache, kNoCacheHelp);
  bound->add_flag("-q,--quiet", a.quiet, "no progress output");

  auto* validate = app.add_subcommand("validate", "check a scenario as run would, and run nothing");
  validate->add_option("scenario", a.scenario, "scenario file (YAML)")->required();
  validate->add_option("--set", a.sets, "override a scenario key: PATH=VALUE");

  auto* list = app.add_subcommand("list", "list plant and controller types with their parameters, units and defaults");

  const std::vector<std::string> names = {"run",    "design", "bode",  "plot",     "montecarlo",
                                          "report", "tune",   "bound", "validate", "list"};
  if (argc > 1) {
    const std::string first = argv[1];
    if (!first.empty() && first[0] != '-' && std::find(names.begin(), names.end(), first) == names.end())
      return unknown_subcommand(first, names);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  // The bounds (pztsim bound, comparison.bound, report) are cached across processes.
  scenario::set_bound_cache_directory(a.no_cache ? std::filesystem::path() : scenario::default_bound_cache_directory());
  // Every command loads its scenario with the designs checked on --threads threads
  // (scenarios/preflight.hpp); 0, the default, is every core.
  scenario::set_check_threads(a.threads);
  try {
    // The commands that compute for long and write files stop at a safe point on
    // SIGINT or SIGTERM and leave no partial file (core/interrupt.hpp).
    if (run->parsed() || bode->parsed() || mc->parsed() || tune->parsed()) install_interrupt_handlers();
    if (run->parsed()) return cmd_run(a);
    if (design->parsed()) return cmd_design(a);
    if (bode->parsed()) return cmd_bode(a);
    if (plot->parsed()) return cmd_plot(a);
    if (mc->parsed()) return cmd_montecarlo(a);
    if (report->parsed()) return cmd_report(a);
    if (tune->parsed()) return cmd_tune(a);
    if (bound->parsed()) return cmd_bound(a);
    if (validate->parsed()) return cmd_validate(a);
    if (list->parsed()) return cmd_list();
  } catch (const Interrupted& e) {
    std::cerr << "pztsim: interrupted by " << e.signal_name() << "; no output written\n";
    return e.exit_status();
  } catch (const ScenarioError& e) {
    std::cerr << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "pztsim: error: " << e.what() << "\n";
    return kExitRunFailed;
  }
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  // dispatch reports every error it expects; this is the net for the rest (an
  // exception thrown while the command line itself is being set up).
  try {
    return dispatch(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "pztsim: internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "pztsim: internal error: an unknown exception\n";
  }
  return kExitRunFailed;
}
