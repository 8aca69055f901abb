// The analysis of a study table (output/study_report.hpp) on a table small enough to
// work out by hand: censored percentiles, the mean as a lower bound, failure reasons,
// the paired counts and median difference, the worst samples and their order.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "output/study_report.hpp"

namespace test_study_report {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim;
using namespace pztsim::output;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double T = 0.01;

StudyRow row(std::uint64_t sample, std::uint32_t controller, double t_ms, StudyStatus st = StudyStatus::ok,
             std::string reason = "") {
  StudyRow r;
  r.sample = sample;
  r.controller = controller;
  r.status = st;
  r.settled = st == StudyStatus::ok && !std::isnan(t_ms);
  r.settling_time_s = r.settled ? t_ms * 1e-3 : std::numeric_limits<double>::quiet_NaN();
  r.overshoot = 0.01 * static_cast<double>(sample + 1);
  r.iae = 1e-9 * static_cast<double>(sample + 1);
  r.peak_abs_u = 1e-5;
  r.saturated_time_s = 0;
  r.parameters = {static_cast<double>(sample), static_cast<double>((sample * 3) % 5)};
  r.specs = {static_cast<std::uint8_t>(r.settled && t_ms <= 2.0)};
  r.reason = std::move(reason);
  return r;
}

/// Controllers a and b, one case, five samples:
///   a: 1, 2, 3 ms, not settled, failed      b: 2, 1, 3, 4 ms, not settled
StudyTable table() {
  StudyTable t;
  t.layout.parameter_columns = {"x", "y"};
  t.layout.parameter_paths = {"plant.x", "plant.y"};
  t.layout.parameter_units = {"1", "1"};
  t.layout.parameter_distributions = {"-", "-"};
  t.layout.controllers = {"a", "b"};
  t.layout.cases = {"c"};
  t.layout.spec_names = {"fast"};
  t.layout.spec_texts = {"settling_time_s <= 0.002 s"};
  t.samples = t.samples_done = 5;
  t.complete = true;
  t.seed = 3;
  t.method = "random";
  t.duration_s = T;
  t.file.scenario_file = "study file.yaml";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double ta[] = {1, 2, 3, nan, nan}, tb[] = {2, 1, 3, 4, nan};
  for (std::uint64_t i = 0; i < 5; ++i) {
    t.rows.push_back(i == 4 ? row(i, 0, nan, StudyStatus::failed, "boom") : row(i, 0, ta[i]));
    t.rows.push_back(row(i, 1, tb[i]));
  }
  return t;
}

TEST(StudyReport, PercentilesCensorAtTheEndOfTheRunAndTheMeanIsALowerBound) {
  const StudyTable t = table();
  const StudyReport r = make_report(t, {2, 0.95});
  ASSERT_EQ(r.groups.size(), 2u);
  const GroupSummary& a = r.groups[0];
  EXPECT_EQ(a.controller, "a");
  EXPECT_EQ(a.runs, 5u);
  EXPECT_EQ(a.settled, 3u);
  EXPECT_EQ(a.not_settled, 1u);
  EXPECT_EQ(a.failed, 1u);
  // Sorted 1, 2, 3, T*, T* (ms): p5 at h = 0.2: 1.2 ms; p50 at h = 2: 3 ms; p95 at h = 3.8
  // interpolates between two censored runs: > T.
  ASSERT_EQ(a.percentiles.size(), 3u);
  EXPECT_NEAR(a.percentiles[0].estimate.value, 1.2e-3, 1e-15);
  EXPECT_FALSE(a.percentiles[0].estimate.censored);
  EXPECT_EQ(a.percentiles[1].estimate.value, 3e-3);
  EXPECT_FALSE(a.percentiles[1].estimate.censored);
  EXPECT_TRUE(a.percentiles[2].estimate.censored);
  EXPECT_EQ(a.percentiles[2].estimate.value, T);
  // n = 5 is too few for a 95 % interval of the median on either side: P(B = 0) = 1/32.
  EXPECT_EQ(a.percentiles[1].interval.lower, -kInf);
  EXPECT_EQ(a.percentiles[1].interval.upper, kInf);
  EXPECT_TRUE(a.max.censored);
  EXPECT_NEAR(a.mean, (1 + 2 + 3 + 10 + 10) / 5.0 * 1e-3, 1e-15);
  EXPECT_TRUE(a.mean_is_lower_bound);
  ASSERT_EQ(a.reasons.size(), 1u);
  EXPECT_EQ(a.reasons[0].first, "failed: boom");
  EXPECT_EQ(a.specs[0].passed, 2u);  // 1 and 2 ms
}

TEST(StudyReport, PairedDifferencesCountSampleBySample) {
  const StudyTable t = table();
  const StudyReport r = make_report(t);
  ASSERT_EQ(r.paired.size(), 1u);
  const PairedDifference& d = r.paired[0];
  // s0 a faster; s1 b faster; s2 equal; s3 a unsettled, b 4 ms: b faster; s4 neither.
  EXPECT_EQ(d.pairs, 5u);
  EXPECT_EQ(d.a_faster, 1u);
  EXPECT_EQ(d.b_faster, 2u);
  EXPECT_EQ(d.ties, 2u);
  EXPECT_EQ(d.both_settled, 3u);  // differences −1, +1, 0 ms
  EXPECT_EQ(d.median, 0.0);
}

TEST(StudyReport, TheWorstSamplesComeUnsettledFirstThenSlowestAndTheReplayCommandNamesThem) {
  const StudyTable t = table();
  const StudyReport r = make_report(t, {3, 0.95});
  ASSERT_EQ(r.worst.size(), 2u);
  ASSERT_EQ(r.worst[0].size(), 3u);
  EXPECT_EQ(r.worst[0][0].sample, 3u);  // +∞, the lower index of the two
  EXPECT_EQ(r.worst[0][0].why, "case c: not settled");
  EXPECT_EQ(r.worst[0][1].sample, 4u);
  EXPECT_EQ(r.worst[0][1].why, "case c: failed: boom");
  EXPECT_EQ(r.worst[0][2].sample, 2u);
  EXPECT_EQ(r.worst[0][2].key, 3e-3);
  EXPECT_EQ(r.worst[1][0].sample, 4u);
  EXPECT_EQ(r.worst[1][1].sample, 3u);
  EXPECT_EQ(replay_command(t, 3), "pztsim montecarlo 'study file.yaml' --seed 3 -n 5 --replay 3");
}

TEST(StudyReport, SensitivityUsesTheRunsThatRanAndCensorsAtTheEnd) {
  const StudyTable t = table();
  const StudyReport r = make_report(t);
  ASSERT_EQ(r.sensitivity.size(), 2u * 5u);
  const Sensitivity& a = r.sensitivity[0];
  EXPECT_EQ(a.controller, "a");
  EXPECT_EQ(a.metric, "settling_time_s");
  EXPECT_EQ(a.rows, 4u);  // the failed run is out
  // Over samples 0..3, x = 0, 1, 2, 3 and settling = 1, 2, 3 ms, T: ranks equal, ρ = 1.
  EXPECT_DOUBLE_EQ(a.spearman[0].r, 1.0);
  EXPECT_EQ(r.sensitivity[5].rows, 5u);
}

TEST(StudyReport, NoDurationWithUnsettledRunsIsAnError) {
  StudyTable t = table();
  t.duration_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(make_report(t), OutputError);
}

}  // namespace

}  // namespace test_study_report
