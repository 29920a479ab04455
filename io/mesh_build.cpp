#include "io/mesh_build.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "io/mesh_io.h"

namespace prt {
namespace {

bool AllFinite(const std::vector<float>& values) {
  return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
}

}  // namespace

float SrgbToLinear(double c) { return float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4)); }

uint8_t EncodeSrgb8(float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1 / 2.4f) - 0.055f;
  return uint8_t(std::lround(s * 255));
}

Result<std::string> ReadFile(const std::string& path, uint64_t max_bytes) {
  // Only regular files: a device (/dev/zero) would grow memory without end and a FIFO would block
  // for ever. The size is known before anything is allocated.
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return IoError(path + ": cannot open the file");
  if (!std::filesystem::is_regular_file(status)) return InvalidInput(path + ": not a regular file");
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return IoError(path + ": cannot read its size");
  if (size > max_bytes)
    return InvalidInput(path + ": " + std::to_string(size) + " bytes, more than the " +
                        std::to_string(max_bytes) + " this kind of file may have");
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError(path + ": cannot open the file");
  std::string bytes(size_t(size), '\0');
  if (!in.read(bytes.data(), std::streamsize(size)) || in.gcount() != std::streamsize(size))
    return IoError(path + ": read failed");
  // A UTF-8 byte-order mark (as some Windows tools write) before a text format's first line.
  if (bytes.size() >= 3 && bytes.compare(0, 3, "\xEF\xBB\xBF") == 0) bytes.erase(0, 3);
  return bytes;
}

Status CheckRawMesh(const RawMesh& mesh, const std::string& source) {
  const size_t position_count = mesh.positions.size() / 3, normal_count = mesh.normals.size() / 3;
  if (!AllFinite(mesh.positions)) return InvalidInput(source + ": a position is NaN or infinite");
  if (!AllFinite(mesh.normals)) return InvalidInput(source + ": a normal is NaN or infinite");
  if (!AllFinite(mesh.position_albedo) || !AllFinite(mesh.face_albedo) || !AllFinite(mesh.corner_albedo))
    return InvalidInput(source + ": a colour is NaN or infinite");
  if (!mesh.corner_specular.empty() && (mesh.corner_specular.size() != 4 * mesh.corner_position.size() ||
                                        mesh.face_specular.size() != 4 * (mesh.corner_position.size() / 3)))
    return Internal(source + ": the specular does not match the triangles");
  if (!AllFinite(mesh.face_specular) || !AllFinite(mesh.corner_specular))
    return InvalidInput(source + ": a specular value is NaN or infinite");
  if (!mesh.corner_lightmap.empty() && mesh.corner_lightmap.size() != 2 * mesh.corner_position.size())
    return Internal(source + ": the lightmap coordinates do not match the triangles");
  if (!AllFinite(mesh.corner_lightmap))
    return InvalidInput(source + ": a lightmap coordinate is NaN or infinite");
  if (!mesh.materials.empty()) {
    if (mesh.corner_uv.size() != 2 * mesh.corner_position.size() ||
        mesh.face_material.size() != mesh.corner_position.size() / 3)
      return Internal(source + ": texture coordinates or materials do not match the triangles");
    if (!AllFinite(mesh.corner_uv)) return InvalidInput(source + ": a texture coordinate is NaN or infinite");
    for (uint32_t m : mesh.face_material)
      if (m >= mesh.materials.size()) return Internal(source + ": a triangle names no material");
    for (const SurfaceMaterial& m : mesh.materials)
      if (m.image >= int32_t(mesh.images.size())) return Internal(source + ": a material names no image");
  }
  for (size_t i = 0; i < mesh.corner_position.size(); ++i) {
    if (mesh.corner_position[i] >= position_count)
      return InvalidInput(source + ": triangle " + std::to_string(i / 3) + " uses vertex " +
                          std::to_string(mesh.corner_position[i]) + " of " + std::to_string(position_count));
    if (!mesh.corner_normal.empty() && mesh.corner_normal[i] >= normal_count)
      return InvalidInput(source + ": triangle " + std::to_string(i / 3) + " uses normal " +
                          std::to_string(mesh.corner_normal[i]) + " of " + std::to_string(normal_count));
  }
  return Status::Ok();
}

