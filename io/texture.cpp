#include "io/texture.h"

#include <stb_image.h>
#include <tbb/parallel_for.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "io/image_io.h"

namespace prt {
namespace {

// sRGB bytes to linear values, by table.
const std::array<float, 256>& SrgbTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[size_t(i)] = SrgbToLinear(i / 255.0);
    return t;
  }();
  return table;
}

// The texel index along an axis of `size` texels for the (possibly out-of-range) index i.
int WrapIndex(int64_t i, int size, Wrap wrap) {
  if (wrap == Wrap::kClamp) return int(std::clamp<int64_t>(i, 0, size - 1));
  if (wrap == Wrap::kMirror) {
    const int64_t period = 2 * int64_t(size), m = ((i % period) + period) % period;
    return int(m < size ? m : period - 1 - m);
  }
  return int(((i % size) + size) % size);
}

double Cross(const float* a, const float* b, const float* c) {
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
  return std::sqrt(x * x + y * y + z * z);
}

// stb_image sizes its PNG buffer from each chunk's declared length before it reads the chunk,
// so a few bytes declaring a 690 MB IDAT made it allocate that much (found by tests/fuzz's texture
// target). Walking the chunks first, every length must fit in the bytes that follow it.
Status CheckPngChunks(std::span<const uint8_t> bytes, const std::string& name) {
  size_t at = 8;
  while (at < bytes.size()) {
    if (bytes.size() - at < 12)
      return InvalidInput(name + ": a PNG chunk is cut short at byte " + std::to_string(at));
    const uint64_t length = uint64_t(bytes[at]) << 24 | uint64_t(bytes[at + 1]) << 16 |
                            uint64_t(bytes[at + 2]) << 8 | uint64_t(bytes[at + 3]);
    if (length > bytes.size() - at - 12)
      return InvalidInput(name + ": the PNG chunk at byte " + std::to_string(at) + " declares " +
                          std::to_string(length) + " bytes, past the end of the file");
    if (std::memcmp(&bytes[at + 4], "IEND", 4) == 0) return Status::Ok();
    at += 12 + size_t(length);
  }
  return InvalidInput(name + ": the PNG has no IEND chunk");
}

}  // namespace

Result<Texture> DecodeTexture(std::span<const uint8_t> bytes, const std::string& name) {
  if (bytes.empty() || bytes.size() > size_t(INT32_MAX))
    return InvalidInput(name + ": not an image of a usable size");
  // stb_image reads a dozen formats; textures are PNG or JPEG, and only those reach it.
  static constexpr uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const bool png = bytes.size() >= 8 && std::memcmp(bytes.data(), kPng, 8) == 0;
  const bool jpeg = bytes.size() >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8 && bytes[2] == 0xff;
  if (!png && !jpeg) return InvalidInput(name + ": not a PNG or JPEG image");
  if (png) PRT_RETURN_IF_ERROR(CheckPngChunks(bytes, name));
  int w = 0, h = 0, channels = 0;
  if (!stbi_info_from_memory(bytes.data(), int(bytes.size()), &w, &h, &channels))
    return InvalidInput(name + ": not a PNG or JPEG image (" + std::string(stbi_failure_reason()) + ")");
  if (w < 1 || h < 1 || w > kMaxTextureSide || h > kMaxTextureSide || int64_t(w) * h > kMaxTexturePixels)
    return InvalidInput(
        name + ": a " + std::to_string(w) + "x" + std::to_string(h) +
        " texture is past the limit (16384 a side, 2^24 pixels such as 4096 x 4096); scale it down");
  int dw = 0, dh = 0;
  stbi_uc* pixels = stbi_load_from_memory(bytes.data(), int(bytes.size()), &dw, &dh, &channels, 3);
  if (!pixels)
    return InvalidInput(name + ": the image does not decode (" + std::string(stbi_failure_reason()) + ")");
  Texture t;
  t.width = dw;
  t.height = dh;
  t.srgb = std::make_shared<const std::vector<uint8_t>>(pixels, pixels + size_t(dw) * size_t(dh) * 3);
  t.encoded = std::make_shared<const std::vector<uint8_t>>(bytes.begin(), bytes.end());
  stbi_image_free(pixels);
  if (dw != w || dh != h)
    return InvalidInput(name + ": the image's header and its pixels disagree on its size");
  return t;
}

