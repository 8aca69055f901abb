#include "output/hdf5_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

#include "core/interrupt.hpp"
#include "output/h5.hpp"
#include "output/unit_algebra.hpp"

namespace pztsim::output {

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// ===========================================================================
// writer
// ===========================================================================
namespace {

using h5::check;
using h5::Id;
using h5::Loc;
using h5::make;

[[noreturn]] void bad_run(std::size_t index, const RunRecord& run, const std::string& msg) {
  throw OutputError("run " + std::to_string(index) + " '" + run.id + "': " + msg);
}

/// The checks on a run that the file layout relies on.
void validate(std::size_t index, const RunRecord& run, const std::set<std::string>& ids_so_far) {
  if (run.id.empty()) bad_run(index, run, "the run id is empty");
  if (run.id.find('/') != std::string::npos || run.id == "." || run.id == "..")
    bad_run(index, run, "the run id must not contain '/' or be '.' or '..'");
  if (ids_so_far.count(run.id) != 0) bad_run(index, run, "duplicate run id");
  const Trace& tr = run.trace;
  const std::size_t n = tr.t.size();
  const auto col = [&](const char* name, std::size_t size) {
    if (size != n)
      bad_run(index, run,
              "trace column " + std::string(name) + " has " + std::to_string(size) + " rows but t has " +
                  std::to_string(n));
  };
  col("y", tr.y.size());
  col("y_meas", tr.y_meas.size());
  col("r", tr.r.size());
  col("u", tr.u.size());
  col("mode", tr.mode.size());
  for (std::size_t k = 1; k < n; ++k) {
    if (!(tr.t[k] >= tr.t[k - 1])) {
      std::ostringstream s;
      s.precision(17);
      s << "trace time is not nondecreasing at row " << k << " (t = " << tr.t[k - 1] << " then " << tr.t[k] << ")";
      bad_run(index, run, s.str());
    }
  }
  const auto state = [&](const char* name, std::size_t dim, std::size_t values, std::size_t names, std::size_t units) {
    if (values != n * dim)
      bad_run(index, run,
              std::string(name) + " has " + std::to_string(values) + " values, expected N*" + name +
                  "_dim = " + std::to_string(n) + "*" + std::to_string(dim));
    if (names != dim || units != dim)
      bad_run(index, run,
              std::string(name) + " has " + std::to_string(names) + " names and " + std::to_string(units) +
                  " units for " + std::to_string(dim) + " columns");
  };
  state("x", tr.nx, tr.x.size(), tr.x_names.size(), tr.x_units.size());
  state("xe", tr.nxe, tr.xe.size(), tr.xe_names.size(), tr.xe_units.size());
  if (!run.design.empty()) {
    const Eigen::Index dim = run.design.front().P.rows();
    for (std::size_t l = 0; l < run.design.size(); ++l) {
      const LevelDesign& d = run.design[l];
      if (d.P.rows() != dim || d.P.cols() != dim || d.K.size() != dim || d.K_physical.size() != dim)
        bad_run(index, run,
                "design level " + std::to_string(l) + " has P " + std::to_string(d.P.rows()) + "x" +
                    std::to_string(d.P.cols()) + ", K of " + std::to_string(d.K.size()) + " and K_physical of " +
                    std::to_string(d.K_physical.size()) + " entries; expected n = " + std::to_string(dim));
    }
  }
}

void write_run(const Loc& runs, std::size_t index, const RunRecord& run) {
  Id g = runs.create_group(run.id);
  const Loc r(g.get(), runs.child(run.id), runs.file());
  r.write_int("index", static_cast<int>(index));
  r.write_string("controller", run.controller);
  r.write_string("controller_type", run.controller_type);
  r.write_string("case", run.case_name);
  r.write_double("step_m", run.step_m);
  r.write_string("status", run.status);
  r.write_string("message", run.message);
  r.write_string("failure", run.failure);
  r.write_string("end_limit", run.end_limit);
  r.write_strings("warnings", run.warnings);
  r.write_string("solver", run.solver);
  r.write_double("wall_time_s", run.wall_time_s);

  const Trace& tr = run.trace;
  const hsize_t n = tr.t.size();
  r.write_doubles("t", tr.t, {n}, "s");
  r.write_doubles("y", tr.y, {n}, "m");
  r.write_doubles("y_meas", tr.y_meas, {n}, "m");
  r.write_doubles("r", tr.r, {n}, tr.command_unit);
  r.write_doubles("u", tr.u, {n}, tr.command_unit);
  if (!tr.v_amp.empty()) r.write_doubles("v_amp", tr.v_amp, {n}, "V");
  if (!std::isnan(run.loop_width_ratio)) r.write_double("loop_width_ratio", run.loop_width_ratio);
  r.write_ints("mode", tr.mode, "1");
  {
    Id d = r.write_doubles("x", tr.x, {n, tr.nx}, tr.x_units);
    Loc(d.get(), r.child("x"), r.file()).write_strings("names", tr.x_names);
  }
  if (tr.nxe > 0) {
    Id d = r.write_doubles("xe", tr.xe, {n, tr.nxe}, tr.xe_units);
    Loc(d.get(), r.child("xe"), r.file()).write_strings("names", tr.xe_names);
  }

  {  // events
    Id eg = r.create_group("events");
    const Loc e(eg.get(), r.child("events"), r.file());
    std::vector<double> t;
    std::vector<int> from, to;
    for (const auto& ev : run.events) {
      t.push_back(ev.t);
      from.push_back(ev.from);
      to.push_back(ev.to);
    }
    e.write_doubles("t", t, {t.size()}, "s");
    e.write_ints("from", from, "1");
    e.write_ints("to", to, "1");
  }

  if (!run.design.empty()) {
    Id dg = r.create_group("design");
    const Loc d(dg.get(), r.child("design"), r.file());
    const std::size_t levels = run.design.size();
    const auto dim = static_cast<std::size_t>(run.design.front().P.rows());
    // The design state is x_e, whose units the trace carries (unknown where no form
    // of the model makes them certain, and then so are those derived from them).
    std::vector<std::string> state_units(dim, kUnknownUnit), k_units(dim), kp_units(dim), p_units(dim * dim);
    if (tr.xe_units.size() == dim) state_units = tr.xe_units;
    const auto known = [](const std::string& u) { return u != kUnknownUnit; };
    for (std::size_t j = 0; j < dim; ++j) {
      k_units[j] = known(state_units[j]) ? unit_quotient("1", state_units[j]) : kUnknownUnit;
      kp_units[j] = known(state_units[j]) ? unit_quotient("m", state_units[j]) : kUnknownUnit;
      for (std::size_t i = 0; i < dim; ++i)
        p_units[i * dim + j] = known(state_units[i]) && known(state_units[j])
                                   ? unit_inverse_product(state_units[i], state_units[j])
                                   : kUnknownUnit;
    }
    d.write_strings("state_units", state_units);
    d.write_string("input_units", "m");

    std::vector<double> rho, mu, P, K, Kp;
    for (const auto& lv : run.design) {
      rho.push_back(lv.rho);
      mu.push_back(lv.mu);
      for (std::size_t i = 0; i < dim; ++i) {
        for (std::size_t j = 0; j < dim; ++j)
          P.push_back(lv.P(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)));
        K.push_back(lv.K(static_cast<Eigen::Index>(i)));
        Kp.push_back(lv.K_physical(static_cast<Eigen::Index>(i)));
      }
    }
    d.write_doubles("rho", rho, {levels}, "1");
    d.write_doubles("P", P, {levels, dim, dim}, p_units);
    d.write_doubles("K", K, {levels, dim}, k_units);
    d.write_doubles("K_physical", Kp, {levels, dim}, kp_units);
    d.write_doubles("mu", mu, {levels}, "1");
  }