KeptFaces KeepNondegenerateFaces(const RawMesh& mesh) {
  const size_t triangle_count = mesh.corner_position.size() / 3;
  KeptFaces kept;
  kept.face.reserve(triangle_count);
  kept.normal.reserve(triangle_count * 3);
  for (size_t f = 0; f < triangle_count; ++f) {
    const uint32_t* c = &mesh.corner_position[3 * f];
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
    const float *a = &mesh.positions[3 * c[0]], *b = &mesh.positions[3 * c[1]],
                *d = &mesh.positions[3 * c[2]];
    const std::array<double, 3> n = TriangleNormal(a, b, d);
    const double area2 = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    double longest = 0;
    for (int e = 0; e < 3; ++e) {
      const float *p = &mesh.positions[3 * c[e]], *q = &mesh.positions[3 * c[(e + 1) % 3]];
      double l2 = 0;
      for (int a2 = 0; a2 < 3; ++a2) l2 += (double(p[a2]) - q[a2]) * (double(p[a2]) - q[a2]);
      longest = std::max(longest, l2);
    }
    if (!(area2 > 1e-12 * longest)) continue;
    kept.face.push_back(uint32_t(f));
    kept.normal.insert(kept.normal.end(), n.begin(), n.end());
  }
  return kept;
}

namespace {

double Length(const double v[3]) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// Faces around a position beyond this many are not compared with each other: no modelled surface
// has thousands of faces at a crease vertex, and past it corners keep their face's normal, so the
// time stays linear whatever the valence.
constexpr uint32_t kMaxCreaseValence = 1024;

}  // namespace

CornerNormals::CornerNormals(const RawMesh& mesh, const KeptFaces& kept, float crease_degrees)
    : mesh_(mesh),
      kept_(kept),
      computed_(mesh.corner_normal.empty()),
      crease_cos_(std::cos(crease_degrees * std::numbers::pi / 180)) {
  if (!computed_) return;
  const size_t position_count = mesh.positions.size() / 3;
  start_.assign(position_count + 1, 0);
  for (uint32_t f : kept.face)
    for (int k = 0; k < 3; ++k) ++start_[mesh.corner_position[3 * f + k] + 1];
  for (size_t p = 0; p < position_count; ++p) start_[p + 1] += start_[p];
  incident_.resize(start_.back());
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (uint32_t i = 0; i < kept.size(); ++i)
    for (int k = 0; k < 3; ++k) incident_[fill[mesh.corner_position[3 * kept.face[i] + k]]++] = i;
  // A position whose faces all lie within half the crease angle of their mean normal has them all
  // within the crease angle of each other: every corner there gets the sum of all of them.
  smooth_.assign(position_count, 0);
  smooth_sum_.assign(3 * position_count, 0.0);
  const double half_crease_cos = std::cos(crease_degrees * std::numbers::pi / 360);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, position_count, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p != r.end(); ++p) {
          double sum[3] = {0, 0, 0}, unit[3] = {0, 0, 0};
          for (uint32_t j = start_[p]; j < start_[p + 1]; ++j) {
            const double* g = &kept.normal[3 * incident_[j]];
            const double gl = Length(g);
            for (int a = 0; a < 3; ++a) sum[a] += g[a], unit[a] += g[a] / gl;
          }
          const double ul = Length(unit);
          bool all_close = ul > 0;
          for (uint32_t j = start_[p]; all_close && j < start_[p + 1]; ++j) {
            const double* g = &kept.normal[3 * incident_[j]];
            all_close =
                (unit[0] * g[0] + unit[1] * g[1] + unit[2] * g[2]) >= half_crease_cos * ul * Length(g);
          }
          smooth_[p] = all_close;
          for (int a = 0; a < 3; ++a) smooth_sum_[3 * p + a] = sum[a];
        }
      });
}

