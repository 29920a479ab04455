#include "pipeline/transfer/bounce.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <numbers>
#include <string>

namespace prt {

// next[p] = (rho_p / pi) (4 pi / N) sum_j max(0, n_p.w_j) front(q_j) t_prev(q_j), in
// groups of kPacket neighbouring vertices, one packet per direction (as TracePoints).
size_t BouncePass(const TransferContext& ctx, const RayScene& rays, const Scene& scene,
                  const PointSectors& sectors, const Transfer& prev, std::vector<float>& next,
                  const ProgressFn& progress, const std::string& stage) {
  const size_t count = scene.vertex_count(), stride = prev.stride();
  next.resize(count * stride);
  const int coeffs = ctx.directions.coeff_count(), channels = ctx.channels;
  constexpr size_t kGroup = RayScene::kPacket, kChunk = 8;
  const size_t groups = (count + kGroup - 1) / kGroup;
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  std::atomic<size_t> cast_total{0}, done{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, groups, kChunk),
                    [&](const tbb::blocked_range<size_t>& range) {
                      std::vector<double> sum(kGroup * stride);
                      size_t cast = 0, points = 0;
                      for (size_t g = range.begin(); g != range.end(); ++g) {
                        const size_t lo = g * kGroup, hi = std::min(count, lo + kGroup);
                        std::fill(sum.begin(), sum.end(), 0.0);
                        SectorView view[kGroup] = {};
                        float base[kGroup][3] = {};
                        PacketBases(ctx, scene.positions, scene.normals, &sectors, lo, hi, view, base);
                        for (size_t j = 0; j < n; ++j) {
                          float origin[3][kGroup] = {}, dir[3][kGroup] = {}, cosine[kGroup] = {};
                          bool active[kGroup] = {}, any = false;
                          for (size_t i = 0; i < kGroup && lo + i < hi; ++i) {
                            const float* nv = &scene.normals[3 * (lo + i)];
                            cosine[i] = nv[0] * d.x[j] + nv[1] * d.y[j] + nv[2] * d.z[j];
                            active[i] = cosine[i] > 0;
                            any |= active[i];
                            if (active[i]) {
                              float o[3];
                              StepIntoSector(ctx, base[i], view[i], j, o);
                              for (int a = 0; a < 3; ++a) origin[a][i] = o[a];
                            }
                            dir[0][i] = d.x[j], dir[1][i] = d.y[j], dir[2][i] = d.z[j];
                          }
                          if (!any) continue;
                          Hit hits[kGroup];
                          rays.Intersect8(active, origin, dir, 0.0f, hits);
                          for (size_t i = 0; i < kGroup; ++i) {
                            cast += active[i];
                            if (!hits[i].hit()) continue;
                            const uint32_t* tri = &scene.triangles[3 * size_t(hits[i].triangle)];
                            const float b[3] = {1 - hits[i].u - hits[i].v, hits[i].u, hits[i].v};
                            float facing = 0;
                            for (int c = 0; c < 3; ++c)
                              for (int a = 0; a < 3; ++a)
                                facing += b[c] * scene.normals[3 * tri[c] + a] * dir[a][i];
                            if (facing >= 0) continue;  // the back of a surface
                            double* out = &sum[i * stride];
                            for (int c = 0; c < 3; ++c) {
                              const float w = cosine[i] * b[c];
                              const float* t = prev.vertex(tri[c]);
                              for (size_t r = 0; r < stride; ++r) out[r] += double(w) * t[r];
                            }
                          }
                        }
                        for (size_t v = lo; v < hi; ++v) {
                          const float* albedo = &scene.albedo[3 * v];
                          for (int c = 0; c < channels; ++c) {
                            const double scale = albedo[c] / std::numbers::pi * d.weight;
                            for (int k = 0; k < coeffs; ++k) {
                              const size_t r = size_t(c) * size_t(coeffs) + size_t(k);
                              next[v * stride + r] = float(scale * sum[(v - lo) * stride + r]);
                            }
                          }
                        }
                        points += hi - lo;
                      }
                      cast_total += cast;
                      const size_t now = done += points;
                      if (progress) progress(stage, now, count);
                    });
  return cast_total;
}

Result<BounceStats> AddBounces(const TransferContext& ctx, const RayScene& final_rays, const Scene& scene,
                               int bounces, Transfer& transfer, const ProgressFn& progress) {
  if (transfer.bounces)
    return InvalidInput("the transfer already holds " + std::to_string(transfer.bounces) +
                        " bounces; passes gather from the direct transfer");
  BounceStats stats;
  const PointSectors sectors = VertexSectors(scene, 0, ctx.ray_offset);
  Transfer prev = transfer;  // t^(k-1)
  std::vector<float> next;
  for (int k = 1; k <= bounces; ++k) {
    const auto begin = std::chrono::steady_clock::now();
    stats.rays.push_back(
        BouncePass(ctx, final_rays, scene, sectors, prev, next, progress, "bounce " + std::to_string(k)));
    double added = 0;
    for (size_t i = 0; i < transfer.coeffs.size(); ++i) transfer.coeffs[i] += next[i];
    for (size_t v = 0; v < scene.vertex_count(); ++v) added += next[v * transfer.stride()];
    stats.mean_added.push_back(added / double(std::max<size_t>(1, scene.vertex_count())));
    std::swap(prev.coeffs, next);
    stats.seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
  }
  transfer.bounces = bounces;
  return stats;
}

}  // namespace prt
