#include "cli/mpi_study.hpp"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/interrupt.hpp"
#include "output/study_journal.hpp"

#ifdef PZTSIM_HAVE_MPI
// The C interface only: OpenMPI's and MPICH's deprecated C++ bindings are not linked.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace pztsim::cli {

bool started_by_mpi_launcher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

#ifndef PZTSIM_HAVE_MPI

bool built_with_mpi() { return false; }

MpiStudy::MpiStudy() {
  throw std::runtime_error(
      "started by an MPI launcher, but this pztsim was built without MPI (install libopenmpi-dev and "
      "openmpi-bin, bash tools/install-deps.sh, and rebuild; docs/montecarlo.md)");
}
MpiStudy::~MpiStudy() = default;
scenario::StudyOutcome MpiStudy::run(const scenario::Study&, const scenario::StudyRunOptions&, std::uint64_t) {
  return {};
}

#else

bool built_with_mpi() { return true; }

namespace {

constexpr int kTagRequest = 1, kTagChunk = 2, kTagResult = 3;
constexpr std::size_t kResultHead = 8 + 8 + 1;

void check(int rc, const char* call) {
  if (rc != MPI_SUCCESS) {
    char msg[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, msg, &len);
    throw std::runtime_error(std::string(call) + " failed: " + std::string(msg, static_cast<std::size_t>(len)));
  }
}

void send_chunk(int to, std::uint64_t a, std::uint64_t b) {
  const std::uint64_t ab[2] = {a, b};
  check(MPI_Send(ab, 2, MPI_UINT64_T, to, kTagChunk, MPI_COMM_WORLD), "MPI_Send");
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// A rank other than 0: asks for chunks, runs them, sends the rows back.
scenario::StudyOutcome serve_as_worker(const scenario::Study& study) {
  const auto t0 = std::chrono::steady_clock::now();
  scenario::Study::Sampler sampler(study);
  std::vector<output::StudyRow> rows;
  const char request = 0;
  check(MPI_Send(&request, 1, MPI_BYTE, 0, kTagRequest, MPI_COMM_WORLD), "MPI_Send");
  scenario::StudyOutcome out;
  std::string msg;
  for (;;) {
    std::uint64_t ab[2] = {0, 0};
    check(MPI_Recv(ab, 2, MPI_UINT64_T, 0, kTagChunk, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    if (ab[0] == ab[1]) break;
    msg.assign(kResultHead, '\0');
    std::uint64_t i = ab[0];
    bool stopping = false;
    for (; i < ab[1]; ++i) {
      if (interrupt_signal() != 0) {
        stopping = true;
        break;
      }
      try {
        sampler.rows(i, rows);
      } catch (const Interrupted&) {
        stopping = true;
        break;
      }
      msg += output::encode_record(i, rows);
      ++out.samples_done;
    }
    std::memcpy(msg.data(), &ab[0], 8);
    std::memcpy(msg.data() + 8, &i, 8);
    msg[16] = stopping ? 1 : 0;
    check(MPI_Send(msg.data(), static_cast<int>(msg.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD), "MPI_Send");
  }
  out.complete = true;
  out.elapsed_s = seconds_since(t0);
  return out;
}

}  // namespace

MpiStudy::MpiStudy() : uncaught_(std::uncaught_exceptions()) {
  const auto t0 = std::chrono::steady_clock::now();
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  init_s_ = seconds_since(t0);
  check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
  check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
}

MpiStudy::~MpiStudy() {
  if (std::uncaught_exceptions() > uncaught_) {
    // Another rank may be waiting on this one: end the whole job.
    MPI_Abort(MPI_COMM_WORLD, 1);
    return;
  }
  if (rank_ == 0 && !ran_) {
    // Rank 0 stopped before the study (an error it reports itself): release every
    // other rank, which is waiting for its first chunk.
    for (int r = 1; r < size_; ++r) {
      char request = 0;
      MPI_Recv(&request, 1, MPI_BYTE, r, kTagRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      const std::uint64_t ab[2] = {0, 0};
      MPI_Send(ab, 2, MPI_UINT64_T, r, kTagChunk, MPI_COMM_WORLD);
    }
  }
  MPI_Finalize();
}

scenario::StudyOutcome MpiStudy::run(const scenario::Study& study, const scenario::StudyRunOptions& o,
                                     std::uint64_t chunk) {
  ran_ = true;
  if (rank_ != 0) return serve_as_worker(study);

  const auto t0 = std::chrono::steady_clock::now();
  const std::uint64_t n = study.plan().samples;
  if (chunk == 0) chunk = 1;
  scenario::Study::Sampler sampler(study);
  std::uint64_t next = o.first, handed = o.first;
  std::deque<std::pair<std::uint64_t, std::uint64_t> > redo;  ///< ranges handed back unfinished
  std::map<std::uint64_t, std::vector<output::StudyRow> > done;
  std::vector<std::pair<std::uint64_t, std::uint64_t> > assigned(static_cast<std::size_t>(size_), {0, 0});
  int active = size_ - 1;  ///< ranks not told to stop yet
  bool stop_assigning = false, stopped_early = false;
  scenario::StudyProgress progress;
  progress.total = n;
  progress.first = o.first;

  const auto take = [&](std::uint64_t& a, std::uint64_t& b) {
    if (stop_assigning) return false;
    if (!redo.empty()) {
      a = redo.front().first;
      b = redo.front().second;
      redo.pop_front();
      return true;
    }
    if (next >= n) return false;
    a = next;
    b = std::min(n, next + chunk);
    next = b;
    return true;
  };
  const auto reply = [&](int r) {
    std::uint64_t a = 0, b = 0;
    if (take(a, b)) {
      assigned[static_cast<std::size_t>(r)] = {a, b};
    } else {
      a = b = 0;
      --active;
    }
    send_chunk(r, a, b);
  };
  std::string buffer;
  const auto handle = [&](const MPI_Status& st) {
    const int r = st.MPI_SOURCE;
    if (st.MPI_TAG == kTagRequest) {
      char request = 0;
      check(MPI_Recv(&request, 1, MPI_BYTE, r, kTagRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      reply(r);
      return;
    }
    int count = 0;
    check(MPI_Get_count(&st, MPI_BYTE, &count), "MPI_Get_count");
    buffer.resize(static_cast<std::size_t>(count));
    check(MPI_Recv(buffer.data(), count, MPI_BYTE, r, kTagResult, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    if (buffer.size() < kResultHead)
      throw std::runtime_error("a result of rank " + std::to_string(r) + " is cut short");
    std::uint64_t a = 0, end = 0;
    std::memcpy(&a, buffer.data(), 8);
    std::memcpy(&end, buffer.data() + 8, 8);
    const bool stopping = buffer[16] != 0;
    const std::uint64_t k = output::decode_records(
        std::string_view(buffer).substr(kResultHead), a, "the results of rank " + std::to_string(r),
        [&](std::uint64_t i, std::span<const output::StudyRow> rows) { done[i].assign(rows.begin(), rows.end()); });
    const auto want = assigned[static_cast<std::size_t>(r)];
    if (a != want.first || a + k != end)
      throw std::runtime_error("rank " + std::to_string(r) + " sent samples it was not given");
    if (end < want.second) redo.emplace_front(end, want.second);
    if (stopping) {
      --active;
      send_chunk(r, 0, 0);
    } else {
      reply(r);
    }
  };
  const auto flush = [&] {
    while (!stopped_early) {
      const auto it = done.find(handed);
      if (it == done.end()) break;
      for (const auto& row : it->second) progress.failed_rows += row.status != output::StudyStatus::ok;
      if (o.sink) o.sink(handed, it->second);
      done.erase(it);
      ++handed;
      progress.done = handed;
      progress.elapsed_s = seconds_since(t0);
      if (o.progress) o.progress(progress);
      if (o.stop_after && o.stop_after(handed)) {
        stopped_early = handed < n;
        stop_assigning = true;
      }
    }
  };

  std::uint64_t la = 0, lb = 0;  ///< this rank's own chunk
  std::vector<output::StudyRow> rows;
  for (;;) {
    int flag = 1;
    MPI_Status st;
    while (flag) {
      check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
      if (flag) handle(st);
    }
    flush();
    if (interrupt_signal() != 0 || handed >= n) stop_assigning = true;
    if (!stop_assigning && la < lb) {
      try {
        sampler.rows(la, rows);
        done[la] = rows;
        ++la;
      } catch (const Interrupted&) {
        stop_assigning = true;
      }
      continue;
    }
    if (take(la, lb)) continue;
    if (active == 0) break;
    check(MPI_Probe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &st), "MPI_Probe");
    handle(st);
  }
  flush();
  scenario::StudyOutcome out;
  out.samples_done = handed - o.first;
  out.stopped_early = stopped_early;
  out.complete = handed >= n || stopped_early;
  out.signal = out.complete ? 0 : interrupt_signal();
  out.elapsed_s = seconds_since(t0);
  return out;
}

#endif

}  // namespace pztsim::cli
