// pztsim montecarlo from the command line: the study file is the same at any thread
// count, --replay K writes sample K as pztsim run does with the row's metrics, and a
// scenario that is no study, or a bad section, exits 2 naming the key.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <string>

#include "output/hdf5_reader.hpp"
#include "output/study_writer.hpp"
#include "tests/cli/cli_test_util.hpp"
#include "tests/study_tables.hpp"

namespace test_cli_montecarlo {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim::cli_test;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(CliMonteCarlo, TheTableIsTheSameWithOneOrTwoThreads) {
  TempDir dir("mc");
  const std::string scen = example("paper_robustness.yaml");
  const auto one = run_pztsim("montecarlo " + scen + " -n 40 --threads 1 -o " + (dir / "t1.h5").string(), dir);
  ASSERT_EQ(one.code, 0) << one.err;
  const auto two =
      run_pztsim("montecarlo " + scen + " -n 40 --threads 2 -o " + (dir / "t2.h5").string(), dir);
  ASSERT_EQ(two.code, 0) << two.err;
  const auto a = pztsim::output::read_study(dir / "t1.h5");
  const auto b = pztsim::output::read_study(dir / "t2.h5");
  EXPECT_TRUE(a.complete);
  EXPECT_EQ(a.samples_done, 40u);
  ASSERT_EQ(a.rows.size(), 120u);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    const auto &x = a.rows[r], &y = b.rows[r];
    EXPECT_TRUE(x.sample == y.sample && x.controller == y.controller && x.status == y.status &&
                same_bits(x.settling_time_s, y.settling_time_s) && same_bits(x.iae, y.iae) &&
                same_bits(x.overshoot, y.overshoot) && x.specs == y.specs && x.parameters == y.parameters)
        << "row " << r;
  }
  // The summary names every controller and both specs.
  for (const char* w : {"nsc ", "lq ", "pid_aw ", "settles_in_4ms", "overshoot_5pct", "Wilson"})
    EXPECT_TRUE(contains(one.out, w)) << w << " not in:\n" << one.out;
  // A study file is not a run file: pztsim run and plot refuse it.
  const auto overwrite = run_pztsim("run " + example("paper_table1.yaml") + " -o " + (dir / "t1.h5").string(), dir);
  EXPECT_EQ(overwrite.code, 2);
  EXPECT_TRUE(contains(overwrite.err, "a study of pztsim montecarlo")) << overwrite.err;
  const auto plot = run_pztsim("plot " + (dir / "t1.h5").string(), dir);
  EXPECT_EQ(plot.code, 2);
  EXPECT_TRUE(contains(plot.err, "--replay K")) << plot.err;
}

// method saltelli: -n N base points give N (k + 2) samples, the file's method reads
// saltelli, the rows follow the design's layout, and N is part of the identity.
TEST(CliMonteCarlo, ASaltelliStudyRunsNTimesKPlusTwoSamplesInItsLayout) {
  TempDir dir("mc");
  const std::string scen = example("paper_robustness.yaml") + " --set montecarlo.method=saltelli";
  const std::string out = (dir / "s.h5").string();
  const auto r = run_pztsim("montecarlo " + scen + " -n 4 --threads 2 -o " + out, dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "20 samples (4 base points x 5) x 3 controllers")) << r.err;
  const auto t = pztsim::output::read_study(dir / "s.h5");
  EXPECT_EQ(t.method, "saltelli");
  EXPECT_EQ(t.samples, 20u);
  EXPECT_EQ(t.samples_done, 20u);
  ASSERT_EQ(t.rows.size(), 60u);
  const std::size_t k = 3;
  const auto row = [&](std::uint64_t sample) -> const std::vector<double>& { return t.rows[3 * sample].parameters; };
  for (std::uint64_t j = 0; j < 4; ++j)
    for (std::size_t m = 0; m < k; ++m)
      for (std::size_t c = 0; c < k; ++c)
        EXPECT_EQ(row(j * 5 + 2 + m)[c], row(j * 5 + (c == m ? 1 : 0))[c]) << j << " " << m << " " << c;
  const auto more = run_pztsim("montecarlo " + scen + " -n 8 --resume -o " + out, dir);
  EXPECT_EQ(more.code, 2);
  EXPECT_TRUE(contains(more.err, "cannot resume: the file holds another study")) << more.err;
  EXPECT_TRUE(contains(more.err, "samples: 4")) << more.err;
}

