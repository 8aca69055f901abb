// core/parallel.hpp against the serial loop it stands for: every index once, and the
// exception the serial loop would throw (that of the lowest failing index), at every
// thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/parallel.hpp"

namespace test_parallel {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using pztsim::parallel_for;
using pztsim::worker_threads;

namespace {

const unsigned kThreadCounts[] = {1, 2, 3, 8};

TEST(ParallelFor, WorkerThreadsAreAtLeastOneAndAtMostTheItems) {
  EXPECT_EQ(worker_threads(4, 10), 4u);
  EXPECT_EQ(worker_threads(4, 3), 3u);
  EXPECT_EQ(worker_threads(4, 0), 1u);
  EXPECT_EQ(worker_threads(1, 100), 1u);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  EXPECT_EQ(worker_threads(0, 1000), cores);
}

TEST(ParallelFor, EveryIndexRunsOnceAtEveryThreadCount) {
  for (const unsigned threads : kThreadCounts)
    for (const std::size_t n : {0u, 1u, 2u, 7u, 1000u}) {
      std::vector<std::atomic<int>> visits(n);
      for (auto& v : visits) v = 0;
      parallel_for(n, threads, [&](std::size_t i) { ++visits[i]; });
      for (std::size_t i = 0; i < n; ++i)
        EXPECT_EQ(visits[i].load(), 1) << "index " << i << ", " << threads << " threads";
    }
}

TEST(ParallelFor, TheSerialLoopsExceptionIsRethrownAtEveryThreadCount) {
  // Indices 37, 38 and 90 fail; the serial loop throws at 37, after every index below
  // it has run. Repeated, so that the threads interleave differently.
  for (const unsigned threads : kThreadCounts)
    for (int rep = 0; rep < 50; ++rep) {
      const std::size_t n = 200;
      std::vector<std::atomic<int>> ran(n);
      for (auto& v : ran) v = 0;
      std::string what;
      try {
        parallel_for(n, threads, [&](std::size_t i) {
          ran[i] = 1;
          if (i == 37 || i == 38 || i == 90) throw std::runtime_error(std::to_string(i));
        });
      } catch (const std::runtime_error& e) {
        what = e.what();
      }
      ASSERT_EQ(what, "37") << threads << " threads, repetition " << rep;
      for (std::size_t i = 0; i <= 37; ++i) ASSERT_EQ(ran[i].load(), 1) << "index " << i << " did not run";
      if (threads == 1) {
        for (std::size_t i = 38; i < n; ++i) ASSERT_EQ(ran[i].load(), 0) << "the serial loop ran on to " << i;
      }
    }
}

TEST(ParallelFor, AFailureStopsTheHandingOutOfIndices) {
  // The first index fails at once while the others take 1 ms each: a thread finishes
  // the index it holds and takes no other, so far fewer than all of them run (1000
  // would need the failure to go unseen for a quarter of a second).
  for (const unsigned threads : {2u, 4u}) {
    std::atomic<int> count{0};
    EXPECT_THROW(parallel_for(10000, threads,
                              [&](std::size_t i) {
                                ++count;
                                if (i == 0) throw std::logic_error("first");
                                std::this_thread::sleep_for(std::chrono::milliseconds(1));
                              }),
                 std::logic_error);
    EXPECT_LT(count.load(), 1000) << threads << " threads";
  }
}

}  // namespace
}  // namespace test_parallel
