#include "output/study_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <exception>
#include <initializer_list>
#include <limits>
#include <map>
#include <new>
#include <set>
#include <stdexcept>
#include <system_error>
#include <tuple>
#include <utility>

#include "output/h5.hpp"

namespace pztsim::output {

std::string StudyLayout::cell_label(std::size_t cell) const {
  const std::string name = cell < cases.size() ? cases[cell] : "?";
  const std::uint32_t j = segment(cell);
  return j == 0 ? name : name + " #" + std::to_string(j);
}

const char* study_status_name(StudyStatus s) {
  switch (s) {
    case StudyStatus::ok:
      return "ok";
    case StudyStatus::failed:
      return "failed";
    case StudyStatus::invalid_parameters:
      return "invalid_parameters";
    case StudyStatus::unstable:
      return "unstable";
  }
  return "unknown";
}

namespace {

using h5::check;
using h5::Id;
using h5::Loc;
using h5::make;

constexpr StudyStatus kStatuses[] = {StudyStatus::ok, StudyStatus::failed, StudyStatus::invalid_parameters,
                                     StudyStatus::unstable};
constexpr std::size_t kNumStatuses = sizeof kStatuses / sizeof kStatuses[0];

/// The float64 metrics of a row, in the order of the table, with their units.
constexpr const char* kMetricNames[] = {"settling_time_s", "overshoot",  "iae",  "peak_abs_u", "saturated_time_s",
                                        "rms_error",       "peak_error", "gain", "phase_deg"};
constexpr const char* kMetricUnits[] = {"s", "1", "m*s", "m", "s", "m", "m", "1", "deg"};
constexpr std::size_t kNumMetrics = sizeof kMetricNames / sizeof kMetricNames[0];
/// The metrics that a file of an older pztsim (no segment column) has: the first five.
constexpr std::size_t kNumMetricsBeforeSegments = 5;

/// The names of the fields that are always there: no parameter column or spec may take one.
constexpr const char* kFixedFields[] = {"sample",        "controller",    "case",          "segment",
                                        "status",        "settled",       "switches",      kMetricNames[0],
                                        kMetricNames[1], kMetricNames[2], kMetricNames[3], kMetricNames[4],
                                        kMetricNames[5], kMetricNames[6], kMetricNames[7], kMetricNames[8]};

bool is_cell_kind(const std::string& k) {
  return k == "step" || k == "stair" || k == "trace" || k == "retrace" || k == "sine";
}

double* metric_field(StudyRow& r, std::size_t k) {
  double* const fields[kNumMetrics] = {&r.settling_time_s, &r.overshoot,  &r.iae,  &r.peak_abs_u, &r.saturated_time_s,
                                       &r.rms_error,       &r.peak_error, &r.gain, &r.phase_deg};
  return fields[k];
}
double metric_value(const StudyRow& r, std::size_t k) { return *metric_field(const_cast<StudyRow&>(r), k); }

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

/// The byte layout of one row of /montecarlo/samples: the fields packed in the
/// order of the table (no padding anywhere), the same in memory and in the file.
struct RowLayout {
  std::size_t n_params = 0, n_specs = 0;
  std::size_t controller_size = 1, case_size = 1;  ///< the fixed-length strings, terminator included
  /// The segment column and the metrics after the first five: false only for a file of
  /// an older pztsim, read back.
  bool segments = true;
  std::size_t n_metrics = kNumMetrics;
  std::size_t sample = 0, params = 0, controller = 0, run_case = 0, segment = 0, status = 0, settled = 0, metrics = 0,
              switches = 0, specs = 0, size = 0;

