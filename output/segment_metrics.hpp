#pragma once
/// \file
/// Per-segment metrics of the references beyond a step (models/reference.hpp,
/// CaseReference), computed sample by sample in O(segments) memory.
///
/// A segment j has a span [t_s, t_e] and a measuring window [a, b] ⊆ [t_s, t_e]. Each
/// sample (t_k, y_k, r_k) carries the index of its segment (the case reference's
/// "segment" output), so that the two samples of a boundary event, at one t, fall
/// into the segments before and after it. With e = y − r:
///
/// - Stairs (from level r_from to r_to, jump Δ = r_to − r_from ≠ 0): the step-response
///   metrics of output/metrics.hpp of the stair alone, on the shifted samples
///   (t − t_s, y − r_from, r − r_from) with the step Δ and the band δ:
///       settling time (from t_s), settled (inside the band at the stair's last
///       sample), overshoot max(0, max (y − r_to)·sgn Δ)/|Δ|, IAE = ∫|e| dt.
///   A stair that has not settled by its end has settled = false, t_s = NaN.
///
/// - Every segment: the tracking error over the window, e taken linear between
///   samples and cut at a and b by linear interpolation:
///       rms_error = sqrt( ∫_a^b e² dt / (b − a) ),  e² by trapezoids;
///       peak_error = max |e| over the samples in [a, b] and the cut values at a, b;
///   and the IAE over the whole segment (as for the stairs).
///   Triangle lines: [a, b] = [t_s + f T_h, t_e − f T_h], f the turnaround fraction and
///   T_h the trace (or retrace) time: the linear part of the scan.
///   Sine: [a, b] = [M/f, N/f], the whole periods after the M settle-in cycles.
///
/// - Sine: the gain and phase of y relative to r at the reference frequency ω = 2π f,
///   by the least-squares (DFT) fit over whole periods T = b − a:
///       a_z = (2/T) ∫_a^b z sin ωt dt,  b_z = (2/T) ∫_a^b z cos ωt dt   (z = y, r),
///   so that z ≈ a_z sin ωt + b_z cos ωt = |Z| sin(ωt + φ_z), φ_z = atan2(b_z, a_z);
///       gain = |Y|/|R|,  phase = φ_y − φ_r wrapped to (−180°, 180°].
///   The integrals are trapezoids on the samples, which over whole periods of a
///   uniform grid is exact for the harmonics below the grid's Nyquist rate.
///
/// A window no sample reaches gives NaN.

#include <vector>

#include "output/metrics.hpp"
#include "output/run_record.hpp"

namespace pztsim::output {

/// The plan of one segment (its span, levels and window).
struct SegmentPlan {
  std::string kind;  ///< "stair" | "trace" | "retrace" | "sine"
  double t_start = 0, t_end = 0;
  double r_from = 0, r_to = 0;
  double measure_from = 0, measure_to = 0;
  double frequency = 0;  ///< Hz, sine only (the fit's ω = 2π f)
};

class SegmentTracker {
 public:
  /// \throws std::invalid_argument for a band that is not positive, a stair with
  ///         r_from == r_to, or a window outside its segment's span.
  SegmentTracker(std::vector<SegmentPlan> plan, double band_m);

  /// Adds one sample of segment `segment` (1 … size(); other values are samples
  /// outside every segment, ignored).
  void add(int segment, double t, double y, double r);

  /// The metrics of the samples added so far.
  std::vector<SegmentMetrics> finish() const;

  std::size_t size() const { return plan_.size(); }

 private:
  struct State {
    explicit State(double step, double band) : stair(step, band) {}
    OnlineMetrics stair;  ///< on the shifted samples (every kind: its IAE)
    bool have_prev = false;
    double t_prev = 0, e_prev = 0, y_prev = 0, r_prev = 0;
    double e2 = 0, covered = 0, peak = NaN;
    double ys = 0, yc = 0, rs = 0, rc = 0;
  };
  void window(const SegmentPlan& p, State& st, double t, double e, double y, double r) const;

  std::vector<SegmentPlan> plan_;
  std::vector<State> state_;
  double band_;
};

}  // namespace pztsim::output
