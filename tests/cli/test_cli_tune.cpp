// pztsim tune from the command line: the anti-windup PID of Table 1 tuned under the
// paper's rule (no saturation) from the type's default box, checked by running the
// tuned file with pztsim run (not with the tuner's own numbers); bad tune sections
// exit 2 at the key and write nothing.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "output/hdf5_reader.hpp"
#include "tests/cli/cli_test_util.hpp"

namespace test_cli_tune {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

using namespace pztsim::cli_test;

namespace {

TEST(CliTune, ThePidAwOfTable1WithoutSaturationSettlesNoSlowerThanTheFilesGains) {
  TempDir dir("tune");
  const std::string tuned = (dir / "tuned.yaml").string();
#ifdef PZTSIM_INSTRUMENTED
  const std::string budget = " --set tune.search.evaluations=600 --set tune.search.local_evaluations=150";
#else
  const std::string budget;  // the defaults: 6000 + 1500 evaluations
#endif
  const auto t =
      run_pztsim("tune " + example("paper_table1.yaml") +
                     " --controller pid_aw --set tune.constraints.no_saturation=true -q -o " + tuned + budget,
                 dir);
  ASSERT_EQ(t.code, 0) << t.err << t.out;
  EXPECT_TRUE(contains(t.out, "objective: total settling time")) << t.out;
  EXPECT_TRUE(contains(slurp(tuned), "# Tuned as the paper says of its PID")) << "the file's comments stay";
  // The tuned file, run as any scenario: every pid_aw run settles, its command stays
  // within u_bar before the clip, and the total is no worse than the file's 33.2 ms.
  ASSERT_LE(run_pztsim("run " + tuned + " -q -o " + (dir / "r.h5").string(), dir).code, 1);
  double total = 0;
  int runs = 0;
  for (const auto& r : pztsim::output::read_hdf5(dir / "r.h5")) {
    if (r.controller != "pid_aw") continue;
    ++runs;
    ASSERT_EQ(r.status, "ok") << r.id;
    ASSERT_TRUE(r.metrics.settled) << r.id;
    EXPECT_LE(r.metrics.peak_abs_command, 12.5e-6) << r.id;
    EXPECT_EQ(r.metrics.saturated_command_s, 0.0) << r.id;
    total += r.metrics.settling_time_s;
  }
  EXPECT_EQ(runs, 8);
#ifndef PZTSIM_INSTRUMENTED
  EXPECT_LE(total, 33.2e-3) << "total settling time " << total * 1e3 << " ms";
#endif
}

TEST(CliTune, BadTuneSectionsExitTwoAtTheKeyAndWriteNothing) {
  TempDir dir("tune");
  const std::string base = slurp(example("paper_table1.yaml"));
  // The section appended starts on line L + 1 of the file.
  const auto L = static_cast<int>(std::count(base.begin(), base.end(), '\n'));
  const auto at = [&](int line, int col) { return "t.yaml:" + std::to_string(L + line) + ":" + std::to_string(col); };
  const auto try_section = [&](const std::string& section) {
    write(dir / "t.yaml", base + section);
    return run_pztsim("tune " + (dir / "t.yaml").string() + " -o " + (dir / "out.yaml").string(), dir);
  };
  const auto unknown = try_section("tune:\n  controller: pid_aw\n  parameters:\n    - {key: kq, low: 1, high: 2}\n");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_TRUE(contains(unknown.err, at(4, 13) + ": error: tune.parameters[0].key = kq")) << unknown.err;
  const auto order = try_section("tune:\n  controller: pid_aw\n  parameters:\n    - {key: kp, low: 2, high: 1}\n");
  EXPECT_EQ(order.code, 2);
  EXPECT_TRUE(contains(order.err, at(4, 22) + ": error: tune.parameters[0].low = \"2\" violates low < high"))
      << order.err;
  const auto objective = try_section("tune:\n  controller: pid_aw\n  objective: fastest\n");
  EXPECT_EQ(objective.code, 2);
  EXPECT_TRUE(contains(objective.err, at(3, 14) + ": error: tune.objective = fastest")) << objective.err;
  const auto constraint = try_section("tune:\n  controller: pid_aw\n  constraints:\n    no_overshoot: true\n");
  EXPECT_EQ(constraint.code, 2);
  EXPECT_TRUE(contains(constraint.err, at(4, 5) + ": error: unknown key 'no_overshoot' in tune.constraints"))
      << constraint.err;
  const auto nobody = try_section("");
  EXPECT_EQ(nobody.code, 2);
  EXPECT_TRUE(contains(nobody.err, "no controller to tune: give --controller NAME")) << nobody.err;
  EXPECT_FALSE(fs::exists(dir / "out.yaml"));
}

}  // namespace

}  // namespace test_cli_tune
