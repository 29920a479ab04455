#include "pipeline/transfer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <numbers>
#include <vector>

#include "pipeline/sh.h"

namespace prt {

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
size_t PointTransfer(const TransferContext& ctx, const float position[3], const float normal[3],
                     const float albedo[3], float* out, std::span<float> weights) {
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  const int k = d.coeff_count();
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
  return cast;
}

size_t ComputeTransfer(const TransferContext& ctx, const Scene& scene, size_t first, Transfer& transfer,
                       const ProgressFn& progress) {
  const size_t count = scene.vertex_count();
  transfer.lmax = ctx.options.lmax;
  transfer.channels = ctx.channels;
  transfer.coeffs.resize(count * transfer.stride());
  std::atomic<size_t> rays{0}, done{0};
  constexpr size_t kChunk = 64;
  tbb::parallel_for(tbb::blocked_range<size_t>(first, count, kChunk),
                    [&](const tbb::blocked_range<size_t>& range) {
                      std::vector<float> weights(ctx.directions.size());
                      size_t cast = 0;
                      for (size_t v = range.begin(); v != range.end(); ++v) {
                        cast += PointTransfer(ctx, &scene.positions[3 * v], &scene.normals[3 * v],
                                              &scene.albedo[3 * v], transfer.vertex(v), weights);
                      }
                      rays += cast;
                      const size_t now = done += range.size();
                      if (progress) progress("transfer", now, count - first);
                    });
  return rays;
}

}  // namespace prt
