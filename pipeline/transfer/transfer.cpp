#include "pipeline/transfer/transfer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "pipeline/core/names.h"
#include "pipeline/core/sh.h"
#include "pipeline/transfer/bounce.h"

namespace prt {

Result<TransferMode> ParseTransferMode(std::string_view name) {
  PRT_ASSIGN_OR_RETURN(const uint32_t i, ParseName(kFileTransferModeNames, "transfer mode", name));
  return TransferMode(i);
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
  // u_j = the base-2 radical inverse of j (van der Corput). Not the golden ratio: the lattice turns
  // direction j by j golden angles, so frac(j / golden ratio) would tie a sector to an azimuth.
  // The radical inverse gives the u interval [k / 2^b, (k + 1) / 2^b) to the directions with
  // j = k' mod 2^b, every 2^b-th point of the lattice: each sector's directions are themselves
  // spread over the whole sphere, and its share tracks its weight.
  ctx.sector_u.resize(ctx.directions.size());
  for (size_t j = 0; j < ctx.sector_u.size(); ++j) {
    uint32_t bits = uint32_t(j);
    bits = (bits << 16) | (bits >> 16);
    bits = ((bits & 0x00ff00ffu) << 8) | ((bits & 0xff00ff00u) >> 8);
    bits = ((bits & 0x0f0f0f0fu) << 4) | ((bits & 0xf0f0f0f0u) >> 4);
    bits = ((bits & 0x33333333u) << 2) | ((bits & 0xccccccccu) >> 2);
    bits = ((bits & 0x55555555u) << 1) | ((bits & 0xaaaaaaaau) >> 1);
    ctx.sector_u[j] = float(double(bits) / 4294967296.0);
  }
  return ctx;
}

void PointSectors::Add(const float step_into[3], float weight) {
  step.insert(step.end(), step_into, step_into + 3);
  const float before = cumulative.size() > begin.back() ? cumulative.back() : 0.0f;
  cumulative.push_back(before + weight);
}

void PointSectors::EndPoint() {
  const uint32_t first = begin.back(), end = uint32_t(cumulative.size());
  if (end > first) {
    const float total = cumulative[end - 1];
    for (uint32_t s = first; s < end; ++s) cumulative[s] = total > 0 ? cumulative[s] / total : 1.0f;
    cumulative[end - 1] = 1.0f;
  }
  begin.push_back(end);
}

void SectorStep(const float p[3], const float target[3], float offset, float step[3]) {
  const float d[3] = {target[0] - p[0], target[1] - p[1], target[2] - p[2]};
  const float length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const float scale = length > 0 ? std::min(0.5f * offset, 0.25f * length) / length : 0.0f;
  for (int a = 0; a < 3; ++a) step[a] = d[a] * scale;
}

PointSectors VertexSectors(const Scene& scene, size_t first, float offset) {
  // Incident faces per vertex as CSR, filled in triangle order so the sectors are deterministic.
  const size_t vertices = scene.vertex_count(), points = vertices > first ? vertices - first : 0;
  std::vector<uint32_t> start(points + 1, 0);
  for (uint32_t v : scene.triangles)
    if (v >= first) ++start[v - first + 1];
  for (size_t i = 0; i < points; ++i) start[i + 1] += start[i];
  std::vector<uint32_t> face(start.back()), fill(start.begin(), start.end() - 1);
  for (size_t t = 0; t < scene.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k)
      if (const uint32_t v = scene.triangles[3 * t + k]; v >= first)
        face[fill[v - first]++] = uint32_t(t) * 3 + k;
  PointSectors s;
  s.begin.reserve(points + 1);
  s.step.reserve(3 * face.size());
  s.cumulative.reserve(face.size());
  for (size_t i = 0; i < points; ++i) {
    const float* p = &scene.positions[3 * (first + i)];
    for (uint32_t f = start[i]; f < start[i + 1]; ++f) {
      const size_t t = face[f] / 3;
      const int k = int(face[f] % 3);
      AddCornerSector(p, &scene.positions[3 * size_t(scene.triangles[3 * t + (k + 1) % 3])],
                      &scene.positions[3 * size_t(scene.triangles[3 * t + (k + 2) % 3])], offset, s);
    }
    s.EndPoint();
  }
  return s;
}

void AddCornerSector(const float p[3], const float q[3], const float r[3], float offset,
                     PointSectors& sectors) {
  double e1[3], e2[3], l1 = 0, l2 = 0, dot = 0;
  float centroid[3];
  for (int a = 0; a < 3; ++a) {
    e1[a] = double(q[a]) - p[a], e2[a] = double(r[a]) - p[a];
    l1 += e1[a] * e1[a], l2 += e2[a] * e2[a], dot += e1[a] * e2[a];
    centroid[a] = (p[a] + q[a] + r[a]) / 3;
  }
  const double angle = l1 > 0 && l2 > 0 ? std::acos(std::clamp(dot / std::sqrt(l1 * l2), -1.0, 1.0)) : 0.0;
  if (!(angle > 0)) return;
  float step[3];
  SectorStep(p, centroid, offset, step);
  sectors.Add(step, float(angle));
}

void AddEdgeSectors(const float m[3], const float a[3], const float b[3], const float c[3], float offset,
                    PointSectors& sectors) {
  AddCornerSector(m, c, a, offset, sectors);  // (a, m, c) at m
  AddCornerSector(m, b, c, offset, sectors);  // (m, b, c) at m
}

// RayOrigin and the packet loops all end here, so they give the same bits.
void StepIntoSector(const TransferContext& ctx, const float base[3], const SectorView& sectors, size_t j,
                    float origin[3]) {
  for (int a = 0; a < 3; ++a) origin[a] = base[a];
  if (sectors.count == 0) return;
  const float u = ctx.sector_u[j];
  uint32_t s = 0;
  while (s + 1 < sectors.count && sectors.cumulative[s] <= u) ++s;
  for (int a = 0; a < 3; ++a) origin[a] += sectors.step[3 * s + a];
}

void PacketBases(const TransferContext& ctx, std::span<const float> positions, std::span<const float> normals,
                 const PointSectors* sectors, std::span<const uint32_t> points,
                 SectorView view[RayScene::kPacket], float base[RayScene::kPacket][3]) {
  for (size_t i = 0; i < points.size(); ++i) {
    const size_t v = points[i];
    if (sectors) view[i] = ViewOf(*sectors, v);
    for (int a = 0; a < 3; ++a) base[i][a] = positions[3 * v + a] + ctx.ray_offset * normals[3 * v + a];
  }
}

std::vector<uint32_t> SpatialOrder(std::span<const float> positions) {
  const size_t count = positions.size() / 3;
  const Bounds b = ComputeBounds(positions);
  std::vector<uint64_t> key(count);  // Morton code << 32 | index: sorting it sorts by code, then index
  for (size_t v = 0; v < count; ++v) {
    uint64_t code = 0;
    uint32_t cell[3];
    for (int a = 0; a < 3; ++a) {
      const float extent = b.hi[a] - b.lo[a];
      const float t = extent > 0 ? (positions[3 * v + a] - b.lo[a]) / extent : 0.0f;
      cell[a] = uint32_t(std::clamp(t, 0.0f, 1.0f) * 1023.0f);
    }
    for (int bit = 9; bit >= 0; --bit)
      for (int a = 0; a < 3; ++a) code = code << 1 | ((cell[a] >> bit) & 1u);
    key[v] = code << 32 | v;
  }
  std::sort(key.begin(), key.end());
  std::vector<uint32_t> order(count);
  for (size_t i = 0; i < count; ++i) order[i] = uint32_t(key[i] & 0xffffffffu);
  return order;
}

std::vector<uint32_t> PacketOrder(const TransferContext& ctx, std::span<const float> positions) {
  if (!ctx.distribution) return SpatialOrder(positions);
  std::vector<uint32_t> order(positions.size() / 3);
  for (size_t i = 0; i < order.size(); ++i) order[i] = uint32_t(i);
  return order;
}

void RayOrigin(const TransferContext& ctx, const float position[3], const float normal[3], SectorView sectors,
               size_t j, float origin[3]) {
  float base[3];
  for (int a = 0; a < 3; ++a) base[a] = position[a] + ctx.ray_offset * normal[a];
  StepIntoSector(ctx, base, sectors, j, origin);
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

namespace {

// With a gather source, adds the light one more reflection brings from it to the point's `out`;
// returns the rays cast.
size_t AddGathered(const TransferContext& ctx, const float position[3], const float normal[3],
                   const float albedo[3], SectorView sectors, float* out) {
  if (!ctx.gather) return 0;
  thread_local std::vector<float> gathered;  // per-thread scratch
  thread_local std::vector<double> sum;
  const size_t stride = ctx.gather->through->stride();
  gathered.resize(stride);
  sum.resize(stride);
  const size_t cast = PointGather(ctx, *ctx.gather, position, normal, albedo, gathered.data(), sum, sectors);
  for (size_t r = 0; r < stride; ++r) out[r] += gathered[r];
  return cast;
}

}  // namespace

size_t PointTransfer(const TransferContext& ctx, const float position[3], const float normal[3],
                     const float albedo[3], float* out, std::span<float> weights, SectorView sectors) {
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  size_t cast = 0;
  const bool shadowed = ctx.options.mode == TransferMode::kShadowed;
  for (size_t j = 0; j < n; ++j) {
    const float c = normal[0] * d.x[j] + normal[1] * d.y[j] + normal[2] * d.z[j];
    float w = c > 0 ? c : 0.0f;
    if (w > 0 && shadowed) {
      const float dir[3] = {d.x[j], d.y[j], d.z[j]};
      float origin[3];
      RayOrigin(ctx, position, normal, sectors, j, origin);
      ++cast;
      if (ctx.rays->Occluded(origin, dir, 0.0f)) w = 0;
    }
    weights[j] = w;
  }
  Project(ctx, weights.data(), albedo, out);
  return cast + AddGathered(ctx, position, normal, albedo, sectors, out);
}

size_t TracePoints(const TransferContext& ctx, std::span<const float> positions,
                   std::span<const float> normals, std::span<const float> albedo, const PointSectors* sectors,
                   float* out, const ProgressFn& progress, std::string_view stage) {
  const size_t count = positions.size() / 3,
               stride = size_t(ctx.channels) * size_t(ctx.directions.coeff_count());
  std::atomic<size_t> rays{0}, done{0};
  // Points go in groups of kPacket neighbours in space (SpatialOrder). One direction for the whole
  // group is one Embree packet of parallel rays from nearby origins: coherent, so cheaper per ray
  // than single queries, and with the same answers (tested), so the grouping cannot change a result.
  // Distributed, this process traces its block of whole groups in batch order and gathers the rest
  // (the blocks are index ranges of `out`).
  constexpr size_t kGroup = RayScene::kPacket, kChunk = 8;  // groups per task
  const std::vector<uint32_t> order = PacketOrder(ctx, positions);
  const Block own = OwnBlock(ctx.distribution, count, kGroup);
  const size_t first_group = own.lo / kGroup, groups = (own.hi + kGroup - 1) / kGroup;
  const bool shadowed = ctx.options.mode == TransferMode::kShadowed;
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  tbb::parallel_for(
      tbb::blocked_range<size_t>(first_group, groups, kChunk), [&](const tbb::blocked_range<size_t>& range) {
        std::vector<float> weights(kGroup * n);
        size_t cast = 0, points = 0;
        for (size_t g = range.begin(); g != range.end(); ++g) {
          const size_t lo = g * kGroup, hi = std::min(count, lo + kGroup), lanes = hi - lo;
          const std::span<const uint32_t> point(&order[lo], lanes);
          float origin[3][kGroup] = {}, dir[3][kGroup] = {};
          bool active[kGroup], occluded[kGroup];
          // RayOrigin's two steps, the first once per point: the same bits.
          SectorView view[kGroup] = {};
          float base[kGroup][3] = {};
          PacketBases(ctx, positions, normals, sectors, point, view, base);
          for (size_t j = 0; j < n; ++j) {
            bool any = false;
            for (size_t i = 0; i < kGroup; ++i) {
              float w = 0;
              if (i < lanes) {
                const size_t v = point[i];
                const float c =
                    normals[3 * v] * d.x[j] + normals[3 * v + 1] * d.y[j] + normals[3 * v + 2] * d.z[j];
                w = c > 0 ? c : 0.0f;
              }
              weights[i * n + j] = w;
              active[i] = shadowed && w > 0;
              any |= active[i];
              if (active[i]) {
                float o[3];
                StepIntoSector(ctx, base[i], view[i], j, o);
                for (int a = 0; a < 3; ++a) origin[a][i] = o[a];
              }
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
          for (size_t i = 0; i < lanes; ++i) {
            const size_t v = point[i];
            Project(ctx, &weights[i * n], &albedo[3 * v], out + v * stride);
            cast += AddGathered(ctx, &positions[3 * v], &normals[3 * v], &albedo[3 * v], view[i],
                                out + v * stride);
          }
          points += lanes;
        }
        rays += cast;
        const size_t now = done += points;
        if (progress) progress(stage, now, own.size());
      });
  return ShareResults(ctx.distribution, out, count, stride * sizeof(float), kGroup, rays);
}

size_t ComputeTransfer(const TransferContext& ctx, const Scene& scene, size_t first, Transfer& transfer,
                       const ProgressFn& progress) {
  const size_t count = scene.vertex_count();
  transfer.lmax = ctx.options.lmax;
  transfer.channels = ctx.channels;
  transfer.coeffs.resize(count * transfer.stride());
  if (first >= count) return 0;
  const auto tail = [&](const std::vector<float>& a) { return std::span<const float>(a).subspan(3 * first); };
  const PointSectors sectors = VertexSectors(scene, first, ctx.ray_offset);
  return TracePoints(ctx, tail(scene.positions), tail(scene.normals), tail(scene.albedo), &sectors,
                     transfer.vertex(first), progress, "transfer");
}

}  // namespace prt