  RowLayout(std::size_t np, std::size_t ns, std::size_t ctrl, std::size_t cs, bool with_segments = true)
      : n_params(np),
        n_specs(ns),
        controller_size(ctrl),
        case_size(cs),
        segments(with_segments),
        n_metrics(with_segments ? kNumMetrics : kNumMetricsBeforeSegments) {
    std::size_t at = 0;
    const auto take = [&at](std::size_t bytes) {
      const std::size_t here = at;
      at += bytes;
      return here;
    };
    sample = take(sizeof(std::uint64_t));
    params = take(n_params * sizeof(double));
    controller = take(controller_size);
    run_case = take(case_size);
    segment = take(segments ? sizeof(std::uint32_t) : 0);
    status = take(1);
    settled = take(1);
    metrics = take(n_metrics * sizeof(double));
    switches = take(sizeof(std::int32_t));
    specs = take(n_specs);
    size = at;
  }
};

/// The compound type of a row: `native` for memory, else the little-endian file
/// types. Both have the packed offsets of `l`.
Id row_type(const RowLayout& l, const std::vector<std::string>& params, const std::vector<std::string>& specs,
            bool native, const std::string& w) {
  const hid_t u64 = native ? H5T_NATIVE_UINT64 : H5T_STD_U64LE;
  const hid_t f64 = native ? H5T_NATIVE_DOUBLE : H5T_IEEE_F64LE;
  const hid_t u8 = native ? H5T_NATIVE_UINT8 : H5T_STD_U8LE;
  const hid_t i32 = native ? H5T_NATIVE_INT32 : H5T_STD_I32LE;
  const hid_t u32 = native ? H5T_NATIVE_UINT32 : H5T_STD_U32LE;
  Id status = make(H5Tenum_create(u8), H5Tclose, "H5Tenum_create", w);
  for (const StudyStatus s : kStatuses) {
    const auto v = static_cast<std::uint8_t>(s);
    check(H5Tenum_insert(status.get(), study_status_name(s), &v), "H5Tenum_insert", w);
  }
  Id ctrl = h5::string_type(l.controller_size, w);
  Id cs = h5::string_type(l.case_size, w);
  Id t = make(H5Tcreate(H5T_COMPOUND, l.size), H5Tclose, "H5Tcreate", w);
  const auto insert = [&](const std::string& name, std::size_t offset, hid_t member) {
    check(H5Tinsert(t.get(), name.c_str(), offset, member), "H5Tinsert", w + " member " + name);
  };
  insert("sample", l.sample, u64);
  for (std::size_t j = 0; j < params.size(); ++j) insert(params[j], l.params + j * sizeof(double), f64);
  insert("controller", l.controller, ctrl.get());
  insert("case", l.run_case, cs.get());
  if (l.segments) insert("segment", l.segment, u32);
  insert("status", l.status, status.get());
  insert("settled", l.settled, u8);
  for (std::size_t k = 0; k < l.n_metrics; ++k) insert(kMetricNames[k], l.metrics + k * sizeof(double), f64);
  insert("switches", l.switches, i32);
  for (std::size_t k = 0; k < specs.size(); ++k) insert(specs[k], l.specs + k, u8);
  return t;
}

/// One entry of /montecarlo/failures in memory.
struct FailureRecord {
  std::uint64_t row;
  const char* reason;
};

/// {row uint64, reason variable-length string}: packed in the file, the C struct in memory.
Id failure_type(bool native, const std::string& w) {
  Id str = h5::vlen_string_type(w);
  const std::size_t size = native ? sizeof(FailureRecord) : sizeof(std::uint64_t) + sizeof(char*);
  Id t = make(H5Tcreate(H5T_COMPOUND, size), H5Tclose, "H5Tcreate", w);
  check(H5Tinsert(t.get(), "row", native ? HOFFSET(FailureRecord, row) : 0, native ? H5T_NATIVE_UINT64 : H5T_STD_U64LE),
        "H5Tinsert", w);
  check(H5Tinsert(t.get(), "reason", native ? HOFFSET(FailureRecord, reason) : sizeof(std::uint64_t), str.get()),
        "H5Tinsert", w);
  return t;
}

/// One row of /montecarlo/parameters in memory.
struct ParameterRecord {
  const char* path;
  const char* distribution;
  const char* unit;
};
constexpr const char* kParameterFields[] = {"path", "distribution", "unit"};

Id parameter_type(bool native, const std::string& w) {
  Id str = h5::vlen_string_type(w);
  const std::size_t member = sizeof(char*);
  Id t = make(H5Tcreate(H5T_COMPOUND, native ? sizeof(ParameterRecord) : 3 * member), H5Tclose, "H5Tcreate", w);
  const std::size_t native_offsets[] = {HOFFSET(ParameterRecord, path), HOFFSET(ParameterRecord, distribution),
                                        HOFFSET(ParameterRecord, unit)};
  for (std::size_t k = 0; k < 3; ++k)
    check(H5Tinsert(t.get(), kParameterFields[k], native ? native_offsets[k] : k * member, str.get()), "H5Tinsert", w);
  return t;
}

/// Frees the variable-length data HDF5 allocated in a read, however the reader leaves.
class VlenReclaim {
 public:
  VlenReclaim(hid_t type, hid_t space, void* buf) : type_(type), space_(space), buf_(buf) {}
  VlenReclaim(const VlenReclaim&) = delete;
  VlenReclaim& operator=(const VlenReclaim&) = delete;
  ~VlenReclaim() { H5Dvlen_reclaim(type_, space_, H5P_DEFAULT, buf_); }

 private:
  hid_t type_, space_;
  void* buf_;
};

/// A 1-D dataset of `type`, extendible, in chunks of `chunk` rows, with no rows yet;
/// with `whole_chunks`, it is written a whole chunk at a time (and then has no chunk cache).
Id create_table(const Loc& at, const std::string& name, hid_t type, std::size_t chunk, bool whole_chunks) {
  const std::string w = at.what(name);
  const hsize_t dims[1] = {0};
  const hsize_t maxdims[1] = {H5S_UNLIMITED};
  const hsize_t chunk_dims[1] = {chunk};
  Id space = make(H5Screate_simple(1, dims, maxdims), H5Sclose, "H5Screate_simple", w);
  Id dcpl = make(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate", w);
  check(H5Pset_chunk(dcpl.get(), 1, chunk_dims), "H5Pset_chunk", w);
  // Rows written a whole chunk at a time need no chunk cache, and HDF5 writes them
  // straight from the caller's buffer (through a cache, it would first copy each chunk
  // into a newly allocated one filled with the fill value: half the time of an append).
  Id dapl = make(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose, "H5Pcreate", w);
  if (whole_chunks)
    check(H5Pset_chunk_cache(dapl.get(), H5D_CHUNK_CACHE_NSLOTS_DEFAULT, 0, H5D_CHUNK_CACHE_W0_DEFAULT),
          "H5Pset_chunk_cache", w);
  return make(H5Dcreate2(at.id(), name.c_str(), type, space.get(), H5P_DEFAULT, dcpl.get(), dapl.get()), H5Dclose,
              "H5Dcreate2", w);
}

/// Appends `n` rows of `mem_type` from `data` to the 1-D extendible dataset `d`
/// holding `rows` rows.
void append_rows(hid_t d, hid_t mem_type, hsize_t rows, hsize_t n, const void* data, const std::string& w) {
  const hsize_t extent[1] = {rows + n};
  check(H5Dset_extent(d, extent), "H5Dset_extent", w);
  Id fspace = make(H5Dget_space(d), H5Sclose, "H5Dget_space", w);
  const hsize_t start[1] = {rows};
  const hsize_t count[1] = {n};
  check(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), "H5Sselect_hyperslab", w);
  Id mspace = make(H5Screate_simple(1, count, nullptr), H5Sclose, "H5Screate_simple", w);
  check(H5Dwrite(d, mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, data), "H5Dwrite", w);
}

/// The checks on the layout that the table relies on.
void validate_layout(const StudyLayout& l, std::size_t chunk_rows) {
  const std::size_t np = l.parameter_columns.size(), ns = l.spec_names.size();
  const auto same_count = [](const char* what, std::size_t n, const char* ref, std::size_t n_ref) {
    if (n != n_ref)
      throw OutputError(std::string("the layout has ") + std::to_string(n) + " " + what + " for " +
                        std::to_string(n_ref) + " " + ref);
  };
  same_count("parameter_paths", l.parameter_paths.size(), "parameter_columns", np);
  same_count("parameter_units", l.parameter_units.size(), "parameter_columns", np);
  same_count("parameter_distributions", l.parameter_distributions.size(), "parameter_columns", np);
  same_count("spec_texts", l.spec_texts.size(), "spec_names", ns);
  if (chunk_rows == 0) throw OutputError("chunk_rows is 0, expected at least 1 row per chunk");

  // Field names: unique across the table, none of the fixed ones.
  std::map<std::string, std::string> taken;  // name -> what holds it
  for (const char* f : kFixedFields) taken.emplace(f, "a fixed field of the table");
  const auto claim = [&taken](const std::string& name, const std::string& who) {
    if (name.empty()) throw OutputError(who + " is empty");
    if (name.find('/') != std::string::npos) throw OutputError(who + " '" + name + "' contains '/'");
    if (name.find('\0') != std::string::npos) throw OutputError(who + " contains a NUL character");
    const auto [it, fresh] = taken.emplace(name, who);
    if (!fresh) throw OutputError(who + " '" + name + "' is the name of " + it->second);
  };
  for (std::size_t j = 0; j < np; ++j) claim(l.parameter_columns[j], "parameter column " + std::to_string(j));
  for (std::size_t k = 0; k < ns; ++k) claim(l.spec_names[k], "spec " + std::to_string(k));

  // Names in the string fields: read back by name, so unique and without NUL.
  const auto names = [](const std::vector<std::string>& v, const char* what) {
    std::set<std::string> seen;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i].find('\0') != std::string::npos)
        throw OutputError(std::string(what) + " " + std::to_string(i) + " contains a NUL character");
      if (!seen.insert(v[i]).second)
        throw OutputError(std::string(what) + " " + std::to_string(i) + " '" + v[i] + "' is a duplicate name");
    }
  };
  names(l.controllers, "controller");
  same_count("segments", l.segments.size(), "cases", l.segments.empty() ? 0 : l.cases.size());
  same_count("segment_kinds", l.segment_kinds.size(), "cases", l.segment_kinds.empty() ? 0 : l.cases.size());
  same_count("segment_durations_s", l.segment_durations_s.size(), "cases",
             l.segment_durations_s.empty() ? 0 : l.cases.size());
  for (const double d : l.segment_durations_s)
    if (!(d >= 0) || !std::isfinite(d)) throw OutputError("a segment duration is negative or not finite");
  {
    std::set<std::pair<std::string, std::uint32_t>> seen;
    for (std::size_t i = 0; i < l.cases.size(); ++i) {
      if (l.cases[i].find('\0') != std::string::npos)
        throw OutputError("case " + std::to_string(i) + " contains a NUL character");
      if (!seen.emplace(l.cases[i], l.segment(i)).second)
        throw OutputError("case " + std::to_string(i) + " '" + l.cases[i] + "' segment " +
                          std::to_string(l.segment(i)) + " is a duplicate cell");
    }
  }
  for (const auto& k : l.segment_kinds)
    if (!is_cell_kind(k)) throw OutputError("segment kind '" + k + "' is not step, stair, trace, retrace or sine");
  for (const auto* list : {&l.parameter_units, &l.parameter_paths, &l.parameter_distributions, &l.spec_texts})
    for (const auto& s : *list)
      if (s.find('\0') != std::string::npos) throw OutputError("the layout holds a string with a NUL character");
}