  {  // metrics
    Id mg = r.create_group("metrics");
    const Loc m(mg.get(), r.child("metrics"), r.file());
    const Metrics& mt = run.metrics;
    const auto dbl = [&m](const char* name, double v, const char* units) {
      m.write_double(name, v);
      m.write_string(std::string("units_") + name, units);
    };
    const auto in = [&m](const char* name, int v, const char* units) {
      m.write_int(name, v);
      m.write_string(std::string("units_") + name, units);
    };
    dbl("settling_time_s", mt.settling_time_s, "s");
    in("settled", mt.settled ? 1 : 0, "1");
    dbl("overshoot", mt.overshoot, "1");
    dbl("iae", mt.iae, "m*s");
    dbl("peak_abs_u", mt.peak_abs_u, "m");
    dbl("peak_abs_command", mt.peak_abs_command, "m");
    dbl("peak_command_rate", mt.peak_command_rate, "m/s");
    dbl("saturated_time_s", mt.saturated_time_s, "s");
    dbl("saturated_command_s", mt.saturated_command_s, "s");
    dbl("saturated_dac_s", mt.saturated_dac_s, "s");
    dbl("saturated_amp_range_s", mt.saturated_amp_range_s, "s");
    dbl("saturated_amp_slew_s", mt.saturated_amp_slew_s, "s");
    in("switches", mt.switches, "1");
    dbl("band_m", mt.band_m, "m");
    if (mt.settle_on != "y") {  // only when asked: a file judged on y is as before
      m.write_string("settle_on", mt.settle_on);
      dbl("settling_time_true_s", mt.settling_time_true_s, "s");
      in("settled_true", mt.settled_true ? 1 : 0, "1");
    }
  }

