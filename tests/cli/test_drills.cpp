// Failure drills: what pztsim does when its output cannot be written, when the disk
// fills up, when it is interrupted, and when the solver cannot meet its tolerance.
//
// Each drill runs the pztsim binary in a forked child (fork/exec, so that the child
// can be given a file-size limit or be sent a signal), in a temporary directory, and
// checks the outcome against facts that do not come from pztsim: the C library's
// text for the errno the situation must give (ENOTDIR, ENOENT, EFBIG), the exit
// status shells expect of a process that stops on a signal (128 + signal number),
// the bytes of a previous result file, and the list of files left in the directory.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "core/interrupt.hpp"
#include "output/hdf5_reader.hpp"
#include "output/hdf5_writer.hpp"
#include "output/study_writer.hpp"
#include "tests/cli/cli_test_util.hpp"
#include "tests/study_tables.hpp"

namespace test_drills {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim::cli_test;
using Clock = std::chrono::steady_clock;

namespace {

struct Spawn {
  std::vector<std::string> args;        ///< after "pztsim"
  std::string cwd;                      ///< working directory of the child
  std::optional<rlim_t> file_size_max;  ///< RLIMIT_FSIZE in the child (SIGXFSZ ignored)
  int signal = 0;                       ///< sent to the child once stderr contains `signal_after`
  std::string signal_after;
  /// Instead of `signal_after`: the signal is sent once these files (in `cwd`) all
  /// exist, and stdout, a pipe of one page, is not read until then, so that a child
  /// that prints more than a page and its stdio buffer is held in that print.
  std::vector<std::string> signal_when_files;
  double timeout_s = 30;                ///< the child is killed (SIGKILL) after this long
};

struct Outcome {
  bool exited = false;
  int code = -1;         ///< exit status, when exited
  int term_signal = 0;   ///< the signal that ended it, when it did not exit
  bool signal_sent = false;
  bool timed_out = false;
  double after_signal_s = -1;  ///< seconds from the signal to the child's end
  std::string out, err;
};

/// Runs pztsim as described by `s` and collects its stdout and stderr.
Outcome spawn(const Spawn& s) {
  std::vector<std::string> argv_s = {PZTSIM_BINARY};
  argv_s.insert(argv_s.end(), s.args.begin(), s.args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  int out_pipe[2], err_pipe[2];
  if (pipe(out_pipe) != 0 || pipe(err_pipe) != 0) {
    ADD_FAILURE() << "pipe: " << std::strerror(errno);
    return {};
  }
  const bool hold_stdout = !s.signal_when_files.empty();
  if (hold_stdout && fcntl(out_pipe[1], F_SETPIPE_SZ, 4096) < 0) ADD_FAILURE() << "F_SETPIPE_SZ: " << std::strerror(errno);
  const pid_t pid = fork();
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    dup2(out_pipe[1], 1);
    dup2(err_pipe[1], 2);
    close(out_pipe[0]), close(out_pipe[1]), close(err_pipe[0]), close(err_pipe[1]);
    if (!s.cwd.empty() && chdir(s.cwd.c_str()) != 0) _exit(120);
    // The defaults a shell gives a foreground command, whatever the test runner set.
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    if (s.file_size_max) {
      // A full disk: write() past the limit fails with EFBIG instead of raising SIGXFSZ.
      signal(SIGXFSZ, SIG_IGN);
      const rlimit lim{*s.file_size_max, *s.file_size_max};
      if (setrlimit(RLIMIT_FSIZE, &lim) != 0) _exit(121);
    }
    execv(argv[0], argv.data());
    _exit(122);
  }
  close(out_pipe[1]);
  close(err_pipe[1]);
  Outcome o;
  const auto start = Clock::now();
  Clock::time_point signalled;
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_fds = 2;
  char buf[4096];
  while (open_fds > 0) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (elapsed > s.timeout_s && !o.timed_out) {
      o.timed_out = true;
      kill(pid, SIGKILL);
    }
    // A held stdout is left out of the poll (a negative fd is ignored).
    const bool holding = hold_stdout && !o.signal_sent && !o.timed_out;
    if (holding && fds[0].fd >= 0) fds[0].fd = -1 - fds[0].fd;
    if (!holding && fds[0].fd < -1) fds[0].fd = -1 - fds[0].fd;
    if (poll(fds, 2, 50) < 0 && errno != EINTR) break;
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || (fds[k].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      const ssize_t n = read(fds[k].fd, buf, sizeof buf);
      if (n <= 0) {
        close(fds[k].fd);
        fds[k].fd = -1;
        --open_fds;
      } else {
        (k == 0 ? o.out : o.err).append(buf, static_cast<std::size_t>(n));
      }
    }
    bool due = false;
    if (s.signal != 0 && !o.signal_sent) {
      if (hold_stdout) {
        due = true;
        for (const auto& f : s.signal_when_files) due = due && fs::exists(fs::path(s.cwd) / f);
      } else {
        due = o.err.find(s.signal_after) != std::string::npos;
      }
    }
    if (due) {
      kill(pid, s.signal);
      o.signal_sent = true;
      signalled = Clock::now();
    }
  }
  int st = 0;
  waitpid(pid, &st, 0);
  if (o.signal_sent) o.after_signal_s = std::chrono::duration<double>(Clock::now() - signalled).count();
  o.exited = WIFEXITED(st);
  if (o.exited) o.code = WEXITSTATUS(st);
  if (WIFSIGNALED(st)) o.term_signal = WTERMSIG(st);
  return o;
}

/// `pztsim ARGS` in `dir`, with a file-size limit when given.
Outcome pztsim_in(const TempDir& dir, std::vector<std::string> args, std::optional<rlim_t> file_size_max = {}) {
  Spawn s;
  s.args = std::move(args);
  s.cwd = dir.path().string();
  s.file_size_max = file_size_max;
  return spawn(s);
}

/// `pztsim ARGS` in `dir`, sent `sig` once its stderr contains `after`.
Outcome pztsim_signalled(const TempDir& dir, std::vector<std::string> args, int sig, const std::string& after,
                         double timeout_s = 30) {
  Spawn s;
  s.args = std::move(args);
  s.cwd = dir.path().string();
  s.signal = sig;
  s.signal_after = after;
  s.timeout_s = timeout_s;
  return spawn(s);
}

/// A double integrator under the level-0 LQ gain (as scenarios/examples/
/// double_integrator.yaml), one controller; `extra` adds or overrides top-level keys.
std::string scenario(const std::string& cases, const std::string& duration, const std::string& grid,
                     const std::string& solver) {
  return "name: drill\n"
         "plant:\n"
         "  type: state_space\n"
         "  A: [[0, 1], [0, 0]]\n"
         "  B: [0, 1e6]\n"
         "  C: [1, 0]\n"
         "  state_names: [position, velocity]\n"
         "  state_units: [m, m/s]\n"
         "  u_bar: \"12.5 um\"\n"
         "controllers:\n"
         "  - name: lq\n"
         "    type: lq\n"
         "    design_model: {a1: 0, a2: 0, b_tilde: \"1e6 1/s^2\"}\n"
         "    omega: \"300 Hz\"\n"
         "    zeta: 0.785\n"
         "cases: " + cases + "\n"
         "duration: \"" + duration + "\"\n"
         "solver: " + solver + "\n"
         "output: {file: out.h5, grid: \"" + grid + "\"}\n";
}

/// A short scenario: two runs of 5 ms, done in well under a second.
std::string short_scenario() { return scenario("[\"1 um\", \"3 um\"]", "5 ms", "10 us", "{rtol: 1e-9, atol_scale: 1e-9}"); }

/// One run that would take minutes: 100 s of a settled loop sampled every 1 ms, with
/// the step held to 1 us (1e8 steps). A signal sent once it has started arrives mid-run.
std::string endless_scenario() {
  return scenario("[\"1 um\"]", "100 s", "1 ms", "{rtol: 1e-9, atol_scale: 1e-9, max_step: \"1 us\"}");
}

std::vector<std::string> names_except(const TempDir& dir, const std::vector<std::string>& known) {
  std::vector<std::string> v;
  for (const auto& n : dir.names())
    if (std::find(known.begin(), known.end(), n) == known.end()) v.push_back(n);
  return v;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// ---------------------------------------------------------------------------
// Drill 1: an output that cannot be written
// ---------------------------------------------------------------------------

// -o under a regular file: the directory of the output is a file (ENOTDIR). The
// error names the output and the reason, comes before any run (no progress, no
// table), exits 2 and leaves nothing behind.
TEST(DrillOutput, RunUnderARegularFileFailsBeforeRunning) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  write_file(dir / "afile", "a regular file\n");
  const auto o = pztsim_in(dir, {"run", "s.yaml", "-o", "afile/x.h5"});
  EXPECT_TRUE(o.exited);
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_TRUE(contains(o.err, "afile/x.h5: error: cannot write the output: 'afile' is not a directory")) << o.err;
  EXPECT_FALSE(contains(o.err, "[ 1/2]")) << "a run was simulated: " << o.err;
  EXPECT_TRUE(o.out.empty()) << o.out;
  EXPECT_EQ(joined(names_except(dir, {"s.yaml", "afile"})), "");
  EXPECT_EQ(slurp(dir / "afile"), "a regular file\n");
}

// A parent that must be created under a regular file: the reason is the C library's
// text for ENOTDIR.
TEST(DrillOutput, RunWhoseDirectoryCannotBeCreated) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  write_file(dir / "afile", "x");
  const auto o = pztsim_in(dir, {"run", "s.yaml", "-o", "afile/sub/x.h5", "-q"});
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_TRUE(contains(o.err, "afile/sub/x.h5: error: cannot write the output: cannot create the directory "
                              "'afile/sub': " + std::string(std::strerror(ENOTDIR))))
      << o.err;
  EXPECT_EQ(joined(names_except(dir, {"s.yaml", "afile"})), "");
}

