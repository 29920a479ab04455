// glTF 2.0 (.gltf/.glb), with or without KHR_draco_mesh_compression, through Draco's reader: it
// flattens the node hierarchy (transforms applied) into one mesh and keeps a per-point material
// index, whose baseColorFactor becomes the albedo, times its baseColorTexture (PNG or JPEG, with the
// sampler's wrap modes) where the material has one. Debian's tinygltf is built without Draco, so
// this is the one path that reads both kinds.
#include <draco/io/mesh_io.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>
#include <tuple>

#include "io/gltf_check.h"
#include "io/mesh_io.h"
#include "io/texture.h"

namespace prt {
namespace {

Wrap WrapOf(draco::TextureMap::AxisWrappingMode mode) {
  if (mode == draco::TextureMap::CLAMP_TO_EDGE) return Wrap::kClamp;
  if (mode == draco::TextureMap::MIRRORED_REPEAT) return Wrap::kMirror;
  return Wrap::kRepeat;
}

// Material i's base colour texture (-1: none) in `textures`, each image decoded once however many
// materials sample it the same way. A texture that cannot be read is warned about and left out; a
// malformed one fails.
Result<std::vector<int32_t>> MaterialTextures(const draco::MaterialLibrary& library, const std::string& path,
                                              std::vector<Texture>& textures,
                                              std::vector<std::string>& warnings) {
  std::vector<int32_t> out(library.NumMaterials(), -1);
  std::map<std::tuple<const draco::Texture*, Wrap, Wrap>, int32_t> decoded;
  for (size_t i = 0; i < library.NumMaterials(); ++i) {
    const draco::TextureMap* map = library.GetMaterial(int(i))->GetTextureMapByType(draco::TextureMap::COLOR);
    if (!map || !map->texture()) continue;
    const auto key =
        std::tuple{map->texture(), WrapOf(map->wrapping_mode().s), WrapOf(map->wrapping_mode().t)};
    if (const auto it = decoded.find(key); it != decoded.end()) {
      out[i] = it->second;
      continue;
    }
    const draco::SourceImage& image = map->texture()->source_image();
    const std::string name = path + ": material " + std::to_string(i) + "'s baseColorTexture";
    Result<Texture> texture = InvalidInput(name + " holds no image");
    if (!image.encoded_data().empty()) {
      texture = DecodeTexture(image.encoded_data(), name);
    } else if (!image.filename().empty()) {
      texture = ReadTexture(image.filename());
    }
    if (!texture.ok() && texture.status().code() == StatusCode::kIoError) {
      warnings.push_back(name + " cannot be read; its baseColorFactor is the albedo");
      continue;
    }
    PRT_RETURN_IF_ERROR(texture.status());
    texture->wrap_s = std::get<1>(key);
    texture->wrap_t = std::get<2>(key);
    out[i] = decoded[key] = int32_t(textures.size());
    textures.push_back(std::move(texture).value());
  }
  return out;
}

}  // namespace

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
  // Base colour textures: each face's material (its first corner's point) and texture coordinates.
  std::vector<Texture> textures;
  PRT_ASSIGN_OR_RETURN(const std::vector<int32_t> texture_of,
                       MaterialTextures(library, path, textures, m.warnings));
  if (textures.empty()) return m;
  const size_t faces = m.corner_position.size() / 3;
  std::vector<float> uv(6 * faces, 0.0f);
  std::vector<int32_t> face_texture(faces, -1);
  m.face_albedo.resize(3 * faces);
  size_t untextured = 0;
  for (size_t f = 0; f < faces; ++f) {
    const draco::Mesh::Face& face = mesh->face(draco::FaceIndex(uint32_t(f)));
    std::copy_n(&m.position_albedo[3 * size_t(face[0].value())], 3, &m.face_albedo[3 * f]);
    uint32_t index = 0;
    if (material) material->ConvertValue<uint32_t>(material->mapped_index(face[0]), 1, &index);
    if (index >= texture_of.size() || texture_of[index] < 0) continue;
    const draco::TextureMap* map =
        library.GetMaterial(int(index))->GetTextureMapByType(draco::TextureMap::COLOR);
    const draco::PointAttribute* coords =
        mesh->GetNamedAttribute(draco::GeometryAttribute::TEX_COORD, map->tex_coord_index());
    if (!coords || coords->num_components() != 2) {
      ++untextured;
      continue;
    }
    face_texture[f] = texture_of[index];
    for (int k = 0; k < 3; ++k) {
      float* st = &uv[6 * f + 2 * size_t(k)];
      coords->ConvertValue<float>(coords->mapped_index(face[k]), 2, st);
      st[1] = 1 - st[1];  // Draco's reader turns glTF's v (down the image) into OBJ's (up); back
      for (int a = 0; a < 2; ++a)
        if (!std::isfinite(uv[6 * f + 2 * size_t(k) + size_t(a)]))
          return InvalidInput(path + ": a texture coordinate is NaN or infinite");
    }
  }
  if (untextured)
    m.warnings.push_back(
        path + ": " + std::to_string(untextured) +
        " faces of textured materials have no texture coordinates; their baseColorFactor is the albedo");
  BakeTextureAlbedo(m, uv, face_texture, textures);
  return m;
}

}  // namespace prt
