// The solver of scenarios/examples/paper_robustness.yaml is chosen for speed (a study
// runs thousands of loops): this checks that it is accurate enough for the study's
// metrics. At the nominal point and at the 8 corners of ±3σ (a1, a2 and b̃ each ±9 %),
// every controller, designed on the nominal model as in the study, is run with the
// scenario's solver and with CVODE at rtol 1e-10 (the reference); settling times must
// agree within 1 µs (and settled or not alike), IAE and overshoot within 1e-4 relative.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "scenarios/block_factories.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/params.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario {
namespace test_study_tolerance {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

double rel(double a, double ref) { return std::abs(a - ref) / std::abs(ref); }

TEST(StudyTolerance, PaperRobustnessSolverAgreesWithCvodeAtRtol1e10AtTheNominalPointAndThe3SigmaCorners) {
  const Scenario s = load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/paper_robustness.yaml");
  ASSERT_EQ(s.montecarlo.parameters.size(), 3u);
  Scenario reference_solver = s;
  reference_solver.solver.type = SolverMethod::cvode;
  reference_solver.solver.rtol = 1e-10;
  reference_solver.solver.atol_scale = 1e-9;
  RunOptions ro;
  ro.keep_traces = false;
  ro.position_limit = s.montecarlo.position_limit;
  const std::vector<std::string> paths = {"plant.a1", "plant.a2", "plant.b_tilde"};
  std::vector<std::vector<double>> points = {{0, 0, 0}};
  for (int c = 0; c < 8; ++c) points.push_back({c & 1 ? 0.09 : -0.09, c & 2 ? 0.09 : -0.09, c & 4 ? 0.09 : -0.09});
  double worst_ts = 0, worst_iae = 0, worst_os = 0;
  int settled_runs = 0;
  for (const auto& k : s.cases)
    for (const auto& c : s.controllers) {
      const DesignedController d = design_controller(s, c, k);
      for (const auto& p : points) {
        Scenario fast = s, ref = reference_solver;
        for (std::size_t j = 0; j < paths.size(); ++j) {
          const double x = get_parameter(s, paths[j]) * (1 + p[j]);
          set_parameter(fast, paths[j], x);
          set_parameter(ref, paths[j], x);
        }
        const std::string where = c.name + " at (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " +
                                  std::to_string(p[2]) + ")";
        const output::RunRecord a = run_one(fast, d, k, ro), b = run_one(ref, d, k, ro);
        ASSERT_EQ(a.status, "ok") << where << ": " << a.message;
        ASSERT_EQ(b.status, "ok") << where << ": " << b.message;
        ASSERT_EQ(a.metrics.settled, b.metrics.settled) << where;
        if (b.metrics.settled) {
          ++settled_runs;
          EXPECT_LE(std::abs(a.metrics.settling_time_s - b.metrics.settling_time_s), 1e-6) << where;
          worst_ts = std::max(worst_ts, std::abs(a.metrics.settling_time_s - b.metrics.settling_time_s));
        }
        EXPECT_LE(rel(a.metrics.iae, b.metrics.iae), 1e-4) << where;
        worst_iae = std::max(worst_iae, rel(a.metrics.iae, b.metrics.iae));
        if (b.metrics.overshoot > 0) {
          EXPECT_LE(rel(a.metrics.overshoot, b.metrics.overshoot), 1e-4) << where;
          worst_os = std::max(worst_os, rel(a.metrics.overshoot, b.metrics.overshoot));
        } else {
          EXPECT_EQ(a.metrics.overshoot, 0.0) << where;
        }
        EXPECT_EQ(a.metrics.switches, b.metrics.switches) << where;
      }
    }
  // Some runs settle (the checks on settling times are not vacuous).
  EXPECT_GT(settled_runs, 5);
  std::printf("worst differences: settling %.3g s, IAE %.3g, overshoot %.3g (relative); %d settled runs\n", worst_ts,
              worst_iae, worst_os, settled_runs);
}

}  // namespace
}  // namespace test_study_tolerance
}  // namespace pztsim::scenario
