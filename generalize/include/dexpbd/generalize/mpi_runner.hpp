// Distributed evaluation for `dexpbd generalize --mpi` (Open MPI): rank 0 holds the population
// and sends batches of planning jobs to the other ranks, which plan them with their own copy
// of the evaluator (each rank loads the same graph and problems) and send the outcomes back.
// Results are assembled in job order, and every job carries its own seed, so a run gives the
// same result as with threads. Optional at build time (DEXPBD_WITH_MPI, on when found).
#pragma once

#include <memory>

#include "dexpbd/generalize/search.hpp"

namespace dexpbd::generalize {

/// True when this build has MPI support.
bool mpi_available();

/// MPI_Init on construction (thread level FUNNELED), MPI_Finalize on destruction. InputError
/// when the build has no MPI.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0;
  int size_ = 1;
};

/// Rank 0's runner: chunks of up to `chunk` jobs go to the worker ranks as they become free.
/// Needs size() >= 2. Its destructor tells the workers to stop.
std::unique_ptr<BatchRunner> make_mpi_runner(const MpiSession& session, int chunk);

/// A worker rank's loop: receives chunks, plans them on `threads` threads, sends the outcomes,
/// until rank 0's runner stops it.
void serve_mpi_jobs(const MpiSession& session, const StateEvaluator& evaluator, int threads);

}  // namespace dexpbd::generalize
