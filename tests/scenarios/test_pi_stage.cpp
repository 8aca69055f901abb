// plant.pzt.model: prandtl_ishlinskii. The stage chain with the PI PZT runs a step on
// the full chain (and with the inverse-PI feedforward); its rest, its reach and its
// state after plant.preload against the sampled play operators
// (apply_prandtl_ishlinskii, not the continuous-time block); and the new keys' bad
// values are scenario errors naming the file, line, column, key, value and rule.

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <string>
#include <vector>

#include "models/prandtl_ishlinskii.hpp"
#include "models/prandtl_ishlinskii_fit.hpp"
#include "scenario_test_util.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario::testing {
namespace test_pi_stage {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

const std::vector<std::string> kPi = {"plant.pzt.model=prandtl_ishlinskii"};

std::vector<std::string> plus(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

/// Γ = w0 V + Σ w_i z_i after the sampled path (the turning points), from z = 0.
double gamma_after(const PrandtlIshlinskiiOperator& op, const std::vector<double>& path) {
  std::vector<double> z(op.r.size(), 0.0);
  const std::vector<double> y = apply_prandtl_ishlinskii(op, path, z);
  return y.back();
}

// hifi_table1.yaml's NSC and pid_aw on the PI stage: a 1 um step settles, as on the
// Bouc-Wen stage (the fit reproduces its loop), and ends at the step.
TEST(PiStage, AStepRunsOnTheFullChain) {
  Scenario s = load_scenario(example_file("hifi_table1.yaml"), plus(kPi, {"cases=[1 um]"}));
  s.controllers = {s.controllers[0], s.controllers[3]};
  const auto runs = run_all(s);
  ASSERT_EQ(runs.size(), 2u);
  for (const auto& r : runs) {
    SCOPED_TRACE(r.controller);
    EXPECT_EQ(r.status, "ok") << r.message;
    EXPECT_TRUE(r.metrics.settled);
    ASSERT_FALSE(r.trace.y.empty());
    EXPECT_NEAR(r.trace.y.back(), 1e-6, 0.05e-6);
  }
}

// The inverse-PI feedforward in front of the amplifier of a PI stage (k_p_hat =
// gain d by default): a 5 um step settles.
TEST(PiStage, TheInversePiFeedforwardRuns) {
  Scenario s = load_scenario(example_file("hifi_table1.yaml"),
                             plus(kPi, {"plant.inner_loop.feedforward=inverse_prandtl_ishlinskii", "cases=[5 um]"}));
  s.controllers.resize(1);
  const auto runs = run_all(s);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].status, "ok") << runs[0].message;
  EXPECT_TRUE(runs[0].metrics.settled);
  EXPECT_NEAR(runs[0].trace.y.back(), 5e-6, 0.1e-6);

  // At rest 50 V after 0 -> 80 -> 50 V the compensator (offset 50 V, y_ref = Gamma at
  // rest) leaves the rest where it is: a -2 um and a +2 um step both settle, and the
  // amplifier starts and ends near rest (u = 0 at rest; a compensator that ignored the
  // offset would command -5 V at the amplifier input, 0 V at the PZT).
  Scenario r =
      load_scenario(example_file("hifi_table1.yaml"),
                    plus(kPi, {"plant.inner_loop.feedforward=inverse_prandtl_ishlinskii", "plant.rest=50 V",
                               "plant.preload.type=path", "plant.preload.voltages=[80 V]", "cases=[-2 um, 2 um]"}));
  r.controllers.resize(1);
  for (const auto& run : run_all(r)) {
    SCOPED_TRACE(run.case_name);
    EXPECT_EQ(run.status, "ok") << run.message;
    EXPECT_TRUE(run.metrics.settled);
    ASSERT_FALSE(run.trace.v_amp.empty());
    EXPECT_DOUBLE_EQ(run.trace.v_amp.front(), 50.0);
    // 2 um is Gamma = 2 um / d = 7.1 V; the voltage moves by that over the PI's slope
    // (0.57 ... 1 on the default fit): 7 ... 13 V, in the step's direction.
    const double dv = run.trace.v_amp.back() - 50.0;
    EXPECT_GT(dv * run.step_m, 0.0);
    EXPECT_GT(std::abs(dv), 6.5);
    EXPECT_LT(std::abs(dv), 13.5);
  }
}

