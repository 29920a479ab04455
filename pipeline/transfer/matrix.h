// The glossy transfer stage: per-vertex transfer matrices M_p, the map from the light's SH vector
// to the SH vector of the radiance arriving at p (prts/glossy.h says how a runtime applies them):
//   M_ij = integral Y_i(s) V'_p(s) Y_j(s) ds,  V' = visibility above the horizon, 1 below.
// Over the shared direction set, since the identity is the integral of Y_i Y_j over the sphere,
//   M ~= I - (4 pi / N) sum over occluded directions j above the horizon of Y(w_j) Y(w_j)^T,
// so an unoccluded vertex gets the identity exactly and only its blocked rays carry noise. The same
// origins (contact-robust), directions and determinism as the diffuse transfer (transfer.h); the
// matrix depends on geometry alone, so it is one grey matrix per vertex whatever the BRDF.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/core/scene.h"
#include "pipeline/transfer/context.h"
#include "pipeline/transfer/packets.h"
#include "pipeline/transfer/sectors.h"
#include "prts/glossy.h"

namespace prt {

// Floats per vertex of the packed symmetric matrices of `ctx` (prts/glossy.h's PackedIndex).
inline size_t MatrixStride(const TransferContext& ctx) { return PackedMatrixSize(ctx.options.lmax); }

// The transfer matrix at one surface point into out[MatrixStride(ctx)], one ray at a time: the
// slow path the packets are checked against. Returns the rays cast; `sectors` as for RayOrigin.
size_t PointMatrix(const TransferContext& ctx, const float position[3], const float normal[3], float* out,
                   SectorView sectors = {});

// The transfer matrices of `points` into out[MatrixStride(ctx) per point], through the packet driver:
// bit-identical to PointMatrix of each point. Returns the rays cast (by every process, when `call`
// distributes it). Unshadowed, every matrix is the identity and no ray is cast.
size_t TraceMatrices(const TransferContext& ctx, const PointSet& points, float* out,
                     const StageCall& call = {});

// The matrices of vertices [first, scene.vertex_count()) into `matrices` (resized to fit), from
// their contact-robust origins. Returns the rays cast.
size_t ComputeMatrices(const TransferContext& ctx, const Scene& scene, size_t first,
                       std::vector<float>& matrices, const StageCall& call = {});

}  // namespace prt
