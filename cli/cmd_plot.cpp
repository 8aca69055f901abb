// pztsim plot: draws the runs of a result file with output/plot_runs.py.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "cli/commands.hpp"

namespace fs = std::filesystem;

namespace pztsim::cli {

namespace {

/// A shell word: single-quoted, with embedded single quotes escaped.
std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (const char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

constexpr const char* kPython = "/usr/bin/python3";

}  // namespace

// The script checks the file (a run file of pztsim run, not a bode file or
// anything else) and the case names (did you mean, or the list of cases) and
// exits 2 for them; its exit status is passed on.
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
  const fs::path script = fs::path(PZTSIM_SOURCE_DIR) / "output" / "plot_runs.py";
  if (!fs::exists(script, ec) || !fs::exists(kPython, ec)) {
    std::cerr << "pztsim plot: error: needs " << kPython << " and " << script.string()
              << " (with h5py, matplotlib and yaml: tools/install-deps.sh)\n";
    return kExitRunFailed;
  }
  const fs::path png = a.output.empty() ? fs::path(in).replace_extension(".png") : fs::path(a.output);
  std::string cmd = std::string(kPython) + " " + shell_quoted(script.string()) + " " + shell_quoted(in.string()) +
                    " -o " + shell_quoted(png.string()) + " --prog " + shell_quoted("pztsim plot");
  for (const auto& c : a.cases) cmd += " --case " + shell_quoted(c);
  const int rc = std::system(cmd.c_str());
  if (rc == -1) {
    std::cerr << "pztsim plot: error: cannot start " << kPython << "\n";
    return kExitRunFailed;
  }
  if (!WIFEXITED(rc)) return kExitRunFailed;  // killed by a signal
  return WEXITSTATUS(rc);  // 0, 1 (no run to draw) or 2 (not a run file, unknown case)
}

}  // namespace pztsim::cli
