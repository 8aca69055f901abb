// plant.sensor's analog noise and drift (models/sensor_noise.hpp) in a scenario: off by
// default; on the full chain the same key repeats the trace bit for bit and another
// Monte Carlo sample changes it; the analog noise reaches the true position through
// the inner loop (it did not before: y_analog was noise-free); the cost of the steps;
// and the keys' bad values are scenario errors naming FILE:LINE:COL, key, value, rule.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <iostream>
#include <span>
#include <string>
#include <vector>

#include "scenario_test_util.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/montecarlo.hpp"
#include "scenarios/runner.hpp"
#include "scenarios/study.hpp"

namespace pztsim::scenario::testing {
namespace test_analog_noise {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

/// RMS of the true position about its mean after t0.
double rms_after(const output::RunRecord& r, double t0) {
  double s = 0, s2 = 0;
  int n = 0;
  for (std::size_t i = 0; i < r.trace.t.size(); ++i)
    if (r.trace.t[i] >= t0) s += r.trace.y[i], s2 += r.trace.y[i] * r.trace.y[i], ++n;
  const double m = s / n;
  return std::sqrt(std::max(0.0, s2 / n - m * m));
}

TEST(AnalogNoise, OffByDefault) {
  const Scenario s = load_scenario(example_file("hifi_table1.yaml"));
  EXPECT_FALSE(s.plant.chain.sensor_noise.enabled());
}

// hifi_table1's NSC at 1 um: with the Table-1 noise moved into the analog loop
// (sensor.noise 0, analog_noise 4.7 nm) the true position y carries it.
TEST(AnalogNoise, KeyedRepeatableAndReachesThePosition) {
  const std::vector<std::string> base = {"cases=[1 um]", "plant.sensor.noise=0 m"};
  auto run = [&](const std::vector<std::string>& extra, std::uint64_t sample, double* wall = nullptr) {
    std::vector<std::string> sets = base;
    sets.insert(sets.end(), extra.begin(), extra.end());
    Scenario s = load_scenario(example_file("hifi_table1.yaml"), sets);
    s.controllers = {s.controllers[0]};
    s.noise_sample = sample;
    const auto t0 = std::chrono::steady_clock::now();
    auto runs = run_all(s);
    if (wall) *wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(runs.size(), 1u);
    return runs.at(0);
  };
  double w_off = 0, w_on = 0;
  const auto off = run({}, 0, &w_off);
  const std::vector<std::string> on = {"plant.sensor.analog_noise=4.7 nm"};
  const auto a = run(on, 0, &w_on), b = run(on, 0), c = run(on, 1);
  ASSERT_EQ(off.status, "ok") << off.message;
  ASSERT_EQ(a.status, "ok") << a.message;
  EXPECT_EQ(a.trace.y, b.trace.y);
  EXPECT_NE(a.trace.y, c.trace.y);
  // Without analog noise (and ADC noise 0) the settled position is quiet; with it
  // the position moves by a fraction of the 4.7 nm (the loop passes its low part).
  ASSERT_TRUE(off.metrics.settled);
  const double q_off = rms_after(off, 6e-3), q_on = rms_after(a, 6e-3);
  std::cout << "  settled rms about 1 um: off " << q_off * 1e9 << " nm, on " << q_on * 1e9 << " nm\n";
  std::cout << "  wall: off " << w_off << " s (restarts " << off.stats.restarts << "), on " << w_on << " s (restarts "
            << a.stats.restarts << ")\n";
  EXPECT_GT(q_on, 5 * q_off + 0.1e-9);
  // 2000 noise steps in 10 ms, each a restart; every 10th falls on a 20 kHz tick,
  // which restarts the integrator already: 1800 more restarts.
  EXPECT_GE(a.stats.restarts, off.stats.restarts + 1800);
}

// A Monte Carlo study of a chain with the analog noise on (and the ADC's off): its rows
// are bit for bit the same at 1 and 2 threads, a sample's replay repeats its trace, and
// two samples (the draw is the nominal value) differ by their analog noise alone.
TEST(AnalogNoise, MonteCarloSamplesDifferAndRepeatAtAnyThreadCount) {
  const std::string text =
      "name: chain_mc\n"
      "plant: {type: stage_chain, sensor: {noise: 0 m, analog_noise: 4.7 nm, flicker_corner: 100 Hz}}\n"
      "controllers:\n"
      "  - {name: a, type: pid_aw, kp: 0.3, ki: 300, timing: sampled}\n"
      "cases: [1 um]\n"
      "duration: 2 ms\n"
      "solver: {type: odeint, rtol: 1e-6, atol_scale: 1e-6}\n"
      "montecarlo:\n"
      "  samples: 4\n"
      "  parameters: [{path: plant.sensor.bandwidth, distribution: normal, sigma: 0 %}]\n";
  const Scenario s = load_scenario_text(text, "chain.yaml");
  const Study st(s, compile_study(s));
  const auto rows = [&](unsigned threads) {
    std::vector<output::StudyRow> out;
    StudyRunOptions o;
    o.threads = threads;
    o.sink = [&](std::uint64_t, std::span<const output::StudyRow> r) { out.insert(out.end(), r.begin(), r.end()); };
    EXPECT_TRUE(st.run(o).complete);
    return out;
  };
  const auto one = rows(1), two = rows(2);
  ASSERT_EQ(one.size(), 4u);
  ASSERT_EQ(two.size(), 4u);
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(std::memcmp(&one[i].iae, &two[i].iae, sizeof(double)), 0) << "row " << i;
    EXPECT_EQ(std::memcmp(&one[i].settling_time_s, &two[i].settling_time_s, sizeof(double)), 0) << "row " << i;
  }
  EXPECT_NE(one[0].iae, one[1].iae);
  const auto r1 = st.replay(1), r1b = st.replay(1), r2 = st.replay(2);
  EXPECT_EQ(r1.runs.at(0).trace.y, r1b.runs.at(0).trace.y);
  EXPECT_NE(r1.runs.at(0).trace.y, r2.runs.at(0).trace.y);
}

/// A stage chain with the sensor keys one per line.
const std::string kNoise =
    "name: t\n"                     // line 1
    "plant:\n"                      // line 2
    "  type: stage_chain\n"         // line 3
    "  sensor:\n"                   // line 4
    "    analog_noise: 4.7 nm\n"    // line 5, value at col 19
    "    noise_rate: 200 kHz\n"     // line 6, col 17
    "    flicker_corner: 100 Hz\n"  // line 7, col 21
    "    flicker_min: 1 Hz\n"       // line 8, col 18
    "    drift_rate: 1 nm/s\n"      // line 9, col 17
    "    drift_walk: 0.1 nm\n"      // line 10, col 17
    "controllers:\n"                // line 11
    "  - name: pid\n"               // line 12
    "    type: pid\n"               // line 13
    "    kp: 0.5\n"                 // line 14
    "    ki: 400 1/s\n"             // line 15
    "    timing: sampled\n"         // line 16
    "cases: [500 nm]\n";            // line 17

TEST(AnalogNoiseErrors, TheBaseScenarioLoads) {
  const Scenario s = load_scenario_text(kNoise, "t.yaml");
  EXPECT_TRUE(s.plant.chain.sensor_noise.enabled());
  EXPECT_DOUBLE_EQ(*s.plant.chain.sensor_noise.drift_rate, 1e-9);
}

TEST(AnalogNoiseErrors, BadKeysNameTheirPositionValueAndRule) {
  struct Bad {
    std::string from, to, expect;
  };
  const std::vector<Bad> cases = {
      {"analog_noise: 4.7 nm", "analog_noise: -1 nm",
       "t.yaml:5:19: error: plant.sensor.analog_noise = \"-1 nm\" (= -1e-09 m) violates analog_noise >= 0"},
      {"noise_rate: 200 kHz", "noise_rate: 20 kHz",
       "t.yaml:6:17: error: plant.sensor.noise_rate = 20000 Hz violates noise_rate >= 10 bandwidth = 49700 Hz "
       "(well above the sensor bandwidth)"},
      {"flicker_corner: 100 Hz", "flicker_corner: 0 Hz",
       "t.yaml:7:21: error: plant.sensor.flicker_corner = \"0 Hz\" (= 0 Hz) violates flicker_corner > 0"},
      {"flicker_min: 1 Hz", "flicker_min: 5 kHz",
       "t.yaml:8:18: error: plant.sensor.flicker_min = 5000 Hz violates flicker_min < bandwidth = 4970 Hz"},
      {"drift_rate: 1 nm/s", "drift_rate: 1 nm",
       "t.yaml:9:17: error: plant.sensor.drift_rate = \"1 nm\": unit 'nm' is not a velocity; accepted: m/s with "
       "prefixes"},
      {"drift_walk: 0.1 nm", "drift_walk: -0.1 nm",
       "t.yaml:10:17: error: plant.sensor.drift_walk = \"-0.1 nm\" (= -1e-10 m) violates drift_walk >= 0"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.to);
    const std::string e = error_of(with(kNoise, c.from, c.to));
    EXPECT_EQ(e.substr(0, c.expect.size()), c.expect) << e;
  }
  // flicker_corner needs analog_noise; flicker_min needs flicker_corner; noise_rate
  // needs some analog noise or drift.
  EXPECT_EQ(error_of(with(kNoise, "    analog_noise: 4.7 nm\n", "")),
            "t.yaml:6:5: error: plant.sensor.flicker_corner is not allowed here: it applies only with analog_noise");
  EXPECT_EQ(error_of(with(kNoise, "    flicker_corner: 100 Hz\n", "")),
            "t.yaml:7:5: error: plant.sensor.flicker_min is not allowed here: it applies only with flicker_corner");
  const std::string rate_only =
      with(with(with(with(with(kNoise, "    analog_noise: 4.7 nm\n", ""), "    flicker_corner: 100 Hz\n", ""),
                     "    flicker_min: 1 Hz\n", ""),
                "    drift_rate: 1 nm/s\n", ""),
           "    drift_walk: 0.1 nm\n", "");
  EXPECT_EQ(error_of(rate_only),
            "t.yaml:5:5: error: plant.sensor.noise_rate is not allowed here: it applies only with analog_noise, "
            "drift_rate or drift_walk");
}

}  // namespace
}  // namespace test_analog_noise
}  // namespace pztsim::scenario::testing
