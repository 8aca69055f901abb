// Speed of the paper's Table-1 loop (scenarios/examples/paper_table1.yaml):
// one 10 ms run per controller type at the largest step, and the whole scenario
// (4 controllers × 8 cases) with and without keeping traces. No file is written.
//
//   make bench        (Release, one thread)
#include <benchmark/benchmark.h>

#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace {

const pztsim::scenario::Scenario& paper() {
  static const auto s = pztsim::scenario::load_scenario(std::string(PZTSIM_SOURCE_DIR) +
                                                        "/scenarios/examples/paper_table1.yaml");
  return s;
}

void BM_SingleRun(benchmark::State& state) {
  const auto& s = paper();
  const auto& c = s.controllers[static_cast<std::size_t>(state.range(0))];
  state.SetLabel(c.name + " " + s.cases.back().name);
  for (auto _ : state) {
    pztsim::scenario::clear_design_memo();  // every run makes its design, as the floor's do
    auto rec = pztsim::scenario::run_one(s, c, s.cases.back());
    benchmark::DoNotOptimize(rec.metrics.settling_time_s);
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(s.duration, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SingleRun)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

void BM_WholeScenario(benchmark::State& state) {
  const auto& s = paper();
  pztsim::scenario::RunOptions opt;
  opt.keep_traces = state.range(0) != 0;
  state.SetLabel(opt.keep_traces ? "traces kept" : "metrics only");
  for (auto _ : state) {
    pztsim::scenario::clear_design_memo();  // every run makes its design, as the floor's do
    auto runs = pztsim::scenario::run_all(s, opt);
    benchmark::DoNotOptimize(runs.data());
  }
}
BENCHMARK(BM_WholeScenario)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
