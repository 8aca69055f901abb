// pztsim montecarlo on a staircase: one row per stair (columns case and segment), the
// same at any thread count, each row's stair metrics recomputed here from the traces
// of the sample's replay, a stair that did not settle censored at the end of its
// stair, and the cases and specs a study refuses.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "output/hdf5_reader.hpp"
#include "output/study_writer.hpp"
#include "tests/cli/cli_test_util.hpp"

namespace test_cli_montecarlo_segments {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim::cli_test;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// A stair's settling time from the trace, by its definition (output/metrics.hpp):
/// the time after t_s of the first sample after which every sample of the stair is
/// within the band around r_to; NaN when the stair's last sample is outside.
struct StairByHand {
  double settling = NAN, rms = NAN, peak = 0;
  bool settled = false;
};
StairByHand stair_by_hand(const pztsim::output::RunRecord& run, double t_s, double t_e, double r_to, double band) {
  const auto& tr = run.trace;
  StairByHand out;
  double last_out = -1, e2 = 0;
  bool any = false, inside_at_end = false;
  double t_prev = 0, e_prev = 0;
  bool have_prev = false;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    const double t = tr.t[k];
    // A boundary sample at t_s belongs to the stair after it; at t_e, to the stair before.
    if (t < t_s || t > t_e) continue;
    if (t == t_s && k + 1 < tr.t.size() && tr.t[k + 1] == t_s) continue;
    const double e = tr.y[k] - tr.r[k];
    if (std::abs(tr.y[k] - r_to) > band) last_out = t;
    inside_at_end = std::abs(tr.y[k] - r_to) <= band;
    out.peak = std::max(out.peak, std::abs(e));
    if (have_prev) e2 += 0.5 * (e * e + e_prev * e_prev) * (t - t_prev);
    t_prev = t;
    e_prev = e;
    have_prev = any = true;
    if (t == t_e) break;
  }
  if (!any) return out;
  out.rms = std::sqrt(e2 / (t_e - t_s));
  out.settled = inside_at_end;
  out.settling = inside_at_end ? std::max(0.0, last_out - t_s) : NAN;
  return out;
}

TEST(CliMonteCarloSegments, AStaircaseStudyHasOneRowPerStairThatItsReplayReproduces) {
  TempDir dir("mcseg");
  const std::string scen = example("staircase_robustness.yaml");
  const auto one = run_pztsim("montecarlo " + scen + " -n 6 --threads 1 -q -o " + (dir / "t1.h5").string(), dir);
  ASSERT_EQ(one.code, 0) << one.err;
  const auto two = run_pztsim("montecarlo " + scen + " -n 6 --threads 2 -q -o " + (dir / "t2.h5").string(), dir);
  ASSERT_EQ(two.code, 0) << two.err;
  const auto a = pztsim::output::read_study(dir / "t1.h5");
  const auto b = pztsim::output::read_study(dir / "t2.h5");

  // The cells: one case, five stairs of 6 ms, read back from the file's attributes.
  const auto& L = a.layout;
  ASSERT_EQ(L.cases.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(L.cases[k], "stairs");
    EXPECT_EQ(L.segment(k), k + 1);
    EXPECT_EQ(L.kind(k), "stair");
    EXPECT_NEAR(L.censor_time(k, 0.03), 6e-3, 1e-15);
    EXPECT_EQ(L.cell_label(k), "stairs #" + std::to_string(k + 1));
  }
  ASSERT_EQ(a.rows.size(), 6u * 3u * 5u);
  ASSERT_EQ(b.rows.size(), a.rows.size());
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    const auto &x = a.rows[r], &y = b.rows[r];
    EXPECT_TRUE(x.sample == y.sample && x.controller == y.controller && x.run_case == y.run_case &&
                x.status == y.status && x.settled == y.settled && same_bits(x.settling_time_s, y.settling_time_s) &&
                same_bits(x.rms_error, y.rms_error) && same_bits(x.peak_error, y.peak_error) &&
                same_bits(x.iae, y.iae) && x.specs == y.specs)
        << "row " << r;
    // Rows go sample, controller, stair.
    EXPECT_EQ(x.sample, r / 15);
    EXPECT_EQ(x.controller, (r / 5) % 3);
    EXPECT_EQ(x.run_case, r % 5);
  }
  // The summary names the stairs.
  for (const char* w : {"stairs #1", "stairs #5", "rms_below_1500nm", "a staircase has one per stair"})
    EXPECT_TRUE(contains(one.out, w)) << w << " not in:\n" << one.out;

  // Sample 3 replayed: each row's stair metrics recomputed from the replay's traces.
  const auto rep = run_pztsim("montecarlo " + scen + " -n 6 -q --replay 3 -o " + (dir / "replay.h5").string(), dir);
  ASSERT_EQ(rep.code, 0) << rep.err;
  const auto runs = pztsim::output::read_hdf5(dir / "replay.h5");
  ASSERT_EQ(runs.size(), 3u);
  const double levels[] = {1e-6, 3e-6, 8e-6, 4e-6, 0.5e-6};
  int settled = 0, unsettled = 0;
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t j = 0; j < 5; ++j) {
      SCOPED_TRACE("controller " + std::to_string(c) + " stair " + std::to_string(j + 1));
      const auto& row = a.rows[3 * 15 + c * 5 + j];
      ASSERT_EQ(row.status, pztsim::output::StudyStatus::ok);
      const double t_s = 6e-3 * static_cast<double>(j);
      const StairByHand h = stair_by_hand(runs[c], t_s, t_s + 6e-3, levels[j], 30e-9);
      EXPECT_EQ(row.settled, h.settled);
      if (h.settled) {
        ++settled;
        // The metric locates the band's last exit between samples; by hand, the last
        // sample outside: within one grid step (10 µs).
        EXPECT_NEAR(row.settling_time_s, h.settling, 10e-6);
        EXPECT_EQ(row.specs[0], row.settling_time_s <= 4e-3 ? 1 : 0);
      } else {
        ++unsettled;
        EXPECT_TRUE(std::isnan(row.settling_time_s));
        EXPECT_EQ(row.specs[0], 0);
        EXPECT_EQ(row.specs[1], 0);  // a stair that did not settle fails every spec
      }
      EXPECT_NEAR(row.rms_error, h.rms, 1e-3 * h.rms);
      EXPECT_NEAR(row.peak_error, h.peak, 1e-3 * h.peak);
      // The run's own numbers on every stair row.
      EXPECT_DOUBLE_EQ(row.peak_abs_u, runs[c].metrics.peak_abs_u);
      EXPECT_EQ(row.switches, static_cast<std::int32_t>(runs[c].metrics.switches));
    }
  EXPECT_GT(settled, 0);

  // The report groups per stair and censors a stair at its end (6 ms), not at 30 ms.
  const auto report = run_pztsim("report " + (dir / "t1.h5").string() + " -o " + (dir / "rep").string(), dir);
  ASSERT_EQ(report.code, 0) << report.err;
  const std::string md = slurp(dir / "rep" / "report.md");
  for (const char* w : {"| nsc | stairs #1 |", "| pid_aw | stairs #5 |", "censored at the end of the stair"})
    EXPECT_TRUE(contains(md, w)) << w;
  if (unsettled > 0) {
    EXPECT_TRUE(contains(md, "> 6")) << md;
  }
  // Only the sentence on runs names the run's 30 ms; no percentile reads "> 30".
  EXPECT_FALSE(contains(md, "| > 30")) << md;
  EXPECT_FALSE(contains(md, "[> 30")) << md;
}

