#include "pipeline/transfer/matrix.h"

#include <vector>

namespace prt {
namespace {

// out = I - weight * sum_j blocked[j] Y(w_j) Y(w_j)^T, packed, accumulated in double.
void ProjectBlocked(const TransferContext& ctx, const uint8_t* blocked, float* out) {
  const DirectionSet& d = ctx.directions;
  const size_t k = size_t(d.coeff_count()), packed = PackedMatrixSize(ctx.options.lmax);
  std::vector<double> sum(packed, 0.0);
  for (size_t j = 0; j < d.size(); ++j) {
    if (!blocked[j]) continue;
    const float* y = &d.sh[j * k];
    size_t at = 0;
    for (size_t a = 0; a < k; ++a)
      for (size_t b = a; b < k; ++b) sum[at++] += double(y[a]) * y[b];
  }
  for (size_t a = 0; a < k; ++a)
    for (size_t b = a; b < k; ++b) {
      const size_t at = PackedIndex(a, b, k);
      out[at] = float((a == b ? 1.0 : 0.0) - d.weight * sum[at]);
    }
}

// The matrices as a packet kernel: which directions each lane finds blocked, then the projection.
class MatrixKernel {
 public:
  struct Scratch {
    std::vector<uint8_t> blocked;  // kLanes x directions
  };
  MatrixKernel(const TransferContext& ctx, float* out) : ctx_(ctx), out_(out) {}
  Scratch MakeScratch() const {
    return {std::vector<uint8_t>(PacketDirection::kLanes * ctx_.directions.size())};
  }
  bool CastsRays() const { return ctx_.options.mode == TransferMode::kShadowed; }
  void Begin(Scratch& s, std::span<const uint32_t>) const {
    std::fill(s.blocked.begin(), s.blocked.end(), 0);
  }
  void Direction(Scratch& s, PacketDirection& p) const {
    if (!p.any) return;
    bool occluded[PacketDirection::kLanes];
    p.Occluded(*ctx_.rays, occluded);
    const size_t n = ctx_.directions.size();
    for (size_t i = 0; i < PacketDirection::kLanes; ++i) s.blocked[i * n + p.j] = p.active[i] && occluded[i];
  }
  void Finish(Scratch& s, size_t lane, uint32_t point) const {
    ProjectBlocked(ctx_, &s.blocked[lane * ctx_.directions.size()],
                   out_ + size_t(point) * MatrixStride(ctx_));
  }

 private:
  const TransferContext& ctx_;
  float* out_;
};

}  // namespace

size_t PointMatrix(const TransferContext& ctx, const float position[3], const float normal[3], float* out,
                   SectorView sectors) {
  const DirectionSet& d = ctx.directions;
  std::vector<uint8_t> blocked(d.size(), 0);
  size_t cast = 0;
  if (ctx.options.mode == TransferMode::kShadowed)
    for (size_t j = 0; j < d.size(); ++j) {
      if (!(normal[0] * d.x[j] + normal[1] * d.y[j] + normal[2] * d.z[j] > 0)) continue;
      const float dir[3] = {d.x[j], d.y[j], d.z[j]};
      float origin[3];
      RayOrigin(ctx, position, normal, sectors, j, origin);
      ++cast;
      blocked[j] = ctx.rays->Occluded(origin, dir, 0.0f);
    }
  ProjectBlocked(ctx, blocked.data(), out);
  return cast;
}

size_t TraceMatrices(const TransferContext& ctx, const PointSet& points, float* out, const StageCall& call) {
  return ForEachPacket(ctx, points, call, MatrixKernel(ctx, out), out, MatrixStride(ctx) * sizeof(float));
}

size_t ComputeMatrices(const TransferContext& ctx, const Scene& scene, size_t first,
                       std::vector<float>& matrices, const StageCall& call) {
  const size_t count = scene.vertex_count(), stride = MatrixStride(ctx);
  matrices.resize(count * stride);
  if (first >= count) return 0;
  const auto tail = [&](const std::vector<float>& a) { return std::span<const float>(a).subspan(3 * first); };
  const PointSectors sectors = VertexSectors(scene, first, ctx.ray_offset);
  return TraceMatrices(ctx, {tail(scene.positions), tail(scene.normals), &sectors}, &matrices[first * stride],
                       call);
}

}  // namespace prt
