#include "output/study_report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "output/run_record.hpp"

namespace pztsim::output {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string shell_word(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '/' || c == '.' || c == '_' || c == '-' || c == '+' ||
           c == ':' || c == '=';
  });
  if (plain) return s;
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// The settling time of a row as a key of the worst samples and of the paired
/// comparison: +∞ unless ok and settled.
double settling_key(const StudyRow& r) { return r.status == StudyStatus::ok && r.settled ? r.settling_time_s : kInf; }

double metric_of(const StudyRow& r, const std::string& metric, double duration) {
  if (metric == "settling_time_s") return r.settled ? r.settling_time_s : duration;
  if (metric == "overshoot") return r.overshoot;
  if (metric == "iae") return r.iae;
  if (metric == "peak_abs_u") return r.peak_abs_u;
  if (metric == "rms_error") return r.rms_error;
  if (metric == "peak_error") return r.peak_error;
  if (metric == "gain") return r.gain;
  if (metric == "phase_deg") return r.phase_deg;
  return r.saturated_time_s;
}

/// The rows of each sample: [begin, end) index ranges into table.rows, in sample order.
std::vector<std::pair<std::size_t, std::size_t>> sample_ranges(const StudyTable& t) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t r0 = 0; r0 < t.rows.size();) {
    std::size_t r1 = r0;
    while (r1 < t.rows.size() && t.rows[r1].sample == t.rows[r0].sample) ++r1;
    out.emplace_back(r0, r1);
    r0 = r1;
  }
  return out;
}

}  // namespace

std::string cell_text(const std::string& run_case, std::uint32_t segment) {
  return segment == 0 ? run_case : run_case + " #" + std::to_string(segment);
}

Observation settling_observation(const StudyRow& row, double duration_s) {
  if (row.status == StudyStatus::ok && row.settled) return {row.settling_time_s, false};
  return {duration_s, true};
}

void GroupTally::add(const StudyRow& r) {
  ++runs;
  settling.push_back(settling_observation(r, duration_s));
  settled += r.status == StudyStatus::ok && r.settled;
  failed += r.status == StudyStatus::failed;
  invalid += r.status == StudyStatus::invalid_parameters;
  unstable += r.status == StudyStatus::unstable;
  for (std::size_t j = 0; j < r.specs.size() && j < passed.size(); ++j) passed[j] += r.specs[j];
  if (tracking && r.status == StudyStatus::ok) {
    for (const auto& [v, to] : {std::pair{r.rms_error, &rms}, std::pair{r.peak_error, &peak}, std::pair{r.gain, &gain},
                                std::pair{r.phase_deg, &phase}})
      if (std::isfinite(v)) to->push_back(v);
  }
  if (r.status != StudyStatus::ok) {
    const std::string why = std::string(study_status_name(r.status)) + ": " + r.reason.substr(0, 160);
    auto it = std::find_if(reasons.begin(), reasons.end(), [&](const auto& p) { return p.first == why; });
    if (it == reasons.end())
      reasons.emplace_back(why, 1);
    else
      ++it->second;
  }
}