TEST(CliMonteCarlo, ReplayWritesTheSampleAsARunFileWithTheRowsMetrics) {
  TempDir dir("mc");
  const std::string scen = example("paper_robustness.yaml");
  ASSERT_EQ(run_pztsim("montecarlo " + scen + " -n 12 -q -o " + (dir / "s.h5").string(), dir).code, 0);
  const auto table = pztsim::output::read_study(dir / "s.h5");
  const auto rep = run_pztsim("montecarlo " + scen + " -n 12 --replay 7 -o " + (dir / "k.h5").string(), dir);
  ASSERT_EQ(rep.code, 0) << rep.err;
  EXPECT_TRUE(contains(rep.out, "plant.a1 = ")) << rep.out;
  const auto runs = pztsim::output::read_hdf5(dir / "k.h5");
  ASSERT_EQ(runs.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    const auto& row = table.rows[7 * 3 + c];
    ASSERT_EQ(row.sample, 7u);
    EXPECT_EQ(runs[c].controller, table.layout.controllers[c]);
    EXPECT_TRUE(same_bits(runs[c].metrics.iae, row.iae)) << runs[c].controller;
    EXPECT_TRUE(same_bits(runs[c].metrics.overshoot, row.overshoot)) << runs[c].controller;
    EXPECT_EQ(std::isnan(runs[c].metrics.settling_time_s), std::isnan(row.settling_time_s));
    EXPECT_FALSE(runs[c].trace.t.empty());
  }
}

TEST(CliMonteCarlo, NoStudyOrABadSectionExitsTwoNamingTheKey) {
  TempDir dir("mc");
  const auto none = run_pztsim("montecarlo " + example("paper_table1.yaml") + " -o " + (dir / "x.h5").string(), dir);
  EXPECT_EQ(none.code, 2);
  EXPECT_TRUE(contains(none.err, "is no study: it has no montecarlo.parameters")) << none.err;
  const auto bad = run_pztsim("montecarlo " + example("paper_robustness.yaml") +
                                  " --set 'montecarlo.parameters[0].sigma=-3 %' -o " + (dir / "x.h5").string(),
                              dir);
  EXPECT_EQ(bad.code, 2);
  EXPECT_TRUE(contains(bad.err, "montecarlo.parameters[0].sigma = \"-3 %\" violates sigma >= 0")) << bad.err;
  const auto grid_n = run_pztsim("montecarlo " + example("paper_robustness.yaml") +
                                     " --set montecarlo.method=grid -o " + (dir / "x.h5").string(),
                                 dir);
  EXPECT_EQ(grid_n.code, 2);
  EXPECT_TRUE(contains(grid_n.err, "montecarlo.samples")) << grid_n.err;
  EXPECT_TRUE(dir.names().size() <= 1) << "nothing but stderr.txt is written";
}

// A random study of N samples continues to a larger N with --resume from its finished
// file (no journal is left once a study completes): samples 0 ... N-1 are kept and the
// table equals a study of the larger N run at once.
TEST(CliMonteCarlo, ResumeExtendsAFinishedStudyToMoreSamples) {
  TempDir dir("mc");
  const std::string scen = example("paper_robustness.yaml");
  const std::string o = " -q -o " + (dir / "s.h5").string();
  ASSERT_EQ(run_pztsim("montecarlo " + scen + " -n 20" + o, dir).code, 0);
  EXPECT_FALSE(fs::exists(dir / "s.h5.journal"));
  const auto more = run_pztsim("montecarlo " + scen + " -n 30 --resume -o " + (dir / "s.h5").string(), dir);
  ASSERT_EQ(more.code, 0) << more.err;
  EXPECT_TRUE(contains(more.err, "(no journal): samples 0 ... 19 recovered")) << more.err;
  ASSERT_EQ(run_pztsim("montecarlo " + scen + " -n 30 -q -o " + (dir / "once.h5").string(), dir).code, 0);
  auto a = pztsim::output::read_study(dir / "s.h5");
  EXPECT_EQ(pztsim::test_util::table_difference(a, pztsim::output::read_study(dir / "once.h5")), "");
  EXPECT_EQ(a.samples_done, 30u);
}

