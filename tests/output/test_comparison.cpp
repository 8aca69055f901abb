// Tests of the comparison table: improvement, not settled, failed, CSV.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "output/comparison.hpp"

namespace pztsim::output {
namespace test_comparison {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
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
  r.failure = "solver_error";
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

/// The text with its wrapped lines joined again (a line break and the indent of
/// the continuation lines become one space).
std::string unwrapped(std::string s) {
  for (std::size_t i; (i = s.find("\n  ")) != std::string::npos;) {
    std::size_t j = i + 1;
    while (j < s.size() && s[j] == ' ') ++j;
    s.replace(i, j - i, " ");
  }
  return s;
}

TEST(Comparison, FormatsImprovementNotSettledAndFailed) {
  const auto t = make_comparison(table1_runs(), {"pid", "nsc"}, kCases, "pid");
  const std::string text = format_table(t);
  const auto ls = lines(text);
  ASSERT_GE(ls.size(), 3 + kCases.size());
  // Header: controller names, then the columns with units (IAE fits for two).
  // The nsc ts column has one more place for the marker of its note (the failed
  // run), and its Δ column is as wide as "b.n.s.".
  EXPECT_NE(ls[0].find("pid (baseline)"), std::string::npos) << text;
  EXPECT_NE(ls[0].find("nsc"), std::string::npos) << text;
  EXPECT_EQ(ls[1],
            "case       step[nm]   ts[ms] OS[%] IAE[nm\u00B7ms] sw   ts[ms]  OS[%] IAE[nm\u00B7ms] sw   \u0394[%]")
      << text;
  // 500 nm: both settled, 16.8 % better.
  EXPECT_EQ(ls[4], "step_500nm      500    2.683   1.2      250.0  0    2.233    1.2      250.0  2   16.8") << text;
  // 50 nm: nsc not settled → "—" for its time and the improvement.
  EXPECT_EQ(ls[3], "step_50nm        50    0.572   1.2      250.0  0        \u2014    1.2      250.0  0      \u2014")
      << text;
  // 8 µm: nsc failed, with the marker of note 1.
  // (26 spaces: the empty OS, IAE and sw cells, their separators, and Δ's padding)
  EXPECT_EQ(ls[6], "step_8um       8000    5.050   1.2      250.0  0   failed\u00B9" + std::string(26, ' ') + "\u2014")
      << text;
  // 10 µm: the baseline has not settled and nsc has: said, beside nsc's own time.
  EXPECT_EQ(ls[7], "step_10um     10000        \u2014   1.2      250.0  0    3.490    1.2      250.0  3 b.n.s.")
      << text;
  EXPECT_NE(text.find("100\u00B7(ts_pid \u2212 ts)/ts_pid"), std::string::npos) << text;
  EXPECT_NE(unwrapped(text).find("b.n.s. where pid has not settled and this controller has (its ts is beside it)"),
            std::string::npos)
      << text;
  // The note of the failed run: reason code and message, under the legend.
  EXPECT_EQ(ls[ls.size() - 2], "notes:") << text;
  EXPECT_EQ(ls.back(), "  \u00B9 nsc on step_8um: failed (solver_error): CVode failed, \"badly\"") << text;
  for (const auto& l : ls) EXPECT_LE(display_width(l), 120u) << l;
}

TEST(Comparison, BaselineNotSettledIsKeptApartFromOtherUndefinedDeltas) {
  const auto t = make_comparison(table1_runs(), {"pid", "nsc"}, kCases, "pid");
  // step_10um: pid (baseline) ran and did not settle, nsc settled.
  const auto& r10 = t.rows[4];
  ASSERT_TRUE(r10.baseline_settled.has_value());
  EXPECT_FALSE(*r10.baseline_settled);
  EXPECT_TRUE(r10.cells[1].baseline_not_settled);
  EXPECT_FALSE(r10.cells[1].improvement_pct.has_value());
  EXPECT_DOUBLE_EQ(r10.cells[1].settling_time_s, 3.49e-3);
  EXPECT_FALSE(r10.cells[0].baseline_not_settled);  // the baseline itself
  // step_50nm: the baseline settled, nsc did not: an ordinary "—".
  EXPECT_TRUE(*t.rows[0].baseline_settled);
  EXPECT_FALSE(t.rows[0].cells[1].baseline_not_settled);
  // step_8um: nsc failed: not "baseline not settled" either.
  EXPECT_FALSE(t.rows[3].cells[1].baseline_not_settled);
  // A failed or missing baseline leaves baseline_settled empty.
  auto runs = table1_runs();
  runs.push_back(failed("pid", "step_3um", 3e-6));
  runs.push_back(run("nsc", "step_3um", 3e-6, 2.9e-3));
  const auto t2 = make_comparison(runs, {"pid", "nsc"}, {"step_3um", "step_1um"}, "pid");
  EXPECT_FALSE(t2.rows[0].baseline_settled.has_value());
  EXPECT_FALSE(t2.rows[0].cells[1].baseline_not_settled);
  EXPECT_FALSE(t2.rows[1].baseline_settled.has_value());
  // Without a case where the baseline did not settle, the legend does not explain b.n.s.
  const auto t3 = make_comparison(table1_runs(), {"pid", "nsc"}, {"step_500nm"}, "pid");
  EXPECT_EQ(format_table(t3).find("b.n.s."), std::string::npos) << format_table(t3);
}

/// Two cases on which the runs fail, end on a limit or warn.
std::vector<RunRecord> limit_runs() {
  RunRecord pid5 = run("pid", "step_5um", 5e-6, NaN);
  pid5.end_limit = "command clip";
  pid5.metrics.saturated_command_s = 4.2e-3;
  pid5.metrics.saturated_time_s = 4.2e-3;
  RunRecord nsc5 = run("nsc", "step_5um", 5e-6, 3.1e-3);
  RunRecord pid10 = run("pid", "step_10um", 10e-6, 6.25e-3);
  pid10.end_limit = "amplifier v_max";
  pid10.metrics.saturated_amp_range_s = 1.5e-3;
  pid10.metrics.saturated_amp_slew_s = 0.25e-3;
  pid10.metrics.saturated_time_s = 2.5e-3;
  pid10.warnings = {"the amplifier ends at v_max = 150 V"};
  RunRecord nsc10 = run("nsc", "step_10um", 10e-6, NaN);
  nsc10.status = "failed";
  nsc10.failure = "too_many_steps";
  nsc10.message = "more than 10 internal steps in one output interval";
  nsc10.warnings = {"the step of 12.5 nm is smaller than the settling band of 30 nm: it counts as settled from the start",
                    "chatter latched at t = 1 ms"};
  return {pid5, nsc5, pid10, nsc10};
}

TEST(Comparison, FailuresLimitsAndWarningsAreNumberedNotes) {
  const auto t = make_comparison(limit_runs(), {"pid", "nsc"}, {"step_5um", "step_10um"}, "pid");
  EXPECT_EQ(t.rows[0].cells[0].end_limit, "command clip");
  EXPECT_DOUBLE_EQ(t.rows[0].cells[0].end_limit_time_s(), 4.2e-3);
  EXPECT_DOUBLE_EQ(t.rows[1].cells[0].end_limit_time_s(), 1.5e-3);  // v_max: the range time
  EXPECT_EQ(t.rows[1].cells[1].failure, "too_many_steps");
  ASSERT_EQ(t.rows[1].cells[1].warnings.size(), 2u);

  const std::string text = format_table(t);
  const auto ls = lines(text);
  // Notes in reading order: row by row, controller by controller.
  EXPECT_NE(ls[3].find("\u2014\u00B9"), std::string::npos) << text;       // pid, 5 µm, not settled, on the clip
  EXPECT_NE(ls[4].find("6.250\u00B2"), std::string::npos) << text;        // pid, 10 µm, settled, on v_max
  EXPECT_NE(ls[4].find("failed\u00B3"), std::string::npos) << text;       // nsc, 10 µm
  EXPECT_EQ(ls[3].find("3.100\u00B9"), std::string::npos) << text;        // nsc, 5 µm: nothing to say
  const auto notes = std::find(ls.begin(), ls.end(), "notes:");
  ASSERT_NE(notes, ls.end()) << text;
  const std::vector<std::string> got(notes + 1, ls.end());
  // Wrapped at the table's width (at least 60 columns), continuation lines indented.
  // The table is 85 columns wide: the notes wrap there, their continuation lines
  // indented under the text.
  ASSERT_EQ(display_width(ls[2]), 85u) << text;
  const std::vector<std::string> want = {
      "  \u00B9 pid on step_5um: ends on the command clip (4.2 ms on it)",
      "  \u00B2 pid on step_10um: ends on the amplifier v_max (1.5 ms on it, 2.5 ms on any",
      "    limit); warning: the amplifier ends at v_max = 150 V",
      "  \u00B3 nsc on step_10um: failed (too_many_steps): more than 10 internal steps in one",
      "    output interval; warning: the step of 12.5 nm is smaller than the settling band",
      "    of 30 nm: it counts as settled from the start; warning: chatter latched at t = 1",
      "    ms",
  };
  EXPECT_EQ(got, want) << text;
  for (const auto& l : ls) EXPECT_LE(display_width(l), 120u) << l;
  // The legend points at the notes.
  EXPECT_NE(text.find("see the note of that number below"), std::string::npos) << text;
}

TEST(Comparison, RunReportNamesTheRunTheReasonAndEachWarning) {
  const auto runs = limit_runs();
  EXPECT_EQ(run_report(runs[1]), "");  // ok, no warnings
  // The limit a run ends on is reported after its warnings, with the time on it.
  EXPECT_EQ(run_report(runs[2]),
            "pztsim: warning: pid on step_10um: the amplifier ends at v_max = 150 V\n"
            "pztsim: warning: pid on step_10um: the run ends on the amplifier v_max (1.5 ms on it, 2.5 ms on any "
            "limit)\n");
  EXPECT_EQ(run_report(runs[3]),
            "pztsim: error: nsc on step_10um: the run failed (too_many_steps): more than 10 internal steps in one "
            "output interval\n"
            "pztsim: warning: nsc on step_10um: the step of 12.5 nm is smaller than the settling band of 30 nm: it "
            "counts as settled from the start\n"
            "pztsim: warning: nsc on step_10um: chatter latched at t = 1 ms\n");
  RunRecord unknown = failed("lq", "step_1um", 1e-6);
  unknown.failure.clear();  // a reason not recorded: no empty parentheses
  EXPECT_EQ(run_report(unknown), "pztsim: error: lq on step_1um: the run failed: CVode failed, \"badly\"\n");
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
  // The columns of earlier versions come first, unchanged; the new ones follow.
  const std::string old_header =
      "case,step_nm,controller,status,settled,settling_time_ms,overshoot_pct,iae_nm_ms,switches,"
      "improvement_pct,message";
  EXPECT_EQ(ls[0].rfind(old_header + ",", 0), 0u) << ls[0];
  EXPECT_EQ(ls[1].rfind("step_500nm,500,pid,ok,1,2.683,1.23,250,0,,,", 0), 0u) << ls[1];
  EXPECT_EQ(ls[2].rfind("step_500nm,500,nsc,ok,1,2.233,1.23,250,2,16.77226985,,", 0), 0u) << ls[2];
  EXPECT_EQ(ls[4].rfind("step_50nm,50,nsc,ok,0,,1.23,250,0,,,", 0), 0u) << ls[4];  // not settled: empty time
  EXPECT_EQ(ls[6].rfind("step_8um,8000,nsc,failed,,,,,,,\"CVode failed, \"\"badly\"\"\",", 0), 0u) << ls[6];
  EXPECT_EQ(ls[7].rfind("step_1um,,pid,missing,,,,,,,,", 0), 0u) << ls[7];
}

/// Parses CSV as RFC 4180 has it: fields split at commas, a field in double
/// quotes may hold commas, quotes (doubled) and line breaks.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = any = true;
    } else if (c == ',') {
      record.push_back(field);
      field.clear();
    } else if (c == '\n') {
      record.push_back(field);
      records.push_back(record);
      record.clear();
      field.clear();
    } else {
      field += c;
      any = true;
    }
  }
  EXPECT_FALSE(quoted) << "unterminated quoted field";
  EXPECT_TRUE(record.empty() && field.empty()) << "the last line has no line break";
  return records;
}

