// The bake as one call: ray-casting structure, initial transfer (and, with refinement, scoring
// and batched splits). The CLI loads the scene, calls RunBake, and writes what the user asked for.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "pipeline/raycast.h"
#include "pipeline/refine.h"
#include "pipeline/transfer.h"

namespace prt {

struct BakeOptions {
  TransferOptions transfer;
  std::optional<RefineOptions> refine;  // empty: keep the input mesh
};

struct BakeResult {
  Scene scene;  // the final mesh
  Transfer transfer;
  std::unique_ptr<RayScene> rays;  // over the final mesh, for rendering and measuring
  TransferContext context;         // what traced the transfer (direction set, offset)
  size_t rays_cast = 0;            // initial transfer plus refinement (new vertices, midpoint samples)
  size_t initial_vertices = 0, initial_triangles = 0;
  RefineStats refine;
  std::map<std::string, double> seconds;  // per stage
};

Result<BakeResult> RunBake(Scene scene, const BakeOptions& options, const ProgressFn& progress = {});

}  // namespace prt
