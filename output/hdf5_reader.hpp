#pragma once
/// \file
/// Reads back the files written by write_hdf5 (docs/hdf5-format.md).

#include <filesystem>
#include <vector>

#include "output/run_record.hpp"

namespace pztsim::output {

/// Numbers of larger magnitude (in SI units) are taken for corruption: no quantity
/// of a simulated stage comes near, and the plots' conversions to µm and nm would
/// overflow.
inline constexpr double kMaxMagnitude = 1e100;

/// All runs of the file, in the order they were written (link creation order
/// of /runs; by name for files without it). Optional parts that are absent
/// (xe, design, metrics/band_m, solver_stats) stay at their defaults.
///
/// Checks what docs/hdf5-format.md ("What the reader checks") lists: format_version
/// 1; each object of its stored type (float64, int32, int64 or string) and rank,
/// the lengths that must agree; the values the format allows (finite, NaN only
/// where the format has it, |x| ≤ kMaxMagnitude, t nondecreasing, the closed lists
/// of status, failure, end_limit, solver and the units of r; levels, switches and
/// times consistent with the trace and the design).
/// \throws OutputError naming the object (its HDF5 path or attribute) and the
/// file, and the HDF5 call or the rule broken.
std::vector<RunRecord> read_hdf5(const std::filesystem::path& file);

/// The frequency response of a file of `pztsim bode` (group /bode), checked as
/// read_hdf5 checks a run file: format_version, types, shapes, f > 0 increasing,
/// mag_db the decibels of a double, the curves and numbers present exactly when the
/// format says. numbers holds the documented numbers present, in the order of the
/// format's table. \throws OutputError as read_hdf5.
BodeRecord read_bode_hdf5(const std::filesystem::path& file);

/// The root attributes (software_version, scenario, scenario_file, created_utc).
/// \throws OutputError naming the HDF5 call, the object and the path.
FileInfo read_file_info(const std::filesystem::path& file);

/// The root attribute format_version. \throws OutputError.
int read_format_version(const std::filesystem::path& file);

}  // namespace pztsim::output
