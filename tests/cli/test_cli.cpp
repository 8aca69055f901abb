// The command-line program end to end: exit codes, messages, files written or not.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/cli_test_util.hpp"
#include "output/hdf5_reader.hpp"

namespace test_cli {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace fs = std::filesystem;

namespace {

using namespace pztsim::cli_test;

const char* kMinimal = R"(name: tiny
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
cases: [500 nm]
duration: 2 ms
)";

TEST(Cli, HelpAndVersionExitZero) {
  auto h = run("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("run"), std::string::npos);
  auto v = run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find("pztsim 0."), std::string::npos) << v.out;
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("frobnicate").code, 2);
  EXPECT_EQ(run("run").code, 2);
  EXPECT_EQ(run("run a.yaml --bogus-flag").code, 2);
}

TEST(Cli, MissingFileNamesTheFileAndWritesNothing) {
  TempDir d;
  auto r = run("run " + (d / "nope.yaml").string() + " -o " + (d / "out.h5").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("nope.yaml: error:"), std::string::npos) << r.out;
  EXPECT_TRUE(d.empty());
}

struct BadCase {
  const char* label;
  std::string text;
  std::string expect;  ///< substring of the message, after "FILE:"
};

TEST(Cli, MalformedScenariosExitTwoWithPositionAndNoOutput) {
  std::string base = kMinimal;
  const std::vector<BadCase> cases = {
      {"broken yaml", "name: [unclosed\n", "bad.yaml:"},
      {"unknown key", base + "durration: 3 ms\n", "did you mean 'duration'"},
      {"duplicate key", base + "duration: 3 ms\n", "duplicate"},
      {"nan", std::string(kMinimal).replace(std::string(kMinimal).find("2 ms"), 4, ".nan"), "duration"},
      {"word for number", std::string(kMinimal).replace(std::string(kMinimal).find("2 ms"), 4, "fast"),
       "duration"},
      {"out of range", std::string(kMinimal).replace(std::string(kMinimal).find("type: model35"), 13,
                                                     "type: model35\n  u_bar: -1 um"),
       "u_bar"},
      {"empty", "", "bad.yaml: error:"},
      {"binary", std::string("\x00\x01\x02junk", 7), "bad.yaml:1:1: error: not a text file"},
  };
  for (const auto& c : cases) {
    TempDir d;
    write(d / "bad.yaml", c.text);
    auto r = run("run " + (d / "bad.yaml").string() + " -o " + (d / "out.h5").string());
    EXPECT_EQ(r.code, 2) << c.label << ": " << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.label << ": " << r.out;
    EXPECT_FALSE(fs::exists(d / "out.h5")) << c.label;
    EXPECT_FALSE(fs::exists(d / "out.h5.partial")) << c.label;
    EXPECT_FALSE(fs::exists(d / "out.csv")) << c.label;
    EXPECT_EQ(r.out.find("terminate"), std::string::npos) << c.label;
  }
}

TEST(Cli, PositionedErrorsReadFileLineCol) {
  TempDir d;
  write(d / "bad.yaml", std::string(kMinimal) + "durration: 3 ms\n");
  auto r = run("validate " + (d / "bad.yaml").string());
  EXPECT_EQ(r.code, 2);
  // durration sits on line 9, column 1.
  EXPECT_NE(r.out.find("bad.yaml:9:1: error:"), std::string::npos) << r.out;
}

TEST(Cli, HugeFileIsRejectedBeforeParsing) {
  TempDir d;
  {
    std::ofstream f(d / "huge.yaml");
    f << kMinimal << "description: \"";
    std::string chunk(1 << 20, 'x');
    for (int i = 0; i < 17; ++i) f << chunk;
    f << "\"\n";
  }
  auto r = run("validate " + (d / "huge.yaml").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("huge.yaml: error:"), std::string::npos) << r.out.substr(0, 300);
}

