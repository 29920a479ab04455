// The bake as one call: a task graph over the stages, run on the caller's TBB arena.
//
//   light ───────────────────────────────────────────────────────────────┐
//   bvh ──────────► transfer ──┐                                         │
//   connectivity ──────────────┴► refine ─► fit ──┬─► bounce ─┬──────────┴► measure ─► compress
//                                         │       └─► release │            (writes the .prts)
//                                         └─► final_bvh ──────┘ (bounces and renders trace the
//                                                                refined mesh)
// With refine_on_total, input_bounce (the input mesh's bounces, refinement's gather source) sits
// between transfer and refine, and direct (the final mesh's direct transfer) between refine and fit.
//
// Nodes that do not depend on each other run concurrently: the light's SH projection and
// refinement's connectivity (serial) run while Embree builds its BVH and the initial transfer is
// traced (both parallel), and the output is encoded and written while the BVH over the refined
// mesh is built and the refinement's state is freed. Inside the nodes, the work runs as parallel
// loops and pipelines on the same workers. A node that is not asked for (no refinement, point
// vertex values (no fit), no measurement, no output file) is left out of the graph; `fit` reuses
// refinement's midpoint samples, so the refinement's state is released after it. The output is the same for
// any thread count: every node is deterministic and reads only what its predecessors finished.
#pragma once

#include "pipeline/bake_options.h"

namespace prt {

// Fails, naming the quantity, when an option is out of range, before any work is done.
Status CheckBakeOptions(const BakeOptions& options);

// The coordinates a bake accepts: every |coordinate| at most kMaxCoordinate (beyond, float ray
// arithmetic and the scene's diagonal overflow), and a bounding cube of at least kMinExtent (below,
// the position grid cannot be represented: measured, a cube of edge 2e-7 fails and 2e-6 works).
inline constexpr double kMaxCoordinate = 1e15, kMinExtent = 1e-5;

// Fails, saying what and where, when `scene` cannot be baked into a file that reads back: no
// triangles, or coordinates outside the range above.
Status CheckScene(const Scene& scene);

// CheckBakeOptions, CheckScene (naming the input) and, with max_memory_bytes, the memory
// estimate: what RunBake refuses before any work. A distributed bake runs it on every process
// and agrees on the verdict before the first exchange.
Status CheckBake(const Scene& scene, const BakeOptions& options);

// Runs the graph above on `scene` after CheckBake. Fails with the
// first failing node's status; once a node has failed, every node not yet started skips its
// work (not only the failed node's successors).
Result<BakeResult> RunBake(Scene scene, const BakeOptions& options, const ProgressFn& progress = {});

// The bake's peak memory for `scene` (the input mesh) under `options`, modelled on measurements
// (docs/BENCHMARKS.md: `prtbench growth` and the 2.6M-triangle field, plain and refined): a fixed
// 64 MiB, the loader's ~200 bytes per input triangle, ~100 bytes per output vertex of mesh and BVH
// plus 4 per transfer coefficient and channel, ~600 bytes per vertex that refinement adds (edges,
// queue, sample cache), when refining ~220 bytes per input triangle for the connectivity and
// the initial scoring's midpoint samples, and for least-squares vertex values ~200 bytes per output
// triangle (edges, matrix) plus 8 per vertex and coefficient (the right-hand sides). It errs on the
// high side.
double EstimatedPeakBytes(const Scene& scene, const BakeOptions& options);

// The triangles a refinement of `scene` with `options` can reach: its budget, or with none what
// min_edge and max_depth allow.
size_t ReachableTriangles(const Scene& scene, const RefineOptions& options);

// This machine's physical memory.
double PhysicalMemoryBytes();

}  // namespace prt