// At rest 50 V after the history 0 V -> 80 V -> 50 V the PZT's h = d V - x_p at t = 0
// is that of the sampled operator along the same path, and the position starts at 0
// (the rest stroke is the PI's). The steps' reach is the PI's static stroke from rest.
TEST(PiStage, StartsAtItsPlayStateAfterThePreloadAndReachesThePiStroke) {
  const std::vector<std::string> at_rest = {"plant.rest=50 V", "plant.preload.type=path",
                                            "plant.preload.voltages=[80 V]", "cases=[2 um]"};
  Scenario s = load_scenario(example_file("hifi_table1.yaml"), plus(kPi, at_rest));
  s.controllers.resize(1);
  const auto runs = run_all(s);
  ASSERT_EQ(runs.size(), 1u);
  const auto& r = runs[0];
  ASSERT_EQ(r.status, "ok") << r.message;
  ASSERT_GE(r.trace.nx, 3u);
  const PrandtlIshlinskiiFit fit = fit_prandtl_ishlinskii(s.plant.chain.pzt);
  const double d = s.plant.chain.pzt.d;
  const double gamma_rest = gamma_after(fit.op, {0.0, 80.0, 50.0});
  EXPECT_NEAR(r.trace.x[1], d * 50.0 - d * gamma_rest, 1e-12) << "h at t = 0";
  EXPECT_NEAR(r.trace.y.front(), 0.0, 1e-12);
  EXPECT_TRUE(r.metrics.settled);

  // The reach: the flexure's DC gain (0.97 + 0.03 = 1) times the stroke from rest to
  // each range limit, along the sampled path.
  const StageTravel t = stage_travel(s.plant.chain, 40e-6);
  const double hi = d * (gamma_after(fit.op, {0.0, 80.0, 50.0, 120.0}) - gamma_rest);
  const double lo = d * (gamma_after(fit.op, {0.0, 80.0, 50.0, -20.0}) - gamma_rest);
  // The DAC and the ADC (+-15 um) bound the upper end.
  EXPECT_NEAR(t.lo, lo, 1e-12);
  EXPECT_EQ(t.lo_limit, "amplifier.v_min = -20 V (the stroke there from rest)");
  EXPECT_GT(hi, 15e-6);
  // Bouc-Wen's reach from the same rest differs (its virgin-curve state is another).
  const Scenario bw = load_scenario(example_file("hifi_table1.yaml"), at_rest);
  EXPECT_NE(stage_travel(bw.plant.chain, 40e-6).lo, t.lo);
  // A step beyond it is a scenario error.
  const std::string e = file_error_of(example_file("hifi_table1.yaml"), plus(kPi, {"plant.rest=0 V", "cases=[-5 um]"}));
  EXPECT_TRUE(contains(e, "cases[0].step = -5e-06 m is beyond the stage's reach")) << e;
  EXPECT_TRUE(contains(e, "set by plant.amplifier.v_min = -20 V")) << e;
}

// Explicit thresholds and weights: the stage's reach is their operator's stroke
// (a two-operator operator, exactly: virgin curve from rest 0 V to 120 V).
TEST(PiStage, GivenThresholdsAndWeightsAreUsed) {
  const Scenario s =
      load_scenario(example_file("hifi_table1.yaml"),
                    plus(kPi, {"plant.rest=0 V", "plant.pzt.thresholds=[10 V, 40 V]", "plant.pzt.weights=[0.2, 0.1]",
                               "plant.pzt.w0=0.7", "plant.u_bar=60 um", "plant.dac.max=60 um", "plant.dac.min=-60 um",
                               "plant.sensor.adc_max=60 um", "plant.sensor.adc_min=-60 um", "cases=[1 um]"}));
  const StageTravel t = stage_travel(s.plant.chain, s.plant.u_bar);
  // Γ(120) on the virgin curve = 0.7·120 + 0.2·(120 − 10) + 0.1·(120 − 40) = 114 V.
  EXPECT_NEAR(t.hi, 0.28e-6 * 114.0, 1e-13);
  // Γ(−20) = 0.7·(−20) + 0.2·(−10) + 0.1·0 = −16 V.
  EXPECT_NEAR(t.lo, 0.28e-6 * -16.0, 1e-13);
}

