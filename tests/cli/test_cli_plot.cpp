// `pztsim plot` end to end: a PNG from the file of `pztsim run`; a case name that
// does not exist and a file that is not a run file exit 2 with a message that says
// what is wrong; the settling-time panel draws the settling times of the file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "cli/cli_test_util.hpp"
#include "output/hdf5_reader.hpp"

namespace test_cli_plot {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace {

using namespace pztsim::cli_test;

const char* kTwoSteps = R"(name: plot_test
description: two controllers on two steps
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
  - name: lq
    type: lq
cases: [500 nm, 5 um]
duration: 3 ms
)";

bool is_png(const fs::path& p) {
  // The PNG signature (ISO/IEC 15948, 5.2): 89 50 4E 47 0D 0A 1A 0A.
  return slurp(p).rfind(std::string("\x89PNG\r\n\x1a\n", 8), 0) == 0;
}

/// A result file of pztsim run, in `dir`.
fs::path run_file(const TempDir& dir) {
  write_file(dir / "s.yaml", kTwoSteps);
  const auto r = run_pztsim("run " + (dir / "s.yaml").string() + " -q -o " + (dir / "o.h5").string(), dir);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  return dir / "o.h5";
}

TEST(CliPlot, WritesAPngBesideTheFileOrWhereAsked) {
  TempDir d("cli_plot");
  const fs::path h5 = run_file(d);
  auto r = run_pztsim("plot " + h5.string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(is_png(d / "o.png")) << "no PNG beside the file";
  r = run_pztsim("plot " + h5.string() + " -o " + (d / "pick.png").string() + " --cases step_5000nm", d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(is_png(d / "pick.png"));
  EXPECT_NE(r.out.find("1 case(s), 2 controller(s)"), std::string::npos) << r.out;
}

TEST(CliPlot, UnknownCaseExitsTwoWithDidYouMeanOrTheList) {
  TempDir d("cli_plot");
  const fs::path h5 = run_file(d);
  auto r = run_pztsim("plot " + h5.string() + " -o " + (d / "x.png").string() + " --cases step_500nm step_50nm", d);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("pztsim plot: error: " + h5.string() + ": no case 'step_50nm'; did you mean 'step_500nm'?"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(d / "x.png"));
  r = run_pztsim("plot " + h5.string() + " -o " + (d / "x.png").string() + " --cases ramp", d);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("no case 'ramp' (cases: step_500nm, step_5000nm)"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("Traceback"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "x.png"));
}

TEST(CliPlot, AFileThatIsNotARunFileExitsTwo) {
  TempDir d("cli_plot");
  const fs::path h5 = run_file(d);
  // The CSV beside it, a text file named .h5, a missing file, a directory.
  for (const fs::path& bad : {fs::path(d / "o.csv"), fs::path(d / "text.h5")}) {
    write_file(d / "text.h5", "not HDF5\n");
    const auto r = run_pztsim("plot " + bad.string() + " -o " + (d / "x.png").string(), d);
    EXPECT_EQ(r.code, 2) << bad << r.out << r.err;
    EXPECT_NE(r.err.find(bad.string() + " is not a run file of pztsim run"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("Traceback"), std::string::npos) << r.err;
  }
  auto r = run_pztsim("plot " + (d / "nope.h5").string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nope.h5: error: cannot open"), std::string::npos) << r.err;
  r = run_pztsim("plot " + d.path().string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not a file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "x.png"));
}

TEST(CliPlot, BodeAndHysteresisFilesAreDrawnByTheirOwnScripts) {
  TempDir d("cli_plot");
  // A frequency response: plot_bode.py; a file of open_loop runs: the loops.
  const auto bode = run_pztsim("bode " + example("paper_table1.yaml") +
                                   " -q --no-png --set bode.sweep=false --set bode.points=50 -o " +
                                   (d / "b.h5").string(),
                               d);
  ASSERT_EQ(bode.code, 0) << bode.err;
  auto r = run_pztsim("plot " + (d / "b.h5").string(), d);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(is_png(d / "b.png"));
  r = run_pztsim("plot " + (d / "b.h5").string() + " --cases step_500nm -o " + (d / "c.png").string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--cases chooses step-response cases; this file holds a frequency response"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(d / "c.png"));
  const auto loops = run_pztsim("run " + example("hysteresis_loop.yaml") + " -q --set duration=\"2 s\" -o " +
                                    (d / "h.h5").string(),
                                d);
  ASSERT_EQ(loops.code, 0) << loops.err;
  r = run_pztsim("plot " + (d / "h.h5").string(), d);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(is_png(d / "h.png"));
}

TEST(CliPlot, RunDoesNotOverwriteABodeFile) {
  TempDir d("cli_plot");
  ASSERT_EQ(run_pztsim("bode " + example("paper_table1.yaml") + " -q --no-png --set bode.sweep=false -o " +
                           (d / "b.h5").string(),
                       d)
                .code,
            0);
  const std::string before = slurp(d / "b.h5");
  const auto r = run_pztsim("run " + example("paper_table1.yaml") + " -q -o " + (d / "b.h5").string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("the file holds a frequency response of pztsim bode, not runs; it is not overwritten"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(d / "b.h5"), before);
  EXPECT_FALSE(fs::exists(d / "b.csv"));
}

std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  // The files here have no quoted fields (names, numbers and kinds only).
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::string cell;
    std::istringstream ls(line);
    while (std::getline(ls, cell, ',')) f.push_back(cell);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    rows.push_back(f);
  }
  return rows;
}

// The settling-time panel of the figure, read back from what was drawn (plot_runs.py
// --dump-settling), against the metrics of the HDF5 file (read by the C++ reader) and
// the CSV that pztsim run wrote beside it.
TEST(CliPlot, SettlingPanelDrawsTheSettlingTimesOfTheFile) {
  TempDir d("cli_plot");
  // paper_table1 cut to 4 ms: the fast controllers settle on the small steps only,
  // pid53 nowhere; 32 runs, all ok.
  const fs::path h5 = d / "t1.h5";
  auto r = run_pztsim("run " + example("paper_table1.yaml") + " -q --set duration=\"4 ms\" -o " + h5.string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const std::string script = std::string(PZTSIM_SOURCE_DIR) + "/output/plot_runs.py";
  r = shell("/usr/bin/python3 " + script + " " + h5.string() + " -o " + (d / "t1.png").string() +
                " --dump-settling " + (d / "panel.csv").string(),
            d / "py_stderr.txt");
  ASSERT_EQ(r.code, 0) << r.out << r.err;

  const auto panel = csv_rows(slurp(d / "panel.csv"));
  ASSERT_FALSE(panel.empty());
  EXPECT_EQ(panel[0], (std::vector<std::string>{"controller", "case", "step_m", "kind", "settling_time_s"}));
  std::map<std::pair<std::string, std::string>, std::vector<std::string>> drawn;  // (controller, case)
  for (std::size_t i = 1; i < panel.size(); ++i) {
    ASSERT_EQ(panel[i].size(), 5u) << i;
    EXPECT_TRUE(drawn.emplace(std::make_pair(panel[i][0], panel[i][1]), panel[i]).second)
        << "drawn twice: " << panel[i][0] << " on " << panel[i][1];
  }

  std::map<std::pair<std::string, std::string>, std::vector<std::string>> table;  // pztsim's CSV
  for (const auto& row : csv_rows(slurp(d / "t1.csv"))) table[{row[2], row[0]}] = row;

  const auto runs = pztsim::output::read_hdf5(h5);
  ASSERT_EQ(runs.size(), 32u);
  EXPECT_EQ(drawn.size(), runs.size()) << "one point per run";
  int settled = 0, not_settled = 0;
  for (const auto& run : runs) {
    const auto it = drawn.find({run.controller, run.case_name});
    ASSERT_NE(it, drawn.end()) << run.controller << " on " << run.case_name << " is not drawn";
    const auto& p = it->second;
    EXPECT_NEAR(std::stod(p[2]), std::abs(run.step_m), 1e-12 * std::abs(run.step_m)) << run.id;
    ASSERT_EQ(run.status, "ok");
    const auto& csv = table.at({run.controller, run.case_name});
    if (run.metrics.settled) {
      ++settled;
      EXPECT_EQ(p[3], "settled") << run.id;
      EXPECT_NEAR(std::stod(p[4]), run.metrics.settling_time_s, 1e-12 * run.metrics.settling_time_s) << run.id;
      EXPECT_NEAR(std::stod(p[4]) * 1e3, std::stod(csv[5]), 1e-8 * std::stod(csv[5])) << run.id;
    } else {
      ++not_settled;
      EXPECT_EQ(p[3], "not_settled") << run.id;
      EXPECT_EQ(p[4], "") << run.id;
      EXPECT_EQ(csv[4], "0") << run.id;
    }
  }
  // Both kinds are on the panel, and pid53 settles nowhere in 4 ms.
  EXPECT_GT(settled, 0);
  EXPECT_GT(not_settled, 8);
  for (const auto& [key, p] : drawn) {
    if (key.first == "pid53") {
      EXPECT_EQ(p[3], "not_settled") << key.second;
    }
  }
  EXPECT_EQ(drawn.at({"nsc", "step_500nm"})[3], "settled");
}

// Cases beyond a step: the per-segment panel, read back from what was drawn
// (plot_runs.py --dump-segments), holds every segment of every controller with the
// metrics of the HDF5 file (read by the C++ reader), and the column titles (read
// from the figure, --dump-titles) name the case type.
const char* kMixed = R"(name: plot_mixed
description: two steps, a sine and a triangle on model (35)
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
  - name: pid_aw
    type: pid_aw
    anti_windup: back_calculation
    kp: 0.5184
    ki: "483.4 1/s"
    kd: "1.091e-5 s"
    tf: "5.011e-5 s"
    tt: "2.722 ms"
cases:
  - 500 nm
  - 2 um
  - {type: sine, amplitude: 1 um, frequency: 200 Hz, cycles: 4}
  - {type: triangle, amplitude: 2 um, line_rate: 100 Hz, lines: 1}
duration: 20 ms
)";

struct Drawn {
  std::map<std::string, std::string> titles;  // case: first line of its column title
  // (controller, case, segment, quantity): {status, value}
  std::map<std::tuple<std::string, std::string, int, std::string>, std::pair<std::string, std::string>> points;
  std::vector<std::vector<std::string>> settling;  // --dump-settling rows, header first
};

/// Draws `h5` with plot_runs.py (`extra`: more options) and reads the dumps back.
Drawn draw(const TempDir& d, const fs::path& h5, const std::string& extra = "") {
  const std::string script = std::string(PZTSIM_SOURCE_DIR) + "/output/plot_runs.py";
  const fs::path png = fs::path(h5).replace_extension(".png");
  const auto r = shell("/usr/bin/python3 " + script + " " + h5.string() + " -o " + png.string() + " " + extra +
                           " --dump-segments " + (d / "segments.csv").string() + " --dump-titles " +
                           (d / "titles.csv").string() + " --dump-settling " + (d / "settling.csv").string(),
                       d / "py_stderr.txt");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(is_png(png));
  Drawn out;
  const auto titles = csv_rows(slurp(d / "titles.csv"));
  EXPECT_FALSE(titles.empty());
  if (!titles.empty()) {
    EXPECT_EQ(titles[0], (std::vector<std::string>{"case", "title"}));
  }
  for (std::size_t i = 1; i < titles.size(); ++i) {
    EXPECT_EQ(titles[i].size(), 2u) << i;
    if (titles[i].size() == 2) out.titles[titles[i][0]] = titles[i][1];
  }
  const auto rows = csv_rows(slurp(d / "segments.csv"));
  EXPECT_FALSE(rows.empty());
  if (!rows.empty()) {
    EXPECT_EQ(rows[0], (std::vector<std::string>{"controller", "case", "case_type", "segment", "kind", "quantity",
                                                 "status", "value"}));
  }
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& p = rows[i];
    EXPECT_EQ(p.size(), 8u) << i;
    if (p.size() != 8) continue;
    EXPECT_TRUE(
        out.points.emplace(std::make_tuple(p[0], p[1], std::stoi(p[3]), p[5]), std::make_pair(p[6], p[7])).second)
        << "drawn twice: " << p[0] << " " << p[1] << " segment " << p[3] << " " << p[5];
  }
  out.settling = csv_rows(slurp(d / "settling.csv"));
  return out;
}

/// Every segment of every run beyond a step of `h5` is on the panel with the file's
/// metrics, and nothing else is; returns the number of points checked.
std::size_t expect_segments_drawn(const fs::path& h5, const Drawn& drawn) {
  std::size_t expected = 0;
  const auto near = [](const std::string& shown, double value) {
    return !shown.empty() && std::abs(std::stod(shown) - value) <= 1e-12 * std::abs(value);
  };
  for (const auto& run : pztsim::output::read_hdf5(h5)) {
    if (run.case_type == "step") {
      EXPECT_TRUE(run.segments.empty()) << run.id;
      continue;
    }
    EXPECT_EQ(run.status, "ok") << run.id;
    EXPECT_FALSE(run.segments.empty()) << run.id;
    for (const auto& sg : run.segments) {
      const auto at = [&](const std::string& q) {
        const auto it = drawn.points.find({run.controller, run.case_name, sg.index, q});
        return it == drawn.points.end() ? std::pair<std::string, std::string>{"missing", ""} : it->second;
      };
      if (run.case_type == "staircase") {
        ++expected;
        const auto p = at("settling_time_s");
        if (sg.settled && std::isfinite(sg.settling_time_s)) {
          EXPECT_EQ(p.first, "settled") << run.id << " stair " << sg.index;
          EXPECT_TRUE(near(p.second, sg.settling_time_s)) << run.id << " stair " << sg.index << ": " << p.second;
        } else {
          EXPECT_EQ(p.first, "not_settled") << run.id << " stair " << sg.index;
          EXPECT_EQ(p.second, "") << run.id << " stair " << sg.index;
        }
        continue;
      }
      for (const auto& [q, v] : {std::pair<std::string, double>{"rms_error", sg.rms_error},
                                 std::pair<std::string, double>{"peak_error", sg.peak_error}}) {
        ++expected;
        const auto p = at(q);
        EXPECT_EQ(p.first, "ok") << run.id << " segment " << sg.index << " " << q;
        EXPECT_TRUE(near(p.second, v)) << run.id << " segment " << sg.index << " " << q << ": " << p.second;
      }
      if (run.case_type == "sine") {
        for (const auto& [q, v] : {std::pair<std::string, double>{"gain", sg.gain},
                                   std::pair<std::string, double>{"phase_deg", sg.phase_deg}}) {
          ++expected;
          const auto p = at(q);
          EXPECT_EQ(p.first, "text") << run.id << " " << q;
          EXPECT_TRUE(near(p.second, v)) << run.id << " " << q << ": " << p.second;
        }
      }
    }
  }
  EXPECT_EQ(drawn.points.size(), expected) << "points on the segment panel that are no segment of the file";
  return expected;
}

TEST(CliPlot, SegmentPanelDrawsEverySegmentOfTheCasesBeyondAStep) {
  TempDir d("cli_plot");
  // The staircase (3 controllers, 5 stairs) and the raster scan (2 controllers, 1
  // line at 10 Hz and 4 lines at 100 Hz: 2 and 8 segments).
  const fs::path stairs = d / "stairs.h5", raster = d / "raster.h5";
  auto r = run_pztsim("run " + example("staircase.yaml") + " -q -o " + stairs.string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  r = run_pztsim("run " + example("raster_scan.yaml") + " -q -o " + raster.string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;

  Drawn drawn = draw(d, stairs);
  EXPECT_EQ(expect_segments_drawn(stairs, drawn), 3u * 5u);
  ASSERT_EQ(drawn.titles.size(), 1u);
  EXPECT_EQ(drawn.titles.at("stairs"), "stairs  (staircase 5 stairs)");
  EXPECT_EQ(drawn.settling.size(), 1u) << "no settling-time panel without a step";

  drawn = draw(d, raster);  // the default cases: both scans
  EXPECT_EQ(expect_segments_drawn(raster, drawn), 2u * 2u * (2u + 8u));
  ASSERT_EQ(drawn.titles.size(), 2u);
  EXPECT_EQ(drawn.titles.at("scan_10Hz"), "scan_10Hz  (triangle 10 µm 10 Hz)");
  EXPECT_EQ(drawn.titles.at("scan_100Hz"), "scan_100Hz  (triangle 10 µm 100 Hz)");
  // One column chosen by name: the panel still has every segment of the file.
  drawn = draw(d, raster, "--case scan_100Hz");
  EXPECT_EQ(expect_segments_drawn(raster, drawn), 40u);
  ASSERT_EQ(drawn.titles.size(), 1u);
  EXPECT_EQ(drawn.titles.count("scan_100Hz"), 1u);

  // pztsim plot: by default and with --cases naming a case beyond a step.
  r = run_pztsim("plot " + raster.string() + " -o " + (d / "one.png").string() + " --cases scan_10Hz", d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("1 case(s), 2 controller(s)"), std::string::npos) << r.out;
  EXPECT_TRUE(is_png(d / "one.png"));
  r = run_pztsim("plot " + stairs.string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(is_png(d / "stairs.png"));
  r = run_pztsim("plot " + stairs.string() + " -o " + (d / "x.png").string() + " --cases stair", d);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("no case 'stair'; did you mean 'stairs'?"), std::string::npos) << r.err;
}

TEST(CliPlot, AFileOfStepsAndOtherCasesHasBothPanels) {
  TempDir d("cli_plot");
  write_file(d / "m.yaml", kMixed);
  const fs::path h5 = d / "m.h5";
  const auto r = run_pztsim("run " + (d / "m.yaml").string() + " -q -o " + h5.string(), d);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  // Default: the 500 nm step (no 5 um or 10 um one), then the first case of each
  // other type.
  const Drawn drawn = draw(d, h5);
  EXPECT_EQ(expect_segments_drawn(h5, drawn), 2u * (2u + 2u + 2u * 2u));
  ASSERT_EQ(drawn.titles.size(), 3u);
  EXPECT_EQ(drawn.titles.at("step_500nm").rfind("step_500nm  (step 500 nm)", 0), 0u) << drawn.titles.at("step_500nm");
  EXPECT_EQ(drawn.titles.at("sine_200Hz"), "sine_200Hz  (sine 1 µm 200 Hz)");
  EXPECT_EQ(drawn.titles.at("triangle_100Hz"), "triangle_100Hz  (triangle 2 µm 100 Hz)");
  // The settling-time panel keeps the step cases, every controller on each.
  ASSERT_EQ(drawn.settling.size(), 1u + 2u * 2u);
  for (std::size_t i = 1; i < drawn.settling.size(); ++i) {
    ASSERT_GE(drawn.settling[i].size(), 2u);
    EXPECT_EQ(drawn.settling[i][1].rfind("step_", 0), 0u) << drawn.settling[i][1];
  }
}

}  // namespace

}  // namespace test_cli_plot
