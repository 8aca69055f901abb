#pragma once
/// \file
/// The data model of one simulated run, as written to and read from the HDF5
/// result file (docs/hdf5-format.md) and summarised by the comparison table.
///
/// Units are SI throughout: time in s, position and plant input in m.

#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/error.hpp"

namespace pztsim::output {

inline constexpr double NaN = std::numeric_limits<double>::quiet_NaN();

/// The unit written for a state whose unit no form of the model makes certain (a
/// general state-space model without declared state_units): never a guess.
inline constexpr const char* kUnknownUnit = "unknown";

/// Writing or reading a result file (HDF5 or CSV) failed. what() names the
/// call that failed and the path. Derives from SimulationError so that code
/// catching the simulator's errors sees it too.
class OutputError : public pztsim::SimulationError {
 public:
  using pztsim::SimulationError::SimulationError;
};

/// The sampled signals of one run, one sample per row (N rows).
///
/// Sampling rule (docs/hdf5-format.md): one sample per output grid point, and
/// two samples at the same t at each guard event (before and after it). Times
/// are nondecreasing.
struct Trace {
  std::vector<double> t;       ///< time, s
  std::vector<double> y;       ///< true position, m
  std::vector<double> y_meas;  ///< measured position (with sensor noise), m
  std::vector<double> r;       ///< reference, m
  std::vector<double> u;       ///< plant input after saturation, m (command_unit)
  /// Unit of r and u: "m", or "V" for an open-loop drive of the amplifier input.
  std::string command_unit = "m";
  /// Amplifier output voltage, V (stage_chain plants only; else empty).
  std::vector<double> v_amp;
  /// Level index i of the NSC; 0 for lq; -1 for controllers without levels.
  std::vector<int> mode;

  std::size_t nx = 0;                         ///< plant state dimension
  std::vector<std::string> x_names, x_units;  ///< one per state column
  std::vector<double> x;                      ///< row-major N×nx plant state

  std::size_t nxe = 0;                          ///< NSC extended state dimension (else 0)
  std::vector<std::string> xe_names, xe_units;  ///< one per column
  std::vector<double> xe;                       ///< row-major N×nxe

