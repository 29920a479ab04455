// The transfer stage: per-vertex exit transfer t_p = (rho_p / pi) * integral V max(0, n.w) Y dw,
// estimated over one shared direction set (see directions.h).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "pipeline/core/directions.h"
#include "pipeline/core/progress.h"
#include "pipeline/core/scene.h"
#include "pipeline/transfer/raycast.h"
#include "prts/format.h"

namespace prt {

// Each value is the code META stores for it (FileTransferMode), and so has its name there.
enum class TransferMode : uint32_t {
  kUnshadowed = uint32_t(FileTransferMode::kUnshadowed),  // V = 1: no rays
  kShadowed = uint32_t(FileTransferMode::kShadowed),      // V from occlusion rays
};
// The mode called `name` (its kFileTransferModeNames spelling); fails naming the choices.
Result<TransferMode> ParseTransferMode(std::string_view name);
const char* TransferModeName(TransferMode mode);

// The rays per vertex a bake accepts.
inline constexpr int kMinRays = 16, kMaxRays = 1 << 20;

struct TransferOptions {
  int lmax = 3;     // 0 to kMaxLmax
  int rays = 1024;  // rays above the horizon per vertex; the direction set holds twice as many
  TransferMode mode = TransferMode::kShadowed;
  uint64_t seed = 1;
};

// Rays start at p + offset * n and are tested from t = 0 on. The offset is
// kRayOffsetScale * (scene bounding-box diagonal): large enough to clear float rounding of the
// vertex's own triangles (positions carry ~1e-7 relative error), small enough not to step past a
// neighbouring surface at contact (a box standing on a plane).
inline constexpr float kRayOffsetScale = 1e-4f;

// Everything a transfer query needs, built once per bake and shared by every stage that traces
// transfer (initial, refinement, measurement, reference renders).
struct TransferContext {
  TransferOptions options;
  DirectionSet directions;
  const RayScene* rays = nullptr;  // required in shadowed mode
  float ray_offset = 0;
  int channels = 1;
};

TransferContext MakeTransferContext(const TransferOptions& options, const Scene& scene, const RayScene* rays);

// 1 when every vertex's albedo is grey (r == g == b), else 3.
int ChannelCount(const Scene& scene);

// Exit transfer at one surface point into out[channels * coeff_count]; returns the rays cast.
// `weights` is caller-owned scratch of directions.size() floats.
size_t PointTransfer(const TransferContext& ctx, const float position[3], const float normal[3],
                     const float albedo[3], float* out, std::span<float> weights);

// The exit transfer of a batch of points (3 floats each of position, unit normal and albedo) into
// out[channels * coeff_count per point], in parallel and in 8-ray packets, bit-identical to
// PointTransfer of each point. Returns the rays cast; reports progress under `stage`.
size_t TracePoints(const TransferContext& ctx, std::span<const float> positions,
                   std::span<const float> normals, std::span<const float> albedo, float* out,
                   const ProgressFn& progress = {}, std::string_view stage = "transfer");

// Computes the transfer of vertices [first, scene.vertex_count()) into transfer.coeffs (resized to
// fit), in parallel; the result is the same for any thread count. Returns the rays cast.
size_t ComputeTransfer(const TransferContext& ctx, const Scene& scene, size_t first, Transfer& transfer,
                       const ProgressFn& progress = {});

}  // namespace prt
