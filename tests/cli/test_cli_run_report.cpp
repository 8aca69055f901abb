// `pztsim run -q`: -q silences the progress, never a failure. A failed run is
// named on stderr with its message and footnoted in the table; the CSV beside the
// file says which scenario and seed it came from.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>

#include "cli/cli_test_util.hpp"

namespace test_cli_run_report {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using namespace pztsim::cli_test;

const char* kTiny = R"(name: report_test
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
cases: [500 nm]
duration: 2 ms
seed: 7
)";

TEST(CliRunReport, QuietStillNamesEveryFailedRunOnStderr) {
  TempDir d("cli_report");
  write_file(d / "s.yaml", kTiny);
  // Three internal steps per output interval are far too few: CVODE gives up.
  const auto r = run_pztsim("run " + (d / "s.yaml").string() + " -q --set solver.max_steps=3 -o " +
                            (d / "o.h5").string(),
                        d);
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("pztsim: error: nsc on step_500nm: the run failed"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("[ 1/1]"), std::string::npos) << "progress despite -q: " << r.err;
  // The table marks the cell and gives the reason in a note under the legend.
  EXPECT_NE(r.out.find("failed\u00B9"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("notes:\n  \u00B9 nsc on step_500nm: failed"), std::string::npos) << r.out;
  // The failure's message is the same on stderr and in the note.
  const std::string tail = "the run failed";
  const auto at = r.err.find(tail);
  ASSERT_NE(at, std::string::npos);
  std::string message = r.err.substr(at + tail.size());
  message = message.substr(message.find(": ") + 2);
  message = message.substr(0, message.find('\n'));
  // The note wraps at spaces: compare with every line break and indent made one space.
  std::string table = r.out;
  for (std::size_t p = table.find("\n    "); p != std::string::npos; p = table.find("\n    "))
    table.replace(p, 5, " ");
  EXPECT_NE(table.find(message), std::string::npos) << message << "\n" << table;
}

TEST(CliRunReport, TheCsvNamesTheScenarioAndSeed) {
  TempDir d("cli_report");
  write_file(d / "s.yaml", kTiny);
  const auto r = run_pztsim("run " + (d / "s.yaml").string() + " -q -o " + (d / "o.h5").string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(r.err, "");  // quiet: no progress, and this run has nothing to report
  std::istringstream csv(slurp(d / "o.csv"));
  std::string header, line;
  std::getline(csv, header);
  std::getline(csv, line);
  EXPECT_EQ(header.substr(header.size() - std::string(",scenario,seed").size()), ",scenario,seed") << header;
  EXPECT_EQ(line.substr(line.size() - std::string(",report_test,7").size()), ",report_test,7") << line;
  EXPECT_EQ(line.rfind("step_500nm,500,nsc,ok,1,", 0), 0u) << line;
}

}  // namespace

}  // namespace test_cli_run_report