// A missing parent directory is created (with its parents), and the files are
// written there complete, without a .partial left.
TEST(DrillOutput, RunCreatesAMissingDirectory) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  const auto o = pztsim_in(dir, {"run", "s.yaml", "-o", "new/deeper/x.h5", "-q"});
  EXPECT_EQ(o.code, 0) << o.err;
  const fs::path d = dir / "new/deeper";
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(d)) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(joined(files), "x.csv, x.h5");
  EXPECT_EQ(pztsim::output::read_hdf5(d / "x.h5").size(), 2u);
}

TEST(DrillOutput, BodeUnderARegularFileFailsBeforeComputing) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  write_file(dir / "afile", "x");
  const auto o = pztsim_in(dir, {"bode", "s.yaml", "-o", "afile/b.h5", "--no-png"});
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_TRUE(contains(o.err, "afile/b.h5: error: cannot write the output: 'afile' is not a directory")) << o.err;
  EXPECT_TRUE(o.out.empty()) << o.out;
  EXPECT_EQ(joined(names_except(dir, {"s.yaml", "afile"})), "");
}

TEST(DrillOutput, BodeWhoseDirectoryCannotBeCreated) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  write_file(dir / "afile", "x");
  const auto o = pztsim_in(dir, {"bode", "s.yaml", "-o", "afile/sub/b.h5", "--no-png", "-q"});
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_TRUE(contains(o.err, "cannot create the directory 'afile/sub': " + std::string(std::strerror(ENOTDIR))))
      << o.err;
  EXPECT_EQ(joined(names_except(dir, {"s.yaml", "afile"})), "");
}

