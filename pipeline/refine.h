// Adaptive refinement (Krivanek et al. 2004): a priority queue of triangles by error, worst
// first; each round pops a batch, splits it by conforming longest-edge bisection (Rivara's LEPP:
// a triangle is bisected only across an edge that is the longest of every triangle on it, after
// refining along the longest-edge path), traces the transfer of all new vertices in parallel,
// and rescores the touched triangles.
//
// Connectivity is by position: vertex copies at one position (hard edges, seams between objects)
// count as the same corner, so a split reaches every copy and no crack opens. New vertices lie
// on their parent's flat triangle; normal and albedo are interpolated; their transfer is always
// ray traced (for the sampled estimator, the midpoint sample traced for scoring becomes the new
// vertex's transfer, bit for bit).
#pragma once

#include <cstdint>
#include <memory>

#include "pipeline/progress.h"
#include "pipeline/scoring.h"
#include "pipeline/transfer.h"

namespace prt {

struct RefineOptions {
  size_t budget = 0;     // stop once the mesh has at least this many triangles (0: no limit)
  double tolerance = 0;  // stop once every triangle's error is at most this (0: none); relative
                         // to the scene's largest |t| for every estimator
  Estimator estimator = Estimator::kSampled;
  bool uniform = false;  // purely geometric priority (triangle area): the uniform baseline
  double min_edge = 0;   // triangles whose longest edge is shorter are not split (absolute)
  int max_depth = 16;    // triangles bisected this often are not split again
  // Queue key = error * sqrt(area / mean initial area) instead of the error alone. The RMS error
  // over the surface falls by about area * error^2 when a triangle is split, so this ordering
  // spends the budget where it lowers the RMS most; the pure error (the paper's ordering) keeps
  // bisecting a discontinuity (a contact line) down to min_edge, whose error never shrinks.
  // Tolerance always tests the unweighted error.
  bool area_weighted = true;
};

struct RefineStats {
  size_t rounds = 0;
  size_t splits = 0;          // edge bisections
  size_t refused_splits = 0;  // refused by the exact orientation predicates
  size_t rays_cast = 0;       // new vertices plus midpoint samples
  size_t midpoint_samples = 0;
  size_t overshoot = 0;  // triangles beyond the budget
  double seconds_scoring = 0, seconds_splitting = 0, seconds_queue = 0, seconds_transfer = 0;
};

class Refiner;

// Refinement in two steps. The first, the connectivity (which triangles share each edge, which
// vertices share a position), reads only the mesh, so the bake builds it while Embree builds its
// BVH and the initial transfer is traced.
class Refinement {
 public:
  // Builds the connectivity of `scene`, which must outlive this object. Reads only positions and
  // triangles, which must not change before Run.
  Refinement(const RefineOptions& options, Scene& scene);
  ~Refinement();
  // Refines the scene in place and extends `transfer` (which must hold every vertex's transfer) to
  // the new vertices. Call once. Deterministic: the same result for any thread count.
  RefineStats Run(const TransferContext& ctx, Transfer& transfer, const ProgressFn& progress = {});

 private:
  std::unique_ptr<Refiner> impl_;
};

// Both steps in one call: refines `scene` in place and extends `transfer` (which must hold every
// vertex's transfer) to the new vertices. Deterministic: the same result for any thread count.
RefineStats Refine(const TransferContext& ctx, const RefineOptions& options, Scene& scene, Transfer& transfer,
                   const ProgressFn& progress = {});

}  // namespace prt
