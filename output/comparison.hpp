#pragma once
/// \file
/// The comparison table of a scenario (the paper's Table 1, extended): one row
/// per case, one block of columns per controller with the settling time,
/// overshoot, IAE, number of switches and the improvement in settling time
/// over a baseline controller,
///     Δ = 100·(t_base − t_ctrl)/t_base  [%],
/// defined only where both the baseline and the controller have settled.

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
  int switches = 0;
  /// Δ in %; empty for the baseline itself and where the baseline or this
  /// controller failed, is missing or has not settled (or t_base = 0).
  std::optional<double> improvement_pct;
  std::string message;           ///< the run's message when it failed
};

struct ComparisonRow {
  std::string case_name;
  double step_m = NaN;                ///< NaN when no run exists for the case
  std::vector<ComparisonCell> cells;  ///< one per controller, in ComparisonTable::controllers order
};

struct ComparisonTable {
  std::vector<std::string> controllers;  ///< in scenario order
  std::string baseline;                  ///< controller the improvement is measured against
  std::vector<ComparisonRow> rows;       ///< in case order
};

/// Builds the table from the runs (matched by RunRecord::controller and
/// RunRecord::case_name). The baseline need not be one of controller_order.
/// A run whose status is not "ok" counts as failed.
/// \throws OutputError if two runs share a controller and a case.
ComparisonTable make_comparison(const std::vector<RunRecord>& runs,
                                const std::vector<std::string>& controller_order,
                                const std::vector<std::string>& case_order, const std::string& baseline);

/// Aligned text with units in the header: columns case, step[nm], then per
/// controller ts[ms] OS[%] IAE[nm·ms] sw Δ[%] (no Δ for the baseline), and a
/// legend. "—" (U+2014) marks a time that has not settled and an undefined
/// improvement; "failed" a failed run; "n/a" a missing one. When the table
/// would be wider than `max_width` columns, the IAE columns are left out
/// (the legend says so; the CSV always has them).
std::string format_table(const ComparisonTable& table, std::size_t max_width = 120);

/// Writes the table as CSV, one line per case and controller (case order,
/// then controller order) under the header
///   case,step_nm,controller,status,settled,settling_time_ms,overshoot_pct,
///   iae_nm_ms,switches,improvement_pct,message
/// in the units the names say. status is ok | failed | missing; cells that do
/// not apply (not settled, failed, no improvement) are empty. Written to
/// `file` + ".partial" and renamed. \throws OutputError naming the path.
void write_csv(const ComparisonTable& table, const std::filesystem::path& file);

/// Display width of UTF-8 text in terminal columns (one per code point).
std::size_t display_width(const std::string& utf8);

}  // namespace pztsim::output
