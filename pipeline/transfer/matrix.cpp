#include "pipeline/transfer/matrix.h"

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <string>
#include <vector>

#include "pipeline/transfer/bounce.h"
#include "pipeline/transfer/transfer.h"

namespace prt {
namespace {

// Per direction of the set, at one point: below its horizon, above and open, or above and blocked.
enum DirectionState : uint8_t { kBelow = 0, kOpen = 1, kBlocked = 2 };

// out = c I + (1 - c) w A - c w B, packed: A and B the sums of Y Y^T over the open and the blocked
// directions above the horizon, w the solid angle per direction, c the open share of them (matrix.h
// derives it). The sum is one product, (signed weights x Y)^T Y over the directions above the
// horizon, in float: a point's few hundred terms keep it within 1e-6 of a double sum, at four lanes
// a step.
void Project(const TransferContext& ctx, const uint8_t* state, float* out) {
  const DirectionSet& d = ctx.directions;
  const size_t k = size_t(d.coeff_count());
  size_t open = 0, blocked = 0;
  for (size_t j = 0; j < d.size(); ++j) open += state[j] == kOpen, blocked += state[j] == kBlocked;
  const double c = open + blocked ? double(open) / double(open + blocked) : 1.0;
  const float weight[3] = {0, float((1 - c) * d.weight), float(-c * d.weight)};
  using Rows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  thread_local Rows y, weighted;
  y.resize(Eigen::Index(open + blocked), Eigen::Index(k));
  weighted.resize(y.rows(), y.cols());
  Eigen::Index row = 0;
  for (size_t j = 0; j < d.size(); ++j) {
    if (state[j] == kBelow) continue;
    const Eigen::Map<const Eigen::RowVectorXf> sh(&d.sh[j * k], Eigen::Index(k));
    y.row(row) = sh;
    weighted.row(row++) = weight[state[j]] * sh;
  }
  const Eigen::MatrixXf sum = weighted.transpose() * y;
  for (size_t a = 0; a < k; ++a)
    for (size_t b = a; b < k; ++b)
      out[PackedIndex(a, b, k)] = float((a == b ? c : 0.0) + double(sum(Eigen::Index(a), Eigen::Index(b))));
}

// The matrices as a packet kernel: each lane's state per direction, then the projection.
class MatrixKernel {
 public:
  struct Scratch {
    std::vector<uint8_t> state;  // kLanes x directions: DirectionState
  };
  MatrixKernel(const TransferContext& ctx, float* out) : ctx_(ctx), out_(out) {}
  Scratch MakeScratch() const {
    return {std::vector<uint8_t>(PacketDirection::kLanes * ctx_.directions.size())};
  }
  bool CastsRays() const { return ctx_.options.mode == TransferMode::kShadowed; }
  void Begin(Scratch&, std::span<const uint32_t>) const {}
  void Direction(Scratch& s, PacketDirection& p) const {
    const size_t n = ctx_.directions.size();
    for (size_t i = 0; i < PacketDirection::kLanes; ++i)
      s.state[i * n + p.j] = p.cosine[i] > 0 ? kOpen : kBelow;
    if (!p.any) return;
    bool occluded[PacketDirection::kLanes];
    p.Occluded(*ctx_.rays, occluded);
    for (size_t i = 0; i < PacketDirection::kLanes; ++i)
      if (p.active[i] && occluded[i]) s.state[i * n + p.j] = kBlocked;
  }
  void Finish(Scratch& s, size_t lane, uint32_t point) const {
    Project(ctx_, &s.state[lane * ctx_.directions.size()], out_ + size_t(point) * MatrixStride(ctx_));
  }