  std::size_t size() const { return t.size(); }
};

/// A switch of the active NSC level at time t (from level `from` to `to`).
struct SwitchEvent {
  double t;
  int from;
  int to;
};

/// One level of the nested switching controller.
struct LevelDesign {
  double rho;                     ///< over-saturation level ρ_i (dimensionless)
  Eigen::MatrixXd P;              ///< Lyapunov matrix (n×n) of the level, x'Px ≤ μ² on X_i
  Eigen::RowVectorXd K;           ///< gain for the normalised input u/ū_s (1/unit of each state)
  Eigen::RowVectorXd K_physical;  ///< ū_s·K: gain in plant-input units (m per state unit)
  double mu;                      ///< size μ_i of the level set (dimensionless)
};

/// Performance metrics of a step response (definitions in output/metrics.hpp).
struct Metrics {
  double settling_time_s = NaN;  ///< s; NaN when not settled
  bool settled = false;
  double overshoot = NaN;          ///< fraction of the step (0.1 = 10 %)
  double iae = NaN;                ///< ∫|y − r| dt, m·s
  double peak_abs_u = NaN;         ///< max |u|, m (after the command clip)
  double peak_abs_command = NaN;   ///< max |c| of the controller's output before the clip, m
  double peak_command_rate = NaN;  ///< max |dc/dt| between samples, m/s (jumps at one instant left out)
  /// Total time with any limit of the loop active, s (the union of the limits
  /// below: time on two limits at once counts once).
  double saturated_time_s = NaN;
  /// Time on each limit, s; NaN where the loop has no such limit (no DAC and no
  /// amplifier outside a stage_chain plant).
  double saturated_command_s = NaN;    ///< the command clip sigma_p at +-u_bar (and the NSC's sigma_s)
  double saturated_dac_s = NaN;        ///< the DAC held at the end of its range (stage_chain)
  double saturated_amp_range_s = NaN;  ///< the amplifier at v_min or v_max (stage_chain)
  double saturated_amp_slew_s = NaN;   ///< the amplifier slew-rate (current) limit (stage_chain)
  int switches = 0;                    ///< number of level switches
  double band_m = NaN;                 ///< settling band δ used for settling_time_s, m
  /// The position settling_time_s and settled judge (key metrics.settle_on): "y", the
  /// true position (default), or "y_meas", the measured one (sampled, quantised, noisy:
  /// what the paper's experiment could judge). With "y_meas" the true position's
  /// settling is kept beside it in settling_time_true_s and settled_true.
  std::string settle_on = "y";
  double settling_time_true_s = NaN;  ///< s, on y; NaN when not settled or settle_on = "y"
  bool settled_true = false;          ///< on y (settle_on = "y_meas" only)
  /// y − r at the last sample, m: how far from the band a run that did not settle
  /// ends (pztsim tune's penalty). Not written to the files.
  double final_error_m = NaN;
};

/// The metrics of one segment of a case beyond a step (output/segment_metrics.hpp
/// has the definitions): a stair of a staircase, a trace or retrace of a triangle
/// scan, the measured cycles of a sine. A step case has no segments: its one segment
/// is the run, whose metrics are RunRecord::metrics.
struct SegmentMetrics {
  int index = 0;              ///< 1, 2, … in time order
  std::string kind;           ///< "stair" | "trace" | "retrace" | "sine"
  double t_start = NaN;       ///< s, the segment's start
  double t_end = NaN;         ///< s, its end
  double r_from = NaN;        ///< m: the level before the stair; r at the start of a line; 0 for a sine
  double r_to = NaN;          ///< m: the stair's level; r at the end of a line; the sine's amplitude
  double measure_from = NaN;  ///< s: start of the window of rms_error, peak_error (and the fit)
  double measure_to = NaN;    ///< s: its end
  // stairs (relative to the stair: from r_from to r_to, time from t_start)
  double settling_time_s = NaN;  ///< s after t_start; NaN when not settled by t_end
  bool settled = false;
  double overshoot = NaN;  ///< fraction of the stair's jump
  double iae = NaN;        ///< ∫|y − r| dt over the segment, m·s (every kind)
  // every kind: the tracking error over [measure_from, measure_to]
  double rms_error = NaN;   ///< m
  double peak_error = NaN;  ///< m, max |y − r|
  // sine
  double gain = NaN;       ///< |Y|/|R| at the reference frequency
  double phase_deg = NaN;  ///< arg Y − arg R, degrees in (−180, 180]
};

/// Why a run failed: the closed list of numerical and physical reasons a scenario
/// that validates can still fail for at run time (docs/hdf5-format.md).
///   solver_error    the integrator gave up (CVODE error or Odeint step failure)
///   too_many_steps  more than solver.max_steps internal steps in one output interval
///   chattering      more than solver.chatter.max_events guard events within its window
///   non_finite      a block produced NaN (or the state became non-finite)
///   internal        anything else: a pztsim bug, reported with its message
inline constexpr const char* kFailureReasons[] = {"solver_error", "too_many_steps", "chattering",
                                                  "non_finite",   "internal",       "unstable"};

/// Counters reported by the ODE solver and the hybrid-event machinery.
struct SolverStats {
  long steps = 0, rhs_evals = 0, jac_evals = 0, nonlinear_iters = 0, error_test_fails = 0, root_evals = 0, restarts = 0,
       guard_events = 0, clock_ticks = 0;
};

/// Everything recorded about one run (one controller on one case).
struct RunRecord {
  /// Group name under /runs, e.g. "nsc__step_500nm". Readers identify runs by
  /// their attributes, not by this name.
  std::string id;
  std::string controller, controller_type, case_name;
  double step_m = 0;
  std::string status = "ok", message;  ///< status "ok" | "failed"; message: the failure, or the warnings
  std::string failure;                 ///< status failed: one of kFailureReasons; else empty
  /// Plausibility warnings of the run (a step inside the settling band, a u_bar
  /// beyond any travel, a design check relaxed by checks: warn, a chatter latch),
  /// each one sentence; joined into message, with the sentence on end_limit after them.
  std::vector<std::string> warnings;
  /// The limit the run ends on, or empty: "command clip", "DAC range",
  /// "amplifier v_min", "amplifier v_max", "amplifier slew".
  std::string end_limit;
  Trace trace;
  std::vector<SwitchEvent> events;
  std::vector<LevelDesign> design;  ///< empty for controllers other than nsc
  Metrics metrics;
  /// The case's type (CaseSpec::type) and, beyond a step, its per-segment metrics.
  std::string case_type = "step";
  std::vector<SegmentMetrics> segments;
  SolverStats stats;
  double wall_time_s = 0;
  std::string solver;  ///< "cvode" | "odeint" | "exact"
  /// open_loop runs: the hysteresis loop of y against the drive over the last
  /// period of the run (against v_amp for an amplifier drive, against r otherwise) (output/hysteresis.hpp), width /
  /// span; NaN otherwise.
  double loop_width_ratio = NaN;
};

/// One frequency response curve; phase unwrapped along f.
struct FrequencyCurve {
  std::vector<double> f_hz, mag_db, phase_deg;
  std::vector<double> residual;  ///< sweep only: relative rms of the non-fundamental part
  std::string description;
};

/// The frequency responses of `pztsim bode`.
struct BodeRecord {
  std::string input, output, operating_point;
  std::string reference = "none";                       ///< bode.reference: none | plant1 (then model1 is filled)
  std::vector<std::pair<std::string, double>> numbers;  ///< scalar attributes (SI or dB/deg)
  FrequencyCurve linearized, sweep, model1;
};

/// File-level information stored as attributes of the root group.
struct FileInfo {
  std::string software_version, scenario_yaml, created_utc, scenario_file;
};

}  // namespace pztsim::output