void CornerNormals::Normal(size_t i, int k, float out[3]) const {
  const uint32_t f = kept_.face[i];
  const uint32_t p = mesh_.corner_position[3 * f + k];
  const double* fn = &kept_.normal[3 * i];
  double n[3] = {0, 0, 0};
  if (!computed_) {
    const float* given = &mesh_.normals[3 * mesh_.corner_normal[3 * f + k]];
    n[0] = given[0], n[1] = given[1], n[2] = given[2];
  }
  double len = Length(n);
  if (len == 0 && computed_ && smooth_[p]) {
    for (int a = 0; a < 3; ++a) n[a] = smooth_sum_[3 * p + a];
    len = Length(n);
  }
  if (len == 0) {  // computed (or a zero normal in the file): the faces within the crease angle
    const double fl = Length(fn);
    const bool compare = computed_ && start_[p + 1] - start_[p] <= kMaxCreaseValence;
    for (uint32_t j = compare ? start_[p] : 0; compare && j < start_[p + 1]; ++j) {
      const double* gn = &kept_.normal[3 * incident_[j]];
      if ((fn[0] * gn[0] + fn[1] * gn[1] + fn[2] * gn[2]) >= crease_cos_ * fl * Length(gn))
        for (int a = 0; a < 3; ++a) n[a] += gn[a];  // area-weighted: |gn| = 2 * area
    }
    len = Length(n);
    if (len == 0) {
      for (int a = 0; a < 3; ++a) n[a] = fn[a];
      len = fl;
    }
  }
  for (int a = 0; a < 3; ++a) out[a] = float(n[a] / len);
}

VertexWelder::VertexWelder(const RawMesh& mesh, Scene& scene)
    : mesh_(mesh), scene_(scene), first_vertex_(mesh.positions.size() / 3, UINT32_MAX) {}

void VertexWelder::AddCorner(uint32_t p, const float attributes[6], uint32_t object, const float* uv,
                             uint32_t material, const float* specular, const float* lightmap) {
  uint32_t v = first_vertex_[p];
  for (; v != UINT32_MAX; v = next_vertex_[v]) {
    const float *n = &scene_.normals[3 * size_t(v)], *c = &scene_.albedo[3 * size_t(v)];
    if (n[0] == attributes[0] && n[1] == attributes[1] && n[2] == attributes[2] && c[0] == attributes[3] &&
        c[1] == attributes[4] && c[2] == attributes[5] && scene_.object_id[v] == object &&
        (!uv || (scene_.uv[2 * size_t(v)] == uv[0] && scene_.uv[2 * size_t(v) + 1] == uv[1] &&
                 scene_.material[v] == material)) &&
        (!specular || std::equal(specular, specular + 4, &scene_.specular[4 * size_t(v)])) &&
        (!lightmap || std::equal(lightmap, lightmap + 2, &scene_.lightmap_uv[2 * size_t(v)])))
      break;
  }
  if (v == UINT32_MAX) {
    v = uint32_t(scene_.vertex_count());
    next_vertex_.push_back(first_vertex_[p]);
    first_vertex_[p] = v;
    scene_.positions.insert(scene_.positions.end(), &mesh_.positions[3 * p], &mesh_.positions[3 * p] + 3);
    scene_.normals.insert(scene_.normals.end(), attributes, attributes + 3);
    scene_.albedo.insert(scene_.albedo.end(), attributes + 3, attributes + 6);
    scene_.object_id.push_back(object);
    if (uv) {
      scene_.uv.insert(scene_.uv.end(), uv, uv + 2);
      scene_.material.push_back(material);
    }
    if (specular) scene_.specular.insert(scene_.specular.end(), specular, specular + 4);
    if (lightmap) scene_.lightmap_uv.insert(scene_.lightmap_uv.end(), lightmap, lightmap + 2);
  }
  scene_.triangles.push_back(v);
}