TEST_F(CsvTest, EveryColumnParsesWithItsUnit) {
  auto runs = limit_runs();
  runs[0].metrics.peak_abs_u = 12.5e-6;  // pid, 5 µm: on the clip at 12.5 µm
  runs[0].metrics.saturated_dac_s = 0;   // a loop that has a DAC, never at its end
  runs[0].warnings = {"a warning, with a comma", "a second \"quoted\" one"};
  runs[1].metrics.peak_abs_u = 3.25e-6;
  auto t = make_comparison(runs, {"pid", "nsc"}, {"step_5um", "step_10um", "step_1um"}, "pid");
  t.scenario = "limits-demo";
  t.seed = 18446744073709551615ull;  // the largest seed
  const fs::path file = dir_ / "limits.csv";
  write_csv(t, file);
  std::ifstream in(file, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto rec = parse_csv(text);
  ASSERT_EQ(rec.size(), 1 + 3 * 2u) << text;
  const std::vector<std::string> header = {
      "case", "step_nm", "controller", "status", "settled", "settling_time_ms", "overshoot_pct", "iae_nm_ms",
      "switches", "improvement_pct", "message", "baseline_settled", "peak_abs_u_nm", "saturated_time_ms",
      "saturated_command_ms", "saturated_dac_ms", "saturated_amp_range_ms", "saturated_amp_slew_ms", "end_limit",
      "failure", "warnings", "scenario", "seed"};
  EXPECT_EQ(rec[0], header);
  EXPECT_EQ(kCsvColumns, header);
  for (const auto& r : rec) ASSERT_EQ(r.size(), header.size()) << text;
  const auto col = [&](std::size_t line, const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    return rec[line][static_cast<std::size_t>(it - header.begin())];
  };
  for (std::size_t i = 1; i < rec.size(); ++i) {
    EXPECT_EQ(col(i, "scenario"), "limits-demo");
    EXPECT_EQ(col(i, "seed"), "18446744073709551615");
  }
  // pid on 5 µm: ok, not settled, ends on the clip after 4.2 ms on it.
  EXPECT_EQ(col(1, "controller"), "pid");
  EXPECT_EQ(col(1, "settled"), "0");
  EXPECT_EQ(col(1, "settling_time_ms"), "");
  EXPECT_EQ(col(1, "baseline_settled"), "0");
  EXPECT_EQ(col(1, "peak_abs_u_nm"), "12500");
  EXPECT_EQ(col(1, "saturated_time_ms"), "4.2");
  EXPECT_EQ(col(1, "saturated_command_ms"), "4.2");
  EXPECT_EQ(col(1, "saturated_dac_ms"), "0");
  EXPECT_EQ(col(1, "saturated_amp_range_ms"), "");  // no amplifier in this loop: NaN
  EXPECT_EQ(col(1, "end_limit"), "command clip");
  EXPECT_EQ(col(1, "failure"), "");
  EXPECT_EQ(col(1, "warnings"), "a warning, with a comma | a second \"quoted\" one");
  // nsc on 5 µm: settled where the baseline did not: no Δ, baseline_settled 0.
  EXPECT_EQ(col(2, "settling_time_ms"), "3.1");
  EXPECT_EQ(col(2, "improvement_pct"), "");
  EXPECT_EQ(col(2, "baseline_settled"), "0");
  EXPECT_EQ(col(2, "peak_abs_u_nm"), "3250");
  EXPECT_EQ(col(2, "end_limit"), "");
  // pid on 10 µm: the breakdown of the amplifier limits.
  EXPECT_EQ(col(3, "baseline_settled"), "1");
  EXPECT_EQ(col(3, "saturated_time_ms"), "2.5");
  EXPECT_EQ(col(3, "saturated_amp_range_ms"), "1.5");
  EXPECT_EQ(col(3, "saturated_amp_slew_ms"), "0.25");
  EXPECT_EQ(col(3, "saturated_command_ms"), "");
  EXPECT_EQ(col(3, "end_limit"), "amplifier v_max");
  // nsc on 10 µm: failed: reason and message, metrics empty, warnings kept.
  EXPECT_EQ(col(4, "status"), "failed");
  EXPECT_EQ(col(4, "failure"), "too_many_steps");
  EXPECT_EQ(col(4, "message"), "more than 10 internal steps in one output interval");
  EXPECT_EQ(col(4, "settled"), "");
  EXPECT_EQ(col(4, "switches"), "");
  EXPECT_EQ(col(4, "saturated_time_ms"), "");
  EXPECT_EQ(col(4, "baseline_settled"), "1");
  EXPECT_EQ(col(4, "warnings"),
            "the step of 12.5 nm is smaller than the settling band of 30 nm: it counts as settled from the start | "
            "chatter latched at t = 1 ms");
  // 1 µm: no runs at all: missing, baseline_settled empty, scenario and seed still there.
  EXPECT_EQ(col(5, "status"), "missing");
  EXPECT_EQ(col(5, "step_nm"), "");
  EXPECT_EQ(col(5, "baseline_settled"), "");
  EXPECT_EQ(col(6, "status"), "missing");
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
}  // namespace test_comparison
}  // namespace pztsim::output
