// Speed of writing a result file: the 32 runs of scenarios/examples/hifi_table1.yaml
// (traces on its 25 µs grid, designs, metrics, solver statistics), simulated once,
// then written to a temporary HDF5 file per iteration.
//
//   make bench        (Release, one thread)
#include <benchmark/benchmark.h>

#include <filesystem>

#include "output/hdf5_writer.hpp"
#include "scenarios/loader.hpp"
#include "scenarios/runner.hpp"

namespace {

void BM_WriteHifiTable1(benchmark::State& state) {
  static const auto s = pztsim::scenario::load_scenario(std::string(PZTSIM_SOURCE_DIR) +
                                                        "/scenarios/examples/hifi_table1.yaml");
  static const auto runs = pztsim::scenario::run_all(s, {});
  const auto file = std::filesystem::temp_directory_path() / "pztsim_bench_write.h5";
  pztsim::output::FileInfo info;
  info.scenario_yaml = "name: bench";
  for (auto _ : state) pztsim::output::write_hdf5(file, info, runs);
  std::filesystem::remove(file);
  state.counters["runs"] = static_cast<double>(runs.size());
}
BENCHMARK(BM_WriteHifiTable1)->Unit(benchmark::kMillisecond);

}  // namespace
