// pztsim montecarlo: a robustness study (scenarios/montecarlo.hpp) streamed to HDF5
// (output/study_writer.hpp), with a summary per controller and case.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.hpp"
#include "cli/file_info.hpp"
#include "cli/mpi_study.hpp"
#include "cli/output_path.hpp"
#include "core/interrupt.hpp"
#include "core/statistics.hpp"
#include "output/comparison.hpp"
#include "output/hdf5_writer.hpp"
#include "output/result_kind.hpp"
#include "output/study_journal.hpp"
#include "output/study_report.hpp"
#include "pztsim/version.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/montecarlo.hpp"
#include "scenarios/preflight.hpp"
#include "scenarios/study.hpp"

namespace fs = std::filesystem;

namespace pztsim::cli {
namespace {

std::string ms(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g ms", s * 1e3);
  return b;
}

std::string duration_text(double s) {
  char b[32];
  if (s < 120)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else
    std::snprintf(b, sizeof b, "%.0f min", s / 60);
  return b;
}

/// On a terminal: one line redrawn in place; otherwise a line at every 10 %.
class ProgressReport {
 public:
  explicit ProgressReport(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}

  void operator()(const scenario::StudyProgress& p) {
    if (quiet_ || p.total == 0) return;
    const double frac = static_cast<double>(p.done) / static_cast<double>(p.total);
    const double rate = p.elapsed_s > 0 ? static_cast<double>(p.done - p.first) / p.elapsed_s : 0;
    const double eta = rate > 0 ? static_cast<double>(p.total - p.done) / rate : 0;
    char line[200];
    if (tty_) {
      if (p.done != p.total && p.elapsed_s - last_draw_ < 0.2) return;
      last_draw_ = p.elapsed_s;
      const int width = 30, filled = static_cast<int>(frac * width);
      std::snprintf(line, sizeof line, "\r  [%-*s] %5.1f %%  %llu/%llu samples  %.0f/s  ETA %s  failed rows %llu  ",
                    width, std::string(static_cast<std::size_t>(filled), '#').c_str(), 100 * frac,
                    static_cast<unsigned long long>(p.done), static_cast<unsigned long long>(p.total), rate,
                    duration_text(eta).c_str(), static_cast<unsigned long long>(p.failed_rows));
      std::cerr << line << (p.done == p.total ? "\n" : "") << std::flush;
      return;
    }
    const int decile = static_cast<int>(frac * 10);
    if (decile <= last_decile_) return;
    last_decile_ = decile;
    std::snprintf(line, sizeof line, "  %3d %%  %llu/%llu samples  %.0f/s  ETA %s  failed rows %llu\n", decile * 10,
                  static_cast<unsigned long long>(p.done), static_cast<unsigned long long>(p.total), rate,
                  duration_text(eta).c_str(), static_cast<unsigned long long>(p.failed_rows));
    std::cerr << line;
  }