// pztsim plot writes its PNG where -o says and creates no directory: a directory
// that is a file or does not exist is reported before any script runs, for a run
// file and a bode file alike, with exit status 2 and nothing written.
TEST(DrillOutput, PlotIntoADirectoryThatIsAFileOrMissing) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  write_file(dir / "afile", "x");
  ASSERT_EQ(pztsim_in(dir, {"run", "s.yaml", "-o", "run.h5", "-q"}).code, 0);
  ASSERT_EQ(pztsim_in(dir, {"bode", "s.yaml", "-o", "b.h5", "-q", "--no-png"}).code, 0);
  const auto before = dir.names();
  for (const std::string file : {"run.h5", "b.h5"}) {
    const auto o = pztsim_in(dir, {"plot", file, "-o", "afile/x.png"});
    EXPECT_EQ(o.code, 2) << o.err;
    EXPECT_TRUE(contains(o.err, "afile/x.png: error: cannot write the plot: 'afile' is not a directory")) << o.err;
    const auto m = pztsim_in(dir, {"plot", file, "-o", "nodir/x.png"});
    EXPECT_EQ(m.code, 2) << m.err;
    EXPECT_TRUE(contains(m.err, "nodir/x.png: error: cannot write the plot: the directory 'nodir' does not exist"))
        << m.err;
  }
  EXPECT_EQ(dir.names(), before);
}

