#pragma once
/// \file
/// The Monte Carlo engine: runs a compiled study (study.hpp) on a pool of threads and
/// hands its rows, in sample order, to the caller.
///
/// One sample i is one draw of the perturbed parameters (StudyPlan::draw), run with
/// every controller on every case of the scenario; it gives one row per controller ×
/// cell (output::StudyRow), in scenario order. A cell is a step case (segment 0: the
/// run's metrics), or one segment j = 1, 2, … of a case beyond a step: a stair of a
/// staircase, a trace or retrace of a triangle, a sine (the segment's metrics,
/// output/segment_metrics.hpp; the run's peak |u|, time on the limits and switches),
/// so one run of a staircase gives one row per stair, with the run's status. A step
/// or stair passes a spec once settled and within its bound; a trace, retrace or
/// sine when its metric is within the bound. A sample is a pure function of i:
///   - its parameter values come from the design of experiments, keyed by (seed, i);
///   - its sensor noise is keyed by (seed, i, block): the scenario's seed is replaced
///     by the study's, and Scenario::noise_sample = i; every controller and case of the
///     sample sees the same plant and the same noise (common random numbers), so the
///     paired differences between controllers measure the controllers, not the draw;
///   - each run builds a fresh diagram and a fresh integrator, so nothing carries from
///     one sample to the next (an integrator reused across samples would start from
///     the step size of whatever sample its thread ran before).
/// So the rows of sample i are the same on any thread, in any order, at any thread
/// count: the engine reorders them into sample order before the caller sees them.
///
/// Design (montecarlo.design). nominal: every controller is designed once per case on
/// the nominal scenario (block_factories.hpp: design_controller) and faces each
/// sample's perturbed plant with that design; when a perturbed path is a controller
/// key (controllers[i].*) or one of the stage chain's inner loop (plant.inner_loop.*),
/// the controller is redesigned per sample on the nominal plant with the sample's
/// controller keys. per_sample: designed on each sample's perturbed scenario.
///
/// Failures stay in their rows: a draw that breaks a key's rule or a cross-field rule
/// gives status invalid_parameters with the rule (no run); a run that fails (a solver
/// error, a NaN, too many steps or events) gives status failed with the message; a
/// run whose |y| exceeds montecarlo.position_limit gives status unstable. The study
/// goes on. A run that did not settle, or failed, fails every spec.
///
/// Threads. Each worker owns a copy of the scenario (with the parameter bindings
/// compiled once on it, params.hpp) and builds its own diagrams; the designs are
/// shared read-only. The caller's thread receives the rows and writes them (HDF5 is
/// written by one thread only). At most `window` samples are in flight beyond the
/// last one handed over, so memory does not grow with N. The LAPACK and BLAS behind
/// the designs are Debian's reference ones (single-threaded); an OpenBLAS found at run
/// time is set to one thread.
///
/// Interrupts. Once SIGINT or SIGTERM has arrived (core/interrupt.hpp), no sample is
/// started; the samples handed over are a prefix 0 … K−1 of the study, and run()
/// returns with complete = false and the signal.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "output/run_record.hpp"
#include "output/study_writer.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/scenario.hpp"
#include "scenarios/study.hpp"

namespace pztsim::scenario {

struct StudyProgress {
  std::uint64_t done = 0, total = 0;  ///< samples handed over (those before `first` included), planned
  std::uint64_t first = 0;            ///< the sample the run started from (StudyRunOptions::first)
  std::uint64_t failed_rows = 0;      ///< rows whose status is not ok, so far
  double elapsed_s = 0;
};

/// The early stop of montecarlo.stop.width. Fed every row in sample order (recovered
/// by a resume or run), it is met at a checkpoint K — 1024, 2048, 4096, … samples, the
/// powers of 2 from 1024, where Sobol points are balanced — when, for every controller
/// × case × spec, the 95 % Wilson interval of the failure probability over samples
/// 0 … K−1 is narrower than the width. The rule sees only rows, in sample order, so
/// where a study stops does not depend on timing or on the thread count.
class StopRule {
 public:
  /// `cells`: the cells of the table (output::StudyLayout::cases), one per step case
  /// and one per stair of a staircase.
  StopRule(const StudyPlan& plan, std::size_t controllers, std::size_t cells);
  /// Counts the rows (those of whole samples, in sample order).
  void add(std::span<const output::StudyRow> rows);
  /// True for 1024, 2048, 4096, …
  static bool is_checkpoint(std::uint64_t samples);
  /// True when `samples` is a checkpoint, the rows counted are those of samples
  /// 0 … samples − 1, the width is set, and every interval is narrower than it.
  bool met(std::uint64_t samples) const;
  /// The widest of the intervals now (0 before any row).
  double widest() const;

