// Runs and the load's checks on several threads (scenarios/runner.hpp RunOptions::threads,
// scenarios/preflight.hpp set_check_threads) against the same on one thread: the same
// records bit for bit, the progress in run order, the same error.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "output/run_record.hpp"
#include "scenario_test_util.hpp"
#include "scenarios/preflight.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario::testing {
namespace test_parallel_runs {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

/// Sets the load's check threads for one test and puts back the default (every core).
struct CheckThreads {
  explicit CheckThreads(unsigned n) { set_check_threads(n); }
  ~CheckThreads() { set_check_threads(0); }
};

TEST(ParallelRuns, RunAllOnThreadsGivesTheSerialRecordsBitForBit) {
  // Table 1 of the paper: 4 controllers x 8 steps on the exact solver, and the
  // staircase on CVODE (3 controllers, events at every stair).
  for (const char* name : {"paper_table1.yaml", "staircase.yaml"}) {
    const Scenario s = load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/" + name);
    RunOptions serial;
    const auto one = run_all(s, serial);
    RunOptions par;
    par.threads = 3;
    std::vector<std::string> order;
    par.progress = [&](std::size_t i, std::size_t n, const output::RunRecord& r) {
      EXPECT_EQ(n, s.controllers.size() * s.cases.size());
      EXPECT_EQ(i, order.size() + 1) << "progress out of run order";
      order.push_back(r.id);
    };
    const auto three = run_all(s, par);
    ASSERT_EQ(one.size(), three.size());
    ASSERT_EQ(order.size(), three.size());
    for (std::size_t i = 0; i < one.size(); ++i) {
      const auto &a = one[i], &b = three[i];
      SCOPED_TRACE(std::string(name) + " " + a.id);
      EXPECT_EQ(order[i], a.id);
      EXPECT_EQ(a.id, b.id);
      EXPECT_EQ(a.status, b.status);
      EXPECT_TRUE(same_bits(a.trace.t, b.trace.t));
      EXPECT_TRUE(same_bits(a.trace.y, b.trace.y));
      EXPECT_TRUE(same_bits(a.trace.u, b.trace.u));
      EXPECT_TRUE(same_bits(a.trace.r, b.trace.r));
      EXPECT_TRUE(same_bits(a.trace.x, b.trace.x));
      EXPECT_TRUE(same_bits(a.trace.xe, b.trace.xe));
      EXPECT_EQ(a.trace.mode, b.trace.mode);
      ASSERT_EQ(a.events.size(), b.events.size());
      for (std::size_t e = 0; e < a.events.size(); ++e) EXPECT_TRUE(same_bits(a.events[e].t, b.events[e].t));
      EXPECT_TRUE(same_bits(a.metrics.settling_time_s, b.metrics.settling_time_s));
      EXPECT_TRUE(same_bits(a.metrics.overshoot, b.metrics.overshoot));
      EXPECT_TRUE(same_bits(a.metrics.iae, b.metrics.iae));
      EXPECT_EQ(a.stats.steps, b.stats.steps);
      EXPECT_EQ(a.stats.guard_events, b.stats.guard_events);
    }
  }
}

TEST(ParallelRuns, TheLoadReportsTheFirstUnbuildableRunAtEveryThreadCount) {
  // The steps 13 and 14 um are beyond the NSC's actuator (u_s_bar <= 0); the first in
  // order, cases[1], is the error, as on one thread.
  const std::string text = with(kMinimal, "  - 500 nm\n", "  - 500 nm\n  - 13 um\n  - 14 um\n  - 1 um\n");
  std::string first;
  for (const unsigned threads : {1u, 2u, 4u}) {
    const CheckThreads guard(threads);
    for (int rep = 0; rep < 5; ++rep) {
      const std::string e = error_of(text);
      EXPECT_NE(e.find("cases[1].step: the design of controller 'nsc'"), std::string::npos) << e;
      if (first.empty()) first = e;
      EXPECT_EQ(e, first) << threads << " threads";
    }
  }
}

}  // namespace
}  // namespace test_parallel_runs
}  // namespace pztsim::scenario::testing
