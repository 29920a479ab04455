#include "io/gltf_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"
#include "io/image_io.h"
#include "pipeline/core/json_text.h"
#include "prts/lightmap.h"

namespace prt {
namespace {

constexpr int kFloat = 5126, kUnsignedInt = 5125, kByte = 5120, kShort = 5122, kUnsignedShort = 5123;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// Appends tightly packed accessors to one binary buffer.
struct GlbBuilder {
  std::string bin;
  nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array();

  // `stride`, when not 0, is the view's byteStride (quantized vertex attributes are padded to 4).
  int Add(const void* data, size_t bytes, int target, int component, size_t count, const char* type,
          nlohmann::json extra = nlohmann::json::object(), size_t stride = 0) {
    bin.resize((bin.size() + 3) / 4 * 4, '\0');  // 4-byte alignment of every view
    views.push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}, {"target", target}});
    if (stride) views.back()["byteStride"] = stride;
    bin.append(static_cast<const char*>(data), bytes);
    nlohmann::json a = {
        {"bufferView", views.size() - 1}, {"componentType", component}, {"count", count}, {"type", type}};
    a.update(extra);
    accessors.push_back(a);
    return int(accessors.size() - 1);
  }
};

}  // namespace

Status WriteBakedGlb(const std::string& path, const Scene& scene, const Transfer& transfer,
                     const std::vector<float>& colours, bool quantize, const GlbLight* light,
                     const GlbLightmap* lightmap) {
  const size_t n = scene.vertex_count();
  if (n == 0 || scene.triangle_count() == 0) return InvalidInput(path + ": nothing to export (empty mesh)");
  if (lightmap && (scene.lightmap_uv.size() != 2 * n ||
                   lightmap->texels.size() != size_t(lightmap->size) * lightmap->size * transfer.stride()))
    return Internal(path + ": the lightmap does not match the mesh");
  GlbBuilder b;
  nlohmann::json attributes;
  const Bounds bounds = ComputeBounds(scene.positions);
  // glTF requires unit normals; decoded (quantized) normals are renormalised in float.
  std::vector<float> normals(scene.normals);
  for (size_t v = 0; v < n; ++v) {
    float* p = &normals[3 * v];
    const float len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int a = 0; a < 3; ++a) p[a] = len > 0 ? p[a] / len : (a == 1 ? 1.0f : 0.0f);
  }
  if (colours.size() != 3 * n) return Internal(path + ": colours do not match the vertices");
  nlohmann::json node = {{"mesh", 0}, {"name", "prtbake"}};
  if (quantize) {
    // q = round((p - centre) / half * 32767). A normalized SHORT reads as q / 32767 in [-1, 1], so
    // p = centre + half * (q / 32767): the node's translation and (uniform, so that normals need no
    // correction) scale `half`.
    double centre[3], half = 0;
    for (int a = 0; a < 3; ++a) {
      centre[a] = 0.5 * (double(bounds.lo[a]) + bounds.hi[a]);
      half = std::max(half, 0.5 * (double(bounds.hi[a]) - bounds.lo[a]));
    }
    if (!(half > 0)) half = 1;
    std::vector<int16_t> q(4 * n, 0);
    std::vector<uint16_t> c(4 * n, 0);
    std::vector<int8_t> qn(4 * n, 0);
    int lo[3] = {32767, 32767, 32767}, hi[3] = {-32767, -32767, -32767};
    for (size_t v = 0; v < n; ++v)
      for (int a = 0; a < 3; ++a) {
        const double x = (scene.positions[3 * v + size_t(a)] - centre[a]) / half * 32767.0;
        const int16_t value = int16_t(std::clamp(std::lround(x), -32767L, 32767L));
        q[4 * v + size_t(a)] = value;
        lo[a] = std::min(lo[a], int(value)), hi[a] = std::max(hi[a], int(value));
        qn[4 * v + size_t(a)] =
            int8_t(std::clamp(std::lround(normals[3 * v + size_t(a)] * 127.0f), -127L, 127L));
        c[4 * v + size_t(a)] =
            uint16_t(std::lround(std::clamp(colours[3 * v + size_t(a)], 0.0f, 1.0f) * 65535.0f));
      }
    attributes["POSITION"] =
        b.Add(q.data(), 2 * q.size(), kArrayBuffer, kShort, n, "VEC3",
              {{"normalized", true}, {"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}}, 8);
    attributes["NORMAL"] =
        b.Add(qn.data(), qn.size(), kArrayBuffer, kByte, n, "VEC3", {{"normalized", true}}, 4);
    attributes["COLOR_0"] =
        b.Add(c.data(), 2 * c.size(), kArrayBuffer, kUnsignedShort, n, "VEC3", {{"normalized", true}}, 8);
    node["translation"] = {centre[0], centre[1], centre[2]};
    node["scale"] = {half, half, half};
  } else {
    attributes["POSITION"] = b.Add(scene.positions.data(), 12 * n, kArrayBuffer, kFloat, n, "VEC3",
                                   {{"min", {bounds.lo[0], bounds.lo[1], bounds.lo[2]}},
                                    {"max", {bounds.hi[0], bounds.hi[1], bounds.hi[2]}}});
    attributes["NORMAL"] = b.Add(normals.data(), 12 * n, kArrayBuffer, kFloat, n, "VEC3");
    attributes["COLOR_0"] = b.Add(colours.data(), 4 * colours.size(), kArrayBuffer, kFloat, n, "VEC3");
  }
  const size_t k = size_t(transfer.coeff_count()), groups = (k + 3) / 4;
  const char* channel_names[3] = {"R", "G", "B"};
  std::vector<float> group(4 * n);
  for (int c = 0; c < transfer.channels; ++c)
    for (size_t g = 0; g < groups; ++g) {
      for (size_t v = 0; v < n; ++v)
        for (size_t j = 0; j < 4; ++j) {
          const size_t coeff = 4 * g + j;
          group[4 * v + j] = coeff < k ? transfer.vertex(v)[size_t(c) * k + coeff] : 0.0f;
        }
      const std::string name =
          "_T" + std::string(transfer.channels == 1 ? "" : channel_names[c]) + std::to_string(g);
      attributes[name] = b.Add(group.data(), 4 * group.size(), kArrayBuffer, kFloat, n, "VEC4");
    }
  const auto add_indices = [&](const std::vector<uint32_t>& triangles) {
    if (quantize && n <= 65535) {
      const std::vector<uint16_t> short_indices(triangles.begin(), triangles.end());
      return b.Add(short_indices.data(), 2 * short_indices.size(), kElementArrayBuffer, kUnsignedShort,
                   short_indices.size(), "SCALAR");
    }
    return b.Add(triangles.data(), 4 * triangles.size(), kElementArrayBuffer, kUnsignedInt, triangles.size(),
                 "SCALAR");
  };
  const nlohmann::json unlit = {{"KHR_materials_unlit", nlohmann::json::object()}};
  nlohmann::json primitives = nlohmann::json::array(), materials = nlohmann::json::array();
  nlohmann::json textures = nlohmann::json::array(), images = nlohmann::json::array();
  nlohmann::json samplers = nlohmann::json::array();
  if (scene.textured()) {
    // One primitive per material: its colour and image multiply COLOR_0, the baked lighting of the
    // material-free surface, as glTF multiplies a base colour by the vertex colour.
    attributes["TEXCOORD_0"] = b.Add(scene.uv.data(), 4 * scene.uv.size(), kArrayBuffer, kFloat, n, "VEC2");
    std::vector<std::vector<uint32_t>> by_material(scene.materials.size());
    for (size_t t = 0; t < scene.triangle_count(); ++t) {
      const uint32_t* tri = &scene.triangles[3 * t];
      by_material[scene.material[tri[0]]].insert(by_material[scene.material[tri[0]]].end(), tri, tri + 3);
    }
    for (const SceneImage& image : scene.images) {
      const bool jpeg = image.bytes.size() >= 2 && image.bytes[0] == 0xff && image.bytes[1] == 0xd8;
      b.bin.resize((b.bin.size() + 3) / 4 * 4, '\0');
      b.views.push_back({{"buffer", 0}, {"byteOffset", b.bin.size()}, {"byteLength", image.bytes.size()}});
      b.bin.append(reinterpret_cast<const char*>(image.bytes.data()), image.bytes.size());
      images.push_back({{"name", image.name},
                        {"bufferView", b.views.size() - 1},
                        {"mimeType", jpeg ? "image/jpeg" : "image/png"}});
    }
    const int wrap_modes[3] = {10497, 33071, 33648};  // repeat, clamp to edge, mirrored repeat
    for (size_t m = 0; m < scene.materials.size(); ++m) {
      const SurfaceMaterial& mat = scene.materials[m];
      nlohmann::json pbr = {
          {"baseColorFactor", {mat.base_colour[0], mat.base_colour[1], mat.base_colour[2], 1}},
          {"metallicFactor", 0},
          {"roughnessFactor", 1}};
      if (mat.image >= 0) {
        samplers.push_back({{"wrapS", wrap_modes[mat.wrap_s]}, {"wrapT", wrap_modes[mat.wrap_t]}});
        textures.push_back({{"source", mat.image}, {"sampler", samplers.size() - 1}});
        pbr["baseColorTexture"] = {{"index", textures.size() - 1}};
      }
      materials.push_back({{"name", mat.name}, {"pbrMetallicRoughness", pbr}, {"extensions", unlit}});
      if (!by_material[m].empty())
        primitives.push_back({{"attributes", attributes},
                              {"indices", add_indices(by_material[m])},
                              {"material", m},
                              {"mode", 4}});
    }
  } else {
    materials.push_back({{"name", "baked"},
                         {"pbrMetallicRoughness",
                          {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0}, {"roughnessFactor", 1}}},
                         {"extensions", unlit}});
    primitives.push_back({{"attributes", attributes},
                          {"indices", add_indices(scene.triangles)},
                          {"material", 0},
                          {"mode", 4}});
  }
  nlohmann::json lightmap_extras;
  if (lightmap) {
    // The lightmap coordinates on every primitive (TEXCOORD_1 beside a textured bake's TEXCOORD_0,
    // else TEXCOORD_0: glTF numbers the sets without gaps), and one PNG per channel and coefficient
    // group, its bytes on a range fitted per coefficient.
    const uint32_t size = lightmap->size;
    const size_t stride = transfer.stride(), texels = size_t(size) * size;
    const uint32_t coordinates =
        b.Add(scene.lightmap_uv.data(), 4 * scene.lightmap_uv.size(), kArrayBuffer, kFloat, n, "VEC2");
    const int set = scene.textured() ? 1 : 0;
    for (nlohmann::json& p : primitives) p["attributes"]["TEXCOORD_" + std::to_string(set)] = coordinates;
    // The bytes are 8-bit codes on the file's own kind of fitted ranges (prts/lightmap.h).
    LightmapTable bytes;
    bytes.bits = 8;
    FitLightmapRanges(lightmap->texels, uint32_t(stride), bytes);
    nlohmann::json offsets = nlohmann::json::array(), scales = nlohmann::json::array(),
                   list = nlohmann::json::array();
    samplers.push_back({{"magFilter", 9729}, {"minFilter", 9729}, {"wrapS", 33071}, {"wrapT", 33071}});
    const size_t sampler = samplers.size() - 1;
    for (int c = 0; c < transfer.channels; ++c)
      for (size_t g = 0; g < groups; ++g) {
        std::vector<uint8_t> rgba(4 * texels, 0);
        for (size_t x = 0; x < texels; ++x)
          for (size_t j = 0; j < 4; ++j) {
            const size_t coeff = 4 * g + j;
            if (coeff < k)
              rgba[4 * x + j] = uint8_t(QuantizeTexel(bytes, size_t(c) * k + coeff,
                                                      lightmap->texels[x * stride + size_t(c) * k + coeff]));
          }
        PRT_ASSIGN_OR_RETURN(const std::vector<uint8_t> png, EncodePng(int(size), int(size), rgba, 4));
        b.bin.resize((b.bin.size() + 3) / 4 * 4, '\0');
        b.views.push_back({{"buffer", 0}, {"byteOffset", b.bin.size()}, {"byteLength", png.size()}});
        b.bin.append(reinterpret_cast<const char*>(png.data()), png.size());
        images.push_back({{"name", "lightmap " + std::string(transfer.channels == 1 ? "" : channel_names[c]) +
                                       std::to_string(g)},
                          {"bufferView", b.views.size() - 1},
                          {"mimeType", "image/png"}});
        textures.push_back({{"source", images.size() - 1}, {"sampler", sampler}});
        list.push_back(textures.size() - 1);
        for (size_t j = 0; j < 4; ++j) {
          const size_t coeff = 4 * g + j, r = size_t(c) * k + coeff;
          offsets.push_back(coeff < k ? bytes.min[r] : 0.0f);
          scales.push_back(coeff < k ? bytes.step[r] * 255.0f : 0.0f);
        }
      }
    lightmap_extras = {
        {"size", size},
        {"texcoord", scene.textured() ? 1 : 0},
        {"textures", list},
        {"offset", offsets},
        {"scale", scales},
        {"meaning",
         "texture i holds the coefficients 4g..4g+3 of channel c (i = c * groups + g, as _T*) at "
         "TEXCOORD_<texcoord>: value = offset[4i+j] + scale[4i+j] * byte/255, filtered bilinearly"}};
  }
  b.bin.resize((b.bin.size() + 3) / 4 * 4, '\0');

  nlohmann::json gltf = {
      {"asset",
       {{"version", "2.0"},
        {"generator", "prtbake"},
        {"extras",
         {{"prt_lmax", transfer.lmax},
          {"prt_channels", transfer.channels},
          {"prt_sh",
           "real orthonormal SH, Condon-Shortley phase, k = l(l+1)+m; exit transfer with albedo/pi: L = l.t"},
          {"prt_attributes", transfer.channels == 1
                                 ? "_T<g>: coefficients 4g..4g+3"
                                 : "_T<R|G|B><g>: that channel's coefficients 4g..4g+3"}}}}},
      {"extensionsUsed", quantize ? nlohmann::json{"KHR_materials_unlit", "KHR_mesh_quantization"}
                                  : nlohmann::json{"KHR_materials_unlit"}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {node}},
      {"materials", materials},
      {"meshes", {{{"primitives", primitives}}}},
      {"buffers", {{{"byteLength", b.bin.size()}}}},
      {"bufferViews", b.views},
      {"accessors", b.accessors}};
  if (quantize) gltf["extensionsRequired"] = {"KHR_mesh_quantization"};
  if (!images.empty()) {
    gltf["images"] = images;
    gltf["textures"] = textures;
    gltf["samplers"] = samplers;
  }
  if (lightmap) gltf["asset"]["extras"]["prt_lightmap"] = lightmap_extras;
  if (light) {
    const int count = light->light.coeff_count();
    const auto channel = [&](int c) {
      return std::vector<float>(light->light.coeffs.begin() + c * count,
                                light->light.coeffs.begin() + (c + 1) * count);
    };
    gltf["asset"]["extras"]["prt_light"] = {
        {"source", light->source},
        {"lmax", light->light.lmax},
        {"r", channel(0)},
        {"g", channel(1)},
        {"b", channel(2)},
        {"exposure", light->exposure},
        {"convention", "this file's SH (prt_sh): dot it with _T* per channel for the exit radiance"}};
  }
  std::string json = DumpJson(gltf);
  json.resize((json.size() + 3) / 4 * 4, ' ');

  std::string glb;
  const auto put32 = [&](uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
  const uint64_t total = 12 + 8 + json.size() + 8 + b.bin.size();
  if (total > UINT32_MAX) return Unsupported(path + ": the mesh is too large for one .glb (4 GiB)");
  put32(0x46546C67);  // "glTF"
  put32(2);
  put32(uint32_t(total));
  put32(uint32_t(json.size()));
  put32(0x4E4F534A);  // "JSON"
  glb += json;
  put32(uint32_t(b.bin.size()));
  put32(0x004E4942);  // "BIN\0"
  glb += b.bin;
  return WriteFileAtomically(path, glb);
}

}  // namespace prt
