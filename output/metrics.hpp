#pragma once
/// \file
/// Step-response metrics computed sample by sample, in O(1) memory.
///
/// The samples (t_k, y_k, r_k, u_k, s_k), k = 0 … N−1, arrive in nondecreasing
/// t. A guard event gives two samples at the same t (the state before and after
/// it). With the tracking error e_k = y_k − r_k, the band δ and the step s
/// (a step from rest, so the final reference is r_final = s):
///
/// - Settling time (the paper's definition, Section 3.5, on the samples):
///       t_s = inf{ T : |e(t)| ≤ δ for all t ≥ T }.
///   If the last sample is outside the band, the run has not settled:
///   settled = false and t_s = NaN (never the run's duration). If every sample
///   is inside the band, t_s = t_0. Otherwise let k be the last sample outside
///   the band (|e_k| > δ); e is taken linear on [t_k, t_{k+1}] and t_s is the
///   time where it reaches the band edge sgn(e_k)·δ:
///       t_s = t_k + (t_{k+1} − t_k)·(sgn(e_k)·δ − e_k)/(e_{k+1} − e_k).
///   A response that leaves the band again later moves t_s to its last entry.
///
/// - Overshoot, as a fraction of the step:
///       OS = max(0, max_k (y_k − s)·sgn(s)/|s|);   OS = 0 for s = 0.
///
/// - Integral of the absolute error, m·s, by trapezoids on the samples:
///       IAE = Σ_k ∫_{t_k}^{t_{k+1}} |e| dt,   e linear on each interval,
///   i.e. (t_{k+1} − t_k)(|e_k| + |e_{k+1}|)/2 when e_k, e_{k+1} have the same
///   sign, and (t_{k+1} − t_k)(e_k² + e_{k+1}²)/(2(|e_k| + |e_{k+1}|)) when e
///   changes sign (the interval split at the interpolated zero crossing).
///   Exact for a piecewise-linear e.
///
/// - Peak input: peak_abs_u = max_k |u_k|, m (the plant input, after the command
///   clip: never above ū).
///
/// - Peak command and command rate, of the controller's output c_k before the clip
///   (the samples' `command`; = u_k where the caller gives none):
///       peak_abs_command = max_k |c_k|,  m;
///       peak_command_rate = max over k with t_{k+1} > t_k of |c_{k+1} − c_k|/(t_{k+1} − t_k),  m/s.
///   A jump of c at one instant (the two samples of an event, or a sampled
///   controller's tick) has no finite rate and is left out; the rate over the
///   samples' intervals depends on the output grid (output.grid) like every
///   sampled metric.
///
/// - Saturated time: Σ_k (t_{k+1} − t_k) over the intervals whose left sample
///   has s_k = true. At an event the before/after pair shares one t, so the
///   flag that holds on the following interval is the one of the second
///   sample (right-continuous): this is exact for a flag that changes only at
///   samples. With Limits, s_k is the union of the loop's limits (command clip,
///   DAC range, amplifier range, amplifier slew), and the same sum is kept for
///   each limit alone; a limit the loop does not have (Limits::present) is NaN.
///
/// - Switches: the number of add_switch() calls.
///
/// With no samples at all every metric is NaN (switches stays the count).
/// NaN samples of y or u are ignored by the maxima; a NaN error counts as
/// outside the band and makes the IAE NaN.

#include <cstddef>

#include "output/run_record.hpp"

namespace pztsim::output {

/// The settling band of the paper: ±30 nm around the set point.
inline constexpr double kDefaultBand_m = 30e-9;

/// Which limits of the loop are active at a sample (and, in `present`, which the
/// loop has at all).
struct Limits {
  bool command = false;    ///< the command clip σ_p at ±ū (or the NSC's σ_s)
  bool dac = false;        ///< the DAC held at the end of its range
  bool amp_range = false;  ///< the amplifier at v_min or v_max
  bool amp_slew = false;   ///< the amplifier at its slew-rate limit
  bool any() const { return command || dac || amp_range || amp_slew; }
};

class OnlineMetrics {
 public:
  /// \param step_m the step amplitude s (m), from rest.
  /// \param band_m the settling band δ (m), > 0.
  /// \throws std::invalid_argument for a band that is not positive and finite,
  ///         or a step that is not finite.
  /// \param present the limits the loop has (default: the command clip only);
  ///        the others are NaN in finish().
  explicit OnlineMetrics(double step_m, double band_m = kDefaultBand_m, Limits present = {true, false, false, false});

  /// Adds one sample. \param saturated whether the plant input is saturated
  /// from this sample on. \throws std::invalid_argument if t is not finite or
  /// smaller than the previous sample's t.
  void add(double t, double y, double r, double u, bool saturated) { add(t, y, r, u, Limits{saturated}); }
  /// Adds one sample with the limits active from this sample on.
  void add(double t, double y, double r, double u, Limits limits) { add(t, y, r, u, limits, u); }
  /// Adds one sample with the controller's output before the clip.
  void add(double t, double y, double r, double u, Limits limits, double command);

  /// Counts one level switch.
  void add_switch() { ++switches_; }

  /// The metrics of the samples added so far (can be called at any time).
  Metrics finish() const;

  std::size_t samples() const { return n_; }

 private:
  double step_, band_;
  std::size_t n_ = 0;
  int switches_ = 0;

  // previous sample
  Limits present_;
  double t_prev_ = 0, e_prev_ = 0;
  Limits lim_prev_;
  bool inside_prev_ = false;

  double entry_t_ = 0;  ///< time of the last entry into the band (valid when inside_prev_)
  double max_dev_ = -std::numeric_limits<double>::infinity();  ///< max (y − s)·sgn(s)
  double iae_ = 0;
  double peak_u_ = NaN;
  double peak_command_ = NaN, peak_rate_ = NaN, c_prev_ = NaN;
  double sat_time_ = 0;
  double sat_command_ = 0, sat_dac_ = 0, sat_amp_range_ = 0, sat_amp_slew_ = 0;
};

}  // namespace pztsim::output
