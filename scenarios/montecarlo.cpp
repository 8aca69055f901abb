#include "scenarios/montecarlo.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "core/error.hpp"
#include "core/interrupt.hpp"
#include "core/statistics.hpp"
#include "scenarios/params.hpp"
#include "scenarios/preflight.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario {

namespace {

/// An OpenBLAS behind LAPACK would start threads of its own in every design: one
/// thread each, as the workers are the parallelism. (Debian's reference BLAS has no
/// such function: nothing to do.)
void pin_blas_to_one_thread() {
  using SetThreads = void (*)(int);
  if (void* f = ::dlsym(RTLD_DEFAULT, "openblas_set_num_threads")) reinterpret_cast<SetThreads>(f)(1);
}

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

/// The controller a path belongs to ("controllers[2].kp" → 2), or -1.
long controller_of(const std::string& path) {
  const std::string p = "controllers[";
  if (!starts_with(path, p)) return -1;
  const auto end = path.find(']', p.size());
  return end == std::string::npos ? -1 : std::stol(path.substr(p.size(), end - p.size()));
}

bool inner_loop_path(const std::string& path) { return starts_with(path, "plant.inner_loop."); }

/// A key of a controller or of the stage chain's inner loop: set on the basis of a
/// per-sample redesign too.
bool is_controller_side(const std::string& path) { return controller_of(path) >= 0 || inner_loop_path(path); }

/// The run's metrics; for a stair (segment ≥ 1, `seg` its metrics or null when the run
/// failed before it), the stair's settling, overshoot, IAE and tracking error in place
/// of the run's.
void fill_metrics(output::StudyRow& row, const output::Metrics& m, std::uint32_t segment,
                  const output::SegmentMetrics* seg) {
  row.settled = m.settled;
  row.settling_time_s = m.settling_time_s;
  row.overshoot = m.overshoot;
  row.iae = m.iae;
  row.peak_abs_u = m.peak_abs_u;
  row.saturated_time_s = m.saturated_time_s;
  row.switches = static_cast<std::int32_t>(m.switches);
  if (segment == 0) return;
  row.settled = seg != nullptr && seg->settled;
  row.settling_time_s = seg != nullptr ? seg->settling_time_s : output::NaN;
  row.overshoot = seg != nullptr ? seg->overshoot : output::NaN;
  row.iae = seg != nullptr ? seg->iae : output::NaN;
  row.rms_error = seg != nullptr ? seg->rms_error : output::NaN;
  row.peak_error = seg != nullptr ? seg->peak_error : output::NaN;
  row.gain = seg != nullptr ? seg->gain : output::NaN;
  row.phase_deg = seg != nullptr ? seg->phase_deg : output::NaN;
}

double metric_value(const output::StudyRow& row, const std::string& metric) {
  if (metric == "settling_time_s") return row.settling_time_s;
  if (metric == "overshoot") return row.overshoot;
  if (metric == "iae") return row.iae;
  if (metric == "peak_abs_u") return row.peak_abs_u;
  if (metric == "saturated_time_s") return row.saturated_time_s;
  if (metric == "rms_error") return row.rms_error;
  if (metric == "peak_error") return row.peak_error;
  if (metric == "gain") return row.gain;
  if (metric == "phase_deg") return row.phase_deg;
  return static_cast<double>(row.switches);
}

}  // namespace

/// What a worker thread owns: its copy of the scenario with the parameters bound on
/// it, and (for redesigns) a copy of the nominal scenario with the controller-side
/// parameters bound on it.
struct Study::Worker {
  Scenario plant;
  std::vector<std::vector<ParameterBinding>> bindings;  ///< per parameter: its path, then its tied keys
  Scenario basis;
  std::vector<std::vector<ParameterBinding>> basis_bindings;  ///< per parameter: its controller-side keys
  std::vector<double> values;

  Worker(const Scenario& nominal, const StudyPlan& plan, const std::vector<bool>& controller_side)
      : plant(nominal), basis(nominal), values(plan.parameters.size()) {
    plant.seed = plan.seed;
    for (std::size_t j = 0; j < plan.parameters.size(); ++j) {
      auto& mine = bindings.emplace_back();
      auto& theirs = basis_bindings.emplace_back();
      for (const std::string* key = &plan.parameters[j].path; key != nullptr;) {
        mine.push_back(bind_parameter(plant, *key));
        if (controller_side[j] && is_controller_side(*key)) theirs.push_back(bind_parameter(basis, *key));
        const std::size_t k = mine.size() - 1;
        key = k < plan.parameters[j].also.size() ? &plan.parameters[j].also[k] : nullptr;
      }
    }
  }
};

