#include "pipeline/transfer/bounce.h"

#include <algorithm>
#include <numbers>
#include <string>

#include "pipeline/core/stopwatch.h"

namespace prt {

bool GatherHit(const GatherSource& source, const Hit& hit, const float dir[3], float cosine, double* sum,
               bool reflectance) {
  if (!hit.hit()) return false;
  const Scene& scene = *source.scene;
  const uint32_t* tri = &scene.triangles[3 * size_t(hit.triangle)];
  const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
  float facing = 0;
  for (int c = 0; c < 3; ++c)
    for (int a = 0; a < 3; ++a) facing += b[c] * scene.normals[3 * tri[c] + a] * dir[a];
  if (facing >= 0) return false;  // the back of a surface
  const size_t stride = source.through->stride(), coeffs = size_t(source.through->coeff_count());
  for (int c = 0; c < 3; ++c) {
    const float w = cosine * b[c];
    const float* t = source.through->vertex(tri[c]);
    if (!reflectance) {
      for (size_t r = 0; r < stride; ++r) sum[r] += double(w) * t[r];
      continue;
    }
    const float* rho = &scene.albedo[3 * size_t(tri[c])];
    for (size_t r = 0; r < stride; ++r) sum[r] += double(w * rho[r / coeffs]) * t[r];
  }
  return true;
}

void ScaleGathered(const TransferContext& ctx, const float given_albedo[3], const double* sum, float* out) {
  const float* albedo = ctx.receiver_albedo ? given_albedo : kWhite;
  const int coeffs = ctx.directions.coeff_count();
  for (int c = 0; c < ctx.channels; ++c) {
    const double scale = albedo[c] / std::numbers::pi * ctx.directions.weight;
    for (int k = 0; k < coeffs; ++k) {
      const size_t r = size_t(c) * size_t(coeffs) + size_t(k);
      out[r] = float(scale * sum[r]);
    }
  }
}

namespace {

// A bounce pass as a packet kernel: next[p] = (rho_p / pi) (4 pi / N) sum_j max(0, n_p.w_j)
// front(q_j) t_prev(q_j), each lane's sum in direction order.
class BounceKernel {
 public:
  using Scratch = std::vector<double>;  // kLanes x stride
  BounceKernel(const TransferContext& ctx, const GatherSource& source, float* next)
      : ctx_(ctx), source_(source), next_(next), stride_(source.through->stride()) {}

  Scratch MakeScratch() const { return Scratch(PacketDirection::kLanes * stride_); }
  bool CastsRays() const { return true; }
  void Begin(Scratch& sum, std::span<const uint32_t>) const { std::fill(sum.begin(), sum.end(), 0.0); }
  void Direction(Scratch& sum, PacketDirection& p) const {
    if (!p.any) return;
    Hit hits[PacketDirection::kLanes];
    p.Intersect(*source_.rays, hits);
    for (size_t i = 0; i < p.lanes; ++i) {
      const float ray[3] = {p.dir[0][i], p.dir[1][i], p.dir[2][i]};
      GatherHit(source_, hits[i], ray, p.cosine[i], &sum[i * stride_], !ctx_.receiver_albedo);
    }
  }
  void Finish(Scratch& sum, size_t lane, uint32_t point) const {
    ScaleGathered(ctx_, &source_.scene->albedo[3 * size_t(point)], &sum[lane * stride_],
                  next_ + size_t(point) * stride_);
  }

 private:
  const TransferContext& ctx_;
  const GatherSource& source_;
  float* next_;
  const size_t stride_;
};

}  // namespace

size_t BouncePass(const TransferContext& ctx, const RayScene& rays, const Scene& scene,
                  const PointSectors& sectors, const Transfer& prev, std::vector<float>& next,
                  const StageCall& call) {
  next.resize(scene.vertex_count() * prev.stride());
  const GatherSource source{&scene, &rays, &prev};
  return ForEachPacket(ctx, {scene.positions, scene.normals, &sectors}, call,
                       BounceKernel(ctx, source, next.data()), next.data(), prev.stride() * sizeof(float));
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
    GatherHit(source, source.rays->Intersect(origin, dir, 0.0f), dir, cosine, sum.data(),
              !ctx.receiver_albedo);
  }
  ScaleGathered(ctx, albedo, sum.data(), out);
  return cast;
}

Result<BounceStats> AddBounces(const TransferContext& ctx, const RayScene& final_rays, const Scene& scene,
                               int bounces, Transfer& transfer, const StageCall& call, Transfer* through) {
  if (transfer.bounces)
    return InvalidInput("the transfer already holds " + std::to_string(transfer.bounces) +
                        " bounces; passes gather from the direct transfer");
  BounceStats stats;
  const PointSectors sectors = VertexSectors(scene, 0, ctx.ray_offset);
  Transfer prev = transfer;  // t^(k-1)
  std::vector<float> next;
  for (int k = 1; k <= bounces; ++k) {
    const Stopwatch clock;
    const std::string label = "bounce " + std::to_string(k);
    StageCall pass = call;
    pass.label = label;
    stats.rays.push_back(BouncePass(ctx, final_rays, scene, sectors, prev, next, pass));
    double added = 0;
    if (through && k == bounces) *through = transfer;
    for (size_t i = 0; i < transfer.coeffs.size(); ++i) transfer.coeffs[i] += next[i];
    for (size_t v = 0; v < scene.vertex_count(); ++v) added += next[v * transfer.stride()];
    stats.mean_added.push_back(added / double(std::max<size_t>(1, scene.vertex_count())));
    std::swap(prev.coeffs, next);
    stats.seconds.push_back(clock.Seconds());
  }
  if (through && bounces == 0) *through = transfer;
  transfer.bounces = bounces;
  if (through) through->bounces = std::max(0, bounces - 1);
  return stats;
}

}  // namespace prt
