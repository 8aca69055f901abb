// pztsim report from the command line: the markdown and its plots, the self-contained
// HTML page, a partial study, the replay commands of the worst samples (each reruns
// its sample to the row's metrics), and the errors for a file that is not a study.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "output/hdf5_reader.hpp"
#include "output/study_writer.hpp"
#include "tests/cli/cli_test_util.hpp"
#include "tests/double_integrator_bound.hpp"

namespace test_cli_report {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim::cli_test;

namespace {

bool is_png(const fs::path& p) {
  const std::string s = slurp(p);
  return s.size() > 1000 && s.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

TEST(CliReport, WritesTheMarkdownAndThePlotsOrOneHtmlPage) {
  TempDir dir("report");
  const std::string study = (dir / "s.h5").string();
  ASSERT_EQ(run_pztsim("montecarlo " + example("paper_robustness.yaml") + " -n 64 -q -o " + study, dir).code, 0);
  const auto md = run_pztsim("report " + study + " -o " + (dir / "md").string(), dir);
  ASSERT_EQ(md.code, 0) << md.err;
  for (const char* w : {"## Settling time", "p5 [95 % CI]", "p95 [95 % CI]", "## Specifications", "95 % Wilson",
                        "## Paired differences", "## Worst samples", "--replay", "## Sensitivity", "PRCC", "`plant_a1`",
                        "64 of 64 samples (complete)", "settling_cdf.png"})
    EXPECT_TRUE(contains(md.out, w)) << w << " not in:\n" << md.out;
  EXPECT_EQ(slurp(dir / "md" / "report.md"), md.out);
  for (const char* png : {"settling_cdf.png", "tornado.png", "scatter.png", "convergence.png"})
    EXPECT_TRUE(is_png(dir / "md" / png)) << png;
  EXPECT_FALSE(fs::exists(dir / "md" / "grid.png")) << "a random study has no grid plot";
  EXPECT_FALSE(fs::exists(dir / "md" / ".report_data.json"));

  const auto html = run_pztsim("report " + study + " --format html -o " + (dir / "html").string(), dir);
  ASSERT_EQ(html.code, 0) << html.err;
  const std::string page = slurp(dir / "html" / "report.html");
  EXPECT_TRUE(contains(page, "<table>"));
  EXPECT_TRUE(contains(page, "<h2>Paired differences</h2>"));
  EXPECT_TRUE(contains(page, "src=\"data:image/png;base64,iVBORw0KGgo")) << "the PNGs are inline";
  EXPECT_FALSE(contains(page, "src=\"settling_cdf.png\""));

  // --no-plots: the tables alone; the default directory is FILE without .h5 + _report.
  const auto bare = run_pztsim("report " + study + " --no-plots -q", dir);
  ASSERT_EQ(bare.code, 0) << bare.err;
  EXPECT_TRUE(fs::exists(dir / "s_report" / "report.md"));
  EXPECT_FALSE(fs::exists(dir / "s_report" / "tornado.png"));
  EXPECT_FALSE(contains(bare.out, "## Plots"));
}

// A saltelli study: first-order and total indices per controller, and their plot.
TEST(CliReport, ASaltelliStudyGetsItsSobolIndices) {
  TempDir dir("report");
  const std::string study = (dir / "s.h5").string();
  ASSERT_EQ(run_pztsim("montecarlo " + example("paper_robustness.yaml") +
                           " --set montecarlo.method=saltelli -n 32 -q -o " + study,
                       dir)
                .code,
            0);
  const auto md = run_pztsim("report " + study + " -o " + (dir / "r").string(), dir);
  ASSERT_EQ(md.code, 0) << md.err;
  for (const char* w :
       {"## Variance-based sensitivity (Sobol indices)", "**nsc, step_5000nm, `settling_time_s`** (32 base points)",
        "| parameter | S [95 % CI] | ST [95 % CI] |", "method saltelli", "160 of 160 samples"})
    EXPECT_TRUE(contains(md.out, w)) << w << " not in:\n" << md.out;
  EXPECT_TRUE(is_png(dir / "r" / "sobol.png"));
}

// Each worst sample's command reruns it: its runs carry the row's settling time. The
// study ran with --set options and the saltelli method, whose -n is the base points'.
TEST(CliReport, TheReplayCommandOfAWorstSampleReproducesItsRow) {
  TempDir dir("report");
  const std::string study = (dir / "s.h5").string();
  ASSERT_EQ(run_pztsim("montecarlo " + example("paper_robustness.yaml") +
                           " --set montecarlo.method=saltelli --set 'cases[0].step=3 um' -n 16 --seed 7 -q -o " + study,
                       dir)
                .code,
            0);
  const auto rep = run_pztsim("report " + study + " --no-plots -q", dir);
  ASSERT_EQ(rep.code, 0) << rep.err;
  // The first replay command: "pztsim montecarlo SCENARIO <options> --replay K" on one line
  // (found by hand: std::regex trips GCC 12's maybe-uninitialized under the sanitizers).
  const std::string options = " --set montecarlo.method=saltelli --set 'cases[0].step=3 um' --seed 7 -n 16 --replay ";
  const std::size_t at = rep.out.find(options);
  ASSERT_NE(at, std::string::npos) << rep.out;
  const std::size_t start = rep.out.rfind("pztsim montecarlo ", at);
  ASSERT_NE(start, std::string::npos) << rep.out;
  const std::size_t end = rep.out.find('\n', at);
  const std::string args = rep.out.substr(start + 18, end - start - 18);  // after "pztsim montecarlo "
  const std::uint64_t k = std::stoull(rep.out.substr(at + options.size(), end - at - options.size()));
  const auto replay = run_pztsim("montecarlo " + args + " -q -o " + (dir / "k.h5").string(), dir);
  ASSERT_LE(replay.code, 1) << replay.err;
  const auto table = pztsim::output::read_study(study);
  const auto runs = pztsim::output::read_hdf5(dir / "k.h5");
  ASSERT_EQ(runs.size(), table.layout.controllers.size());
  int compared = 0;
  for (const auto& row : table.rows) {
    if (row.sample != k) continue;
    const auto& run = runs[row.controller];
    ++compared;
    EXPECT_EQ(std::memcmp(&run.metrics.iae, &row.iae, sizeof(double)), 0) << run.controller;
    EXPECT_EQ(std::isnan(run.metrics.settling_time_s), std::isnan(row.settling_time_s));
    if (!std::isnan(row.settling_time_s)) {
      EXPECT_EQ(std::memcmp(&run.metrics.settling_time_s, &row.settling_time_s, sizeof(double)), 0);
    }
  }
  EXPECT_EQ(compared, 3);
}

// A study cut short (complete = 0) is reported for the samples it holds, and says so.
TEST(CliReport, APartialStudyIsReportedAsPartial) {
  TempDir dir("report");
  const std::string full = (dir / "full.h5").string();
  ASSERT_EQ(run_pztsim("montecarlo " + example("paper_robustness.yaml") + " -n 30 -q -o " + full, dir).code, 0);
  const auto t = pztsim::output::read_study(full);
  pztsim::output::StudyInfo info;
  info.file = t.file;
  info.seed = t.seed;
  info.samples = t.samples;
  info.method = t.method;
  info.design = t.design;
  info.identity = t.identity;
  info.duration_s = t.duration_s;
  {
    pztsim::output::StudyWriter w(dir / "part.h5", info, t.layout);
    std::vector<pztsim::output::StudyRow> rows;
    for (const auto& r : t.rows)
      if (r.sample < 12) rows.push_back(r);
    w.append(rows);
    w.finish(12, false);
  }
  const auto rep = run_pztsim("report " + (dir / "part.h5").string() + " --no-plots -q", dir);
  ASSERT_EQ(rep.code, 0) << rep.err;
  EXPECT_TRUE(contains(rep.out, "12 of 30 samples (**partial**")) << rep.out;
  EXPECT_TRUE(contains(rep.out, "| nsc | step_5000nm | 12 |")) << rep.out;
}

/// The numbers of every `"KEY":NUMBER` in a JSON text, in order.
std::vector<double> numbers_of(const std::string& json, const std::string& key) {
  std::vector<double> v;
  const std::string k = "\"" + key + "\":";
  for (std::size_t at = json.find(k); at != std::string::npos; at = json.find(k, at + 1))
    v.push_back(std::strtod(json.c_str() + at + k.size(), nullptr));
  return v;
}

// The bound at the nominal point: the double integrator's T* of the scenario as
// written (u_bar = 12.5 um, not a perturbed one) against the closed form, when the
// scenario asks for it (comparison.bound) or --bound does, and not otherwise.
TEST(CliReport, TheBoundAtTheNominalPointMatchesTheClosedForm) {
  TempDir dir("report_bound");
  write(dir / "di.yaml", R"(name: di_study
plant:
  type: state_space
  A: [[0, 1], [0, 0]]
  B: [0, 1e6]
  C: [1, 0]
  u_bar: "12.5 um"
controllers:
  - {name: lq, type: lq, design_model: {a1: 0, a2: 0, b_tilde: "1e6 1/s^2"}, omega: "300 Hz", zeta: 0.785}
cases: ["1 um", "5 um"]
duration: "10 ms"
metrics: {settle_band: "30 nm"}
comparison: {bound: true}
montecarlo:
  samples: 8
  seed: 3
  parameters:
    - {path: plant.u_bar, distribution: normal, sigma: "10 %"}
)");
  const std::string study = (dir / "s.h5").string();
  const auto mc = run_pztsim("montecarlo " + (dir / "di.yaml").string() + " -q -o " + study, dir);
  ASSERT_EQ(mc.code, 0) << mc.err;
  const auto json = run_pztsim("report " + study + " --json", dir);
  ASSERT_EQ(json.code, 0) << json.err;
  EXPECT_TRUE(contains(json.out, "\"basis\":\"plant\",\"certified\":true")) << json.out;
  const std::vector<double> t_star = numbers_of(json.out, "t_star"), grid = numbers_of(json.out, "grid"),
                            tolerance = numbers_of(json.out, "tolerance");
  ASSERT_EQ(t_star.size(), 2u) << json.out;
  ASSERT_EQ(grid.size(), 2u);
  ASSERT_EQ(tolerance.size(), 2u);
  const double steps[] = {1e-6, 5e-6};
  for (int i = 0; i < 2; ++i) {
    const double exact = pztsim::test_util::double_integrator_t_star(1e6 * 12.5e-6, steps[i], 30e-9, 10e-3);
    EXPECT_NEAR(t_star[i], exact, tolerance[i] + grid[i]) << "case " << i;
  }

  const auto md = run_pztsim("report " + study + " --no-plots -o " + (dir / "md").string(), dir);
  ASSERT_EQ(md.code, 0) << md.err;
  for (const char* w : {"## The time-optimal bound at the nominal point", "| step_1000nm | 1 µm |", "p50 / T*",
                        "| lq | step_5000nm |"})
    EXPECT_TRUE(contains(md.out, w)) << w << " not in:\n" << md.out;

  // A study whose scenario does not ask: no bound, unless --bound.
  const std::string quiet = (dir / "q.h5").string();
  ASSERT_EQ(run_pztsim("montecarlo " + (dir / "di.yaml").string() + " -q --set comparison.bound=false -o " + quiet, dir)
                .code,
            0);
  const auto none = run_pztsim("report " + quiet + " --json", dir);
  ASSERT_EQ(none.code, 0) << none.err;
  EXPECT_TRUE(contains(none.out, "\"bound\":null")) << none.out;
  const auto asked = run_pztsim("report " + quiet + " --json --bound", dir);
  ASSERT_EQ(asked.code, 0) << asked.err;
  EXPECT_EQ(numbers_of(asked.out, "t_star"), t_star);
}

TEST(CliReport, AFileThatIsNoStudyOrIsDamagedExitsTwoNamingIt) {
  TempDir dir("report");
  const std::string runs = (dir / "runs.h5").string();
  ASSERT_EQ(run_pztsim("run " + example("paper_table1.yaml") + " -q -o " + runs, dir).code, 0);
  const auto r = run_pztsim("report " + runs, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(contains(r.err, runs + ": error: a run file of pztsim run, not a study")) << r.err;

  const fs::path text = dir / "notes.h5";
  write(text, "not an HDF5 file\n");
  const auto t = run_pztsim("report " + text.string(), dir);
  EXPECT_EQ(t.code, 2);
  EXPECT_TRUE(contains(t.err, text.string() + ": error: not a readable HDF5 file")) << t.err;

  const auto missing = run_pztsim("report " + (dir / "none.h5").string(), dir);
  EXPECT_EQ(missing.code, 2);
  EXPECT_TRUE(contains(missing.err, "none.h5: error: cannot open")) << missing.err;

  // A study file whose table was cut: its size halved.
  const fs::path study = dir / "s.h5";
  ASSERT_EQ(run_pztsim("montecarlo " + example("paper_robustness.yaml") + " -n 200 -q -o " + study.string(), dir).code,
            0);
  const std::string bytes = slurp(study);
  write(dir / "cut.h5", bytes.substr(0, bytes.size() / 2));
  const auto cut = run_pztsim("report " + (dir / "cut.h5").string(), dir);
  EXPECT_EQ(cut.code, 2);
  EXPECT_TRUE(contains(cut.err, (dir / "cut.h5").string() + ": error:")) << cut.err;
  // Nothing was written for any of them.
  for (const char* d : {"runs_report", "notes_report", "none_report", "cut_report"})
    EXPECT_FALSE(fs::exists(dir / d)) << d;
}

}  // namespace

}  // namespace test_cli_report