 private:
  const TransferContext& ctx_;
  float* out_;
};

// The transfer and the matrices on one set of rays: each point's item is its transfer (ctx.stride()
// floats, TransferKernel's bits) and then its matrix (MatrixKernel's), from the same occlusion
// queries.
class TransferAndMatrixKernel {
 public:
  struct Scratch {
    std::vector<float> weights;  // kLanes x directions, as TransferKernel's
    std::vector<uint8_t> state;  // kLanes x directions, as MatrixKernel's
  };
  TransferAndMatrixKernel(const TransferContext& ctx, std::span<const float> albedo, float* out)
      : ctx_(ctx), albedo_(albedo), out_(out) {}
  Scratch MakeScratch() const {
    const size_t size = PacketDirection::kLanes * ctx_.directions.size();
    return {std::vector<float>(size), std::vector<uint8_t>(size)};
  }
  bool CastsRays() const { return ctx_.options.mode == TransferMode::kShadowed; }
  void Begin(Scratch&, std::span<const uint32_t>) const {}
  void Direction(Scratch& s, PacketDirection& p) const {
    const size_t n = ctx_.directions.size();
    for (size_t i = 0; i < PacketDirection::kLanes; ++i) {
      s.weights[i * n + p.j] = p.cosine[i] > 0 ? p.cosine[i] : 0.0f;
      s.state[i * n + p.j] = p.cosine[i] > 0 ? kOpen : kBelow;
    }
    if (!p.any) return;
    bool occluded[PacketDirection::kLanes];
    p.Occluded(*ctx_.rays, occluded);
    for (size_t i = 0; i < PacketDirection::kLanes; ++i)
      if (p.active[i] && occluded[i]) s.weights[i * n + p.j] = 0, s.state[i * n + p.j] = kBlocked;
  }
  void Finish(Scratch& s, size_t lane, uint32_t point) const {
    const size_t n = ctx_.directions.size();
    float* out = out_ + size_t(point) * (ctx_.stride() + MatrixStride(ctx_));
    ProjectTransfer(ctx_, &s.weights[lane * n], &albedo_[3 * size_t(point)], out);
    Project(ctx_, &s.state[lane * n], out + ctx_.stride());
  }

 private:
  const TransferContext& ctx_;
  std::span<const float> albedo_;
  float* out_;
};

// out = R of matrix.h: per channel c, w Y^T T_c over the directions whose ray met a front face
// (`met`), Y their SH rows and T their blockers' transfer (`rows`, ctx.stride() floats a
// direction), one float product as Project's.
void ProjectBounced(const TransferContext& ctx, const uint8_t* met, const float* rows, float* out) {
  const DirectionSet& d = ctx.directions;
  const size_t k = size_t(d.coeff_count()), stride = size_t(ctx.stride());
  size_t count = 0;
  for (size_t j = 0; j < d.size(); ++j) count += met[j];
  using Rows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  thread_local Rows y, t;
  y.resize(Eigen::Index(count), Eigen::Index(k));
  t.resize(Eigen::Index(count), Eigen::Index(stride));
  Eigen::Index row = 0;
  for (size_t j = 0; j < d.size(); ++j) {
    if (!met[j]) continue;
    y.row(row) = Eigen::Map<const Eigen::RowVectorXf>(&d.sh[j * k], Eigen::Index(k));
    t.row(row++) = Eigen::Map<const Eigen::RowVectorXf>(&rows[j * stride], Eigen::Index(stride));
  }
  const Rows sum = y.transpose() * t;  // k x stride: column c k + kk is channel c's coefficient kk
  const float w = float(d.weight);
  for (size_t c = 0; c < size_t(ctx.channels); ++c)
    for (size_t i = 0; i < k; ++i)
      for (size_t kk = 0; kk < k; ++kk)
        out[(c * k + i) * k + kk] = w * sum(Eigen::Index(i), Eigen::Index(c * k + kk));
}

// Channel-wise, the blocker's transfer at one ray's hit into row[stride]; whether it met a front face.
bool BlockerTransfer(const TransferContext& ctx, const GatherSource& source, const Hit& hit,
                     const float dir[3], double* scratch, float* row) {
  const size_t stride = size_t(ctx.stride());
  std::fill_n(scratch, stride, 0.0);
  if (!GatherHit(source, hit, dir, 1.0f, scratch, !ctx.receiver_albedo)) return false;
  for (size_t r = 0; r < stride; ++r) row[r] = float(scratch[r]);
  return true;
}

// R as a packet kernel: each lane's blockers' transfer per direction, then the projection.
class BouncedLightKernel {
 public:
  struct Scratch {
    std::vector<uint8_t> met;  // kLanes x directions
    std::vector<float> rows;   // kLanes x directions x stride
    std::vector<double> sum;   // stride
  };
  BouncedLightKernel(const TransferContext& ctx, const GatherSource& source, float* out)
      : ctx_(ctx), source_(source), out_(out) {}
  Scratch MakeScratch() const {
    const size_t size = PacketDirection::kLanes * ctx_.directions.size();
    return {std::vector<uint8_t>(size), std::vector<float>(size * ctx_.stride()),
            std::vector<double>(ctx_.stride())};
  }
  bool CastsRays() const { return ctx_.options.mode == TransferMode::kShadowed; }
  void Begin(Scratch&, std::span<const uint32_t>) const {}
  void Direction(Scratch& s, PacketDirection& p) const {
    const size_t n = ctx_.directions.size(), stride = ctx_.stride();
    for (size_t i = 0; i < PacketDirection::kLanes; ++i) s.met[i * n + p.j] = 0;
    if (!p.any) return;
    Hit hits[PacketDirection::kLanes];
    p.Intersect(*source_.rays, hits);
    for (size_t i = 0; i < p.lanes; ++i) {
      if (!p.active[i]) continue;
      const float ray[3] = {p.dir[0][i], p.dir[1][i], p.dir[2][i]};
      s.met[i * n + p.j] =
          BlockerTransfer(ctx_, source_, hits[i], ray, s.sum.data(), &s.rows[(i * n + p.j) * stride]);
    }
  }
  void Finish(Scratch& s, size_t lane, uint32_t point) const {
    const size_t n = ctx_.directions.size();
    ProjectBounced(ctx_, &s.met[lane * n], &s.rows[lane * n * ctx_.stride()],
                   out_ + size_t(point) * BouncedForm(ctx_).floats());
  }

