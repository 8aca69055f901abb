#include "output/hdf5_reader.hpp"

#include <algorithm>
#include <string>
#include <utility>

#include "output/hdf5_writer.hpp"

namespace pztsim::output {
namespace {

using h5::check;
using h5::Id;
using h5::make;

/// Reads objects below one location; errors name "<object path> in '<file>'".
class Loc {
 public:
  Loc(hid_t id, std::string path, const std::string& file) : id_(id), path_(std::move(path)), file_(&file) {}

  hid_t id() const { return id_; }
  std::string child(const std::string& name) const { return (path_ == "/" ? "/" : path_ + "/") + name; }
  std::string what(const std::string& name) const { return child(name) + " in '" + *file_ + "'"; }
  std::string what_attr(const std::string& name) const {
    return path_ + " attribute " + name + " in '" + *file_ + "'";
  }
  const std::string& file() const { return *file_; }

  bool has_attr(const std::string& name) const {
    const htri_t e = H5Aexists(id_, name.c_str());
    check(e, "H5Aexists", what_attr(name));
    return e > 0;
  }
  bool has_link(const std::string& name) const {
    const htri_t e = H5Lexists(id_, name.c_str(), H5P_DEFAULT);
    check(e, "H5Lexists", what(name));
    return e > 0;
  }

  Id open_attr(const std::string& name) const {
    return make(H5Aopen(id_, name.c_str(), H5P_DEFAULT), H5Aclose, "H5Aopen", what_attr(name));
  }
  Id group(const std::string& name) const {
    return make(H5Gopen2(id_, name.c_str(), H5P_DEFAULT), H5Gclose, "H5Gopen2", what(name));
  }
  Loc at(const Id& id, const std::string& name) const { return Loc(id.get(), child(name), *file_); }

  // --- attributes -------------------------------------------------------------
  std::vector<std::string> attr_strings(const std::string& name) const {
    const std::string w = what_attr(name);
    Id a = open_attr(name);
    Id type = make(H5Aget_type(a.get()), H5Tclose, "H5Aget_type", w);
    Id space = make(H5Aget_space(a.get()), H5Sclose, "H5Aget_space", w);
    const hssize_t npoints = H5Sget_simple_extent_npoints(space.get());
    if (npoints < 0) h5::fail("H5Sget_simple_extent_npoints", w);
    const auto n = static_cast<std::size_t>(npoints);
    if (H5Tget_class(type.get()) != H5T_STRING) throw OutputError(w + " is not a string");
    std::vector<std::string> out;
    out.reserve(n);
    const htri_t vlen = H5Tis_variable_str(type.get());
    check(vlen, "H5Tis_variable_str", w);
    if (vlen > 0) {
      Id mem = make(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy", w);
      check(H5Tset_size(mem.get(), H5T_VARIABLE), "H5Tset_size", w);
      check(H5Tset_cset(mem.get(), H5Tget_cset(type.get())), "H5Tset_cset", w);
      std::vector<char*> buf(std::max<std::size_t>(n, 1), nullptr);
      check(H5Aread(a.get(), mem.get(), buf.data()), "H5Aread", w);
      for (std::size_t i = 0; i < n; ++i) out.emplace_back(buf[i] != nullptr ? buf[i] : "");
      check(H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, buf.data()), "H5Dvlen_reclaim", w);
    } else {
      const std::size_t size = H5Tget_size(type.get());
      if (size == 0) h5::fail("H5Tget_size", w);
      const H5T_str_t pad = H5Tget_strpad(type.get());
      std::vector<char> buf(std::max<std::size_t>(n, 1) * size, '\0');
      check(H5Aread(a.get(), type.get(), buf.data()), "H5Aread", w);
      for (std::size_t i = 0; i < n; ++i) {
        const char* p = buf.data() + i * size;
        std::size_t len = 0;
        while (len < size && p[len] != '\0') ++len;
        if (pad == H5T_STR_SPACEPAD)
          while (len > 0 && p[len - 1] == ' ') --len;
        out.emplace_back(p, len);
      }
    }
    return out;
  }