GroupSummary summarize(const GroupTally& t, double confidence) {
  GroupSummary g;
  g.runs = t.runs;
  g.settled = t.settled;
  g.not_settled = t.not_settled();
  g.failed = t.failed;
  g.invalid = t.invalid;
  g.unstable = t.unstable;
  g.reasons = t.reasons;
  std::stable_sort(g.reasons.begin(), g.reasons.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  const auto n = static_cast<std::int64_t>(t.runs);
  for (const std::uint64_t k : t.passed) {
    GroupSummary::Spec s;
    s.passed = k;
    s.wilson = n > 0 ? wilson_interval(static_cast<std::int64_t>(k), n, confidence) : Interval{0, 1};
    g.specs.push_back(s);
  }
  g.tracking = t.tracking;
  if (t.tracking) {
    const auto pct = [](const std::vector<double>& v, double p) {
      return v.empty() ? NaN : percentile(std::span<const double>(v), p);
    };
    g.rms_p50 = pct(t.rms, 50);
    g.rms_p95 = pct(t.rms, 95);
    g.rms_max = pct(t.rms, 100);
    g.peak_p50 = pct(t.peak, 50);
    g.peak_p95 = pct(t.peak, 95);
    g.peak_max = pct(t.peak, 100);
    g.gain_p50 = pct(t.gain, 50);
    g.phase_p50 = pct(t.phase, 50);
    return g;
  }
  if (t.settling.empty()) return g;
  const std::span<const Observation> obs(t.settling);
  for (const double p : {5.0, 50.0, 95.0})
    g.percentiles.push_back({p, percentile(obs, p), percentile_interval(obs, p, confidence)});
  g.max = percentile(obs, 100.0);
  double sum = 0;
  for (const auto& o : t.settling) sum += o.value;
  g.mean = sum / static_cast<double>(t.settling.size());
  g.mean_is_lower_bound = t.settled < t.runs;
  return g;
}

void WorstSamples::add(std::span<const StudyRow> rows) {
  if (rows.empty() || keep_ == 0) return;
  const std::uint64_t i = rows.front().sample;
  std::vector<double> key(per_.size(), -kInf);
  for (const auto& r : rows) {
    if (r.controller >= key.size()) continue;
    const bool tracking = r.run_case < tracking_.size() && tracking_[r.run_case] != 0;
    if (tracking && !by_rms_) continue;
    const double k =
        !tracking ? settling_key(r) : (r.status == StudyStatus::ok && std::isfinite(r.rms_error) ? r.rms_error : kInf);
    key[r.controller] = std::max(key[r.controller], k);
  }
  for (std::size_t c = 0; c < per_.size(); ++c) {
    if (key[c] == -kInf) continue;
    auto& v = per_[c];
    v.emplace_back(key[c], i);
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    if (v.size() > keep_) v.pop_back();
  }
}

std::string replay_command(const StudyTable& t, std::uint64_t sample) {
  std::string cmd = "pztsim montecarlo " + shell_word(t.file.scenario_file.empty() ? "SCENARIO" : t.file.scenario_file);
  for (const auto& o : t.set_options) cmd += " --set " + shell_word(o);
  cmd += " --seed " + std::to_string(t.seed);
  // -n: N of the study (a saltelli study's N base points: samples / (k + 2)); a grid has none.
  if (t.method == "saltelli")
    cmd += " -n " + std::to_string(t.samples / (t.layout.parameter_columns.size() + 2));
  else if (t.method != "grid")
    cmd += " -n " + std::to_string(t.samples);
  cmd += " --replay " + std::to_string(sample);
  return cmd;
}

StudyReport make_report(const StudyTable& t, const ReportOptions& o) {
  StudyReport rep;
  rep.table = &t;
  const StudyLayout& L = t.layout;
  const std::size_t nc = L.controllers.size(), nk = L.cases.size(), np = L.parameter_columns.size();
  const bool censored_any = std::any_of(t.rows.begin(), t.rows.end(),
                                        [](const StudyRow& r) { return r.status != StudyStatus::ok || !r.settled; });
  if (std::isnan(t.duration_s) && censored_any)
    throw OutputError(
        "the file has no root attribute duration_s (an older pztsim wrote it), and some run did not "
        "settle: the time at which it is censored is unknown (run the study again)");
  rep.duration_s = std::isnan(t.duration_s) ? 0.0 : t.duration_s;
  const double T = rep.duration_s;

  // A stair that did not settle is censored at the end of the stair (its duration).
  std::vector<double> censor(nk);
  for (std::size_t k = 0; k < nk; ++k) censor[k] = L.censor_time(k, T);
  std::vector<GroupTally> tallies;
  std::vector<char> tracking(nk);
  for (std::size_t k = 0; k < nk; ++k) tracking[k] = L.tracking(k) ? 1 : 0;
  for (std::size_t c = 0; c < nc; ++c)
    for (std::size_t k = 0; k < nk; ++k) tallies.emplace_back(L.spec_names.size(), censor[k], tracking[k] != 0);
  for (const auto& r : t.rows) tallies[r.controller * nk + r.run_case].add(r);
  for (std::size_t c = 0; c < nc; ++c)
    for (std::size_t k = 0; k < nk; ++k) {
      GroupSummary g = summarize(tallies[c * nk + k], o.confidence);
      g.controller = L.controllers[c];
      g.run_case = L.cases[k];
      g.segment = L.segment(k);
      rep.groups.push_back(std::move(g));
    }

  // Per sample: the row of each controller × case (or none).
  const auto ranges = sample_ranges(t);
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<std::vector<std::size_t>> at(ranges.size(), std::vector<std::size_t>(nc * nk, kNone));
  for (std::size_t s = 0; s < ranges.size(); ++s)
    for (std::size_t r = ranges[s].first; r < ranges[s].second; ++r)
      at[s][t.rows[r].controller * nk + t.rows[r].run_case] = r;

  // Paired differences (of the settling time: not for a tracking cell).
  for (std::size_t k = 0; k < nk; ++k)
    for (std::size_t a = 0; a < nc && !tracking[k]; ++a)
      for (std::size_t b = a + 1; b < nc; ++b) {
        PairedDifference d;
        d.run_case = L.cases[k];
        d.segment = L.segment(k);
        d.a = L.controllers[a];
        d.b = L.controllers[b];
        std::vector<double> diff;
        for (std::size_t s = 0; s < ranges.size(); ++s) {
          const std::size_t ra = at[s][a * nk + k], rb = at[s][b * nk + k];
          if (ra == kNone || rb == kNone) continue;
          ++d.pairs;
          const double ta = settling_key(t.rows[ra]), tb = settling_key(t.rows[rb]);
          if (ta < tb)
            ++d.a_faster;
          else if (tb < ta)
            ++d.b_faster;
          else
            ++d.ties;
          if (std::isfinite(ta) && std::isfinite(tb)) diff.push_back(ta - tb);
        }
        d.both_settled = diff.size();
        if (!diff.empty()) {
          d.median = percentile(std::span<const double>(diff), 50.0);
          d.interval = percentile_interval(std::span<const double>(diff), 50.0, o.confidence);
        }
        rep.paired.push_back(d);
      }

  // Worst samples.
  WorstSamples worst(o.worst, nc, tracking);
  for (const auto& [r0, r1] : ranges) worst.add(std::span<const StudyRow>(t.rows.data() + r0, r1 - r0));
  rep.worst.resize(nc);
  for (std::size_t c = 0; c < nc; ++c)
    for (const auto& [key, i] : worst.worst()[c]) {
      WorstSample w;
      w.sample = i;
      w.key = key;
      // The sample's row range, found by its index.
      const auto it = std::lower_bound(ranges.begin(), ranges.end(), i,
                                       [&](const auto& rg, std::uint64_t v) { return t.rows[rg.first].sample < v; });
      if (it != ranges.end())
        for (std::size_t r = it->first; r < it->second; ++r) {
          const StudyRow& row = t.rows[r];
          const bool untimed = row.status != StudyStatus::ok || (!tracking[row.run_case] && !row.settled);
          if (row.controller != c || !untimed) continue;
          if (!w.why.empty()) w.why += "; ";
          w.why += "case " + L.cell_label(row.run_case) + ": " +
                   (row.status == StudyStatus::ok
                        ? std::string("not settled")
                        : std::string(study_status_name(row.status)) + ": " + row.reason.substr(0, 120));
        }
      rep.worst[c].push_back(std::move(w));
    }

  // Sensitivity.
  rep.metrics = {"settling_time_s", "overshoot", "iae", "peak_abs_u", "saturated_time_s"};
  // The segments' tracking error, when the table has segments; a sine's gain and phase.
  if (std::any_of(L.segments.begin(), L.segments.end(), [](std::uint32_t j) { return j > 0; }))
    rep.metrics.insert(rep.metrics.end(), {"rms_error", "peak_error"});
  if (std::any_of(L.segment_kinds.begin(), L.segment_kinds.end(), [](const std::string& k) { return k == "sine"; }))
    rep.metrics.insert(rep.metrics.end(), {"gain", "phase_deg"});
  if (np > 0)
    for (std::size_t c = 0; c < nc; ++c)
      for (std::size_t k = 0; k < nk; ++k)
        for (const std::string& m : rep.metrics) {
          // A tracking cell has no settling time or overshoot.
          if (tracking[k] && (m == "settling_time_s" || m == "overshoot")) continue;
          Sensitivity sv;
          sv.controller = L.controllers[c];
          sv.run_case = L.cases[k];
          sv.segment = L.segment(k);
          sv.metric = m;
          std::vector<std::vector<double>> cols(np);
          std::vector<double> y;
          for (std::size_t s = 0; s < ranges.size(); ++s) {
            const std::size_t r = at[s][c * nk + k];
            if (r == kNone || t.rows[r].status != StudyStatus::ok) continue;
            const double v = metric_of(t.rows[r], m, censor[k]);
            if (!std::isfinite(v)) continue;
            y.push_back(v);
            for (std::size_t j = 0; j < np; ++j) cols[j].push_back(t.rows[r].parameters[j]);
          }
          sv.rows = y.size();
          const Correlation none{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(), 0};
          if (y.size() >= np + 2 && y.size() >= 3) {
            const std::vector<std::span<const double>> x(cols.begin(), cols.end());
            for (std::size_t j = 0; j < np; ++j) sv.spearman.push_back(spearman(x[j], y));
            sv.prcc = partial_rank_correlations(x, y);
          } else {
            sv.spearman.assign(np, none);
            sv.prcc.assign(np, none);
          }
          rep.sensitivity.push_back(std::move(sv));
        }

  // Sobol indices of a saltelli study.
  if (t.method == "saltelli" && np > 0) {
    const SaltelliLayout lay{t.samples / (np + 2), np};
    const std::uint64_t groups = lay.complete_groups(ranges.size());
    for (std::size_t c = 0; c < nc; ++c)
      for (std::size_t k = 0; k < nk; ++k)
        for (const char* m : {tracking[k] ? "rms_error" : "settling_time_s", "iae"}) {
          SobolReport sr;
          sr.controller = L.controllers[c];
          sr.run_case = L.cases[k];
          sr.segment = L.segment(k);
          sr.metric = m;
          std::vector<double> fa, fb;
          std::vector<std::vector<double>> fab(np);
          for (std::uint64_t j = 0; j < groups; ++j) {
            // A study table holds samples 0, 1, 2, ... in order: range index = sample.
            std::vector<double> v(np + 2);
            bool ok = true;
            for (std::size_t b = 0; b < np + 2 && ok; ++b) {
              const std::uint64_t s = lay.sample(j, static_cast<int>(b));
              const std::size_t r = s < ranges.size() ? at[s][c * nk + k] : kNone;
              ok = r != kNone && t.rows[r].sample == s && t.rows[r].status == StudyStatus::ok;
              if (ok) v[b] = metric_of(t.rows[r], m, censor[k]);
              ok = ok && std::isfinite(v[b]);
            }
            if (!ok) {
              ++sr.dropped;
              continue;
            }
            fa.push_back(v[0]);
            fb.push_back(v[1]);
            for (std::size_t q = 0; q < np; ++q) fab[q].push_back(v[2 + q]);
          }
          sr.base_points = fa.size();
          if (fa.size() < 2) {
            sr.why = "fewer than 2 whole base points";
          } else {
            const std::vector<std::span<const double>> spans(fab.begin(), fab.end());
            try {
              const SobolIndices si = sobol_indices(fa, fb, spans, 1000, t.seed, o.confidence);
              sr.index = si.index;
              sr.variance = si.variance;
            } catch (const std::invalid_argument& e) {
              sr.why = std::string("undefined: ") + e.what();
            }
          }
          rep.sobol.push_back(std::move(sr));
        }
  }

  // Convergence.
  rep.convergence.resize(nc * nk);
  std::vector<std::uint64_t> marks;
  for (std::uint64_t n = 16; n < ranges.size(); n *= 2) marks.push_back(n);
  if (!ranges.empty()) marks.push_back(ranges.size());
  for (std::size_t g = 0; g < nc * nk; ++g) {
    if (tracking[g % nk]) continue;  // the convergence of the settling time's p95
    GroupTally run(L.spec_names.size(), censor[g % nk]);
    std::size_t next = 0;
    for (std::size_t s = 0; s < ranges.size() && next < marks.size(); ++s) {
      if (at[s][g] != kNone) run.add(t.rows[at[s][g]]);
      if (s + 1 != marks[next]) continue;
      ++next;
      if (run.runs == 0) continue;
      ConvergencePoint p;
      p.samples = s + 1;
      const std::span<const Observation> obs(run.settling);
      p.p95 = {95.0, percentile(obs, 95.0), percentile_interval(obs, 95.0, o.confidence)};
      for (const std::uint64_t k : run.passed)
        p.pass.emplace_back(
            static_cast<double>(k) / static_cast<double>(run.runs),
            wilson_interval(static_cast<std::int64_t>(k), static_cast<std::int64_t>(run.runs), o.confidence));
      rep.convergence[g].push_back(std::move(p));
    }
  }
  return rep;
}

}  // namespace pztsim::output
