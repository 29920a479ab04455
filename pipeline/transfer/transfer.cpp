#include "pipeline/transfer/transfer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <numbers>
#include <string>
#include <vector>

#include "pipeline/core/sh.h"

namespace prt {

Result<TransferMode> ParseTransferMode(std::string_view name) {
  for (TransferMode m : {TransferMode::kUnshadowed, TransferMode::kShadowed})
    if (name == TransferModeName(m)) return m;
  return InvalidInput("transfer mode '" + std::string(name) + "': expected unshadowed or shadowed");
}

const char* TransferModeName(TransferMode mode) { return TransferModeName(FileTransferMode(uint32_t(mode))); }

int ChannelCount(const Scene& scene) {
  for (size_t i = 0; i < scene.albedo.size(); i += 3)
    if (scene.albedo[i] != scene.albedo[i + 1] || scene.albedo[i] != scene.albedo[i + 2]) return 3;
  return 1;
}

TransferContext MakeTransferContext(const TransferOptions& options, const Scene& scene,
                                    const RayScene* rays) {
  TransferContext ctx;
  ctx.options = options;
  ctx.directions = MakeDirectionSet(2 * options.rays, options.lmax, options.seed);
  ctx.rays = rays;
  ctx.ray_offset = kRayOffsetScale * ComputeBounds(scene.positions).diagonal();
  ctx.channels = ChannelCount(scene);
  return ctx;
}

// Monte Carlo over the shared set: T_k ~= (4 pi / N) sum_j V_j max(0, n.w_j) Y_k(w_j).
// First the per-direction weight V_j max(0, n.w_j) (casting rays only above the horizon), then a
// dense matrix-vector product with the precomputed SH table, whose inner loop over k vectorises.
namespace {

// out = (albedo / pi) * sum_j weights[j] Y(w_j) * (4 pi / N), in double per coefficient.
void Project(const TransferContext& ctx, const float* weights, const float albedo[3], float* out) {
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  const int k = d.coeff_count();
  double sum[64] = {};
  for (size_t j = 0; j < n; ++j) {
    const float w = weights[j];
    if (w == 0) continue;
    const float* y = &d.sh[j * k];
    for (int q = 0; q < k; ++q) sum[q] += double(w) * y[q];
  }
  for (int c = 0; c < ctx.channels; ++c) {
    const double scale = albedo[c] / std::numbers::pi * d.weight;
    for (int q = 0; q < k; ++q) out[c * k + q] = float(scale * sum[q]);
  }
}

}  // namespace

size_t PointTransfer(const TransferContext& ctx, const float position[3], const float normal[3],
                     const float albedo[3], float* out, std::span<float> weights) {
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  size_t cast = 0;
  const bool shadowed = ctx.options.mode == TransferMode::kShadowed;
  const float origin[3] = {position[0] + ctx.ray_offset * normal[0], position[1] + ctx.ray_offset * normal[1],
                           position[2] + ctx.ray_offset * normal[2]};
  for (size_t j = 0; j < n; ++j) {
    const float c = normal[0] * d.x[j] + normal[1] * d.y[j] + normal[2] * d.z[j];
    float w = c > 0 ? c : 0.0f;
    if (w > 0 && shadowed) {
      const float dir[3] = {d.x[j], d.y[j], d.z[j]};
      ++cast;
      if (ctx.rays->Occluded(origin, dir, 0.0f)) w = 0;
    }
    weights[j] = w;
  }
  Project(ctx, weights.data(), albedo, out);
  return cast;
}

size_t TracePoints(const TransferContext& ctx, std::span<const float> positions,
                   std::span<const float> normals, std::span<const float> albedo, float* out,
                   const ProgressFn& progress, std::string_view stage) {
  const size_t count = positions.size() / 3,
               stride = size_t(ctx.channels) * size_t(ctx.directions.coeff_count());
  std::atomic<size_t> rays{0}, done{0};
  // Points go in groups of kPacket neighbours in batch order. One direction for the whole group is
  // one Embree packet of parallel rays from nearby origins: coherent, so cheaper per ray than
  // single queries, and with the same answers (tested), so the grouping cannot change a result.
  constexpr size_t kGroup = RayScene::kPacket, kChunk = 8;  // groups per task
  const size_t groups = (count + kGroup - 1) / kGroup;
  const bool shadowed = ctx.options.mode == TransferMode::kShadowed;
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, groups, kChunk), [&](const tbb::blocked_range<size_t>& range) {
        std::vector<float> weights(kGroup * n);
        size_t cast = 0, points = 0;
        for (size_t g = range.begin(); g != range.end(); ++g) {
          const size_t lo = g * kGroup, hi = std::min(count, lo + kGroup);
          float origin[3][kGroup] = {}, dir[3][kGroup] = {};
          bool active[kGroup], occluded[kGroup];
          for (size_t v = lo; v < hi; ++v)
            for (int a = 0; a < 3; ++a)
              origin[a][v - lo] = positions[3 * v + a] + ctx.ray_offset * normals[3 * v + a];
          for (size_t j = 0; j < n; ++j) {
            bool any = false;
            for (size_t i = 0; i < kGroup; ++i) {
              const size_t v = lo + i;
              float w = 0;
              if (v < hi) {
                const float c =
                    normals[3 * v] * d.x[j] + normals[3 * v + 1] * d.y[j] + normals[3 * v + 2] * d.z[j];
                w = c > 0 ? c : 0.0f;
              }
              weights[i * n + j] = w;
              active[i] = shadowed && w > 0;
              any |= active[i];
              dir[0][i] = d.x[j];
              dir[1][i] = d.y[j];
              dir[2][i] = d.z[j];
            }
            if (!any) continue;
            ctx.rays->Occluded8(active, origin, dir, 0.0f, occluded);
            for (size_t i = 0; i < kGroup; ++i) {
              cast += active[i];
              if (occluded[i]) weights[i * n + j] = 0;
            }
          }
          for (size_t v = lo; v < hi; ++v)
            Project(ctx, &weights[(v - lo) * n], &albedo[3 * v], out + v * stride);
          points += hi - lo;
        }
        rays += cast;
        const size_t now = done += points;
        if (progress) progress(stage, now, count);
      });
  return rays;
}

size_t ComputeTransfer(const TransferContext& ctx, const Scene& scene, size_t first, Transfer& transfer,
                       const ProgressFn& progress) {
  const size_t count = scene.vertex_count();
  transfer.lmax = ctx.options.lmax;
  transfer.channels = ctx.channels;
  transfer.coeffs.resize(count * transfer.stride());
  if (first >= count) return 0;
  const auto tail = [&](const std::vector<float>& a) { return std::span<const float>(a).subspan(3 * first); };
  return TracePoints(ctx, tail(scene.positions), tail(scene.normals), tail(scene.albedo),
                     transfer.vertex(first), progress, "transfer");
}

}  // namespace prt
