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

namespace test_interrupt {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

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

// An InterruptScope (a library caller's, the Python module's) lends SIGINT to the
// engine: every SIGINT is recorded and none kills while it lives; the caller's handler
// is back after it, and the flag is clear for the next call.
volatile std::sig_atomic_t g_callers_handler_calls = 0;
void callers_handler(int) { g_callers_handler_calls = g_callers_handler_calls + 1; }

TEST(Interrupt, AScopeRecordsEverySigintAndRestoresTheCallersHandler) {
  const Status s = in_child([] {
    std::signal(SIGINT, callers_handler);
    {
      const InterruptScope scope;
      if (interrupt_signal() != 0) return 1;
      std::raise(SIGINT);
      std::raise(SIGINT);  // a second one does not kill (nor reach the caller's handler)
      if (interrupt_signal() != SIGINT || g_callers_handler_calls != 0) return 2;
      try {
        throw_if_interrupted();
        return 3;
      } catch (const Interrupted& e) {
        if (e.signal_number() != SIGINT) return 4;
      }
    }
    if (interrupt_signal() != 0) return 5;  // clear for the next call
    std::raise(SIGINT);
    if (g_callers_handler_calls != 1 || interrupt_signal() != 0) return 6;
    return 0;
  });
  EXPECT_TRUE(s.exited) << "killed by signal " << s.signal;
  EXPECT_EQ(s.code, 0);
}

// Scopes nest (and overlap on threads): only the outermost one restores the handler.
TEST(Interrupt, OnlyTheLastScopeToEndRestoresTheHandler) {
  const Status s = in_child([] {
    std::signal(SIGINT, callers_handler);
    auto outer = std::make_unique<InterruptScope>();
    { const InterruptScope inner; }
    std::raise(SIGINT);  // still the engine's
    if (g_callers_handler_calls != 0 || interrupt_signal() != SIGINT) return 1;
    outer.reset();
    std::raise(SIGINT);
    return g_callers_handler_calls == 1 && interrupt_signal() == 0 ? 0 : 2;
  });
  EXPECT_TRUE(s.exited) << "killed by signal " << s.signal;
  EXPECT_EQ(s.code, 0);
}

// A SIGINT the caller ignores stays ignored inside a scope; request_interrupt() still
// stops the work (a progress callback that failed), and the scope's end clears it.
TEST(Interrupt, AScopeKeepsAnIgnoredSigintIgnoredAndTakesARequest) {
  const Status s = in_child([] {
    std::signal(SIGINT, SIG_IGN);
    {
      const InterruptScope scope;
      std::raise(SIGINT);
      if (interrupt_signal() != 0) return 1;
      request_interrupt(SIGINT);
      request_interrupt(SIGTERM);  // the first one stays
      if (interrupt_signal() != SIGINT) return 2;
    }
    struct sigaction now {};
    sigaction(SIGINT, nullptr, &now);
    return now.sa_handler == SIG_IGN && interrupt_signal() == 0 ? 0 : 3;
  });
  EXPECT_TRUE(s.exited) << "killed by signal " << s.signal;
  EXPECT_EQ(s.code, 0);
}

}  // namespace

}  // namespace test_interrupt
