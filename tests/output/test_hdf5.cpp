// Tests of the HDF5 writer and reader: round trip, layout, atomic writes, errors.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "output/h5_test_util.hpp"
#include "output/hdf5_reader.hpp"
#include "output/hdf5_writer.hpp"
#include "output/metrics.hpp"
#include "tests/temp_dir.hpp"

namespace pztsim::output {
namespace test_hdf5 {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

namespace fs = std::filesystem;
using H5Handle = h5_test::Handle;

struct TempDir : pztsim::test_util::TempDir {
  TempDir() : pztsim::test_util::TempDir("test_output") {}
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A second-order-like step response with a guard event pair, n grid samples.
Trace make_trace(std::size_t n, double step, bool with_xe, int mode_value) {
  Trace tr;
  const double dt = 1e-5;
  tr.nx = 2;
  tr.x_names = {"y", "ydot"};
  tr.x_units = {"m", "m/s"};
  if (with_xe) {
    tr.nxe = 2;  // the design state of the sample's 2-state design
    tr.xe_names = {"position_error", "velocity_error"};
    tr.xe_units = {"m", "m/s"};
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const auto push = [&](double tt, int mode) {
      const double y = step * (1 - std::exp(-tt / 3e-4));
      tr.t.push_back(tt);
      tr.y.push_back(y);
      tr.y_meas.push_back(y + 1e-9 * std::sin(1e5 * tt));
      tr.r.push_back(step);
      tr.u.push_back(std::min(12.5e-6, 3 * (step - y)));
      tr.mode.push_back(mode);
      tr.x.push_back(y);
      tr.x.push_back(step / 3e-4 * std::exp(-tt / 3e-4));
      if (with_xe) {
        tr.xe.push_back(y * 0.99 - step);
        tr.xe.push_back(1.0 + tt);
      }
    };
    push(t, mode_value);
    if (with_xe && k == n / 2) push(t, mode_value - 1);  // guard event: second sample at the same t
  }
  return tr;
}

LevelDesign level(double rho, double scale) {
  LevelDesign d;
  d.rho = rho;
  d.P.resize(2, 2);
  d.P << 7.6286e9 * scale, 2.3457e3 * scale, 2.3457e3 * scale, 1.0076e-3 * scale;
  d.K.resize(2);
  d.K << -1.7e5 * scale, -7.3e1 * scale;
  d.K_physical.resize(2);
  d.K_physical << -2.141 * scale, -9.0e-4 * scale;
  d.mu = 0.0345 * (1 + rho);
  return d;
}

std::vector<RunRecord> sample_runs() {
  std::vector<RunRecord> runs;
  {
    RunRecord r;
    r.id = "nsc__step_500nm";
    r.controller = "nsc";
    r.controller_type = "nsc";
    r.case_name = "step_500nm";
    r.step_m = 500e-9;
    r.trace = make_trace(200, 500e-9, true, 1);
    r.events = {{0.5e-3, 1, 0}, {0.75e-3, 0, 1}};
    r.design = {level(0.0, 1.0), level(12.0, 1.5)};
    r.metrics.settling_time_s = 1.234e-3;
    r.metrics.settled = true;
    r.metrics.overshoot = 0.01;
    r.metrics.iae = 1.5e-10;
    r.metrics.peak_abs_u = 12.5e-6;
    r.metrics.saturated_time_s = 2e-4;
    r.metrics.saturated_command_s = 1.5e-4;
    r.metrics.saturated_dac_s = 0.0;
    r.metrics.saturated_amp_range_s = 1e-4;
    r.metrics.saturated_amp_slew_s = 2.5e-5;
    r.metrics.switches = 2;
    r.metrics.band_m = 30e-9;
    r.warnings = {"the run ends with the amplifier at its upper limit v_max = 120 V", "a second, with a \"quote\""};
    r.end_limit = "amplifier v_max";
    r.stats = {101, 202, 3, 404, 5, 606, 7, 8, 9009};
    r.wall_time_s = 0.0125;
    r.solver = "cvode";
    runs.push_back(r);
  }
  {
    RunRecord r;  // not settled, NaN metrics, no events, no xe/design
    r.id = "pid__step_500nm";
    r.controller = "pid";
    r.controller_type = "pid";
    r.case_name = "step_500nm";
    r.step_m = 500e-9;
    r.trace = make_trace(150, 500e-9, false, -1);
    r.metrics.settled = false;
    r.metrics.overshoot = 0.0;
    r.metrics.iae = 2.5e-10;
    r.metrics.peak_abs_u = 3e-6;
    r.metrics.saturated_time_s = 0;
    r.solver = "odeint";
    runs.push_back(r);
  }
  {
    RunRecord r;  // an open-loop amplifier drive: r and u in V, v_amp, a loop width
    r.id = "open_loop__sine_1hz";
    r.controller = "open_loop";
    r.controller_type = "open_loop";
    r.case_name = "sine_1hz";
    r.step_m = 0;
    r.trace = make_trace(120, 1e-6, false, -1);
    r.trace.command_unit = "V";
    for (std::size_t i = 0; i < r.trace.t.size(); ++i) r.trace.v_amp.push_back(10.0 * r.trace.r[i] + 0.5);
    r.loop_width_ratio = 0.124;
    r.solver = "odeint";
    runs.push_back(r);
  }
  {
    RunRecord r;  // failed with a partial trace
    r.id = "lq__step_10um";
    r.controller = "lq";
    r.controller_type = "lq";
    r.case_name = "step_10um";
    r.step_m = 10e-6;
    r.status = "failed";
    r.failure = "solver_error";
    r.message = "CVode failed at t = 1.2e-3 s: CV_CONV_FAILURE — \"the corrector did not converge\"";
    r.trace = make_trace(7, 10e-6, false, 0);
    r.solver = "cvode";
    runs.push_back(r);
  }
  {
    RunRecord r;  // failed before the first sample: empty trace, nx = 0
    r.id = "pid_tuned__step_10um";
    r.controller = "pid_tuned";
    r.controller_type = "pid";
    r.case_name = "step_10um";
    r.step_m = 10e-6;
    r.status = "failed";
    r.message = "design failed";
    r.solver = "cvode";
    runs.push_back(r);
  }
  return runs;
}

FileInfo sample_info() {
  return {"0.1.0-test", "scenario:\n  name: t\n  cases: [a, b]\n  note: \"µm ±30 nm\"\n", "2024-01-02T03:04:05Z",
          "scenarios/examples/test.yaml"};
}

void expect_same(double a, double b, const std::string& what) {
  if (std::isnan(a)) {
    EXPECT_TRUE(std::isnan(b)) << what;
  } else {
    EXPECT_EQ(a, b) << what;
  }
}

void expect_same_run(const RunRecord& a, const RunRecord& b) {
  SCOPED_TRACE(a.id);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.controller, b.controller);
  EXPECT_EQ(a.controller_type, b.controller_type);
  EXPECT_EQ(a.case_name, b.case_name);
  EXPECT_EQ(a.step_m, b.step_m);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.message, b.message);
  EXPECT_EQ(a.failure, b.failure);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.end_limit, b.end_limit);
  EXPECT_EQ(a.solver, b.solver);
  EXPECT_EQ(a.wall_time_s, b.wall_time_s);
  const Trace &x = a.trace, &y = b.trace;
  EXPECT_EQ(x.t, y.t);
  EXPECT_EQ(x.y, y.y);
  EXPECT_EQ(x.y_meas, y.y_meas);
  EXPECT_EQ(x.r, y.r);
  EXPECT_EQ(x.u, y.u);
  EXPECT_EQ(x.mode, y.mode);
  EXPECT_EQ(x.command_unit, y.command_unit);
  EXPECT_EQ(x.v_amp, y.v_amp);
  if (std::isnan(a.loop_width_ratio))
    EXPECT_TRUE(std::isnan(b.loop_width_ratio));
  else
    EXPECT_EQ(a.loop_width_ratio, b.loop_width_ratio);
  EXPECT_EQ(x.nx, y.nx);
  EXPECT_EQ(x.x_names, y.x_names);
  EXPECT_EQ(x.x_units, y.x_units);
  EXPECT_EQ(x.x, y.x);
  EXPECT_EQ(x.nxe, y.nxe);
  EXPECT_EQ(x.xe_names, y.xe_names);
  EXPECT_EQ(x.xe_units, y.xe_units);
  EXPECT_EQ(x.xe, y.xe);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t k = 0; k < a.events.size(); ++k) {
    EXPECT_EQ(a.events[k].t, b.events[k].t);
    EXPECT_EQ(a.events[k].from, b.events[k].from);
    EXPECT_EQ(a.events[k].to, b.events[k].to);
  }
  ASSERT_EQ(a.design.size(), b.design.size());
  for (std::size_t l = 0; l < a.design.size(); ++l) {
    EXPECT_EQ(a.design[l].rho, b.design[l].rho);
    EXPECT_EQ(a.design[l].mu, b.design[l].mu);
    EXPECT_EQ(a.design[l].P, b.design[l].P);
    EXPECT_EQ(a.design[l].K, b.design[l].K);
    EXPECT_EQ(a.design[l].K_physical, b.design[l].K_physical);
  }
  const Metrics &m = a.metrics, &n = b.metrics;
  expect_same(m.settling_time_s, n.settling_time_s, "settling_time_s");
  EXPECT_EQ(m.settled, n.settled);
  expect_same(m.overshoot, n.overshoot, "overshoot");
  expect_same(m.iae, n.iae, "iae");
  expect_same(m.peak_abs_u, n.peak_abs_u, "peak_abs_u");
  expect_same(m.saturated_time_s, n.saturated_time_s, "saturated_time_s");
  expect_same(m.saturated_command_s, n.saturated_command_s, "saturated_command_s");
  expect_same(m.saturated_dac_s, n.saturated_dac_s, "saturated_dac_s");
  expect_same(m.saturated_amp_range_s, n.saturated_amp_range_s, "saturated_amp_range_s");
  expect_same(m.saturated_amp_slew_s, n.saturated_amp_slew_s, "saturated_amp_slew_s");
  EXPECT_EQ(m.switches, n.switches);
  expect_same(m.band_m, n.band_m, "band_m");
  const SolverStats &s = a.stats, &t = b.stats;
  EXPECT_EQ(s.steps, t.steps);
  EXPECT_EQ(s.rhs_evals, t.rhs_evals);
  EXPECT_EQ(s.jac_evals, t.jac_evals);
  EXPECT_EQ(s.nonlinear_iters, t.nonlinear_iters);
  EXPECT_EQ(s.error_test_fails, t.error_test_fails);
  EXPECT_EQ(s.root_evals, t.root_evals);
  EXPECT_EQ(s.restarts, t.restarts);
  EXPECT_EQ(s.guard_events, t.guard_events);
  EXPECT_EQ(s.clock_ticks, t.clock_ticks);
}

