#pragma once
/// \file
/// A Monte Carlo study across processes: `mpirun -np P pztsim montecarlo ...`.
///
/// MPI is initialised only when the process was started by an MPI launcher (mpirun,
/// mpiexec or srun set OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK): MPI_Init costs
/// about 0.3 s, and `pztsim run` or a study without mpirun does not pay it.
///
/// Scheduling. Every rank loads the scenario, compiles the plan and designs the
/// controllers (the same inputs give the same designs). Rank 0 serves chunks of
/// samples on demand — a rank that finishes a chunk gets the next, so ranks whose
/// samples cost more (full-chain samples differ) take fewer — runs chunks itself
/// between serving, and is the only rank that writes: it hands the rows to the sink
/// in sample order, as Study::run does, so the file is the one a threaded study writes
/// (a sample's rows are a pure function of its index). Each rank runs one sample at
/// a time: start one rank per core.
///
/// Messages (MPI_COMM_WORLD):
///   tag 1, rank r → 0: a request for work (the first one; later ones ride on results)
///   tag 2, 0 → rank r: two uint64, [a, b): the next chunk; a = b: stop
///   tag 3, rank r → 0: uint64 a, uint64 b, uint8 stopping, then the journal records
///                      (output/study_journal.hpp: encode_record) of samples a, a+1, …
/// A chunk may come back short (the rank was interrupted); rank 0 runs the rest.
///
/// Interrupts and the stop rule. Once rank 0 has a SIGINT or SIGTERM (mpirun passes
/// them on to every rank) or the stop rule holds, it hands out no more chunks; the
/// samples handed to the sink stay a prefix of the study. A failure on any rank
/// (an exception) aborts the whole job with MPI_Abort, so no rank waits forever.

#include <cstdint>

#include "scenarios/montecarlo.hpp"

namespace pztsim::cli {

/// True when an MPI launcher started this process.
bool started_by_mpi_launcher();
/// True when this pztsim was built with MPI (the CMake option PZTSIM_MPI).
bool built_with_mpi();

class MpiStudy {
 public:
  /// MPI_Init. Throws std::runtime_error when pztsim was built without MPI.
  MpiStudy();
  /// MPI_Finalize; MPI_Abort instead when an exception is unwinding the stack. (Built
  /// without MPI, as in the Python module, it is defaulted in the source file.)
  ~MpiStudy();  // NOLINT(performance-trivially-destructible): not trivial with MPI
  MpiStudy(const MpiStudy&) = delete;
  MpiStudy& operator=(const MpiStudy&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Seconds that MPI_Init took.
  double init_seconds() const { return init_s_; }

  /// Rank 0: runs the study from options.first over every rank and returns its
  /// outcome, with the sink, progress and stop_after of `options` called on this
  /// thread in sample order (options.threads and window are not used). Other ranks:
  /// run the chunks they are given until rank 0 says stop, and return an outcome
  /// with samples_done = the samples this rank ran.
  scenario::StudyOutcome run(const scenario::Study& study, const scenario::StudyRunOptions& options,
                             std::uint64_t chunk = 16);

 private:
  int rank_ = 0, size_ = 1;
  double init_s_ = 0;
  int uncaught_ = 0;
  bool ran_ = false;  ///< run() was called (rank 0 releases the other ranks otherwise)
};

}  // namespace pztsim::cli
