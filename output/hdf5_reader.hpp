#pragma once
/// \file
/// Reads back the files written by write_hdf5 (docs/hdf5-format.md).

#include <filesystem>
#include <vector>

#include "output/run_record.hpp"

namespace pztsim::output {

/// All runs of the file, in the order they were written (link creation order
/// of /runs; by name for files without it). Optional parts that are absent
/// (xe, design, metrics/band_m, solver_stats) stay at their defaults.
/// \throws OutputError naming the HDF5 call, the object and the path.
std::vector<RunRecord> read_hdf5(const std::filesystem::path& file);

/// The root attributes (software_version, scenario, scenario_file, created_utc).
/// \throws OutputError naming the HDF5 call, the object and the path.
FileInfo read_file_info(const std::filesystem::path& file);

/// The root attribute format_version. \throws OutputError.
int read_format_version(const std::filesystem::path& file);

}  // namespace pztsim::output