TEST(CliMonteCarloSegments, ASpecOnAMetricThatACaseLacksExitsTwoAtTheKey) {
  TempDir dir("mcseg");
  // Each: the example, its --set, and what the message must say; no file is written.
  const auto refused = [&](const std::string& scen, const std::string& set, const std::string& key,
                           const std::string& why) {
    SCOPED_TRACE(set);
    const fs::path out = dir / "x.h5";
    const auto r = run_pztsim("montecarlo " + example(scen) + " -n 4 -q --set '" + set + "' -o " + out.string(), dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, key)) << r.err;
    EXPECT_TRUE(contains(r.err, why)) << r.err;
    EXPECT_FALSE(fs::exists(out));
  };
  // rms_error is measured on the segments of a case beyond a step: a study of steps refuses it.
  refused("paper_robustness.yaml", "montecarlo.specs=[{name: r, metric: rms_error, max: 1 um}]",
          "montecarlo.specs[0].metric", "is a step");
  // A raster scan does not settle: the settling spec of the staircase study is refused.
  refused("staircase_robustness.yaml",
          "cases=[{name: scan, type: triangle, amplitude: 1 um, line_rate: 100 Hz, lines: 1}]",
          "montecarlo.specs[0].metric = settling_time_s", "does not settle");
  // gain and phase are a sine's.
  refused("staircase_robustness.yaml", "montecarlo.specs=[{name: g, metric: gain, min: 0.9}]",
          "montecarlo.specs[0].metric = gain", "a sine's");
}

}  // namespace

