#pragma once
/// \file
/// A loop over independent items on several threads whose outcome does not depend on
/// the number of threads: the items' results go to their own slots, and a failure is
/// reported as the serial loop would report it.
///
/// Indices are handed out in increasing order. When items throw, no index is handed
/// out after the first failure is seen, the items under way finish, and the exception
/// of the lowest failing index L is rethrown. That is the serial loop's exception: an
/// index is handed out only after every lower one, and a failure at F ≥ L can only be
/// seen after F, hence L, was handed out, so L always runs. Items above L may have
/// run too (their results are discarded with the exception).

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace pztsim {

/// The threads to use for n items when `requested` are asked for (0: every core):
/// at least 1 and at most n.
inline unsigned worker_threads(unsigned requested, std::size_t n) {
  unsigned t = requested > 0 ? requested : std::max(1u, std::thread::hardware_concurrency());
  if (n < t) t = static_cast<unsigned>(std::max<std::size_t>(n, 1));
  return t;
}

/// Calls body(i) for every i in [0, n) on worker_threads(threads, n) threads (the
/// calling one among them); with one thread it is the plain serial loop. body must be
/// safe to call concurrently for different i.
template <class Body>
void parallel_for(std::size_t n, unsigned threads, Body&& body) {
  const unsigned nt = worker_threads(threads, n);
  if (nt <= 1) {
    for (std::size_t i = 0; i < n; ++i) body(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mu;
  std::size_t lowest = n;
  std::exception_ptr error;
  const auto work = [&] {
    while (!failed.load()) {
      const std::size_t i = next++;
      if (i >= n) return;
      try {
        body(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mu);
        if (i < lowest) {
          lowest = i;
          error = std::current_exception();
        }
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(nt - 1);
  for (unsigned t = 1; t < nt; ++t) {
    try {
      pool.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // no more threads to be had: the ones running share the items
    }
  }
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace pztsim
