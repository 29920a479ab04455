// A bake spread over several processes (MPI ranks, tools/processes.h): every process holds the whole
// scene and state, each ray stage splits its independent points into contiguous blocks, one per
// process, and gathers the results so that every process again holds all of them. The stages'
// decisions (refinement's queue, the fit's solve) then run identically everywhere. A point's
// result does not depend on who computes it, so the output is the same bits for any split.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace prt {

// Items [lo, hi) of a block.
struct Block {
  size_t lo = 0, hi = 0;
  size_t size() const { return hi - lo; }
};

// Process `rank`'s block of `count` items split `processes` ways in whole granules of `granule`
// items (a packet of points stays on one process): the first processes get one granule more when
// they do not divide evenly. Every process computes every block the same way.
inline Block BlockOf(size_t count, int rank, int processes, size_t granule = 1) {
  const size_t units = (count + granule - 1) / granule, p = size_t(processes), r = size_t(rank);
  const size_t base = units / p, extra = units % p;
  const size_t first = r * base + std::min(r, extra), last = first + base + (r < extra ? 1 : 0);
  return {std::min(count, first * granule), std::min(count, last * granule)};
}

class Distribution {
 public:
  virtual ~Distribution() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Collective (every process calls it, in the same order): `data` holds `count` items of
  // `item_bytes` each, of which this process has filled its BlockOf(count, rank, size, granule);
  // on return every item is filled everywhere.
  virtual void Gather(void* data, size_t count, size_t item_bytes, size_t granule) = 0;
  // Collective: the sum of `value` over the processes.
  virtual uint64_t Sum(uint64_t value) = 0;
  // Collective: `own` holds this process's items of BlockOf(count, rank, size), byte strings of
  // any length, in order; the first process gets all `count` items in order, the others none.
  virtual std::vector<std::vector<uint8_t>> GatherToFirst(std::vector<std::vector<uint8_t>> own,
                                                          size_t count) = 0;
  // What this process has received from the others so far, in how many exchanges, and the
  // seconds it spent in them (moving the bytes and waiting for the slowest process).
  struct Traffic {
    uint64_t exchanges = 0, bytes_received = 0;
    double seconds = 0;
  };
  virtual Traffic traffic() const = 0;
};

// This process's block of `count` items (all of them without a distribution).
inline Block OwnBlock(const Distribution* d, size_t count, size_t granule = 1) {
  return d ? BlockOf(count, d->rank(), d->size(), granule) : Block{0, count};
}

// The end of a stage that traced OwnBlock(d, count, granule) of its `count` items into `data`:
// every process gets every item, and the rays all processes cast (`cast`, this one's). Without a
// distribution the items are all here already.
inline uint64_t ShareResults(Distribution* d, void* data, size_t count, size_t item_bytes, size_t granule,
                             uint64_t cast) {
  if (!d) return cast;
  d->Gather(data, count, item_bytes, granule);
  return d->Sum(cast);
}

}  // namespace prt
