// The MPI farm: the thread farm's batches spread over the processes (ranks) of an MPI job.
//
// Rank 0 submits batches of tasks (byte strings) from any number of threads, as with Farm::run; a
// dispatcher thread keeps every other rank fed with up to its thread count of tasks in flight
// (dynamic load balancing) while rank 0's own threads take tasks from the same queue. Workers run
// each task on their threads and send its result back; results are stored by index, never in
// completion order. A task is a pure function of its bytes (the handler of the current session),
// so where it ran cannot change its result.
//
// Sessions: start_session(setup) builds the task handler from the setup bytes on every rank (rank 0
// too, from the same bytes), e.g. a campaign config and the files it names.
//
// Every MPI call of a rank is made by one thread at a time (the constructor's, then the
// dispatcher's, then the destructor's): MPI_THREAD_SERIALIZED is requested and required.
// Message format and the determinism argument: docs/campaigns.md, "MPI backend".
//
// This header compiles without MPI; in a build without it (NW_HAVE_MPI unset) the constructor
// throws MpiError saying so (engine/mpi_farm_none.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace nw::engine {

class MpiError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Whether this build has the MPI backend.
bool mpi_available();

// A task handler: bytes in, bytes out. Thread-safe, pure; may throw (the error goes to rank 0).
using MpiHandler = std::function<std::string(const std::string& task)>;
// Builds a session's handler from its setup bytes (the same bytes on every rank).
using MpiSessionFactory = std::function<MpiHandler(const std::string& setup)>;

// Counters of rank 0 (for the benchmark).
struct MpiFarmStats {
  std::uint64_t remote_tasks = 0, local_tasks = 0;
  std::uint64_t task_message_bytes = 0;    // all task messages sent (header included)
  std::uint64_t result_message_bytes = 0;  // all result messages received
  std::uint64_t setup_message_bytes = 0;   // the last session's setup message (each worker gets one)
};

class MpiFarm {
 public:
  // Initialises MPI; `threads` task threads on this rank (0 = all hardware threads). Throws
  // MpiError if this build has no MPI, MPI was started already, or the thread level is too low.
  MpiFarm(std::size_t threads, MpiSessionFactory factory);
  // Rank 0: tells the workers to end, then every rank finalises MPI.
  ~MpiFarm();
  MpiFarm(const MpiFarm&) = delete;
  MpiFarm& operator=(const MpiFarm&) = delete;

  int rank() const;
  int ranks() const;
  // Workers: runs tasks until rank 0 ends the farm (from its destructor).
  void serve();

  // Rank 0 only. Builds the handler from `setup` here and on every worker; throws MpiError with a
  // worker's message if it fails there. No batch may be running.
  void start_session(const std::string& setup);
  // Runs the batch and blocks until it is done; results by index. If tasks threw, the error of the
  // lowest-index failing task is rethrown (a worker's as MpiError naming its rank). Thread-safe.
  // remote_only: no task runs on rank 0 (to measure the dispatch).
  std::vector<std::string> run(std::vector<std::string> tasks, bool remote_only = false);
  // Threads over all ranks, and per rank.
  std::size_t slots() const;
  std::vector<std::size_t> rank_threads() const;
  MpiFarmStats stats() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace nw::engine
