// The runner on the example scenarios: properties that must hold whatever the
// numbers, and agreement between the two integrator backends.
#include <gtest/gtest.h>

#include <cmath>

#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace test_runner {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;

namespace {

scenario::Scenario load(const std::string& name, const std::vector<std::string>& sets = {}) {
  return scenario::load_scenario(std::string(PZTSIM_SOURCE_DIR) + "/scenarios/examples/" + name, sets);
}

const scenario::ControllerSpec& by_name(const scenario::Scenario& s, const std::string& n) {
  for (const auto& c : s.controllers)
    if (c.name == n) return c;
  throw std::runtime_error("no controller " + n);
}

// Theorem 1: inside X_i under K_i, V_i = x_eᵀ P_i x_e decreases (dV/dt ≤ −x_eᵀQ̄x_e − rσ² < 0).
// Checked between consecutive samples that share a level, on every NSC run of both
// examples where the design switches and where it does not.
TEST(Runner, LyapunovFunctionDoesNotIncreaseWithinALevel) {
  for (const char* file : {"paper_table1.yaml", "paper_table1_printed_bound.yaml"}) {
    const auto s = load(file);
    const auto& c = by_name(s, "nsc");
    for (const auto& k : s.cases) {
      const auto rec = scenario::run_one(s, c, k);
      ASSERT_EQ(rec.status, "ok") << rec.message;
      const auto& tr = rec.trace;
      ASSERT_EQ(tr.nxe, 2u);
      long checked = 0;
      const Eigen::Vector2d e0(tr.xe[0], tr.xe[1]);
      const double v0 = e0.dot(rec.design[static_cast<std::size_t>(tr.mode[0])].P * e0);
      for (std::size_t i = 0; i + 1 < tr.size(); ++i) {
        if (tr.mode[i] != tr.mode[i + 1] || tr.t[i] == tr.t[i + 1]) continue;
        const auto& P = rec.design[static_cast<std::size_t>(tr.mode[i])].P;
        const Eigen::Vector2d a(tr.xe[2 * i], tr.xe[2 * i + 1]), b(tr.xe[2 * i + 2], tr.xe[2 * i + 3]);
        const double va = a.dot(P * a), vb = b.dot(P * b);
        // Allow the integration error: relative (rtol 1e-10), and an absolute floor once
        // V has decayed by ten orders of magnitude and the states sit at their atol.
        EXPECT_LE(vb, va * (1 + 1e-7) + 1e-10 * v0) << file << " " << k.name << " t = " << tr.t[i];
        ++checked;
      }
      EXPECT_GT(checked, 900) << k.name;
    }
  }
}

TEST(Runner, MetricsOnlineWithoutTracesAreIdentical) {
  const auto s = load("paper_table1.yaml");
  for (const char* name : {"nsc", "pid_aw"}) {
    const auto& c = by_name(s, name);
    const auto& k = s.cases.back();
    scenario::RunOptions lean;
    lean.keep_traces = false;
    const auto full = scenario::run_one(s, c, k);
    const auto light = scenario::run_one(s, c, k, lean);
    EXPECT_EQ(light.trace.size(), 0u);
    EXPECT_EQ(light.metrics.settling_time_s, full.metrics.settling_time_s) << name;
    EXPECT_EQ(light.metrics.iae, full.metrics.iae) << name;
    EXPECT_EQ(light.metrics.overshoot, full.metrics.overshoot) << name;
    EXPECT_EQ(light.metrics.saturated_time_s, full.metrics.saturated_time_s) << name;
    EXPECT_EQ(light.metrics.switches, full.metrics.switches) << name;
    EXPECT_EQ(light.events.size(), full.events.size()) << name;
  }
}

TEST(Runner, RepeatedRunsAreIdenticalToTheBit) {
  const auto s = load("paper_table1.yaml");
  const auto& c = by_name(s, "nsc");
  const auto a = scenario::run_one(s, c, s.cases[6]);
  const auto b = scenario::run_one(s, c, s.cases[6]);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  EXPECT_EQ(a.trace.y, b.trace.y);
  EXPECT_EQ(a.trace.xe, b.trace.xe);
  EXPECT_EQ(a.trace.t, b.trace.t);
}

TEST(Runner, CvodeAndOdeintAgreeOnTheTable1Loops) {
  const auto sc = load("paper_table1.yaml");
  const auto so = load("paper_table1.yaml", {"solver.type=odeint"});
  for (const char* name : {"nsc", "pid53", "lq", "pid_aw"}) {
    for (std::size_t i : {2u, 7u}) {
      const auto a = scenario::run_one(sc, by_name(sc, name), sc.cases[i]);
      const auto b = scenario::run_one(so, by_name(so, name), so.cases[i]);
      ASSERT_EQ(a.status, "ok");
      ASSERT_EQ(b.status, "ok") << b.message;
      EXPECT_EQ(b.solver, "odeint");
      ASSERT_EQ(a.trace.size(), b.trace.size()) << name;
      double worst = 0;
      for (std::size_t j = 0; j < a.trace.size(); ++j) {
        EXPECT_NEAR(a.trace.t[j], b.trace.t[j], 1e-9);
        worst = std::max(worst, std::abs(a.trace.y[j] - b.trace.y[j]));
      }
      EXPECT_LT(worst, 1e-10) << name << " " << sc.cases[i].name;
      if (a.metrics.settled) {
        EXPECT_NEAR(a.metrics.settling_time_s, b.metrics.settling_time_s, 1e-8) << name;
      }
      EXPECT_EQ(a.events.size(), b.events.size()) << name;
    }
  }
}

TEST(Runner, SampledNscSwitchesOnlyAtTicksAndMaySkipLevels) {
  const auto s = load("paper_table1.yaml",
                      {"controllers[0].timing=sampled", "controllers[0].state_source=estimated",
                       "controllers[0].interim_count=3"});
  const auto& c = by_name(s, "nsc");
  const double ts = 1.0 / s.sample_rate;
  const auto rec = scenario::run_one(s, c, s.cases.back());
  ASSERT_EQ(rec.status, "ok") << rec.message;
  ASSERT_EQ(rec.design.size(), 5u);
  ASSERT_FALSE(rec.events.empty());
  for (const auto& e : rec.events) {
    const double k = std::round(e.t / ts);
    EXPECT_DOUBLE_EQ(e.t, k * ts);
    EXPECT_LT(e.to, e.from);  // latching: inward only
  }
  EXPECT_EQ(rec.events.back().to, 0);
}

TEST(Runner, DoubleIntegratorSettlesEveryStepWithNscAndLq) {
  const auto s = load("double_integrator.yaml");
  for (const auto& r : scenario::run_all(s)) {
    ASSERT_EQ(r.status, "ok") << r.id << ": " << r.message;
    EXPECT_TRUE(r.metrics.settled) << r.id;
  }
}

TEST(Runner, DoubleIntegratorSmallStepIsTheSecondOrderResponseOfItsPoles) {
  // y'' = b u with u = H y_r + u_s_bar K_0 x_e and H = 0: an unsaturated step is the
  // response of s^2 + 2 zeta omega s + omega^2 from x_e(0) = [-y_r, 0], in closed form
  //   y(t) = y_r (1 - e^{-zeta omega t} (cos w_d t + zeta / sqrt(1 - zeta^2) sin w_d t)).
  const auto s = load("double_integrator.yaml");
  const auto rec = scenario::run_one(s, by_name(s, "lq"), s.cases[0]);  // 50 nm
  ASSERT_EQ(rec.status, "ok");
  EXPECT_EQ(rec.metrics.saturated_time_s, 0.0);
  const double w = 2 * M_PI * 300, z = 0.785, wd = w * std::sqrt(1 - z * z), yr = 50e-9;
  const auto& tr = rec.trace;
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const double t = tr.t[i];
    const double y = yr * (1 - std::exp(-z * w * t) * (std::cos(wd * t) + z / std::sqrt(1 - z * z) * std::sin(wd * t)));
    EXPECT_NEAR(tr.y[i], y, 1e-7 * yr) << "t = " << t;
  }
}

TEST(Runner, InfeasibleStepIsAScenarioErrorAtTheStep) {
  // |H y_r| > u_bar: ū_s ≤ 0, the NSC design is impossible. The loader builds every
  // run before any starts, so this is an error at the case's step (exit 2), not a
  // failed run; the message gives the reachable step, u_bar / |H| = u_bar · 1.027.
  try {
    (void)load("paper_table1.yaml", {"cases[7].step=20 um"});
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("--set cases[7].step=20 um: error: cases[7].step: the design of controller 'nsc'", 0), 0u) << m;
    EXPECT_NE(m.find("u_s_bar = u_bar - |H y_r|"), std::string::npos) << m;
    const double reachable = 12.5e-6 * 1.1409e6 / 1.1109e6;
    char buf[64];
    std::snprintf(buf, sizeof buf, "|y_r| < %.6g m is reachable", reachable);
    EXPECT_NE(m.find(buf), std::string::npos) << m << "\nexpected " << buf;
  }
}

}  // namespace

}  // namespace test_runner