Result<Texture> TextureCache::Decoded(std::span<const uint8_t> bytes, const std::string& name) {
  // The header's size first, so that the budget is kept before any pixel is decoded.
  int w = 0, h = 0, channels = 0;
  if (bytes.size() <= size_t(INT32_MAX) &&
      stbi_info_from_memory(bytes.data(), int(bytes.size()), &w, &h, &channels) && w > 0 && h > 0 &&
      texels_ + uint64_t(w) * uint64_t(h) > max_texels_)
    return InvalidInput(name + ": decoding this " + std::to_string(w) + "x" + std::to_string(h) +
                        " texture would take the textures past " + std::to_string(max_texels_ >> 20) +
                        " Mi texels (" + std::to_string(3 * (max_texels_ >> 20)) +
                        " MiB) in all; scale them down or raise --max-memory");
  PRT_ASSIGN_OR_RETURN(Texture t, DecodeTexture(bytes, name));
  texels_ += uint64_t(t.width) * uint64_t(t.height);
  return t;
}

Result<Texture> TextureCache::File(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return IoError(path + ": cannot open the file");
  if (!S_ISREG(st.st_mode)) return InvalidInput(path + ": not a regular file");
  const std::pair<uint64_t, uint64_t> id{uint64_t(st.st_dev), uint64_t(st.st_ino)};
  if (const auto it = files_.find(id); it != files_.end()) return it->second;
  PRT_ASSIGN_OR_RETURN(const std::string bytes, ReadFile(path, kMaxTextureFileBytes));
  PRT_ASSIGN_OR_RETURN(Texture t,
                       Decoded({reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()}, path));
  return files_[id] = std::move(t);
}

Result<Texture> TextureCache::Bytes(std::span<const uint8_t> bytes, const std::string& name) {
  const std::string_view view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  std::vector<Texture>& same_key = blobs_[{std::hash<std::string_view>{}(view), bytes.size()}];
  for (const Texture& t : same_key)
    if (std::string_view(reinterpret_cast<const char*>(t.encoded->data()), t.encoded->size()) == view)
      return t;
  PRT_ASSIGN_OR_RETURN(Texture t, Decoded(bytes, name));
  same_key.push_back(t);
  return t;
}

namespace {

// Bilinear lookup of `texture` at image coordinates (s, t), each byte read through `value`.
std::array<float, 3> Bilinear(const Texture& texture, double s, double t,
                              const std::array<float, 256>& value) {
  if (!std::isfinite(s) || !std::isfinite(t)) s = t = 0;
  const double x = s * texture.width - 0.5, y = t * texture.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const float ax = float(x - fx), ay = float(y - fy);
  // Far-out coordinates stay exact enough as 64-bit texel indices before wrapping.
  const int64_t x0 = int64_t(std::clamp(fx, -1e15, 1e15)), y0 = int64_t(std::clamp(fy, -1e15, 1e15));
  std::array<float, 3> out{};
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int px = WrapIndex(x0 + dx, texture.width, texture.wrap_s);
      const int py = WrapIndex(y0 + dy, texture.height, texture.wrap_t);
      const float w = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
      const uint8_t* p = &(*texture.srgb)[(size_t(py) * size_t(texture.width) + size_t(px)) * 3];
      for (int c = 0; c < 3; ++c) out[c] += w * value[p[c]];
    }
  return out;
}

}  // namespace

std::array<float, 3> SampleTexture(const Texture& texture, double s, double t) {
  return Bilinear(texture, s, t, SrgbTable());
}

std::array<float, 3> SampleTextureLinear(const Texture& texture, double s, double t) {
  static const std::array<float, 256> kLinear = [] {
    std::array<float, 256> table{};
    for (int i = 0; i < 256; ++i) table[size_t(i)] = float(i) / 255.0f;
    return table;
  }();
  return Bilinear(texture, s, t, kLinear);
}

