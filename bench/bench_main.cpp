// The main of every Google Benchmark program of bench/: BENCHMARK_MAIN with the heap
// kept warm between repetitions (bench/warm_heap.hpp).
#include <benchmark/benchmark.h>

#include "bench/warm_heap.hpp"

int main(int argc, char** argv) {
  pztsim::bench::keep_freed_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
