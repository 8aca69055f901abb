// pztsim run on the shipped examples of the case types beyond a step
// (scenarios/examples/staircase.yaml, raster_scan.yaml): exit 0, the per-segment
// metrics in the file (/runs/<id>/segments, read back by read_hdf5, and
// /segment_summary) and in the printed table, one line per segment and controller.
// Also: a scenario whose controller cannot follow the reference exits 2 at its key.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "cli_test_util.hpp"
#include "output/hdf5_reader.hpp"

namespace pztsim::cli_test {
namespace test_cli_case_types {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

std::size_t count(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (auto p = text.find(part); p != std::string::npos; p = text.find(part, p + 1)) ++n;
  return n;
}

TEST(CliCaseTypes, StaircaseExampleWritesEveryStair) {
  TempDir d;
  const auto r = run_pztsim("run " + example("staircase.yaml") + " -q -o " + (d / "s.h5").string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const auto runs = output::read_hdf5(d / "s.h5");
  ASSERT_EQ(runs.size(), 3u);
  for (const auto& run : runs) {
    SCOPED_TRACE(run.controller);
    EXPECT_EQ(run.case_type, "staircase");
    ASSERT_EQ(run.segments.size(), 5u);
    for (const auto& m : run.segments) {
      EXPECT_EQ(m.kind, "stair");
      EXPECT_TRUE(m.settled);
      EXPECT_TRUE(std::isfinite(m.iae));
    }
  }
  // The table: five stairs for each of the three controllers.
  EXPECT_NE(r.out.find("Per segment"), std::string::npos) << r.out;
  EXPECT_EQ(count(r.out, " stair "), 15u) << r.out;
  // The CSV of the segments: the header and the 15 lines, each with its stair's numbers.
  const std::string csv = slurp(d / "s_segments.csv");
  ASSERT_EQ(count(csv, "\n"), 16u) << csv;
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "case,case_type,controller,status,segment,kind,t_start_ms,t_end_ms,r_from_nm,r_to_nm,settled,"
            "settling_time_ms,overshoot_pct,iae_nm_ms,rms_error_nm,peak_error_nm,gain,phase_deg");
  EXPECT_EQ(count(csv, "stairs,staircase,nsc,ok,"), 5u) << csv;
  EXPECT_NE(csv.find("stairs,staircase,pid_aw,ok,3,stair,12,18,3000,8000,1,"), std::string::npos) << csv;
  // A file of steps has none.
  const auto steps = run_pztsim("run " + example("staircase.yaml") + " -q --set 'cases=[1 um]' -o " +
                                    (d / "p.h5").string(),
                                d);
  ASSERT_EQ(steps.code, 0) << steps.err;
  EXPECT_FALSE(fs::exists(d / "p_segments.csv"));
}

TEST(CliCaseTypes, RasterScanExampleWritesEveryLine) {
  TempDir d;
  const auto r = run_pztsim("run " + example("raster_scan.yaml") + " -q -o " + (d / "r.h5").string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const auto runs = output::read_hdf5(d / "r.h5");
  ASSERT_EQ(runs.size(), 4u);
  for (const auto& run : runs) {
    SCOPED_TRACE(run.controller + " " + run.case_name);
    EXPECT_EQ(run.status, "ok") << run.message;
    EXPECT_EQ(run.case_type, "triangle");
    ASSERT_EQ(run.segments.size(), run.case_name == "scan_10Hz" ? 2u : 8u);
    for (const auto& m : run.segments) {
      EXPECT_TRUE(m.kind == "trace" || m.kind == "retrace");
      EXPECT_GT(m.rms_error, 0);
      EXPECT_GE(m.peak_error, m.rms_error);
    }
  }
  // Two controllers, 1 + 4 lines of a trace and a retrace each.
  EXPECT_EQ(count(r.out, " trace "), 10u) << r.out;
  EXPECT_EQ(count(r.out, " retrace "), 10u) << r.out;
}

TEST(CliCaseTypes, AControllerThatCannotFollowExitsTwoAtTheCase) {
  TempDir d;
  write(d / "t.yaml",
        "name: t\nplant: {type: model35}\ncontrollers:\n  - {name: m, type: mpc}\n"
        "cases:\n  - {name: s, type: sine, amplitude: 1 um, frequency: 1 kHz, cycles: 4}\n");
  const auto r = run_pztsim("run " + (d / "t.yaml").string() + " -o " + (d / "t.h5").string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("t.yaml:6:21: error: cases[0].type = sine (case 's'), but controller 'm' (mpc) follows only "
                       "step references"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(d / "t.h5"));
}

}  // namespace
}  // namespace test_cli_case_types
}  // namespace pztsim::cli_test
