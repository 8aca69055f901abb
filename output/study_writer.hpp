#pragma once
/// \file
/// The file of a Monte Carlo study (pztsim montecarlo), streamed: rows are appended
/// in chunks as the study goes, so memory stays flat in the sample count. The layout
/// is documented in docs/hdf5-format.md ("Study files"):
///
///   /                      root attributes as write_hdf5 (software_version, scenario,
///                          scenario_file, created_utc, format_version) and
///                          kind = "montecarlo", seed (uint64), samples (N planned),
///                          method, design, samples_done (uint64), complete (0/1),
///                          stopped_early (0/1: the stop rule ended it before N),
///                          study_identity (what the rows depend on; --resume checks it)
///   /montecarlo/samples    a compound table, one row per sample × controller × case ×
///                          segment, in sample order, then controller, then case
///                          (scenario order), then segment:
///                            sample            uint64
///                            <parameter>       float64 per perturbed parameter (SI), in
///                                              the order of montecarlo.parameters
///                            controller        fixed-length string (the longest name + 1)
///                            case              fixed-length string
///                            segment           uint32 (0: a step case; 1, 2, …: a stair)
///                            status            enum uint8 {ok, failed, invalid_parameters, unstable}
///                            settled           uint8 (1: settled in the band by the end)
///                            settling_time_s, overshoot, iae, peak_abs_u, saturated_time_s,
///                            rms_error, peak_error, gain, phase_deg  float64
///                            switches          int32
///                            <spec>            uint8 per spec (1: passed)
///                          attributes: units (one per field, "" for text), parameter
///                          paths, spec texts, controllers, and per cell (case ×
///                          segment): cases, segments (uint64), segment_kinds,
///                          segment_durations_s (float64, 0 for a step). A file
///                          of an older pztsim without segment, rms_error and
///                          peak_error reads as segment 0 and NaN.
///   /montecarlo/failures   compound {row uint64, reason variable-length string}: the
///                          message of every row whose status is not ok, in row order
///   /montecarlo/parameters compound {path, distribution (its describe() text), unit}
///                          one row per perturbed parameter
///
/// Identity. For the table to be the same, as read, whatever the thread count, the
/// order of completion or a resume: the file and memory types are packed, every row is
/// written from a zeroed buffer, the string fields are fixed-length and sized from the
/// scenario before the first row, the status is an HDF5 enum, and nothing in the table
/// depends on timing or on the host (wall times are not in it).
///
/// Writing. The file is written as FILE.partial and renamed to FILE by finish(); the
/// destructor of a writer that was not finished removes FILE.partial. Rows go to the
/// file every `chunk_rows` rows (an extendible, chunked dataset) and at finish().
/// Every HDF5 call is checked: failures throw OutputError naming the call and the file.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "output/run_record.hpp"

namespace pztsim::output {

/// The status of one row. Values are those of the HDF5 enum in the file.
enum class StudyStatus : std::uint8_t { ok = 0, failed = 1, invalid_parameters = 2, unstable = 3 };
/// "ok", "failed", "invalid_parameters", "unstable".
const char* study_status_name(StudyStatus s);

/// What the table holds, fixed before the first row.
struct StudyLayout {
  std::vector<std::string> parameter_columns;        ///< field names, e.g. plant_a1 (unique, no '/')
  std::vector<std::string> parameter_paths;          ///< plant.a1
  std::vector<std::string> parameter_units;          ///< SI symbols, "1" for dimensionless
  std::vector<std::string> parameter_distributions;  ///< describe() of each distribution, or "levels [...]"
  std::vector<std::string>
      controllers;  ///< names, scenario order
                    /// The cells of the table, one per case × segment, in scenario order then segment
  /// order: the case's name (repeated over its segments), its segment (0: a step case,
  /// the whole run; 1, 2, …: the stairs of a staircase, the lines of a triangle, the
  /// sine), and the segment's kind ("step", "stair", "trace", "retrace", "sine"). A
  /// row's run_case indexes these. Empty segments / segment_kinds mean 0 / "step" for
  /// every cell.
  std::vector<std::string> cases;
  std::vector<std::uint32_t> segments;
  std::vector<std::string> segment_kinds;
  /// s, per cell: how long a stair lasts (its dwell), the time within which it can
  /// settle, so that a stair that did not settle is censored there; 0 (or empty): the
  /// run's duration.
  std::vector<double> segment_durations_s;
  /// The censoring time of a cell: its stair's duration, or `run_duration_s`.
  double censor_time(std::size_t cell, double run_duration_s) const {
    return cell < segment_durations_s.size() && segment_durations_s[cell] > 0 ? segment_durations_s[cell]
                                                                              : run_duration_s;
  }

