// The transfer stage: per-vertex exit transfer t_p = (rho_p / pi) * integral V max(0, n.w) Y dw,
// estimated over one shared direction set (see directions.h).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "pipeline/core/directions.h"
#include "pipeline/core/distribution.h"
#include "pipeline/core/progress.h"
#include "pipeline/core/scene.h"
#include "pipeline/transfer/raycast.h"
#include "prts/format.h"

namespace prt {

// Each value is the code META stores for it (FileTransferMode), and so has its name there.
enum class TransferMode : uint32_t {
  kUnshadowed = uint32_t(FileTransferMode::kUnshadowed),  // V = 1: no rays
  kShadowed = uint32_t(FileTransferMode::kShadowed),      // V from occlusion rays
};
// The mode called `name` (its kFileTransferModeNames spelling); fails naming the choices.
Result<TransferMode> ParseTransferMode(std::string_view name);
const char* TransferModeName(TransferMode mode);

// The rays per vertex a bake accepts.
inline constexpr int kMinRays = 16, kMaxRays = 1 << 20;

struct TransferOptions {
  int lmax = 3;     // 0 to kMaxLmax
  int rays = 1024;  // rays above the horizon per vertex; the direction set holds twice as many
  TransferMode mode = TransferMode::kShadowed;
  uint64_t seed = 1;
};

// Where rays start: contact-robust origins.
//
// A vertex's value should be the limit of its own surface's transfer as a point on its adjacent
// faces approaches it, because that is what the interpolation across those faces has to match.
// The vertex position itself can lie on another surface: a wall standing on a floor, two walls
// meeting in a corner. A ray from there (or from there moved along the normal only, which slides
// along the floor) hits the other surface at t = 0 in every direction, and the vertex turns black.
//
// So a ray starts at p + offset * n + s, where s moves the origin a little *into one of the
// point's adjacent faces*. A point's neighbourhood on its own surface is described by sectors
// (PointSectors): for a mesh vertex, one per incident face, weighted by the face's corner angle,
// pointing at the face's centroid; for a point on an edge (a midpoint sample, a vertex made by a
// split), the same for the faces a split there makes (two per triangle on the edge). Each
// direction j of the shared set starts in the sector its fixed number u_j in [0, 1) (the base-2
// radical inverse of j) falls into by cumulative weight. The estimate is therefore the average of the
// one-sided limits over a small disc around the point on its own surface:
//  - a wall vertex on a floor starts above the floor, so the floor blocks exactly the lower half
//    of its hemisphere (t0 = rho Y0 / 2, tested), and a wall vertex in a corner of two walls and
//    the floor keeps a quarter (t0 = rho Y0 / 4, tested);
//  - where the one-sided limits disagree (a floor vertex on the edge of a box's footprint: dark
//    under the box, half-lit outside) the value is their angle-weighted mean, the best single
//    value for the faces on both sides (docs/METHOD.md section 1);
//  - where nothing is near, every origin sees the same scene and the result is the same as from
//    p + offset * n (the furnace stays exact).
// The tangent step is at most offset / 2, and at most a quarter of the way to the sector's target
// point, so it stays inside the face however small it is; the normal step of `offset` then clears
// the face itself, and with it the faces next to it on a convex crease of up to 60 degrees.
//
// Points inside a triangle (measurement samples, the reference's pixels) have no sector: their
// origin is p + offset * n, the limit being the value at the point itself.
//
// The offset is kRayOffsetScale * (scene bounding-box diagonal): large enough to clear float
// rounding of the point's own triangles (positions carry ~1e-7 relative error), small enough not to
// step past a neighbouring surface. Rays are tested from t = 0 on.
inline constexpr float kRayOffsetScale = 1e-4f;

// Sectors of many points, flat: point i's are [begin[i], begin[i + 1]).
struct PointSectors {
  std::vector<uint32_t> begin = {0};
  std::vector<float> step;        // 3 per sector: the tangent step s into the sector
  std::vector<float> cumulative;  // per sector: the point's weight up to and including it; its last is 1

