// A study of method saltelli (scenarios/study.hpp, core/sensitivity.hpp): N base
// points of k + 2 samples, the draws in the layout of the design (A, B, then A with
// one column of B per parameter), the rows of the engine carrying those draws, N in
// the identity, and the refused combinations at their key with FILE:LINE:COL.

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/distributions.hpp"
#include "core/sampling.hpp"
#include "core/sensitivity.hpp"
#include "scenario_test_util.hpp"
#include "scenarios/montecarlo.hpp"
#include "scenarios/study.hpp"

namespace pztsim::scenario::testing {
namespace test_saltelli_study {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

const std::string kSaltelli =
    "name: sa\n"                                                       // 1
    "plant: {type: model35, u_bar: 12.5 um}\n"                         // 2
    "controllers:\n"                                                   // 3
    "  - {name: nsc, type: nsc, omega: 300 Hz, zeta: 0.785}\n"         // 4
    "cases: [5 um]\n"                                                  // 5
    "duration: 6 ms\n"                                                 // 6
    "output: {grid: 20 us}\n"                                          // 7
    "solver: {type: odeint, rtol: 1e-8}\n"                             // 8
    "montecarlo:\n"                                                    // 9
    "  samples: 8\n"                                                   // 10
    "  seed: 3\n"                                                      // 11
    "  method: saltelli\n"                                             // 12
    "  parameters:\n"                                                  // 13
    "    - {path: plant.a1, distribution: normal, sigma: 3 %}\n"       // 14
    "    - {path: plant.a2, distribution: normal, sigma: 2 %}\n"       // 15
    "    - {path: plant.b_tilde, distribution: normal, sigma: 3 %}\n"  // 16
    "  specs:\n"                                                       // 17
    "    - {name: fast, metric: settling_time_s, max: 4 ms}\n";        // 18

TEST(SaltelliStudy, NBasePointsOfKPlusTwoSamplesInTheLayoutOfTheDesign) {
  const Scenario s = load_scenario_text(kSaltelli, "sa.yaml");
  const StudyPlan plan = compile_study(s);
  constexpr std::size_t k = 3;
  EXPECT_TRUE(plan.saltelli);
  EXPECT_EQ(plan.base_samples, 8u);
  EXPECT_EQ(plan.samples, 8u * (k + 2));
  const SaltelliLayout layout = plan.saltelli_layout();
  EXPECT_EQ(layout.samples(), plan.samples);
  // The points: Sobol of dimension 2k, digitally shifted by the seed.
  EXPECT_EQ(plan.design->describe(), "sobol(samples = 8, dimension = 6, seed = 3, digital shift)");

  std::vector<std::vector<double>> x(plan.samples, std::vector<double>(k));
  for (std::uint64_t i = 0; i < plan.samples; ++i) plan.draw(i, x[i]);
  for (std::uint64_t j = 0; j < plan.base_samples; ++j) {
    const auto& a = x[layout.sample(j, SaltelliLayout::kBlockA)];
    const auto& b = x[layout.sample(j, SaltelliLayout::kBlockB)];
    for (std::size_t c = 0; c < k; ++c) EXPECT_NE(a[c], b[c]) << "A and B are independent halves, j " << j;
    for (std::size_t m = 0; m < k; ++m) {
      const auto& ab = x[layout.sample(j, SaltelliLayout::block_ab(m))];
      for (std::size_t c = 0; c < k; ++c)
        EXPECT_EQ(ab[c], c == m ? b[c] : a[c]) << "base point " << j << ", block A_B^" << m << ", column " << c;
    }
  }
  // A_j is the parameters' quantiles at the first k coordinates of Sobol point j.
  const SampleDesign sobol = SampleDesign::sobol(3, 8, 2 * k);
  std::vector<double> u(2 * k);
  sobol.point(5, u);
  EXPECT_EQ(x[layout.sample(5, SaltelliLayout::kBlockA)][1], plan.parameters[1].distribution->quantile(u[1]));
  EXPECT_EQ(x[layout.sample(5, SaltelliLayout::kBlockB)][2], plan.parameters[2].distribution->quantile(u[k + 2]));

  // -n sets N, the base points; N enters the identity (a resume cannot extend it).
  const StudyPlan more = compile_study(s, {.samples = 16, .seed = {}});
  EXPECT_EQ(more.base_samples, 16u);
  EXPECT_EQ(more.samples, 16u * (k + 2));
  EXPECT_NE(study_identity(s, plan), study_identity(s, more));
  EXPECT_NE(study_identity(s, plan).find("samples: 8"), std::string::npos);
}

TEST(SaltelliStudy, TheRowsOfTheEngineCarryTheDrawsOfEverySample) {
  const Scenario s = load_scenario_text(with(kSaltelli, "  samples: 8\n", "  samples: 2\n"), "sa.yaml");
  const Study st(s, compile_study(s));
  ASSERT_EQ(st.plan().samples, 10u);
  std::vector<output::StudyRow> rows;
  StudyRunOptions o;
  o.threads = 2;
  o.sink = [&](std::uint64_t, std::span<const output::StudyRow> r) { rows.insert(rows.end(), r.begin(), r.end()); };
  const StudyOutcome out = st.run(o);
  EXPECT_TRUE(out.complete);
  ASSERT_EQ(rows.size(), 10u);
  std::vector<double> x(3);
  for (std::uint64_t i = 0; i < 10; ++i) {
    st.plan().draw(i, x);
    EXPECT_EQ(rows[i].sample, i);
    EXPECT_EQ(rows[i].parameters, x) << "sample " << i;
    EXPECT_EQ(rows[i].status, output::StudyStatus::ok) << rows[i].reason;
  }
}

TEST(SaltelliStudyErrors, TheRefusedCombinationsNameTheirKeyAndPosition) {
  EXPECT_TRUE(contains(error_of(kSaltelli + "  stop: {width: 0.05}\n"),
                       "t.yaml:19:3: error: montecarlo.stop is not allowed here: the samples of a Saltelli design "
                       "are not independent draws"));
  EXPECT_TRUE(contains(error_of(with(kSaltelli, "{path: plant.a1, distribution: normal, sigma: 3 %}",
                                     "{path: plant.a1, levels: [-3 %, 3 %]}")),
                       "t.yaml:14:"));
  EXPECT_TRUE(contains(error_of(with(kSaltelli, "{path: plant.a1, distribution: normal, sigma: 3 %}",
                                     "{path: plant.a1, levels: [-3 %, 3 %]}")),
                       "are for method: grid, but method is saltelli; give a distribution instead"));
  EXPECT_TRUE(contains(error_of(with(kSaltelli, "  samples: 8\n", "  samples: 0\n")),
                       "t.yaml:10:12: error: montecarlo.samples = 0 violates samples >= 1"));
  // N (k + 2) beyond the designs' 2^52 samples.
  EXPECT_TRUE(contains(error_of(with(kSaltelli, "  samples: 8\n", "  samples: 2251799813685248\n")),
                       "t.yaml:10:12: error: montecarlo.samples = 2251799813685248 violates N (k + 2) <= 2^52"));
}

}  // namespace
}  // namespace test_saltelli_study
}  // namespace pztsim::scenario::testing