long open_hdf5_objects() { return static_cast<long>(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL)); }

TEST(Hdf5, RoundTripsEveryField) {
  TempDir dir;
  const auto runs = sample_runs();
  const auto info = sample_info();
  const fs::path file = dir / "runs.h5";
  write_hdf5(file, info, runs);
  ASSERT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(dir / "runs.h5.partial"));

  const auto back = read_hdf5(file);
  ASSERT_EQ(back.size(), runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) expect_same_run(runs[i], back[i]);

  const FileInfo fi = read_file_info(file);
  EXPECT_EQ(fi.software_version, info.software_version);
  EXPECT_EQ(fi.scenario_yaml, info.scenario_yaml);
  EXPECT_EQ(fi.created_utc, info.created_utc);
  EXPECT_EQ(fi.scenario_file, info.scenario_file);
  EXPECT_EQ(read_format_version(file), 1);
  EXPECT_EQ(open_hdf5_objects(), 0) << "the writer or the reader leaked HDF5 identifiers";
}

TEST(Hdf5, BodeFileRoundTrips) {
  TempDir dir;
  BodeRecord b;
  b.input = "plant.u (m)";
  b.output = "plant.y (m)";
  b.operating_point = "rest: all states 0 at t = 0, modes at their initial values";
  b.reference = "plant1";
  b.linearized = {{1, 10, 100}, {0.2, -0.1, -3.0}, {-0.5, -5.0, -45.0}, {}, "numerical linearisation, 2 states"};
  b.model1 = {{1, 10, 100}, {0.0, -0.2, -3.5}, {-0.4, -4.0, -40.0}, {}, "the paper's plant (1)"};
  b.sweep = {{1, 50}, {0.19, -1.0}, {-0.6, -20.0}, {1e-4, 2e-4}, "simulated sine sweep"};
  // In the order of the format's table, as the reader returns them.
  b.numbers = {{"dc_gain_db", 0.2},
               {"bandwidth_3db_hz", 95.5},
               {"peak_db", 0.21},
               {"peak_hz", 1.0},
               {"max_db_linearized_vs_model1_to_2kHz", 0.5},
               {"max_deg_linearized_vs_model1_to_1kHz", 5.0},
               {"sweep_amplitude_m", 1e-7},
               {"max_db_sweep_vs_linearized", 0.01},
               {"max_deg_sweep_vs_linearized", 0.02},
               {"max_sweep_residual", 2e-4}};
  write_bode_hdf5(dir / "b.h5", sample_info(), b);
  const BodeRecord back = read_bode_hdf5(dir / "b.h5");
  EXPECT_EQ(back.input, b.input);
  EXPECT_EQ(back.output, b.output);
  EXPECT_EQ(back.operating_point, b.operating_point);
  EXPECT_EQ(back.reference, "plant1");
  EXPECT_EQ(back.numbers, b.numbers);
  for (const auto& [got, want] : {std::pair{&back.linearized, &b.linearized}, std::pair{&back.model1, &b.model1},
                                  std::pair{&back.sweep, &b.sweep}}) {
    EXPECT_EQ(got->f_hz, want->f_hz);
    EXPECT_EQ(got->mag_db, want->mag_db);
    EXPECT_EQ(got->phase_deg, want->phase_deg);
    EXPECT_EQ(got->residual, want->residual);
    EXPECT_EQ(got->description, want->description);
  }
  EXPECT_EQ(open_hdf5_objects(), 0) << "the reader leaked HDF5 identifiers";
  // Not a run file, and a run file is not a bode file: each names the group it misses.
  try {
    read_hdf5(dir / "b.h5");
    ADD_FAILURE() << "read a bode file as runs";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("/runs in '" + (dir / "b.h5").string() + "'"), std::string::npos) << e.what();
  }
  write_hdf5(dir / "r.h5", sample_info(), sample_runs());
  try {
    read_bode_hdf5(dir / "r.h5");
    ADD_FAILURE() << "read a run file as a bode file";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("/bode in '" + (dir / "r.h5").string() + "'"), std::string::npos) << e.what();
  }
}

