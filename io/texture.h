// Albedo textures: PNG or JPEG images decoded with stb_image (Debian's libstb), their size checked
// from the header before any pixel is decoded, sRGB decoded to linear; and the per-vertex albedo a
// textured mesh gets from them, filtered over each vertex's neighbourhood.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "io/mesh_io.h"

namespace prt {

// What a texture coordinate outside [0, 1] reads (glTF's sampler wrap modes; OBJ repeats).
enum class Wrap { kRepeat, kClamp, kMirror };

struct Texture {
  int width = 0, height = 0;
  std::vector<uint8_t> srgb;  // 3 bytes per pixel as stored (sRGB), row 0 at the image's top
  Wrap wrap_s = Wrap::kRepeat, wrap_t = Wrap::kRepeat;
};

// The largest texture decoded: 16384 pixels a side and 2^24 pixels (4096 x 4096). It is kept as
// 8-bit RGB (48 MiB); while stb_image inflates a 16-bit RGBA PNG of that size its buffer grows to
// 256 MiB, which bounds what a hostile header can make it take. Per-vertex albedo needs no more:
// scale larger textures down.
inline constexpr int kMaxTextureSide = 16384;
inline constexpr int64_t kMaxTexturePixels = int64_t(1) << 24;
inline constexpr uint64_t kMaxTextureFileBytes = uint64_t(256) << 20;

// Decodes a PNG or JPEG held in `bytes`; `name` is said in messages. Fails (never crashes or
// allocates for the pixels) on a malformed header or a size past the limits above.
Result<Texture> DecodeTexture(std::span<const uint8_t> bytes, const std::string& name);
Result<Texture> ReadTexture(const std::string& path);

// Bilinear lookup of linear RGB (texels sRGB-decoded first) at image coordinates (s, t) in [0, 1]
// across, t = 0 at the top, wrapped.
std::array<float, 3> SampleTexture(const Texture& texture, double s, double t);

// Sets mesh.corner_albedo from `textures` for the faces that have one. Face f's corners have image
// coordinates uv[6 f .. 6 f + 5] (s, t per corner, t = 0 at the top) and texture face_texture[f]
// (-1: none; its corners take face_albedo[f]), whose colour is multiplied by face_albedo[f] (the
// material's factor). A position's albedo is the texture averaged over the part of each of its
// textured faces nearer to it than to the face's other corners, weighted by area: the texels the
// vertex stands for, not the one under it. Positions shared by several textures average each
// texture apart. face_albedo must hold 3 per face.
void BakeTextureAlbedo(RawMesh& mesh, std::span<const float> uv, std::span<const int32_t> face_texture,
                       const std::vector<Texture>& textures);

}  // namespace prt
