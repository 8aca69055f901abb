// Tests of the comparison table: improvement, not settled, failed, CSV.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "output/comparison.hpp"

namespace pztsim::output {
namespace {

namespace fs = std::filesystem;

RunRecord run(const std::string& controller, const std::string& case_name, double step, double ts,
              int switches = 0) {
  RunRecord r;
  r.id = controller + "__" + case_name;
  r.controller = controller;
  r.controller_type = controller;
  r.case_name = case_name;
  r.step_m = step;
  r.metrics.settled = !std::isnan(ts);
  r.metrics.settling_time_s = ts;
  r.metrics.overshoot = 0.0123;
  r.metrics.iae = 2.5e-10;  // 250 nm·ms
  r.metrics.switches = switches;
  return r;
}

RunRecord failed(const std::string& controller, const std::string& case_name, double step) {
  RunRecord r = run(controller, case_name, step, NaN);
  r.status = "failed";
  r.message = "CVode failed, \"badly\"";
  return r;
}

std::vector<RunRecord> table1_runs() {
  // The paper's Table 1 numbers for three steps, plus the odd cases.
  return {
      run("pid", "step_500nm", 500e-9, 2.683e-3),
      run("nsc", "step_500nm", 500e-9, 2.233e-3, 2),
      run("pid", "step_5um", 5e-6, 3.71e-3),
      run("nsc", "step_5um", 5e-6, 3.08e-3, 3),
      run("pid", "step_10um", 10e-6, NaN),           // baseline not settled
      run("nsc", "step_10um", 10e-6, 3.49e-3, 3),
      run("pid", "step_50nm", 50e-9, 0.572e-3),
      run("nsc", "step_50nm", 50e-9, NaN),           // controller not settled
      failed("nsc", "step_8um", 8e-6),
      run("pid", "step_8um", 8e-6, 5.05e-3),
  };
}

const std::vector<std::string> kCases = {"step_50nm", "step_500nm", "step_5um", "step_8um", "step_10um"};

TEST(Comparison, ImprovementFollowsTable1) {
  const auto t = make_comparison(table1_runs(), {"pid", "nsc"}, kCases, "pid");
  ASSERT_EQ(t.rows.size(), kCases.size());
  for (std::size_t i = 0; i < kCases.size(); ++i) EXPECT_EQ(t.rows[i].case_name, kCases[i]);
  const auto& r500 = t.rows[1];
  EXPECT_DOUBLE_EQ(r500.step_m, 500e-9);
  ASSERT_EQ(r500.cells.size(), 2u);
  EXPECT_FALSE(r500.cells[0].improvement_pct.has_value());  // the baseline itself
  ASSERT_TRUE(r500.cells[1].improvement_pct.has_value());
  EXPECT_NEAR(*r500.cells[1].improvement_pct, 100 * (2.683 - 2.233) / 2.683, 1e-12);  // 16.8 %
  EXPECT_NEAR(*t.rows[2].cells[1].improvement_pct, 100 * (3.71 - 3.08) / 3.71, 1e-12);
  EXPECT_FALSE(t.rows[0].cells[1].improvement_pct.has_value());  // nsc not settled
  EXPECT_FALSE(t.rows[4].cells[1].improvement_pct.has_value());  // pid not settled
  EXPECT_EQ(t.rows[3].cells[0].status, ComparisonCell::Status::ok);
  EXPECT_EQ(t.rows[3].cells[1].status, ComparisonCell::Status::failed);
  EXPECT_FALSE(t.rows[3].cells[1].improvement_pct.has_value());
  EXPECT_EQ(t.rows[3].cells[1].message, "CVode failed, \"badly\"");
}

TEST(Comparison, MissingRunsAndDuplicates) {
  const auto t = make_comparison(table1_runs(), {"pid", "nsc", "lq"}, {"step_500nm", "step_1um"}, "pid");
  EXPECT_EQ(t.rows[0].cells[2].status, ComparisonCell::Status::missing);
  EXPECT_EQ(t.rows[1].cells[0].status, ComparisonCell::Status::missing);
  EXPECT_TRUE(std::isnan(t.rows[1].step_m));
  auto runs = table1_runs();
  runs.push_back(run("pid", "step_500nm", 500e-9, 1e-3));
  EXPECT_THROW(make_comparison(runs, {"pid"}, {"step_500nm"}, "pid"), OutputError);
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(Comparison, FormatsImprovementNotSettledAndFailed) {
  const auto t = make_comparison(table1_runs(), {"pid", "nsc"}, kCases, "pid");
  const std::string text = format_table(t);
  const auto ls = lines(text);
  ASSERT_GE(ls.size(), 3 + kCases.size());
  // Header: controller names, then the columns with units (IAE fits for two).
  EXPECT_NE(ls[0].find("pid (baseline)"), std::string::npos) << text;
  EXPECT_NE(ls[0].find("nsc"), std::string::npos) << text;
  EXPECT_EQ(ls[1],
            "case       step[nm]   ts[ms] OS[%] IAE[nm\u00B7ms] sw   ts[ms] OS[%] IAE[nm\u00B7ms] sw \u0394[%]")
      << text;
  // 500 nm: both settled, 16.8 % better.
  EXPECT_EQ(ls[4], "step_500nm      500    2.683   1.2      250.0  0    2.233   1.2      250.0  2 16.8") << text;
  // 50 nm: nsc not settled → "—" for its time and the improvement.
  EXPECT_EQ(ls[3], "step_50nm        50    0.572   1.2      250.0  0        \u2014   1.2      250.0  0    \u2014")
      << text;
  // 8 µm: nsc failed.
  EXPECT_EQ(ls[6], "step_8um       8000    5.050   1.2      250.0  0   failed                        \u2014")
      << text;
  // 10 µm: the baseline has not settled → no improvement.
  EXPECT_EQ(ls[7], "step_10um     10000        \u2014   1.2      250.0  0    3.490   1.2      250.0  3    \u2014")
      << text;
  EXPECT_NE(text.find("100\u00B7(ts_pid \u2212 ts)/ts_pid"), std::string::npos) << text;
  for (const auto& l : ls) EXPECT_LE(display_width(l), 120u) << l;
}

TEST(Comparison, FourControllersFitIn120Columns) {
  auto runs = table1_runs();
  for (const char* c : {"lq", "pid_tuned"})
    for (const auto& cs : kCases) runs.push_back(run(c, cs, 1e-6, 1.5e-3, 0));
  const auto t = make_comparison(runs, {"pid", "pid_tuned", "lq", "nsc"}, kCases, "pid");
  const std::string text = format_table(t);
  for (const auto& l : lines(text)) EXPECT_LE(display_width(l), 120u) << l << "\n" << text;
  EXPECT_EQ(text.find("IAE[nm"), std::string::npos) << text;  // left out to fit
  EXPECT_NE(text.find("IAE is left out"), std::string::npos) << text;
  // A wide terminal gets the IAE back.
  const std::string wide = format_table(t, 200);
  EXPECT_NE(wide.find("IAE[nm\u00B7ms]"), std::string::npos) << wide;
  std::cout << text;
}

TEST(Comparison, LongControllerNamesWidenOrAreCut) {
  std::vector<RunRecord> runs;
  const std::vector<std::string> ctrls = {"pid_paper", "pid_min_settling", "lq_unsaturated", "nsc_two_levels"};
  for (const auto& c : ctrls)
    for (const auto& cs : kCases) runs.push_back(run(c, cs, 1e-6, 1.5e-3, 1));
  const auto t2 = make_comparison(runs, {"pid_paper", "nsc_two_levels"}, kCases, "pid_paper");
  const std::string two = format_table(t2);
  EXPECT_NE(two.find("pid_paper (baseline)"), std::string::npos) << two;  // widened, whole
  EXPECT_NE(two.find("nsc_two_levels"), std::string::npos) << two;
  const auto t4 = make_comparison(runs, ctrls, kCases, "pid_paper");
  const std::string four = format_table(t4);
  for (const auto& l : lines(four)) EXPECT_LE(display_width(l), 120u) << l << "\n" << four;
  EXPECT_NE(four.find("pid_min_settling"), std::string::npos) << four;
  // Columns line up: every data line has the same width as the header line.
  const auto ls = lines(four);
  for (std::size_t i = 3; i < 3 + kCases.size(); ++i) EXPECT_EQ(display_width(ls[i]), display_width(ls[1])) << four;
  std::cout << four;
}

TEST(Comparison, DisplayWidthCountsCodePoints) {
  EXPECT_EQ(display_width("abc"), 3u);
  EXPECT_EQ(display_width("\u2014"), 1u);
  EXPECT_EQ(display_width("IAE[nm\u00B7ms]"), 10u);
  EXPECT_EQ(display_width("\u0394[%]"), 4u);
}

class CsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pztsim_test_csv_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CsvTest, WritesOneLinePerCaseAndController) {
  const auto t = make_comparison(table1_runs(), {"pid", "nsc"}, {"step_500nm", "step_50nm", "step_8um", "step_1um"},
                                 "pid");
  const fs::path file = dir_ / "table.csv";
  write_csv(t, file);
  EXPECT_FALSE(fs::exists(dir_ / "table.csv.partial"));
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto ls = lines(text);
  ASSERT_EQ(ls.size(), 1 + 4 * 2u) << text;
  EXPECT_EQ(ls[0],
            "case,step_nm,controller,status,settled,settling_time_ms,overshoot_pct,iae_nm_ms,switches,"
            "improvement_pct,message");
  EXPECT_EQ(ls[1], "step_500nm,500,pid,ok,1,2.683,1.23,250,0,,");
  EXPECT_EQ(ls[2], "step_500nm,500,nsc,ok,1,2.233,1.23,250,2,16.77226985,");
  EXPECT_EQ(ls[4], "step_50nm,50,nsc,ok,0,,1.23,250,0,,");  // not settled: empty time
  EXPECT_EQ(ls[6], "step_8um,8000,nsc,failed,,,,,,,\"CVode failed, \"\"badly\"\"\"");
  EXPECT_EQ(ls[7], "step_1um,,pid,missing,,,,,,,");
}

TEST_F(CsvTest, UnwritablePathThrowsAndLeavesNothing) {
  const auto t = make_comparison(table1_runs(), {"pid"}, {"step_500nm"}, "pid");
  const fs::path file = dir_ / "no_such_dir" / "t.csv";
  try {
    write_csv(t, file);
    FAIL() << "no error";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(file));
  // An existing file is replaced as a whole.
  const fs::path ok = dir_ / "t.csv";
  std::ofstream(ok) << "old";
  write_csv(t, ok);
  std::ifstream in(ok);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first.rfind("case,", 0), 0u);
}

}  // namespace
}  // namespace pztsim::output
