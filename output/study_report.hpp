#pragma once
/// \file
/// The analysis of a study table (`pztsim report`, and the summary that `pztsim
/// montecarlo` prints): every number is computed with core/statistics.hpp, the one
/// statistics module of pztsim.
///
/// Groups. Rows are grouped per controller × cell: a step case, or one stair of a
/// staircase case (its segment j, shown as "case #j"). A group of n rows (one per sample
/// done) has, per row, a settling observation (core/statistics.hpp: Observation):
///   status ok, settled      {settling_time_s, uncensored}
///   status ok, not settled  {T, censored}      T = the runs' duration (duration_s)
///   any other status        {T, censored}      (failed, invalid_parameters, unstable)
/// so a run that did not settle counts as settling after the end of the run, never as
/// missing. Its statistics:
///   p5, p50, p95   definition 7 percentiles over the n observations, with their
///                  distribution-free 95 % intervals from order statistics; a
///                  percentile whose order statistics reach a censored run reads
///                  "> T" (with more than 5 % of the runs censored p95 always does;
///                  at exactly 5 % too, since definition 7 then interpolates towards
///                  the first censored rank);
///   max            the largest, "> T" when any run is censored;
///   mean           over the n observations with each censored one at T: the true
///                  mean is at least that ("≥" when any run is censored);
///   failures       counts per status and the distinct reasons (their first 160
///                  characters) with their counts, most frequent first.
/// Each spec: passed k of n runs, k/n and its 95 % Wilson interval.
///
/// Paired differences (common random numbers: sample i gives every controller the
/// same plant and noise). For a case and two controllers A and B, over the samples
/// that have a row of both: "A faster" counts samples with t_A < t_B, a censored time
/// ranking above every settled one (so a settled A beats an unsettled B); "ties" the
/// samples where both are censored or t_A = t_B. The median of t_A − t_B is taken over
/// the samples where both settled, with its distribution-free 95 % interval (the
/// percentile interval of those differences): negative means A settles sooner.
///
/// Worst samples (WorstSamples, also montecarlo.traces.worst): per controller, the
/// samples with the largest key, key = the largest settling time over the cases, +∞
/// for a row that failed or did not settle; ties go to the lower sample index.
///
/// Sensitivity. Per controller × case and metric (settling_time_s with unsettled runs
/// at T; overshoot, iae, peak_abs_u, saturated_time_s), over the rows of status ok:
/// Spearman's ρ and the PRCC of each parameter, with p-values (core/statistics.hpp).
/// A metric that is not finite in some ok row (overshoot of a zero step) leaves that
/// row out. Fewer than k + 2 rows, or a constant column, gives NaN ("-").
///
/// Sobol indices (a saltelli study, core/sensitivity.hpp): per controller × case, of
/// the settling time (unsettled runs at T) and of the IAE, over the whole base points
/// of the samples done whose k + 2 rows all ran (status ok); a base point with a row
/// that failed is left out, and counted. The bootstrap (1000 resamples) is keyed by
/// the study's seed, so a report is reproducible.
///
/// Convergence: at n = 16, 32, 64, … and at the last sample, p95 with its interval and
/// each spec's pass rate with its Wilson interval over samples 0 … n − 1.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/sensitivity.hpp"
#include "core/statistics.hpp"
#include "output/study_writer.hpp"

namespace pztsim::output {

/// The settling observation of a row (see the file comment).
Observation settling_observation(const StudyRow& row, double duration_s);

struct PercentileSummary {
  double p = 0;
  PercentileEstimate estimate;
  Interval interval;
};

/// What the rows of one controller × case give.
struct GroupTally {
  std::vector<Observation> settling;
  std::uint64_t runs = 0, settled = 0, failed = 0, invalid = 0, unstable = 0;
  std::vector<std::uint64_t> passed;                           ///< per spec
  std::vector<std::pair<std::string, std::uint64_t>> reasons;  ///< distinct reasons, in first-seen order
  double duration_s = std::numeric_limits<double>::quiet_NaN();

  /// A trace, retrace or sine: judged by its tracking error. Its rows of status ok
  /// give rms_error, peak_error (m), and a sine's gain and phase_deg.
  bool tracking = false;
  std::vector<double> rms, peak, gain, phase;

