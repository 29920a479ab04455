#include "pipeline/glossy.h"

#include <algorithm>
#include <numeric>
#include <vector>

#include "pipeline/transfer/matrix.h"
#include "pipeline/transfer/sectors.h"

namespace prt {
namespace {

// The matrices of `scene`'s vertices `points` (with their sectors from `all`) into out, one
// matrix of `floats` per point: M, plus R_c with `bounced`.
void TracePicked(const TransferContext& ctx, const Scene& scene, const PointSectors& all,
                 std::span<const uint32_t> points, const GatherSource* bounced, const StageCall& call,
                 std::vector<float>& out, StreamedMatrices& totals) {
  std::vector<float> positions(3 * points.size()), normals(3 * points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    std::copy_n(&scene.positions[3 * size_t(points[i])], 3, &positions[3 * i]);
    std::copy_n(&scene.normals[3 * size_t(points[i])], 3, &normals[3 * i]);
  }
  const PointSectors sectors = PickSectors(all, points);
  const PointSet set{positions, normals, &sectors};
  if (!bounced) {
    out.resize(points.size() * MatrixStride(ctx));
    totals.rays += TraceMatrices(ctx, set, out.data(), call);
    return;
  }
  out.resize(points.size() * BouncedForm(ctx).floats());
  const BouncedMatrixRays rays = TraceBouncedMatrices(ctx, *bounced, set, out.data(), call);
  totals.rays += rays.matrices;
  totals.bounced_rays += rays.bounced;
}

}  // namespace

StreamedMatrices StreamMatrices(const TransferContext& ctx, const Scene& scene, const GatherSource* bounced,
                                double target, const StageCall& call, size_t sample, size_t chunk) {
  StreamedMatrices out;
  const size_t n = scene.vertex_count();
  const size_t floats = bounced ? BouncedForm(ctx).floats() : MatrixStride(ctx);
  const size_t picked = std::clamp<size_t>(sample, 1, std::max<size_t>(1, n));
  const size_t total = n + picked;
  const PointSectors sectors = VertexSectors(scene, 0, ctx.ray_offset);
  std::vector<uint32_t> points(picked);
  for (size_t i = 0; i < picked; ++i) points[i] = uint32_t(i * (n / picked));
  std::vector<float> matrices;
  TracePicked(ctx, scene, sectors, points, bounced, PartCall(call, 0, total, call.label), matrices, out);
  out.cpca = ChooseCpca(matrices, floats, target);
  out.cpca.cluster.clear();
  out.cpca.weights.clear();
  CpcaSums sums;
  for (size_t first = 0; first < n; first += chunk) {
    points.resize(std::min(chunk, n - first));
    std::iota(points.begin(), points.end(), uint32_t(first));
    TracePicked(ctx, scene, sectors, points, bounced, PartCall(call, picked + first, total, call.label),
                matrices, out);
    const CpcaSums part = AppendProjected(out.cpca, matrices);
    sums.residual += part.residual, sums.norm += part.norm, sums.points += part.points;
  }
  out.relative_error = sums.error().relative();
  return out;
}

}  // namespace prt
