// pztsim bode: the frequency response of a scenario's plant.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/file_info.hpp"
#include "cli/output_path.hpp"
#include "cli/python_script.hpp"
#include "output/hdf5_writer.hpp"
#include "output/result_kind.hpp"
#include "pztsim/version.hpp"
#include "scenarios/bode.hpp"
#include "scenarios/loader.hpp"

namespace fs = std::filesystem;

namespace pztsim::cli {

namespace {

/// The default bode file: the scenario's output.file (the run file of `pztsim run`)
/// with "_bode" before its .h5, so it never names the run file.
fs::path default_bode_file(const scenario::Scenario& s) {
  std::string run_file = s.output.file;
  if (run_file.size() >= 3 && run_file.compare(run_file.size() - 3, 3, ".h5") == 0)
    run_file.resize(run_file.size() - 3);
  return fs::path(run_file + "_bode.h5");
}

}  // namespace

int cmd_bode(const Args& a) {
  const scenario::Scenario s = scenario::load_scenario(a.scenario, a.sets);
  fs::path out = a.output.empty() ? default_bode_file(s) : fs::path(a.output);
  if (out.extension() != ".h5") {
    std::cerr << out.string() << ": error: the output file must end in .h5\n";
    return kExitUsage;
  }
  // Checked before the computation and again just before writing (a run may have
  // written the file meanwhile).
  const auto holds_runs = [&] {
    if (output::result_file_kind(out) != "runs") return false;
    std::cerr << out.string()
              << ": error: the file holds the runs of pztsim run (group /runs); pztsim bode does not overwrite a "
                 "run file: give another -o FILE.h5, or remove it\n";
    return true;
  };
  if (holds_runs()) return kExitUsage;
  if (const std::string why = prepare_output_directory(out); !why.empty()) {
    std::cerr << out.string() << ": error: cannot write the output: " << why << "\n";
    return kExitUsage;
  }
  if (!a.quiet)
    std::cerr << "pztsim: bode of " << s.name << " (plant " << s.plant.type << "): linearised on " << s.bode.points
              << " points, " << s.bode.f_min << " ... " << s.bode.f_max << " Hz"
              << (s.bode.sweep ? "; sine sweep on " + std::to_string(s.bode.sweep_points) + " points" : "")
              << (s.bode.reference == "plant1" ? "; reference: the paper's plant (1)" : "") << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = scenario::compute_bode(s, [&](std::size_t i, std::size_t n) {
    if (a.progress)
      a.progress({.done = i,
                  .total = n,
                  .elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                  .unit = "frequencies"});
    if (!a.quiet) std::cerr << "\r  sweep " << i << "/" << n << std::flush;
  });
  if (!a.quiet && s.bode.sweep) std::cerr << "\n";
  const output::FileInfo info = file_info(s, s.source_file);
  if (holds_runs()) return kExitUsage;
  output::write_bode_hdf5(out, info, r.record);
  std::cout << scenario::format_bode_summary(r.summary, s.bode);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) std::cerr << "pztsim: wrote " << out.string() << " (" << wall << " s wall)\n";
  if (const int status = interrupt_after_output(out.string() + " written" + (a.no_png ? "" : "; the PNG is not drawn")))
    return status;
  if (!a.no_png) {
    fs::path png = out;
    png.replace_extension(".png");
    if (run_plot_script("plot_bode.py", {out.string(), "-o", png.string()}) == 0) {
      if (!a.quiet) std::cerr << "pztsim: wrote " << png.string() << "\n";
    } else {
      std::cerr << "pztsim: warning: the plot was not written (" << plot_script("plot_bode.py").string()
                << " failed); the data is in " << out.string() << "\n";
    }
  }
  return kExitOk;
}

}  // namespace pztsim::cli