std::size_t longest_plus_one(const std::vector<std::string>& v) {
  std::size_t n = 1;
  for (const auto& s : v) n = std::max(n, s.size() + 1);
  return n;
}

}  // namespace

// ===========================================================================
// StudyWriter
// ===========================================================================

struct StudyWriter::Impl {
  std::filesystem::path file, partial;
  std::string partial_s;
  StudyLayout layout;
  RowLayout row;
  std::size_t chunk_rows;
  bool created = false;
  enum class State { kOpen, kFinished, kBroken } state = State::kOpen;

  // Closed in reverse order: the datasets and the group before the file.
  Id file_id, group, samples, failures;
  Id mem_type, failure_mem_type;

  std::vector<unsigned char> buf;  ///< chunk_rows rows, zeroed beyond `buffered`
  std::size_t buffered = 0;
  std::vector<std::pair<std::uint64_t, std::string>> pending_failures;
  std::uint64_t rows_appended = 0, rows_written = 0, failures_written = 0;
  bool have_last = false;
  std::tuple<std::uint64_t, std::uint32_t, std::uint32_t> last{};

  Impl(const std::filesystem::path& f, const StudyLayout& l, std::size_t chunk)
      : file(f),
        partial(std::filesystem::path(f) += ".partial"),
        partial_s(partial.string()),
        layout(l),
        row(l.parameter_columns.size(), l.spec_names.size(), longest_plus_one(l.controllers),
            longest_plus_one(l.cases)),
        chunk_rows(chunk) {}

  std::string what(const std::string& object) const { return object + " in '" + partial_s + "'"; }

  [[noreturn]] void fail_with(const std::exception& e) const {
    throw OutputError("study file '" + file.string() + "': " + e.what());
  }

  /// Closes everything without throwing and removes FILE.partial.
  void abandon() noexcept {
    const h5::ErrorSilencer quiet;
    failures = Id();
    samples = Id();
    group = Id();
    file_id = Id();
    if (created) {
      std::error_code ec;
      std::filesystem::remove(partial, ec);
      created = false;
    }
  }

