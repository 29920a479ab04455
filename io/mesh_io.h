// Reading meshes into the SoA Scene. Every reader validates before it allocates and reports the
// first problem as a Status naming the file (and line, where there is one).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/core/scene.h"
#include "prts/status.h"

namespace prt {

// The most texels one load decodes in all (LoadOptions::max_texture_texels' default): 2^27, 384 MiB
// of 8-bit RGB, eight 4096 x 4096 textures.
inline constexpr uint64_t kDefaultMaxTextureTexels = uint64_t(1) << 27;

struct LoadOptions {
  // Computed normals are smoothed across faces meeting at less than this angle; sharper edges
  // stay split into vertex copies (same position, different normals). Normals given by the file
  // are kept as they are.
  float crease_degrees = 60.0f;
  float default_albedo[3] = {0.8f, 0.8f, 0.8f};  // where the file gives no colour
  // Textures decoded in all, over every distinct image the input names; past it the load fails.
  uint64_t max_texture_texels = kDefaultMaxTextureTexels;
  // Keep the input's texture coordinates, materials and images in the scene (Scene::uv,
  // material, materials, images), splitting vertices along texture seams; the albedo is still
  // each vertex's texture average, the reflectance bounced light takes.
  bool keep_textures = false;
  // Read each material's specular as well (Scene::specular): glTF's metallic-roughness as GGX (the
  // diffuse albedo then baseColor x (1 - metallic), F0 = mix(0.04, baseColor, metallic)), OBJ's Ks
  // and Ns as normalised Phong. Faces without a material have no specular.
  bool material_specular = false;
  // Keep the input's lightmap coordinates (Scene::lightmap_uv) for a texel bake: glTF's TEXCOORD_1,
  // else its TEXCOORD_0; OBJ's vt (t flipped: images run down). A corner without them gets (-1, -1),
  // which the atlas check (texel/atlas.h) refuses, so the bake makes its own atlas; an input with none
  // at all has no lightmap_uv.
  bool lightmap_uv = false;
};

struct LoadReport {
  size_t degenerate_dropped = 0;  // zero-area or repeated-index triangles
  bool normals_computed = false;
  std::vector<std::string> warnings;  // what the input holds that the bake ignores, naming the file
};

// The built-in scenes, each read as "builtin:NAME" (builtin.cpp describes them).
inline constexpr const char* kBuiltinScenes[] = {"box-on-plane", "room", "sphere-on-plane", "sphere",
                                                 "integrating-sphere"};
// Their names as prose: "box-on-plane, room, ..." joined by `separator`, each after `prefix`.
std::string BuiltinSceneNames(const std::string& separator = ", ", const std::string& prefix = "");

// Reads OBJ (+MTL Kd), PLY (ascii/binary, vertex colours), OFF, STL (binary/ascii), glTF 2.0 (.gltf/.glb,
// also with KHR_draco_mesh_compression) by extension, or a built-in scene (builtin:NAME of
// kBuiltinScenes). All objects of a file become one scene.
Result<Scene> LoadScene(const std::string& source, const LoadOptions& options = {},
                        LoadReport* report = nullptr);

// A polygon soup as the parsers produce it, before vertices are made.
struct RawMesh {
  std::vector<float> positions;           // 3 per position
  std::vector<float> normals;             // 3 per normal; may be empty
  std::vector<float> position_albedo;     // 3 per position, linear; may be empty
  std::vector<uint32_t> corner_position;  // 3 per triangle
  std::vector<uint32_t> corner_normal;    // 3 per triangle, or empty when the file has no normals
  std::vector<float> face_albedo;         // 3 per triangle, linear; may be empty
  std::vector<float> corner_albedo;       // 3 per corner, linear (textures); may be empty; wins
  std::vector<uint32_t> face_object;      // 1 per triangle; may be empty (all object 0)
  // With LoadOptions::keep_textures: 2 per corner (image coordinates, (0, 0) at the top left) and 1
  // per triangle into `materials`, which sample `images`; all empty otherwise.
  std::vector<float> corner_uv;
  std::vector<uint32_t> face_material;
  // With LoadOptions::material_specular: 4 per triangle (F0 RGB and the BRDF parameter) of the
  // format's model; empty otherwise.
  std::vector<float> face_specular;
  std::vector<float> corner_specular;  // 4 per corner (textures); may be empty; wins
  // With LoadOptions::lightmap_uv: 2 per corner, lightmap coordinates ((0, 0) top left); else empty.
  std::vector<float> corner_lightmap;
  std::optional<FileBrdf> specular_brdf;
  std::vector<SurfaceMaterial> materials;
  std::vector<SceneImage> images;
  std::vector<std::string> object_names;
  std::optional<Camera> camera;       // the view the file or built-in comes with
  std::vector<std::string> warnings;  // what the parser ignored, each naming the file
};

// Validates the soup (indices in range, finite values), drops degenerate triangles, computes the
// missing normals and makes one vertex per distinct (position, normal, albedo, object).
// `source` names the input in messages.
Result<Scene> BuildScene(RawMesh mesh, const std::string& source, const LoadOptions& options,
                         LoadReport* report);

// Parsers, one per format, from the file's bytes.
Result<RawMesh> ParseObj(const std::string& text, const std::string& path, const LoadOptions& options);
Result<RawMesh> ParsePly(const std::string& bytes, const std::string& path);
Result<RawMesh> ParseOff(const std::string& text, const std::string& path);
Result<RawMesh> ParseStl(const std::string& bytes, const std::string& path);
Result<RawMesh> ReadGltf(const std::string& path, const LoadOptions& options);
Result<RawMesh> BuiltinScene(const std::string& name);

// The largest mesh file read (OBJ, PLY, OFF) and the largest MTL library.
inline constexpr uint64_t kMaxMeshFileBytes = uint64_t(16) << 30;
inline constexpr uint64_t kMaxMaterialFileBytes = uint64_t(64) << 20;

// Reads a whole regular file of at most `max_bytes`, without a leading UTF-8 byte-order mark;
// fails with a message naming it (IoError when it cannot be opened, InvalidInput when it is not a
// regular file or is too large).
Result<std::string> ReadFile(const std::string& path, uint64_t max_bytes = kMaxMeshFileBytes);

// An sRGB-encoded value in [0, 1] (a colour byte / 255) as linear.
float SrgbToLinear(double encoded);
// A linear value (clamped to [0, 1]) sRGB-encoded to a byte.
uint8_t EncodeSrgb8(float linear);

// A square ground plane under the scene (at its lowest y), `scale` times its horizontal extent,
// tessellated `cells` x `cells`, of `albedo`; an `occluder` ground shadows and reflects but is not
// refined, measured or written (Scene::object_occluder).
struct GroundPlane {
  float scale = 3.0f;
  int cells = 10;
  std::array<float, 3> albedo = {0.8f, 0.8f, 0.8f};
  bool occluder = false;
};
// Appends `ground` to `scene` as a new object named "ground".
void AddGroundPlane(Scene& scene, const GroundPlane& ground = {});

}  // namespace prt
