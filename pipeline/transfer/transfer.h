// The transfer stage: per-vertex exit transfer t_p = (rho_p / pi) * integral V max(0, n.w) Y dw,
// estimated over one shared direction set (see directions.h), as a kernel of the packet driver
// (packets.h); PointTransfer is the same integral one ray at a time, the slow path the packets
// are checked against.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/core/scene.h"
#include "pipeline/transfer/context.h"
#include "pipeline/transfer/packets.h"
#include "pipeline/transfer/sectors.h"

namespace prt {

// The exit transfer from each direction's weight V_j max(0, n.w_j) (weights[ctx.directions.size()])
// and the albedo into out[ctx.stride()]; with `halves`, also halves[ctx.stride()] = A - B, A and B
// the same estimate from the even- and the odd-numbered directions alone. The projection every
// transfer kernel ends with.
void ProjectTransfer(const TransferContext& ctx, const float* weights, const float albedo[3], float* out,
                     float* halves = nullptr);

// Exit transfer at one surface point into out[ctx.stride()], with single rays; with `gather`, the
// total (one more reflection gathered from it, bounce.h). Returns the rays cast. `weights` is
// caller-owned scratch of directions.size() floats; `sectors` as for RayOrigin.
size_t PointTransfer(const TransferContext& ctx, const float position[3], const float normal[3],
                     const float albedo[3], float* out, std::span<float> weights, SectorView sectors = {},
                     const GatherSource* gather = nullptr);

// The exit transfer of `points` with albedo `albedo` (3 floats per point) into
// out[ctx.stride() per point], through the packet driver: bit-identical to PointTransfer of each
// point. With `gather`, the total transfer (PointTransfer's with the same source). Returns the
// rays cast (by every process, when `call` distributes it).
size_t TracePoints(const TransferContext& ctx, const PointSet& points, std::span<const float> albedo,
                   float* out, const StageCall& call = {}, const GatherSource* gather = nullptr);

// TracePoints, with each point's item 2 * ctx.stride() floats in `out`: its transfer (the same bits),
// then A - B, where A and B are the direct transfer estimated from the set's even- and odd-numbered
// directions alone. A - B is how far two independent half-size estimates disagree, which says how
// noisy the full estimate is (measure.h's ray noise); a gathered reflection is not in it.
size_t TracePointsWithHalves(const TransferContext& ctx, const PointSet& points,
                             std::span<const float> albedo, float* out, const StageCall& call = {},
                             const GatherSource* gather = nullptr);

// Vertices [first, scene.vertex_count()) of `scene` as points, with `sectors` (VertexSectors of the
// same first vertex), which must outlive the result.
inline PointSet VertexPoints(const Scene& scene, size_t first, const PointSectors& sectors) {
  return {std::span<const float>(scene.positions).subspan(3 * first),
          std::span<const float>(scene.normals).subspan(3 * first), &sectors};
}

// Computes the transfer of vertices [first, scene.vertex_count()) into transfer.coeffs (resized to
// fit), from their contact-robust origins; the result is the same for any thread count. Returns
// the rays cast.
size_t ComputeTransfer(const TransferContext& ctx, const Scene& scene, size_t first, Transfer& transfer,
                       const StageCall& call = {});

}  // namespace prt