Result<Scene> BuildScene(RawMesh mesh, const std::string& source, const LoadOptions& options,
                         LoadReport* report) {
  if (report) report->warnings.insert(report->warnings.end(), mesh.warnings.begin(), mesh.warnings.end());
  PRT_RETURN_IF_ERROR(CheckRawMesh(mesh, source));
  // Lightmap coordinates asked for but given by no corner: the scene has none (not a refusal).
  if (std::all_of(mesh.corner_lightmap.begin(), mesh.corner_lightmap.end(),
                  [](float s) { return s == -1.0f; }))
    mesh.corner_lightmap.clear();

  const size_t triangle_count = mesh.corner_position.size() / 3;
  const KeptFaces kept = KeepNondegenerateFaces(mesh);
  if (report) report->degenerate_dropped = triangle_count - kept.size();
  if (kept.face.empty())
    return InvalidInput(
        source + ": no triangles" +
        (triangle_count ? " (all " + std::to_string(triangle_count) + " degenerate)" : std::string()));
  if (report) report->normals_computed = mesh.corner_normal.empty();
  const CornerNormals normals(mesh, kept, options.crease_degrees);

  // Each corner's normal and albedo (nx ny nz r g b) for kept faces [first, last), in parallel.
  std::vector<float> corner_attributes;
  const auto compute_corners = [&](size_t first, size_t last) {
    corner_attributes.resize(6 * 3 * (last - first));
    tbb::parallel_for(
        tbb::blocked_range<size_t>(first, last, 1024), [&](const tbb::blocked_range<size_t>& r) {
          for (size_t i = r.begin(); i != r.end(); ++i) {
            const uint32_t f = kept.face[i];
            for (int k = 0; k < 3; ++k) {
              float* out = &corner_attributes[6 * (3 * (i - first) + k)];
              normals.Normal(i, k, out);
              const uint32_t p = mesh.corner_position[3 * f + k];
              const float* albedo = !mesh.corner_albedo.empty()     ? &mesh.corner_albedo[3 * (3 * f + k)]
                                    : !mesh.face_albedo.empty()     ? &mesh.face_albedo[3 * f]
                                    : !mesh.position_albedo.empty() ? &mesh.position_albedo[3 * p]
                                                                    : options.default_albedo;
              for (int a = 0; a < 3; ++a) out[3 + a] = std::clamp(albedo[a], 0.0f, 1.0f);
            }
          }
        });
  };

  Scene scene;
  scene.object_names = mesh.object_names;
  scene.camera = mesh.camera;
  const bool textured = !mesh.materials.empty();
  if (textured) {
    scene.materials = std::move(mesh.materials);
    scene.images = std::move(mesh.images);
  }
  if (scene.object_names.empty()) scene.object_names.push_back("object");
  const bool specular = !mesh.face_specular.empty();
  if (specular) scene.specular_brdf = mesh.specular_brdf;
  scene.triangles.reserve(kept.size() * 3);
  VertexWelder welder(mesh, scene);
  // In blocks, so that the corners' attributes take a few MiB whatever the mesh's size.
  constexpr size_t kBlock = size_t(1) << 16;
  for (uint32_t i = 0; i < kept.size(); ++i) {
    if (i % kBlock == 0) compute_corners(i, std::min(kept.size(), i + kBlock));
    const uint32_t f = kept.face[i];
    const uint32_t object = mesh.face_object.empty() ? 0 : mesh.face_object[f];
    for (int k = 0; k < 3; ++k)
      welder.AddCorner(
          mesh.corner_position[3 * f + k], &corner_attributes[6 * (3 * size_t(i % kBlock) + k)], object,
          textured ? &mesh.corner_uv[2 * (3 * size_t(f) + k)] : nullptr, textured ? mesh.face_material[f] : 0,
          !mesh.corner_specular.empty() ? &mesh.corner_specular[4 * (3 * size_t(f) + k)]
          : specular                    ? &mesh.face_specular[4 * size_t(f)]
                                        : nullptr,
          mesh.corner_lightmap.empty() ? nullptr : &mesh.corner_lightmap[2 * (3 * size_t(f) + k)]);
  }
  if (textured) DropUnusedMaterials(scene);
  return scene;
}

void DropUnusedMaterials(Scene& scene) {
  constexpr uint32_t kUnused = UINT32_MAX;
  std::vector<uint32_t> material_to(scene.materials.size(), kUnused);
  std::vector<uint32_t> image_to(scene.images.size(), kUnused);
  std::vector<SurfaceMaterial> materials;
  std::vector<SceneImage> images;
  for (uint32_t& m : scene.material) {
    if (material_to[m] == kUnused) {
      material_to[m] = uint32_t(materials.size());
      SurfaceMaterial kept = std::move(scene.materials[m]);
      if (kept.image >= 0) {
        uint32_t& to = image_to[size_t(kept.image)];
        if (to == kUnused) {
          to = uint32_t(images.size());
          images.push_back(std::move(scene.images[size_t(kept.image)]));
        }
        kept.image = int32_t(to);
      }
      materials.push_back(std::move(kept));
    }
    m = material_to[m];
  }
  scene.materials = std::move(materials);
  scene.images = std::move(images);
}