  if (run.case_type != "step") {
    // A case beyond a step: its type and per-segment metrics (docs/hdf5-format.md).
    r.write_string("case_type", run.case_type);
    Id seg_group = r.create_group("segments");
    const Loc sgl(seg_group.get(), r.child("segments"), r.file());
    const std::size_t ns = run.segments.size();
    std::vector<int> seg_index, settled;
    std::vector<std::string> kinds;
    for (const auto& sg : run.segments) {
      seg_index.push_back(sg.index);
      settled.push_back(sg.settled ? 1 : 0);
      kinds.push_back(sg.kind);
    }
    const auto col = [&](const char* key, double SegmentMetrics::*field, const char* units) {
      std::vector<double> v;
      v.reserve(ns);
      for (const auto& sg : run.segments) v.push_back(sg.*field);
      sgl.write_doubles(key, v, {ns}, units);
    };
    sgl.write_strings("kinds", kinds);
    sgl.write_ints("index", seg_index, "1");
    col("t_start", &SegmentMetrics::t_start, "s");
    col("t_end", &SegmentMetrics::t_end, "s");
    col("r_from", &SegmentMetrics::r_from, "m");
    col("r_to", &SegmentMetrics::r_to, "m");
    col("measure_from", &SegmentMetrics::measure_from, "s");
    col("measure_to", &SegmentMetrics::measure_to, "s");
    col("settling_time_s", &SegmentMetrics::settling_time_s, "s");
    sgl.write_ints("settled", settled, "1");
    col("overshoot", &SegmentMetrics::overshoot, "1");
    col("iae", &SegmentMetrics::iae, "m*s");
    col("rms_error", &SegmentMetrics::rms_error, "m");
    col("peak_error", &SegmentMetrics::peak_error, "m");
    col("gain", &SegmentMetrics::gain, "1");
    col("phase_deg", &SegmentMetrics::phase_deg, "deg");
  }