  GroupTally(std::size_t specs, double duration, bool tracking_cell = false)
      : passed(specs, 0), duration_s(duration), tracking(tracking_cell) {}
  void add(const StudyRow& row);
  /// Runs that did not settle, of status ok.
  std::uint64_t not_settled() const { return runs - settled - failed - invalid - unstable; }
};

/// A cell as people read it: the case, with " #j" for stair j (segment > 0).
std::string cell_text(const std::string& run_case, std::uint32_t segment);

struct GroupSummary {
  std::string controller, run_case;
  std::uint32_t segment = 0;  ///< 0: a step case; j: stair j of a staircase
  std::uint64_t runs = 0, settled = 0, not_settled = 0, failed = 0, invalid = 0, unstable = 0;
  std::vector<PercentileSummary> percentiles;  ///< p5, p50, p95 (empty when no run)
  PercentileEstimate max;                      ///< censored: above value
  double mean = 0;
  bool mean_is_lower_bound = false;
  struct Spec {
    std::uint64_t passed = 0;
    Interval wilson;
  };
  std::vector<Spec> specs;
  std::vector<std::pair<std::string, std::uint64_t>> reasons;  ///< most frequent first
  /// A tracking cell (GroupTally::tracking): the percentiles p50, p95 and the max of
  /// rms_error and peak_error (m), and the medians of gain and phase_deg, over its
  /// rows of status ok (NaN when none, or not a sine).
  bool tracking = false;
  double rms_p50 = NaN, rms_p95 = NaN, rms_max = NaN, peak_p50 = NaN, peak_p95 = NaN, peak_max = NaN;
  double gain_p50 = NaN, phase_p50 = NaN;
};
GroupSummary summarize(const GroupTally& t, double confidence = 0.95);

struct PairedDifference {
  std::string run_case, a, b;
  std::uint32_t segment = 0;
  std::uint64_t pairs = 0, a_faster = 0, b_faster = 0, ties = 0, both_settled = 0;
  double median = std::numeric_limits<double>::quiet_NaN();  ///< of t_A − t_B where both settled
  Interval interval{-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
};

struct Sensitivity {
  std::string controller, run_case, metric;
  std::uint32_t segment = 0;
  std::uint64_t rows = 0;             ///< the rows used
  std::vector<Correlation> spearman;  ///< per parameter
  std::vector<Correlation> prcc;      ///< per parameter
};

struct WorstSample {
  std::uint64_t sample = 0;
  double key = 0;   ///< +∞: a run failed or did not settle
  std::string why;  ///< for key +∞: "case C: not settled", "case C: failed: REASON", …
};

/// The worst samples per controller, fed rows in sample order (see the file comment).
class WorstSamples {
 public:
  /// `tracking`: per cell, 1 for a trace, retrace or sine. Those are left out of the
  /// key when the table has a step or stair; a table of tracking cells only is ranked
  /// by the largest rms_error instead (+∞ for a row not ok).
  WorstSamples(std::size_t keep, std::size_t controllers, std::vector<char> tracking = {})
      : keep_(keep), per_(controllers), tracking_(std::move(tracking)) {
    by_rms_ = !tracking_.empty() && std::all_of(tracking_.begin(), tracking_.end(), [](char t) { return t != 0; });
  }
  /// The rows of one sample.
  void add(std::span<const StudyRow> rows);
  /// Per controller, worst first.
  const std::vector<std::vector<std::pair<double, std::uint64_t>>>& worst() const { return per_; }

 private:
  std::size_t keep_;
  std::vector<std::vector<std::pair<double, std::uint64_t>>> per_;
  std::vector<char> tracking_;
  bool by_rms_ = false;
};

struct SobolReport {
  std::string controller, run_case, metric;
  std::uint32_t segment = 0;
  std::uint64_t base_points = 0;  ///< used
  std::uint64_t dropped = 0;      ///< base points left out (a row not ok, or a non-finite metric)
  std::vector<SobolIndex> index;  ///< per parameter; empty when undefined (see why)
  double variance = 0;
  std::string why;  ///< why there are no indices
};

struct ConvergencePoint {
  std::uint64_t samples = 0;
  PercentileSummary p95;
  std::vector<std::pair<double, Interval>> pass;  ///< per spec: rate, Wilson interval
};

struct StudyReport {
  const StudyTable* table = nullptr;
  double duration_s = 0;
  std::vector<GroupSummary> groups;  ///< controller-major, then case
  std::vector<PairedDifference> paired;
  std::vector<Sensitivity> sensitivity;
  std::vector<std::vector<WorstSample>> worst;             ///< per controller, worst first
  std::vector<std::vector<ConvergencePoint>> convergence;  ///< per group
  std::vector<std::string> metrics;                        ///< of the sensitivity, in order
  std::vector<SobolReport> sobol;                          ///< a saltelli study only
};

struct ReportOptions {
  std::size_t worst = 5;
  double confidence = 0.95;
};

/// Everything above from a study read back. Throws OutputError when the table has no
/// duration_s and some run did not settle (the censoring value is unknown).
StudyReport make_report(const StudyTable& table, const ReportOptions& options = {});

/// The `pztsim montecarlo ... --replay K` command of a sample of the study.
std::string replay_command(const StudyTable& table, std::uint64_t sample);

}  // namespace pztsim::output