// The default preload, demagnetised: every play centred at rest, the limit of ever
// more decaying cycles about rest. A cycle rest ± A with A > r leaves a play of
// threshold r at rest − (A − r); cycles with A ≤ r no longer move it; so amplitudes
// falling in steps of ΔA leave every play within ΔA of rest. The stage then sits
// still at rest.
TEST(PiStage, TheDefaultDemagnetisedStageHasEveryPlayAtRest) {
  Scenario s = load_scenario(example_file("hifi_table1.yaml"), plus(kPi, {"cases=[2 um]"}));
  ASSERT_EQ(s.plant.chain.rest, 50.0);
  ASSERT_EQ(s.plant.chain.preload.type, "demagnetised");
  const PrandtlIshlinskiiParams p = rest_pi_params(s.plant.chain);
  for (double z : initial_play_state(p)) EXPECT_EQ(z, 50.0);
  // Ever more decaying cycles about 50 V, played through each operator by hand,
  // converge there: 400 cycles from 70 V down (ΔA = 0.175 V) leave every play within
  // 0.2 V of rest.
  std::vector<double> z(p.op.r.size(), 0.0);
  const int n = 400;
  std::vector<double> path = {0.0, 50.0};
  for (int k = 0; k < n; ++k) {
    const double a = 70.0 * (n - k) / n;
    path.push_back(50.0 + a);
    path.push_back(50.0 - a);
  }
  path.push_back(50.0);
  for (double v : path)
    for (std::size_t i = 0; i < z.size(); ++i) z[i] = std::max(v - p.op.r[i], std::min(v + p.op.r[i], z[i]));
  for (double zi : z) EXPECT_NEAR(zi, 50.0, 0.2);
  s.controllers.resize(1);
  const auto runs = run_all(s);
  ASSERT_EQ(runs.size(), 1u);
  ASSERT_EQ(runs[0].status, "ok") << runs[0].message;
  EXPECT_NEAR(runs[0].trace.y.front(), 0.0, 1e-12);
  EXPECT_TRUE(runs[0].metrics.settled);
}

// Every existing key keeps its meaning: model bouc_wen is the default.
TEST(PiStage, BoucWenIsTheDefault) {
  const Scenario s = load_scenario(example_file("hifi_table1.yaml"));
  EXPECT_EQ(s.plant.chain.pzt_model, "bouc_wen");
}

/// A stage chain with the PI model; the pzt keys one per line.
const std::string kPiChain =
    "name: t\n"                        // line 1
    "plant:\n"                         // line 2
    "  type: stage_chain\n"            // line 3
    "  pzt:\n"                         // line 4
    "    model: prandtl_ishlinskii\n"  // line 5, value at col 12
    "    thresholds: [10 V, 40 V]\n"   // line 6, list at col 17, items at cols 18, 24
    "    weights: [0.2, 0.1]\n"        // line 7, list at col 14, items at cols 15, 20
    "    w0: 0.7\n"                    // line 8, col 9
    "    rate_gain: 0 s\n"             // line 9, col 16
    "    rate_tau: 0.1 ms\n"           // line 10, col 15
    "  inner_loop:\n"                  // line 11
    "    feedforward: none\n"          // line 12, col 18
    "controllers:\n"                   // line 13
    "  - name: pid\n"                  // line 14
    "    type: pid\n"                  // line 15
    "    kp: 0.5\n"                    // line 16
    "    ki: 400 1/s\n"                // line 17
    "    timing: sampled\n"            // line 18
    "cases: [500 nm]\n";               // line 19

TEST(PiStageErrors, TheBaseScenarioLoads) {
  const Scenario s = load_scenario_text(kPiChain, "t.yaml");
  EXPECT_EQ(s.plant.chain.pzt_model, "prandtl_ishlinskii");
  EXPECT_EQ(s.plant.chain.pi.thresholds, (std::vector<double>{10, 40}));
}

