#pragma once
/// \file
/// The root attributes every result file of the CLI carries (output::FileInfo): the
/// pztsim version, the resolved scenario it was run from, the time, the file given.

#include <string>

#include "output/hdf5_writer.hpp"
#include "output/run_record.hpp"
#include "pztsim/version.hpp"
#include "scenarios/loader.hpp"

namespace pztsim::cli {

/// `resolved` is the scenario as run (a study's replay: the perturbed one);
/// `source_file` the path the user gave.
inline output::FileInfo file_info(const scenario::Scenario& resolved, const std::string& source_file) {
  output::FileInfo info;
  info.software_version = kVersion;
  info.scenario_yaml = scenario::resolved_yaml(resolved);
  info.created_utc = output::utc_now_iso8601();
  info.scenario_file = source_file;
  return info;
}

}  // namespace pztsim::cli
