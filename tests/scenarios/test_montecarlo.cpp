// The Monte Carlo engine (scenarios/montecarlo.hpp) and the compiled study
// (scenarios/study.hpp): rows independent of the thread count and of the order of
// completion for every method, samples that replay exactly, draws that reach the plant
// and not the nominal design, common random numbers, failures kept in their rows, and
// bad montecarlo sections refused at their key with FILE:LINE:COL.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "core/statistics.hpp"
#include "scenario_test_util.hpp"
#include "scenarios/montecarlo.hpp"
#include "scenarios/params.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/study.hpp"

namespace pztsim::scenario::testing {
namespace test_montecarlo {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

const std::string kStudy =
    "name: mc\n"                                                   // 1
    "plant: {type: model35, u_bar: 12.5 um}\n"                     // 2
    "controllers:\n"                                               // 3
    "  - {name: nsc, type: nsc, omega: 300 Hz, zeta: 0.785}\n"     // 4
    "  - {name: pid_aw, type: pid_aw, kp: 0.5184, ki: 483.4, kd: 1.091e-5, tf: 5.011e-5, tt: 2.722 ms}\n"  // 5
    "cases: [5 um]\n"                                              // 6
    "duration: 6 ms\n"                                             // 7
    "output: {grid: 20 us}\n"                                      // 8
    "solver: {rtol: 1e-8, atol_scale: 1e-8}\n"                     // 9
    "montecarlo:\n"                                                // 10
    "  samples: 16\n"                                              // 11
    "  seed: 7\n"                                                  // 12
    "  method: random\n"                                           // 13
    "  parameters:\n"                                              // 14
    "    - {path: plant.a1, distribution: normal, sigma: 3 %}\n"   // 15
    "    - {path: plant.b_tilde, distribution: uniform, low: -4 %, high: +4 %}\n"  // 16
    "  specs:\n"                                                   // 17
    "    - {name: fast, metric: settling_time_s, max: 4 ms}\n"     // 18
    "    - {name: small_overshoot, metric: overshoot, max: 5 %}\n";  // 19

std::vector<output::StudyRow> all_rows(const Study& st, unsigned threads, std::uint64_t window = 0) {
  std::vector<output::StudyRow> rows;
  StudyRunOptions o;
  o.threads = threads;
  o.window = window;
  std::uint64_t expect = 0;
  o.sink = [&](std::uint64_t sample, std::span<const output::StudyRow> r) {
    EXPECT_EQ(sample, expect++) << "rows handed over out of sample order";
    rows.insert(rows.end(), r.begin(), r.end());
  };
  const StudyOutcome out = st.run(o);
  EXPECT_TRUE(out.complete);
  EXPECT_EQ(out.samples_done, st.plan().samples);
  return rows;
}

/// Bit-exact equality of two rows (NaN equal to NaN of the same bits).
bool same(const output::StudyRow& a, const output::StudyRow& b) {
  const auto bits = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  if (a.sample != b.sample || a.controller != b.controller || a.run_case != b.run_case || a.status != b.status ||
      a.settled != b.settled || a.switches != b.switches || a.specs != b.specs || a.reason != b.reason)
    return false;
  if (!bits(a.settling_time_s, b.settling_time_s) || !bits(a.overshoot, b.overshoot) || !bits(a.iae, b.iae) ||
      !bits(a.peak_abs_u, b.peak_abs_u) || !bits(a.saturated_time_s, b.saturated_time_s))
    return false;
  if (a.parameters.size() != b.parameters.size()) return false;
  for (std::size_t j = 0; j < a.parameters.size(); ++j)
    if (!bits(a.parameters[j], b.parameters[j])) return false;
  return true;
}

TEST(MonteCarlo, RowsAreTheSameAtAnyThreadCountForEveryMethod) {
  for (const std::string method : {"random", "lhs", "sobol", "grid"}) {
    SCOPED_TRACE(method);
    std::string text = kStudy;
    std::vector<std::string> sets{"montecarlo.method=" + method};
    if (method == "grid") {
      text = with(text, "  samples: 16\n", "");
      text = with(text, "    - {path: plant.a1, distribution: normal, sigma: 3 %}\n",
                  "    - {path: plant.a1, levels: [-3 %, 0 %, +3 %]}\n");
      text = with(text, "    - {path: plant.b_tilde, distribution: uniform, low: -4 %, high: +4 %}\n",
                  "    - {path: plant.b_tilde, levels: [-4 %, +4 %, +8 %]}\n");
    }
    const Scenario s = load_scenario_text(text, "mc.yaml", sets);
    const Study st(s, compile_study(s));
    const auto one = all_rows(st, 1);
    const auto two = all_rows(st, 2, 3);  // a window of 3 samples: workers wait for the writer
    ASSERT_EQ(one.size(), st.plan().samples * 2);
    ASSERT_EQ(one.size(), two.size());
    for (std::size_t r = 0; r < one.size(); ++r) EXPECT_TRUE(same(one[r], two[r])) << "row " << r;
    // Every row is run: the plant moves with the draw.
    for (const auto& row : one) EXPECT_EQ(row.status, output::StudyStatus::ok) << row.reason;
    if (method == "grid") {
      // The full factorial, last parameter fastest.
      ASSERT_EQ(st.plan().samples, 9u);
      EXPECT_DOUBLE_EQ(one[2 * 5].parameters[0], s.plant.model35.a1);          // sample 5 = (1, 2)
      EXPECT_DOUBLE_EQ(one[2 * 5].parameters[1], 1.08 * s.plant.model35.b_tilde);
    }
  }
}

TEST(MonteCarlo, ASampleAloneAndItsReplayGiveTheRowsOfTheStudy) {
  const Scenario s = load_scenario_text(kStudy, "mc.yaml");
  const Study st(s, compile_study(s));
  const auto rows = all_rows(st, 2);
  for (const std::uint64_t i : {0ull, 5ull, 15ull}) {
    const auto alone = st.sample_rows(i);
    ASSERT_EQ(alone.size(), 2u);
    for (std::size_t c = 0; c < 2; ++c) EXPECT_TRUE(same(alone[c], rows[2 * i + c])) << "sample " << i;
    const Study::Replay r = st.replay(i);
    ASSERT_EQ(r.runs.size(), 2u);
    EXPECT_EQ(get_parameter(r.scenario, "plant.a1"), rows[2 * i].parameters[0]);
    EXPECT_EQ(get_parameter(r.scenario, "plant.b_tilde"), rows[2 * i].parameters[1]);
    for (std::size_t c = 0; c < 2; ++c) {
      const auto& m = r.runs[c].metrics;
      const auto& row = rows[2 * i + c];
      // The replay keeps traces; its online metrics are those of the study's row, exactly.
      EXPECT_EQ(std::isnan(m.settling_time_s), std::isnan(row.settling_time_s));
      if (!std::isnan(row.settling_time_s)) {
        EXPECT_EQ(m.settling_time_s, row.settling_time_s);
      }
      EXPECT_EQ(m.iae, row.iae);
      EXPECT_EQ(m.overshoot, row.overshoot);
      EXPECT_EQ(m.peak_abs_u, row.peak_abs_u);
      EXPECT_FALSE(r.runs[c].trace.t.empty());
    }
    // The NSC of the replay is the nominal design, not one of the perturbed plant.
    const nsc::Design nominal = design_for(s, s.controllers[0], s.cases[0]);
    ASSERT_FALSE(r.runs[0].design.empty());
    EXPECT_EQ(r.runs[0].design[0].K, nominal.levels[0].K);
  }
}

TEST(MonteCarlo, DrawsFollowTheirDistributionsAndTheSpecsTheirBounds) {
  const Scenario s = load_scenario_text(kStudy, "mc.yaml", {"montecarlo.samples=400"});
  const StudyPlan plan = compile_study(s);
  ASSERT_EQ(plan.parameters.size(), 2u);
  const double a1 = s.plant.model35.a1, b = s.plant.model35.b_tilde;
  EXPECT_EQ(plan.parameters[0].column, "plant_a1");
  // sigma: 3 % is 0.03 |a1|; low/high: -4 % and +4 % are 0.96 b and 1.04 b.
  const auto& n = std::get<NormalParameters>(plan.parameters[0].distribution->parameters());
  EXPECT_EQ(n.mean, a1);
  EXPECT_DOUBLE_EQ(n.sigma, 0.03 * std::abs(a1));
  const auto& u = std::get<UniformParameters>(plan.parameters[1].distribution->parameters());
  EXPECT_DOUBLE_EQ(u.low, 0.96 * b);
  EXPECT_DOUBLE_EQ(u.high, 1.04 * b);
  // The sample mean and spread of 400 draws, within 4 standard errors.
  double sum = 0, sum2 = 0, lo = 1e300, hi = -1e300;
  std::vector<double> v(2);
  for (std::uint64_t i = 0; i < plan.samples; ++i) {
    plan.draw(i, v);
    sum += v[0];
    sum2 += v[0] * v[0];
    lo = std::min(lo, v[1]);
    hi = std::max(hi, v[1]);
  }
  const double mean = sum / 400, sd = std::sqrt(sum2 / 400 - mean * mean);
  EXPECT_NEAR(mean, a1, 4 * 0.03 * std::abs(a1) / std::sqrt(400.0));
  EXPECT_NEAR(sd, 0.03 * std::abs(a1), 4 * 0.03 * std::abs(a1) / std::sqrt(800.0));
  EXPECT_GE(lo, 0.96 * b);
  EXPECT_LE(hi, 1.04 * b);
  EXPECT_LT(lo, 0.965 * b);
  EXPECT_GT(hi, 1.035 * b);
  // Specs: max 4 ms in seconds, overshoot 5 % as 0.05.
  ASSERT_EQ(plan.specs.size(), 2u);
  EXPECT_EQ(plan.specs[0].bound, 4e-3);
  EXPECT_TRUE(plan.specs[0].at_most);
  EXPECT_EQ(plan.specs[1].bound, 0.05);
  EXPECT_TRUE(plan.specs[0].passes(4e-3));
  EXPECT_FALSE(plan.specs[0].passes(4.0001e-3));
  EXPECT_FALSE(plan.specs[0].passes(output::NaN));
}

TEST(MonteCarlo, AnUnstableOrInvalidDrawStaysInItsRowAndTheStudyGoesOn) {
  // a2 > 0 makes model (35) open-loop unstable; the controllers are designed on the
  // stable nominal plant. b_tilde <= 0 breaks its own rule (b_tilde > 0).
  std::string text = with(kStudy, "    - {path: plant.a1, distribution: normal, sigma: 3 %}\n",
                          "    - {path: plant.a2, distribution: uniform, low: -1.9e3, high: 6e3}\n");
  text = with(text, "    - {path: plant.b_tilde, distribution: uniform, low: -4 %, high: +4 %}\n",
              "    - {path: plant.b_tilde, distribution: uniform, low: -2e5, high: 1.2e6}\n");
  text += "  position_limit: 100 um\n";
  const Scenario s = load_scenario_text(text, "mc.yaml", {"montecarlo.samples=40", "duration=10 ms"});
  const Study st(s, compile_study(s));
  const auto rows = all_rows(st, 2);
  std::map<output::StudyStatus, int> count;
  for (const auto& r : rows) {
    ++count[r.status];
    if (r.status != output::StudyStatus::ok) {
      EXPECT_FALSE(r.reason.empty());
      for (auto p : r.specs) EXPECT_EQ(p, 0);
    }
    if (r.status == output::StudyStatus::unstable) {
      EXPECT_TRUE(contains(r.reason, "exceeds montecarlo.position_limit"));
    }
    if (r.status == output::StudyStatus::invalid_parameters) {
      EXPECT_TRUE(contains(r.reason, "plant.b_tilde"));
      EXPECT_LE(r.parameters[1], 0.0);
    }
  }
  EXPECT_GT(count[output::StudyStatus::ok], 0);
  EXPECT_GT(count[output::StudyStatus::unstable], 0);
  EXPECT_GT(count[output::StudyStatus::invalid_parameters], 0);
  std::cout << "[ MonteCarlo ] 40 samples x 2 controllers: " << count[output::StudyStatus::ok] << " ok, "
            << count[output::StudyStatus::unstable] << " unstable, " << count[output::StudyStatus::invalid_parameters]
            << " invalid, " << count[output::StudyStatus::failed] << " failed\n";
}

TEST(MonteCarlo, EverySampleOfAStageChainHasItsOwnNoiseAndEveryControllerTheSame) {
  const std::string text =
      "name: chain_mc\n"
      "plant: {type: stage_chain}\n"
      "controllers:\n"
      "  - {name: a, type: pid_aw, kp: 0.3, ki: 300, timing: sampled}\n"
      "  - {name: b, type: pid_aw, kp: 0.3, ki: 300, timing: sampled}\n"
      "cases: [1 um]\n"
      "duration: 2 ms\n"
      "solver: {type: odeint, rtol: 1e-6, atol_scale: 1e-6}\n"
      "montecarlo:\n"
      "  samples: 3\n"
      "  parameters: [{path: plant.sensor.bandwidth, distribution: normal, sigma: 0 %}]\n";
  const Scenario s = load_scenario_text(text, "chain.yaml");
  const Study st(s, compile_study(s));
  const auto r0 = st.replay(0), r1 = st.replay(1);
  // The draw is the nominal value (sigma 0), so the samples differ by their noise only.
  ASSERT_EQ(r0.runs.size(), 2u);
  const auto& a0 = r0.runs[0].trace.y_meas;
  const auto& b0 = r0.runs[1].trace.y_meas;
  const auto& a1 = r1.runs[0].trace.y_meas;
  ASSERT_EQ(a0.size(), b0.size());
  ASSERT_EQ(a0.size(), a1.size());
  EXPECT_EQ(a0, b0) << "two identical controllers of one sample must see the same noise";
  double apart = 0;
  for (std::size_t i = 0; i < a0.size(); ++i) apart = std::max(apart, std::abs(a0[i] - a1[i]));
  EXPECT_GT(apart, 1e-9) << "two samples must draw different noise";
}

// ---------------------------------------------------------------------------------
// Bad sections: exit code 2 of the CLI comes from these ScenarioErrors
// ---------------------------------------------------------------------------------

// The stop rule against the Wilson score interval written out here:
// (p + z²/2n ± z·sqrt(p(1−p)/n + z²/4n²)) / (1 + z²/n), z = 1.959963985 (95 %).
double wilson_width(double k, double n) {
  const double z = 1.959963984540054, p = k / n;
  return 2 * z * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n);
}

std::vector<output::StudyRow> rows_passing(std::uint64_t sample, bool pass) {
  output::StudyRow r;
  r.sample = sample;
  r.specs = {static_cast<std::uint8_t>(pass ? 1 : 0)};
  return {r};
}

TEST(StudyStop, TheRuleIsMetAtPowersOfTwoFrom1024WhenEveryIntervalIsNarrower) {
  for (std::uint64_t k : {1024ull, 2048ull, 4096ull, 1ull << 40}) EXPECT_TRUE(StopRule::is_checkpoint(k)) << k;
  for (std::uint64_t k : {0ull, 1ull, 512ull, 1023ull, 1025ull, 1536ull, 3072ull})
    EXPECT_FALSE(StopRule::is_checkpoint(k)) << k;
  StudyPlan plan;
  plan.specs.resize(1);
  for (const double width : {0.05, 0.1}) {
    plan.stop_width = width;
    StopRule rule(plan, 1, 1);
    std::uint64_t first_met = 0;
    for (std::uint64_t i = 0; i < 4096 && first_met == 0; ++i) {
      rule.add(rows_passing(i, i % 2 == 0));  // half pass: the widest interval there is
      if (rule.met(i + 1)) first_met = i + 1;
      if (i + 1 == 1024) {
        EXPECT_NEAR(rule.widest(), wilson_width(512, 1024), 1e-12);
      }
    }
    // 95 % Wilson widths at p = 1/2: 0.0612 at 1024, 0.0433 at 2048.
    EXPECT_EQ(first_met, width == 0.1 ? 1024u : 2048u) << width;
  }
  // Not at a sample count that the rows do not match, nor without a width.
  plan.stop_width = 0.5;
  StopRule rule(plan, 1, 1);
  for (std::uint64_t i = 0; i < 1023; ++i) rule.add(rows_passing(i, true));
  EXPECT_FALSE(rule.met(1024));
  rule.add(rows_passing(1023, true));
  EXPECT_TRUE(rule.met(1024));
  EXPECT_NEAR(rule.widest(), wilson_width(1024, 1024), 1e-12);
  plan.stop_width = 0;
  StopRule off(plan, 1, 1);
  for (std::uint64_t i = 0; i < 1024; ++i) off.add(rows_passing(i, true));
  EXPECT_FALSE(off.met(1024));
}

// The engine ends where stop_after says, at any thread count: the samples handed over
// are exactly 0 ... K-1, equal to those of the full study.
TEST(StudyStop, TheEngineStopsAfterTheSampleTheRuleNames) {
  const Scenario s = load_scenario_text(kStudy, "mc.yaml");
  const Study st(s, compile_study(s));
  const auto full = all_rows(st, 1);
  for (unsigned threads : {1u, 2u}) {
    std::vector<output::StudyRow> rows;
    StudyRunOptions o;
    o.threads = threads;
    o.window = 3;
    o.sink = [&](std::uint64_t, std::span<const output::StudyRow> r) { rows.insert(rows.end(), r.begin(), r.end()); };
    o.stop_after = [](std::uint64_t k) { return k == 5; };
    const StudyOutcome out = st.run(o);
    EXPECT_TRUE(out.complete);
    EXPECT_TRUE(out.stopped_early);
    EXPECT_EQ(out.samples_done, 5u);
    ASSERT_EQ(rows.size(), 10u);
    for (std::size_t r = 0; r < rows.size(); ++r) EXPECT_TRUE(same(rows[r], full[r])) << "row " << r;
  }
}

// A tied parameter (montecarlo.parameters[i].also): one axis of a grid sets the omega
// of the NSC and of the LQ gain alike. Each row equals a run built by hand: the
// scenario's two omegas set to the level, the controller designed on it, run on the
// nominal plant.
const std::string kTied =
    "name: tied\n"
    "plant: {type: model35, u_bar: 12.5 um}\n"
    "controllers:\n"
    "  - {name: nsc, type: nsc, omega: 300 Hz, zeta: 0.785}\n"
    "  - {name: lq, type: lq, omega: 300 Hz, zeta: 0.785}\n"
    "cases: [5 um]\n"
    "duration: 6 ms\n"
    "output: {grid: 20 us}\n"
    "solver: {type: odeint, rtol: 1e-8}\n"
    "montecarlo:\n"
    "  method: grid\n"
    "  parameters:\n"
    "    - {path: \"controllers[0].omega\", also: [\"controllers[1].omega\"], levels: [300 Hz, 350 Hz, 400 Hz]}\n";

TEST(MonteCarlo, ATiedParameterSetsEveryKeyOfItsAxis) {
  const Scenario s = load_scenario_text(kTied, "tied.yaml");
  const Study st(s, compile_study(s));
  ASSERT_EQ(st.plan().samples, 3u);
  EXPECT_EQ(st.plan().parameters[0].also, std::vector<std::string>{"controllers[1].omega"});
  EXPECT_NE(st.layout().parameter_distributions[0].find("also sets controllers[1].omega"), std::string::npos);
  const auto rows = all_rows(st, 2);
  ASSERT_EQ(rows.size(), 6u);
  for (std::uint64_t i = 0; i < 3; ++i) {
    const double omega = 2 * std::numbers::pi * (i == 0 ? 300.0 : i == 1 ? 350.0 : 400.0);
    Scenario by_hand = s;
    set_parameter(by_hand, "controllers[0].omega", omega);
    set_parameter(by_hand, "controllers[1].omega", omega);
    const Study::Replay r = st.replay(i);
    EXPECT_DOUBLE_EQ(get_parameter(r.scenario, "controllers[0].omega"), omega);
    EXPECT_DOUBLE_EQ(get_parameter(r.scenario, "controllers[1].omega"), omega);
    for (std::size_t c = 0; c < 2; ++c) {
      RunOptions ro;
      ro.keep_traces = false;
      const auto rec =
          run_one(by_hand, design_controller(by_hand, by_hand.controllers[c], by_hand.cases[0]), by_hand.cases[0], ro);
      const auto& row = rows[2 * i + c];
      EXPECT_EQ(row.parameters[0], omega);
      EXPECT_EQ(row.iae, rec.metrics.iae) << "sample " << i << " controller " << c;
      EXPECT_EQ(row.overshoot, rec.metrics.overshoot) << "sample " << i << " controller " << c;
    }
  }
  // A faster design settles sooner here: the axis reaches both controllers.
  EXPECT_LT(rows[2 * 2 + 1].iae, rows[2 * 0 + 1].iae);
}

TEST(MonteCarloErrors, ATiedKeyNeedsTheUnitOfItsPathAndOneValuePerSample) {
  const auto tied_err = [](const std::string& from, const std::string& to) { return error_of(with(kTied, from, to)); };
  EXPECT_TRUE(contains(tied_err("also: [\"controllers[1].omega\"]", "also: [\"controllers[1].zeta\"]"),
                       "montecarlo.parameters[0].also[0] = controllers[1].zeta is in 1, montecarlo.parameters[0].path "
                       "= controllers[0].omega in rad/s: a tied key takes the same value, so it needs the same unit"));
  EXPECT_TRUE(contains(tied_err("also: [\"controllers[1].omega\"]", "also: [\"controllers[1].omegaa\"]"),
                       "montecarlo.parameters[0].also[0]: unknown parameter path"));
  EXPECT_TRUE(contains(tied_err("levels: [300 Hz, 350 Hz, 400 Hz]}\n",
                                "levels: [300 Hz, 350 Hz, 400 Hz]}\n    - {path: \"controllers[1].omega\", levels: [1 Hz]}\n"),
                       "montecarlo.parameters[1].path = controllers[1].omega is perturbed already, by "
                       "montecarlo.parameters[0].also[0]"));
}

TEST(MonteCarloErrors, BadSectionsNameTheKeyAndTheRule) {
  const auto err = [](const std::string& from, const std::string& to) {
    return error_of(with(kStudy, from, to));
  };
  EXPECT_TRUE(contains(err("path: plant.a1,", "path: plant.a11,"),
                       "t.yaml:15:14: error: montecarlo.parameters[0].path: unknown parameter path 'plant.a11'; "
                       "did you mean 'plant.a1'?"));
  EXPECT_TRUE(contains(err("sigma: 3 %", "sigma: -3 %"), "t.yaml:15:"));
  EXPECT_TRUE(contains(err("sigma: 3 %", "sigma: -3 %"), "montecarlo.parameters[0].sigma = \"-3 %\" violates sigma >= 0"));
  EXPECT_TRUE(contains(err("sigma: 3 %", "sigma: 3 m"), "montecarlo.parameters[0].sigma = \"3 m\""));
  EXPECT_TRUE(contains(err("low: -4 %, high: +4 %", "low: +4 %, high: -4 %"),
                       "montecarlo.parameters[1].low = \"+4 %\""));
  EXPECT_TRUE(contains(err("low: -4 %, high: +4 %", "low: +4 %, high: -4 %"), "violates low < high"));
  EXPECT_TRUE(contains(err("  samples: 16\n", "  samples: 0\n"), "t.yaml:11:12: error: montecarlo.samples = 0 violates samples >= 1"));
  EXPECT_TRUE(contains(err("distribution: normal", "distribution: gauss"), "t.yaml:15:"));
  EXPECT_TRUE(contains(err("distribution: normal", "distribution: gauss"), "normal, uniform, lognormal"));
  EXPECT_TRUE(contains(err("  method: random\n", "  method: halton\n"), "t.yaml:13:11: error: montecarlo.method"));
  EXPECT_TRUE(contains(err("  samples: 16\n  seed: 7\n  method: random\n", "  seed: 7\n  method: grid\n"),
                       "has no levels: method grid takes the levels of each parameter"));
  EXPECT_TRUE(contains(err("  method: random\n", "  method: grid\n"), "montecarlo.samples"));
  EXPECT_TRUE(contains(error_of(with(with(kStudy, "  samples: 16\n", ""), "  method: random\n",
                                     "  method: grid\n  stop: {width: 0.01}\n")),
                       "montecarlo.stop"));
  EXPECT_TRUE(contains(err("metric: overshoot", "metric: overshot"), "t.yaml:19:"));
  EXPECT_TRUE(contains(err("metric: overshoot", "metric: overshot"), "settling_time_s, overshoot, iae"));
  EXPECT_TRUE(contains(err("max: 4 ms", "max: 4 um"), "montecarlo.specs[0].max = \"4 um\""));
  EXPECT_TRUE(contains(err("path: plant.a1,", "path: montecarlo.seed,"), "the keys of the study itself"));
  const std::string no_specs = kStudy.substr(0, kStudy.find("  specs:\n")) + "  stop: {width: 0.01}\n";
  EXPECT_TRUE(contains(error_of(no_specs), "montecarlo.stop.width = 0.01 needs montecarlo.specs")) << error_of(no_specs);
}

}  // namespace
}  // namespace test_montecarlo
}  // namespace pztsim::scenario::testing