namespace {

// The texels a face covers in a texture of width x height by its image coordinates st[6].
double CoveredTexels(const float* st, int width, int height) {
  return 0.5 * std::abs((st[2] - st[0]) * (st[5] - st[1]) - (st[4] - st[0]) * (st[3] - st[1])) * width *
         height;
}

// Per corner of each face f with group[f] >= 0, `width` floats: the average of what sample(f, w, out)
// gives at barycentrics w over the part of each face around the corner's position nearer to it than
// to the face's other corners, weighted by area, over the faces of the same group (the texels the
// vertex stands for, not the one under it). texels(f) is how many texels face f covers, which sets its
// samples. The corners of other faces are left 0.
template <class Sample, class Texels>
std::vector<float> AverageNearCorners(const RawMesh& mesh, std::span<const int32_t> group, size_t width,
                                      const Sample& sample, const Texels& texels) {
  constexpr size_t kMaxWidth = 8;
  const size_t faces = mesh.corner_position.size() / 3;
  struct Sum {
    double value[kMaxWidth] = {};
    double weight = 0;
  };
  std::unordered_map<uint64_t, Sum> sums;  // (position, group)
  const auto key = [](uint32_t position, int32_t g) { return uint64_t(position) << 20 | uint64_t(g); };
  float at[kMaxWidth];
  for (size_t f = 0; f < faces; ++f) {
    if (group[f] < 0) continue;
    const uint32_t* corner = &mesh.corner_position[3 * f];
    const double area =
        Cross(&mesh.positions[3 * corner[0]], &mesh.positions[3 * corner[1]], &mesh.positions[3 * corner[2]]);
    // Enough samples to see every texel the face covers, at least two per corner.
    const double covered = texels(f);
    const int n = int(std::clamp(std::isfinite(covered) ? 2 * covered : 6.0, 6.0, 256.0));
    Sum part[3];
    for (int i = 0; i < n; ++i) {
      // The R2 sequence folded into the triangle: evenly spread, the same every run.
      double a = std::fmod(0.5 + 0.7548776662466927 * (i + 1), 1.0),
             b = std::fmod(0.5 + 0.5698402909980532 * (i + 1), 1.0);
      if (a + b > 1) a = 1 - a, b = 1 - b;
      const double w[3] = {1 - a - b, a, b};
      const int nearest = int(std::max_element(w, w + 3) - w);
      sample(f, w, at);
      for (size_t k = 0; k < width; ++k) part[nearest].value[k] += at[k];
      part[nearest].weight += 1;
    }
    for (int k = 0; k < 3; ++k) {
      Sum& s = sums[key(corner[k], group[f])];
      if (part[k].weight == 0) {  // a sliver: the texel under the corner
        const double w[3] = {k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0};
        sample(f, w, at);
        for (size_t j = 0; j < width; ++j) part[k].value[j] = at[j];
        part[k].weight = 1;
      }
      const double scale = (area > 0 ? area : 1e-30) / part[k].weight;
      for (size_t j = 0; j < width; ++j) s.value[j] += part[k].value[j] * scale;
      s.weight += area > 0 ? area : 1e-30;
    }
  }
  std::vector<float> out(mesh.corner_position.size() * width, 0.0f);
  for (size_t f = 0; f < faces; ++f) {
    if (group[f] < 0) continue;
    for (size_t k = 0; k < 3; ++k) {
      const Sum& s = sums[key(mesh.corner_position[3 * f + k], group[f])];
      for (size_t j = 0; j < width; ++j) out[(3 * f + k) * width + j] = float(s.value[j] / s.weight);
    }
  }
  return out;
}

// The image coordinates at barycentrics w of a face whose corners have st[6].
std::array<double, 2> At(const float* st, const double w[3]) {
  return {w[0] * st[0] + w[1] * st[2] + w[2] * st[4], w[0] * st[1] + w[1] * st[3] + w[2] * st[5]};
}

}  // namespace

void BakeTextureAlbedo(RawMesh& mesh, std::span<const float> uv, std::span<const int32_t> face_texture,
                       const std::vector<Texture>& textures) {
  const std::vector<float> average = AverageNearCorners(
      mesh, face_texture, 3,
      [&](size_t f, const double w[3], float* out) {
        const auto [s, t] = At(&uv[6 * f], w);
        const std::array<float, 3> c = SampleTexture(textures[size_t(face_texture[f])], s, t);
        std::copy(c.begin(), c.end(), out);
      },
      [&](size_t f) {
        const Texture& texture = textures[size_t(face_texture[f])];
        return CoveredTexels(&uv[6 * f], texture.width, texture.height);
      });
  const size_t faces = mesh.corner_position.size() / 3;
  mesh.corner_albedo.resize(mesh.corner_position.size() * 3);
  for (size_t f = 0; f < faces; ++f)
    for (size_t k = 0; k < 3; ++k) {
      float* out = &mesh.corner_albedo[3 * (3 * f + k)];
      const float* factor = &mesh.face_albedo[3 * f];
      for (size_t j = 0; j < 3; ++j)
        out[j] = face_texture[f] < 0 ? factor[j] : average[3 * (3 * f + k) + j] * factor[j];
    }
}

