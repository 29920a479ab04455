#include "pipeline/transfer/transfer.h"

#include <cmath>
#include <numbers>
#include <vector>

#include "pipeline/transfer/bounce.h"

namespace prt {

// Monte Carlo over the shared set: T_k ~= (4 pi / N) sum_j V_j max(0, n.w_j) Y_k(w_j).
// First the per-direction weight V_j max(0, n.w_j) (casting rays only above the horizon), then a
// dense matrix-vector product with the precomputed SH table, whose inner loop over k vectorises:
// out = (albedo / pi) * sum_j weights[j] Y(w_j) * (4 pi / N), in double per coefficient (albedo 1 where
// the context leaves the receiver's out). Each half of the set weighs 2 * 4 pi / N, so that each is an
// estimate on its own.
void ProjectTransfer(const TransferContext& ctx, const float* weights, const float given_albedo[3],
                     float* out, float* halves) {
  const float* albedo = ctx.receiver_albedo ? given_albedo : kWhite;
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  const int k = d.coeff_count();
  double sum[ShCoeffCount(kMaxLmax)] = {}, difference[ShCoeffCount(kMaxLmax)] = {};
  for (size_t j = 0; j < n; ++j) {
    const float w = weights[j];
    if (w == 0) continue;
    const float* y = &d.sh[j * k];
    for (int q = 0; q < k; ++q) sum[q] += double(w) * y[q];
    if (!halves) continue;
    const double signed_w = j % 2 ? -double(w) : double(w);
    for (int q = 0; q < k; ++q) difference[q] += signed_w * y[q];
  }
  for (int c = 0; c < ctx.channels; ++c) {
    const double scale = albedo[c] / std::numbers::pi * d.weight;
    for (int q = 0; q < k; ++q) out[c * k + q] = float(scale * sum[q]);
    if (halves)
      for (int q = 0; q < k; ++q) halves[c * k + q] = float(2 * scale * difference[q]);
  }
}

namespace {

// The weight of direction j at a point whose normal makes `cosine` with it, before visibility.
inline float Horizon(float cosine) { return cosine > 0 ? cosine : 0.0f; }

// The transfer as a packet kernel: per lane, every direction's weight (zeroed where occluded), then
// the projection; with a gather source, each direction above the horizon also gathers the nearest
// hit's transfer, added after the projection as PointTransfer adds PointGather's.
class TransferKernel {
 public:
  struct Scratch {
    std::vector<float> weights;  // kLanes x directions
    std::vector<double> sum;     // kLanes x stride: the gathered light, with a gather source
    std::vector<float> gathered;
  };
  // With `halves`, each point's item is its transfer and then its halves' difference (Project).
  TransferKernel(const TransferContext& ctx, std::span<const float> albedo, float* out,
                 const GatherSource* gather, bool halves = false)
      : ctx_(ctx),
        albedo_(albedo),
        out_(out),
        gather_(gather),
        stride_(ctx.stride()),
        halves_(halves),
        item_(halves ? 2 * stride_ : stride_) {}
  size_t item_floats() const { return item_; }

  Scratch MakeScratch() const {
    Scratch s;
    s.weights.resize(PacketDirection::kLanes * ctx_.directions.size());
    if (gather_) s.sum.resize(PacketDirection::kLanes * stride_), s.gathered.resize(stride_);
    return s;
  }
  bool CastsRays() const { return shadowed_ || gather_; }
  void Begin(Scratch& s, std::span<const uint32_t>) const { std::fill(s.sum.begin(), s.sum.end(), 0.0); }
  void Direction(Scratch& s, PacketDirection& p) const {
    const size_t n = ctx_.directions.size();
    for (size_t i = 0; i < PacketDirection::kLanes; ++i) s.weights[i * n + p.j] = Horizon(p.cosine[i]);
    if (!p.any) return;
    if (shadowed_) {
      bool occluded[PacketDirection::kLanes];
      p.Occluded(*ctx_.rays, occluded);
      for (size_t i = 0; i < PacketDirection::kLanes; ++i)
        if (occluded[i]) s.weights[i * n + p.j] = 0;
    }
    if (gather_) {
      Hit hits[PacketDirection::kLanes];
      p.Intersect(*gather_->rays, hits);
      for (size_t i = 0; i < p.lanes; ++i) {
        const float ray[3] = {p.dir[0][i], p.dir[1][i], p.dir[2][i]};
        GatherHit(*gather_, hits[i], ray, p.cosine[i], &s.sum[i * stride_], !ctx_.receiver_albedo);
      }
    }
  }
  void Finish(Scratch& s, size_t lane, uint32_t point) const {
    float* out = out_ + size_t(point) * item_;
    const float* albedo = &albedo_[3 * size_t(point)];
    ProjectTransfer(ctx_, &s.weights[lane * ctx_.directions.size()], albedo, out,
                    halves_ ? out + stride_ : nullptr);
    if (!gather_) return;
    ScaleGathered(ctx_, albedo, &s.sum[lane * stride_], s.gathered.data());
    for (size_t r = 0; r < stride_; ++r) out[r] += s.gathered[r];
  }

