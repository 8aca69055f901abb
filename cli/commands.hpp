#pragma once
/// \file
/// The subcommands of the `pztsim` program, one source file each (cli/cmd_*.cpp);
/// cli/main.cpp parses the command line and dispatches.
///
/// Exit codes: 0 success; 1 when a run failed (the file is still written, with each
/// run's status); 2 for a usage or scenario error (nothing is written).

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace pztsim::cli {

inline constexpr int kExitOk = 0, kExitRunFailed = 1, kExitUsage = 2;

/// How far a long command has got, for a caller that draws its own progress (the
/// Python module): `done` of `total` `unit` ("samples", "evaluations", "cases",
/// "frequencies") after
/// `elapsed_s` seconds.
struct Progress {
  std::uint64_t done = 0, total = 0;
  double elapsed_s = 0;
  const char* unit = "";
};

/// Everything the subcommands read from the command line.
struct Args {
  std::string scenario;            ///< the scenario file (run, design, bode, validate)
  std::string output;              ///< -o
  std::vector<std::string> sets;   ///< --set PATH=VALUE
  bool json = false;               ///< design --json
  bool quiet = false;              ///< -q: no progress output (errors are still printed)
  bool no_png = false;             ///< bode --no-png
  std::string file;                ///< plot: the result file
  std::vector<std::string> cases;  ///< plot --cases
  // montecarlo:
  std::optional<std::uint64_t> samples;  ///< -n
  std::optional<std::uint64_t> seed;     ///< --seed
  std::optional<std::uint64_t> replay;   ///< --replay K
  unsigned threads = 0;                  ///< --threads; 0: all cores
  bool resume = false;                   ///< --resume
  // report:
  std::string format = "md";  ///< --format md|html
  // tune:
  std::string controller;  ///< --controller NAME
  std::string objective;   ///< --objective (overrides tune.objective)
  // bound:
  std::string tolerance;  ///< --tolerance (a time)
  bool no_cache = false;  ///< bound, run, report --no-cache: the bounds are computed again and not cached on disk
  bool bound = false;     ///< report --bound: the bound at the nominal point (as comparison.bound: true)
  /// Not from the command line: called as montecarlo, tune, bound and bode go on, with -q as
  /// without (what the terminal shows is -q's business); one call at a time, on the
  /// calling thread (bound: on the worker that finished the case).
  std::function<void(const Progress&)> progress;
};

int cmd_run(const Args& a);
int cmd_design(const Args& a);
int cmd_bode(const Args& a);
int cmd_validate(const Args& a);
int cmd_plot(const Args& a);
int cmd_montecarlo(const Args& a);
int cmd_report(const Args& a);
int cmd_tune(const Args& a);
int cmd_bound(const Args& a);
int cmd_list();

}  // namespace pztsim::cli