TEST(Hdf5, KeepsTheRunOrderNotTheNameOrder) {
  TempDir dir;
  auto runs = sample_runs();
  std::swap(runs[0], runs[3]);  // "pid_tuned…" before "nsc…"
  write_hdf5(dir / "o.h5", sample_info(), runs);
  const auto back = read_hdf5(dir / "o.h5");
  ASSERT_EQ(back.size(), runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(back[i].id, runs[i].id);
}

TEST(Hdf5, EmptyFileInfoIsFilledIn) {
  TempDir dir;
  write_hdf5(dir / "e.h5", FileInfo{}, {});
  const FileInfo fi = read_file_info(dir / "e.h5");
  EXPECT_FALSE(fi.software_version.empty());
  EXPECT_EQ(fi.created_utc.size(), 20u) << fi.created_utc;  // 2024-01-02T03:04:05Z
  EXPECT_EQ(fi.created_utc.back(), 'Z');
  EXPECT_TRUE(read_hdf5(dir / "e.h5").empty());
}

TEST(Hdf5, LargeScenarioAttributeRoundTrips) {
  // More than the 64 KiB an attribute can hold in compact storage.
  TempDir dir;
  FileInfo info = sample_info();
  std::string yaml;
  for (int i = 0; i < 20000; ++i) yaml += "- case_" + std::to_string(i) + "\n";
  ASSERT_GT(yaml.size(), 100000u);
  info.scenario_yaml = yaml;
  write_hdf5(dir / "big.h5", info, sample_runs());
  EXPECT_EQ(read_file_info(dir / "big.h5").scenario_yaml, yaml);
}

// --- layout -----------------------------------------------------------------

struct Walk {
  std::vector<std::string> datasets_without_units;
  std::set<std::string> datasets, groups;
};

herr_t visit(hid_t obj, const char* name, const H5O_info_t* info, void* data) {
  auto* w = static_cast<Walk*>(data);
  if (info->type == H5O_TYPE_DATASET) {
    w->datasets.insert(name);
    if (H5Aexists_by_name(obj, name, "units", H5P_DEFAULT) <= 0) w->datasets_without_units.push_back(name);
  } else if (info->type == H5O_TYPE_GROUP) {
    w->groups.insert(name);
  }
  return 0;
}

TEST(Hdf5, EveryDatasetHasUnits) {
  TempDir dir;
  write_hdf5(dir / "u.h5", sample_info(), sample_runs());
  H5Handle f(H5Fopen((dir / "u.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  ASSERT_TRUE(f.valid());
  Walk w;
  ASSERT_GE(H5Ovisit(f.get(), H5_INDEX_NAME, H5_ITER_INC, visit, &w), 0);
  EXPECT_TRUE(w.datasets_without_units.empty()) << ::testing::PrintToString(w.datasets_without_units);
  // The layout of docs/hdf5-format.md.
  for (const char* d : {"summary", "runs/nsc__step_500nm/t", "runs/nsc__step_500nm/y", "runs/nsc__step_500nm/y_meas",
                        "runs/nsc__step_500nm/r", "runs/nsc__step_500nm/u", "runs/nsc__step_500nm/mode",
                        "runs/nsc__step_500nm/x", "runs/nsc__step_500nm/xe", "runs/nsc__step_500nm/events/t",
                        "runs/nsc__step_500nm/events/from", "runs/nsc__step_500nm/events/to",
                        "runs/nsc__step_500nm/design/rho", "runs/nsc__step_500nm/design/P",
                        "runs/nsc__step_500nm/design/K", "runs/nsc__step_500nm/design/K_physical",
                        "runs/nsc__step_500nm/design/mu", "runs/pid__step_500nm/x",
                        "runs/pid__step_500nm/events/t"})
    EXPECT_TRUE(w.datasets.count(d)) << d;
  for (const char* g : {"runs", "runs/nsc__step_500nm/metrics", "runs/nsc__step_500nm/solver_stats",
                        "runs/nsc__step_500nm/events", "runs/nsc__step_500nm/design"})
    EXPECT_TRUE(w.groups.count(g)) << g;
  EXPECT_FALSE(w.datasets.count("runs/pid__step_500nm/xe"));
  EXPECT_FALSE(w.groups.count("runs/pid__step_500nm/design"));
}

std::vector<std::string> read_string_array_attr(hid_t obj, const char* name) {
  H5Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  H5Handle type(H5Aget_type(a.get()), H5Tclose);
  H5Handle space(H5Aget_space(a.get()), H5Sclose);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get()));
  const std::size_t size = H5Tget_size(type.get());
  std::vector<char> buf(std::max<std::size_t>(n, 1) * size);
  EXPECT_GE(H5Aread(a.get(), type.get(), buf.data()), 0);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) out.emplace_back(buf.data() + i * size, strnlen(buf.data() + i * size, size));
  return out;
}

TEST(Hdf5, StringsAreFixedLengthUtf8) {
  TempDir dir;
  write_hdf5(dir / "s.h5", sample_info(), sample_runs());
  H5Handle f(H5Fopen((dir / "s.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  H5Handle g(H5Gopen2(f.get(), "/runs/nsc__step_500nm", H5P_DEFAULT), H5Gclose);
  ASSERT_TRUE(g.valid());
  for (const char* name : {"controller", "case", "status", "message"}) {
    H5Handle a(H5Aopen(g.get(), name, H5P_DEFAULT), H5Aclose);
    H5Handle t(H5Aget_type(a.get()), H5Tclose);
    EXPECT_EQ(H5Tget_class(t.get()), H5T_STRING) << name;
    EXPECT_EQ(H5Tis_variable_str(t.get()), 0) << name;
    EXPECT_EQ(H5Tget_cset(t.get()), H5T_CSET_UTF8) << name;
  }
  H5Handle root(H5Gopen2(f.get(), "/", H5P_DEFAULT), H5Gclose);
  int version = 0;
  H5Handle fv(H5Aopen(root.get(), "format_version", H5P_DEFAULT), H5Aclose);
  ASSERT_GE(H5Aread(fv.get(), H5T_NATIVE_INT, &version), 0);
  EXPECT_EQ(version, 1);
}

TEST(Hdf5, DesignAndStateUnits) {
  TempDir dir;
  write_hdf5(dir / "d.h5", sample_info(), sample_runs());
  H5Handle f(H5Fopen((dir / "d.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  const auto units = [&](const char* path) {
    H5Handle d(H5Dopen2(f.get(), path, H5P_DEFAULT), H5Dclose);
    return read_string_array_attr(d.get(), "units");
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(units("/runs/nsc__step_500nm/design/P"), (V{"1/m^2", "s/m^2", "s/m^2", "s^2/m^2"}));
  EXPECT_EQ(units("/runs/nsc__step_500nm/design/K"), (V{"1/m", "s/m"}));
  EXPECT_EQ(units("/runs/nsc__step_500nm/design/K_physical"), (V{"1", "s"}));
  EXPECT_EQ(units("/runs/nsc__step_500nm/design/rho"), (V{"1"}));
  EXPECT_EQ(units("/runs/nsc__step_500nm/x"), (V{"m", "m/s"}));
  EXPECT_EQ(units("/runs/nsc__step_500nm/xe"), (V{"m", "m/s"}));
  EXPECT_EQ(units("/runs/nsc__step_500nm/t"), (V{"s"}));
  EXPECT_EQ(units("/runs/nsc__step_500nm/mode"), (V{"1"}));
  H5Handle x(H5Dopen2(f.get(), "/runs/nsc__step_500nm/x", H5P_DEFAULT), H5Dclose);
  EXPECT_EQ(read_string_array_attr(x.get(), "names"), (V{"y", "ydot"}));
  H5Handle m(H5Gopen2(f.get(), "/runs/nsc__step_500nm/metrics", H5P_DEFAULT), H5Gclose);
  EXPECT_EQ(read_string_array_attr(m.get(), "units_settling_time_s"), (V{"s"}));
  EXPECT_EQ(read_string_array_attr(m.get(), "units_iae"), (V{"m*s"}));
}

TEST(Hdf5, SummaryHasOneRowPerRunWithUnits) {
  TempDir dir;
  const auto runs = sample_runs();
  write_hdf5(dir / "sum.h5", sample_info(), runs);
  H5Handle f(H5Fopen((dir / "sum.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  H5Handle d(H5Dopen2(f.get(), "/summary", H5P_DEFAULT), H5Dclose);
  ASSERT_TRUE(d.valid());
  H5Handle type(H5Dget_type(d.get()), H5Tclose);
  ASSERT_EQ(H5Tget_class(type.get()), H5T_COMPOUND);
  const std::vector<std::string> fields = {"run", "controller", "controller_type", "case", "step_m", "status",
                                           "settling_time_s", "settled", "overshoot", "iae", "peak_abs_u",
                                           "saturated_time_s", "switches"};
  ASSERT_EQ(H5Tget_nmembers(type.get()), static_cast<int>(fields.size()));
  for (unsigned i = 0; i < fields.size(); ++i) {
    char* name = H5Tget_member_name(type.get(), i);
    EXPECT_EQ(std::string(name), fields[i]);
    H5free_memory(name);
  }
  H5Handle space(H5Dget_space(d.get()), H5Sclose);
  EXPECT_EQ(H5Sget_simple_extent_npoints(space.get()), static_cast<hssize_t>(runs.size()));
  const auto units = read_string_array_attr(d.get(), "units");
  ASSERT_EQ(units.size(), fields.size());
  EXPECT_EQ(units[4], "m");
  EXPECT_EQ(units[6], "s");
  EXPECT_EQ(units[9], "m*s");
  EXPECT_EQ(read_string_array_attr(d.get(), "fields"), fields);

  // Read two members by name into a memory struct.
  struct Row { double ts; int switches; };
  H5Handle mem(H5Tcreate(H5T_COMPOUND, sizeof(Row)), H5Tclose);
  H5Tinsert(mem.get(), "settling_time_s", HOFFSET(Row, ts), H5T_NATIVE_DOUBLE);
  H5Tinsert(mem.get(), "switches", HOFFSET(Row, switches), H5T_NATIVE_INT);
  std::vector<Row> rows(runs.size());
  ASSERT_GE(H5Dread(d.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()), 0);
  EXPECT_EQ(rows[0].ts, runs[0].metrics.settling_time_s);
  EXPECT_EQ(rows[0].switches, 2);
  EXPECT_TRUE(std::isnan(rows[1].ts));
}

// --- atomic writes and errors ------------------------------------------------

TEST(Hdf5, InterruptedWriteLeavesNoFile) {
  TempDir dir;
  auto runs = sample_runs();
  RunRecord bad = runs[1];
  bad.id = "bad__step";
  bad.trace.y.pop_back();  // inconsistent column lengths
  runs.insert(runs.begin() + 2, bad);  // after two good runs
  const fs::path file = dir / "x.h5";
  try {
    write_hdf5(file, sample_info(), runs);
    FAIL() << "write_hdf5 did not throw";
  } catch (const OutputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("bad__step"), std::string::npos) << msg;
    EXPECT_NE(msg.find("column y"), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(dir / "x.h5.partial"));
  EXPECT_EQ(open_hdf5_objects(), 0);
}

TEST(Hdf5, InterruptedWriteLeavesAnExistingFileUntouched) {
  TempDir dir;
  const fs::path file = dir / "keep.h5";
  write_hdf5(file, sample_info(), sample_runs());
  const std::string before = slurp(file);
  auto runs = sample_runs();
  runs[2].trace.x.pop_back();  // x has N*nx − 1 values
  EXPECT_THROW(write_hdf5(file, sample_info(), runs), OutputError);
  EXPECT_EQ(slurp(file), before);
  EXPECT_FALSE(fs::exists(dir / "keep.h5.partial"));
  EXPECT_EQ(read_hdf5(file).size(), sample_runs().size());
}

TEST(Hdf5, RejectsBadRuns) {
  TempDir dir;
  const auto expect_error = [&](std::vector<RunRecord> runs, const std::string& needle) {
    try {
      write_hdf5(dir / "r.h5", sample_info(), runs);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const SimulationError& e) {  // OutputError is a SimulationError
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir / "r.h5"));
    EXPECT_FALSE(fs::exists(dir / "r.h5.partial"));
  };
  auto runs = sample_runs();
  runs[1].id = runs[0].id;
  expect_error(runs, "duplicate run id");
  runs = sample_runs();
  runs[0].id = "a/b";
  expect_error(runs, "'/'");
  runs = sample_runs();
  runs[0].trace.t[5] = runs[0].trace.t[3];
  expect_error(runs, "nondecreasing at row 5");
  runs = sample_runs();
  runs[0].trace.xe_units.pop_back();
  expect_error(runs, "xe has 2 names and 1 units");
  runs = sample_runs();
  runs[0].design[1].K.resize(3);
  expect_error(runs, "design level 1");
  runs = sample_runs();
  runs[0].trace.mode.push_back(0);
  expect_error(runs, "column mode");
}

TEST(Hdf5, UnwritableDirectoryNamesThePath) {
  TempDir dir;
  // Running as root defeats permission bits: use a directory that does not
  // exist and one whose "parent" is a regular file.
  std::ofstream(dir / "plain") << "x";
  for (const fs::path& file : {dir / "missing" / "out.h5", dir / "plain" / "out.h5"}) {
    testing::internal::CaptureStderr();
    try {
      write_hdf5(file, sample_info(), sample_runs());
      ADD_FAILURE() << "no error for " << file;
    } catch (const OutputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(file.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find("H5Fcreate"), std::string::npos) << msg;
    }
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(err, "") << "HDF5 printed its error stack";
    EXPECT_FALSE(fs::exists(file));
  }
}

TEST(Hdf5, ReaderErrorsNameTheFile) {
  TempDir dir;
  const fs::path missing = dir / "nope.h5";
  testing::internal::CaptureStderr();
  try {
    read_hdf5(missing);
    ADD_FAILURE() << "no error";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("H5Fopen"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "text.h5") << "not hdf5";
  EXPECT_THROW(read_file_info(dir / "text.h5"), OutputError);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(Hdf5, RealisticFileIsSmallAndFast) {
  // 32 runs of 5000 rows (the size of a scenario file).
  TempDir dir;
  std::vector<RunRecord> runs;
  const auto base = sample_runs();
  for (int i = 0; i < 32; ++i) {
    RunRecord r = base[static_cast<std::size_t>(i % 2)];
    r.id = r.controller + "__case" + std::to_string(i);
    r.case_name = "case" + std::to_string(i);
    r.trace = make_trace(5000, r.step_m, !r.design.empty(), r.design.empty() ? -1 : 1);
    runs.push_back(r);
  }
  const auto t0 = std::chrono::steady_clock::now();
  write_hdf5(dir / "big.h5", sample_info(), runs);
  const double write_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto back = read_hdf5(dir / "big.h5");
  ASSERT_EQ(back.size(), 32u);
  expect_same_run(runs[7], back[7]);
  EXPECT_LT(write_s, 2.0);
  // ~ (5 columns + mode/2 + x 2 + xe 2) × 8 B × 5000 rows × 32 runs ≈ 12 MB at most
  EXPECT_LT(fs::file_size(dir / "big.h5"), 16u << 20);
}

TEST(Hdf5, OnlineMetricsFeedTheWriter) {
  // The pieces fit together: metrics computed online from a trace round-trip.
  TempDir dir;
  RunRecord r = sample_runs()[0];
  OnlineMetrics m(r.step_m);
  for (std::size_t k = 0; k < r.trace.size(); ++k)
    m.add(r.trace.t[k], r.trace.y[k], r.trace.r[k], r.trace.u[k], r.trace.u[k] >= 12.5e-6);
  for (std::size_t k = 0; k < r.events.size(); ++k) m.add_switch();
  r.metrics = m.finish();
  write_hdf5(dir / "m.h5", sample_info(), {r});
  const auto back = read_hdf5(dir / "m.h5");
  ASSERT_EQ(back.size(), 1u);
  expect_same_run(r, back[0]);
}

}  // namespace
}  // namespace test_hdf5
}  // namespace pztsim::output