// The writer itself (what every writing command goes through): a missing directory
// and a directory that is a file give an OutputError naming the final file, the
// .partial it tried to create and the C library's text for ENOENT / ENOTDIR.
TEST(DrillOutput, WriterNamesThePathAndTheReason) {
  TempDir dir("drill");
  write_file(dir / "afile", "x");
  const pztsim::output::FileInfo info;
  for (const auto& [sub, err] : {std::pair<std::string, int>{"missing/x.h5", ENOENT}, {"afile/x.h5", ENOTDIR}}) {
    const fs::path file = dir / sub;
    try {
      pztsim::output::write_hdf5(file, info, {});
      ADD_FAILURE() << "no error for " << file;
    } catch (const pztsim::output::OutputError& e) {
      const std::string what = e.what();
      EXPECT_TRUE(contains(what, "'" + file.string() + "'")) << what;
      EXPECT_TRUE(contains(what, file.string() + ".partial")) << what;
      EXPECT_TRUE(contains(what, std::strerror(err))) << what;
    }
  }
  EXPECT_EQ(joined(dir.names()), "afile");
}

// ---------------------------------------------------------------------------
// Drill 2: a full disk
// ---------------------------------------------------------------------------

/// The bytes of every file in `dir`, by name.
std::vector<std::pair<std::string, std::string>> contents(const TempDir& dir) {
  std::vector<std::pair<std::string, std::string>> v;
  for (const auto& n : dir.names()) v.emplace_back(n, slurp(dir / n));
  return v;
}

// The file-size limit is a quarter of the size the result file has when written
// without a limit, so the HDF5 write must fail midway with EFBIG. The error names
// the file and the C library's text for EFBIG, the exit status is 1, the previous
// result (run.h5 and run.csv of a first run) is left byte for byte, and no .partial
// remains.
TEST(DrillFullDisk, RunKeepsThePreviousResultAndLeavesNoPartial) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  const auto first = pztsim_in(dir, {"run", "s.yaml", "-o", "run.h5", "-q"});
  ASSERT_EQ(first.code, 0) << first.err;
  const auto size = fs::file_size(dir / "run.h5");
  ASSERT_GT(size, 16384u);
  const auto before = contents(dir);
  const auto o = pztsim_in(dir, {"run", "s.yaml", "-o", "run.h5", "-q"}, size / 4);
  EXPECT_TRUE(o.exited) << "killed by signal " << o.term_signal;
  EXPECT_EQ(o.code, 1) << o.err;
  EXPECT_TRUE(contains(o.err, "run.h5")) << o.err;
  EXPECT_TRUE(contains(o.err, std::strerror(EFBIG))) << o.err;
  // One line names both the file and the reason (HDF5's own text has line breaks).
  const auto at = o.err.find(std::strerror(EFBIG));
  const auto line_start = o.err.rfind('\n', at == std::string::npos ? 0 : at);
  const std::string line = o.err.substr(line_start == std::string::npos ? 0 : line_start + 1,
                                        o.err.find('\n', at == std::string::npos ? 0 : at) - line_start - 1);
  EXPECT_TRUE(contains(line, "run.h5")) << "the line with the reason: " << line;
  EXPECT_TRUE(o.out.empty()) << "a table was printed: " << o.out;
  EXPECT_EQ(contents(dir), before) << "files now: " << joined(dir.names());
}

TEST(DrillFullDisk, RunWithoutPreviousResultLeavesNothing) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  const auto o = pztsim_in(dir, {"run", "s.yaml", "-o", "run.h5", "-q"}, rlim_t{8192});
  EXPECT_EQ(o.code, 1) << o.err;
  EXPECT_TRUE(contains(o.err, "run.h5")) << o.err;
  EXPECT_TRUE(contains(o.err, std::strerror(EFBIG))) << o.err;
  EXPECT_EQ(joined(names_except(dir, {"s.yaml"})), "");
}