 private:
  const TransferContext& ctx_;
  const GatherSource& source_;
  float* out_;
};

}  // namespace

Result<Brdf> ParseBrdf(std::string_view spec) {
  const auto number = [&](std::string_view text, double lo, double hi) -> Result<double> {
    double value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || !(value >= lo && value <= hi))
      return InvalidInput("--brdf " + std::string(spec) + ": the parameter must be a number in [" +
                          std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return value;
  };
  if (spec == "lambert") return Brdf{BrdfModel::kLambert, 1, 1};
  if (spec.starts_with("phong:")) {
    PRT_ASSIGN_OR_RETURN(const double n, number(spec.substr(6), 0, 1e6));
    return Brdf{BrdfModel::kPhong, float(n), 1};
  }
  if (spec.starts_with("ggx:")) {
    PRT_ASSIGN_OR_RETURN(const double r, number(spec.substr(4), 0, 1));
    return Brdf{BrdfModel::kGgx, 1, float(r)};
  }
  return InvalidInput("--brdf " + std::string(spec) + ": expected lambert, phong:N or ggx:ROUGHNESS");
}

size_t PointMatrix(const TransferContext& ctx, const float position[3], const float normal[3], float* out,
                   SectorView sectors) {
  const DirectionSet& d = ctx.directions;
  std::vector<uint8_t> state(d.size(), kBelow);
  size_t cast = 0;
  for (size_t j = 0; j < d.size(); ++j) {
    if (!(normal[0] * d.x[j] + normal[1] * d.y[j] + normal[2] * d.z[j] > 0)) continue;
    state[j] = kOpen;
    if (ctx.options.mode != TransferMode::kShadowed) continue;
    const float dir[3] = {d.x[j], d.y[j], d.z[j]};
    float origin[3];
    RayOrigin(ctx, position, normal, sectors, j, origin);
    ++cast;
    if (ctx.rays->Occluded(origin, dir, 0.0f)) state[j] = kBlocked;
  }
  Project(ctx, state.data(), out);
  return cast;
}

size_t TraceMatrices(const TransferContext& ctx, const PointSet& points, float* out, const StageCall& call) {
  return ForEachPacket(ctx, points, call, MatrixKernel(ctx, out), out, MatrixStride(ctx) * sizeof(float));
}

size_t TraceTransferAndMatrices(const TransferContext& ctx, const PointSet& points,
                                std::span<const float> albedo, float* transfer_out, float* matrices_out,
                                const StageCall& call) {
  const size_t stride = ctx.stride(), packed = MatrixStride(ctx);
  std::vector<float> items(points.size() * (stride + packed));
  const size_t rays = ForEachPacket(ctx, points, call, TransferAndMatrixKernel(ctx, albedo, items.data()),
                                    items.data(), (stride + packed) * sizeof(float));
  for (size_t i = 0; i < points.size(); ++i) {
    const float* item = &items[i * (stride + packed)];
    std::copy_n(item, stride, transfer_out + i * stride);
    std::copy_n(item + stride, packed, matrices_out + i * packed);
  }
  return rays;
}

size_t ComputeMatrices(const TransferContext& ctx, const Scene& scene, size_t first,
                       std::vector<float>& matrices, const StageCall& call) {
  const size_t count = scene.vertex_count(), stride = MatrixStride(ctx);
  matrices.resize(count * stride);
  if (first >= count) return 0;
  const PointSectors sectors = VertexSectors(scene, first, ctx.ray_offset);
  return TraceMatrices(ctx, VertexPoints(scene, first, sectors), &matrices[first * stride], call);
}

size_t ComputeTransferAndMatrices(const TransferContext& ctx, const Scene& scene, size_t first,
                                  Transfer& transfer, std::vector<float>& matrices, const StageCall& call) {
  const size_t count = scene.vertex_count();
  transfer.lmax = ctx.options.lmax;
  transfer.channels = ctx.channels;
  transfer.coeffs.resize(count * transfer.stride());
  matrices.resize(count * MatrixStride(ctx));
  if (first >= count) return 0;
  const PointSectors sectors = VertexSectors(scene, first, ctx.ray_offset);
  return TraceTransferAndMatrices(ctx, VertexPoints(scene, first, sectors),
                                  std::span<const float>(scene.albedo).subspan(3 * first),
                                  transfer.vertex(first), &matrices[first * MatrixStride(ctx)], call);
}

size_t PointBouncedLight(const TransferContext& ctx, const GatherSource& source, const float position[3],
                         const float normal[3], float* out, SectorView sectors) {
  const DirectionSet& d = ctx.directions;
  const size_t stride = ctx.stride();
  std::vector<uint8_t> met(d.size(), 0);
  std::vector<float> rows(d.size() * stride);
  std::vector<double> sum(stride);
  size_t cast = 0;
  for (size_t j = 0; j < d.size() && ctx.options.mode == TransferMode::kShadowed; ++j) {
    if (!(normal[0] * d.x[j] + normal[1] * d.y[j] + normal[2] * d.z[j] > 0)) continue;
    const float dir[3] = {d.x[j], d.y[j], d.z[j]};
    float origin[3];
    RayOrigin(ctx, position, normal, sectors, j, origin);
    ++cast;
    met[j] = BlockerTransfer(ctx, source, source.rays->Intersect(origin, dir, 0.0f), dir, sum.data(),
                             &rows[j * stride]);
  }
  ProjectBounced(ctx, met.data(), rows.data(), out);
  return cast;
}

size_t TraceBouncedLight(const TransferContext& ctx, const GatherSource& source, const PointSet& points,
                         float* out, const StageCall& call) {
  return ForEachPacket(ctx, points, call, BouncedLightKernel(ctx, source, out), out,
                       BouncedForm(ctx).floats() * sizeof(float));
}

void AddSymmetric(int lmax, int channels, const float* packed, float* full) {
  const size_t k = size_t(ShCoeffCount(lmax));
  for (size_t c = 0; c < size_t(channels); ++c)
    for (size_t i = 0; i < k; ++i)
      for (size_t j = 0; j < k; ++j)
        full[(c * k + i) * k + j] += packed[PackedIndex(std::min(i, j), std::max(i, j), k)];
}

BouncedMatrixRays TraceBouncedMatrices(const TransferContext& ctx, const GatherSource& source,
                                       const PointSet& points, float* out, const StageCall& call) {
  const size_t packed = MatrixStride(ctx), full = BouncedForm(ctx).floats();
  std::vector<float> symmetric(points.size() * packed);
  BouncedMatrixRays rays;
  rays.matrices = TraceMatrices(ctx, points, symmetric.data(), call);
  rays.bounced = TraceBouncedLight(ctx, source, points, out, call);
  for (size_t i = 0; i < points.size(); ++i)
    AddSymmetric(ctx.options.lmax, ctx.channels, &symmetric[i * packed], out + i * full);
  return rays;
}

size_t AddBouncedLight(const TransferContext& ctx, const GatherSource& source, std::vector<float>& matrices,
                       const StageCall& call) {
  const Scene& scene = *source.scene;
  const size_t count = scene.vertex_count(), packed = MatrixStride(ctx), full = BouncedForm(ctx).floats();
  std::vector<float> bounced(count * full);
  const PointSectors sectors = VertexSectors(scene, 0, ctx.ray_offset);
  const size_t rays = TraceBouncedLight(ctx, source, VertexPoints(scene, 0, sectors), bounced.data(), call);
  for (size_t v = 0; v < count; ++v)
    AddSymmetric(ctx.options.lmax, ctx.channels, &matrices[v * packed], &bounced[v * full]);
  matrices = std::move(bounced);
  return rays;
}

}  // namespace prt
