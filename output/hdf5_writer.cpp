#include "output/hdf5_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <memory>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

#include "core/interrupt.hpp"
#include "output/h5.hpp"
#include "output/run_layout.hpp"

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

/// The HDF5 side of a run's layout (output/run_layout.hpp): one group of the file.
class H5Sink final : public LayoutSink {
 public:
  H5Sink(Id id, const Loc& parent, const std::string& name)
      : id_(std::move(id)), loc_(id_.get(), parent.child(name), parent.file()) {}

  void attr_int(const std::string& name, int v) override { loc_.write_int(name, v); }
  void attr_long(const std::string& name, long v) override { loc_.write_long(name, v); }
  void attr_double(const std::string& name, double v) override { loc_.write_double(name, v); }
  void attr_string(const std::string& name, const std::string& v) override { loc_.write_string(name, v); }
  void attr_strings(const std::string& name, const std::vector<std::string>& v) override {
    loc_.write_strings(name, v);
  }
  void doubles(const std::string& name, const std::vector<double>& v, const std::vector<std::size_t>& dims,
               const std::string& units) override {
    loc_.write_doubles(name, v, hdims(dims), units);
  }
  void doubles(const std::string& name, const std::vector<double>& v, const std::vector<std::size_t>& dims,
               const std::vector<std::string>& units, const std::vector<std::string>* names) override {
    Id d = loc_.write_doubles(name, v, hdims(dims), units);
    if (names != nullptr) loc_.at(d, name).write_strings("names", *names);
  }
  void ints(const std::string& name, const std::vector<int>& v, const std::string& units) override {
    loc_.write_ints(name, v, units);
  }
  std::unique_ptr<LayoutSink> group(const std::string& name) override {
    return std::make_unique<H5Sink>(loc_.create_group(name), loc_, name);
  }

 private:
  static std::vector<hsize_t> hdims(const std::vector<std::size_t>& dims) {
    return std::vector<hsize_t>(dims.begin(), dims.end());
  }
  Id id_;
  Loc loc_;
};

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
        H5Sink g(rl.create_group(runs[i].id), rl, runs[i].id);
        lay_out_run(g, i, runs[i]);
        ids.insert(runs[i].id);
      }
    }
    write_summary(root, runs);
    write_segment_summary(root, runs);
  });
}

}  // namespace pztsim::output
