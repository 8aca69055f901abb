#pragma once
/// \file
/// The comparison table of a scenario (the paper's Table 1, extended): one row
/// per case, one block of columns per controller with the settling time,
/// overshoot, IAE, number of switches and the improvement in settling time
/// over a baseline controller,
///     Δ = 100·(t_base − t_ctrl)/t_base  [%],
/// defined only where both the baseline and the controller have settled.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "output/run_record.hpp"

namespace pztsim::output {

/// One controller on one case.
struct ComparisonCell {
  enum class Status { ok, failed, missing };  ///< missing: no run for this controller and case
  Status status = Status::missing;
  bool settled = false;
  double settling_time_s = NaN;  ///< s, NaN when not settled
  double overshoot = NaN;        ///< fraction of the step
  double iae = NaN;              ///< m·s
  double peak_abs_u = NaN;       ///< max |u|, m
  int switches = 0;
  /// Time on the limits, s (RunRecord::metrics): their union, then each limit
  /// (NaN where the loop has no such limit).
  double saturated_time_s = NaN, saturated_command_s = NaN, saturated_dac_s = NaN, saturated_amp_range_s = NaN,
         saturated_amp_slew_s = NaN;
  /// Δ in %; empty for the baseline itself and where the baseline or this
  /// controller failed, is missing or has not settled (or t_base = 0).
  std::optional<double> improvement_pct;
  /// This controller settled and the baseline ran (ok) but did not settle: Δ is
  /// undefined, and the table says so instead of a bare "—".
  bool baseline_not_settled = false;
  std::string message;                ///< the run's message when it failed
  std::string failure;                ///< failed runs: the reason code (kFailureReasons), else empty
  std::vector<std::string> warnings;  ///< the run's plausibility warnings, one sentence each
  std::string end_limit;              ///< the limit the run ends on (RunRecord::end_limit), or empty

  /// The time on the limit named by end_limit, s (NaN when end_limit is empty
  /// or unknown, or the loop does not record that limit).
  double end_limit_time_s() const;
};

struct ComparisonRow {
  std::string case_name;
  double step_m = NaN;                ///< NaN when no run exists for the case
  std::string case_type = "step";     ///< RunRecord::case_type: beyond a step, the step column shows it
  std::vector<ComparisonCell> cells;  ///< one per controller, in ComparisonTable::controllers order
  /// The baseline's run on this case: empty when it is missing or failed (or
  /// there is no baseline), else whether it settled.
  std::optional<bool> baseline_settled;
};

struct ComparisonTable {
  std::vector<std::string> controllers;  ///< in scenario order
  std::string baseline;                  ///< controller the improvement is measured against
  std::vector<ComparisonRow> rows;       ///< in case order
  std::string scenario;                  ///< the scenario's name (the CSV repeats it on every line)
  /// The position the runs' settling is judged on (Metrics::settle_on): "y", or "y_meas"
  /// when any run was judged on the measured position (the legend says so).
  std::string settle_on = "y";
  std::uint64_t seed = 0;  ///< the scenario's seed of the random streams
};

/// Builds the table from the runs (matched by RunRecord::controller and
/// RunRecord::case_name). The baseline need not be one of controller_order.
/// A run whose status is not "ok" counts as failed. scenario and seed are left
/// for the caller to fill.
/// \throws OutputError if two runs share a controller and a case.
ComparisonTable make_comparison(const std::vector<RunRecord>& runs, const std::vector<std::string>& controller_order,
                                const std::vector<std::string>& case_order, const std::string& baseline);

/// Aligned text with units in the header: columns case, step[nm], then per
/// controller ts[ms] OS[%] IAE[nm·ms] sw Δ[%] (no Δ for the baseline), a
/// legend and the notes. "—" (U+2014) marks a time that has not settled and an
/// undefined improvement; "b.n.s." in Δ a controller that settled where the
/// baseline did not (its ts is beside it); "failed" a failed run; "n/a" a
/// missing one. A run that failed, ends on a limit or has warnings carries a
/// numbered marker (¹ ² …) after its ts cell; its note under the legend gives
/// the failure (reason code and message), the limit it ends on with the time
/// on it, and each warning. When the table would be wider than `max_width`
/// columns, the IAE columns are left out (the legend says so; the CSV always
/// has them).
std::string format_table(const ComparisonTable& table, std::size_t max_width = 120);

/// The per-segment table of the runs of cases beyond a step (RunRecord::segments),
/// one line per case, segment and controller (case order, segment order, then
/// controller order): case, seg (1, 2, …), kind (stair | trace | retrace | sine),
/// controller, then ts[ms] (from the segment's start; "—" not settled) and OS[%]
/// for stairs; IAE[nm·ms] over the segment; rms[nm] and peak[nm] of the error over the window
/// (the linear part of a line, the measured cycles of a sine, the whole stair); gain
/// and phase[deg] for a sine. Cells that do not apply are blank; a failed run's
/// line says "failed". Empty when no run has segments.
std::string format_segment_table(const std::vector<RunRecord>& runs, const std::vector<std::string>& controller_order,
                                 const std::vector<std::string>& case_order);

/// The note of one run, as under the table ("failed (solver_error): …; ends on
/// the command clip (4.2 ms on it); warning: …"); empty when there is nothing to
/// say (an ok run without limit and warnings, a missing run).
std::string cell_note(const ComparisonCell& cell);

/// What `pztsim run` prints on stderr about one run, whatever -q (failures and
/// warnings are not progress), one line each: for a failed run
///   pztsim: error: CONTROLLER on CASE: the run failed (REASON): MESSAGE
/// (" (REASON)" when RunRecord::failure is set), then for each warning
///   pztsim: warning: CONTROLLER on CASE: WARNING
/// Empty for an ok run without warnings.
std::string run_report(const RunRecord& run);

/// The CSV columns, in order: the first eleven are those of earlier versions.
extern const std::vector<std::string> kCsvColumns;

/// Writes the table as CSV, one line per case and controller (case order,
/// then controller order) under the header kCsvColumns (docs/hdf5-format.md,
/// "The CSV summary"), in the units the names say. status is ok | failed |
/// missing; cells that do not apply (not settled, failed, no improvement, a
/// limit the loop does not have) are empty. Written to `file` + ".partial"
/// and renamed. \throws OutputError naming the path.
void write_csv(const ComparisonTable& table, const std::filesystem::path& file);

/// The columns of the per-segment CSV (write_segment_csv), in order.
extern const std::vector<std::string> kSegmentCsvColumns;

/// Writes the per-segment metrics of the runs of cases beyond a step as CSV, one
/// line per case, controller and segment (case order, controller order, segment
/// order) under kSegmentCsvColumns, in the units the names say, by the rules of
/// write_csv (quoting, %.10g numbers, empty cells that do not apply; a failed run is
/// one line with status failed). Nothing is written, and false returned, when no run
/// is of a case beyond a step. \throws OutputError naming the path.
bool write_segment_csv(const std::vector<RunRecord>& runs, const std::vector<std::string>& controller_order,
                       const std::vector<std::string>& case_order, const std::filesystem::path& file);

/// Display width of UTF-8 text in terminal columns (one per code point).
std::size_t display_width(const std::string& utf8);

}  // namespace pztsim::output
