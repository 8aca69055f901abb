#pragma once
// The heap of a benchmark process is kept warm: memory freed by one repetition stays
// in the process for the next, as it does in a long-lived program that runs scenario
// after scenario (a notebook, a study, a tuning loop).
//
// With glibc's defaults, freeing more than M_TRIM_THRESHOLD (128 KiB) at the top of
// the heap returns it to the kernel, and the next repetition faults every page back
// in. A repetition of bench_paper_table1's whole Table 1 keeps 3.2 MB of traces; on
// the development VM a page fault costs about 4 us, so the benchmark measured 7.8 ms
// per table, of which 3.4 ms were page faults that neither the engine nor the
// hand-written floor (whose repetitions reuse their memory) causes per run
// (docs/performance.md, "Per run: warm memory"). Both sides call this first.
#include <malloc.h>

namespace pztsim::bench {

inline void keep_freed_memory() {
  // 1 GiB: far above what any benchmark here frees at once.
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace pztsim::bench
