// The glossy transfer stage: per-vertex transfer matrices M_p, the map from the light's SH vector
// to the SH vector of the radiance arriving at p (prts/glossy.h says how a runtime applies them):
//   M_ij = integral Y_i(s) V'_p(s) Y_j(s) ds,  V' = visibility above the horizon, c_p below it,
// with c_p the open share of the hemisphere. Why c: a runtime takes sum_i T_i k_i, the kernel k
// band-limited (P k), while the truth is the integral of V L K over the hemisphere. For a band-limited
// light the difference is
//   (1 - c) * integral_open L (K - P K)  +  c * integral_blocked L (P K - K)   (over the hemisphere),
// the kernel's truncation over the open directions weighted by the blocked share and the other way
// round: c = 1 below the horizon makes an open vertex exact and c = 0 a closed one (a wall of a closed
// room, which would otherwise see through itself the light behind it), and c in between weighs each
// side's truncation by the other's share, so neither grows with the side that dominates.
// Over the shared direction set, with A and B the sums of w Y Y^T over the open and the blocked
// directions above the horizon (w = 4 pi / N) and the identity the integral of Y_i Y_j over the sphere,
//   M ~= c I + (1 - c) A - c B,   c = open / (open + blocked) directions,
// so M_00 = c, an open vertex gets the identity exactly, and an unshadowed bake only identities. The
// same origins (contact-robust), directions and determinism as the diffuse transfer (transfer.h);
// the matrix depends on geometry alone, so it is one grey matrix per vertex whatever the BRDF.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "pipeline/core/scene.h"
#include "pipeline/transfer/context.h"
#include "pipeline/transfer/packets.h"
#include "pipeline/transfer/sectors.h"
#include "prts/glossy.h"

namespace prt {

// The BRDF `spec` names: lambert, phong:N (N in [0, 1e6]) or ggx:ROUGHNESS (in [0, 1]); fails
// naming the spellings.
Result<Brdf> ParseBrdf(std::string_view spec);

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

// TracePoints (without a gather source) and TraceMatrices of `points` over one set of rays: the same
// bits into transfer_out[ctx.stride() per point] and matrices_out[MatrixStride(ctx) per point], for
// the rays of one of them. Returns the rays cast.
size_t TraceTransferAndMatrices(const TransferContext& ctx, const PointSet& points,
                                std::span<const float> albedo, float* transfer_out, float* matrices_out,
                                const StageCall& call = {});

// The matrices of vertices [first, scene.vertex_count()) into `matrices` (resized to fit), from
// their contact-robust origins. Returns the rays cast.
size_t ComputeMatrices(const TransferContext& ctx, const Scene& scene, size_t first,
                       std::vector<float>& matrices, const StageCall& call = {});

// ComputeTransfer (transfer.h) and ComputeMatrices over one set of rays: the same bits of both.
size_t ComputeTransferAndMatrices(const TransferContext& ctx, const Scene& scene, size_t first,
                                  Transfer& transfer, std::vector<float>& matrices,
                                  const StageCall& call = {});

}  // namespace prt
