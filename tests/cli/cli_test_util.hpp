#pragma once
/// \file
/// Helpers of the command-line tests that run the pztsim binary (PZTSIM_BINARY):
/// a command's exit code with its stdout and stderr apart, a temporary directory.

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace pztsim::cli_test {

namespace fs = std::filesystem;

struct Output {
  int code;         ///< exit status; -1 when the command did not exit normally
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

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
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = fs::temp_directory_path() /
            ("pztsim_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  fs::path operator/(const std::string& s) const { return path_ / s; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  static inline int counter_ = 0;
};

/// `pztsim ARGS`, stderr kept apart in DIR/stderr.txt.
inline Output run_pztsim(const std::string& args, const TempDir& dir) {
  return shell(std::string(PZTSIM_BINARY) + " " + args, dir / "stderr.txt");
}

inline void write_file(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

inline std::string example(const std::string& name) {
  return std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/" + name;
}

}  // namespace pztsim::cli_test