// --resume continues only the study that wrote the journal or the file, says what
// differs, and writes nothing; with nothing to resume it says so.
TEST(CliMonteCarlo, ResumeRefusesAnotherStudyAndNothingToResume) {
  TempDir dir("mc");
  const std::string scen = example("paper_robustness.yaml");
  const std::string out = (dir / "s.h5").string();
  const auto none = run_pztsim("montecarlo " + scen + " -n 10 --resume -o " + out, dir);
  EXPECT_EQ(none.code, 2);
  EXPECT_TRUE(contains(none.err, "nothing to resume: neither " + out + ".journal nor a study file")) << none.err;
  ASSERT_EQ(run_pztsim("montecarlo " + scen + " -n 10 -q -o " + out, dir).code, 0);
  const auto before = slurp(dir / "s.h5");
  const auto seed = run_pztsim("montecarlo " + scen + " -n 20 --seed 99 --resume -o " + out, dir);
  EXPECT_EQ(seed.code, 2);
  EXPECT_TRUE(contains(seed.err, "cannot resume: the file holds another study (line ")) << seed.err;
  EXPECT_TRUE(contains(seed.err, "seed: 99")) << seed.err;
  const auto fewer = run_pztsim("montecarlo " + scen + " -n 5 --resume -o " + out, dir);
  EXPECT_EQ(fewer.code, 2);
  EXPECT_TRUE(contains(fewer.err, "the file holds 10 samples, more than the study's 5; resume with -n 10 or more"))
      << fewer.err;
  const auto lhs = run_pztsim("montecarlo " + scen + " -n 10 --set montecarlo.method=lhs --resume -o " + out, dir);
  EXPECT_EQ(lhs.code, 2);
  EXPECT_TRUE(contains(lhs.err, "method: lhs")) << lhs.err;
  const auto both = run_pztsim("montecarlo " + scen + " -n 10 --resume --replay 3 -o " + out, dir);
  EXPECT_EQ(both.code, 2);
  EXPECT_TRUE(contains(both.err, "excludes")) << both.err;
  EXPECT_EQ(slurp(dir / "s.h5"), before);
  EXPECT_EQ(dir.names(), (std::vector<std::string>{"s.h5", "stderr.txt"}));
}

// montecarlo.stop.width: a study of 4096 samples whose every spec's interval is
// narrower than 0.1 by 1024 samples stops there, at one thread as at two, and its
// table is that of a 1024-sample study without the rule.
TEST(CliMonteCarlo, TheStopRuleEndsTheStudyAtTheFirstCheckpointWhereItHolds) {
  TempDir dir("mc");
  write_file(dir / "s.yaml",
             "name: stop\n"
             "plant: {type: model35, u_bar: 12.5 um}\n"
             "controllers:\n"
             "  - {name: nsc, type: nsc, omega: 300 Hz, zeta: 0.785}\n"
             "cases: [5 um]\n"
             "duration: 6 ms\n"
             "output: {grid: 20 us}\n"
             "solver: {rtol: 1e-8, atol_scale: 1e-8}\n"
             "montecarlo:\n"
             "  samples: 4096\n"
             "  method: sobol\n"
             "  parameters: [{path: plant.a1, distribution: normal, sigma: 3 %}]\n"
             "  specs: [{name: fast, metric: settling_time_s, max: 4 ms}]\n"
             "  stop: {width: 0.1}\n");
  const std::string s = (dir / "s.yaml").string();
  const auto one = run_pztsim("montecarlo " + s + " --threads 1 -o " + (dir / "one.h5").string(), dir);
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_TRUE(contains(one.err, "stopped early at 1024 of 4096 samples: every spec's 95 % Wilson interval")) << one.err;
  const auto two = run_pztsim("montecarlo " + s + " --threads 2 -q -o " + (dir / "two.h5").string(), dir);
  ASSERT_EQ(two.code, 0) << two.err;
  const auto plain =
      run_pztsim("montecarlo " + s + " -n 1024 --set montecarlo.stop.width=0 -q -o " + (dir / "n.h5").string(), dir);
  ASSERT_EQ(plain.code, 0) << plain.err;
  const auto a = pztsim::output::read_study(dir / "one.h5");
  EXPECT_TRUE(a.complete);
  EXPECT_TRUE(a.stopped_early);
  EXPECT_EQ(a.samples_done, 1024u);
  EXPECT_EQ(a.samples, 4096u);
  EXPECT_EQ(pztsim::test_util::table_difference(a, pztsim::output::read_study(dir / "two.h5")), "");
  auto b = pztsim::output::read_study(dir / "n.h5");
  EXPECT_FALSE(b.stopped_early);
  b.samples = a.samples;
  b.stopped_early = true;
  EXPECT_EQ(pztsim::test_util::table_difference(a, b), "");
  // Below 1024 samples the rule cannot act, and the command says so.
  const auto few = run_pztsim("montecarlo " + s + " -n 8 -o " + (dir / "few.h5").string(), dir);
  EXPECT_EQ(few.code, 0) << few.err;
  EXPECT_TRUE(contains(few.err, "montecarlo.stop.width = 0.1 has no effect in a study of 8 samples")) << few.err;
}

