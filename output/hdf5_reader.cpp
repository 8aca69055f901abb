#include "output/hdf5_reader.hpp"

#include <algorithm>
#include <string>
#include <utility>

#include "output/h5.hpp"

namespace pztsim::output {
namespace {

using h5::check;
using h5::Id;
using h5::Loc;
using h5::make;

Id open_file(const std::filesystem::path& file) {
  const std::string f = file.string();
  return make(H5Fopen(f.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "H5Fopen", "'" + f + "'");
}

void read_state(const Loc& run, const std::string& name, std::size_t n_rows, std::size_t& dim,
                std::vector<std::string>& names, std::vector<std::string>& units, std::vector<double>& values) {
  std::vector<hsize_t> dims;
  Id d;
  values = run.read_doubles(name, 2, dims, &d);
  if (dims[0] != n_rows)
    throw OutputError(run.what(name) + " has " + std::to_string(dims[0]) + " rows, t has " +
                      std::to_string(n_rows));
  dim = static_cast<std::size_t>(dims[1]);
  const Loc ds = run.at(d, name);
  names = ds.read_strings("names");
  units = ds.read_strings("units");
}

RunRecord read_run(const Loc& runs, const std::string& name) {
  RunRecord rec;
  rec.id = name;
  Id g = runs.open_group(name);
  const Loc r = runs.at(g, name);
  rec.controller = r.read_string("controller");
  rec.controller_type = r.read_string("controller_type");
  rec.case_name = r.read_string("case");
  rec.step_m = r.read_double("step_m");
  rec.status = r.read_string("status");
  rec.message = r.read_string("message");
  if (r.has_attr("failure")) rec.failure = r.read_string("failure");
  if (r.has_attr("end_limit")) rec.end_limit = r.read_string("end_limit");
  if (r.has_attr("warnings")) rec.warnings = r.read_strings("warnings");
  rec.solver = r.read_string("solver");
  rec.wall_time_s = r.read_double("wall_time_s");
  if (r.has_attr("loop_width_ratio")) rec.loop_width_ratio = r.read_double("loop_width_ratio");

  Trace& tr = rec.trace;
  tr.t = r.read_doubles1("t");
  tr.y = r.read_doubles1("y");
  tr.y_meas = r.read_doubles1("y_meas");
  tr.r = r.read_doubles1("r");
  tr.u = r.read_doubles1("u");
  tr.mode = r.read_ints1("mode");
  {
    Id rd = r.open_dataset("r");
    tr.command_unit = r.at(rd, "r").read_string("units");
  }
  if (r.has_link("v_amp")) tr.v_amp = r.read_doubles1("v_amp");
  const std::size_t n = tr.t.size();
  if (!tr.v_amp.empty() && tr.v_amp.size() != n) throw OutputError(r.what("v_amp") + " differs in length from t");
  for (const auto* col : {&tr.y, &tr.y_meas, &tr.r, &tr.u})
    if (col->size() != n) throw OutputError(r.what("") + " trace columns differ in length");
  if (tr.mode.size() != n) throw OutputError(r.what("mode") + " differs in length from t");
  read_state(r, "x", n, tr.nx, tr.x_names, tr.x_units, tr.x);
  if (r.has_link("xe")) read_state(r, "xe", n, tr.nxe, tr.xe_names, tr.xe_units, tr.xe);

  if (r.has_link("events")) {
    Id eg = r.open_group("events");
    const Loc e = r.at(eg, "events");
    const auto t = e.read_doubles1("t");
    const auto from = e.read_ints1("from");
    const auto to = e.read_ints1("to");
    if (from.size() != t.size() || to.size() != t.size())
      throw OutputError(r.what("events") + ": t, from and to differ in length");
    for (std::size_t k = 0; k < t.size(); ++k) rec.events.push_back({t[k], from[k], to[k]});
  }

  if (r.has_link("design")) {
    Id dg = r.open_group("design");
    const Loc d = r.at(dg, "design");
    const auto rho = d.read_doubles1("rho");
    const auto mu = d.read_doubles1("mu");
    std::vector<hsize_t> pd, kd, kpd;
    const auto P = d.read_doubles("P", 3, pd);
    const auto K = d.read_doubles("K", 2, kd);
    const auto Kp = d.read_doubles("K_physical", 2, kpd);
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
    Id mg = r.open_group("metrics");
    const Loc m = r.at(mg, "metrics");
    Metrics& mt = rec.metrics;
    mt.settling_time_s = m.read_double("settling_time_s");
    mt.settled = m.read_int("settled") != 0;
    mt.overshoot = m.read_double("overshoot");
    mt.iae = m.read_double("iae");
    mt.peak_abs_u = m.read_double("peak_abs_u");
    mt.saturated_time_s = m.read_double("saturated_time_s");
    const std::pair<const char*, double*> limits[] = {{"saturated_command_s", &mt.saturated_command_s},
                                                      {"saturated_dac_s", &mt.saturated_dac_s},
                                                      {"saturated_amp_range_s", &mt.saturated_amp_range_s},
                                                      {"saturated_amp_slew_s", &mt.saturated_amp_slew_s}};
    for (const auto& [key, field] : limits)
      if (m.has_attr(key)) *field = m.read_double(key);
    mt.switches = m.read_int("switches");
    if (m.has_attr("band_m")) mt.band_m = m.read_double("band_m");
  }

  if (r.has_link("solver_stats")) {
    Id sg = r.open_group("solver_stats");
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
      if (s.has_attr(field)) *dst = s.read_long(field);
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
  Id rg = root.open_group("runs");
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
  info.software_version = root.read_string("software_version");
  info.scenario_yaml = root.read_string("scenario");
  info.scenario_file = root.read_string("scenario_file");
  info.created_utc = root.read_string("created_utc");
  return info;
}

int read_format_version(const std::filesystem::path& file) {
  const h5::ErrorSilencer quiet;
  const std::string f = file.string();
  Id fid = open_file(file);
  return Loc(fid.get(), "/", f).read_int("format_version");
}

}  // namespace pztsim::output
