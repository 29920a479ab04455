#include "io/gltf_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"

namespace prt {
namespace {

constexpr int kFloat = 5126, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// Appends tightly packed accessors to one binary buffer.
struct GlbBuilder {
  std::string bin;
  nlohmann::json views = nlohmann::json::array(), accessors = nlohmann::json::array();

  int Add(const void* data, size_t bytes, int target, int component, size_t count, const char* type,
          nlohmann::json extra = nlohmann::json::object()) {
    bin.resize((bin.size() + 3) / 4 * 4, '\0');  // 4-byte alignment of every view
    views.push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}, {"target", target}});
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
                     const std::vector<float>& colours) {
  const size_t n = scene.vertex_count();
  if (n == 0 || scene.triangle_count() == 0) return InvalidInput(path + ": nothing to export (empty mesh)");
  GlbBuilder b;
  nlohmann::json attributes;
  const Bounds bounds = ComputeBounds(scene.positions);
  attributes["POSITION"] = b.Add(scene.positions.data(), 12 * n, kArrayBuffer, kFloat, n, "VEC3",
                                 {{"min", {bounds.lo[0], bounds.lo[1], bounds.lo[2]}},
                                  {"max", {bounds.hi[0], bounds.hi[1], bounds.hi[2]}}});
  // glTF requires unit normals; decoded (quantized) normals are renormalised in float.
  std::vector<float> normals(scene.normals);
  for (size_t v = 0; v < n; ++v) {
    float* p = &normals[3 * v];
    const float len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int a = 0; a < 3; ++a) p[a] = len > 0 ? p[a] / len : (a == 1 ? 1.0f : 0.0f);
  }
  attributes["NORMAL"] = b.Add(normals.data(), 12 * n, kArrayBuffer, kFloat, n, "VEC3");
  if (colours.size() != 3 * n) return Internal(path + ": colours do not match the vertices");
  attributes["COLOR_0"] = b.Add(colours.data(), 4 * colours.size(), kArrayBuffer, kFloat, n, "VEC3");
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
  const int indices = b.Add(scene.triangles.data(), 4 * scene.triangles.size(), kElementArrayBuffer,
                            kUnsignedInt, scene.triangles.size(), "SCALAR");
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
      {"extensionsUsed", {"KHR_materials_unlit"}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}, {"name", "prtbake"}}}},
      {"materials",
       {{{"name", "baked"},
         {"pbrMetallicRoughness",
          {{"baseColorFactor", {1, 1, 1, 1}}, {"metallicFactor", 0}, {"roughnessFactor", 1}}},
         {"extensions", {{"KHR_materials_unlit", nlohmann::json::object()}}}}}},
      {"meshes",
       {{{"primitives",
          {{{"attributes", attributes}, {"indices", indices}, {"material", 0}, {"mode", 4}}}}}}},
      {"buffers", {{{"byteLength", b.bin.size()}}}},
      {"bufferViews", b.views},
      {"accessors", b.accessors}};
  std::string json = gltf.dump();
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
