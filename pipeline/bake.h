// The bake as one call: a task graph over the stages, run on the caller's TBB arena.
//
//   bvh ──────────► transfer ──┐
//   connectivity ──────────────┴► refine ─┬─► compress (the caller's, e.g. writing the .prts file)
//                                         ├─► final bvh (for renders of the refined mesh)
//                                         └─► release (frees the refinement's edge map and caches)
//
// Nodes that do not depend on each other run concurrently: refinement's connectivity (serial) is
// built while Embree builds its BVH and the initial transfer is traced (both parallel), and the
// output is encoded and written while the BVH over the refined mesh is built and the
// refinement's state is freed. Inside the nodes, the work runs as parallel loops and pipelines on
// the same workers. The output is the same for any thread count: every node is deterministic and
// reads only what its predecessors finished.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/raycast.h"
#include "pipeline/refine.h"
#include "pipeline/transfer.h"

namespace prt {

struct BakeResult;

struct BakeOptions {
  TransferOptions transfer;
  std::optional<RefineOptions> refine;  // empty: keep the input mesh
  // Build `BakeResult::rays` over the final mesh (renders need its triangles). Off saves a BVH
  // build after refinement; the input surface's structure (`context.rays`) is always kept.
  bool final_rays = true;
  // The compression stage: called once with the final mesh and transfer, concurrently with the
  // final BVH build, so it must not read `rays`. An error fails the bake.
  std::function<Status(const BakeResult&)> compress;
};

// One node's run, in seconds since the bake began.
struct StageSpan {
  std::string stage;
  double start = 0, end = 0;
};

struct BakeResult {
  Scene scene;  // the final mesh
  Transfer transfer;
  // Over the input mesh. Refinement does not move the surface (new vertices lie on their
  // parents), so this answers every transfer query on the final mesh too.
  std::unique_ptr<RayScene> surface_rays;
  // Over the final mesh when `final_rays` (the same object as surface_rays when nothing was
  // refined), else null.
  const RayScene* rays = nullptr;
  TransferContext context;  // what traced the transfer (direction set, offset; surface_rays)
  size_t rays_cast = 0;     // initial transfer plus refinement (new vertices, midpoint samples)
  size_t initial_vertices = 0, initial_triangles = 0;
  RefineStats refine;
  std::map<std::string, double> seconds;  // per stage (inside refine: its parts)
  std::vector<StageSpan> timeline;        // every node of the graph, by start time
  double wall_seconds = 0;                // the whole graph

 private:
  friend Result<BakeResult> RunBake(Scene scene, const BakeOptions& options, const ProgressFn& progress);
  std::unique_ptr<RayScene> final_rays_;
};

// Runs the graph above on `scene`. Fails with the first failing node's status; once a node has
// failed, the nodes that have not started yet skip their work.
Result<BakeResult> RunBake(Scene scene, const BakeOptions& options, const ProgressFn& progress = {});

}  // namespace prt
