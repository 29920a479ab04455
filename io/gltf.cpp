// glTF 2.0 (.gltf/.glb), with or without KHR_draco_mesh_compression, through Draco's reader: it
// flattens the node hierarchy (transforms applied) into one mesh and keeps a per-point material
// index, whose baseColorFactor becomes the albedo. Debian's tinygltf is built without Draco, so
// this is the one path that reads both kinds.
#include <draco/io/mesh_io.h>

#include <exception>

#include "io/gltf_check.h"
#include "io/mesh_io.h"

namespace prt {

Result<RawMesh> ReadGltf(const std::string& path, const LoadOptions& options) {
  PRT_RETURN_IF_ERROR(CheckGltf(path));
  std::unique_ptr<draco::Mesh> mesh;
  try {
    auto decoded = draco::ReadMeshFromFile(path);
    if (!decoded.ok()) return InvalidInput(path + ": " + decoded.status().error_msg_string());
    mesh = std::move(decoded).value();
  } catch (const std::exception& e) {
    return InvalidInput(path + ": " + e.what());
  }
  const draco::PointAttribute* position = mesh->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!position || position->num_components() != 3) return InvalidInput(path + ": no 3D positions");
  const draco::PointAttribute* normal = mesh->GetNamedAttribute(draco::GeometryAttribute::NORMAL);
  if (normal && normal->num_components() != 3) normal = nullptr;
  const draco::PointAttribute* material = mesh->GetNamedAttribute(draco::GeometryAttribute::MATERIAL);
  const draco::MaterialLibrary& library = mesh->GetMaterialLibrary();

  RawMesh m;
  const size_t points = mesh->num_points();
  m.positions.resize(points * 3);
  if (normal) m.normals.resize(points * 3);
  std::vector<float> point_albedo(points * 3);
  for (uint32_t p = 0; p < points; ++p) {
    const draco::PointIndex pi(p);
    position->ConvertValue<float>(position->mapped_index(pi), 3, &m.positions[3 * p]);
    if (normal) normal->ConvertValue<float>(normal->mapped_index(pi), 3, &m.normals[3 * p]);
    const float* albedo = options.default_albedo;
    float factor[3];
    if (material) {
      uint32_t index = 0;
      material->ConvertValue<uint32_t>(material->mapped_index(pi), 1, &index);
      if (const draco::Material* mat =
              index < library.NumMaterials() ? library.GetMaterial(int(index)) : nullptr) {
        const draco::Vector4f c = mat->GetColorFactor();
        factor[0] = c[0], factor[1] = c[1], factor[2] = c[2];
        albedo = factor;
      }
    } else if (library.NumMaterials() == 1) {
      const draco::Vector4f c = library.GetMaterial(0)->GetColorFactor();
      factor[0] = c[0], factor[1] = c[1], factor[2] = c[2];
      albedo = factor;
    }
    for (int a = 0; a < 3; ++a) point_albedo[3 * p + a] = albedo[a];
  }
  m.position_albedo = std::move(point_albedo);
  m.corner_position.reserve(size_t(mesh->num_faces()) * 3);
  for (uint32_t f = 0; f < mesh->num_faces(); ++f) {
    const draco::Mesh::Face& face = mesh->face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) m.corner_position.push_back(face[k].value());
  }
  if (normal) m.corner_normal = m.corner_position;
  m.object_names = {"gltf"};
  for (int i = 0; i < int(library.NumMaterials()); ++i)
    if (library.GetMaterial(i)->GetTextureMapByType(draco::TextureMap::COLOR))
      m.warnings.push_back(path + ": the baseColorTexture of material " + std::to_string(i) +
                           " is not read; its baseColorFactor is the albedo");
  return m;
}

}  // namespace prt
