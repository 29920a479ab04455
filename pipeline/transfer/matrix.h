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

// Light bounced onto glossy receivers (a glossy bake with --bounces). A blocked direction s brings p
// the diffuse exit radiance of the surface q(s) it meets, l_c . t_q,c in channel c, with t_q the
// blocker's total transfer (its bounces included), interpolated across its triangle; a back face
// brings none (bounce.h). Projected onto SH that radiance is R_c l_c, with
//   R_c,ik = integral over the blocked s above the horizon of Y_i(s) t_q(s),c,k ds
//          ~= w sum_j Y_i(s_j) t_q(s_j),c,k   (w = 4 pi / N, the blocked directions j in order),
// which is neither symmetric (i indexes directions, k the light's coefficients) nor grey (the
// blockers' albedo colours it), so the matrix a runtime applies becomes M + R_c per channel
// (MatrixForm::per_channel, FORMAT.md's GLOS version 2).
//  - Included: every diffuse reflection the bake's passes hold, off every surface; a glossy
//    surface reflects its diffuse part (its t).
//  - Not included: light a glossy surface reflects specularly onto another (its exit radiance
//    depends on the view, which a transfer vector cannot hold), and bounced light below p's
//    horizon, which the kernel weighs zero (save Phong's unclipped lobe within ~1/sqrt(N) of
//    grazing).
// The form of a bounced bake's matrices.
inline MatrixForm BouncedForm(const TransferContext& ctx) { return {ctx.options.lmax, true, ctx.channels}; }

// R at one point into out[BouncedForm(ctx).floats()], one ray at a time, gathering from `source`
// (its rays and scene, `through` its total transfer): the slow path the packets are checked
// against. Returns the rays cast; `sectors` as for RayOrigin.
size_t PointBouncedLight(const TransferContext& ctx, const GatherSource& source, const float position[3],
                         const float normal[3], float* out, SectorView sectors = {});

// R of `points` into out[BouncedForm(ctx).floats() per point], through the packet driver:
// bit-identical to PointBouncedLight of each point. Returns the rays cast.
size_t TraceBouncedLight(const TransferContext& ctx, const GatherSource& source, const PointSet& points,
                         float* out, const StageCall& call = {});

// Adds `packed` (a symmetric matrix of lmax, packed) to each of `channels` full matrices at
// full[channels * (lmax+1)^4]: R_c becomes M + R_c.
void AddSymmetric(int lmax, int channels, const float* packed, float* full);

// TraceMatrices and TraceBouncedLight of `points`: M + R_c per point into
// out[BouncedForm(ctx).floats() per point], and the rays of each.
struct BouncedMatrixRays {
  size_t matrices = 0, bounced = 0;
};
BouncedMatrixRays TraceBouncedMatrices(const TransferContext& ctx, const GatherSource& source,
                                       const PointSet& points, float* out, const StageCall& call = {});

// Turns `matrices`, one packed symmetric matrix per vertex of `source.scene`, into the per-channel
// M + R_c of each, R gathered from `source`. Returns the rays cast.
size_t AddBouncedLight(const TransferContext& ctx, const GatherSource& source, std::vector<float>& matrices,
                       const StageCall& call = {});

}  // namespace prt
