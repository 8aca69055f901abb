#pragma once
/// \file
/// `pztsim tune`: the free parameters of one controller tuned by NLopt to minimise the
/// objective of the scenario's `tune:` section, under its constraints, on the
/// scenario's cases (docs/tuning.md).
///
/// Free parameters. tune.parameters, or the type's defaults (default_tune_parameters),
/// each a key of the tuned controller with a box [low, high] in the key's unit. The
/// search runs on z ∈ [0, 1]^n: x = low·(high/low)^z for a log scale, low + z·(high − low)
/// for a linear one (auto: log when low > 0 and high/low ≥ 10). The values in the
/// scenario file are not a starting point: DIRECT starts from the box's centre, CRS
/// from random points of it.
///
/// One evaluation of x. The scenario with the tuned controller alone (the others are
/// left out), its keys set to x, every rule of the scenario checked (a point that
/// breaks one is infeasible); for nsc and lq the load-time conditions (39) and (40)
/// are relaxed to warnings (checks: warn) so that the search may explore beyond them,
/// and each point records whether it lies beyond them. Every case runs without traces,
/// the cases in parallel (TuneOptions::threads), each with a position limit of 20 times
/// the largest step (an unstable point fails fast). With T the duration, δ the band, a
/// case costs
///   t_s                                      when it settled,
///   T·(1 + min(9, ln(|e(T)|/δ)))             when it ran but did not settle (e(T) = y − r at
///                                            the end: ≥ δ, so the cost is ≥ T and grows
///                                            smoothly with how far from the band it ends),
///   11·T                                     when it failed,
/// and the objective is
///   total   Σ_k cost_k                (s)
///   mean    Σ_k cost_k / K
///   worst   max_k cost_k
///   iae     Σ_k IAE_k / |s_k|         (s; a failed case 11·T)
///   p95     Σ_k P95_k, P95_k the 95th percentile (definition 7) of cost_k over the
///           first `samples` samples of the scenario's montecarlo section (the same
///           samples at every evaluation: common random numbers), an unsettled run
///           costing T, a failed one 11·T; the constraints hold on the nominal plant.
/// Constraints, each a violation ≥ 0 (0: met); v is their sum over the constraints and
/// the cases:
///   no_saturation  Σ_k max(0, peak_abs_command_k/ū − 1) + saturated_command_s_k/T
///                  (the command before the clip within ±ū, and no clip active: the
///                  NSC's own σ_s included);
///   overshoot      Σ_k max(0, OS_k − OS_max)/max(OS_max, 0.01);
///   command_rate   Σ_k max(0, rate_k/rate_max − 1);
///   stable         pid and pid_aw: the loop of the plant linearised at rest (the
///                  saturation ignored) with the continuous PID has every eigenvalue in
///                  Re < 0, else 1 (a sampled PID is checked in continuous time: the
///                  sampling's delay is not part of the check); nsc and lq are stable on
///                  their design model by construction, and the check passes;
///   a run that failed, or a broken rule of the scenario: 1.
/// The budgets are NLopt's maxeval: CRS may evaluate its population beyond it by a
/// few points.
/// The optimiser sees objective + (v > 0 ? P·(1 + v) : 0), P = 100·T·K. The result is
/// the feasible point of least objective among all evaluated (the first of equal
/// ones), never an infeasible one.
///
/// Search (NLopt 2.7, C API): the global method on the unit box for
/// search.evaluations evaluations (crs, the default: NLOPT_GN_CRS2_LM, seeded by
/// search.seed; direct: NLOPT_GN_DIRECT_L, which stops early once its boxes are small),
/// then the local method for search.local_evaluations, shared between up to three
/// starts: the best feasible points of the global phase that lie apart (distance > 0.2
/// in the unit box), best first (sbplx: NLOPT_LN_SBPLX, neldermead: NLOPT_LN_NELDERMEAD,
/// both on the penalised objective with an initial step of 0.05; cobyla:
/// NLOPT_LN_COBYLA on the objective with v ≤ 0 as its constraint). Every evaluation is
/// deterministic, so a search gives the same result at any thread count; another seed
/// gives another crs search (docs/tuning.md lists the spread over seeds).
///
/// Interrupts: SIGINT or SIGTERM ends the search at the next evaluation (Interrupted).