  std::string attr_string(const std::string& name) const {
    auto v = attr_strings(name);
    if (v.size() != 1)
      throw OutputError(what_attr(name) + " holds " + std::to_string(v.size()) + " strings, expected 1");
    return v.front();
  }

  template <class T>
  T attr_scalar(const std::string& name, hid_t mem_type) const {
    const std::string w = what_attr(name);
    Id a = open_attr(name);
    Id space = make(H5Aget_space(a.get()), H5Sclose, "H5Aget_space", w);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) throw OutputError(w + " is not a scalar");
    T v{};
    check(H5Aread(a.get(), mem_type, &v), "H5Aread", w);
    return v;
  }
  double attr_double(const std::string& name) const { return attr_scalar<double>(name, H5T_NATIVE_DOUBLE); }
  long attr_long(const std::string& name) const { return attr_scalar<long>(name, H5T_NATIVE_LONG); }
  int attr_int(const std::string& name) const { return attr_scalar<int>(name, H5T_NATIVE_INT); }

  // --- datasets ---------------------------------------------------------------
  /// Reads a whole dataset converted to `mem_type`; `dims` receives the shape,
  /// which must have rank `rank`.
  template <class T>
  std::vector<T> read(const std::string& name, hid_t mem_type, int rank, std::vector<hsize_t>& dims,
                      Id* keep_open = nullptr) const {
    const std::string w = what(name);
    Id d = make(H5Dopen2(id_, name.c_str(), H5P_DEFAULT), H5Dclose, "H5Dopen2", w);
    Id space = make(H5Dget_space(d.get()), H5Sclose, "H5Dget_space", w);
    const int r = H5Sget_simple_extent_ndims(space.get());
    if (r < 0) h5::fail("H5Sget_simple_extent_ndims", w);
    if (r != rank)
      throw OutputError(w + " has rank " + std::to_string(r) + ", expected " + std::to_string(rank));
    dims.assign(static_cast<std::size_t>(rank), 0);
    check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), "H5Sget_simple_extent_dims", w);
    std::size_t total = 1;
    for (const hsize_t n : dims) total *= static_cast<std::size_t>(n);
    std::vector<T> v(total);
    if (total > 0) check(H5Dread(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "H5Dread", w);
    if (keep_open != nullptr) *keep_open = std::move(d);
    return v;
  }

  std::vector<double> doubles1(const std::string& name) const {
    std::vector<hsize_t> dims;
    return read<double>(name, H5T_NATIVE_DOUBLE, 1, dims);
  }
  std::vector<int> ints1(const std::string& name) const {
    std::vector<hsize_t> dims;
    return read<int>(name, H5T_NATIVE_INT, 1, dims);
  }

 private:
  hid_t id_;
  std::string path_;
  const std::string* file_;
};

