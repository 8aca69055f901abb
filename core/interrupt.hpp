#pragma once
/// \file
/// SIGINT and SIGTERM as a request to stop at the next safe point.
///
/// install_interrupt_handlers() installs a handler for SIGINT and SIGTERM that only
/// records the first signal's number in a lock-free atomic flag and restores the
/// default action of both (async-signal-safe calls only): a second signal, of either
/// kind, kills at once. Interrupted system calls are restarted (SA_RESTART), so a signal does not
/// turn a write into an EINTR failure.
///
/// The long-running code checks the flag at safe points, where nothing is half
/// done: the simulator once per step of its output loop, pztsim run between runs,
/// and the HDF5 writer after the file is complete and just before it is renamed to
/// its final name. A check that finds a signal throws Interrupted; the code it
/// unwinds removes what it has written (the FILE.partial of the writer), so an
/// interrupted command leaves either the complete file or none.
///
/// Interrupted is deliberately not a std::exception: the handlers that turn a
/// std::exception into a failed run (one bad run does not stop the others) must not
/// turn an interrupt into a failed run and go on with the next one.
///
/// Without install_interrupt_handlers() the flag is never set and every check is a
/// load of one atomic int.
///
/// A library caller that has its own SIGINT handler (the Python interpreter, whose
/// handler raises KeyboardInterrupt between two bytecodes, never inside a C++ call)
/// lends SIGINT to the engine for one call with an InterruptScope: while one lives,
/// every SIGINT is recorded in the flag (none kills: a notebook's kernel must
/// survive a second Ctrl-C), and when the last one ends the caller's handler is back
/// and the flag is clear again for the next call. request_interrupt() sets the flag
/// from code (a progress callback that failed stops the work as a Ctrl-C would).

namespace pztsim {

/// Thrown at a safe point once SIGINT or SIGTERM has arrived.
class Interrupted {
 public:
  explicit Interrupted(int signo) noexcept : signo_(signo) {}
  int signal_number() const noexcept { return signo_; }
  /// "SIGINT", "SIGTERM" (or "a signal" for any other number).
  const char* signal_name() const noexcept;
  /// 128 + the signal number: the exit status shells expect (130, 143).
  int exit_status() const noexcept { return 128 + signo_; }

 private:
  int signo_;
};

/// Installs the handlers of SIGINT and SIGTERM (see above), except for a signal
/// that is ignored when it is called (nohup, a background job of a shell without job
/// control): that one stays ignored, as shells expect. Throws std::system_error when
/// sigaction fails.
void install_interrupt_handlers();

/// The signal that arrived first since the handlers were installed, or 0.
int interrupt_signal() noexcept;

/// Throws Interrupted when a signal has arrived.
inline void throw_if_interrupted() {
  if (const int s = interrupt_signal(); s != 0) throw Interrupted(s);
}

/// "SIGINT", "SIGTERM", or "a signal" for any other number.
const char* signal_name(int signo) noexcept;

/// Records `signo` in the flag as a signal would (the first one stays).
void request_interrupt(int signo) noexcept;

/// SIGINT recorded in the flag for the scope's life (see above). Scopes may nest and
/// overlap on several threads: the first one to begin clears the flag and installs
/// the handler, the last one to end restores the handler it found (a SIGINT that was
/// ignored stays ignored, and no handler is installed) and clears the flag. A SIGINT
/// interrupts every call inside a scope at that time. Not for a process that uses
/// install_interrupt_handlers(). Throws std::system_error when sigaction fails.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
  InterruptScope(InterruptScope&&) = delete;
  InterruptScope& operator=(InterruptScope&&) = delete;
};

}  // namespace pztsim
