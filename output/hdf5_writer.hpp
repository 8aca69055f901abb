#pragma once
/// \file
/// Writes the runs of one scenario to an HDF5 file. The layout is documented
/// in docs/hdf5-format.md (format_version 1). The units of derived quantities
/// (design gains, P) come from output/unit_algebra.hpp.

#include <filesystem>
#include <string>
#include <vector>

#include "output/run_record.hpp"

namespace pztsim::output {

/// The format_version attribute of the files this writer produces.
inline constexpr int kHdf5FormatVersion = 1;

/// Writes `runs` (in this order) and `info` to `file`.
///
/// The file is written as `file` + ".partial" and renamed to `file` only once
/// it is complete and closed, so `file` never holds a half-written result. If
/// anything fails, the .partial file is removed, an existing `file` is left
/// untouched, and OutputError is thrown naming the failing call (the HDF5
/// function, or the check on a run's data) and the path. The parent
/// directory must exist. Once SIGINT or SIGTERM has arrived (core/interrupt.hpp),
/// the complete FILE.partial is removed instead of renamed and Interrupted is thrown.
///
/// Each run is checked just before it is written: the trace columns must all
/// have the same length N, t must be nondecreasing, x/xe must hold N·nx /
/// N·nxe values with nx/nxe names and units, the design levels must share one
/// state dimension, and ids must be unique, non-empty and free of '/'.
///
/// An empty info.created_utc is replaced by the current UTC time and an empty
/// info.software_version by pztsim's version.
void write_hdf5(const std::filesystem::path& file, const FileInfo& info, const std::vector<RunRecord>& runs);

/// Writes a frequency response (pztsim bode) to `file`, atomically as write_hdf5:
/// root attributes as there, and group /bode with attributes input, output,
/// operating_point and the numbers of `b`, and subgroups linearized, [sweep], [model1]
/// (each bracketed one only when its curve is not empty),
/// each with datasets f (Hz), mag_db (dB), phase_deg (deg) [, residual (1)].
void write_bode_hdf5(const std::filesystem::path& file, const FileInfo& info, const BodeRecord& b);

/// The current UTC time as ISO 8601, e.g. "2024-05-01T12:34:56Z".
std::string utc_now_iso8601();

}  // namespace pztsim::output
