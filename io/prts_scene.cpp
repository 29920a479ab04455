#include "io/prts_scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "prts/glossy.h"

namespace prt {
namespace {

// The camera the provenance records (prtbake writes the scene's own), if it is well formed.
std::optional<Camera> CameraOf(const std::string& provenance) {
  const nlohmann::json j = nlohmann::json::parse(provenance, nullptr, false);
  if (!j.is_object() || !j.contains("camera")) return std::nullopt;
  const nlohmann::json& c = j["camera"];
  Camera cam;
  const auto vec3 = [&](const char* key, std::array<float, 3>& out) {
    if (!c.is_object() || !c.contains(key) || !c[key].is_array() || c[key].size() != 3) return false;
    for (int a = 0; a < 3; ++a) {
      if (!c[key][a].is_number()) return false;
      out[a] = c[key][a].get<float>();
      if (!std::isfinite(out[a])) return false;
    }
    return true;
  };
  if (!vec3("eye", cam.eye) || !vec3("target", cam.target) || !vec3("up", cam.up)) return std::nullopt;
  if (!c.contains("fov_degrees") || !c["fov_degrees"].is_number()) return std::nullopt;
  cam.fov_degrees = c["fov_degrees"].get<float>();
  if (!CheckCamera(cam).ok()) return std::nullopt;
  return cam;
}

}  // namespace

Result<PrtsBake> AssembleBake(const PrtsFile& file, unsigned threads) {
  PRT_ASSIGN_OR_RETURN(std::vector<DecodedCluster> clusters, file.DecodeVerified(threads));
  PrtsBake out;
  out.info = file.info();
  const Metadata& meta = out.info.meta;
  const size_t stride = meta.sh_stride();
  out.transfer.lmax = int(meta.lmax);
  out.transfer.channels = int(meta.channels);
  out.transfer.bounces = int(out.info.bounces);
  out.scene.object_names = {"prts"};
  // Key: the vertex's attribute bytes. Seam copies were quantized from the same floats on the same
  // grids, so they match bit for bit; anything else stays separate.
  std::unordered_map<std::string, uint32_t> seen;
  std::string key;
  const GlossyTable& glossy = out.info.glossy;
  const size_t basis = glossy.basis;
  out.matrix_form = glossy.form(int(meta.lmax), int(meta.channels));
  const size_t floats = out.matrix_form.floats();
  for (const DecodedCluster& c : clusters) {
    std::vector<uint32_t> remap(c.vertex_count());
    for (size_t v = 0; v < c.vertex_count(); ++v) {
      c.VertexIdentity(v, key);
      key.append(reinterpret_cast<const char*>(&c.albedo[3 * v]), 12);
      key.append(reinterpret_cast<const char*>(&c.sh[stride * v]), 4 * stride);
      if (!glossy.empty()) {
        key.append(reinterpret_cast<const char*>(&c.glossy_cluster[v]), 4);
        key.append(reinterpret_cast<const char*>(&c.glossy_weights[basis * v]), 4 * basis);
        key.append(reinterpret_cast<const char*>(&c.specular[4 * v]), 16);
      }
      const auto [it, inserted] = seen.emplace(key, uint32_t(out.scene.vertex_count()));
      remap[v] = it->second;
      if (!inserted) {
        ++out.welded;
        continue;
      }
      out.scene.positions.insert(out.scene.positions.end(), &c.positions[3 * v], &c.positions[3 * v + 3]);
      out.scene.normals.insert(out.scene.normals.end(), &c.normals[3 * v], &c.normals[3 * v + 3]);
      out.scene.albedo.insert(out.scene.albedo.end(), &c.albedo[3 * v], &c.albedo[3 * v + 3]);
      out.scene.object_id.push_back(0);
      out.transfer.coeffs.insert(out.transfer.coeffs.end(), &c.sh[stride * v], &c.sh[stride * (v + 1)]);
      if (!c.uv.empty()) {
        out.scene.uv.insert(out.scene.uv.end(), &c.uv[2 * v], &c.uv[2 * v + 2]);
        out.scene.material.push_back(c.material[v]);
      }
      if (!c.lightmap_uv.empty())
        out.scene.lightmap_uv.insert(out.scene.lightmap_uv.end(), &c.lightmap_uv[2 * v],
                                     &c.lightmap_uv[2 * v + 2]);
      if (!glossy.empty()) {
        out.matrices.resize(out.matrices.size() + floats);
        CpcaMatrix(CpcaOf(glossy, meta, c.glossy_cluster, c.glossy_weights), v,
                   &out.matrices[out.matrices.size() - floats]);
        out.specular.insert(out.specular.end(), &c.specular[4 * v], &c.specular[4 * v + 4]);
      }
    }
    for (uint32_t v : c.triangles) out.scene.triangles.push_back(remap[v]);
  }
  if (!out.info.lightmap.empty()) {
    PRT_ASSIGN_OR_RETURN(out.lightmap, file.DecodeLightmap());
  }
  out.scene.camera = CameraOf(meta.provenance);
  for (const FileMaterial& m : out.info.materials.materials) {
    SurfaceMaterial sm;
    sm.name = m.name;
    std::copy_n(m.base_colour, 3, sm.base_colour.begin());
    sm.image = m.image;
    sm.wrap_s = uint8_t(m.wrap_s), sm.wrap_t = uint8_t(m.wrap_t);
    out.scene.materials.push_back(sm);
  }
  for (const FileImage& image : out.info.materials.images)
    out.scene.images.push_back({image.name, image.bytes});
  return out;
}

}  // namespace prt