 private:
  bool quiet_, tty_;
  double last_draw_ = -1;
  int last_decile_ = -1;
};

void print_summary(const scenario::Scenario& s, const scenario::StudyPlan& plan, const output::StudyLayout& layout,
                   const std::vector<output::GroupTally>& tallies, std::uint64_t samples) {
  const std::size_t nk = layout.cases.size();
  std::cout << "study '" << s.name << "': " << samples << " samples x " << s.controllers.size() << " controllers x "
            << s.cases.size() << " cases";
  if (nk != s.cases.size())
    std::cout << " (" << nk
              << " rows per controller: a staircase has one per stair, a triangle per trace and retrace, #j)";
  std::cout << ", method " << s.montecarlo.method << ", seed " << plan.seed << "\n";
  std::cout << "settling time: p50 and p95 (Hyndman-Fan type 7; a run that did not settle counts as settling after "
               "the end of the run, shown as > "
            << ms(s.duration);
  bool any_stair = false;
  for (std::size_t k = 0; k < nk; ++k) any_stair = any_stair || layout.kind(k) == "stair";
  if (any_stair) std::cout << ", or a stair after the end of the stair, from the stair's start";
  std::cout << ")";
  bool any_tracking = false;
  for (std::size_t k = 0; k < nk; ++k) any_tracking = any_tracking || layout.tracking(k);
  if (any_tracking) std::cout << "; a scan line or a sine: the p50 and p95 of its rms tracking error";
  std::cout << "\n";
  char line[400];
  std::snprintf(line, sizeof line, "%-12s %-14s %8s %8s %12s %12s", "controller", "case", "runs", "failed", "p50",
                "p95");
  std::string head = line;
  for (const auto& sp : plan.specs) head += "  " + sp.name + " pass [95 % Wilson]";
  std::cout << head << "\n";
  for (std::size_t ci = 0; ci < s.controllers.size(); ++ci)
    for (std::size_t ki = 0; ki < nk; ++ki) {
      const output::GroupSummary g = output::summarize(tallies[ci * nk + ki]);
      const unsigned long long failed_runs = g.failed + g.invalid + g.unstable;
      const auto pct = [&](std::size_t j) -> std::string {
        if (g.tracking) {
          // A trace, retrace or sine: its rms tracking error, in nm.
          const double v = j == 1 ? g.rms_p50 : g.rms_p95;
          if (!std::isfinite(v)) return "-";
          char b[48];
          std::snprintf(b, sizeof b, "rms %.4g nm", v * 1e9);
          return b;
        }
        if (g.percentiles.empty()) return "-";
        const PercentileEstimate& e = g.percentiles[j].estimate;
        return e.censored ? "> " + ms(e.value) : ms(e.value);
      };
      std::snprintf(line, sizeof line, "%-12s %-14s %8llu %8llu %12s %12s", s.controllers[ci].name.c_str(),
                    layout.cell_label(ki).c_str(), static_cast<unsigned long long>(g.runs), failed_runs, pct(1).c_str(),
                    pct(2).c_str());
      std::string row = line;
      for (std::size_t j = 0; j < plan.specs.size(); ++j) {
        char cell[96];
        if (g.runs == 0) {
          std::snprintf(cell, sizeof cell, "  %s", "-");
        } else {
          const Interval& w = g.specs[j].wilson;
          std::snprintf(cell, sizeof cell, "  %6.2f %% [%.2f, %.2f]",
                        100.0 * static_cast<double>(g.specs[j].passed) / static_cast<double>(g.runs), 100 * w.lower,
                        100 * w.upper);
        }
        row += cell;
      }
      std::cout << row << "\n";
      if (g.invalid + g.unstable > 0)
        std::cout << "    of the failed: " << g.invalid << " invalid_parameters, " << g.unstable << " unstable, "
                  << g.failed << " failed\n";
    }
  if (s.bound)
    std::cout << "comparison.bound: the time-optimal bound at the nominal point is in pztsim report (the study "
                 "runs no bound per sample)\n";
}

/// Which samples' traces a study keeps (montecarlo.traces): the first K, and the K
/// worst per controller by settling time (over its cases; a run that failed or did
/// not settle is worse than any that settled; ties go to the lower sample index).
/// Fed the rows in sample order, recovered or run.
class TraceSelection {
 public:
  TraceSelection(long first, long worst, std::size_t controllers)
      : first_(static_cast<std::uint64_t>(first)),
        keep_worst_(worst > 0),
        worst_(static_cast<std::size_t>(worst), controllers) {}
  bool any() const { return first_ > 0 || keep_worst_; }

  void add(std::span<const output::StudyRow> rows) { worst_.add(rows); }

  /// The samples to replay, sorted, among samples 0 … done − 1.
  std::vector<std::uint64_t> samples(std::uint64_t done) const {
    std::vector<std::uint64_t> v;
    for (std::uint64_t i = 0; i < std::min(first_, done); ++i) v.push_back(i);
    for (const auto& w : worst_.worst())
      for (const auto& [key, i] : w) v.push_back(i);
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
  }