Id open_file(const std::filesystem::path& file) {
  const std::string f = file.string();
  return make(H5Fopen(f.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "H5Fopen", "'" + f + "'");
}

void read_state(const Loc& run, const std::string& name, std::size_t n_rows, std::size_t& dim,
                std::vector<std::string>& names, std::vector<std::string>& units, std::vector<double>& values) {
  std::vector<hsize_t> dims;
  Id d;
  values = run.read<double>(name, H5T_NATIVE_DOUBLE, 2, dims, &d);
  if (dims[0] != n_rows)
    throw OutputError(run.what(name) + " has " + std::to_string(dims[0]) + " rows, t has " +
                      std::to_string(n_rows));
  dim = static_cast<std::size_t>(dims[1]);
  const Loc ds = run.at(d, name);
  names = ds.attr_strings("names");
  units = ds.attr_strings("units");
}

RunRecord read_run(const Loc& runs, const std::string& name) {
  RunRecord rec;
  rec.id = name;
  Id g = runs.group(name);
  const Loc r = runs.at(g, name);
  rec.controller = r.attr_string("controller");
  rec.controller_type = r.attr_string("controller_type");
  rec.case_name = r.attr_string("case");
  rec.step_m = r.attr_double("step_m");
  rec.status = r.attr_string("status");
  rec.message = r.attr_string("message");
  if (r.has_attr("failure")) rec.failure = r.attr_string("failure");
  if (r.has_attr("end_limit")) rec.end_limit = r.attr_string("end_limit");
  if (r.has_attr("warnings")) rec.warnings = r.attr_strings("warnings");
  rec.solver = r.attr_string("solver");
  rec.wall_time_s = r.attr_double("wall_time_s");
  if (r.has_attr("loop_width_ratio")) rec.loop_width_ratio = r.attr_double("loop_width_ratio");

  Trace& tr = rec.trace;
  tr.t = r.doubles1("t");
  tr.y = r.doubles1("y");
  tr.y_meas = r.doubles1("y_meas");
  tr.r = r.doubles1("r");
  tr.u = r.doubles1("u");
  tr.mode = r.ints1("mode");
  {
    Id rd = make(H5Dopen2(r.id(), "r", H5P_DEFAULT), H5Dclose, "H5Dopen2", r.what("r"));
    tr.command_unit = r.at(rd, "r").attr_string("units");
  }
  if (r.has_link("v_amp")) tr.v_amp = r.doubles1("v_amp");
  const std::size_t n = tr.t.size();
  if (!tr.v_amp.empty() && tr.v_amp.size() != n) throw OutputError(r.what("v_amp") + " differs in length from t");
  for (const auto* col : {&tr.y, &tr.y_meas, &tr.r, &tr.u})
    if (col->size() != n) throw OutputError(r.what("") + " trace columns differ in length");
  if (tr.mode.size() != n) throw OutputError(r.what("mode") + " differs in length from t");
  read_state(r, "x", n, tr.nx, tr.x_names, tr.x_units, tr.x);
  if (r.has_link("xe")) read_state(r, "xe", n, tr.nxe, tr.xe_names, tr.xe_units, tr.xe);

  if (r.has_link("events")) {
    Id eg = r.group("events");
    const Loc e = r.at(eg, "events");
    const auto t = e.doubles1("t");
    const auto from = e.ints1("from");
    const auto to = e.ints1("to");
    if (from.size() != t.size() || to.size() != t.size())
      throw OutputError(r.what("events") + ": t, from and to differ in length");
    for (std::size_t k = 0; k < t.size(); ++k) rec.events.push_back({t[k], from[k], to[k]});
  }

  if (r.has_link("design")) {
    Id dg = r.group("design");
    const Loc d = r.at(dg, "design");
    const auto rho = d.doubles1("rho");
    const auto mu = d.doubles1("mu");
    std::vector<hsize_t> pd, kd, kpd;
    const auto P = d.read<double>("P", H5T_NATIVE_DOUBLE, 3, pd);
    const auto K = d.read<double>("K", H5T_NATIVE_DOUBLE, 2, kd);
    const auto Kp = d.read<double>("K_physical", H5T_NATIVE_DOUBLE, 2, kpd);
    const std::size_t levels = rho.size();
    const auto dim = static_cast<std::size_t>(pd[1]);
    if (mu.size() != levels || pd[0] != levels || pd[2] != dim || kd[0] != levels || kd[1] != dim ||
        kpd[0] != levels || kpd[1] != dim)
      throw OutputError(r.what("design") + ": rho, mu, P, K and K_physical disagree in shape");
    const auto ei = [](std::size_t i) { return static_cast<Eigen::Index>(i); };
    for (std::size_t l = 0; l < levels; ++l) {
      LevelDesign lv;
      lv.rho = rho[l];
      lv.mu = mu[l];
      lv.P.resize(ei(dim), ei(dim));
      lv.K.resize(ei(dim));
      lv.K_physical.resize(ei(dim));
      for (std::size_t i = 0; i < dim; ++i) {
        for (std::size_t j = 0; j < dim; ++j) lv.P(ei(i), ei(j)) = P[(l * dim + i) * dim + j];
        lv.K(ei(i)) = K[l * dim + i];
        lv.K_physical(ei(i)) = Kp[l * dim + i];
      }
      rec.design.push_back(std::move(lv));
    }
  }

  {
    Id mg = r.group("metrics");
    const Loc m = r.at(mg, "metrics");
    Metrics& mt = rec.metrics;
    mt.settling_time_s = m.attr_double("settling_time_s");
    mt.settled = m.attr_int("settled") != 0;
    mt.overshoot = m.attr_double("overshoot");
    mt.iae = m.attr_double("iae");
    mt.peak_abs_u = m.attr_double("peak_abs_u");
    mt.saturated_time_s = m.attr_double("saturated_time_s");
    const std::pair<const char*, double*> limits[] = {{"saturated_command_s", &mt.saturated_command_s},
                                                      {"saturated_dac_s", &mt.saturated_dac_s},
                                                      {"saturated_amp_range_s", &mt.saturated_amp_range_s},
                                                      {"saturated_amp_slew_s", &mt.saturated_amp_slew_s}};
    for (const auto& [key, field] : limits)
      if (m.has_attr(key)) *field = m.attr_double(key);
    mt.switches = m.attr_int("switches");
    if (m.has_attr("band_m")) mt.band_m = m.attr_double("band_m");
  }

  if (r.has_link("solver_stats")) {
    Id sg = r.group("solver_stats");
    const Loc s = r.at(sg, "solver_stats");
    SolverStats& st = rec.stats;
    const std::pair<const char*, long*> fields[] = {
        {"steps", &st.steps},
        {"rhs_evals", &st.rhs_evals},
        {"jac_evals", &st.jac_evals},
        {"nonlinear_iters", &st.nonlinear_iters},
        {"error_test_fails", &st.error_test_fails},
        {"root_evals", &st.root_evals},
        {"restarts", &st.restarts},
        {"guard_events", &st.guard_events},
        {"clock_ticks", &st.clock_ticks},
    };
    for (const auto& [field, dst] : fields)
      if (s.has_attr(field)) *dst = s.attr_long(field);
  }
  return rec;
}

/// Names of the links of `g`, in creation order when it is tracked, else by name.
std::vector<std::string> link_names(const Loc& g, const std::string& w) {
  Id gcpl = make(H5Gget_create_plist(g.id()), H5Pclose, "H5Gget_create_plist", w);
  unsigned flags = 0;
  check(H5Pget_link_creation_order(gcpl.get(), &flags), "H5Pget_link_creation_order", w);
  const H5_index_t index = (flags & H5P_CRT_ORDER_TRACKED) != 0 ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  H5G_info_t info;
  check(H5Gget_info(g.id(), &info), "H5Gget_info", w);
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(g.id(), ".", index, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) h5::fail("H5Lget_name_by_idx", w);
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    if (H5Lget_name_by_idx(g.id(), ".", index, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT) < 0)
      h5::fail("H5Lget_name_by_idx", w);
    name.resize(static_cast<std::size_t>(len));
    names.push_back(std::move(name));
  }
  return names;
}

}  // namespace

std::vector<RunRecord> read_hdf5(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  const std::string f = file.string();
  Id fid = open_file(file);
  const Loc root(fid.get(), "/", f);
  Id rg = root.group("runs");
  const Loc runs = root.at(rg, "runs");
  std::vector<RunRecord> out;
  for (const auto& name : link_names(runs, root.what("runs"))) out.push_back(read_run(runs, name));
  return out;
}

FileInfo read_file_info(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  const std::string f = file.string();
  Id fid = open_file(file);
  const Loc root(fid.get(), "/", f);
  FileInfo info;
  info.software_version = root.attr_string("software_version");
  info.scenario_yaml = root.attr_string("scenario");
  info.scenario_file = root.attr_string("scenario_file");
  info.created_utc = root.attr_string("created_utc");
  return info;
}

int read_format_version(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  const std::string f = file.string();
  Id fid = open_file(file);
  return Loc(fid.get(), "/", f).attr_int("format_version");
}

}  // namespace pztsim::output