  void create(const StudyInfo& info) {
    const h5::ErrorSilencer quiet;
    file_id = h5::create_file(partial_s);
    created = true;
    const Loc root(file_id.get(), "/", partial_s);
    h5::write_file_info(root, info.file);
    root.write_string("kind", "montecarlo");
    root.write_uint64("seed", info.seed);
    root.write_uint64("samples", info.samples);
    root.write_string("method", info.method);
    root.write_string("design", info.design);
    if (!info.identity.empty()) root.write_string("study_identity", info.identity);
    if (!std::isnan(info.duration_s)) root.write_double("duration_s", info.duration_s);
    if (!info.set_options.empty()) root.write_strings("set_options", info.set_options);

    group = root.create_group("montecarlo");
    const Loc mc = root.at(group, "montecarlo");

    {  // /montecarlo/parameters
      const std::string w = mc.what("parameters");
      Id file_type = parameter_type(false, w);
      Id mem = parameter_type(true, w);
      std::vector<ParameterRecord> recs;
      for (std::size_t j = 0; j < layout.parameter_columns.size(); ++j)
        recs.push_back({layout.parameter_paths[j].c_str(), layout.parameter_distributions[j].c_str(),
                        layout.parameter_units[j].c_str()});
      mc.write_dataset("parameters", file_type.get(), mem.get(), {recs.size()}, recs.data());
    }

    {  // /montecarlo/samples
      const std::string w = mc.what("samples");
      Id file_type = row_type(row, layout.parameter_columns, layout.spec_names, false, w);
      mem_type = row_type(row, layout.parameter_columns, layout.spec_names, true, w);
      samples = create_table(mc, "samples", file_type.get(), chunk_rows, true);
      const Loc s = mc.at(samples, "samples");
      std::vector<std::string> units{"1"};
      units.insert(units.end(), layout.parameter_units.begin(), layout.parameter_units.end());
      units.insert(units.end(), {"", "", "1", "", "1"});  // controller, case, segment, status, settled
      units.insert(units.end(), std::begin(kMetricUnits), std::end(kMetricUnits));
      units.emplace_back("count");
      units.insert(units.end(), layout.spec_names.size(), "1");
      s.write_strings("units", units);
      s.write_strings("parameter_paths", layout.parameter_paths);
      s.write_strings("spec_texts", layout.spec_texts);
      s.write_strings("controllers", layout.controllers);
      s.write_strings("cases", layout.cases);
      std::vector<std::uint64_t> seg(layout.cases.size());
      std::vector<std::string> kinds(layout.cases.size());
      for (std::size_t k = 0; k < seg.size(); ++k) {
        seg[k] = layout.segment(k);
        kinds[k] = layout.kind(k);
      }
      s.write_uint64s("segments", seg);
      s.write_strings("segment_kinds", kinds);
      std::vector<double> spans(layout.cases.size(), 0.0);
      for (std::size_t k = 0; k < spans.size() && k < layout.segment_durations_s.size(); ++k)
        spans[k] = layout.segment_durations_s[k];
      s.write_double_attrs("segment_durations_s", spans);
    }

    {  // /montecarlo/failures
      const std::string w = mc.what("failures");
      Id file_type = failure_type(false, w);
      failure_mem_type = failure_type(true, w);
      failures = create_table(mc, "failures", file_type.get(), chunk_rows, false);
    }
    buf.assign(chunk_rows * row.size, 0);
  }

  void validate(const StudyRow& r, std::uint64_t index, bool& have_prev,
                std::tuple<std::uint64_t, std::uint32_t, std::uint32_t>& prev) const {
    const auto bad = [&](const std::string& msg) {
      throw OutputError("row " + std::to_string(index) + " (sample " + std::to_string(r.sample) + "): " + msg);
    };
    if (r.parameters.size() != layout.parameter_columns.size())
      bad("it has " + std::to_string(r.parameters.size()) + " parameter values, the layout has " +
          std::to_string(layout.parameter_columns.size()) + " parameter columns (" + joined(layout.parameter_columns) +
          ")");
    if (r.specs.size() != layout.spec_names.size())
      bad("it has " + std::to_string(r.specs.size()) + " spec results, the layout has " +
          std::to_string(layout.spec_names.size()) + " specs (" + joined(layout.spec_names) + ")");
    for (std::size_t k = 0; k < r.specs.size(); ++k)
      if (r.specs[k] > 1)
        bad("spec " + layout.spec_names[k] + " is " + std::to_string(r.specs[k]) + ", expected 0 or 1 (1: passed)");
    if (r.controller >= layout.controllers.size())
      bad("controller index " + std::to_string(r.controller) + " is out of range: the layout has " +
          std::to_string(layout.controllers.size()) + " controllers");
    if (r.run_case >= layout.cases.size())
      bad("case index " + std::to_string(r.run_case) + " is out of range: the layout has " +
          std::to_string(layout.cases.size()) + " cases");
    if (static_cast<std::size_t>(r.status) >= kNumStatuses)
      bad("status " + std::to_string(static_cast<unsigned>(r.status)) + " is not a StudyStatus");
    if (r.status == StudyStatus::ok && !r.reason.empty())
      bad("its status is ok but it has a reason ('" + r.reason + "'): only rows that are not ok have one");
    if (r.reason.find('\0') != std::string::npos) bad("its reason contains a NUL character");
    const std::tuple<std::uint64_t, std::uint32_t, std::uint32_t> key{r.sample, r.controller, r.run_case};
    if (have_prev && !(key > prev)) {
      const auto& [ps, pc, pk] = prev;
      bad("(sample, controller, case) = (" + std::to_string(r.sample) + ", " + std::to_string(r.controller) + ", " +
          std::to_string(r.run_case) + ") does not come after (" + std::to_string(ps) + ", " + std::to_string(pc) +
          ", " + std::to_string(pk) + "): rows go in sample order, then controller, then case");
    }
    have_prev = true;
    prev = key;
  }

  void encode(const StudyRow& r) {
    unsigned char* p = buf.data() + buffered * row.size;  // zeroed
    std::memcpy(p + row.sample, &r.sample, sizeof r.sample);
    if (!r.parameters.empty()) std::memcpy(p + row.params, r.parameters.data(), r.parameters.size() * sizeof(double));
    // The fields are the longest name + 1 bytes and the buffer is zeroed: the terminator is there.
    const std::string& c = layout.controllers[r.controller];
    std::copy(c.begin(), c.end(), p + row.controller);
    const std::string& k = layout.cases[r.run_case];
    std::copy(k.begin(), k.end(), p + row.run_case);
    const std::uint32_t seg = layout.segment(r.run_case);
    std::memcpy(p + row.segment, &seg, sizeof seg);
    p[row.status] = static_cast<unsigned char>(r.status);
    p[row.settled] = r.settled ? 1 : 0;
    for (std::size_t m = 0; m < kNumMetrics; ++m) {
      const double v = metric_value(r, m);
      std::memcpy(p + row.metrics + m * sizeof(double), &v, sizeof v);
    }
    std::memcpy(p + row.switches, &r.switches, sizeof r.switches);
    if (!r.specs.empty()) std::memcpy(p + row.specs, r.specs.data(), r.specs.size());
    if (r.status != StudyStatus::ok) pending_failures.emplace_back(rows_appended, r.reason);
    ++buffered;
    ++rows_appended;
  }