 private:
  std::uint64_t first_;
  bool keep_worst_;
  output::WorstSamples worst_;
};

/// FILE_traces.h5 beside the study file FILE.h5.
fs::path traces_path(const fs::path& study_file) {
  fs::path p = study_file;
  p.replace_extension();
  p += "_traces.h5";
  return p;
}

/// Replays the selected samples and writes their runs as pztsim run does, each run
/// named after its sample (id sample<K>__<run>, case "<case> sample <K>"). A sample
/// whose draw is invalid has no runs and is named in the message.
void write_traces(const fs::path& file, const scenario::Scenario& s, const scenario::Study& study,
                  const std::vector<std::uint64_t>& samples, bool quiet) {
  std::vector<output::RunRecord> runs;
  std::vector<std::uint64_t> invalid;
  for (const std::uint64_t k : samples) {
    scenario::Study::Replay r;
    try {
      r = study.replay(k);
    } catch (const scenario::ConfigIssue&) {
      invalid.push_back(k);
      continue;
    }
    for (auto& run : r.runs) {
      run.id = "sample" + std::to_string(k) + "__" + run.id;
      run.case_name += " sample " + std::to_string(k);
      runs.push_back(std::move(run));
    }
  }
  const output::FileInfo info = file_info(s, s.source_file);
  output::write_hdf5(file, info, runs);
  if (!quiet) {
    std::cerr << "pztsim: wrote " << file.string() << ": the traces of " << samples.size() - invalid.size() << " sample"
              << (samples.size() - invalid.size() == 1 ? "" : "s") << " (";
    for (std::size_t j = 0; j < samples.size(); ++j) std::cerr << (j ? ", " : "") << samples[j];
    std::cerr << ")";
    if (!invalid.empty()) {
      std::cerr << "; none for the invalid draws of samples";
      for (const auto k : invalid) std::cerr << " " << k;
    }
    std::cerr << "\n";
  }
}

int replay(const Args& a, const scenario::Scenario& s, const scenario::Study& study, std::uint64_t k) {
  const scenario::Study::Replay r = study.replay(k);
  fs::path out = a.output;
  if (out.empty()) {
    out = s.output.file;
    out.replace_extension();
    out += "_sample" + std::to_string(k) + ".h5";
  }
  if (const std::string kind = output::result_file_kind(out); kind == "montecarlo" || kind == "bode") {
    std::cerr << out.string() << ": error: the file holds "
              << (kind == "montecarlo" ? "a study of pztsim montecarlo" : "a frequency response of pztsim bode")
              << "; --replay writes runs and does not overwrite it (give another -o)\n";
    return kExitUsage;
  }
  if (const std::string why = prepare_output_directory(out); !why.empty()) {
    std::cerr << out.string() << ": error: cannot write the output: " << why << "\n";
    return kExitUsage;
  }
  const output::FileInfo info = file_info(r.scenario, s.source_file);
  output::write_hdf5(out, info, r.runs);
  std::vector<std::string> cn, kn;
  for (const auto& c : s.controllers) cn.push_back(c.name);
  for (const auto& c : s.cases) kn.push_back(c.name);
  auto table = output::make_comparison(r.runs, cn, kn, s.baseline);
  table.scenario = s.name + " sample " + std::to_string(k);
  table.seed = study.plan().seed;
  std::cout << output::format_table(table);
  for (std::size_t j = 0; j < study.plan().parameters.size(); ++j) {
    const auto& p = study.plan().parameters[j];
    std::cout << "  " << p.path << " = " << scenario::format_number(scenario::get_parameter(r.scenario, p.path)) << " "
              << scenario::si_symbol(p.unit) << " (nominal " << scenario::format_number(p.nominal) << ")\n";
  }
  if (!a.quiet) std::cerr << "pztsim: wrote " << out.string() << " (sample " << k << ", traces as pztsim run)\n";
  bool failed = false;
  for (const auto& run : r.runs) failed |= run.status != "ok";
  return failed ? kExitRunFailed : kExitOk;
}

}  // namespace

int cmd_montecarlo(const Args& a) {
  const scenario::Scenario s = scenario::load_scenario(a.scenario, a.sets);
  if (!scenario::is_study(s)) {
    std::cerr << s.source_file << ": error: scenario '" << s.name
              << "' is no study: it has no montecarlo.parameters (docs/montecarlo.md; "
                 "scenarios/examples/paper_robustness.yaml is one)\n";
    return kExitUsage;
  }
  scenario::StudyOverrides ov;
  ov.samples = a.samples;
  ov.seed = a.seed;
  std::optional<scenario::StudyPlan> plan;
  try {
    plan = scenario::compile_study(s, ov);
  } catch (const scenario::ConfigIssue& e) {
    std::cerr << s.source_file << ": error: " << e.what() << "\n";
    return kExitUsage;
  }
  const scenario::Study study(s, *plan);
  // Under mpirun (cli/mpi_study.hpp): every rank has loaded and designed the same
  // study; rank 0 writes, the others run the chunks they are given and return.
  std::optional<MpiStudy> mpi;
  std::chrono::steady_clock::time_point after_init;
  if (started_by_mpi_launcher()) {
    if (a.replay) {
      std::cerr << s.source_file << ": error: --replay runs one sample: run it without mpirun\n";
      return kExitUsage;
    }
    mpi.emplace();
    after_init = std::chrono::steady_clock::now();
    if (mpi->rank() != 0) {
      mpi->run(study, {});
      return kExitOk;
    }
    if (a.threads > 1 && !a.quiet)
      std::cerr << "pztsim: note: --threads " << a.threads
                << " is not used under mpirun: each rank runs one sample at a time (start one rank per core)\n";
  }
  if (a.replay) return replay(a, s, study, *a.replay);

  const fs::path out = a.output.empty() ? fs::path(s.output.file) : fs::path(a.output);
  if (out.extension() != ".h5") {
    std::cerr << out.string() << ": error: the output file must end in .h5\n";
    return kExitUsage;
  }
  if (const std::string kind = output::result_file_kind(out); kind == "runs" || kind == "bode") {
    std::cerr << out.string() << ": error: the file holds "
              << (kind == "runs" ? "the runs of pztsim run" : "a frequency response of pztsim bode")
              << ", not a study; it is not overwritten (give another -o, or remove it)\n";
    return kExitUsage;
  }
  if (const std::string why = prepare_output_directory(out); !why.empty()) {
    std::cerr << out.string() << ": error: cannot write the output: " << why << "\n";
    return kExitUsage;
  }
  TraceSelection traces(plan->traces_first, plan->traces_worst, s.controllers.size());
  const fs::path tpath = traces_path(out);
  if (traces.any())
    if (const std::string kind = output::result_file_kind(tpath); kind == "montecarlo" || kind == "bode") {
      std::cerr << tpath.string() << ": error: the file holds "
                << (kind == "montecarlo" ? "a study of pztsim montecarlo" : "a frequency response of pztsim bode")
                << "; the traces of montecarlo.traces are not written over it (give another -o)\n";
      return kExitUsage;
    }
  const std::string identity = scenario::study_identity(s, *plan);
  output::StudyInfo info;
  info.file = file_info(s, s.source_file);
  info.seed = plan->seed;
  info.samples = plan->samples;
  info.method = s.montecarlo.method;
  info.design = s.montecarlo.design;
  info.identity = identity;
  info.duration_s = s.duration;
  info.set_options = a.sets;
  const output::StudyLayout layout = study.layout();
  output::StudyWriter writer(out, info, layout);

  const std::size_t nk = layout.cases.size();  // the cells: a step case, or a stair
  std::vector<output::GroupTally> tallies;
  for (std::size_t c = 0; c < s.controllers.size(); ++c)
    for (std::size_t k = 0; k < nk; ++k)
      tallies.emplace_back(plan->specs.size(), layout.censor_time(k, s.duration), layout.tracking(k));
  // Every row, recovered or run, goes to the file, the summary and the stop rule alike.
  scenario::StopRule stop_rule(*plan, s.controllers.size(), nk);
  const auto take = [&](std::span<const output::StudyRow> rows) {
    writer.append(rows);
    stop_rule.add(rows);
    traces.add(rows);
    for (const auto& r : rows) tallies[r.controller * nk + r.run_case].add(r);
  };

  // The journal (output/study_journal.hpp): the finished samples, durable, from which
  // --resume continues. A resume reads it, or, without one, the study file itself.
  const fs::path jpath = output::journal_path(out);
  std::optional<output::StudyJournal> journal;
  std::uint64_t first = 0;
  if (a.resume) {
    try {
      if (fs::exists(jpath)) {
        const output::JournalScan scan =
            output::read_journal(jpath, identity, [&](std::uint64_t i, std::span<const output::StudyRow> rows) {
              if (i < plan->samples) take(rows);
            });
        if (scan.samples > plan->samples) {
          std::cerr << jpath.string() << ": error: the journal holds " << scan.samples
                    << " samples, more than the study's " << plan->samples << "; resume with -n " << scan.samples
                    << " or more\n";
          return kExitUsage;
        }
        journal.emplace(jpath, scan);
        first = scan.samples;
        if (!a.quiet) {
          std::cerr << "pztsim: resuming from " << jpath.string() << ": samples 0 ... "
                    << (first == 0 ? std::string("(none)") : std::to_string(first - 1)) << " recovered";
          if (scan.dropped_bytes > 0)
            std::cerr << "; " << scan.dropped_bytes << " bytes after them dropped (" << scan.dropped_why << ")";
          std::cerr << "\n";
        }
      } else if (output::result_file_kind(out) == "montecarlo") {
        const output::StudyTable old = output::read_study(out);
        if (old.identity != identity) {
          std::cerr << out.string() << ": error: cannot resume: the file holds another study ("
                    << (old.identity.empty() ? std::string("it records no study_identity")
                                             : output::identity_difference(identity, old.identity, "the file"))
                    << ")\n";
          return kExitUsage;
        }
        if (old.samples_done > plan->samples) {
          std::cerr << out.string() << ": error: the file holds " << old.samples_done
                    << " samples, more than the study's " << plan->samples << "; resume with -n " << old.samples_done
                    << " or more\n";
          return kExitUsage;
        }
        journal.emplace(jpath, identity);
        std::size_t r0 = 0;
        for (std::uint64_t i = 0; i < old.samples_done; ++i) {
          std::size_t r1 = r0;
          while (r1 < old.rows.size() && old.rows[r1].sample == i) ++r1;
          const std::span<const output::StudyRow> rows(old.rows.data() + r0, r1 - r0);
          journal->append(i, rows);
          take(rows);
          r0 = r1;
        }
        journal->sync();
        first = old.samples_done;
        if (!a.quiet)
          std::cerr << "pztsim: resuming from " << out.string() << " (no journal): samples 0 ... "
                    << (first == 0 ? std::string("(none)") : std::to_string(first - 1)) << " recovered\n";
      } else {
        std::cerr << out.string() << ": error: nothing to resume: neither " << jpath.string() << " nor a study file "
                  << out.string() << " exists (run without --resume to start the study)\n";
        return kExitUsage;
      }
    } catch (const output::OutputError& e) {
      std::cerr << out.string() << ": error: cannot resume: " << e.what() << "\n";
      return kExitUsage;
    }
  } else {
    if (fs::exists(jpath) && !a.quiet)
      std::cerr << "pztsim: note: " << jpath.string()
                << " holds the journal of an unfinished study; it is replaced (--resume would have continued it)\n";
    journal.emplace(jpath, identity);
  }

  scenario::StudyRunOptions ro;
  ro.threads = a.threads;
  ro.first = first;
  ro.sink = [&](std::uint64_t i, std::span<const output::StudyRow> rows) {
    journal->append(i, rows);
    take(rows);
  };
  if (plan->stop_width > 0) {
    ro.stop_after = [&](std::uint64_t k) { return stop_rule.met(k); };
    if (plan->samples < 1024 && !a.quiet)
      std::cerr << "pztsim: note: montecarlo.stop.width = " << scenario::format_number(plan->stop_width)
                << " has no effect in a study of " << plan->samples
                << " samples: the rule is checked at 1024, 2048, 4096, ... samples\n";
  }
  ProgressReport report(a.quiet);
  ro.progress = [&](const scenario::StudyProgress& p) {
    report(p);
    if (a.progress) a.progress({.done = p.done, .total = p.total, .elapsed_s = p.elapsed_s, .unit = "samples"});
  };
  const unsigned threads = a.threads > 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  if (!a.quiet) {
    std::cerr << "pztsim: " << s.name << ": " << plan->samples << " samples";
    if (plan->saltelli)
      std::cerr << " (" << plan->base_samples << " base points x " << plan->parameters.size() + 2 << ")";
    std::cerr << " x " << s.controllers.size() << " controllers x " << s.cases.size() << " cases, method "
              << s.montecarlo.method << ", seed " << plan->seed << ", ";
    if (mpi) {
      char init[64];
      std::snprintf(init, sizeof init, "%.2g", mpi->init_seconds());
      std::cerr << mpi->size() << " MPI rank" << (mpi->size() == 1 ? "" : "s") << " (MPI_Init took " << init << " s)\n";
    } else {
      std::cerr << threads << " thread" << (threads == 1 ? "" : "s") << "\n";
    }
  }
  // A resume of a study that had met its stop rule runs nothing more.
  scenario::StudyOutcome res;
  if (plan->stop_width > 0 && stop_rule.met(first) && first < plan->samples) {
    res.complete = res.stopped_early = true;
  } else {
    res = mpi ? mpi->run(study, ro) : study.run(ro);
  }
  const std::uint64_t done = first + res.samples_done;
  journal->sync();
  writer.finish(done, res.complete, res.stopped_early);
  if (res.complete) journal->remove();
  if (mpi && !a.quiet) {
    char line[160];
    std::snprintf(line, sizeof line, "pztsim: %d MPI ranks: %.3f s from the end of MPI_Init to the file's close\n",
                  mpi->size(), std::chrono::duration<double>(std::chrono::steady_clock::now() - after_init).count());
    std::cerr << line;
  }
  print_summary(s, *plan, layout, tallies, done);
  if (traces.any()) {
    if (res.complete)
      write_traces(tpath, s, study, traces.samples(done), a.quiet);
    else if (!a.quiet)
      std::cerr << "pztsim: the traces of montecarlo.traces are written when the study completes (--resume it)\n";
  }
  if (!a.quiet) {
    char line[200];
    std::snprintf(line, sizeof line, "pztsim: wrote %s: %llu samples (%llu run now in %.3g s, %.0f samples/s)\n",
                  out.string().c_str(), static_cast<unsigned long long>(done),
                  static_cast<unsigned long long>(res.samples_done), res.elapsed_s,
                  res.elapsed_s > 0 ? static_cast<double>(res.samples_done) / res.elapsed_s : 0.0);
    std::cerr << line;
  }
  if (res.stopped_early && !a.quiet) {
    char line[240];
    std::snprintf(line, sizeof line,
                  "pztsim: stopped early at %llu of %llu samples: every spec's 95 %% Wilson interval of the failure "
                  "probability is narrower than %s (the widest is %.4g)\n",
                  static_cast<unsigned long long>(done), static_cast<unsigned long long>(plan->samples),
                  scenario::format_number(plan->stop_width).c_str(), stop_rule.widest());
    std::cerr << line;
  }
  if (!res.complete && res.signal != 0) {
    std::cerr << "pztsim: interrupted by " << signal_name(res.signal) << ": " << out.string() << " holds samples 0 ... "
              << (done == 0 ? std::string("(none)") : std::to_string(done - 1)) << " of " << plan->samples
              << " (attribute complete = 0); continue with the same command and --resume\n";
    return 128 + res.signal;
  }
  return kExitOk;
}

}  // namespace pztsim::cli