  {  // solver stats
    Id sg = r.create_group("solver_stats");
    const Loc s(sg.get(), r.child("solver_stats"), r.file());
    const SolverStats& st = run.stats;
    s.write_long("steps", st.steps);
    s.write_long("rhs_evals", st.rhs_evals);
    s.write_long("jac_evals", st.jac_evals);
    s.write_long("nonlinear_iters", st.nonlinear_iters);
    s.write_long("error_test_fails", st.error_test_fails);
    s.write_long("root_evals", st.root_evals);
    s.write_long("restarts", st.restarts);
    s.write_long("guard_events", st.guard_events);
    s.write_long("clock_ticks", st.clock_ticks);
  }
}

// --- /summary ----------------------------------------------------------------

struct SummaryField {
  const char* name;
  enum Kind { kString, kDouble, kInt } kind;
  const char* units;
};

constexpr SummaryField kSummaryFields[] = {
    {"run", SummaryField::kString, ""},
    {"controller", SummaryField::kString, ""},
    {"controller_type", SummaryField::kString, ""},
    {"case", SummaryField::kString, ""},
    {"step_m", SummaryField::kDouble, "m"},
    {"status", SummaryField::kString, ""},
    {"settling_time_s", SummaryField::kDouble, "s"},
    {"settled", SummaryField::kInt, "1"},
    {"overshoot", SummaryField::kDouble, "1"},
    {"iae", SummaryField::kDouble, "m*s"},
    {"peak_abs_u", SummaryField::kDouble, "m"},
    {"saturated_time_s", SummaryField::kDouble, "s"},
    {"switches", SummaryField::kInt, "1"},
};
constexpr std::size_t kNumSummaryFields = sizeof kSummaryFields / sizeof kSummaryFields[0];

struct SummaryValue {
  std::string s;
  double d = 0;
  int i = 0;
};

void put(SummaryValue& v, const std::string& s) { v.s = s; }
void put(SummaryValue& v, double d) { v.d = d; }
void put(SummaryValue& v, int i) { v.i = i; }

/// A row of a table of N fields from its values in the fields' order, each kept in the
/// member its type names (a string in s, a double in d, an int in i).
template <std::size_t N, class... T>
std::vector<SummaryValue> row_of(const T&... values) {
  static_assert(sizeof...(T) == N, "one value per field");
  std::vector<SummaryValue> row(N);
  std::size_t k = 0;
  (put(row[k++], values), ...);
  return row;
}

std::vector<SummaryValue> summary_row(const RunRecord& run) {
  const Metrics& m = run.metrics;
  return row_of<kNumSummaryFields>(run.id, run.controller, run.controller_type, run.case_name, run.step_m, run.status,
                                   m.settling_time_s, m.settled ? 1 : 0, m.overshoot, m.iae, m.peak_abs_u,
                                   m.saturated_time_s, m.switches);
}

/// Writes the compound dataset `name` of root: one row per entry of rows, the
/// members of `fields` packed in order, strings fixed-length (longest + 1), with the
/// attributes fields and units.
void write_rows(const Loc& root, const char* name, const SummaryField* fields, std::size_t num_fields,
                const std::vector<std::vector<SummaryValue>>& rows) {
  const std::string w = root.what(name);

  // Layout: fields packed in order; strings fixed-length (longest + 1).
  std::vector<std::size_t> size(num_fields), offset(num_fields);
  std::size_t row_size = 0;
  for (std::size_t f = 0; f < num_fields; ++f) {
    switch (fields[f].kind) {
      case SummaryField::kString: {
        std::size_t len = 1;
        for (const auto& row : rows) len = std::max(len, row[f].s.size() + 1);
        size[f] = len;
        break;
      }
      case SummaryField::kDouble:
        size[f] = sizeof(double);
        break;
      case SummaryField::kInt:
        size[f] = sizeof(int);
        break;
    }
    offset[f] = row_size;
    row_size += size[f];
  }

  const auto compound = [&](hid_t dbl, hid_t in) {
    Id t = make(H5Tcreate(H5T_COMPOUND, row_size), H5Tclose, "H5Tcreate", w);
    for (std::size_t f = 0; f < num_fields; ++f) {
      hid_t member = dbl;
      Id str;
      if (fields[f].kind == SummaryField::kString) {
        str = h5::string_type(size[f], w);
        member = str.get();
      } else if (fields[f].kind == SummaryField::kInt) {
        member = in;
      }
      check(H5Tinsert(t.get(), fields[f].name, offset[f], member), "H5Tinsert", w);
    }
    return t;
  };
  Id mem_type = compound(H5T_NATIVE_DOUBLE, H5T_NATIVE_INT);
  Id file_type = compound(H5T_IEEE_F64LE, H5T_STD_I32LE);

  std::vector<unsigned char> buf(std::max<std::size_t>(rows.size(), 1) * row_size, 0);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    unsigned char* base = buf.data() + k * row_size;
    for (std::size_t f = 0; f < num_fields; ++f) {
      const SummaryValue& v = rows[k][f];
      switch (fields[f].kind) {
        case SummaryField::kString:
          // The field is longest + 1 bytes and the buffer starts zeroed: the terminator is there.
          std::copy(v.s.begin(), v.s.end(), base + offset[f]);
          break;
        case SummaryField::kDouble:
          std::memcpy(base + offset[f], &v.d, sizeof v.d);
          break;
        case SummaryField::kInt:
          std::memcpy(base + offset[f], &v.i, sizeof v.i);
          break;
      }
    }
  }
  Id d = root.write_dataset(name, file_type.get(), mem_type.get(), {rows.size()}, buf.data());
  const Loc s(d.get(), root.child(name), root.file());
  std::vector<std::string> names, units;
  for (std::size_t f = 0; f < num_fields; ++f) {
    names.emplace_back(fields[f].name);
    units.emplace_back(fields[f].units);
  }
  s.write_strings("fields", names);
  s.write_strings("units", units);
}

