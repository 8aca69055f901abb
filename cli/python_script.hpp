#pragma once
/// \file
/// The drawing scripts of pztsim (output/plot_*.py), run with Debian's Python
/// (/usr/bin/python3, with h5py, matplotlib, numpy and yaml: tools/install-deps.sh),
/// not whatever python3 comes first on the PATH.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace pztsim::cli {

inline constexpr const char* kPython = "/usr/bin/python3";

/// A shell word: single-quoted, with embedded single quotes escaped.
inline std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (const char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

/// output/NAME in the source tree.
inline std::filesystem::path plot_script(const std::string& name) {
  return std::filesystem::path(PZTSIM_SOURCE_DIR) / "output" / name;
}

/// "" when the interpreter and the script exist, else what is missing.
inline std::string plot_script_problem(const std::string& name) {
  std::error_code ec;
  const std::filesystem::path script = plot_script(name);
  if (std::filesystem::exists(script, ec) && std::filesystem::exists(kPython, ec)) return "";
  return std::string("needs ") + kPython + " and " + script.string() +
         " (with h5py, matplotlib and yaml: tools/install-deps.sh)";
}

/// Runs output/NAME with the arguments (each quoted); returns its exit status, or −1
/// when it could not start or was killed by a signal.
inline int run_plot_script(const std::string& name, const std::vector<std::string>& args) {
  std::string cmd = std::string(kPython) + " " + shell_quoted(plot_script(name).string());
  for (const auto& a : args) cmd += " " + shell_quoted(a);
  const int rc = std::system(cmd.c_str());
  if (rc == -1 || !WIFEXITED(rc)) return -1;
  return WEXITSTATUS(rc);
}

}  // namespace pztsim::cli