Result<Scene> LoadScene(const std::string& source, const LoadOptions& options, LoadReport* report) {
  RawMesh raw;
  std::string ext = std::filesystem::path(source).extension().string();
  if (!ext.empty()) ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  std::error_code ec;
  if (source.rfind("builtin:", 0) != 0 && std::filesystem::is_directory(source, ec))
    return InvalidInput(source + ": not a regular file (a directory)");
  if (source.rfind("builtin:", 0) == 0) {
    PRT_ASSIGN_OR_RETURN(raw, BuiltinScene(source.substr(8)));
  } else if (ext == "gltf" || ext == "glb") {
    PRT_ASSIGN_OR_RETURN(raw, ReadGltf(source, options));
  } else if (ext == "obj" || ext == "ply" || ext == "off" || ext == "stl") {
    PRT_ASSIGN_OR_RETURN(const std::string bytes, ReadFile(source));
    if (ext == "obj") {
      PRT_ASSIGN_OR_RETURN(raw, ParseObj(bytes, source, options));
    } else if (ext == "ply") {
      PRT_ASSIGN_OR_RETURN(raw, ParsePly(bytes, source));
    } else if (ext == "stl") {
      PRT_ASSIGN_OR_RETURN(raw, ParseStl(bytes, source));
    } else {
      PRT_ASSIGN_OR_RETURN(raw, ParseOff(bytes, source));
    }
  } else {
    return Unsupported(source + ": unknown mesh format '" + ext +
                       "' (expected .obj, .ply, .off, .stl, .gltf, .glb or builtin:NAME)");
  }
  return BuildScene(std::move(raw), source, options, report);
}

void AddGroundPlane(Scene& scene, const GroundPlane& ground) {
  const float scale = ground.scale;
  const int cells = ground.cells;
  const Bounds b = ComputeBounds(scene.positions);
  const float cx = 0.5f * (b.lo[0] + b.hi[0]), cz = 0.5f * (b.lo[2] + b.hi[2]);
  const float half = 0.5f * scale * std::max(b.hi[0] - b.lo[0], b.hi[2] - b.lo[2]);
  const uint32_t object = uint32_t(scene.object_names.size());
  scene.object_names.push_back("ground");
  // A scene that keeps its textures gives the ground a material of its own: its albedo, no image.
  const uint32_t material = uint32_t(scene.materials.size());
  if (scene.textured()) {
    SurfaceMaterial m;
    m.name = "ground";
    m.base_colour = ground.albedo;
    scene.materials.push_back(m);
  }
  if (ground.occluder || !scene.object_occluder.empty()) {
    scene.object_occluder.resize(object, 0);
    scene.object_occluder.push_back(ground.occluder);
  }
  const uint32_t base = uint32_t(scene.vertex_count());
  for (int j = 0; j <= cells; ++j) {
    for (int i = 0; i <= cells; ++i) {
      scene.positions.insert(scene.positions.end(), {cx - half + 2 * half * float(i) / float(cells), b.lo[1],
                                                     cz - half + 2 * half * float(j) / float(cells)});
      scene.normals.insert(scene.normals.end(), {0.0f, 1.0f, 0.0f});
      scene.albedo.insert(scene.albedo.end(), ground.albedo.begin(), ground.albedo.end());
      if (scene.textured()) {
        scene.uv.insert(scene.uv.end(), {0.0f, 0.0f});
        scene.material.push_back(material);
      }
      // A scene with the input's specular: the ground has none.
      if (!scene.specular.empty()) scene.specular.insert(scene.specular.end(), {0.0f, 0.0f, 0.0f, 1.0f});
      // Nor lightmap coordinates: a texel bake maps a visible ground with its own atlas.
      if (!scene.lightmap_uv.empty()) scene.lightmap_uv.insert(scene.lightmap_uv.end(), {-1.0f, -1.0f});
      scene.object_id.push_back(object);
    }
  }
  const auto at = [&](int i, int j) { return base + uint32_t(j * (cells + 1) + i); };
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      // Counter-clockwise seen from +y: (i,j) -> (i,j+1) -> (i+1,j+1).
      scene.triangles.insert(scene.triangles.end(), {at(i, j), at(i, j + 1), at(i + 1, j + 1)});
      scene.triangles.insert(scene.triangles.end(), {at(i, j), at(i + 1, j + 1), at(i + 1, j)});
    }
  }
}

}  // namespace prt
