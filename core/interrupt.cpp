#include "core/interrupt.hpp"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <mutex>
#include <string>
#include <system_error>

namespace pztsim {
namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal flag must be lock-free to be set in a handler");

constexpr int kHandled[] = {SIGINT, SIGTERM};
/// Whether the handler was installed for kHandled[k] (written before sigaction).
volatile std::sig_atomic_t g_installed[2] = {0, 0};

/// Records the first signal and restores the default action of the signals it was
/// installed for, so that the next one of either kind terminates at once
/// (SA_RESETHAND has done so for this one). Only async-signal-safe calls: an atomic
/// compare-exchange and sigaction.
void on_interrupt(int signo) {
  const int saved_errno = errno;
  int expected = 0;
  g_signal.compare_exchange_strong(expected, signo);
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  for (int k = 0; k < 2; ++k)
    if (g_installed[k] != 0) sigaction(kHandled[k], &dfl, nullptr);
  errno = saved_errno;
}

/// Records every SIGINT while an InterruptScope lives; the disposition stays (no
/// SA_RESETHAND): a second SIGINT is recorded (ignored) as well.
void on_scoped_interrupt(int signo) {
  const int saved_errno = errno;
  int expected = 0;
  g_signal.compare_exchange_strong(expected, signo);
  errno = saved_errno;
}

std::mutex g_scope_mutex;
int g_scope_depth = 0;                 ///< InterruptScopes alive (under g_scope_mutex)
bool g_scope_installed = false;        ///< whether the outermost one installed the handler
struct sigaction g_scope_previous {};  ///< the SIGINT action the outermost one found

}  // namespace

void request_interrupt(int signo) noexcept {
  int expected = 0;
  g_signal.compare_exchange_strong(expected, signo);
}

InterruptScope::InterruptScope() {
  const std::lock_guard lock(g_scope_mutex);
  if (g_scope_depth == 0) {
    struct sigaction old {};
    if (sigaction(SIGINT, nullptr, &old) != 0)
      throw std::system_error(errno, std::generic_category(), "sigaction(SIGINT)");
    g_signal.store(0, std::memory_order_relaxed);
    g_scope_installed = false;
    if (old.sa_handler != SIG_IGN) {
      struct sigaction sa {};
      sa.sa_handler = on_scoped_interrupt;
      sigemptyset(&sa.sa_mask);
      sa.sa_flags = SA_RESTART;
      if (sigaction(SIGINT, &sa, &g_scope_previous) != 0)
        throw std::system_error(errno, std::generic_category(), "sigaction(SIGINT)");
      g_scope_installed = true;
    }
  }
  ++g_scope_depth;
}

InterruptScope::~InterruptScope() {
  const std::lock_guard lock(g_scope_mutex);
  if (--g_scope_depth > 0) return;
  // Restoring cannot fail for a valid action found by sigaction itself.
  if (g_scope_installed) sigaction(SIGINT, &g_scope_previous, nullptr);
  g_scope_installed = false;
  g_signal.store(0, std::memory_order_relaxed);
}

const char* signal_name(int signo) noexcept {
  switch (signo) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "a signal";
  }
}

const char* Interrupted::signal_name() const noexcept { return pztsim::signal_name(signo_); }

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  if (sigemptyset(&sa.sa_mask) != 0) throw std::system_error(errno, std::generic_category(), "sigemptyset");
  // Neither signal interrupts the handler of the other.
  for (const int s : kHandled)
    if (sigaddset(&sa.sa_mask, s) != 0) throw std::system_error(errno, std::generic_category(), "sigaddset");
  sa.sa_flags = SA_RESETHAND | SA_RESTART;
  for (int k = 0; k < 2; ++k) {
    const int s = kHandled[k];
    struct sigaction old {};
    if (sigaction(s, nullptr, &old) != 0)
      throw std::system_error(errno, std::generic_category(), std::string("sigaction(") + signal_name(s) + ")");
    // A signal ignored at startup (nohup, a background job) stays ignored.
    if (old.sa_handler == SIG_IGN) continue;
    g_installed[k] = 1;
    if (sigaction(s, &sa, nullptr) != 0)
      throw std::system_error(errno, std::generic_category(), std::string("sigaction(") + signal_name(s) + ")");
  }
}

int interrupt_signal() noexcept { return g_signal.load(std::memory_order_relaxed); }

}  // namespace pztsim