Study::Study(const Scenario& s, StudyPlan plan) : nominal_(s), plan_(std::move(plan)) {
  pin_blas_to_one_thread();
  const std::size_t nc = nominal_.controllers.size(), nk = nominal_.cases.size();
  redesign_.assign(nc, plan_.per_sample_design);
  for (const auto& p : plan_.parameters) {
    bool side = false;
    std::vector<const std::string*> keys = {&p.path};
    for (const auto& q : p.also) keys.push_back(&q);
    for (const std::string* key : keys) {
      const long c = controller_of(*key);
      const bool inner = inner_loop_path(*key);
      side = side || c >= 0 || inner;
      if (inner) std::fill(redesign_.begin(), redesign_.end(), true);
      if (c >= 0 && static_cast<std::size_t>(c) < nc) redesign_[static_cast<std::size_t>(c)] = true;
    }
    controller_side_.push_back(side);
  }
  for (const CaseSpec& k : nominal_.cases) {
    const auto first = static_cast<std::uint32_t>(cell_cases_.size());
    if (k.type == "step") {
      cell_cases_.push_back(k.name);
      cell_segments_.push_back(0);
      cell_kinds_.emplace_back("step");
      cell_durations_.push_back(0);
    } else {
      // A stair, a trace or retrace of a triangle, a sine.
      const std::vector<output::SegmentPlan> segs = segment_plan(k);
      for (std::size_t j = 0; j < segs.size(); ++j) {
        cell_cases_.push_back(k.name);
        cell_segments_.push_back(static_cast<std::uint32_t>(j + 1));
        cell_kinds_.push_back(segs[j].kind);
        // Where a stair that did not settle is censored; a tracking cell has no settling.
        cell_durations_.push_back(segs[j].kind == "stair" ? segs[j].t_end - segs[j].t_start : 0.0);
      }
    }
    cells_of_case_.emplace_back(first, static_cast<std::uint32_t>(cell_cases_.size()) - first);
  }
  designed_.assign(nc, std::vector<std::optional<DesignedController>>(nk));
  for (std::size_t ci = 0; ci < nc; ++ci)
    if (!redesign_[ci])
      for (std::size_t ki = 0; ki < nk; ++ki)
        designed_[ci][ki] = design_controller(nominal_, nominal_.controllers[ci], nominal_.cases[ki]);
}

output::StudyLayout Study::layout() const {
  output::StudyLayout l;
  for (const auto& p : plan_.parameters) {
    l.parameter_columns.push_back(p.column);
    l.parameter_paths.push_back(p.path);
    l.parameter_units.emplace_back(si_symbol(p.unit));
    std::string t;
    if (p.distribution) {
      t = p.distribution->describe();
    } else {
      t = "levels [";
      for (std::size_t k = 0; k < p.levels.size(); ++k) t += (k ? ", " : "") + format_number(p.levels[k]);
      t += "]";
    }
    for (std::size_t k = 0; k < p.also.size(); ++k) t += (k ? ", " : "; also sets ") + p.also[k];
    l.parameter_distributions.push_back(t);
  }
  for (const auto& c : nominal_.controllers) l.controllers.push_back(c.name);
  l.cases = cell_cases_;
  l.segments = cell_segments_;
  l.segment_kinds = cell_kinds_;
  l.segment_durations_s = cell_durations_;
  for (const auto& sp : plan_.specs) {
    l.spec_names.push_back(sp.name);
    l.spec_texts.push_back(sp.metric + (sp.at_most ? " <= " : " >= ") + format_number(sp.bound) + " " +
                           std::string(metric_unit(sp.metric)));
  }
  return l;
}

