// Speed of appending to a study file (output/study_writer.hpp): a table of 3
// parameters and 2 specs (2 controllers × 2 cases per sample), rows handed over in
// spans of 256 as the study engine does, the default chunk of 4096 rows; each
// iteration writes the whole table and finishes the file. items_per_second is the
// append rate in rows/s (the target is > 1e6).
//
//   make bench        (Release, one thread)
#include <benchmark/benchmark.h>

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "output/study_writer.hpp"

namespace {

using pztsim::output::StudyLayout;
using pztsim::output::StudyRow;
using pztsim::output::StudyStatus;

StudyLayout bench_layout() {
  StudyLayout l;
  l.parameter_columns = {"plant_a1", "plant_b0", "sensor_noise_std"};
  l.parameter_paths = {"plant.a1", "plant.b0", "sensor.noise_std"};
  l.parameter_units = {"1/s^2", "m/s^2", "m"};
  l.parameter_distributions = {"normal", "uniform", "normal"};
  l.controllers = {"nsc", "pid_paper"};
  l.cases = {"step_500nm", "step_5um"};
  l.spec_names = {"ts_ok", "os_ok"};
  l.spec_texts = {"settling_time_s <= 0.004 s", "overshoot <= 5 %"};
  return l;
}

std::vector<StudyRow> bench_rows(std::size_t n) {
  std::vector<StudyRow> rows(n);
  for (std::size_t i = 0; i < n; ++i) {
    StudyRow& r = rows[i];
    r.sample = i / 4;
    r.controller = static_cast<std::uint32_t>(i / 2 % 2);
    r.run_case = static_cast<std::uint32_t>(i % 2);
    const auto x = static_cast<double>(i);
    r.parameters = {-1.2e6 + x, 1500 + x, 1e-9 * x};
    r.settled = i % 3 != 0;
    r.settling_time_s = 1e-3 + 1e-9 * x;
    r.overshoot = 0.01;
    r.iae = 1e-10 * x;
    r.peak_abs_u = 1e-6;
    r.saturated_time_s = 2e-4;
    r.switches = 3;
    r.specs = {1, static_cast<std::uint8_t>(i % 2)};
    if (i % 1000 == 999) {  // one in a thousand fails
      r.status = StudyStatus::failed;
      r.reason = "CVODE failed: CV_CONV_FAILURE";
    }
  }
  return rows;
}

void BM_StudyAppend(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const std::vector<StudyRow> rows = bench_rows(n);
  const auto file = std::filesystem::temp_directory_path() / "pztsim_bench_study.h5";
  pztsim::output::StudyInfo info;
  info.samples = n / 4;
  const StudyLayout layout = bench_layout();
  constexpr std::size_t kSpan = 256;
  for (auto _ : state) {
    pztsim::output::StudyWriter w(file, info, layout);
    for (std::size_t i = 0; i < n; i += kSpan)
      w.append(std::span<const StudyRow>(rows.data() + i, std::min(kSpan, n - i)));
    w.finish(n / 4, true);
  }
  std::filesystem::remove(file);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(n));
}
BENCHMARK(BM_StudyAppend)->Arg(1 << 20)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
