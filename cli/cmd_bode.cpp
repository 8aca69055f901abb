// pztsim bode: the frequency response of a scenario's plant.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "cli/commands.hpp"
#include "output/hdf5_writer.hpp"
#include "pztsim/version.hpp"
#include "scenarios/bode.hpp"
#include "scenarios/loader.hpp"

namespace fs = std::filesystem;

namespace pztsim::cli {

int cmd_bode(const Args& a) {
  const scenario::Scenario s = scenario::load_scenario(a.scenario, a.sets);
  fs::path out = a.output.empty() ? fs::path("results") / (s.name + "_bode.h5") : fs::path(a.output);
  if (out.extension() != ".h5") {
    std::cerr << out.string() << ": error: the output file must end in .h5\n";
    return kExitUsage;
  }
  if (out.has_parent_path() && !fs::exists(out.parent_path())) fs::create_directories(out.parent_path());
  if (!a.quiet)
    std::cerr << "pztsim: bode of " << s.name << " (plant " << s.plant.type << "): linearised on "
              << s.bode.points << " points, " << s.bode.f_min << " ... " << s.bode.f_max << " Hz"
              << (s.bode.sweep ? "; sine sweep on " + std::to_string(s.bode.sweep_points) + " points" : "") << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = scenario::compute_bode(s, [&](std::size_t i, std::size_t n) {
    if (!a.quiet) std::cerr << "\r  sweep " << i << "/" << n << std::flush;
  });
  if (!a.quiet && s.bode.sweep) std::cerr << "\n";
  output::FileInfo info;
  info.software_version = kVersion;
  info.scenario_yaml = scenario::resolved_yaml(s);
  info.created_utc = output::utc_now_iso8601();
  info.scenario_file = s.source_file;
  output::write_bode_hdf5(out, info, r.record);
  const auto& m = r.summary;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "linearised vs (1): max |dmag| = %.3f dB at %.1f Hz (up to 2 kHz), max |dphase| = %.2f deg at "
                "%.1f Hz (up to 1 kHz)\n",
                m.max_db_vs_model1, m.max_db_f, m.max_deg_vs_model1, m.max_deg_f);
  std::cout << buf;
  if (s.bode.sweep) {
    std::snprintf(buf, sizeof buf,
                  "sweep vs linearised: max |dmag| = %.3f dB at %.1f Hz, max |dphase| = %.2f deg at %.1f Hz, "
                  "max residual %.3g\n",
                  m.max_db_sweep_vs_lin, m.max_db_sweep_f, m.max_deg_sweep_vs_lin, m.max_deg_sweep_f,
                  m.max_sweep_residual);
    std::cout << buf;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) std::cerr << "pztsim: wrote " << out.string() << " (" << wall << " s wall)\n";
  if (!a.no_png) {
    fs::path png = out;
    png.replace_extension(".png");
    const std::string cmd = std::string("/usr/bin/python3 '") + PZTSIM_SOURCE_DIR + "/output/plot_bode.py' '" +
                            out.string() + "' -o '" + png.string() + "'";
    if (std::system(cmd.c_str()) == 0) {
      if (!a.quiet) std::cerr << "pztsim: wrote " << png.string() << "\n";
    } else {
      std::cerr << "pztsim: warning: the plot was not written (" << cmd << " failed); the data is in "
                << out.string() << "\n";
    }
  }
  return kExitOk;
}

}  // namespace pztsim::cli