#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

/// The type's free parameters and their documented boxes (kp, ki, kd, tf for pid; also
/// tt for pid_aw; omega and zeta for nsc and lq). Empty for a type that has none.
std::vector<TuneParameterSpec> default_tune_parameters(const std::string& controller_type);

struct TuneParameter {
  std::string key;   ///< kp
  std::string path;  ///< controllers[2].kp
  Unit unit = Unit::Dimensionless;
  double low = 0, high = 0;  ///< SI
  bool log = false;
  double initial = 0;  ///< the scenario's value (SI)
};

struct TuneProblem {
  std::size_t controller = 0;  ///< index into Scenario::controllers
  std::string name, type;
  std::vector<TuneParameter> parameters;
  bool defaults = false;  ///< the parameters are the type's defaults
  std::string objective;
  bool no_saturation = false, stable = true;
  double overshoot_max = std::numeric_limits<double>::infinity();
  double command_rate_max = std::numeric_limits<double>::infinity();
  std::string global, local;
  long evaluations = 0, local_evaluations = 0;
  std::uint64_t seed = 0;
  long samples = 0;

  /// x of z ∈ [0, 1]^n and back.
  std::vector<double> values(std::span<const double> z) const;
  std::vector<double> unit_point(std::span<const double> values) const;
};

/// The scenario's tune section for the controller named tune.controller. Throws
/// ConfigIssue at the key ("tune.controller", "tune.parameters[1].low") for an unknown
/// controller, a type with nothing to tune, a key the controller does not have, a
/// bound that is no quantity of the key's unit, low ≥ high, a log scale with low ≤ 0,
/// a bound outside the key's own rule, an overshoot or command rate that is no
/// quantity, objective p95 without a montecarlo section, or a key given twice.
TuneProblem compile_tune(const Scenario& s);

struct CaseOutcome {
  std::string run_case;
  std::string status;  ///< ok | failed
  bool settled = false;
  double settling_time_s = std::numeric_limits<double>::quiet_NaN();
  double overshoot = 0, iae = 0, peak_abs_command = 0, peak_command_rate = 0, saturated_time_s = 0;
  double cost = 0;
};

struct Evaluation {
  std::vector<double> values;  ///< SI, one per parameter
  double objective = std::numeric_limits<double>::infinity();
  double penalised = std::numeric_limits<double>::infinity();
  double violation = 0;
  bool feasible = false;
  std::string why;             ///< the first broken constraint, for an infeasible point
  bool beyond_checks = false;  ///< nsc/lq: the point breaks (39) or (40)
  std::vector<CaseOutcome> cases;
};

struct TuneProgress {
  long evaluation = 0, budget = 0;   ///< evaluations done, planned in all
  const char* phase = "";            ///< "global" | "local"
  const Evaluation* best = nullptr;  ///< the best feasible so far, or null
  double elapsed_s = 0;
};

struct TuneOptions {
  unsigned threads = 0;  ///< 0: all cores
  /// Called after every evaluation, on the caller's thread.
  std::function<void(const TuneProgress&)> progress;
};

struct TuneResult {
  Evaluation initial;  ///< the scenario's own values
  Evaluation best;     ///< feasible, or the initial point when no point was (found = false)
  bool found = false;
  long evaluations = 0;
  double seconds = 0;
  long beyond_checks = 0;  ///< evaluated points that broke (39) or (40) (nsc, lq)
};

/// Evaluates one point (see the file comment).
Evaluation evaluate_point(const Scenario& s, const TuneProblem& p, std::span<const double> values,
                          unsigned threads = 1);

/// The search.
TuneResult tune(const Scenario& s, const TuneProblem& p, const TuneOptions& options = {});

/// The value as the tuned file writes it: `digits` significant digits and the key's SI
/// unit ("483.4 1/s", "0.5184" for a dimensionless key).
std::string tuned_value_text(double value, Unit unit, int digits);

}  // namespace pztsim::scenario
