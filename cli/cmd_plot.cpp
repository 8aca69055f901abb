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

}  // namespace

int cmd_plot(const Args& a) {
  const fs::path in(a.file);
  if (!fs::exists(in)) {
    std::cerr << a.file << ": error: cannot open: No such file or directory\n";
    return kExitUsage;
  }
  fs::path png = a.output.empty() ? fs::path(in).replace_extension(".png") : fs::path(a.output);
  std::string cmd = std::string("/usr/bin/python3 ") + shell_quoted(std::string(PZTSIM_SOURCE_DIR) + "/output/plot_runs.py") +
                    " " + shell_quoted(in.string()) + " -o " + shell_quoted(png.string());
  for (const auto& c : a.cases) cmd += " --case " + shell_quoted(c);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) return WIFEXITED(rc) ? (WEXITSTATUS(rc) == 0 ? kExitRunFailed : WEXITSTATUS(rc)) : kExitRunFailed;
  return kExitOk;
}

}  // namespace pztsim::cli
