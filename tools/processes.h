// The processes running one bake: this one alone, or the ranks of an MPI job started by mpirun or
// srun (docs/BENCHMARKS.md, "Distributed baking"). Every process loads the scene, builds its own
// BVH and runs the same bake; the ray stages split their points across the processes and gather
// the results (pipeline/core/distribution.h), so every process ends with the same state, and the
// first process writes the file. MPI's headers stay in processes.cpp.
#pragma once

#include <memory>

#include "pipeline/core/distribution.h"
#include "prts/status.h"

namespace prt {

class Processes {
 public:
  // Joins the MPI job this process was started in, recognised by its launcher's environment
  // (Open MPI's mpirun, PMIx or PMI under srun), or runs alone without touching MPI, so a single
  // run needs no MPI runtime. Fails when a launcher started several processes and this build has
  // no MPI (they would all bake everything and write one file).
  static Result<std::unique_ptr<Processes>> Start(int* argc, char*** argv);
  ~Processes();
  Processes(const Processes&) = delete;
  Processes& operator=(const Processes&) = delete;

  int rank() const;
  int size() const;
  bool leader() const { return rank() == 0; }
  // The bake's split over these processes; null when alone.
  Distribution* distribution();
  // Collective: ok when every process's `local` is; else the failure of the first failing
  // process (by rank), the same Status on every process.
  Status Agree(const Status& local);
  // Ends the whole job with `exit_code`: for a failure only this process met in the middle of a
  // bake, where the others are waiting for it in an exchange.
  [[noreturn]] void Abort(int exit_code);

  struct State;

 private:
  explicit Processes(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace prt