void write_summary(const Loc& root, const std::vector<RunRecord>& runs) {
  std::vector<std::vector<SummaryValue>> rows;
  rows.reserve(runs.size());
  for (const auto& run : runs) rows.push_back(summary_row(run));
  write_rows(root, "summary", kSummaryFields, kNumSummaryFields, rows);
}

// --- /segment_summary ----------------------------------------------------------

constexpr SummaryField kSegmentFields[] = {
    {"run", SummaryField::kString, ""},
    {"controller", SummaryField::kString, ""},
    {"case", SummaryField::kString, ""},
    {"case_type", SummaryField::kString, ""},
    {"segment", SummaryField::kInt, "1"},
    {"kind", SummaryField::kString, ""},
    {"t_start", SummaryField::kDouble, "s"},
    {"t_end", SummaryField::kDouble, "s"},
    {"settling_time_s", SummaryField::kDouble, "s"},
    {"settled", SummaryField::kInt, "1"},
    {"overshoot", SummaryField::kDouble, "1"},
    {"iae", SummaryField::kDouble, "m*s"},
    {"rms_error", SummaryField::kDouble, "m"},
    {"peak_error", SummaryField::kDouble, "m"},
    {"gain", SummaryField::kDouble, "1"},
    {"phase_deg", SummaryField::kDouble, "deg"},
};

/// One row per segment of every run of a case beyond a step; written only when there
/// is such a run (a file of step cases is the one it was before).
void write_segment_summary(const Loc& root, const std::vector<RunRecord>& runs) {
  std::vector<std::vector<SummaryValue>> rows;
  for (const auto& run : runs)
    for (const auto& sg : run.segments)
      rows.push_back(row_of<std::size(kSegmentFields)>(run.id, run.controller, run.case_name, run.case_type, sg.index,
                                                       sg.kind, sg.t_start, sg.t_end, sg.settling_time_s,
                                                       sg.settled ? 1 : 0, sg.overshoot, sg.iae, sg.rms_error,
                                                       sg.peak_error, sg.gain, sg.phase_deg));
  bool any = false;
  for (const auto& run : runs) any = any || run.case_type != "step";
  if (any) write_rows(root, "segment_summary", kSegmentFields, std::size(kSegmentFields), rows);
}

