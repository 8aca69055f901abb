// pztsim plot: draws a result file: the responses of a run file (output/plot_runs.py:
// steps, with the settling time against the step size, and staircases, triangle scans
// and sines, with their per-segment metrics), the hysteresis loops of open_loop runs
// (plot_hysteresis.py), a frequency response (plot_bode.py).
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>

#include "cli/commands.hpp"
#include "cli/output_path.hpp"
#include "cli/python_script.hpp"
#include "output/hdf5_reader.hpp"
#include "output/result_kind.hpp"
#include "scenarios/registry.hpp"

namespace fs = std::filesystem;

namespace pztsim::cli {

// plot_runs.py checks the file (a run file of pztsim run) and the case names (did
// you mean, or the list of cases) and exits 2 for them; the script's exit status
// is passed on.
int cmd_plot(const Args& a) {
  const fs::path in(a.file);
  std::error_code ec;
  if (!fs::exists(in, ec)) {
    std::cerr << a.file << ": error: cannot open: No such file or directory\n";
    return kExitUsage;
  }
  if (!fs::is_regular_file(in, ec)) {
    std::cerr << a.file << ": error: not a file (pztsim plot draws a run file written by pztsim run)\n";
    return kExitUsage;
  }
  // The script that draws this kind of file: the responses of the runs to their
  // cases, steps or beyond (plot_runs.py), the hysteresis loops of open_loop runs
  // (plot_hysteresis.py), or a frequency response (plot_bode.py). Only the first
  // have cases to choose.
  const std::string kind = output::result_file_kind(in);
  if (kind == "montecarlo") {
    std::cerr << "pztsim plot: error: " << a.file
              << " is a study file of pztsim montecarlo (one row per sample, no traces): draw one sample with "
                 "pztsim montecarlo SCENARIO --replay K, then pztsim plot on the file it writes\n";
    return kExitUsage;
  }
  if (kind == "other") {
    std::cerr << "pztsim plot: error: " << a.file
              << " is not a run file of pztsim run nor a frequency response of pztsim bode: it is an HDF5 file "
                 "with no /runs and no /bode group (docs/hdf5-format.md)\n";
    return kExitUsage;
  }
  std::string name = "plot_runs.py";
  // A run or bode file is read here first, whole: the reader checks every object the
  // scripts draw (docs/hdf5-format.md, "What the reader checks"), so that a damaged
  // file is reported by the object that is wrong, never as a Python traceback.
  try {
    if (kind == "bode") {
      name = "plot_bode.py";
      (void)output::read_bode_hdf5(in);
      (void)output::read_file_info(in);
    } else if (kind == "runs") {
      const auto runs = output::read_hdf5(in);
      (void)output::read_file_info(in);
      // Runs of a type driven by its own signal (open_loop: no step) are hysteresis loops.
      const bool open = !runs.empty() && std::all_of(runs.begin(), runs.end(), [](const output::RunRecord& r) {
        const scenario::ControllerType* t = scenario::find_controller_type(r.controller_type);
        return t != nullptr && !t->needs_step;
      });
      if (open) name = "plot_hysteresis.py";
    }
  } catch (const output::OutputError& e) {
    std::cerr << "pztsim plot: error: " << e.what() << "\n";
    return kExitUsage;
  }
  if (name != "plot_runs.py" && !a.cases.empty()) {
    std::cerr << a.file << ": error: --cases chooses step-response cases; this file holds "
              << (kind == "bode" ? "a frequency response (pztsim bode)" : "open_loop runs (hysteresis loops)")
              << ", drawn whole\n";
    return kExitUsage;
  }
  if (const std::string why = plot_script_problem(name); !why.empty()) {
    std::cerr << "pztsim plot: error: " << why << "\n";
    return kExitRunFailed;
  }
  const fs::path png = a.output.empty() ? fs::path(in).replace_extension(".png") : fs::path(a.output);
  if (const std::string why = existing_output_directory_problem(png); !why.empty()) {
    std::cerr << png.string() << ": error: cannot write the plot: " << why << "\n";
    return kExitUsage;
  }
  std::vector<std::string> args = {in.string(), "-o", png.string()};
  if (name == "plot_runs.py") args.insert(args.end(), {"--prog", "pztsim plot"});
  for (const auto& c : a.cases) args.insert(args.end(), {"--case", c});
  const int rc = run_plot_script(name, args);
  if (rc == -1) {
    std::cerr << "pztsim plot: error: " << kPython << " did not start or was killed\n";
    return kExitRunFailed;
  }
  return rc;  // 0, 1 (no run to draw) or 2 (not a run file, unknown case)
}

}  // namespace pztsim::cli