TEST(DrillFullDisk, BodeLeavesNothing) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", short_scenario());
  const auto first = pztsim_in(dir, {"bode", "s.yaml", "-o", "b.h5", "--no-png", "-q"});
  ASSERT_EQ(first.code, 0) << first.err;
  const auto size = fs::file_size(dir / "b.h5");
  fs::remove(dir / "b.h5");
  const auto o = pztsim_in(dir, {"bode", "s.yaml", "-o", "b.h5", "--no-png", "-q"}, size / 2);
  EXPECT_EQ(o.code, 1) << o.err;
  EXPECT_TRUE(contains(o.err, "b.h5")) << o.err;
  EXPECT_TRUE(contains(o.err, std::strerror(EFBIG))) << o.err;
  EXPECT_EQ(joined(names_except(dir, {"s.yaml"})), "");
}

// ---------------------------------------------------------------------------
// Drill 3: SIGINT and SIGTERM
// ---------------------------------------------------------------------------

/// The signal is sent once pztsim has printed its first line (before the first run
/// starts); the run would last minutes, so the signal arrives mid-simulation. It
/// must stop within seconds (5 s allowed, for a loaded machine), print the message,
/// exit 128 + the signal, and leave no file at all.
void interrupt_mid_run(int sig, const std::string& name) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", endless_scenario());
  const auto o = pztsim_signalled(dir, {"run", "s.yaml", "-o", "run.h5"}, sig, "1 runs,", 20);
  ASSERT_TRUE(o.signal_sent) << o.err;
  EXPECT_FALSE(o.timed_out);
  EXPECT_TRUE(o.exited) << "killed by signal " << o.term_signal;
  EXPECT_EQ(o.code, 128 + sig) << o.err;
  EXPECT_TRUE(contains(o.err, "pztsim: interrupted by " + name + "; no output written")) << o.err;
  EXPECT_FALSE(contains(o.err, "[ 1/1]")) << "the run was not interrupted: " << o.err;
  EXPECT_LT(o.after_signal_s, 5.0);  // the run alone would take minutes
  EXPECT_TRUE(o.out.empty()) << o.out;
  EXPECT_EQ(joined(names_except(dir, {"s.yaml"})), "");
}

TEST(DrillInterrupt, SigintMidRunLeavesNoFile) { interrupt_mid_run(SIGINT, "SIGINT"); }
TEST(DrillInterrupt, SigtermMidRunLeavesNoFile) { interrupt_mid_run(SIGTERM, "SIGTERM"); }

// An earlier result under the final name is left as it was.
TEST(DrillInterrupt, SigintKeepsThePreviousResult) {
  TempDir dir("drill");
  write_file(dir / "short.yaml", short_scenario());
  write_file(dir / "s.yaml", endless_scenario());
  ASSERT_EQ(pztsim_in(dir, {"run", "short.yaml", "-o", "run.h5", "-q"}).code, 0);
  const auto before = contents(dir);
  const auto o = pztsim_signalled(dir, {"run", "s.yaml", "-o", "run.h5"}, SIGINT, "1 runs,");
  EXPECT_EQ(o.code, 130) << o.err;
  EXPECT_EQ(contents(dir), before) << "files now: " << joined(dir.names());
}

// A signal sent once the last run is reported lands while the file is written or
// just after: either no file at all ("no output written"), or the complete pair of
// files, readable, with its one run, and the message saying so. Never a .partial,
// never a half file; the exit status is 128 + SIGINT either way.
TEST(DrillInterrupt, SigintDuringTheWriteLeavesAllOrNothing) {
  TempDir dir("drill");
  // One run of 4 s sampled every 20 us: 2e5 samples, some 30 MB to write.
  write_file(dir / "s.yaml", scenario("[\"1 um\"]", "4 s", "20 us", "{rtol: 1e-9, atol_scale: 1e-9}"));
  const auto o = pztsim_signalled(dir, {"run", "s.yaml", "-o", "run.h5"}, SIGINT, "[ 1/1]", 60);
  ASSERT_TRUE(o.signal_sent) << o.err;
  EXPECT_TRUE(o.exited) << "killed by signal " << o.term_signal;
  EXPECT_EQ(o.code, 130) << o.err;
  const auto left = names_except(dir, {"s.yaml"});
  ::testing::Test::RecordProperty("outcome", left.empty() ? "no file" : "complete file");
  if (left.empty()) {
    EXPECT_TRUE(contains(o.err, "interrupted by SIGINT; no output written")) << o.err;
  } else {
    EXPECT_EQ(joined(left), "run.csv, run.h5");
    EXPECT_TRUE(contains(o.err, "interrupted by SIGINT after the output was complete")) << o.err;
    const auto runs = pztsim::output::read_hdf5(dir / "run.h5");
    ASSERT_EQ(runs.size(), 1u);
    EXPECT_EQ(runs[0].status, "ok");
  }
}