/// Writes a file as FILE.partial with the root attributes of `info`, lets `body`
/// fill the root group, and renames it to FILE once complete (see write_hdf5).
template <class Body>
void write_atomically(const std::filesystem::path& file, const FileInfo& info, const char* who, Body&& body) {
  const h5::ErrorSilencer quiet;
  std::filesystem::path partial = file;
  partial += ".partial";
  const std::string partial_s = partial.string();
  bool created = false;
  try {
    {
      Id f = h5::create_file(partial_s);
      created = true;
      const Loc root(f.get(), "/", partial_s);
      h5::write_file_info(root, info);
      body(root, partial_s);
      f.close_checked("H5Fclose", "'" + partial_s + "'");
    }
    h5::fsync_file(partial);
    // The last point at which an interrupt (SIGINT, SIGTERM) leaves no file.
    throw_if_interrupted();
    std::error_code ec;
    std::filesystem::rename(partial, file, ec);
    if (ec) throw OutputError("rename to '" + file.string() + "' failed: " + ec.message());
  } catch (const Interrupted&) {
    std::error_code ec;
    if (created) std::filesystem::remove(partial, ec);
    throw;
  } catch (const std::exception& e) {
    if (created) {
      std::error_code ec;
      std::filesystem::remove(partial, ec);
    }
    throw OutputError(std::string(who) + " '" + file.string() + "': " + e.what());
  }
}

void write_curve(const Loc& parent, const std::string& name, const FrequencyCurve& c) {
  const std::size_t n = c.f_hz.size();
  if (c.mag_db.size() != n || c.phase_deg.size() != n || (!c.residual.empty() && c.residual.size() != n))
    throw OutputError("curve '" + name + "': f_hz, mag_db, phase_deg (and residual) differ in length");
  Id g = parent.create_group(name);
  const Loc l(g.get(), parent.child(name), parent.file());
  l.write_doubles("f", c.f_hz, {n}, "Hz");
  l.write_doubles("mag_db", c.mag_db, {n}, "dB");
  l.write_doubles("phase_deg", c.phase_deg, {n}, "deg");
  if (!c.residual.empty()) l.write_doubles("residual", c.residual, {n}, "1");
  l.write_string("description", c.description);
}

}  // namespace

void write_bode_hdf5(const std::filesystem::path& file, const FileInfo& info, const BodeRecord& b) {
  write_atomically(file, info, "write_bode_hdf5", [&](const Loc& root, const std::string& path) {
    Id g = root.create_group("bode");
    const Loc l(g.get(), "/bode", path);
    l.write_string("input", b.input);
    l.write_string("output", b.output);
    l.write_string("operating_point", b.operating_point);
    l.write_string("reference", b.reference);
    for (const auto& [k, v] : b.numbers) l.write_double(k, v);
    write_curve(l, "linearized", b.linearized);
    if (!b.sweep.f_hz.empty()) write_curve(l, "sweep", b.sweep);
    if (!b.model1.f_hz.empty()) write_curve(l, "model1", b.model1);  // only when the scenario asks for it
  });
}

void write_hdf5(const std::filesystem::path& file, const FileInfo& info, const std::vector<RunRecord>& runs) {
  write_atomically(file, info, "write_hdf5", [&](const Loc& root, const std::string& partial_s) {
    Id gcpl = make(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "H5Pcreate", root.what("runs"));
    check(H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
          "H5Pset_link_creation_order", root.what("runs"));
    {
      Id rg = root.create_group("runs", gcpl.get());
      const Loc rl(rg.get(), "/runs", partial_s);
      std::set<std::string> ids;
      for (std::size_t i = 0; i < runs.size(); ++i) {
        validate(i, runs[i], ids);
        write_run(rl, i, runs[i]);
        ids.insert(runs[i].id);
      }
    }
    write_summary(root, runs);
    write_segment_summary(root, runs);
  });
}

}  // namespace pztsim::output
