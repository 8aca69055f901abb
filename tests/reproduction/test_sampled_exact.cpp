// A sampled lq/nsc on the exact plant state (timing: sampled, state_source: exact) on
// model (35): the run against the discrete-time recursion of the same loop, written
// out here. Between ticks the plant input is held (ZOH), so the plant's state at the
// ticks t_k = k Ts is exactly
//   x_{k+1} = Φ x_k + Γ u_k,   [Φ Γ; 0 1] = exp([A B; 0 0] Ts),
//   u_k = sat_ū(ū_s clamp(K (x_k − x_r), −1, 1) + H y_r)      (one level: lq)
// with the design's K, x_r, H and ū_s, and A, B of (35) in positive-gain form. Such a
// loop once failed at t = 0 (its block was evaluated before the plant's outputs).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "scenarios/block_factories.hpp"
#include "scenarios/builtin_types.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace test_sampled_exact {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

TEST(SampledExact, LqOnTheExactStateFollowsTheDiscreteRecursion) {
  const auto s = scenario::load_scenario(
      std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/paper_table1.yaml",
      {"controllers=[{name: lq, type: lq, omega: 300 Hz, zeta: 0.785, timing: sampled, state_source: exact}]",
       "comparison.baseline=lq", "cases=[1 um, -3 um]"});
  for (const auto& k : s.cases) {
    SCOPED_TRACE(k.name);
    const auto& c = s.controllers[0];
    const auto rec = scenario::run_one(s, c, k);
    ASSERT_EQ(rec.status, "ok") << rec.message;
    const auto designed = scenario::design_controller(s, c, k);
    const auto& sf = designed.as<scenario::StateFeedbackDesign>();
    const nsc::Design& d = sf.design;
    ASSERT_EQ(d.levels.size(), 1u);
    const double ts = 1.0 / s.sample_rate;
    ASSERT_DOUBLE_EQ(sf.ts, ts);
    const auto& m = s.plant.model35;
    Eigen::Matrix3d aug = Eigen::Matrix3d::Zero();
    aug << 0, 1, 0, m.a1, m.a2, m.b_tilde, 0, 0, 0;
    const Eigen::Matrix3d e = (aug * ts).exp();
    const Eigen::Matrix2d phi = e.topLeftCorner<2, 2>();
    const Eigen::Vector2d gam = e.topRightCorner<2, 1>();
    Eigen::Vector2d x = Eigen::Vector2d::Zero();
    const auto& tr = rec.trace;
    std::size_t j = 0, compared = 0;
    double worst = 0;
    for (int tick = 0; tick * ts <= s.duration - ts; ++tick) {
      const double t = tick * ts;
      // The trace's last sample at t (after the tick's event pair).
      while (j + 1 < tr.t.size() && tr.t[j + 1] <= t + 1e-12) ++j;
      if (std::abs(tr.t[j] - t) < 1e-12) {
        worst = std::max(worst, std::abs(tr.y[j] - x[0]));
        ++compared;
      }
      const Eigen::Vector2d xe = x - d.x_r;
      const double v = std::clamp(static_cast<double>(d.levels[0].K * xe), -1.0, 1.0);
      const double u = std::clamp(d.u_s_bar * v + d.H * d.step, -s.plant.u_bar, s.plant.u_bar);
      x = phi * x + gam * u;
    }
    EXPECT_GT(compared, 150u);
    EXPECT_LT(worst, 1e-6 * std::abs(k.step)) << "worst |y - y_k| = " << worst << " m";
    EXPECT_TRUE(rec.metrics.settled);
  }
}

}  // namespace

}  // namespace test_sampled_exact