// A signal that arrives after the last safe point: pztsim is held printing its table
// (stdout is not read) once run.h5 and run.csv exist, i.e. after the writer's last
// check and the rename. The files stay, complete and readable with every run; the
// message says they were written; the exit status is still 128 + SIGINT.
TEST(DrillInterrupt, SigintAfterTheFilesAreCompleteKeepsThem) {
  TempDir dir("drill");
  // 80 cases inside a wide settling band: each row of the table gets a note, some
  // 20 KB of stdout in all, more than the one-page pipe and the stdio buffer hold.
  std::string cases = "[";
  for (int i = 0; i < 80; ++i) cases += (i ? ", " : "") + std::string("\"") + std::to_string(10 + 5 * i) + " nm\"";
  cases += "]";
  write_file(dir / "s.yaml", scenario(cases, "2 ms", "10 us", "{rtol: 1e-9, atol_scale: 1e-9}") +
                                 "metrics: {settle_band: \"1 um\"}\n");
  Spawn s;
  s.args = {"run", "s.yaml", "-o", "run.h5", "-q"};
  s.cwd = dir.path().string();
  s.signal = SIGINT;
  s.signal_when_files = {"run.h5", "run.csv"};
  s.timeout_s = 60;
  const auto o = spawn(s);
  ASSERT_TRUE(o.signal_sent) << o.err;
  EXPECT_TRUE(o.exited) << "killed by signal " << o.term_signal;
  EXPECT_EQ(o.code, 130) << o.err;
  EXPECT_TRUE(contains(o.err, "pztsim: interrupted by SIGINT after the output was complete: run.h5 and run.csv written"))
      << o.err;
  EXPECT_GT(o.out.size(), 12288u) << "the table must not fit in the pipe and the stdio buffer";
  EXPECT_EQ(joined(names_except(dir, {"s.yaml"})), "run.csv, run.h5");
  const auto runs = pztsim::output::read_hdf5(dir / "run.h5");
  EXPECT_EQ(runs.size(), 80u);
}

// After the first of six runs (some 0.2 s each) is reported, the signal stops
// pztsim at the next safe point, between two runs or in the second, before the
// rest; nothing is written.
TEST(DrillInterrupt, SigtermAfterTheFirstRunStopsBeforeTheRest) {
  TempDir dir("drill");
  write_file(dir / "s.yaml", scenario("[\"1 um\", \"2 um\", \"3 um\", \"4 um\", \"5 um\", \"6 um\"]", "100 ms",
                                      "1 ms", "{rtol: 1e-9, atol_scale: 1e-9, max_step: \"2 us\"}"));
  const auto o = pztsim_signalled(dir, {"run", "s.yaml", "-o", "run.h5"}, SIGTERM, "[ 1/6]");
  EXPECT_EQ(o.code, 143) << o.err;
  EXPECT_FALSE(contains(o.err, "[ 6/6]")) << o.err;
  EXPECT_TRUE(contains(o.err, "interrupted by SIGTERM; no output written")) << o.err;
  EXPECT_EQ(joined(names_except(dir, {"s.yaml"})), "");
}

// The writer's own check, deterministically: with a signal already received, a
// write goes through to the complete FILE.partial, then removes it instead of
// renaming it and throws Interrupted; a previous FILE keeps its bytes. (In a forked
// child: the handlers and the flag belong to the process.)
TEST(DrillInterrupt, WriterRemovesTheCompletePartialInsteadOfRenamingIt) {
  TempDir dir("drill");
  const fs::path file = dir / "x.h5";
  write_file(file, "previous result\n");
  const pid_t pid = fork();
  if (pid == 0) {
    int rc = 0;
    try {
      pztsim::install_interrupt_handlers();
      std::raise(SIGTERM);
      pztsim::output::write_hdf5(file, pztsim::output::FileInfo{}, {});
      rc = 1;  // no Interrupted
    } catch (const pztsim::Interrupted& e) {
      rc = e.signal_number() == SIGTERM ? 0 : 2;
    } catch (...) {
      rc = 3;
    }
    std::_Exit(rc);
  }
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st)) << "killed by signal " << WTERMSIG(st);
  EXPECT_EQ(WEXITSTATUS(st), 0);
  EXPECT_EQ(joined(dir.names()), "x.h5");
  EXPECT_EQ(slurp(file), "previous result\n");
}