void BakeTextureSpecular(RawMesh& mesh, const MetalRoughnessFaces& faces,
                         const std::vector<Texture>& textures) {
  const size_t count = mesh.corner_position.size() / 3;
  std::vector<int32_t> group(count);
  for (size_t f = 0; f < count; ++f)
    group[f] = faces.base_texture[f] >= 0 || faces.mr_texture[f] >= 0 ? int32_t(faces.material[f]) : -1;
  const std::vector<float> average = AverageNearCorners(
      mesh, group, 7,
      [&](size_t f, const double w[3], float* out) {
        const MetalRoughness& m = faces.materials[faces.material[f]];
        std::array<float, 3> base = m.base;
        if (const int32_t t = faces.base_texture[f]; t >= 0) {
          const auto [s, v] = At(&faces.base_uv[6 * f], w);
          const std::array<float, 3> c = SampleTexture(textures[size_t(t)], s, v);
          for (size_t a = 0; a < 3; ++a) base[a] *= c[a];
        }
        float metallic = m.metallic, roughness = m.roughness;
        if (const int32_t t = faces.mr_texture[f]; t >= 0) {
          const auto [s, v] = At(&faces.mr_uv[6 * f], w);
          const std::array<float, 3> c = SampleTextureLinear(textures[size_t(t)], s, v);
          roughness *= c[1], metallic *= c[2];  // glTF: green is roughness, blue metalness
        }
        for (size_t a = 0; a < 3; ++a) {
          out[a] = base[a] * (1 - metallic);
          out[3 + a] = 0.04f * (1 - metallic) + base[a] * metallic;
        }
        out[6] = roughness;
      },
      [&](size_t f) {
        double texels = 0;
        if (const int32_t t = faces.base_texture[f]; t >= 0)
          texels =
              CoveredTexels(&faces.base_uv[6 * f], textures[size_t(t)].width, textures[size_t(t)].height);
        if (const int32_t t = faces.mr_texture[f]; t >= 0)
          texels = std::max(texels, CoveredTexels(&faces.mr_uv[6 * f], textures[size_t(t)].width,
                                                  textures[size_t(t)].height));
        return texels;
      });
  mesh.corner_albedo.resize(mesh.corner_position.size() * 3);
  mesh.corner_specular.resize(mesh.corner_position.size() * 4);
  for (size_t f = 0; f < count; ++f)
    for (size_t k = 0; k < 3; ++k) {
      const size_t c = 3 * f + k;
      for (size_t j = 0; j < 3; ++j)
        mesh.corner_albedo[3 * c + j] = group[f] < 0 ? mesh.face_albedo[3 * f + j] : average[7 * c + j];
      for (size_t j = 0; j < 4; ++j)
        mesh.corner_specular[4 * c + j] =
            group[f] < 0 ? mesh.face_specular[4 * f + j] : average[7 * c + 3 + j];
    }
}

Result<std::vector<uint8_t>> DiffuseImage(const Texture& base, const Texture* metal_rough,
                                          const std::array<double, 6>& b, const std::array<double, 6>& m,
                                          float metallic) {
  const double det = b[0] * b[4] - b[1] * b[3];
  if (!(std::abs(det) > 1e-12)) return InvalidInput("the base colour's texture transform cannot be inverted");
  const std::array<float, 256>& linear = SrgbTable();
  std::vector<uint8_t> rgb(size_t(base.width) * size_t(base.height) * 3);
  tbb::parallel_for(0, base.height, [&](int y) {
    for (int x = 0; x < base.width; ++x) {
      // The texel's centre in the base image, back to texture coordinates, on to the other image.
      const double u = (x + 0.5) / base.width - b[2], v = (y + 0.5) / base.height - b[5];
      const double s = (b[4] * u - b[1] * v) / det, t = (b[0] * v - b[3] * u) / det;
      const float metal =
          metallic * (metal_rough ? SampleTextureLinear(*metal_rough, m[0] * s + m[1] * t + m[2],
                                                        m[3] * s + m[4] * t + m[5])[2]
                                  : 1.0f);
      const size_t at = (size_t(y) * size_t(base.width) + size_t(x)) * 3;
      for (size_t c = 0; c < 3; ++c)
        rgb[at + c] = EncodeSrgb8(linear[(*base.srgb)[at + c]] * std::clamp(1 - metal, 0.0f, 1.0f));
    }
  });
  return EncodePng(base.width, base.height, rgb);
}

}  // namespace prt