  size_t points() const { return begin.size() - 1; }
  // Appends a point's sector: the step into it (already scaled) and its weight (> 0).
  void Add(const float step_into[3], float weight);
  // Ends the current point (which may have no sector at all), normalising its weights.
  void EndPoint();
};

// The step into a sector from `p` towards `target`, for ray offset `offset`: along the direction to
// the target, offset / 2 long but no more than a quarter of the distance.
void SectorStep(const float p[3], const float target[3], float offset, float step[3]);

// One point's sectors (count 0: none).
struct SectorView {
  const float* step = nullptr;
  const float* cumulative = nullptr;
  uint32_t count = 0;
};
inline SectorView ViewOf(const PointSectors& s, size_t point) {
  const uint32_t b = s.begin[point];
  return {s.step.data() + 3 * size_t(b), s.cumulative.data() + b, s.begin[point + 1] - b};
}

// The sectors of vertices [first, scene.vertex_count()): one per incident face, towards its
// centroid, weighted by the corner angle.
PointSectors VertexSectors(const Scene& scene, size_t first, float offset);

// Appends to the current point of `sectors` the sector of the triangle (p, q, r) at its corner p:
// towards the centroid, weighted by the angle at p; nothing if that angle is 0.
void AddCornerSector(const float p[3], const float q[3], const float r[3], float offset,
                     PointSectors& sectors);

// The sectors of a point m on the edge (a, b), for the triangle (a, b, c) on it: the corners at m
// of the two triangles a split at m makes, (a, m, c) and (m, b, c), so that a midpoint sample has
// the sectors its vertex has right after the split.
void AddEdgeSectors(const float m[3], const float a[3], const float b[3], const float c[3], float offset,
                    PointSectors& sectors);

// Where a context that traces total transfer gathers its last reflection from (bounce.h):
// `through`, the transfer T^(N-1) of `scene`'s vertices (the direct transfer plus N - 1 bounce
// passes), and a RayScene over exactly `scene`'s triangles. A point's exit transfer is then its
// direct transfer plus the light one more reflection brings from `through` (PointGather), which
// by linearity is its transfer with N bounces.
struct GatherSource {
  const Scene* scene = nullptr;
  const RayScene* rays = nullptr;
  const Transfer* through = nullptr;
};

// Everything a transfer query needs, built once per bake and shared by every stage that traces
// transfer (initial, refinement, measurement, reference renders).
struct TransferContext {
  TransferOptions options;
  DirectionSet directions;
  const RayScene* rays = nullptr;  // required in shadowed mode
  float ray_offset = 0;
  int channels = 1;
  std::vector<float> sector_u;  // per direction: u_j, which picks the sector its ray starts in
  // Set: PointTransfer and TracePoints give the total transfer with this source's bounces
  // (refinement on the bounced transfer, its measurement, the reference); null: the direct one.
  const GatherSource* gather = nullptr;
  // Set: TracePoints, the bounce passes and the measurement trace this process's block of their
  // points and gather the rest from the other processes (core/distribution.h).
  Distribution* distribution = nullptr;
};

// The origin of the ray in direction j from the point (position, unit normal) with `sectors`.
void RayOrigin(const TransferContext& ctx, const float position[3], const float normal[3], SectorView sectors,
               size_t j, float origin[3]);

// The origin of direction j's ray from `base` (the point already moved along its normal by the
// ray offset): plus the step into the sector its u_j falls in, when the point has sectors.
void StepIntoSector(const TransferContext& ctx, const float base[3], const SectorView& sectors, size_t j,
                    float origin[3]);

// RayOrigin's first step for the points of a packet group (at most RayScene::kPacket): view[i] and
// base[i] of point points[i] are its sectors (none without `sectors`) and its position moved along
// its normal by the ray offset. Packet loops then call StepIntoSector per direction.
void PacketBases(const TransferContext& ctx, std::span<const float> positions, std::span<const float> normals,
                 const PointSectors* sectors, std::span<const uint32_t> points,
                 SectorView view[RayScene::kPacket], float base[RayScene::kPacket][3]);

// The points [0, count) in an order that keeps neighbours in space together: by the Morton code of
// their position on a 1024^3 grid over their bounds, ties by index. Packets of consecutive points
// in this order are coherent whatever order a batch arrives in.
std::vector<uint32_t> SpatialOrder(std::span<const float> positions);
// The order the packet loops (TracePoints, BouncePass) group points in: SpatialOrder, or the
// points as given in a distributed bake, whose blocks are index ranges of the results.
std::vector<uint32_t> PacketOrder(const TransferContext& ctx, std::span<const float> positions);

TransferContext MakeTransferContext(const TransferOptions& options, const Scene& scene, const RayScene* rays);

// 1 when every vertex's albedo is grey (r == g == b), else 3.
int ChannelCount(const Scene& scene);

// Exit transfer at one surface point into out[channels * coeff_count] (with ctx.gather, the total);
// returns the rays cast.
// `weights` is caller-owned scratch of directions.size() floats; `sectors` as for RayOrigin.
size_t PointTransfer(const TransferContext& ctx, const float position[3], const float normal[3],
                     const float albedo[3], float* out, std::span<float> weights, SectorView sectors = {});

// The exit transfer of a batch of points (3 floats each of position, unit normal and albedo; their
// sectors, or null for none) into out[channels * coeff_count per point], in parallel and in 8-ray
// packets, bit-identical to PointTransfer of each point. Returns the rays cast; reports progress
// under `stage`.
size_t TracePoints(const TransferContext& ctx, std::span<const float> positions,
                   std::span<const float> normals, std::span<const float> albedo, const PointSectors* sectors,
                   float* out, const ProgressFn& progress = {}, std::string_view stage = "transfer");

// Computes the transfer of vertices [first, scene.vertex_count()) into transfer.coeffs (resized to
// fit), in parallel; the result is the same for any thread count. Returns the rays cast.
size_t ComputeTransfer(const TransferContext& ctx, const Scene& scene, size_t first, Transfer& transfer,
                       const ProgressFn& progress = {});

}  // namespace prt
