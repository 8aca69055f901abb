// SIGINT and SIGTERM as a request to stop (core/interrupt.hpp), each case in a forked
// child, since the handlers and the flag belong to the process. The child reports
// through its exit status: 0 when every check held, 1 + the number of the first
// check that failed; the parent tells a child killed by a signal from one that
// exited.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <memory>
#include <string>

#include "core/diagram.hpp"
#include "core/interrupt.hpp"
#include "core/simulator.hpp"
#include "tests/core/test_blocks.hpp"

using namespace pztsim;

namespace {

struct Status {
  bool exited;
  int code;    ///< exit status, when exited
  int signal;  ///< terminating signal, when not
};

/// Runs `body` in a forked child with SIGINT and SIGTERM at their default actions
/// and unblocked; the child exits with body()'s value.
template <class Body>
Status in_child(Body body) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    sigset_t set;
    sigemptyset(&set);
    sigprocmask(SIG_SETMASK, &set, nullptr);
    int rc = 100;
    try {
      rc = body();
    } catch (...) {
      rc = 101;
    }
    std::_Exit(rc);
  }
  int st = 0;
  EXPECT_EQ(waitpid(pid, &st, 0), pid);
  if (WIFEXITED(st)) return {true, WEXITSTATUS(st), 0};
  return {false, -1, WIFSIGNALED(st) ? WTERMSIG(st) : 0};
}

TEST(Interrupt, WithoutHandlersNothingIsPending) {
  const Status s = in_child([] { return interrupt_signal() == 0 ? 0 : 1; });
  EXPECT_TRUE(s.exited);
  EXPECT_EQ(s.code, 0);
}

// The first SIGINT is recorded and the process goes on; it unwinds as Interrupted
// with exit status 130 = 128 + SIGINT.
TEST(Interrupt, FirstSigintIsRecordedAndThrownAtTheCheck) {
  const Status s = in_child([] {
    install_interrupt_handlers();
    if (interrupt_signal() != 0) return 1;
    if (std::raise(SIGINT) != 0) return 2;
    if (interrupt_signal() != SIGINT) return 3;
    try {
      throw_if_interrupted();
      return 4;
    } catch (const Interrupted& e) {
      if (e.signal_number() != SIGINT || e.exit_status() != 128 + SIGINT) return 5;
      if (std::string(e.signal_name()) != "SIGINT") return 6;
    }
    return 0;
  });
  EXPECT_TRUE(s.exited) << "killed by signal " << s.signal;
  EXPECT_EQ(s.code, 0);
}

// A second signal, of the same kind or the other, takes the default action at
// once: the process dies by it.
TEST(Interrupt, SecondSigintKills) {
  const Status s = in_child([] {
    install_interrupt_handlers();
    std::raise(SIGINT);
    std::raise(SIGINT);
    return 0;
  });
  EXPECT_FALSE(s.exited) << "exited with " << s.code;
  EXPECT_EQ(s.signal, SIGINT);
}

TEST(Interrupt, SigtermAfterSigintKills) {
  const Status s = in_child([] {
    install_interrupt_handlers();
    std::raise(SIGINT);
    std::raise(SIGTERM);
    return 0;
  });
  EXPECT_FALSE(s.exited) << "exited with " << s.code;
  EXPECT_EQ(s.signal, SIGTERM);
}

// The first signal wins: a SIGTERM is recorded as SIGTERM (143).
TEST(Interrupt, SigtermIsRecordedAsSigterm) {
  const Status s = in_child([] {
    install_interrupt_handlers();
    std::raise(SIGTERM);
    return interrupt_signal() == SIGTERM && Interrupted(SIGTERM).exit_status() == 143 ? 0 : 1;
  });
  EXPECT_TRUE(s.exited) << "killed by signal " << s.signal;
  EXPECT_EQ(s.code, 0);
}

// The simulator checks the flag at every step of its output loop: a run with a
// signal pending stops at once with Interrupted, without a single output interval
// integrated past t = 0 (the observer saw only the initial sample).
TEST(Interrupt, SimulatorStopsAtItsFirstSafePoint) {
  const Status s = in_child([] {
    using namespace pztsim::testing_blocks;
    Diagram dg;
    dg.add(std::make_shared<Constant>("src", 1.0));
    dg.add(std::make_shared<Lag>("lag", 1e-3));
    dg.connect("src", "y", "lag", "u");
    dg.finalize();
    Recorder rec(dg.signal("lag", "y"));
    install_interrupt_handlers();
    std::raise(SIGTERM);
    try {
      simulate(dg, dg.make_context(), 1.0, 1e-4, SolverOptions{}, &rec);
      return 1;
    } catch (const Interrupted& e) {
      if (e.signal_number() != SIGTERM) return 2;
    }
    return rec.t.size() == 1 && rec.t[0] == 0.0 ? 0 : 3;
  });
  EXPECT_TRUE(s.exited) << "killed by signal " << s.signal;
  EXPECT_EQ(s.code, 0);
}

// A signal ignored when the program starts (nohup, a background job of a shell
// without job control) stays ignored: the handlers are not installed for it.
TEST(Interrupt, AnIgnoredSignalStaysIgnored) {
  const Status s = in_child([] {
    std::signal(SIGINT, SIG_IGN);
    install_interrupt_handlers();
    std::raise(SIGINT);
    if (interrupt_signal() != 0) return 1;
    std::raise(SIGTERM);  // handled: recorded
    return interrupt_signal() == SIGTERM ? 0 : 2;
  });
  EXPECT_TRUE(s.exited) << "killed by signal " << s.signal;
  EXPECT_EQ(s.code, 0);
}

}  // namespace
