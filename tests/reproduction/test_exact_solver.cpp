// The exact solver (solver.type: exact, core/exact_integrator.hpp) against CVODE on
// every shipped scenario that it takes. Each example of scenarios/examples/ is loaded
// with solver.type = exact: one whose loops are not all affine between events must
// be refused at solver.type, naming the block; every other one is run with the exact
// solver and with CVODE at rtol 1e-12 (atol_scale 1e-12), whose settled flags must
// agree, settling times within 10 ns, overshoot within 1e-9 of the step and IAE within
// 1e-7 relative, run by run and stair by stair. The list of examples taken is
// checked too, so a new linear example is covered, and one that stops being linear
// is noticed.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario {
namespace test_exact_solver {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

const std::string kExamples = std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples";

double worst_ts = 0, worst_os = 0, worst_iae = 0;

void expect_close(const std::string& where, bool settled_a, bool settled_b, double ts_a, double ts_b, double os_a,
                  double os_b, double iae_a, double iae_b) {
  ASSERT_EQ(settled_a, settled_b) << where;
  if (settled_b) worst_ts = std::max(worst_ts, std::abs(ts_a - ts_b));
  if (std::isfinite(os_b)) worst_os = std::max(worst_os, std::abs(os_a - os_b));
  if (std::isfinite(iae_b) && iae_b > 0) worst_iae = std::max(worst_iae, std::abs(iae_a - iae_b) / iae_b);
  if (settled_b) {
    EXPECT_LE(std::abs(ts_a - ts_b), 1e-8) << where << ": settling " << ts_a << " s vs " << ts_b;
  }
  if (std::isfinite(os_b)) {
    EXPECT_LE(std::abs(os_a - os_b), 1e-9) << where << ": overshoot";
  }
  if (std::isfinite(iae_b) && iae_b > 0) {
    EXPECT_LE(std::abs(iae_a - iae_b) / iae_b, 1e-7) << where << ": IAE";
  }
}

TEST(ExactSolver, AgreesWithTightCvodeOnEveryShippedLinearScenarioAndRefusesTheOthers) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(kExamples))
    if (e.path().extension() == ".yaml") files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  std::set<std::string> taken;
  int runs = 0;
  for (const std::string& f : files) {
    Scenario exact;
    try {
      exact = load_scenario(kExamples + "/" + f, {"solver.type=exact", "solver.rtol=1e-9", "solver.atol_scale=1e-9"});
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("solver.type = exact, but block '"), std::string::npos) << f << ": " << what;
      EXPECT_NE(what.find("is not affine between events"), std::string::npos) << f << ": " << what;
      continue;
    }
    taken.insert(f);
    Scenario cvode = exact;
    cvode.solver.type = SolverMethod::cvode;
    cvode.solver.rtol = 1e-12;
    cvode.solver.atol_scale = 1e-12;
    RunOptions ro;
    ro.keep_traces = false;
    const auto a = run_all(exact, ro), b = run_all(cvode, ro);
    ASSERT_EQ(a.size(), b.size()) << f;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string where = f + " " + b[i].controller + " " + b[i].case_name;
      ASSERT_EQ(a[i].status, "ok") << where << ": " << a[i].message;
      ASSERT_EQ(b[i].status, "ok") << where << ": " << b[i].message;
      const auto &ma = a[i].metrics, &mb = b[i].metrics;
      expect_close(where, ma.settled, mb.settled, ma.settling_time_s, mb.settling_time_s, ma.overshoot, mb.overshoot,
                   ma.iae, mb.iae);
      ASSERT_EQ(a[i].segments.size(), b[i].segments.size()) << where;
      for (std::size_t k = 0; k < b[i].segments.size(); ++k) {
        const auto &sa = a[i].segments[k], &sb = b[i].segments[k];
        expect_close(where + " segment " + std::to_string(k + 1), sa.settled, sb.settled, sa.settling_time_s,
                     sb.settling_time_s, sa.overshoot, sb.overshoot, sa.iae, sb.iae);
      }
      ++runs;
    }
  }
  // The examples whose loops are affine between events (model (35), plant (1), the
  // double integrators; nsc, lq, pid, pid_aw; steps and staircases). The rest have a
  // stage chain's amplifier and Bouc-Wen stack, a PTOS law or a sine reference.
  const std::set<std::string> expected = {
      "double_integrator.yaml",          "double_integrator_lag.yaml", "omega_sweep.yaml",
      "paper_robustness.yaml",           "paper_table1.yaml",          "paper_table1_plant1.yaml",
      "paper_table1_printed_bound.yaml", "paper_table1_tuned.yaml",    "staircase.yaml",
      "staircase_robustness.yaml"};
  EXPECT_EQ(taken, expected);
  EXPECT_GT(runs, 100);
  std::printf(
      "%d runs of %zu examples: worst differences settling %.3g s, overshoot %.3g (of the step), IAE %.3g "
      "(relative)\n",
      runs, taken.size(), worst_ts, worst_os, worst_iae);
}

}  // namespace
}  // namespace test_exact_solver
}  // namespace pztsim::scenario
