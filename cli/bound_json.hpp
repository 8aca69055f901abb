#pragma once
/// \file
/// The members of a scenario's time-optimal bounds in JSON, shared by
/// `pztsim bound --json` and the "bound" object of `pztsim report --json`:
///   "basis", "certified", "u_bar" (m), "band" (m), "duration" (s),
///   "bounds": [{"case", "step" (m), "t_star" (s, null when unreachable),
///               "tolerance" (s), "grid" (s), "change" (s), "converged",
///               "reachable", "lp_solves", "cached"}]

#include "cli/json_writer.hpp"
#include "scenarios/bound.hpp"

namespace pztsim::cli {

inline void bound_members(Json& j, const scenario::ScenarioBounds& sb) {
  j.member("basis", sb.basis);
  j.member("certified", sb.certified);
  j.member("u_bar", sb.u_bar);
  j.member("band", sb.band);
  j.member("duration", sb.duration);
  j.key("bounds");
  j.begin_array();
  for (const auto& c : sb.cases) {
    j.begin_object();
    j.member("case", c.case_name);
    j.member("step", c.step);
    j.key("t_star");
    if (c.result.reachable)
      j.value(c.result.t_star);
    else
      j.null();
    j.member("tolerance", c.result.tolerance);
    j.member("grid", c.result.h);
    j.member("change", c.result.change);
    j.member("converged", c.result.converged);
    j.member("reachable", c.result.reachable);
    j.member("lp_solves", c.result.lp_solves);
    j.member("cached", c.cached);
    j.end_object();
  }
  j.end_array();
}

}  // namespace pztsim::cli
