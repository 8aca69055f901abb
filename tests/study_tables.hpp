#pragma once
/// \file
/// Compares two study tables as read (output::read_study) field by field, floats by
/// their bits: "" when they are the same, else where they first differ.

#include <cstdint>
#include <cstring>
#include <string>

#include "output/study_writer.hpp"

namespace pztsim::test_util {

inline std::string table_difference(const output::StudyTable& a, const output::StudyTable& b) {
  const auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  if (a.layout.parameter_columns != b.layout.parameter_columns || a.layout.controllers != b.layout.controllers ||
      a.layout.cases != b.layout.cases || a.layout.spec_names != b.layout.spec_names ||
      a.layout.parameter_paths != b.layout.parameter_paths || a.layout.spec_texts != b.layout.spec_texts)
    return "the layouts differ";
  if (a.seed != b.seed || a.samples != b.samples || a.method != b.method || a.design != b.design)
    return "the root attributes differ";
  if (a.samples_done != b.samples_done)
    return "samples_done " + std::to_string(a.samples_done) + " vs " + std::to_string(b.samples_done);
  if (a.complete != b.complete) return "complete differs";
  if (a.stopped_early != b.stopped_early) return "stopped_early differs";
  if (a.rows.size() != b.rows.size())
    return std::to_string(a.rows.size()) + " rows vs " + std::to_string(b.rows.size());
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    const auto &x = a.rows[r], &y = b.rows[r];
    bool eq = x.sample == y.sample && x.controller == y.controller && x.run_case == y.run_case &&
              x.status == y.status && x.settled == y.settled && same(x.settling_time_s, y.settling_time_s) &&
              same(x.overshoot, y.overshoot) && same(x.iae, y.iae) && same(x.peak_abs_u, y.peak_abs_u) &&
              same(x.saturated_time_s, y.saturated_time_s) && x.switches == y.switches && x.specs == y.specs &&
              x.reason == y.reason && x.parameters.size() == y.parameters.size();
    for (std::size_t j = 0; eq && j < x.parameters.size(); ++j) eq = same(x.parameters[j], y.parameters[j]);
    if (!eq) return "row " + std::to_string(r) + " (sample " + std::to_string(x.sample) + ") differs";
  }
  return "";
}

}  // namespace pztsim::test_util