// mpirun -np 2: rank 0 serves chunks, runs samples too and writes; the table is the
// one a threaded study writes, for every method. An error on rank 0 before the study
// (nothing to resume) releases the other rank: the job exits 2 and does not hang.
TEST(CliMonteCarlo, MpirunWithTwoRanksWritesTheThreadedTableForEveryMethod) {
#ifndef PZTSIM_MPIEXEC
  GTEST_SKIP() << "pztsim is built without MPI, or with a sanitizer";
#else
  TempDir dir("mc");
  const std::string mpirun = std::string("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ") +
                             PZTSIM_MPIEXEC + " --oversubscribe -np 2 " + PZTSIM_BINARY + " ";
  write_file(dir / "grid.yaml",
             "name: grid\n"
             "plant: {type: model35, u_bar: 12.5 um}\n"
             "controllers:\n"
             "  - {name: nsc, type: nsc, omega: 300 Hz, zeta: 0.785}\n"
             "  - {name: lq, type: lq, omega: 300 Hz, zeta: 0.785}\n"
             "cases: [5 um, 2 um]\n"
             "duration: 6 ms\n"
             "output: {grid: 20 us}\n"
             "solver: {type: odeint, rtol: 1e-8}\n"
             "montecarlo:\n"
             "  method: grid\n"
             "  parameters:\n"
             "    - {path: plant.a1, levels: [-6 %, -3 %, 0 %, 3 %, 6 %]}\n"
             "    - {path: plant.b_tilde, levels: [-4 %, 0 %, 4 %, 8 %, 12 %, 16 %]}\n");
  const std::string robust = example("paper_robustness.yaml");
  for (const std::string method : {"random", "lhs", "sobol", "grid"}) {
    SCOPED_TRACE(method);
    const std::string scen = method == "grid" ? (dir / "grid.yaml").string()
                                              : robust + " -n 150 --set montecarlo.method=" + method;
    const auto t = run_pztsim("montecarlo " + scen + " --threads 2 -q -o " + (dir / "t.h5").string(), dir);
    ASSERT_EQ(t.code, 0) << t.err;
    const auto m = shell(mpirun + "montecarlo " + scen + " -o " + (dir / "m.h5").string(), dir / "stderr.txt");
    ASSERT_EQ(m.code, 0) << m.err;
    EXPECT_TRUE(contains(m.err, "2 MPI ranks (MPI_Init took")) << m.err;
    EXPECT_TRUE(contains(m.err, "s from the end of MPI_Init to the file's close")) << m.err;
    EXPECT_EQ(m.out, t.out);  // the summary, printed once, by rank 0
    EXPECT_EQ(pztsim::test_util::table_difference(pztsim::output::read_study(dir / "t.h5"),
                                                  pztsim::output::read_study(dir / "m.h5")),
              "");
  }
  const auto none = shell(mpirun + "montecarlo " + robust + " -n 10 --resume -o " + (dir / "none.h5").string(),
                          dir / "stderr.txt");
  EXPECT_EQ(none.code, 2) << none.err;
  EXPECT_TRUE(contains(none.err, "nothing to resume")) << none.err;
  EXPECT_FALSE(fs::exists(dir / "none.h5"));
#endif
}

// montecarlo.traces: the first K samples and the K worst per controller (by settling
// time, a run that did not settle or failed worst) are replayed at the end into
// FILE_traces.h5, a file of pztsim run; each run's metrics are its row's.
TEST(CliMonteCarlo, TracesKeepTheFirstAndTheWorstSamplesAsRunsWithTheRowsMetrics) {
  TempDir dir("mc");
  const std::string scen = example("paper_robustness.yaml");
  const auto r = run_pztsim("montecarlo " + scen +
                                " -n 24 --set montecarlo.traces.first=2 --set montecarlo.traces.worst=1 -o " +
                                (dir / "s.h5").string(),
                            dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "s_traces.h5: the traces of")) << r.err;
  const auto table = pztsim::output::read_study(dir / "s.h5");
  std::set<std::uint64_t> want = {0, 1};
  for (std::uint32_t c = 0; c < 3; ++c) {
    double worst = -1;
    std::uint64_t at = 0;
    for (const auto& row : table.rows) {
      if (row.controller != c) continue;
      const double k = row.status == pztsim::output::StudyStatus::ok && row.settled ? row.settling_time_s : 1e300;
      if (k > worst) {
        worst = k;
        at = row.sample;
      }
    }
    want.insert(at);
  }
  const auto runs = pztsim::output::read_hdf5(dir / "s_traces.h5");
  ASSERT_EQ(runs.size(), 3 * want.size());
  std::set<std::uint64_t> got;
  for (const auto& run : runs) {
    ASSERT_EQ(run.id.rfind("sample", 0), 0u) << run.id;
    const std::uint64_t k = std::stoull(run.id.substr(6));
    got.insert(k);
    EXPECT_TRUE(contains(run.case_name, " sample " + std::to_string(k))) << run.case_name;
    EXPECT_FALSE(run.trace.t.empty());
    bool found = false;
    for (const auto& row : table.rows)
      if (row.sample == k && table.layout.controllers[row.controller] == run.controller) {
        found = true;
        EXPECT_TRUE(same_bits(run.metrics.iae, row.iae)) << run.id;
      }
    EXPECT_TRUE(found) << run.id;
  }
  EXPECT_EQ(got, want);
}

}  // namespace

}  // namespace test_cli_montecarlo
