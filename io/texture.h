// Albedo textures: PNG or JPEG images decoded with stb_image (Debian's libstb), their size checked
// from the header before any pixel is decoded, sRGB decoded to linear; and the per-vertex albedo a
// textured mesh gets from them, filtered over each vertex's neighbourhood.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "io/mesh_io.h"

namespace prt {

// What a texture coordinate outside [0, 1] reads (glTF's sampler wrap modes; OBJ repeats).
enum class Wrap { kRepeat, kClamp, kMirror };

// A decoded texture as a material samples it: the pixels (shared by every material that samples
// the same image) and the wrap modes of this use.
struct Texture {
  int width = 0, height = 0;
  // 3 bytes per pixel as stored (sRGB), row 0 at the image's top.
  std::shared_ptr<const std::vector<uint8_t>> srgb;
  Wrap wrap_s = Wrap::kRepeat, wrap_t = Wrap::kRepeat;
  // The image as the input holds it (PNG or JPEG bytes), for a bake that keeps its textures.
  std::shared_ptr<const std::vector<uint8_t>> encoded;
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

// The textures of one load. Each distinct image is decoded once however many materials, spellings
// or references name it: a file by its identity on disk (device and inode, so `a/../t.png`, a link
// and `t.png` are one), embedded bytes by their content. The texels decoded in all stay under a
// budget, so that references cannot amplify one small image into gigabytes.
class TextureCache {
 public:
  explicit TextureCache(uint64_t max_texels = kDefaultMaxTextureTexels) : max_texels_(max_texels) {}
  // The image file at `path`, checked before any byte is read (a regular file of at most
  // kMaxTextureFileBytes). IoError when it cannot be opened (a missing file: callers warn and go
  // on); InvalidInput when it is not a regular file, too large, malformed or over the budget.
  Result<Texture> File(const std::string& path);
  // An image held in memory (a glTF bufferView or data uri); `name` says where in messages.
  Result<Texture> Bytes(std::span<const uint8_t> bytes, const std::string& name);
  uint64_t texels() const { return texels_; }

 private:
  Result<Texture> Decoded(std::span<const uint8_t> bytes, const std::string& name);

  uint64_t max_texels_, texels_ = 0;
  std::map<std::pair<uint64_t, uint64_t>, Texture> files_;  // by (device, inode)
  // By content: (hash, size) to the textures of that key, told apart by their encoded bytes.
  std::map<std::pair<size_t, size_t>, std::vector<Texture>> blobs_;
};

// Bilinear lookup of linear RGB (texels sRGB-decoded first) at image coordinates (s, t) in [0, 1]
// across, t = 0 at the top, wrapped.
std::array<float, 3> SampleTexture(const Texture& texture, double s, double t);

// SampleTexture with each byte read as a linear value in [0, 1] (data textures: glTF's
// metallic-roughness).
std::array<float, 3> SampleTextureLinear(const Texture& texture, double s, double t);

// Sets mesh.corner_albedo from `textures` for the faces that have one. Face f's corners have image
// coordinates uv[6 f .. 6 f + 5] (s, t per corner, t = 0 at the top) and texture face_texture[f]
// (-1: none; its corners take face_albedo[f]), whose colour is multiplied by face_albedo[f] (the
// material's factor). A position's albedo is the texture averaged over the part of each of its
// textured faces nearer to it than to the face's other corners, weighted by area: the texels the
// vertex stands for, not the one under it. Positions shared by several textures average each
// texture apart. face_albedo must hold 3 per face.
void BakeTextureAlbedo(RawMesh& mesh, std::span<const float> uv, std::span<const int32_t> face_texture,
                       const std::vector<Texture>& textures);

// glTF's metallic-roughness material, its factors (baseColorFactor's RGB, metallicFactor,
// roughnessFactor), as --brdf material bakes it.
struct MetalRoughness {
  std::array<float, 3> base = {1, 1, 1};
  float metallic = 1, roughness = 1;
};
// Per face (f): its material, and for each of its two textures the texture (-1: none) and the image
// coordinates of its corners at [6 f, 6 f + 6).
struct MetalRoughnessFaces {
  std::span<const MetalRoughness> materials;
  std::span<const uint32_t> material;
  std::span<const int32_t> base_texture, mr_texture;
  std::span<const float> base_uv, mr_uv;
};

// The diffuse part of a metallic-roughness material as a base colour image of its own, for a bake
// that keeps its textures and takes the material's specular: texel by texel of `base`, its colour
// (sRGB-decoded) times 1 - metallic, with metallic = `metallic` times the blue of `metal_rough`
// (linear; null: none) sampled where the texel's surface point falls in it, then sRGB-encoded as a
// PNG. `base_transform` and `metal_rough_transform` map a point's texture coordinates to each image's
// (KHR_texture_transform, as 2x3 matrices on (u, v, 1)); fails when the base's cannot be inverted.
Result<std::vector<uint8_t>> DiffuseImage(const Texture& base, const Texture* metal_rough,
                                          const std::array<double, 6>& base_transform,
                                          const std::array<double, 6>& metal_rough_transform, float metallic);

// Sets mesh.corner_albedo and mesh.corner_specular (F0 RGB and GGX's roughness) for --brdf material:
// texel by texel, the base colour (its texture, sRGB-decoded, times its factor) and the
// metallic-roughness texture (linear: green the roughness, blue the metalness, times their factors)
// give albedo = base (1 - metallic), F0 = mix(0.04, base, metallic) and the roughness, averaged per
// position as BakeTextureAlbedo averages, apart for each material. Faces with neither texture keep
// mesh.face_albedo and mesh.face_specular (3 and 4 per face, which must be set).
void BakeTextureSpecular(RawMesh& mesh, const MetalRoughnessFaces& faces,
                         const std::vector<Texture>& textures);

}  // namespace prt
