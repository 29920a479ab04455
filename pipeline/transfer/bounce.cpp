#include "pipeline/transfer/bounce.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <numbers>
#include <string>

namespace prt {

namespace {

// Adds to sum[stride] the previous pass's transfer at `hit` (interpolated at its barycentrics),
// weighted by `cosine` (n_p . w at the gathering point), unless the ray missed or reached the back
// of a surface.
void GatherHit(const Scene& scene, const Transfer& prev, const Hit& hit, const float dir[3], float cosine,
               double* sum) {
  if (!hit.hit()) return;
  const uint32_t* tri = &scene.triangles[3 * size_t(hit.triangle)];
  const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
  float facing = 0;
  for (int c = 0; c < 3; ++c)
    for (int a = 0; a < 3; ++a) facing += b[c] * scene.normals[3 * tri[c] + a] * dir[a];
  if (facing >= 0) return;  // the back of a surface
  const size_t stride = prev.stride();
  for (int c = 0; c < 3; ++c) {
    const float w = cosine * b[c];
    const float* t = prev.vertex(tri[c]);
    for (size_t r = 0; r < stride; ++r) sum[r] += double(w) * t[r];
  }
}

// out = (rho / pi) (4 pi / N) sum, channel c scaled by albedo[c].
void ScaleGathered(const TransferContext& ctx, const float albedo[3], const double* sum, float* out) {
  const int coeffs = ctx.directions.coeff_count();
  for (int c = 0; c < ctx.channels; ++c) {
    const double scale = albedo[c] / std::numbers::pi * ctx.directions.weight;
    for (int k = 0; k < coeffs; ++k) {
      const size_t r = size_t(c) * size_t(coeffs) + size_t(k);
      out[r] = float(scale * sum[r]);
    }
  }
}

}  // namespace

// next[p] = (rho_p / pi) (4 pi / N) sum_j max(0, n_p.w_j) front(q_j) t_prev(q_j), in
// groups of kPacket neighbouring vertices (PacketOrder), one packet per direction (as TracePoints).
size_t BouncePass(const TransferContext& ctx, const RayScene& rays, const Scene& scene,
                  const PointSectors& sectors, const Transfer& prev, std::vector<float>& next,
                  const ProgressFn& progress, const std::string& stage) {
  const size_t count = scene.vertex_count(), stride = prev.stride();
  next.resize(count * stride);
  constexpr size_t kGroup = RayScene::kPacket, kChunk = 8;
  const Block own = OwnBlock(ctx.distribution, count, kGroup);
  const size_t first_group = own.lo / kGroup, groups = (own.hi + kGroup - 1) / kGroup;
  const std::vector<uint32_t> order = PacketOrder(ctx, scene.positions);
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  std::atomic<size_t> cast_total{0}, done{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(first_group, groups, kChunk),
                    [&](const tbb::blocked_range<size_t>& range) {
                      std::vector<double> sum(kGroup * stride);
                      size_t cast = 0, points = 0;
                      for (size_t g = range.begin(); g != range.end(); ++g) {
                        const size_t lo = g * kGroup, hi = std::min(count, lo + kGroup), lanes = hi - lo;
                        const std::span<const uint32_t> point(&order[lo], lanes);
                        std::fill(sum.begin(), sum.end(), 0.0);
                        SectorView view[kGroup] = {};
                        float base[kGroup][3] = {};
                        PacketBases(ctx, scene.positions, scene.normals, &sectors, point, view, base);
                        for (size_t j = 0; j < n; ++j) {
                          float origin[3][kGroup] = {}, dir[3][kGroup] = {}, cosine[kGroup] = {};
                          bool active[kGroup] = {}, any = false;
                          for (size_t i = 0; i < lanes; ++i) {
                            const float* nv = &scene.normals[3 * size_t(point[i])];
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
                            const float ray[3] = {dir[0][i], dir[1][i], dir[2][i]};
                            GatherHit(scene, prev, hits[i], ray, cosine[i], &sum[i * stride]);
                          }
                        }
                        for (size_t i = 0; i < lanes; ++i)
                          ScaleGathered(ctx, &scene.albedo[3 * size_t(point[i])], &sum[i * stride],
                                        &next[point[i] * stride]);
                        points += lanes;
                      }
                      cast_total += cast;
                      const size_t now = done += points;
                      if (progress) progress(stage, now, own.size());
                    });
  return ShareResults(ctx.distribution, next.data(), count, stride * sizeof(float), kGroup, cast_total);
}

size_t PointGather(const TransferContext& ctx, const GatherSource& source, const float position[3],
                   const float normal[3], const float albedo[3], float* out, std::span<double> sum,
                   SectorView sectors) {
  const DirectionSet& d = ctx.directions;
  std::fill(sum.begin(), sum.end(), 0.0);
  size_t cast = 0;
  for (size_t j = 0; j < d.size(); ++j) {
    const float cosine = normal[0] * d.x[j] + normal[1] * d.y[j] + normal[2] * d.z[j];
    if (!(cosine > 0)) continue;
    const float dir[3] = {d.x[j], d.y[j], d.z[j]};
    float origin[3];
    RayOrigin(ctx, position, normal, sectors, j, origin);
    ++cast;
    GatherHit(*source.scene, *source.through, source.rays->Intersect(origin, dir, 0.0f), dir, cosine,
              sum.data());
  }
  ScaleGathered(ctx, albedo, sum.data(), out);
  return cast;
}

Result<BounceStats> AddBounces(const TransferContext& ctx, const RayScene& final_rays, const Scene& scene,
                               int bounces, Transfer& transfer, const ProgressFn& progress,
                               Transfer* through) {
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
    if (through && k == bounces) *through = transfer;
    for (size_t i = 0; i < transfer.coeffs.size(); ++i) transfer.coeffs[i] += next[i];
    for (size_t v = 0; v < scene.vertex_count(); ++v) added += next[v * transfer.stride()];
    stats.mean_added.push_back(added / double(std::max<size_t>(1, scene.vertex_count())));
    std::swap(prev.coeffs, next);
    stats.seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
  }
  if (through && bounces == 0) *through = transfer;
  transfer.bounces = bounces;
  if (through) through->bounces = std::max(0, bounces - 1);
  return stats;
}

}  // namespace prt