  /// Writes the buffered rows and failures to the file.
  void flush() {
    if (buffered == 0 && pending_failures.empty()) return;
    const h5::ErrorSilencer quiet;
    if (buffered > 0) {
      append_rows(samples.get(), mem_type.get(), rows_written, buffered, buf.data(), what("/montecarlo/samples"));
      rows_written += buffered;
      std::fill(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(buffered * row.size), 0);
      buffered = 0;
    }
    if (!pending_failures.empty()) {
      std::vector<FailureRecord> recs;
      recs.reserve(pending_failures.size());
      for (const auto& [r, reason] : pending_failures) recs.push_back({r, reason.c_str()});
      append_rows(failures.get(), failure_mem_type.get(), failures_written, recs.size(), recs.data(),
                  what("/montecarlo/failures"));
      failures_written += recs.size();
      pending_failures.clear();
    }
  }

  void check_open(const char* call) const {
    if (state == State::kFinished) throw OutputError("study file '" + file.string() + "': " + call + " after finish()");
    if (state == State::kBroken)
      throw OutputError("study file '" + file.string() + "': " + call + " after a failed write");
  }
};

StudyWriter::StudyWriter(const std::filesystem::path& file, const StudyInfo& info, const StudyLayout& layout,
                         std::size_t chunk_rows) {
  try {
    validate_layout(layout, chunk_rows);
  } catch (const OutputError& e) {
    throw OutputError("study file '" + file.string() + "': " + e.what());
  }
  impl_ = std::make_unique<Impl>(file, layout, chunk_rows);
  // A chunk is at most 4 GiB (HDF5); one row is at least 70 bytes.
  if (static_cast<double>(chunk_rows) * static_cast<double>(impl_->row.size) >= 4294967295.0)
    throw OutputError("study file '" + file.string() + "': chunk_rows = " + std::to_string(chunk_rows) + " rows of " +
                      std::to_string(impl_->row.size) + " bytes exceed HDF5's 4 GiB chunk limit");
  try {
    impl_->create(info);
  } catch (const std::exception& e) {
    impl_->abandon();
    impl_->fail_with(e);
  }
}

StudyWriter::~StudyWriter() {
  if (impl_ && impl_->state != Impl::State::kFinished) impl_->abandon();
}

void StudyWriter::append(std::span<const StudyRow> rows) {
  Impl& im = *impl_;
  im.check_open("append()");
  // Every row is checked before any is taken: a bad row leaves the writer as it was.
  bool have_prev = im.have_last;
  auto prev = im.last;
  try {
    for (std::size_t i = 0; i < rows.size(); ++i) im.validate(rows[i], im.rows_appended + i, have_prev, prev);
  } catch (const OutputError& e) {
    throw OutputError("study file '" + im.file.string() + "': " + e.what());
  }
  im.have_last = have_prev;
  im.last = prev;
  try {
    for (const StudyRow& r : rows) {
      im.encode(r);
      if (im.buffered == im.chunk_rows) im.flush();
    }
  } catch (const std::exception& e) {
    im.state = Impl::State::kBroken;
    im.fail_with(e);
  }
}

std::uint64_t StudyWriter::rows() const { return impl_->rows_appended; }

void StudyWriter::finish(std::uint64_t samples_done, bool complete, bool stopped_early) {
  Impl& im = *impl_;
  im.check_open("finish()");
  try {
    im.flush();
    const h5::ErrorSilencer quiet;
    {
      const Loc root(im.file_id.get(), "/", im.partial_s);
      root.write_uint64("samples_done", samples_done);
      root.write_int("complete", complete ? 1 : 0);
      root.write_int("stopped_early", stopped_early ? 1 : 0);
    }
    im.failures.close_checked("H5Dclose", im.what("/montecarlo/failures"));
    im.samples.close_checked("H5Dclose", im.what("/montecarlo/samples"));
    im.group.close_checked("H5Gclose", im.what("/montecarlo"));
    im.file_id.close_checked("H5Fclose", "'" + im.partial_s + "'");
    h5::fsync_file(im.partial);
    std::error_code ec;
    std::filesystem::rename(im.partial, im.file, ec);
    if (ec) throw OutputError("rename to '" + im.file.string() + "' failed: " + ec.message());
    im.created = false;
    im.state = Impl::State::kFinished;
  } catch (const std::exception& e) {
    im.abandon();
    im.state = Impl::State::kFinished;
    im.fail_with(e);
  }
}

