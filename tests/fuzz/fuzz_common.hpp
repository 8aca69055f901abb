#pragma once
// Helpers shared by the libFuzzer targets of tests/fuzz.
//
// A target calls a parser on the input and treats the exceptions that the parser
// documents as normal outcomes; anything else is a finding and aborts, so that
// libFuzzer saves the input: an exception of another type (caught here and
// reported), a broken invariant (fuzz_check), or a sanitizer report.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <typeinfo>

namespace pztsim::fuzz {

/// Aborts with `what` on stderr.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz finding: %s\n", what.c_str());
  std::abort();
}

/// Aborts unless ok, naming the invariant.
inline void check(bool ok, const char* invariant, const std::string& detail = "") {
  if (!ok) fail(std::string("broken invariant: ") + invariant + (detail.empty() ? "" : " (" + detail + ")"));
}

/// Aborts for an exception that the parser does not document; call in catch (...).
[[noreturn]] inline void unexpected_exception(const char* where) {
  try {
    throw;
  } catch (const std::exception& e) {
    fail(std::string(where) + " threw an undocumented " + typeid(e).name() + ": " + e.what());
  } catch (...) {
    fail(std::string(where) + " threw a non-std exception");
  }
}

}  // namespace pztsim::fuzz
