#include "tools/processes.h"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "pipeline/core/stopwatch.h"

#ifdef PRTBAKE_WITH_MPI
#include <mpi.h>
#endif

namespace prt {
namespace {

// The number of processes the launcher says it started, or 0 when none did.
int LaunchedProcesses() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (const char* v = std::getenv(name)) return std::max(1, std::atoi(v));
  if (std::getenv("PMIX_RANK") || std::getenv("PMI_RANK")) return 1;  // a launcher, size unknown
  return 0;
}

}  // namespace

#ifdef PRTBAKE_WITH_MPI

namespace {

class MpiDistribution final : public Distribution {
 public:
  MpiDistribution(int rank, int size) : rank_(rank), size_(size) {}
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  Traffic traffic() const override { return traffic_; }

  // Blocks of whole items: a contiguous datatype of item_bytes keeps the counts in items, so
  // they fit MPI's int counts for any array a process can hold.
  void Gather(void* data, size_t count, size_t item_bytes, size_t granule) override {
    if (count == 0) return;
    const Stopwatch clock;
    std::vector<int> counts(static_cast<size_t>(size_)), displacements(static_cast<size_t>(size_));
    for (int r = 0; r < size_; ++r) {
      const Block b = BlockOf(count, r, size_, granule);
      counts[size_t(r)] = int(b.size());
      displacements[size_t(r)] = int(b.lo);
    }
    MPI_Datatype item;
    MPI_Type_contiguous(int(item_bytes), MPI_BYTE, &item);
    MPI_Type_commit(&item);
    MPI_Allgatherv(MPI_IN_PLACE, 0, item, data, counts.data(), displacements.data(), item, MPI_COMM_WORLD);
    MPI_Type_free(&item);
    ++traffic_.exchanges;
    traffic_.bytes_received += uint64_t(count - size_t(counts[size_t(rank_)])) * item_bytes;
    traffic_.seconds += clock.Seconds();
  }

  // Item by item, point to point: a cluster's bytes fit MPI's int count where a whole block
  // might not, and messages between two processes arrive in the order they were sent.
  std::vector<std::vector<uint8_t>> GatherToFirst(std::vector<std::vector<uint8_t>> own,
                                                  size_t count) override {
    const Stopwatch clock;
    std::vector<std::vector<uint8_t>> all;
    if (rank_ != 0) {
      for (std::vector<uint8_t>& item : own)
        MPI_Send(item.data(), int(item.size()), MPI_BYTE, 0, 0, MPI_COMM_WORLD);
    } else {
      all = std::move(own);
      all.resize(count);
      for (int r = 1; r < size_; ++r) {
        const Block b = BlockOf(count, r, size_);
        for (size_t i = b.lo; i < b.hi; ++i) {
          MPI_Status status;
          MPI_Probe(r, 0, MPI_COMM_WORLD, &status);
          int bytes = 0;
          MPI_Get_count(&status, MPI_BYTE, &bytes);
          all[i].resize(size_t(bytes));
          MPI_Recv(all[i].data(), bytes, MPI_BYTE, r, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
          traffic_.bytes_received += uint64_t(bytes);
        }
      }
    }
    ++traffic_.exchanges;
    traffic_.seconds += clock.Seconds();
    return all;
  }

  uint64_t Sum(uint64_t value) override {
    const Stopwatch clock;
    uint64_t total = 0;
    MPI_Allreduce(&value, &total, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
    ++traffic_.exchanges;
    traffic_.bytes_received += 8 * uint64_t(size_ - 1);
    traffic_.seconds += clock.Seconds();
    return total;
  }

 private:
  int rank_, size_;
  Traffic traffic_;
};

}  // namespace

struct Processes::State {
  bool mpi = false;
  int rank = 0, size = 1;
  std::unique_ptr<MpiDistribution> distribution;
};

Result<std::unique_ptr<Processes>> Processes::Start(int* argc, char*** argv) {
  auto state = std::make_unique<State>();
  if (LaunchedProcesses() == 0) return std::unique_ptr<Processes>(new Processes(std::move(state)));
  // The ray stages exchange results from whichever worker thread runs them, one stage at a time.
  int provided = 0;
  if (MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided) != MPI_SUCCESS)
    return Internal("MPI_Init_thread failed");
  state->mpi = true;
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    return Unsupported("this MPI library cannot be called from more than one thread (MPI_THREAD_SERIALIZED)");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &state->rank);
  MPI_Comm_size(MPI_COMM_WORLD, &state->size);
  if (state->size > 1) state->distribution = std::make_unique<MpiDistribution>(state->rank, state->size);
  return std::unique_ptr<Processes>(new Processes(std::move(state)));
}

Processes::~Processes() {
  if (state_->mpi) MPI_Finalize();
}

Status Processes::Agree(const Status& local) {
  if (state_->size == 1) return local;
  int first = local.ok() ? state_->size : state_->rank;
  MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  if (first == state_->size) return Status::Ok();
  // The first failing process tells the others what it met.
  int code = int(local.code());
  std::string message = local.message();
  int length = int(message.size());
  MPI_Bcast(&code, 1, MPI_INT, first, MPI_COMM_WORLD);
  MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
  message.resize(size_t(length));
  MPI_Bcast(message.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
  return Status(StatusCode(code), message);
}

void Processes::Abort(int exit_code) {
  std::fflush(stderr);
  if (state_->mpi) MPI_Abort(MPI_COMM_WORLD, exit_code);
  std::_Exit(exit_code);
}

#else  // no MPI in this build

struct Processes::State {
  int rank = 0, size = 1;
};

Result<std::unique_ptr<Processes>> Processes::Start(int*, char***) {
  if (const int n = LaunchedProcesses(); n > 1)
    return Unsupported("started as one of " + std::to_string(n) +
                       " processes, but this prtbake was built without MPI (install libopenmpi-dev and "
                       "rebuild); each process would bake everything");
  return std::unique_ptr<Processes>(new Processes(std::make_unique<State>()));
}

Processes::~Processes() = default;

Status Processes::Agree(const Status& local) { return local; }

void Processes::Abort(int exit_code) {
  std::fflush(stderr);
  std::_Exit(exit_code);
}

#endif

Processes::Processes(std::unique_ptr<State> state) : state_(std::move(state)) {}
int Processes::rank() const { return state_->rank; }
int Processes::size() const { return state_->size; }
Distribution* Processes::distribution() {
#ifdef PRTBAKE_WITH_MPI
  return state_->distribution.get();
#else
  return nullptr;
#endif
}

}  // namespace prt
