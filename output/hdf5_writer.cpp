#include "output/hdf5_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

#include "core/interrupt.hpp"
#include "pztsim/version.hpp"

namespace pztsim::output {

// ===========================================================================
// h5 helpers
// ===========================================================================
namespace h5 {

namespace {
herr_t innermost_message(unsigned n, const H5E_error2_t* err, void* client) {
  auto* out = static_cast<std::string*>(client);
  if (n == 0 && err != nullptr) {
    // Walked upward: entry 0 is where the error was first detected.
    std::string s = err->desc != nullptr ? err->desc : "";
    if (err->func_name != nullptr && *err->func_name != '\0') s += " (in " + std::string(err->func_name) + ")";
    *out = s;
  }
  return 0;
}
}  // namespace

void fail(const char* call, const std::string& what) {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_message, &detail);
  H5Eclear2(H5E_DEFAULT);
  std::string msg = std::string(call) + " failed for " + what;
  if (!detail.empty()) msg += ": " + detail;
  throw OutputError(msg);
}

void Id::close_checked(const char* call, const std::string& what) {
  if (id_ < 0) return;
  const hid_t id = id_;
  id_ = H5I_INVALID_HID;
  if (closer_ == nullptr || closer_(id) < 0) fail(call, what);
}

ErrorSilencer::ErrorSilencer() {
  if (H5Eget_auto2(H5E_DEFAULT, &func_, &data_) >= 0) saved_ = true;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

ErrorSilencer::~ErrorSilencer() {
  if (saved_) H5Eset_auto2(H5E_DEFAULT, func_, data_);
}

Id string_type(std::size_t size, const std::string& what) {
  Id t = make(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy", what);
  check(H5Tset_size(t.get(), std::max<std::size_t>(size, 1)), "H5Tset_size", what);
  check(H5Tset_strpad(t.get(), H5T_STR_NULLTERM), "H5Tset_strpad", what);
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset", what);
  return t;
}

}  // namespace h5

// ===========================================================================
// units
// ===========================================================================
namespace {

using UnitFactors = std::vector<std::pair<std::string, int>>;

/// Parses "a^2*b/c" into factors; false if the text is not of that form.
bool parse_unit(const std::string& text, UnitFactors& out) {
  out.clear();
  std::size_t i = 0;
  int sign = 1;
  const auto add = [&out](const std::string& name, int e) {
    if (name == "1" || e == 0) return;
    for (auto& f : out) {
      if (f.first == name) {
        f.second += e;
        return;
      }
    }
    out.emplace_back(name, e);
  };
  if (text.empty()) return false;
  while (i < text.size()) {
    std::size_t j = i;
    while (j < text.size() && text[j] != '*' && text[j] != '/' && text[j] != '^') ++j;
    std::string name = text.substr(i, j - i);
    if (name.empty() || name.find_first_of(" ()") != std::string::npos) return false;
    int e = 1;
    if (j < text.size() && text[j] == '^') {
      std::size_t k = j + 1;
      if (k < text.size() && text[k] == '-') ++k;
      const std::size_t digits = k;
      while (k < text.size() && text[k] >= '0' && text[k] <= '9') ++k;
      if (k == digits || k - digits > 3) return false;
      e = std::stoi(text.substr(j + 1, k - j - 1));
      j = k;
    }
    add(name, sign * e);
    if (j == text.size()) break;
    if (text[j] != '*' && text[j] != '/') return false;
    sign = text[j] == '/' ? -1 : 1;
    i = j + 1;
    if (i == text.size()) return false;
  }
  return true;
}

std::string format_unit(const UnitFactors& f) {
  const auto factor = [](const std::pair<std::string, int>& p, int e) {
    return e == 1 ? p.first : p.first + "^" + std::to_string(e);
  };
  std::string num, den;
  int nden = 0;
  for (const auto& p : f) {
    if (p.second > 0) num += (num.empty() ? "" : "*") + factor(p, p.second);
  }
  for (const auto& p : f) {
    if (p.second < 0) {
      den += (den.empty() ? "" : "*") + factor(p, -p.second);
      ++nden;
    }
  }
  if (num.empty()) num = "1";
  if (den.empty()) return num;
  return num + "/" + (nden > 1 ? "(" + den + ")" : den);
}

UnitFactors combine(const UnitFactors& a, const UnitFactors& b, int sign_a, int sign_b) {
  UnitFactors out;
  const auto add = [&out](const std::string& name, int e) {
    for (auto& f : out) {
      if (f.first == name) {
        f.second += e;
        return;
      }
    }
    out.emplace_back(name, e);
  };
  for (const auto& p : a) add(p.first, sign_a * p.second);
  for (const auto& p : b) add(p.first, sign_b * p.second);
  out.erase(std::remove_if(out.begin(), out.end(), [](const auto& p) { return p.second == 0; }),
            out.end());
  return out;
}

}  // namespace

std::string unit_quotient(const std::string& num, const std::string& den) {
  UnitFactors a, b;
  if (parse_unit(num, a) && parse_unit(den, b)) return format_unit(combine(a, b, 1, -1));
  return "(" + num + ")/(" + den + ")";
}

std::string unit_inverse_product(const std::string& a, const std::string& b) {
  UnitFactors fa, fb;
  if (parse_unit(a, fa) && parse_unit(b, fb)) return format_unit(combine(fa, fb, -1, -1));
  return "1/((" + a + ")*(" + b + "))";
}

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
using h5::make;

/// Writes objects below one location, naming them in error messages as
/// "<object path> in '<file>'".
class Loc {
 public:
  Loc(hid_t id, std::string path, const std::string& file) : id_(id), path_(std::move(path)), file_(&file) {}

  hid_t id() const { return id_; }
  const std::string& path() const { return path_; }
  std::string child(const std::string& name) const {
    return (path_ == "/" ? "/" : path_ + "/") + name;
  }
  std::string what(const std::string& name) const { return child(name) + " in '" + *file_ + "'"; }
  std::string what_here() const { return path_ + " in '" + *file_ + "'"; }
  const std::string& file() const { return *file_; }

  // --- attributes -----------------------------------------------------------
  void attr_string(const std::string& name, const std::string& value) const {
    const std::string w = what_here() + " attribute " + name;
    Id type = h5::string_type(value.size() + 1, w);
    Id space = make(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate", w);
    Id a = make(H5Acreate2(id_, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose, "H5Acreate2", w);
    std::vector<char> buf(value.size() + 1, '\0');
    std::copy(value.begin(), value.end(), buf.begin());
    check(H5Awrite(a.get(), type.get(), buf.data()), "H5Awrite", w);
  }

  void attr_strings(const std::string& name, const std::vector<std::string>& values) const {
    const std::string w = what_here() + " attribute " + name;
    std::size_t len = 1;
    for (const auto& v : values) len = std::max(len, v.size() + 1);
    Id type = h5::string_type(len, w);
    const hsize_t dims[1] = {values.size()};
    Id space = make(H5Screate_simple(1, dims, nullptr), H5Sclose, "H5Screate_simple", w);
    Id a = make(H5Acreate2(id_, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose, "H5Acreate2", w);
    std::vector<char> buf(std::max<std::size_t>(values.size(), 1) * len, '\0');
    for (std::size_t i = 0; i < values.size(); ++i)
      std::copy(values[i].begin(), values[i].end(), buf.begin() + static_cast<std::ptrdiff_t>(i * len));
    check(H5Awrite(a.get(), type.get(), buf.data()), "H5Awrite", w);
  }

  void attr_scalar(const std::string& name, hid_t file_type, hid_t mem_type, const void* value) const {
    const std::string w = what_here() + " attribute " + name;
    Id space = make(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate", w);
    Id a = make(H5Acreate2(id_, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose, "H5Acreate2", w);
    check(H5Awrite(a.get(), mem_type, value), "H5Awrite", w);
  }
  void attr_double(const std::string& name, double v) const {
    attr_scalar(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
  }
  void attr_int(const std::string& name, int v) const {
    attr_scalar(name, H5T_STD_I32LE, H5T_NATIVE_INT, &v);
  }
  void attr_long(const std::string& name, long v) const {
    attr_scalar(name, H5T_STD_I64LE, H5T_NATIVE_LONG, &v);
  }

  // --- groups and datasets -------------------------------------------------
  Id group(const std::string& name, hid_t gcpl = H5P_DEFAULT) const {
    return make(H5Gcreate2(id_, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose, "H5Gcreate2",
                what(name));
  }

  /// Creates a contiguous dataset of the given shape and writes `data`.
  Id dataset(const std::string& name, hid_t file_type, hid_t mem_type, std::vector<hsize_t> dims,
             const void* data) const {
    const std::string w = what(name);
    Id space = make(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
                    "H5Screate_simple", w);
    Id d = make(H5Dcreate2(id_, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                H5Dclose, "H5Dcreate2", w);
    hsize_t total = 1;
    for (const hsize_t n : dims) total *= n;
    if (total > 0) check(H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite", w);
    return d;
  }

  Id doubles(const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims,
             const std::string& units) const {
    Id d = dataset(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(dims), v.data());
    Loc(d.get(), child(name), *file_).attr_string("units", units);
    return d;
  }
  /// The same with one unit per column (or per entry), stored as a string array.
  Id doubles(const std::string& name, const std::vector<double>& v, std::vector<hsize_t> dims,
             const std::vector<std::string>& units) const {
    Id d = dataset(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, std::move(dims), v.data());
    Loc(d.get(), child(name), *file_).attr_strings("units", units);
    return d;
  }
  void ints(const std::string& name, const std::vector<int>& v, const std::string& units) const {
    Id d = dataset(name, H5T_STD_I32LE, H5T_NATIVE_INT, {v.size()}, v.data());
    Loc(d.get(), child(name), *file_).attr_string("units", units);
  }

 private:
  hid_t id_;
  std::string path_;
  const std::string* file_;
};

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
      bad_run(index, run, "trace column " + std::string(name) + " has " + std::to_string(size) +
                              " rows but t has " + std::to_string(n));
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
      s << "trace time is not nondecreasing at row " << k << " (t = " << tr.t[k - 1] << " then " << tr.t[k]
        << ")";
      bad_run(index, run, s.str());
    }
  }
  const auto state = [&](const char* name, std::size_t dim, std::size_t values, std::size_t names,
                         std::size_t units) {
    if (values != n * dim)
      bad_run(index, run, std::string(name) + " has " + std::to_string(values) + " values, expected N*" +
                              name + "_dim = " + std::to_string(n) + "*" + std::to_string(dim));
    if (names != dim || units != dim)
      bad_run(index, run, std::string(name) + " has " + std::to_string(names) + " names and " +
                              std::to_string(units) + " units for " + std::to_string(dim) + " columns");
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
  Id g = runs.group(run.id);
  const Loc r(g.get(), runs.child(run.id), runs.file());
  r.attr_int("index", static_cast<int>(index));
  r.attr_string("controller", run.controller);
  r.attr_string("controller_type", run.controller_type);
  r.attr_string("case", run.case_name);
  r.attr_double("step_m", run.step_m);
  r.attr_string("status", run.status);
  r.attr_string("message", run.message);
  r.attr_string("failure", run.failure);
  r.attr_string("end_limit", run.end_limit);
  r.attr_strings("warnings", run.warnings);
  r.attr_string("solver", run.solver);
  r.attr_double("wall_time_s", run.wall_time_s);

  const Trace& tr = run.trace;
  const hsize_t n = tr.t.size();
  r.doubles("t", tr.t, {n}, "s");
  r.doubles("y", tr.y, {n}, "m");
  r.doubles("y_meas", tr.y_meas, {n}, "m");
  r.doubles("r", tr.r, {n}, tr.command_unit);
  r.doubles("u", tr.u, {n}, tr.command_unit);
  if (!tr.v_amp.empty()) r.doubles("v_amp", tr.v_amp, {n}, "V");
  if (!std::isnan(run.loop_width_ratio)) r.attr_double("loop_width_ratio", run.loop_width_ratio);
  r.ints("mode", tr.mode, "1");
  {
    Id d = r.doubles("x", tr.x, {n, tr.nx}, tr.x_units);
    Loc(d.get(), r.child("x"), r.file()).attr_strings("names", tr.x_names);
  }
  if (tr.nxe > 0) {
    Id d = r.doubles("xe", tr.xe, {n, tr.nxe}, tr.xe_units);
    Loc(d.get(), r.child("xe"), r.file()).attr_strings("names", tr.xe_names);
  }

  {  // events
    Id eg = r.group("events");
    const Loc e(eg.get(), r.child("events"), r.file());
    std::vector<double> t;
    std::vector<int> from, to;
    for (const auto& ev : run.events) {
      t.push_back(ev.t);
      from.push_back(ev.from);
      to.push_back(ev.to);
    }
    e.doubles("t", t, {t.size()}, "s");
    e.ints("from", from, "1");
    e.ints("to", to, "1");
  }

  if (!run.design.empty()) {
    Id dg = r.group("design");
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
    d.attr_strings("state_units", state_units);
    d.attr_string("input_units", "m");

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
    d.doubles("rho", rho, {levels}, "1");
    d.doubles("P", P, {levels, dim, dim}, p_units);
    d.doubles("K", K, {levels, dim}, k_units);
    d.doubles("K_physical", Kp, {levels, dim}, kp_units);
    d.doubles("mu", mu, {levels}, "1");
  }

  {  // metrics
    Id mg = r.group("metrics");
    const Loc m(mg.get(), r.child("metrics"), r.file());
    const Metrics& mt = run.metrics;
    const auto dbl = [&m](const char* name, double v, const char* units) {
      m.attr_double(name, v);
      m.attr_string(std::string("units_") + name, units);
    };
    const auto in = [&m](const char* name, int v, const char* units) {
      m.attr_int(name, v);
      m.attr_string(std::string("units_") + name, units);
    };
    dbl("settling_time_s", mt.settling_time_s, "s");
    in("settled", mt.settled ? 1 : 0, "1");
    dbl("overshoot", mt.overshoot, "1");
    dbl("iae", mt.iae, "m*s");
    dbl("peak_abs_u", mt.peak_abs_u, "m");
    dbl("saturated_time_s", mt.saturated_time_s, "s");
    dbl("saturated_command_s", mt.saturated_command_s, "s");
    dbl("saturated_dac_s", mt.saturated_dac_s, "s");
    dbl("saturated_amp_range_s", mt.saturated_amp_range_s, "s");
    dbl("saturated_amp_slew_s", mt.saturated_amp_slew_s, "s");
    in("switches", mt.switches, "1");
    dbl("band_m", mt.band_m, "m");
  }

  {  // solver stats
    Id sg = r.group("solver_stats");
    const Loc s(sg.get(), r.child("solver_stats"), r.file());
    const SolverStats& st = run.stats;
    s.attr_long("steps", st.steps);
    s.attr_long("rhs_evals", st.rhs_evals);
    s.attr_long("jac_evals", st.jac_evals);
    s.attr_long("nonlinear_iters", st.nonlinear_iters);
    s.attr_long("error_test_fails", st.error_test_fails);
    s.attr_long("root_evals", st.root_evals);
    s.attr_long("restarts", st.restarts);
    s.attr_long("guard_events", st.guard_events);
    s.attr_long("clock_ticks", st.clock_ticks);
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

std::vector<SummaryValue> summary_row(const RunRecord& run) {
  const Metrics& m = run.metrics;
  std::vector<SummaryValue> v(kNumSummaryFields);
  v[0].s = run.id;
  v[1].s = run.controller;
  v[2].s = run.controller_type;
  v[3].s = run.case_name;
  v[4].d = run.step_m;
  v[5].s = run.status;
  v[6].d = m.settling_time_s;
  v[7].i = m.settled ? 1 : 0;
  v[8].d = m.overshoot;
  v[9].d = m.iae;
  v[10].d = m.peak_abs_u;
  v[11].d = m.saturated_time_s;
  v[12].i = m.switches;
  return v;
}

void write_summary(const Loc& root, const std::vector<RunRecord>& runs) {
  const std::string w = root.what("summary");
  std::vector<std::vector<SummaryValue>> rows;
  rows.reserve(runs.size());
  for (const auto& run : runs) rows.push_back(summary_row(run));

  // Layout: fields packed in order; strings fixed-length (longest + 1).
  std::vector<std::size_t> size(kNumSummaryFields), offset(kNumSummaryFields);
  std::size_t row_size = 0;
  for (std::size_t f = 0; f < kNumSummaryFields; ++f) {
    switch (kSummaryFields[f].kind) {
      case SummaryField::kString: {
        std::size_t len = 1;
        for (const auto& row : rows) len = std::max(len, row[f].s.size() + 1);
        size[f] = len;
        break;
      }
      case SummaryField::kDouble: size[f] = sizeof(double); break;
      case SummaryField::kInt: size[f] = sizeof(int); break;
    }
    offset[f] = row_size;
    row_size += size[f];
  }

  const auto compound = [&](hid_t dbl, hid_t in) {
    Id t = make(H5Tcreate(H5T_COMPOUND, row_size), H5Tclose, "H5Tcreate", w);
    for (std::size_t f = 0; f < kNumSummaryFields; ++f) {
      hid_t member = dbl;
      Id str;
      if (kSummaryFields[f].kind == SummaryField::kString) {
        str = h5::string_type(size[f], w);
        member = str.get();
      } else if (kSummaryFields[f].kind == SummaryField::kInt) {
        member = in;
      }
      check(H5Tinsert(t.get(), kSummaryFields[f].name, offset[f], member), "H5Tinsert", w);
    }
    return t;
  };
  Id mem_type = compound(H5T_NATIVE_DOUBLE, H5T_NATIVE_INT);
  Id file_type = compound(H5T_IEEE_F64LE, H5T_STD_I32LE);

  std::vector<unsigned char> buf(std::max<std::size_t>(rows.size(), 1) * row_size, 0);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    unsigned char* base = buf.data() + k * row_size;
    for (std::size_t f = 0; f < kNumSummaryFields; ++f) {
      const SummaryValue& v = rows[k][f];
      switch (kSummaryFields[f].kind) {
        case SummaryField::kString: std::memcpy(base + offset[f], v.s.data(), v.s.size()); break;
        case SummaryField::kDouble: std::memcpy(base + offset[f], &v.d, sizeof v.d); break;
        case SummaryField::kInt: std::memcpy(base + offset[f], &v.i, sizeof v.i); break;
      }
    }
  }
  Id d = root.dataset("summary", file_type.get(), mem_type.get(), {rows.size()}, buf.data());
  const Loc s(d.get(), root.child("summary"), root.file());
  std::vector<std::string> names, units;
  for (const auto& f : kSummaryFields) {
    names.emplace_back(f.name);
    units.emplace_back(f.units);
  }
  s.attr_strings("fields", names);
  s.attr_strings("units", units);
}

void fsync_file(const std::filesystem::path& p) {
  const int fd = ::open(p.c_str(), O_RDONLY);
  if (fd < 0) throw OutputError("open failed for '" + p.string() + "': " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw OutputError("fsync failed for '" + p.string() + "': " + std::strerror(err));
}

}  // namespace

namespace {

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
      Id fapl = make(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate", "'" + partial_s + "'");
      // The 1.8 file format: readable by HDF5 ≥ 1.8 (MATLAB, h5py), and it
      // stores attributes larger than 64 KiB (a long scenario) densely.
      check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), "H5Pset_libver_bounds",
            "'" + partial_s + "'");
      // Closing the file fails if an object is still open.
      check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_SEMI), "H5Pset_fclose_degree", "'" + partial_s + "'");
      // Metadata in 64 KiB blocks (fewer, larger allocations in the file).
      check(H5Pset_meta_block_size(fapl.get(), 65536), "H5Pset_meta_block_size", "'" + partial_s + "'");
      Id f = make(H5Fcreate(partial_s.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose, "H5Fcreate",
                  "'" + partial_s + "'");
      created = true;
      const Loc root(f.get(), "/", partial_s);

      root.attr_string("software_version", info.software_version.empty() ? std::string(pztsim::kVersion)
                                                                        : info.software_version);
      root.attr_string("scenario", info.scenario_yaml);
      root.attr_string("scenario_file", info.scenario_file);
      root.attr_string("created_utc", info.created_utc.empty() ? utc_now_iso8601() : info.created_utc);
      root.attr_int("format_version", kHdf5FormatVersion);
      body(root, partial_s);
      f.close_checked("H5Fclose", "'" + partial_s + "'");
    }
    fsync_file(partial);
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
  Id g = parent.group(name);
  const Loc l(g.get(), parent.child(name), parent.file());
  l.doubles("f", c.f_hz, {n}, "Hz");
  l.doubles("mag_db", c.mag_db, {n}, "dB");
  l.doubles("phase_deg", c.phase_deg, {n}, "deg");
  if (!c.residual.empty()) l.doubles("residual", c.residual, {n}, "1");
  l.attr_string("description", c.description);
}

}  // namespace

void write_bode_hdf5(const std::filesystem::path& file, const FileInfo& info, const BodeRecord& b) {
  write_atomically(file, info, "write_bode_hdf5", [&](const Loc& root, const std::string& path) {
    Id g = root.group("bode");
    const Loc l(g.get(), "/bode", path);
    l.attr_string("input", b.input);
    l.attr_string("output", b.output);
    l.attr_string("operating_point", b.operating_point);
    l.attr_string("reference", b.reference);
    for (const auto& [k, v] : b.numbers) l.attr_double(k, v);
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
      Id rg = root.group("runs", gcpl.get());
      const Loc rl(rg.get(), "/runs", partial_s);
      std::set<std::string> ids;
      for (std::size_t i = 0; i < runs.size(); ++i) {
        validate(i, runs[i], ids);
        write_run(rl, i, runs[i]);
        ids.insert(runs[i].id);
      }
    }
    write_summary(root, runs);
  });
}

}  // namespace pztsim::output