// ===========================================================================
// read_study
// ===========================================================================
namespace {

/// The member `i` of the compound `type`: its name and type.
struct Member {
  std::string name;
  Id type;
};

Member member(hid_t type, unsigned i, const std::string& w) {
  char* n = H5Tget_member_name(type, i);
  if (n == nullptr) h5::fail("H5Tget_member_name", w);
  std::string name(n);
  H5free_memory(n);
  return {std::move(name), make(H5Tget_member_type(type, i), H5Tclose, "H5Tget_member_type", w)};
}

/// describe_type, telling fixed- from variable-length strings.
std::string describe(hid_t t) {
  if (H5Tget_class(t) != H5T_STRING) return h5::describe_type(t);
  if (H5Tis_variable_str(t) > 0) return "a variable-length string";
  return "a fixed-length string of " + std::to_string(H5Tget_size(t)) + " bytes";
}

bool is_uint(hid_t t, std::size_t bytes) {
  return H5Tget_class(t) == H5T_INTEGER && H5Tget_sign(t) == H5T_SGN_NONE && H5Tget_size(t) == bytes;
}
bool is_int(hid_t t, std::size_t bytes) {
  return H5Tget_class(t) == H5T_INTEGER && H5Tget_sign(t) == H5T_SGN_2 && H5Tget_size(t) == bytes;
}
bool is_f64(hid_t t) { return H5Tget_class(t) == H5T_FLOAT && H5Tget_size(t) == 8; }
/// 1: a fixed-length string, 0: not a string, -1: a variable-length one.
int fixed_string(hid_t t) {
  if (H5Tget_class(t) != H5T_STRING) return 0;
  return H5Tis_variable_str(t) > 0 ? -1 : 1;
}

/// The status enum: uint8 with exactly the names and values of StudyStatus.
bool is_status_enum(hid_t t) {
  if (H5Tget_class(t) != H5T_ENUM) return false;
  {
    const Id base(H5Tget_super(t), H5Tclose);
    if (!base.valid() || !is_uint(base.get(), 1)) return false;
  }
  if (H5Tget_nmembers(t) != static_cast<int>(kNumStatuses)) return false;
  for (const StudyStatus s : kStatuses) {
    std::uint8_t v = 0;
    if (H5Tenum_valueof(t, study_status_name(s), &v) < 0 || v != static_cast<std::uint8_t>(s)) return false;
  }
  return true;
}

/// Reads the names of the table's fields and the sizes of its strings, checking
/// every member's type; fills the parameter columns and the spec names of `layout`.
RowLayout read_row_layout(hid_t type, StudyLayout& layout, const std::string& w) {
  if (H5Tget_class(type) != H5T_COMPOUND)
    throw OutputError(w + " is " + h5::describe_type(type) +
                      ", expected a compound (one row per sample, controller and case)");
  const int nm = H5Tget_nmembers(type);
  if (nm < 0) h5::fail("H5Tget_nmembers", w);
  const auto n = static_cast<unsigned>(nm);
  unsigned i = 0;
  const auto next = [&](const char* want) {
    if (i >= n) throw OutputError(w + " has " + std::to_string(n) + " members, the field " + want + " is missing");
    return member(type, i++, w);
  };
  const auto bad = [&](const Member& m, const char* expected) {
    throw OutputError(w + " member " + std::to_string(i - 1) + " '" + m.name + "' is " + describe(m.type.get()) +
                      ", expected " + expected);
  };
  const auto expect = [&](const char* name, bool (*ok)(hid_t), const char* expected) {
    Member m = next(name);
    if (m.name != name)
      throw OutputError(w + " member " + std::to_string(i - 1) + " is '" + m.name + "', expected '" + name + "'");
    if (!ok(m.type.get())) bad(m, expected);
    return m;
  };
  expect(
      "sample", [](hid_t t) { return is_uint(t, 8); }, "uint64");
  while (true) {
    Member m = next("controller");
    if (m.name == "controller") {
      --i;
      break;
    }
    if (!is_f64(m.type.get())) bad(m, "float64 (a parameter column)");
    layout.parameter_columns.push_back(m.name);
  }
  const auto is_fixed = [](hid_t t) { return fixed_string(t) == 1; };
  const Member ctrl = expect("controller", is_fixed, "a fixed-length string");
  const Member cs = expect("case", is_fixed, "a fixed-length string");
  // A file of an older pztsim has no segment column, and five metrics.
  const bool with_segments = i < n && member(type, i, w).name == "segment";
  if (with_segments)
    expect(
        "segment", [](hid_t t) { return is_uint(t, 4); }, "uint32");
  expect("status", is_status_enum, "an enum over uint8 of ok = 0, failed = 1, invalid_parameters = 2, unstable = 3");
  expect(
      "settled", [](hid_t t) { return is_uint(t, 1); }, "uint8");
  const std::size_t n_metrics = with_segments ? kNumMetrics : kNumMetricsBeforeSegments;
  for (std::size_t k = 0; k < n_metrics; ++k) expect(kMetricNames[k], is_f64, "float64");
  expect(
      "switches", [](hid_t t) { return is_int(t, 4); }, "int32");
  while (i < n) {
    Member m = member(type, i++, w);
    if (!is_uint(m.type.get(), 1)) bad(m, "uint8 (a spec)");
    layout.spec_names.push_back(m.name);
  }
  return RowLayout(layout.parameter_columns.size(), layout.spec_names.size(), H5Tget_size(ctrl.type.get()),
                   H5Tget_size(cs.type.get()), with_segments);
}

std::size_t rows_of(hid_t d, const std::string& w) {
  Id space = make(H5Dget_space(d), H5Sclose, "H5Dget_space", w);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) h5::fail("H5Sget_simple_extent_ndims", w);
  if (rank != 1) throw OutputError(w + " has rank " + std::to_string(rank) + ", expected 1");
  hsize_t n = 0;
  check(H5Sget_simple_extent_dims(space.get(), &n, nullptr), "H5Sget_simple_extent_dims", w);
  return static_cast<std::size_t>(n);
}

/// One member a table must have: its name and what its type must be.
struct MemberSpec {
  const char* name;
  bool (*ok)(hid_t);
  const char* expected;
};

/// Checks that the dataset `d` is a compound of exactly the members `specs`, in this order.
void expect_members(hid_t d, std::initializer_list<MemberSpec> specs, const std::string& w) {
  Id type = make(H5Dget_type(d), H5Tclose, "H5Dget_type", w);
  if (H5Tget_class(type.get()) != H5T_COMPOUND)
    throw OutputError(w + " is " + h5::describe_type(type.get()) + ", expected a compound");
  const int nm = H5Tget_nmembers(type.get());
  if (nm != static_cast<int>(specs.size()))
    throw OutputError(w + " has " + std::to_string(nm) + " members, expected " + std::to_string(specs.size()));
  unsigned i = 0;
  for (const MemberSpec& spec : specs) {
    const Member m = member(type.get(), i, w);
    if (m.name != spec.name)
      throw OutputError(w + " member " + std::to_string(i) + " is '" + m.name + "', expected '" + spec.name + "'");
    if (!spec.ok(m.type.get()))
      throw OutputError(w + " member '" + m.name + "' is " + describe(m.type.get()) + ", expected " + spec.expected);
    ++i;
  }
}

bool is_vlen_string(hid_t t) { return fixed_string(t) == -1; }
bool is_uint64(hid_t t) { return is_uint(t, 8); }

std::string fixed_text(const unsigned char* p, std::size_t size) {
  std::size_t len = 0;
  while (len < size && p[len] != 0) ++len;
  return {reinterpret_cast<const char*>(p), len};
}