// ---------------------------------------------------------------------------
// Drill 4: a solver that cannot meet its tolerance
// ---------------------------------------------------------------------------

/// A plant of two decoupled first-order lags with unit DC gain, time constants
/// 10 ms and 0.1 us, driven by the same PID command from rest, with three steps
/// allowed per output interval. At t = 0+ the k-th derivative of the fast lag is
/// (1e7 / 1e2)^k times that of the slow one, and the PID's integral state grows
/// linearly (its derivative is the error, constant until the plant moves), so any
/// integrator's local error estimate is largest for the fast lag, with the same atol
/// as the slow one: the fast lag is the state the message must name.
std::string stiff_lag_scenario(bool fast_first, const std::string& solver) {
  const std::string a = fast_first ? "[[-1e7, 0], [0, -100]]" : "[[-100, 0], [0, -1e7]]";
  const std::string b = fast_first ? "[1e7, 100]" : "[100, 1e7]";
  const std::string c = fast_first ? "[0, 1]" : "[1, 0]";
  const std::string names = fast_first ? "[fast, slow]" : "[slow, fast]";
  return "name: stiff\n"
         "plant:\n"
         "  type: state_space\n"
         "  A: " + a + "\n"
         "  B: " + b + "\n"
         "  C: " + c + "\n"
         "  state_names: " + names + "\n"
         "  state_units: [m, m]\n"
         "controllers:\n"
         "  - {name: pid, type: pid, kp: 1, ki: 100}\n"
         "cases: [\"1 um\"]\n"
         "duration: \"1 ms\"\n"
         "solver: {type: " + solver + ", rtol: 1e-9, atol_scale: 1e-9, max_steps: 3}\n"
         "output: {file: out.h5, grid: \"10 us\"}\n";
}

struct StiffCase {
  bool fast_first;
  std::string solver;
};

class DrillSolver : public ::testing::TestWithParam<StiffCase> {};

// The run fails with too_many_steps; its message, on stderr and in the file's
// message attribute, names the plant's fast state, its index in the loop's state
// vector (the PID's integral state comes first: x[0]) and its atol, atol_scale ×
// the typical magnitude 1e-6 m of a state_space plant's states.
TEST_P(DrillSolver, TooManyStepsNamesTheFastState) {
  const StiffCase c = GetParam();
  TempDir dir("drill");
  write_file(dir / "s.yaml", stiff_lag_scenario(c.fast_first, c.solver));
  const auto o = pztsim_in(dir, {"run", "s.yaml", "-o", "run.h5", "-q"});
  EXPECT_EQ(o.code, 1) << o.err;
  const std::string expected = "the step is limited by state 'plant.fast' (x[" + std::string(c.fast_first ? "1" : "2") +
                               "]) = ";
  EXPECT_TRUE(contains(o.err, "too_many_steps")) << o.err;
  EXPECT_TRUE(contains(o.err, expected)) << o.err;
  EXPECT_TRUE(contains(o.err, ", atol = 1e-15 m (")) << o.err;
  const auto runs = pztsim::output::read_hdf5(dir / "run.h5");
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].failure, "too_many_steps");
  EXPECT_TRUE(contains(runs[0].message, expected)) << runs[0].message;
}

INSTANTIATE_TEST_SUITE_P(Drills, DrillSolver,
                         ::testing::Values(StiffCase{false, "cvode"}, StiffCase{true, "cvode"},
                                           StiffCase{false, "odeint"}, StiffCase{true, "odeint"}),
                         [](const auto& p) {
                           return p.param.solver + (p.param.fast_first ? "_fast_first" : "_fast_second");
                         });

}  // namespace

// ---------------------------------------------------------------------------
// Drill 3b: SIGINT during a Monte Carlo study
// ---------------------------------------------------------------------------

