#pragma once
/// \file
/// Helpers of the command-line tests that run the pztsim binary (PZTSIM_BINARY): a
/// command's exit code with its output (stdout and stderr together, or apart), a
/// temporary directory, files of the source tree.

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/temp_dir.hpp"

namespace pztsim::cli_test {

namespace fs = std::filesystem;

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Exit status and output of a command.
struct Result {
  int code;         ///< exit status; -1 when the command did not exit normally
  std::string out;  ///< stdout and stderr together (run), or stdout alone (run_stdout)
};

/// Runs `pztsim ARGS` (a shell command line), in `cwd` when given; stderr goes with
/// stdout, or to /dev/null.
inline Result run_in(const std::string& args, const std::string& cwd, bool with_stderr) {
  const std::string cmd = (cwd.empty() ? "" : "cd '" + cwd + "' && ") + std::string(PZTSIM_BINARY) + " " + args +
                          (with_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p)) out += buf.data();
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}
inline Result run(const std::string& args, const std::string& cwd = "") { return run_in(args, cwd, true); }
inline Result run_stdout(const std::string& args) { return run_in(args, "", false); }

/// Exit status, stdout and stderr apart.
struct Output {
  int code;         ///< exit status; -1 when the command did not exit normally
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// Runs `command` through the shell, stderr into `err_file`.
inline Output shell(const std::string& command, const fs::path& err_file) {
  const std::string cmd = command + " 2>'" + err_file.string() + "'";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, "", "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p)) out += buf.data();
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, slurp(err_file)};
}

/// A fresh directory under the system's temporary directory, removed at the end.
using pztsim::test_util::TempDir;

/// `pztsim ARGS`, stderr kept apart in DIR/stderr.txt.
inline Output run_pztsim(const std::string& args, const TempDir& dir) {
  return shell(std::string(PZTSIM_BINARY) + " " + args, dir / "stderr.txt");
}

inline void write_file(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }
inline void write(const fs::path& p, const std::string& text) { write_file(p, text); }

inline std::string example(const std::string& name) {
  return std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/" + name;
}

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace pztsim::cli_test
