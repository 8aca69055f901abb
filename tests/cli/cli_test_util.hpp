#pragma once
// Helpers shared by the command-line tests: run the pztsim binary, a temporary
// directory, files of the source tree.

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

namespace pztsim::cli_test {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string out;  ///< stdout and stderr together
};

/// Runs `pztsim ARGS` (a shell command line), in `cwd` when given, and collects its
/// output (stdout and stderr together, or stdout alone) and exit code.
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

/// A fresh directory under the system's temporary directory, removed at the end.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("pztsim_cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  fs::path operator/(const std::string& s) const { return path_ / s; }
  const fs::path& path() const { return path_; }
  bool empty() const { return fs::is_empty(path_); }
  /// The names of the files in the directory (not recursive), sorted.
  std::vector<std::string> names() const {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(path_)) v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
  }

 private:
  fs::path path_;
  static inline int counter_ = 0;
};

inline std::string example(const std::string& name) {
  return std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/" + name;
}

inline void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace pztsim::cli_test