 private:
  double width_;
  std::size_t specs_, cases_;
  std::vector<std::uint64_t> runs_;    ///< per controller × case
  std::vector<std::uint64_t> passed_;  ///< per controller × case × spec
  std::uint64_t samples_ = 0, last_sample_ = 0;
};

struct StudyRunOptions {
  unsigned threads = 0;      ///< 0: all cores
  std::uint64_t first = 0;   ///< the first sample to run (a resume)
  std::uint64_t window = 0;  ///< samples in flight at most; 0: 64 per thread
  /// Receives the rows of each sample, in sample order, on the caller's thread.
  std::function<void(std::uint64_t sample, std::span<const output::StudyRow> rows)> sink;
  /// Called on the caller's thread after each sample handed over.
  std::function<void(const StudyProgress&)> progress;
  /// Called on the caller's thread after the sink, with the number of samples handed
  /// over (0 … K−1); true ends the study there (StopRule::met): no sample past K is
  /// handed over, and the outcome is complete, stopped early.
  std::function<bool(std::uint64_t samples)> stop_after;
};

struct StudyOutcome {
  std::uint64_t samples_done = 0;  ///< the samples handed over: first … first + samples_done − 1
  bool complete = false;           ///< every sample of the plan was run, or the study stopped early
  bool stopped_early = false;      ///< stop_after ended it before N
  int signal = 0;                  ///< the interrupt that stopped it, or 0
  double elapsed_s = 0;
};

class Study {
  struct Worker;  ///< what one thread owns (montecarlo.cpp)

 public:
  /// Designs the controllers (design: nominal) on the nominal scenario `s`. Throws
  /// ConfigIssue as compile_study and design_controller do.
  Study(const Scenario& s, StudyPlan plan);

  const StudyPlan& plan() const { return plan_; }
  const Scenario& nominal() const { return nominal_; }
  /// The table's layout: parameter columns, controllers, cases, specs.
  output::StudyLayout layout() const;

  /// Runs samples first … N−1.
  StudyOutcome run(const StudyRunOptions& options) const;

  /// The rows of sample i alone, as run() gives them.
  std::vector<output::StudyRow> sample_rows(std::uint64_t i) const;

  /// Runs samples one at a time on the caller's thread with one worker's state (the
  /// scenario copy and its bindings, made once): for a caller that schedules the
  /// samples itself, as an MPI rank does. rows(i) equals sample_rows(i). Throws
  /// Interrupted once SIGINT or SIGTERM has arrived.
  class Sampler {
   public:
    explicit Sampler(const Study& study);
    ~Sampler();
    Sampler(const Sampler&) = delete;
    Sampler& operator=(const Sampler&) = delete;
    void rows(std::uint64_t i, std::vector<output::StudyRow>& out);

   private:
    const Study& study_;
    std::unique_ptr<Worker> worker_;
  };

  /// Sample i replayed with full traces: the perturbed scenario, and one RunRecord per
  /// controller × case (the records of `pztsim run`). A sample whose draw is invalid
  /// throws ConfigIssue with the rule it breaks.
  struct Replay {
    Scenario scenario;
    std::vector<output::RunRecord> runs;
  };
  Replay replay(std::uint64_t i) const;

 private:
  void evaluate(Worker& w, std::uint64_t i, std::vector<output::StudyRow>& rows, bool keep_traces,
                std::vector<output::RunRecord>* records) const;

  Scenario nominal_;
  StudyPlan plan_;
  /// Per controller × case, designed on the nominal scenario (empty where the
  /// controller is redesigned per sample).
  std::vector<std::vector<std::optional<DesignedController>>> designed_;
  std::vector<bool> redesign_;         ///< per controller
  std::vector<bool> controller_side_;  ///< per parameter: a key of a controller or of the inner loop
  /// The cells (output::StudyLayout::cases): per case, its first cell and its count.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> cells_of_case_;
  std::vector<std::string> cell_cases_, cell_kinds_;
  std::vector<std::uint32_t> cell_segments_;
  std::vector<double> cell_durations_;  ///< s: a stair's span, 0 for a step case
};

}  // namespace pztsim::scenario