  /// 0 for a step cell, else its segment number.
  std::uint32_t segment(std::size_t cell) const { return cell < segments.size() ? segments[cell] : 0; }
  /// "step" unless segment_kinds says otherwise.
  std::string kind(std::size_t cell) const { return cell < segment_kinds.size() ? segment_kinds[cell] : "step"; }
  /// A cell judged by its tracking error (a trace, retrace or sine), not by settling.
  bool tracking(std::size_t cell) const {
    const std::string k = kind(cell);
    return k == "trace" || k == "retrace" || k == "sine";
  }
  /// The cell as people read it: the case's name, with " #j" for segment j > 0.
  std::string cell_label(std::size_t cell) const;
  std::vector<std::string> spec_names;  ///< field names (unique, distinct from the other fields)
  std::vector<std::string> spec_texts;  ///< "settling_time_s <= 0.004 s"
};

/// Root attributes of a study file besides those of FileInfo.
struct StudyInfo {
  FileInfo file;
  std::uint64_t seed = 0;
  std::uint64_t samples = 0;  ///< N planned
  std::string method, design;
  /// The text of scenario::study_identity (root attribute study_identity): what the
  /// rows depend on, so that --resume continues only the same study. "" writes none.
  std::string identity;
  /// The runs' duration (root attribute duration_s): a run that did not settle is
  /// censored there. NaN writes none.
  double duration_s = NaN;
  /// The --set options the study ran with (root attribute set_options; none: not
  /// written), so that a replay command can repeat them.
  std::vector<std::string> set_options;
};

/// One row of /montecarlo/samples.
struct StudyRow {
  std::uint64_t sample = 0;
  std::uint32_t controller = 0, run_case = 0;  ///< indices into StudyLayout::controllers / cases (cells)
  StudyStatus status = StudyStatus::ok;
  bool settled = false;
  double settling_time_s = NaN, overshoot = NaN, iae = NaN, peak_abs_u = NaN, saturated_time_s = NaN;
  /// The tracking error over the segment's window (output/segment_metrics.hpp), m: NaN for a step cell.
  double rms_error = NaN, peak_error = NaN;
  /// A sine cell: |Y|/|R| and arg Y − arg R (degrees) at its frequency; NaN otherwise.
  double gain = NaN, phase_deg = NaN;
  std::int32_t switches = 0;
  std::vector<double> parameters;   ///< one per StudyLayout::parameter_columns
  std::vector<std::uint8_t> specs;  ///< one per spec, 1 = passed
  std::string reason;               ///< status != ok: the message (goes to /montecarlo/failures)
};

class StudyWriter {
 public:
  /// Creates FILE.partial with the root attributes, /montecarlo/parameters and the
  /// empty tables. The parent directory must exist. Throws OutputError, also for a
  /// layout whose lists differ in length, whose field names are empty, hold '/', or
  /// collide (with a fixed field or each other), whose controller or case names
  /// repeat, or for chunk_rows = 0.
  StudyWriter(const std::filesystem::path& file, const StudyInfo& info, const StudyLayout& layout,
              std::size_t chunk_rows = 4096);
  ~StudyWriter();
  StudyWriter(const StudyWriter&) = delete;
  StudyWriter& operator=(const StudyWriter&) = delete;

  /// Appends rows (in the order given: the caller keeps sample order). Throws
  /// OutputError for a row whose parameters/specs counts or indices do not match the
  /// layout, whose spec results are not 0 or 1, that has a reason but status ok, or
  /// that does not come after the row before it in (sample, controller, case) order;
  /// then none of the rows of `rows` is taken, and the writer goes on.
  void append(std::span<const StudyRow> rows);
  /// Rows appended so far.
  std::uint64_t rows() const;
  /// Writes what is buffered, the attributes samples_done and complete, closes,
  /// fsyncs and renames FILE.partial to FILE. Nothing may be appended afterwards.
  /// stopped_early: the study met its stop rule before N (attribute stopped_early).
  void finish(std::uint64_t samples_done, bool complete, bool stopped_early = false);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A study table read back (for tests, the report, and resume checks): every row of
/// /montecarlo/samples with the reasons of /montecarlo/failures joined in, and the
/// root attributes. Throws OutputError naming the file and the object for a file that
/// is not a study file or is damaged.
struct StudyTable {
  StudyLayout layout;
  std::uint64_t seed = 0, samples = 0, samples_done = 0;
  bool complete = false;
  bool stopped_early = false;  ///< the attribute stopped_early (absent: false)
  std::string method, design;
  std::string identity;                  ///< the attribute study_identity, "" if the file has none
  double duration_s = NaN;               ///< the attribute duration_s, NaN if the file has none
  FileInfo file;                         ///< software_version, scenario, scenario_file, created_utc
  std::vector<std::string> set_options;  ///< the attribute set_options (absent: none)
  std::vector<StudyRow> rows;
};
StudyTable read_study(const std::filesystem::path& file);

}  // namespace pztsim::output