// The study stops cleanly: the file holds the samples handed over, a prefix of the
// study, marked complete = 0, and equal row for row to those of an uninterrupted one.
// The journal stays beside it, and --resume continues the study to a table equal to
// the uninterrupted one's, then removes the journal.
TEST(DrillInterrupt, SigintDuringAStudyLeavesAConsistentPrefixThatResumes) {
  TempDir dir("drill");
  const std::string scen = example("paper_robustness.yaml");
  ASSERT_EQ(pztsim_in(dir, {"montecarlo", scen, "-n", "300", "-o", "full.h5", "-q"}).code, 0);
  EXPECT_FALSE(fs::exists(dir / "full.h5.journal"));
  const auto o = pztsim_signalled(dir, {"montecarlo", scen, "-n", "300", "-o", "cut.h5"}, SIGINT, " 50 %", 60);
  ASSERT_TRUE(o.signal_sent) << o.err;
  EXPECT_TRUE(o.exited) << "killed by signal " << o.term_signal;
  EXPECT_EQ(o.code, 130) << o.err;
  EXPECT_TRUE(contains(o.err, "interrupted by SIGINT: cut.h5 holds samples 0 ... ")) << o.err;
  EXPECT_TRUE(contains(o.err, "continue with the same command and --resume")) << o.err;
  const auto full = pztsim::output::read_study(dir / "full.h5");
  const auto cut = pztsim::output::read_study(dir / "cut.h5");
  EXPECT_TRUE(full.complete);
  EXPECT_FALSE(cut.complete);
  EXPECT_GE(cut.samples_done, 150u);
  EXPECT_LT(cut.samples_done, 300u);
  ASSERT_EQ(cut.rows.size(), cut.samples_done * 3);
  auto prefix = full;
  prefix.rows.resize(cut.rows.size());
  prefix.samples_done = cut.samples_done;
  prefix.complete = false;
  EXPECT_EQ(pztsim::test_util::table_difference(cut, prefix), "");
  EXPECT_FALSE(fs::exists(dir / "cut.h5.partial"));
  ASSERT_TRUE(fs::exists(dir / "cut.h5.journal"));

  const auto r = pztsim_in(dir, {"montecarlo", scen, "-n", "300", "-o", "cut.h5", "--resume"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "resuming from cut.h5.journal: samples 0 ... " + std::to_string(cut.samples_done - 1) +
                                  " recovered"))
      << r.err;
  EXPECT_EQ(pztsim::test_util::table_difference(pztsim::output::read_study(dir / "cut.h5"), full), "");
  EXPECT_FALSE(fs::exists(dir / "cut.h5.journal"));
  EXPECT_FALSE(fs::exists(dir / "cut.h5.partial"));
}

// ---------------------------------------------------------------------------
// Drill 3c: SIGKILL during a Monte Carlo study
// ---------------------------------------------------------------------------

// A study killed outright leaves FILE.partial (possibly unreadable) and the journal;
// --resume recovers the samples of the journal, rebuilds the file, runs the rest, and
// the table equals an uninterrupted study's. The summaries are the same too.
TEST(DrillKill, SigkillDuringAStudyResumesToTheUninterruptedTable) {
  TempDir dir("drill");
  const std::string scen = example("paper_robustness.yaml");
  const auto f = pztsim_in(dir, {"montecarlo", scen, "-n", "300", "-o", "full.h5"});
  ASSERT_EQ(f.code, 0) << f.err;
  const auto o = pztsim_signalled(dir, {"montecarlo", scen, "-n", "300", "-o", "cut.h5"}, SIGKILL, " 50 %", 60);
  ASSERT_TRUE(o.signal_sent) << o.err;
  EXPECT_FALSE(o.exited);
  EXPECT_EQ(o.term_signal, SIGKILL);
  EXPECT_FALSE(fs::exists(dir / "cut.h5"));
  EXPECT_TRUE(fs::exists(dir / "cut.h5.partial"));
  ASSERT_TRUE(fs::exists(dir / "cut.h5.journal"));

  const auto r = pztsim_in(dir, {"montecarlo", scen, "-n", "300", "-o", "cut.h5", "--resume"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "resuming from cut.h5.journal: samples 0 ... ")) << r.err;
  EXPECT_FALSE(contains(r.err, "samples 0 ... (none)")) << r.err;
  EXPECT_EQ(pztsim::test_util::table_difference(pztsim::output::read_study(dir / "cut.h5"),
                                                pztsim::output::read_study(dir / "full.h5")),
            "");
  EXPECT_EQ(r.out, f.out);
  EXPECT_EQ(joined(names_except(dir, {"full.h5", "cut.h5"})), "");
}

}  // namespace test_drills