TEST(Cli, SetOptionErrorsNameTheOption) {
  TempDir d;
  write(d / "s.yaml", kMinimal);
  auto r = run("validate " + (d / "s.yaml").string() + " --set controllers[0].omgea=3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--set controllers[0].omgea=3"), std::string::npos) << r.out;
  auto ok = run("validate " + (d / "s.yaml").string() + " --set 'plant.u_bar=10 um'");
  EXPECT_EQ(ok.code, 0) << ok.out;
}

TEST(Cli, ValidateRunsNothing) {
  TempDir d;
  write(d / "s.yaml", std::string(kMinimal) + "output:\n  file: " + (d / "x.h5").string() + "\n");
  auto r = run("validate " + (d / "s.yaml").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_FALSE(fs::exists(d / "x.h5"));
}

TEST(Cli, RunWritesHdf5AndCsvAndPrintsTheTable) {
  TempDir d;
  write(d / "s.yaml", kMinimal);
  auto r = run("run " + (d / "s.yaml").string() + " -o " + (d / "o.h5").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(d / "o.h5"));
  EXPECT_TRUE(fs::exists(d / "o.csv"));
  EXPECT_FALSE(fs::exists(d / "o.h5.partial"));
  EXPECT_NE(r.out.find("step_500nm"), std::string::npos) << r.out;
}

TEST(Cli, ListNamesEveryControllerAndPlant) {
  auto r = run("list");
  EXPECT_EQ(r.code, 0);
  for (const char* w : {"nsc", "lq", "pid", "pid_aw", "model35", "plant1", "omega", "rad/s", "tau0"})
    EXPECT_NE(r.out.find(w), std::string::npos) << w;
}

TEST(Cli, DesignJsonHasEveryField) {
  auto r = run("design " + example("paper_table1.yaml") + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* k : {"\"designs\"", "\"controller\"", "\"controller_type\"", "\"case\"", "\"step\"",
                        "\"omega\"", "\"zeta\"", "\"Q\"", "\"r\"", "\"H\"", "\"u_bar\"", "\"u_s_bar\"",
                        "\"levels\"", "\"rho\"", "\"P\"", "\"K\"", "\"K_physical\"", "\"mu\"", "\"checks\""})
    EXPECT_NE(r.out.find(k), std::string::npos) << k;
  EXPECT_EQ(r.out.front(), '{');
}

// Acceptance: in the file that `pztsim run` writes for paper_table1, at every switch
// x_eᵀ P_to x_e = μ_to² to 1e-6 relative, using the "after" sample of each event.
TEST(Cli, PaperTable1SwitchesLieOnTheTargetEllipsoid) {
  TempDir d;
  auto r = run("run " + example("paper_table1.yaml") + " -q -o " + (d / "t1.h5").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto runs = pztsim::output::read_hdf5(d / "t1.h5");
  int checked = 0;
  for (const auto& run : runs) {
    if (run.controller_type != "nsc") continue;
    ASSERT_EQ(run.status, "ok");
    const auto& tr = run.trace;
    for (const auto& ev : run.events) {
      // The pair of samples at the event time: the second is "after".
      std::size_t i = 0;
      while (i + 1 < tr.size() && !(tr.t[i] == ev.t && tr.t[i + 1] == ev.t)) ++i;
      ASSERT_LT(i + 1, tr.size()) << "no sample pair at the switch time";
      Eigen::VectorXd xe(static_cast<Eigen::Index>(tr.nxe));
      for (std::size_t j = 0; j < tr.nxe; ++j) xe[j] = tr.xe[(i + 1) * tr.nxe + j];
      const auto& lv = run.design[static_cast<std::size_t>(ev.to)];
      const double v = xe.dot(lv.P * xe);
      EXPECT_NEAR(v / (lv.mu * lv.mu), 1.0, 1e-6) << run.id << " t = " << ev.t;
      EXPECT_EQ(tr.mode[i + 1], ev.to);
      EXPECT_EQ(tr.mode[i], ev.from);
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

}  // namespace

}  // namespace test_cli