StudyTable read_study_file(const std::string& f) {
  Id fid = h5::open_file(f);
  const Loc root(fid.get(), "/", f);
  StudyTable out;
  h5::check_format_version(root);
  if (!root.has_attr("kind")) throw OutputError(root.what_attr("kind") + " is missing: not a study file");
  const std::string kind = root.read_string("kind");
  if (kind != "montecarlo") throw OutputError(root.what_attr("kind") + " is '" + kind + "', expected 'montecarlo'");
  out.seed = root.read_uint64("seed");
  out.samples = root.read_uint64("samples");
  out.samples_done = root.read_uint64("samples_done");
  const int complete = root.read_int("complete");
  if (complete != 0 && complete != 1)
    throw OutputError(root.what_attr("complete") + " is " + std::to_string(complete) + ", expected 0 or 1");
  out.complete = complete == 1;
  out.stopped_early = root.has_attr("stopped_early") && root.read_int("stopped_early") == 1;
  out.method = root.read_string("method");
  out.design = root.read_string("design");
  if (root.has_attr("study_identity")) out.identity = root.read_string("study_identity");
  if (root.has_attr("duration_s")) out.duration_s = root.read_double("duration_s");
  if (root.has_attr("set_options")) out.set_options = root.read_strings("set_options");
  out.file.software_version = root.read_string("software_version");
  out.file.scenario_yaml = root.read_string("scenario");
  out.file.scenario_file = root.read_string("scenario_file");
  out.file.created_utc = root.read_string("created_utc");

  Id g = root.open_group("montecarlo");
  const Loc mc = root.at(g, "montecarlo");
  StudyLayout& layout = out.layout;

  // --- /montecarlo/samples ---------------------------------------------------------
  const std::string ws = mc.what("samples");
  const std::string samples_path = mc.child("samples");  // in messages that name the file already
  Id sd = mc.open_dataset("samples");
  const Loc s = mc.at(sd, "samples");
  Id file_type = make(H5Dget_type(sd.get()), H5Tclose, "H5Dget_type", ws);
  const RowLayout row = read_row_layout(file_type.get(), layout, ws);
  const std::size_t np = row.n_params, ns = row.n_specs;

  constexpr std::size_t kAnyCount = static_cast<std::size_t>(-1);
  const auto strings = [&s](const char* name, std::size_t want, const char* per) {
    auto v = s.read_strings(name);
    if (want != kAnyCount && v.size() != want)
      throw OutputError(s.what_attr(name) + " holds " + std::to_string(v.size()) + " strings, expected " +
                        std::to_string(want) + " (" + per + ")");
    return v;
  };
  const std::size_t n_fields = 1 + np + 2 + (row.segments ? 1 : 0) + 2 + row.n_metrics + 1 + ns;
  const auto units = strings("units", n_fields, "one per field");
  layout.parameter_units.assign(units.begin() + 1, units.begin() + 1 + static_cast<std::ptrdiff_t>(np));
  layout.parameter_paths = strings("parameter_paths", np, "one per parameter column");
  layout.spec_texts = strings("spec_texts", ns, "one per spec");
  layout.controllers = strings("controllers", kAnyCount, "");
  layout.cases = strings("cases", kAnyCount, "");
  if (row.segments) {
    for (const std::uint64_t v : s.read_uint64s("segments")) {
      if (v > std::numeric_limits<std::uint32_t>::max())
        throw OutputError(s.what_attr("segments") + " holds " + std::to_string(v) + ", more than a uint32");
      layout.segments.push_back(static_cast<std::uint32_t>(v));
    }
    if (layout.segments.size() != layout.cases.size())
      throw OutputError(s.what_attr("segments") + " holds " + std::to_string(layout.segments.size()) +
                        " values, expected " + std::to_string(layout.cases.size()) + " (one per entry of cases)");
    layout.segment_kinds = strings("segment_kinds", layout.cases.size(), "one per entry of cases");
    layout.segment_durations_s = s.read_double_attrs("segment_durations_s");
    if (layout.segment_durations_s.size() != layout.cases.size())
      throw OutputError(s.what_attr("segment_durations_s") + " holds " +
                        std::to_string(layout.segment_durations_s.size()) + " values, expected " +
                        std::to_string(layout.cases.size()) + " (one per entry of cases)");
    for (const auto& k : layout.segment_kinds)
      if (!is_cell_kind(k))
        throw OutputError(s.what_attr("segment_kinds") + " holds '" + k +
                          "', expected step, stair, trace, retrace or sine");
  }
  std::map<std::string, std::uint32_t> ctrl_index;
  std::map<std::pair<std::string, std::uint32_t>, std::uint32_t> case_index;
  for (std::size_t k = 0; k < layout.controllers.size(); ++k)
    if (!ctrl_index.emplace(layout.controllers[k], static_cast<std::uint32_t>(k)).second)
      throw OutputError(s.what_attr("controllers") + " holds '" + layout.controllers[k] + "' twice");
  for (std::size_t k = 0; k < layout.cases.size(); ++k)
    if (!case_index.emplace(std::make_pair(layout.cases[k], layout.segment(k)), static_cast<std::uint32_t>(k)).second)
      throw OutputError(s.what_attr("cases") + " holds '" + layout.cases[k] + "' twice" +
                        (row.segments ? " with segment " + std::to_string(layout.segment(k)) : std::string()));

  const std::size_t n = rows_of(sd.get(), ws);
  Id mem = row_type(row, layout.parameter_columns, layout.spec_names, true, ws);
  std::vector<unsigned char> buf(std::max<std::size_t>(n, 1) * row.size, 0);
  if (n > 0) check(H5Dread(sd.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "H5Dread", ws);
  out.rows.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* p = buf.data() + i * row.size;
    StudyRow& r = out.rows[i];
    const auto bad = [&](const std::string& msg) { throw OutputError(ws + " row " + std::to_string(i) + ": " + msg); };
    std::memcpy(&r.sample, p + row.sample, sizeof r.sample);
    r.parameters.resize(np);
    if (np > 0) std::memcpy(r.parameters.data(), p + row.params, np * sizeof(double));
    const std::string c = fixed_text(p + row.controller, row.controller_size);
    const auto ci = ctrl_index.find(c);
    if (ci == ctrl_index.end()) bad("controller '" + c + "' is not in its attribute controllers");
    r.controller = ci->second;
    const std::string k = fixed_text(p + row.run_case, row.case_size);
    std::uint32_t seg = 0;
    if (row.segments) std::memcpy(&seg, p + row.segment, sizeof seg);
    const auto ki = case_index.find({k, seg});
    if (ki == case_index.end())
      bad("case '" + k + "'" + (row.segments ? " segment " + std::to_string(seg) : std::string()) +
          " is not in its attributes cases" + (row.segments ? " and segments" : ""));
    r.run_case = ki->second;
    if (p[row.status] >= kNumStatuses) bad("status " + std::to_string(p[row.status]) + " is not a status");
    r.status = static_cast<StudyStatus>(p[row.status]);
    if (p[row.settled] > 1) bad("settled is " + std::to_string(p[row.settled]) + ", expected 0 or 1");
    r.settled = p[row.settled] == 1;
    for (std::size_t m = 0; m < row.n_metrics; ++m)
      std::memcpy(metric_field(r, m), p + row.metrics + m * sizeof(double), sizeof(double));
    std::memcpy(&r.switches, p + row.switches, sizeof r.switches);
    r.specs.assign(p + row.specs, p + row.specs + ns);
    for (std::size_t q = 0; q < ns; ++q)
      if (r.specs[q] > 1)
        bad("spec " + layout.spec_names[q] + " is " + std::to_string(r.specs[q]) + ", expected 0 or 1");
    if (i > 0) {
      const StudyRow& prev = out.rows[i - 1];
      if (!(std::tie(r.sample, r.controller, r.run_case) > std::tie(prev.sample, prev.controller, prev.run_case)))
        bad("(sample, controller, case) does not come after the previous row's: the rows are not in sample order");
    }
  }

  // --- /montecarlo/parameters ------------------------------------------------------
  {
    const std::string w = mc.what("parameters");
    Id d = mc.open_dataset("parameters");
    const char* vlen = "a variable-length string";
    expect_members(
        d.get(),
        {{"path", is_vlen_string, vlen}, {"distribution", is_vlen_string, vlen}, {"unit", is_vlen_string, vlen}}, w);
    const std::size_t rows = rows_of(d.get(), w);
    if (rows != np)
      throw OutputError(w + " has " + std::to_string(rows) + " rows, " + samples_path + " has " + std::to_string(np) +
                        " parameter columns");
    Id mt = parameter_type(true, w);
    std::vector<ParameterRecord> recs(std::max<std::size_t>(rows, 1), ParameterRecord{nullptr, nullptr, nullptr});
    if (rows > 0) {
      Id space = make(H5Dget_space(d.get()), H5Sclose, "H5Dget_space", w);
      check(H5Dread(d.get(), mt.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, recs.data()), "H5Dread", w);
      const VlenReclaim reclaim(mt.get(), space.get(), recs.data());
      const auto str = [](const char* c) { return std::string(c != nullptr ? c : ""); };
      for (std::size_t j = 0; j < rows; ++j) {
        if (str(recs[j].path) != layout.parameter_paths[j])
          throw OutputError(w + " row " + std::to_string(j) + " has path '" + str(recs[j].path) + "', " +
                            s.what_attr("parameter_paths") + " has '" + layout.parameter_paths[j] + "'");
        if (str(recs[j].unit) != layout.parameter_units[j])
          throw OutputError(w + " row " + std::to_string(j) + " has unit '" + str(recs[j].unit) + "', " +
                            s.what_attr("units") + " has '" + layout.parameter_units[j] + "'");
        layout.parameter_distributions.push_back(str(recs[j].distribution));
      }
    }
  }

  // --- /montecarlo/failures --------------------------------------------------------
  {
    const std::string w = mc.what("failures");
    Id d = mc.open_dataset("failures");
    expect_members(d.get(), {{"row", is_uint64, "uint64"}, {"reason", is_vlen_string, "a variable-length string"}}, w);
    const std::size_t rows = rows_of(d.get(), w);
    Id mt = failure_type(true, w);
    std::vector<FailureRecord> recs(std::max<std::size_t>(rows, 1), FailureRecord{0, nullptr});
    std::size_t next = 0;  // the next failure entry
    if (rows > 0) {
      Id space = make(H5Dget_space(d.get()), H5Sclose, "H5Dget_space", w);
      check(H5Dread(d.get(), mt.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, recs.data()), "H5Dread", w);
      const VlenReclaim reclaim(mt.get(), space.get(), recs.data());
      for (std::size_t i = 0; i < n; ++i) {
        StudyRow& r = out.rows[i];
        const bool has = next < rows && recs[next].row == i;
        if (r.status != StudyStatus::ok && !has)
          throw OutputError(w + " has no entry for row " + std::to_string(i) + " of " + samples_path +
                            ", whose status is " + study_status_name(r.status));
        if (!has) continue;
        if (r.status == StudyStatus::ok)
          throw OutputError(w + " entry " + std::to_string(next) + " is for row " + std::to_string(i) + " of " +
                            samples_path + ", whose status is ok");
        r.reason = recs[next].reason != nullptr ? recs[next].reason : "";
        ++next;
      }
      if (next < rows)
        throw OutputError(w + " entry " + std::to_string(next) + " is for row " + std::to_string(recs[next].row) +
                          ", expected a row of " + samples_path + " (" + std::to_string(n) +
                          " rows) that is not ok, in row order");
    } else {
      for (std::size_t i = 0; i < n; ++i)
        if (out.rows[i].status != StudyStatus::ok)
          throw OutputError(w + " has no entry for row " + std::to_string(i) + " of " + samples_path +
                            ", whose status is " + study_status_name(out.rows[i].status));
    }
  }
  return out;
}

}  // namespace

StudyTable read_study(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  try {
    return read_study_file(file.string());
  } catch (const std::bad_alloc&) {
    throw OutputError("read_study '" + file.string() + "': the table is too large to read into memory");
  }
}

}  // namespace pztsim::output
