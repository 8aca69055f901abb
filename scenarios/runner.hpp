#pragma once
/// \file
/// The runner: turns a loaded Scenario into one diagram per controller × case,
/// simulates it, and returns one output::RunRecord per run.
///
/// The loop of every run (blocks in the order they are added, which is also the
/// order in which sampled blocks tick at a shared instant):
///
///   ref ─► [estimator] ─► controller ─► sat (σ_p at ±ū) ─► plant ─┐
///    ▲          ▲                                                 │ y (y_meas = y: an ideal sensor)
///    │          └──────────────── y_meas / state source ◄─────────┘
///
/// - `nsc` and `lq` take the design-model state from the state source: `exact`
///   uses the plant's own state for model (35) (or a state-space plant of the
///   design order), and [y, ẏ] from the exact derivative of the output for plant (1);
///   `estimated` uses controllers/velocity_estimator.hpp on the measured position.
/// - `pid` and `pid_aw` get r and y_meas.
/// The loader has built every run's loop before (scenarios/preflight.hpp), so a run
/// fails only for a numerical or physical reason: status "failed", failure one of
/// output::kFailureReasons, and the message; the other runs go on. A run that ends on
/// a limit of the loop is recorded in RunRecord::end_limit, with a sentence in its
/// message, and the plausibility warnings in RunRecord::warnings (joined into the
/// message too); the run stays "ok".

#include <functional>
#include <string>
#include <vector>

#include "controllers/nsc_design.hpp"
#include "output/run_record.hpp"
#include "output/segment_metrics.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/design_memo.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

struct RunOptions {
  bool keep_traces = true;  ///< false: online metrics only, no trace memory
  /// m, > 0: the run fails ("unstable") as soon as |y| exceeds it; 0: no bound.
  double position_limit = 0;
  /// Called after each run with (index, total, record) — for progress output. run_all
  /// calls it in run order, one call at a time, whatever the thread count.
  std::function<void(std::size_t, std::size_t, const output::RunRecord&)> progress;
  /// run_all: the runs on this many threads (0: every core); the records do not depend
  /// on it. 1 (the default) runs them one after another on the calling thread.
  unsigned threads = 1;
};

/// The NSC/LQ design of controller `c` for case `k` (throws DesignError), memoised per
/// exact inputs (scenarios/design_memo.hpp).
nsc::Design design_for(const Scenario& s, const ControllerSpec& c, const CaseSpec& k);

/// The design model of an nsc/lq controller.
nsc::DesignModel design_model_of(const NscSpec& spec);

/// The design model a controller uses: fitted to the plant (design_model.fit: plant,
/// block_factories.hpp) or the one written in the scenario.
nsc::DesignModel design_model_for(const Scenario& s, const ControllerSpec& c);

/// Warnings about numbers that are legal but most likely a mistake, for controller c
/// on case k: a step not larger than the settling band; on a stage_chain a u_bar of
/// more than ten times the stage's reachable travel (d · max|v|, times the flexure's
/// DC gain), on other plants a u_bar above 1 cm (a unit slip, such as a bare 12.5).
/// run_one stores them with the run; `pztsim validate` prints them.
std::vector<std::string> plausibility_warnings(const Scenario& s, const ControllerSpec& c, const CaseSpec& k);

/// One run of controller c on case k, the controller designed on s itself.
output::RunRecord run_one(const Scenario& s, const ControllerSpec& c, const CaseSpec& k,
                          const RunOptions& options = {});
/// One run of a controller as designed (block_factories.hpp: design_controller, e.g.
/// on the nominal scenario) against the plant of `plant` (e.g. a perturbed one). The
/// plausibility warnings are those of `plant`.
output::RunRecord run_one(const Scenario& plant, const DesignedController& d, const CaseSpec& k,
                          const RunOptions& options = {});

/// Every controller × case, controllers outer, cases inner (scenario order).
std::vector<output::RunRecord> run_all(const Scenario& s, const RunOptions& options = {});

/// The segments of a case beyond a step (output/segment_metrics.hpp): its stairs,
/// its traces and retraces (windows without the turnaround fraction at each end), or
/// the measured cycles of its sine; empty for a step case.
std::vector<output::SegmentPlan> segment_plan(const CaseSpec& k);

/// Group name of a run: "<controller>__<case>".
std::string run_id(const ControllerSpec& c, const CaseSpec& k);

}  // namespace pztsim::scenario
