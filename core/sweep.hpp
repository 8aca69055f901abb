#pragma once
/// \file
/// Simulated sine-sweep frequency response of any diagram, linear or not.
///
/// For each frequency f (period T = 1/f, ω = 2π f) a fresh diagram is built by the
/// caller around a sine source (block kind "sine", models/waveform.hpp) with
///   u(t) = offset + A sin(ω t)          (SineParams: phase 0, amplitude A = amplitude),
/// and simulated from rest (diagram.make_context()) over K settling periods followed
/// by M measured periods, t ∈ [0, (K + M) T], where
///   K = max(settle_periods, ⌈settle_time_min_s · f⌉)
/// (the settling time, max(settle_periods·T, settle_time_min_s), rounded up to whole
/// periods, so the measurement starts at a whole period of the drive). The output y is
/// recorded on the uniform grid of P = samples_per_period points per period,
///   y_k = y(K T + k T/P),   k = 0 … N − 1,   N = M·P,
/// through an Observer on the simulator's output grid (Δt = T/P). The value recorded at
/// an instant is the right-continuous one (the last sample the simulator reports at
/// that instant, after events and clock ticks), so held outputs of sampled blocks are
/// measured as they are.
///
/// Fundamental (extract_fundamental), with θ_k = 2π k/P the drive's phase at sample k:
///   ȳ = (1/N) Σ y_k,
///   a = (2/N) Σ (y_k − ȳ) sin θ_k,   b = (2/N) Σ (y_k − ȳ) cos θ_k,
///   Y = a + j b,   so that the fundamental is a sin θ + b cos θ = Im(Y e^{jθ}).
/// Over whole periods of a uniform grid this is exact for any signal periodic in T whose
/// harmonics lie below P/2 (the sampled sin and cos are orthogonal to the constant and
/// to every other harmonic); higher harmonics alias, as in any DFT. Removing the mean
/// first changes nothing in exact arithmetic and keeps a large offset out of the
/// rounding.
///
/// Response. The input phasor in the same convention is U = A (u = A sin θ), so
///   G(jω) = Y / A,   mag_db = 20 log10 |G|,
/// and G equals the transfer function value H(jω) for a stable linear system in
/// steady state: sweep and linearize() (core/linearize.hpp) answer the same question.
/// The output's mean ȳ is reported too (for a linear system: offset · H(0)).
///
/// Phase convention. phase_deg is arg G in degrees, taken in (−180°, 180°] at the first
/// frequency of the list and then unwrapped continuously ALONG THE LIST ORDER: each
/// point adds the multiple of 360° that brings it nearest its predecessor. A lag
/// therefore keeps falling below −180° (plant (1) reaches about −311° at 5 kHz) instead
/// of wrapping to +180°. The unwrapping is only right when the true phase changes by
/// less than 180° between neighbours, so give a list that is sorted and fine enough
/// near resonances. The wrapped value is always std::arg(response).
///
/// Residual (a nonlinearity and settling indicator):
///   residual = rms_k(y_k − ȳ − Im(Y e^{jθ_k})) / (|Y|/√2),
/// the rms of whatever is not mean or fundamental (harmonics, a transient not yet
/// decayed, a drift), relative to the rms of the fundamental. A linear system in steady
/// state gives solver error and the remnant of its start-up transient only (below 1e-7
/// in this project's tests at rtol = 1e-10); a clipped sine gives its harmonic content. 0/0 is 0; a nonzero remainder
/// without fundamental is +∞.
///
/// Solver. The caller's SolverOptions are used, except that max_step is capped at one
/// output-grid step T/P (or the caller's smaller value), so that a guard crossed and
/// re-crossed within a period (a saturation hit by a sine, a diagram with no continuous
/// states at all) is not stepped over by the root finder.
///
/// Errors: bad options throw SimulationError "sine_sweep: parameter OPTION = VALUE
/// violates RULE" (core/checks.hpp); a failure while simulating one frequency is rethrown as SimulationError
/// prefixed with "sine_sweep: at f = F Hz: ".

#include <complex>
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "core/diagram.hpp"
#include "core/simulator.hpp"
#include "core/sine_params.hpp"

namespace pztsim {

struct SweepOptions {
  std::vector<double> frequencies_hz;  ///< each finite and > 0; unwrapped in this order
  double amplitude = 1.0;              ///< A, drive unit; finite, ≠ 0
  double offset = 0.0;                 ///< drive mean, drive unit; finite
  std::string drive_unit = "V";        ///< unit of the sine block's output
  int settle_periods = 20;             ///< ≥ 1
  double settle_time_min_s = 0.0;      ///< s, finite, ≥ 0: settle at least this long
  int measure_periods = 4;             ///< M ≥ 1
  int samples_per_period = 64;         ///< P ≥ 8
};

/// The mean, fundamental and remainder of N = M·P uniform samples over M whole periods.
struct Fundamental {
  double mean = 0.0;            ///< ȳ
  std::complex<double> phasor;  ///< Y = a + j b: fundamental a sin θ + b cos θ
  double residual_rms = 0.0;    ///< rms of y_k − ȳ − Im(Y e^{jθ_k})
};

/// Correlation with sin θ_k and cos θ_k, θ_k = 2π k / P (see the file comment).
/// Throws SimulationError unless P ≥ 3 and samples.size() is a positive multiple of P.
Fundamental extract_fundamental(std::span<const double> samples, int samples_per_period);

struct SweepPoint {
  double f_hz = 0.0;
  std::complex<double> response;  ///< G = Y / A
  double mag_db = 0.0;            ///< 20 log10 |G|
  double phase_deg = 0.0;         ///< arg G in degrees, unwrapped along the list
  double residual = 0.0;          ///< relative rms of the non-fundamental part
  double output_mean = 0.0;       ///< ȳ over the measured periods, output unit
  int settle_periods = 0;         ///< K actually used
};

/// Builds the diagram for one frequency: a Sine block with exactly these parameters
/// (take them whole: frequency, amplitude, offset, phase 0, unit) feeding the input of
/// the system under test. The diagram may be returned finalized or not (sine_sweep
/// finalizes it). Every call must produce the same signal layout, because `output`
/// is resolved once for all frequencies.
using SweepBuilder = std::function<Diagram(const SineParams& drive)>;

/// Called after each frequency with (points done, total).
using SweepProgress = std::function<void(std::size_t done, std::size_t total)>;

/// Checks the options (rules in SweepOptions); throws SimulationError naming the
/// option, its value and the rule.
void validate_sweep_options(const SweepOptions& options);

/// The sweep described in the file comment, one SweepPoint per frequency in list order.
/// `output` must be a width-1 signal of the built diagram.
std::vector<SweepPoint> sine_sweep(const SweepBuilder& build, const SignalRef& output, const SweepOptions& options,
                                   const SolverOptions& solver, const SweepProgress& progress = {});

/// `count` frequencies from f_min to f_max (both included), evenly spaced in log f.
/// count = 1 gives {f_min}. Throws SimulationError unless 0 < f_min ≤ f_max (finite)
/// and count ≥ 1.
std::vector<double> log_spaced_frequencies(double f_min, double f_max, int count);

}  // namespace pztsim
