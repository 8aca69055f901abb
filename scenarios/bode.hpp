#pragma once
/// \file
/// `pztsim bode`: the frequency response of a scenario's plant from its command
/// input (m; for a stage_chain the inner loop's command r, after the DAC) to the
/// measured position (for a stage_chain the sensor's analog output y_analog, before
/// the ADC; otherwise the plant's output y), two ways:
///   - linearised: core/linearize at rest (all states 0, modes at their initial
///     values; the Bouc-Wen state h = 0, so its small-signal gain is d(1 − α)), then
///     G(jω) = C (jωI − A)⁻¹ B + D on bode.points log-spaced frequencies;
///   - swept: core/sweep with the nonlinear models, a sine of bode.amplitude about 0
///     from rest, on bode.sweep_points log-spaced frequencies up to bode.sweep_f_max.
/// With bode.reference: plant1, also the paper's plant (1), 1/((τ0 s + 1)² (τ1 s + 1)³)
/// with τ0 = 0.8 ms and τ1 = 32 µs (Fig. 2), and the linearised response against it;
/// with bode.reference: none (the default), no reference at all.
/// For every plant: numbers of the plant itself from the linearised model (its DC
/// gain, −3 dB bandwidth and peak, PlantFigures).
/// The DAC's zero-order hold and computation delay are not in either response: they
/// belong to the outer loop's sampling (a controller sampled at 20 kHz sees them on
/// any plant), and (1) is a continuous-time model.
/// Phases are unwrapped along frequency; the linearised phase starts in (−180°, 180°]
/// at f_min (with the reference: shifted by whole turns to start next to that of (1),
/// which starts in (−180°, 180°]).

#include <functional>
#include <string>

#include "output/run_record.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

/// Numbers of the plant itself, from the linearised model G(s) = C (sI − A)⁻¹ B + D.
struct PlantFigures {
  /// 20 log10 |G(0)|: G(0) = D − C A⁻¹ B, or, when A is singular (a stage_chain's
  /// Bouc-Wen memory is a line of equilibria the input does not move), the limit of
  /// G(jω) as ω → 0, followed down from 2π f_min by decades until it settles to 1e-9.
  /// NaN when there is no finite, nonzero DC gain (a pole at s = 0; a zero there, or
  /// a G(0) more than 120 dB below the peak; a limit that does not settle within 12
  /// decades): then dc_note says which, and there is no bandwidth.
  double dc_gain_db = 0;
  std::string dc_note;
  /// The −3 dB bandwidth: the lowest frequency in [f_min, f_max] at which |G| falls
  /// to |G(0)|/√2 (found on the linearised frequencies, refined by bisection in log f
  /// on the exact response). NaN when it is not in the range: then bandwidth_note is
  /// "above f_max" (|G| stays above that level up to f_max), "below f_min" (already
  /// below it at f_min), or empty (no DC gain).
  double bandwidth_hz = 0;
  std::string bandwidth_note;
  /// The largest |G| over [f_min, f_max] and its frequency (refined by a
  /// golden-section search in log f on the exact response when it is inside the range).
  double peak_db = 0, peak_hz = 0;
};

/// Deviations summarised for the console and the file's attributes.
struct BodeSummary {
  std::string plant_type;  ///< plant.type of the scenario
  PlantFigures plant;
  bool reference_plant1 = false;                       ///< bode.reference: plant1; the model1 fields below only then
  double max_db_vs_model1 = 0, max_db_f = 0;           ///< linearised vs (1), f_min … min(2 kHz, f_max)
  double max_deg_vs_model1 = 0, max_deg_f = 0;         ///< linearised vs (1), f_min … min(1 kHz, f_max)
  bool sweep = false;                                  ///< bode.sweep; the sweep fields below only then
  double max_db_sweep_vs_lin = 0, max_db_sweep_f = 0;  ///< sweep vs linearised, sweep points
  double max_deg_sweep_vs_lin = 0, max_deg_sweep_f = 0;
  double max_sweep_residual = 0;
};

struct BodeResult {
  output::BodeRecord record;
  BodeSummary summary;
};

/// progress(done, total) after each sweep frequency.
BodeResult compute_bode(const Scenario& s, const std::function<void(std::size_t, std::size_t)>& progress = {});

/// The lines `pztsim bode` prints (each ends in '\n'):
///   plant <type>, linearised: DC gain <dB> dB, -3 dB bandwidth <Hz> Hz, peak <dB> dB at <Hz> Hz
///   linearised vs (1): ...        only with bode.reference: plant1
///   sweep vs linearised: ...      only with a sweep
/// (the exact wording, with the variants for a bandwidth or DC gain outside the
/// range, is in docs/scenario-format.md, section "pztsim bode").
std::string format_bode_summary(const BodeSummary& m, const BodeSpec& b);

}  // namespace pztsim::scenario