void Study::evaluate(Worker& w, std::uint64_t i, std::vector<output::StudyRow>& rows, bool keep_traces,
                     std::vector<output::RunRecord>* records) const {
  plan_.draw(i, w.values);
  std::optional<std::string> invalid;
  for (std::size_t j = 0; j < w.bindings.size(); ++j) {
    for (auto& b : w.bindings[j]) {
      *b.value = w.values[j];
      if (!invalid) invalid = b.violation(w.values[j]);
    }
    for (auto& b : w.basis_bindings[j]) *b.value = w.values[j];
  }
  if (!invalid) invalid = first_violation(w.plant);
  w.plant.noise_sample = i;
  RunOptions ro;
  ro.keep_traces = keep_traces;
  ro.position_limit = plan_.position_limit;
  rows.clear();
  for (std::size_t ci = 0; ci < nominal_.controllers.size(); ++ci)
    for (std::size_t ki = 0; ki < nominal_.cases.size(); ++ki) {
      const auto [first_cell, n_cells] = cells_of_case_[ki];
      output::StudyRow row;
      row.sample = i;
      row.controller = static_cast<std::uint32_t>(ci);
      row.parameters = w.values;
      row.specs.assign(plan_.specs.size(), 0);
      if (invalid) {
        row.status = output::StudyStatus::invalid_parameters;
        row.reason = "the draw breaks a rule: " + *invalid;
        for (std::uint32_t c = 0; c < n_cells; ++c) {
          row.run_case = first_cell + c;
          rows.push_back(row);
        }
        continue;
      }
      const CaseSpec& k = w.plant.cases[ki];
      output::RunRecord rec;
      if (designed_[ci][ki]) {
        rec = run_one(w.plant, *designed_[ci][ki], k, ro);
      } else {
        const Scenario& basis = plan_.per_sample_design ? w.plant : w.basis;
        try {
          rec = run_one(w.plant, design_controller(basis, basis.controllers[ci], basis.cases[ki]), k, ro);
        } catch (const Interrupted&) {
          throw;
        } catch (const std::exception& e) {
          rec.status = "failed";
          rec.failure = failure_reason_name(FailureReason::internal);
          rec.message = std::string("the design fails on this sample: ") + e.what();
        }
      }
      if (rec.status == "ok") {
        row.status = output::StudyStatus::ok;
      } else {
        row.status = rec.failure == "unstable" ? output::StudyStatus::unstable : output::StudyStatus::failed;
        row.reason = rec.message;
      }
      for (std::uint32_t c = 0; c < n_cells; ++c) {
        const std::uint32_t segment = cell_segments_[first_cell + c];
        row.run_case = first_cell + c;
        fill_metrics(row, rec.metrics, segment,
                     segment > 0 && segment <= rec.segments.size() ? &rec.segments[segment - 1] : nullptr);
        std::fill(row.specs.begin(), row.specs.end(), 0);
        // A step or stair passes a spec only once settled; a trace, retrace or sine
        // is judged on its metric alone.
        const std::string& kind = cell_kinds_[first_cell + c];
        const bool tracking = kind == "trace" || kind == "retrace" || kind == "sine";
        if (row.status == output::StudyStatus::ok && (row.settled || tracking))
          for (std::size_t sj = 0; sj < plan_.specs.size(); ++sj)
            row.specs[sj] = plan_.specs[sj].passes(metric_value(row, plan_.specs[sj].metric)) ? 1 : 0;
        rows.push_back(row);
      }
      if (records) records->push_back(std::move(rec));
    }
}

std::vector<output::StudyRow> Study::sample_rows(std::uint64_t i) const {
  Worker w(nominal_, plan_, controller_side_);
  std::vector<output::StudyRow> rows;
  evaluate(w, i, rows, false, nullptr);
  return rows;
}

Study::Sampler::Sampler(const Study& study)
    : study_(study), worker_(std::make_unique<Worker>(study.nominal_, study.plan_, study.controller_side_)) {}

Study::Sampler::~Sampler() = default;

void Study::Sampler::rows(std::uint64_t i, std::vector<output::StudyRow>& out) {
  study_.evaluate(*worker_, i, out, false, nullptr);
}

Study::Replay Study::replay(std::uint64_t i) const {
  if (i >= plan_.samples)
    throw ConfigIssue("montecarlo.samples", "--replay " + std::to_string(i) + ": the study has samples 0 ... " +
                                                std::to_string(plan_.samples - 1));
  Worker w(nominal_, plan_, controller_side_);
  std::vector<output::StudyRow> rows;
  Replay r;
  evaluate(w, i, rows, true, &r.runs);
  if (!rows.empty() && rows.front().status == output::StudyStatus::invalid_parameters)
    throw ConfigIssue("montecarlo.parameters", "sample " + std::to_string(i) + ": " + rows.front().reason);
  r.scenario = w.plant;
  return r;
}

