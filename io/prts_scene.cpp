#include "io/prts_scene.h"

#include <cstring>
#include <string_view>
#include <unordered_map>

namespace prt {

Result<PrtsBake> AssembleBake(const PrtsFile& file, unsigned threads) {
  PRT_ASSIGN_OR_RETURN(std::vector<DecodedCluster> clusters, file.DecodeAll(threads));
  PrtsBake out;
  out.info = file.info();
  const Metadata& meta = out.info.meta;
  const size_t stride = meta.sh_stride();
  out.transfer.lmax = int(meta.lmax);
  out.transfer.channels = int(meta.channels);
  out.scene.object_names = {"prts"};
  // Key: the vertex's attribute bytes. Seam copies were quantized from the same floats on the same
  // grids, so they match bit for bit; anything else stays separate.
  std::unordered_map<std::string, uint32_t> seen;
  std::string key;
  for (const DecodedCluster& c : clusters) {
    std::vector<uint32_t> remap(c.vertex_count());
    for (size_t v = 0; v < c.vertex_count(); ++v) {
      key.assign(reinterpret_cast<const char*>(&c.positions[3 * v]), 12);
      key.append(reinterpret_cast<const char*>(&c.normals[3 * v]), 12);
      key.append(reinterpret_cast<const char*>(&c.albedo[3 * v]), 12);
      key.append(reinterpret_cast<const char*>(&c.sh[stride * v]), 4 * stride);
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
    }
    for (uint32_t v : c.triangles) out.scene.triangles.push_back(remap[v]);
  }
  return out;
}

}  // namespace prt
