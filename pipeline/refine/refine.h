// Adaptive refinement (Krivanek et al. 2004): a priority queue of triangles by error, worst
// first; each round pops a batch, splits it by conforming longest-edge bisection (bisection.h),
// traces the transfer of all new vertices in parallel, and rescores the touched triangles.
//
// The transfer of a new vertex is always ray traced (for the sampled estimator, the midpoint
// sample traced for scoring becomes the new vertex's transfer, bit for bit, but in a glossy bake),
// never interpolated.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "pipeline/refine/scoring.h"
#include "pipeline/transfer/transfer.h"

namespace prt {

// The queue's order.
enum class Priority : uint32_t {
  // The triangle's error alone (the paper's ordering). It keeps bisecting a discontinuity (a
  // contact line) down to min_edge, whose error never shrinks.
  kError = 0,
  // Error * sqrt(area / mean initial area). The RMS error over the surface falls by about
  // area * error^2 when a triangle is split, so this ordering spends the budget where it lowers
  // the RMS most. Tolerance always tests the unweighted error.
  kErrorArea = 1,
};
inline constexpr const char* kPriorityNames[] = {"error", "error-area"};
// The order called `name` (a kPriorityNames spelling); fails naming the choices.
Result<Priority> ParsePriority(std::string_view name);
const char* PriorityName(Priority priority);

// The default min_edge as a fraction of the scene's bounding-box diagonal: fine enough to follow a
// shadow edge to a few pixels in a full-scene view, coarse enough that a hard shadow cannot
// consume the budget at one spot.
inline constexpr double kDefaultMinEdgeFraction = 1e-3;
// The deepest RefineOptions::max_depth: a triangle's depth is kept in a byte.
inline constexpr int kMaxDepth = 60;

struct RefineOptions {
  size_t budget = 0;  // stop once the mesh has at least this many triangles, occluders' aside (0: no limit)
  double tolerance = 0;  // stop once every triangle's error is at most this (0: none); relative
                         // to the scene's largest |t| for every estimator
  Estimator estimator = Estimator::kSampled;
  bool uniform = false;  // purely geometric priority (triangle area): the uniform baseline
  // Triangles whose longest edge is shorter are not split (absolute length); empty:
  // kDefaultMinEdgeFraction times the scene's bounding-box diagonal.
  std::optional<double> min_edge;
  int max_depth = 16;  // triangles bisected this often are not split again (1 to kMaxDepth)
  Priority priority = Priority::kErrorArea;
  // Stop once the surface's RMS interpolation error, as the sampled estimator predicts it
  // (RefineStats::estimated_rms), is at most this (0: never); relative like the tolerance. Needs
  // the sampled estimator.
  double target_rms = 0;
};

// The RMS interpolation error over a triangle per unit of its sampled score (the sum of its edges'
// midpoint errors). Where t is locally quadratic, the linear interpolant's error at a point with
// barycentrics l is -4 sum_{i<j} l_i l_j e_ij, e_ij the signed error at edge ij's midpoint; over the
// triangle (l uniform on the simplex: E[l1^2 l2^2] = 1/90, E[l1^2 l2 l3] = 1/180) its RMS is 1.03 e
// when the three are equal (score 3e) and 0.42 e when one edge carries it all (score e), 0.34 to
// 0.42 of the score. Against --measure on three scenes it is 0.3-0.5 (docs/BENCHMARKS.md, "Bakes
// to a target error").
inline constexpr double kScoreToRms = 0.42;

// Why a refinement stopped.
enum class RefineStop : uint32_t {
  // Every triangle within the tolerance, or not splittable (min_edge, max_depth, refused); or, with
  // a target RMS, the triangles that cannot be split already hold more error than it.
  kNothingLeft = 0,
  kBudget = 1,
  kTarget = 2,  // RefineOptions::target_rms reached
};

// min_edge as refinement of `scene` uses it (the default resolved against its bounds).
double MinEdgeFor(const RefineOptions& options, const Scene& scene);

// Fails, naming the quantity, when an option is out of range (negative or NaN tolerance or
// min_edge, max_depth outside 1..kMaxDepth).
Status CheckRefineOptions(const RefineOptions& options);

struct RefineStats {
  size_t rounds = 0;
  size_t splits = 0;          // edge bisections
  size_t refused_splits = 0;  // refused by the exact orientation predicates
  size_t rays_cast = 0;       // new vertices plus midpoint samples
  size_t midpoint_samples = 0;
  size_t overshoot = 0;  // triangles beyond the budget
  double min_edge = 0;   // the one used (absolute)
  RefineStop stop = RefineStop::kNothingLeft;
  // With RefineOptions::target_rms: the RMS over the surface (occluders aside) of kScoreToRms times
  // each triangle's sampled score, at the end. A triangle that is not split again keeps the score
  // of the one it was cut from; one never scored (not splittable from the start) counts as 0.
  double estimated_rms = 0;
  double seconds_scoring = 0, seconds_splitting = 0, seconds_queue = 0, seconds_transfer = 0;
};

// A glossy bake's refinement scores each edge by the exit radiance of transfer and matrix together
// (scoring.h's GlossyEdgeError, with the edge's specular) and extends the matrices to the new
// vertices as it extends the transfer. Every matrix is traced on the rays of its point's transfer
// (matrix.h's TraceTransferAndMatrices), so it costs no rays of its own. A midpoint sample's matrix is
// scored as it is traced and not kept, so a new vertex is traced again, transfer and matrix, instead
// of taking its sample's values: one more trace per new vertex, against 136 floats (lmax 3) per sample
// held to the end.
struct GlossyRefinement {
  BrdfModel model = BrdfModel::kGgx;  // Phong or GGX
  // The specular of every vertex when the scene has none of its own (Scene::specular, which
  // otherwise gives each vertex's F0 and parameter).
  std::array<float, 3> f0 = {};
  float parameter = 0;  // Phong's exponent or GGX's roughness
  // In: every vertex's packed matrix (matrix.h's MatrixStride floats each); out: extended to the new
  // vertices.
  std::vector<float>* matrices = nullptr;
};

class Refiner;

// Refinement in two steps. The first, the connectivity (which triangles share each edge, which
// vertices share a position), reads only the mesh, so the bake builds it while Embree builds its
// BVH and the initial transfer is traced.
class Refinement {
 public:
  // Builds the connectivity of `scene`, which must outlive this object. Reads only positions and
  // triangles, which must not change before Run. Keeps its own copy of `options`.
  Refinement(const RefineOptions& options, Scene& scene);
  ~Refinement();
  // Refines the scene in place and extends `transfer` (which must hold every vertex's transfer) to
  // the new vertices, tracing as `call` says (its progress reports the refinement and the initial
  // midpoint samples) and, with `gather`, the total transfer through its bounces; with `glossy`,
  // scores and extends the matrices too. Call once. Deterministic: the same result for any thread
  // or process count.
  RefineStats Run(const TransferContext& ctx, Transfer& transfer, const StageCall& call = {},
                  const GatherSource* gather = nullptr, const GlossyRefinement* glossy = nullptr);
  // After Run: the transfer traced at the midpoint of vertices a and b (the sampled estimator's
  // cache), or null. Valid while this object lives.
  const float* MidpointSample(uint32_t a, uint32_t b) const;

 private:
  std::unique_ptr<Refiner> impl_;
};

// Both steps in one call: refines `scene` in place and extends `transfer` (which must hold every
// vertex's transfer) to the new vertices. Deterministic: the same result for any thread count.
RefineStats Refine(const TransferContext& ctx, const RefineOptions& options, Scene& scene, Transfer& transfer,
                   const StageCall& call = {});

}  // namespace prt