namespace {

// A study of a triangle scan and a sine: one row per trace, retrace and sine, each
// holding its segment's tracking error (and the sine's gain and phase) as the
// sample's replay has it, judged by the spec on its metric alone (a scan line does
// not settle); the report has a tracking table and no settling table.
TEST(CliMonteCarloSegments, AScanAndASineStudyHasOneRowPerLineAndPerSine) {
  TempDir dir("mcseg");
  const std::string scen = example("scan_robustness.yaml") + " -n 5";
  const auto mc = run_pztsim("montecarlo " + scen + " -q --threads 2 -o " + (dir / "s.h5").string(), dir);
  ASSERT_EQ(mc.code, 0) << mc.err;
  const auto t = pztsim::output::read_study(dir / "s.h5");
  const auto& L = t.layout;
  ASSERT_EQ(L.cases, (std::vector<std::string>{"scan", "scan", "wave"}));
  EXPECT_EQ(L.segments, (std::vector<std::uint32_t>{1, 2, 1}));
  EXPECT_EQ(L.segment_kinds, (std::vector<std::string>{"trace", "retrace", "sine"}));
  ASSERT_EQ(t.rows.size(), 5u * 2u * 3u);
  for (const char* w : {"scan #2", "wave #1", "rms "}) EXPECT_TRUE(contains(mc.out, w)) << w << "\n" << mc.out;

  const auto rep = run_pztsim("montecarlo " + scen + " -q --replay 4 -o " + (dir / "r.h5").string(), dir);
  ASSERT_EQ(rep.code, 0) << rep.err;
  const auto runs = pztsim::output::read_hdf5(dir / "r.h5");
  ASSERT_EQ(runs.size(), 4u);  // lq × (scan, wave), pid_aw × (scan, wave)
  int passed = 0, failed = 0;
  for (std::size_t c = 0; c < 2; ++c)
    for (std::size_t k = 0; k < 3; ++k) {
      SCOPED_TRACE("controller " + std::to_string(c) + " cell " + std::to_string(k));
      const auto& row = t.rows[4 * 6 + c * 3 + k];
      const auto& run = runs[c * 2 + (k < 2 ? 0 : 1)];
      const auto& seg = run.segments.at(k < 2 ? k : 0);
      EXPECT_EQ(row.status, pztsim::output::StudyStatus::ok);
      EXPECT_FALSE(row.settled);
      EXPECT_TRUE(std::isnan(row.settling_time_s));
      EXPECT_TRUE(same_bits(row.rms_error, seg.rms_error));
      EXPECT_TRUE(same_bits(row.peak_error, seg.peak_error));
      EXPECT_TRUE(same_bits(row.gain, seg.gain));
      EXPECT_TRUE(same_bits(row.phase_deg, seg.phase_deg));
      EXPECT_EQ(std::isfinite(row.gain), k == 2);
      // Judged on its metric alone: passes exactly when the rms is within 300 nm.
      EXPECT_EQ(row.specs[0], row.rms_error <= 300e-9 ? 1 : 0);
      (row.specs[0] ? passed : failed)++;
    }
  EXPECT_GT(passed, 0);
  EXPECT_GT(failed, 0);

  const auto report = run_pztsim("report " + (dir / "s.h5").string() + " -o " + (dir / "rep").string(), dir);
  ASSERT_EQ(report.code, 0) << report.err;
  const std::string md = slurp(dir / "rep" / "report.md");
  EXPECT_TRUE(contains(md, "## Tracking error")) << md;
  EXPECT_TRUE(contains(md, "| lq | wave #1 | 5 |")) << md;
  EXPECT_FALSE(contains(md, "## Settling time")) << md;
}

}  // namespace

namespace {

// A study file of an earlier pztsim (no segment, rms_error, peak_error, gain,
// phase_deg members, no cell attributes; rewritten so by h5py) reads as step cells
// with NaN, row for row, and pztsim report takes it.
TEST(CliMonteCarloSegments, AStudyFileOfAnEarlierPztsimReadsAsStepCells) {
  TempDir dir("mcseg");
  const auto mc =
      run_pztsim("montecarlo " + example("paper_robustness.yaml") + " -n 8 -q -o " + (dir / "new.h5").string(), dir);
  ASSERT_EQ(mc.code, 0) << mc.err;
  const std::string script = std::string(PZTSIM_SOURCE_DIR) + "/tests/reference/make_older_study.py";
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script + " '" + (dir / "new.h5").string() + "' '" +
                         (dir / "old.h5").string() + "'")
                            .c_str()),
            0);
  const auto a = pztsim::output::read_study(dir / "new.h5");
  const auto b = pztsim::output::read_study(dir / "old.h5");
  EXPECT_EQ(a.layout.segments, (std::vector<std::uint32_t>{0}));
  EXPECT_TRUE(b.layout.segments.empty());
  EXPECT_EQ(b.layout.cases, a.layout.cases);
  ASSERT_EQ(b.rows.size(), a.rows.size());
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    const auto &x = a.rows[r], &y = b.rows[r];
    EXPECT_TRUE(x.sample == y.sample && x.controller == y.controller && x.run_case == y.run_case &&
                x.status == y.status && same_bits(x.settling_time_s, y.settling_time_s) && same_bits(x.iae, y.iae) &&
                x.specs == y.specs && std::isnan(y.rms_error) && std::isnan(y.gain))
        << "row " << r;
  }
  const auto rep = run_pztsim("report " + (dir / "old.h5").string() + " -o " + (dir / "rep").string(), dir);
  EXPECT_EQ(rep.code, 0) << rep.err;
}

}  // namespace

}  // namespace test_cli_montecarlo_segments
