#include "pipeline/transfer/context.h"

#include "pipeline/core/names.h"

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

TransferContext MakeTransferContext(const TransferOptions& options, const RayScene* rays, float ray_offset,
                                    int channels, bool receiver_albedo) {
  TransferContext ctx;
  ctx.receiver_albedo = receiver_albedo;
  ctx.options = options;
  ctx.directions = MakeDirectionSet(2 * options.rays, options.lmax, options.seed);
  ctx.rays = rays;
  ctx.ray_offset = ray_offset;
  ctx.channels = channels;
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

TransferContext MakeTransferContext(const TransferOptions& options, const Scene& scene, const RayScene* rays,
                                    int bounces) {
  const bool textured = scene.textured();
  return MakeTransferContext(options, rays, kRayOffsetScale * ComputeBounds(scene.positions).diagonal(),
                             textured && bounces == 0 ? 1 : ChannelCount(scene), !textured);
}

// RayOrigin and the packet driver both end here, so they give the same bits.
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

void RayOrigin(const TransferContext& ctx, const float position[3], const float normal[3], SectorView sectors,
               size_t j, float origin[3]) {
  float base[3];
  for (int a = 0; a < 3; ++a) base[a] = position[a] + ctx.ray_offset * normal[a];
  StepIntoSector(ctx, base, sectors, j, origin);
}

}  // namespace prt
