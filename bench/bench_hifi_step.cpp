// Speed of the full stage chain (scenarios/examples/hifi_table1.yaml): a single
// 10 ms step at 20 kHz on DSP → inner loop → amplifier → Bouc-Wen → flexure →
// sensor, per controller at the largest step (10 µm) and at 500 nm, and the whole
// scenario (4 controllers × 8 cases). No file is written.
//
//   make bench        (Release, one thread)
#include <benchmark/benchmark.h>

#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace {

const pztsim::scenario::Scenario& hifi() {
  static const auto s = pztsim::scenario::load_scenario(std::string(PZTSIM_SOURCE_DIR) +
                                                        "/scenarios/examples/hifi_table1.yaml");
  return s;
}

/// range(0): controller index; range(1): case index (7 = 10 µm, 2 = 500 nm).
/// The simulation of one 10 ms step: the controller is designed once, before the
/// timing (scenarios/block_factories.hpp, design_controller), as a DSP's gains are
/// made before the stage moves; each iteration builds the loop and runs it. The
/// real-time factor of issue 13 is this one.
void BM_FullChainStep(benchmark::State& state) {
  const auto& s = hifi();
  const auto& c = s.controllers[static_cast<std::size_t>(state.range(0))];
  const auto& k = s.cases[static_cast<std::size_t>(state.range(1))];
  state.SetLabel(c.name + " " + k.name);
  const auto designed = pztsim::scenario::design_controller(s, c, k);
  long steps = 0, ticks = 0;
  for (auto _ : state) {
    auto rec = pztsim::scenario::run_one(s, designed, k);
    if (rec.status != "ok") state.SkipWithError(rec.message.c_str());
    steps = rec.stats.steps;
    ticks = rec.stats.clock_ticks;
    benchmark::DoNotOptimize(rec.metrics.settling_time_s);
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(s.duration, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["solver_steps"] = static_cast<double>(steps);
  state.counters["clock_ticks"] = static_cast<double>(ticks);
}
BENCHMARK(BM_FullChainStep)
    ->ArgsProduct({{0, 1, 2, 3}, {7}})
    ->Args({0, 2})
    ->Unit(benchmark::kMillisecond);

/// The same run with its design made in every iteration (the memo of
/// scenarios/design_memo.hpp cleared): what a single `pztsim run` of one case pays.
void BM_FullChainStepWithDesign(benchmark::State& state) {
  const auto& s = hifi();
  const auto& c = s.controllers[static_cast<std::size_t>(state.range(0))];
  const auto& k = s.cases[static_cast<std::size_t>(state.range(1))];
  state.SetLabel(c.name + " " + k.name + ", designed each time");
  for (auto _ : state) {
    pztsim::scenario::clear_design_memo();
    auto rec = pztsim::scenario::run_one(s, c, k);
    if (rec.status != "ok") state.SkipWithError(rec.message.c_str());
    benchmark::DoNotOptimize(rec.metrics.settling_time_s);
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(s.duration, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FullChainStepWithDesign)->Args({0, 7})->Unit(benchmark::kMillisecond);

void BM_WholeHifiScenario(benchmark::State& state) {
  const auto& s = hifi();
  pztsim::scenario::RunOptions opt;
  for (auto _ : state) {
    pztsim::scenario::clear_design_memo();  // every run makes its design
    auto runs = pztsim::scenario::run_all(s, opt);
    benchmark::DoNotOptimize(runs.data());
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(
      s.duration * double(s.controllers.size() * s.cases.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_WholeHifiScenario)->Unit(benchmark::kMillisecond);

}  // namespace
