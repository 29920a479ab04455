// What every ray stage of a bake shares, fixed once the bake starts: the transfer options, the
// direction set, the ray scene, the ray offset and the rule that picks a ray's origin
// (contact-robust origins, below). Stages read it; none writes it. How one call of a stage runs
// (over which processes, reporting to whom) is a StageCall (packets.h), and whether a transfer
// includes a last gathered reflection is a GatherSource argument.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "pipeline/core/directions.h"
#include "pipeline/core/scene.h"
#include "pipeline/transfer/raycast.h"
#include "pipeline/transfer/sectors.h"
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

// The offset is kRayOffsetScale * (scene bounding-box diagonal): large enough to clear float
// rounding of the point's own triangles (positions carry ~1e-7 relative error), small enough not to
// step past a neighbouring surface. Rays are tested from t = 0 on. Where a ray starts beyond that
// is sectors.h's subject.
inline constexpr float kRayOffsetScale = 1e-4f;

// The albedo of a receiver whose own is left out of its transfer.
inline constexpr float kWhite[3] = {1, 1, 1};

// Where a stage that traces total transfer gathers its last reflection from (bounce.h):
// `through`, the transfer T^(N-1) of `scene`'s vertices (the direct transfer plus N - 1 bounce
// passes), and a RayScene over exactly `scene`'s triangles. A point's exit transfer is then its
// direct transfer plus the light one more reflection brings from `through` (PointGather), which
// by linearity is its transfer with N bounces.
struct GatherSource {
  const Scene* scene = nullptr;
  const RayScene* rays = nullptr;
  const Transfer* through = nullptr;
};

// Everything a transfer query needs, built once per bake (or per reference render) and shared,
// read-only, by every stage that traces transfer.
struct TransferContext {
  TransferOptions options;
  DirectionSet directions;
  const RayScene* rays = nullptr;  // required in shadowed mode
  float ray_offset = 0;
  int channels = 1;
  // The receiving point's albedo is folded into its transfer, t = (rho / pi) T. Off for a scene that
  // keeps its textures (Scene::textured): its transfer is T / pi, which the runtime multiplies by
  // the material, and light bounced off another surface takes that surface's reflectance instead.
  bool receiver_albedo = true;
  std::vector<float> sector_u;  // per direction: u_j, which picks the sector its ray starts in

  size_t stride() const { return size_t(channels) * size_t(directions.coeff_count()); }
};

// The context of a bake of `scene` with `options` and `bounces` passes, tracing against `rays`: the
// direction set, the offset from the scene's bounds, the receiver's albedo and the channels from
// its albedo (a textured scene's transfer is grey unless bounced light brings colour). A reference
// render passes what its file records instead.
TransferContext MakeTransferContext(const TransferOptions& options, const Scene& scene, const RayScene* rays,
                                    int bounces = 0);
TransferContext MakeTransferContext(const TransferOptions& options, const RayScene* rays, float ray_offset,
                                    int channels, bool receiver_albedo = true);

// 1 when every vertex's albedo is grey (r == g == b), else 3.
int ChannelCount(const Scene& scene);

// The origin of the ray in direction j from the point (position, unit normal) with `sectors`.
void RayOrigin(const TransferContext& ctx, const float position[3], const float normal[3], SectorView sectors,
               size_t j, float origin[3]);

// The origin of direction j's ray from `base` (the point already moved along its normal by the
// ray offset): plus the step into the sector its u_j falls in, when the point has sectors.
void StepIntoSector(const TransferContext& ctx, const float base[3], const SectorView& sectors, size_t j,
                    float origin[3]);

// RayOrigin's first step for the points of a packet (at most RayScene::kPacket): view[i] and
// base[i] of point points[i] are its sectors (none without `sectors`) and its position moved along
// its normal by the ray offset. The packet driver then calls StepIntoSector per direction.
void PacketBases(const TransferContext& ctx, std::span<const float> positions, std::span<const float> normals,
                 const PointSectors* sectors, std::span<const uint32_t> points,
                 SectorView view[RayScene::kPacket], float base[RayScene::kPacket][3]);

}  // namespace prt