StudyOutcome Study::run(const StudyRunOptions& o) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const std::uint64_t n = plan_.samples;
  const unsigned threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  const std::uint64_t window = o.window > 0 ? o.window : 64ull * threads;

  // Shared state, guarded by m: the next sample to start, the next to hand over, and
  // the rows of the samples finished but not handed over (a ring of `window` slots).
  std::mutex m;
  std::condition_variable cv_done, cv_space;
  std::uint64_t next = o.first, handed = o.first;
  std::vector<std::vector<output::StudyRow>> slot(window);
  std::vector<char> ready(window, 0);
  bool stop = false;
  unsigned running = threads;
  std::exception_ptr error;

  const auto work = [&] {
    try {
      Worker w(nominal_, plan_, controller_side_);
      std::vector<output::StudyRow> rows;
      for (;;) {
        std::uint64_t i = 0;
        {
          std::unique_lock lock(m);
          cv_space.wait(lock, [&] { return stop || next >= n || next < handed + window; });
          if (stop || next >= n || interrupt_signal() != 0) break;
          i = next++;
        }
        evaluate(w, i, rows, false, nullptr);
        {
          std::lock_guard lock(m);
          slot[i % window].swap(rows);
          ready[i % window] = 1;
        }
        cv_done.notify_one();
      }
    } catch (const Interrupted&) {
      // The sample in flight is dropped: the handed-over samples stay a prefix.
    } catch (...) {
      std::lock_guard lock(m);
      if (!error) error = std::current_exception();
      stop = true;
    }
    {
      std::lock_guard lock(m);
      --running;
    }
    cv_done.notify_one();
    cv_space.notify_all();
  };

  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(work);

  StudyProgress progress;
  progress.total = n;
  progress.first = o.first;
  std::vector<output::StudyRow> rows;
  std::exception_ptr sink_error;
  bool stopped_early = false;
  for (;;) {
    {
      std::unique_lock lock(m);
      cv_done.wait(lock, [&] { return ready[handed % window] || running == 0 || handed >= n; });
      if (handed >= n || !ready[handed % window]) break;  // done, or every worker has stopped
      rows.swap(slot[handed % window]);
      ready[handed % window] = 0;
      ++handed;
    }
    cv_space.notify_all();
    for (const auto& r : rows) progress.failed_rows += r.status != output::StudyStatus::ok;
    try {
      if (o.sink) o.sink(handed - 1, rows);
      progress.done = handed;
      progress.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
      if (o.progress) o.progress(progress);
      if (o.stop_after && o.stop_after(handed)) {
        stopped_early = handed < n;
        std::lock_guard lock(m);
        stop = true;
      }
    } catch (...) {
      sink_error = std::current_exception();
      std::lock_guard lock(m);
      stop = true;
    }
    if (sink_error || stopped_early) {
      cv_space.notify_all();
      break;
    }
  }
  for (auto& t : pool) t.join();
  if (sink_error) std::rethrow_exception(sink_error);
  if (error) std::rethrow_exception(error);
  StudyOutcome out;
  out.samples_done = handed - o.first;
  out.stopped_early = stopped_early;
  out.complete = handed >= n || stopped_early;
  out.signal = out.complete ? 0 : interrupt_signal();
  out.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

StopRule::StopRule(const StudyPlan& plan, std::size_t controllers, std::size_t cases)
    : width_(plan.stop_width),
      specs_(plan.specs.size()),
      cases_(cases),
      runs_(controllers * cases, 0),
      passed_(controllers * cases * plan.specs.size(), 0) {}

void StopRule::add(std::span<const output::StudyRow> rows) {
  for (const auto& r : rows) {
    const std::size_t at = r.controller * cases_ + r.run_case;
    ++runs_[at];
    for (std::size_t j = 0; j < specs_ && j < r.specs.size(); ++j) passed_[at * specs_ + j] += r.specs[j];
    if (samples_ == 0 || r.sample != last_sample_) {
      ++samples_;
      last_sample_ = r.sample;
    }
  }
}

bool StopRule::is_checkpoint(std::uint64_t samples) { return samples >= 1024 && (samples & (samples - 1)) == 0; }

double StopRule::widest() const {
  double w = 0;
  for (std::size_t at = 0; at < runs_.size(); ++at)
    for (std::size_t j = 0; j < specs_; ++j) {
      if (runs_[at] == 0) return 1;
      // The failure probability's interval is the pass probability's, mirrored.
      const Interval iv =
          wilson_interval(static_cast<std::int64_t>(passed_[at * specs_ + j]), static_cast<std::int64_t>(runs_[at]));
      w = std::max(w, iv.upper - iv.lower);
    }
  return w;
}

bool StopRule::met(std::uint64_t samples) const {
  return width_ > 0 && specs_ > 0 && is_checkpoint(samples) && samples == samples_ && widest() < width_;
}

}  // namespace pztsim::scenario