 private:
  const TransferContext& ctx_;
  std::span<const float> albedo_;
  float* out_;
  const GatherSource* gather_;
  const size_t stride_;
  const bool halves_;
  const size_t item_;
  const bool shadowed_ = ctx_.options.mode == TransferMode::kShadowed;
};

}  // namespace

size_t PointTransfer(const TransferContext& ctx, const float position[3], const float normal[3],
                     const float albedo[3], float* out, std::span<float> weights, SectorView sectors,
                     const GatherSource* gather) {
  const DirectionSet& d = ctx.directions;
  const size_t n = d.size();
  size_t cast = 0;
  const bool shadowed = ctx.options.mode == TransferMode::kShadowed;
  for (size_t j = 0; j < n; ++j) {
    float w = Horizon(normal[0] * d.x[j] + normal[1] * d.y[j] + normal[2] * d.z[j]);
    if (w > 0 && shadowed) {
      const float dir[3] = {d.x[j], d.y[j], d.z[j]};
      float origin[3];
      RayOrigin(ctx, position, normal, sectors, j, origin);
      ++cast;
      if (ctx.rays->Occluded(origin, dir, 0.0f)) w = 0;
    }
    weights[j] = w;
  }
  ProjectTransfer(ctx, weights.data(), albedo, out);
  if (!gather) return cast;
  // Per-thread scratch for the gathered light.
  thread_local std::vector<float> gathered;
  thread_local std::vector<double> sum;
  gathered.resize(ctx.stride());
  sum.resize(ctx.stride());
  cast += PointGather(ctx, *gather, position, normal, albedo, gathered.data(), sum, sectors);
  for (size_t r = 0; r < gathered.size(); ++r) out[r] += gathered[r];
  return cast;
}

size_t TracePoints(const TransferContext& ctx, const PointSet& points, std::span<const float> albedo,
                   float* out, const StageCall& call, const GatherSource* gather) {
  return ForEachPacket(ctx, points, call, TransferKernel(ctx, albedo, out, gather), out,
                       ctx.stride() * sizeof(float));
}

size_t TracePointsWithHalves(const TransferContext& ctx, const PointSet& points,
                             std::span<const float> albedo, float* out, const StageCall& call,
                             const GatherSource* gather) {
  const TransferKernel kernel(ctx, albedo, out, gather, true);
  return ForEachPacket(ctx, points, call, kernel, out, kernel.item_floats() * sizeof(float));
}

size_t ComputeTransfer(const TransferContext& ctx, const Scene& scene, size_t first, Transfer& transfer,
                       const StageCall& call) {
  const size_t count = scene.vertex_count();
  transfer.lmax = ctx.options.lmax;
  transfer.channels = ctx.channels;
  transfer.coeffs.resize(count * transfer.stride());
  if (first >= count) return 0;
  const PointSectors sectors = VertexSectors(scene, first, ctx.ray_offset);
  return TracePoints(ctx, VertexPoints(scene, first, sectors),
                     std::span<const float>(scene.albedo).subspan(3 * first), transfer.vertex(first), call);
}

}  // namespace prt