TEST(PiStageErrors, BadKeysNameTheirPositionValueAndRule) {
  struct Bad {
    std::string from, to, expect;
  };
  const std::vector<Bad> cases = {
      {"model: prandtl_ishlinskii", "model: preisach",
       "t.yaml:5:12: error: plant.pzt.model = preisach is not a known model; valid: bouc_wen, prandtl_ishlinskii"},
      {"thresholds: [10 V, 40 V]", "thresholds: [10 V, 5 V]",
       "t.yaml:6:24: error: plant.pzt.thresholds[1] = 5 V violates thresholds[1] > thresholds[0] = 10 V "
       "(increasing)"},
      {"thresholds: [10 V, 40 V]", "thresholds: [0 V, 40 V]",
       "t.yaml:6:18: error: plant.pzt.thresholds[0] = \"0 V\" (= 0 V) violates thresholds > 0"},
      {"weights: [0.2, 0.1]", "weights: [0.2]",
       "t.yaml:7:14: error: plant.pzt.weights has 1 entries, violates one weight per threshold (2 thresholds)"},
      {"weights: [0.2, 0.1]", "weights: [0.2, -0.1]",
       "t.yaml:7:20: error: plant.pzt.weights[1] = -0.1 violates weights >= 0"},
      {"w0: 0.7", "w0: 0", "t.yaml:8:9: error: plant.pzt.w0 = 0 violates w0 > 0"},
      {"rate_gain: 0 s", "rate_gain: -1 ms",
       "t.yaml:9:16: error: plant.pzt.rate_gain = \"-1 ms\" (= -0.001 s) violates rate_gain >= 0"},
      {"rate_tau: 0.1 ms", "rate_tau: 0 s",
       "t.yaml:10:15: error: plant.pzt.rate_tau = \"0 s\" (= 0 s) violates rate_tau > 0"},
      {"feedforward: none", "feedforward: inverse_preisach",
       "t.yaml:12:18: error: plant.inner_loop.feedforward = inverse_preisach is not a known feedforward; valid: none, "
       "inverse_bouc_wen, inverse_prandtl_ishlinskii"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.to);
    EXPECT_EQ(error_of(with(kPiChain, c.from, c.to)), c.expect);
  }
  // w0 is required with thresholds; operators and h0 do not apply here; the PI keys
  // do not apply to bouc_wen.
  EXPECT_EQ(error_of(with(kPiChain, "    w0: 0.7\n", "")), "t.yaml:5:5: error: missing required key 'plant.pzt.w0'");
  EXPECT_EQ(error_of(with(kPiChain, "    w0: 0.7\n", "    w0: 0.7\n    operators: 8\n")),
            "t.yaml:9:5: error: plant.pzt.operators is not allowed here: thresholds are given: nothing is fitted");
  EXPECT_EQ(error_of(with(kPiChain, "    w0: 0.7\n", "    w0: 0.7\n    h0: 0 m\n")),
            "t.yaml:9:5: error: plant.pzt.h0 is not allowed here: model prandtl_ishlinskii starts from its play "
            "state after plant.preload");
  EXPECT_EQ(error_of(with(kPiChain, "model: prandtl_ishlinskii", "model: bouc_wen")),
            "t.yaml:6:5: error: plant.pzt.thresholds is not allowed here: it applies only with model: "
            "prandtl_ishlinskii");
  // Without thresholds the fit's operator count: 1 ... 64, and no weights.
  const std::string fitted = with(with(kPiChain, "    thresholds: [10 V, 40 V]\n", ""), "    w0: 0.7\n", "");
  EXPECT_EQ(error_of(with(fitted, "    weights: [0.2, 0.1]\n", "    operators: 0\n")),
            "t.yaml:6:16: error: plant.pzt.operators = 0 violates 1 <= operators <= 64");
  EXPECT_EQ(error_of(fitted),
            "t.yaml:6:5: error: plant.pzt.weights is not allowed here: it applies only with thresholds (else the "
            "weights are fitted)");
}

}  // namespace
}  // namespace test_pi_stage
}  // namespace pztsim::scenario::testing
