// The scene every stage works on: flat structure-of-arrays buffers indexed by vertex id, and
// triangles as index triples. Stages take spans of these arrays; nothing holds pointers into them.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "prts/format.h"  // ShCoeffCount

namespace prt {

// A pinhole camera: where it is, what it looks at, which way is up, the vertical field of view.
struct Camera {
  std::array<float, 3> eye{}, target{}, up{0, 1, 0};
  float fov_degrees = 40;
};

// Fails, saying what is wrong, unless the camera can be rendered: finite coordinates of at most
// 1e15 in size, an eye apart from its target, an up vector of non-zero length that is not along the
// view direction, a field of view in (1, 179) degrees.
Status CheckCamera(const Camera& camera);

// A surface material as the input gave it, kept when a bake keeps its textures (prtbake
// --keep-textures): a runtime shows base_colour, times the image at the vertex's texture coordinate
// when there is one, times the baked lighting.
struct SurfaceMaterial {
  std::string name;
  std::array<float, 3> base_colour = {1, 1, 1};  // linear
  int32_t image = -1;                            // into Scene::images; -1: none
  uint8_t wrap_s = 0, wrap_t = 0;                // 0 repeat, 1 clamp to edge, 2 mirrored repeat (glTF's)
};
// An image a material samples, as the input held it: PNG or JPEG bytes.
struct SceneImage {
  std::string name;  // where it came from (a file name, or "image N" of a glTF)
  std::vector<uint8_t> bytes;
};

struct Scene {
  // Per vertex, 3 floats each (x, y, z / r, g, b), vertex v at [3v, 3v+3).
  std::vector<float> positions;
  std::vector<float> normals;  // unit length
  std::vector<float> albedo;   // linear RGB reflectance in [0, 1]
  std::vector<uint32_t> object_id;
  // Per triangle, 3 vertex ids, counter-clockwise seen from the side the normals face.
  std::vector<uint32_t> triangles;
  std::vector<std::string> object_names;  // indexed by object id
  // Per object (empty: none): 1 when the object only occludes. It shadows and reflects light onto
  // the rest, but is not refined, measured or written: a ground the asset stands on.
  std::vector<uint8_t> object_occluder;
  std::optional<Camera> camera;  // the view the scene comes with, if any (a built-in's)
  // Kept textures (all empty otherwise): per vertex its texture coordinate (2 floats, image
  // coordinates: (0, 0) the image's top left, as glTF's) and material; the materials and images.
  // The transfer of such a scene leaves the receiving surface's own albedo out (the runtime
  // multiplies the material back in), while `albedo` stays the texture-averaged reflectance that
  // light bounced off the vertex takes.
  std::vector<float> uv;
  std::vector<uint32_t> material;
  std::vector<SurfaceMaterial> materials;
  std::vector<SceneImage> images;
  // The input's own specular (LoadOptions::material_specular; empty otherwise): per vertex 4 floats,
  // F0 RGB and the parameter of `specular_brdf` (GGX's roughness, Phong's exponent).
  std::vector<float> specular;
  std::optional<FileBrdf> specular_brdf;
  // Lightmap coordinates (empty: none): per vertex 2 floats in [0, 1]^2, (0, 0) the map's top left
  // (texel/atlas.h). The input's own (LoadOptions::lightmap_uv) until a texel bake replaces them
  // with its atlas's, splitting vertices along the chart seams.
  std::vector<float> lightmap_uv;

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  bool has_occluders() const;
  bool textured() const { return !materials.empty(); }
  // Whether triangle t belongs to an occluder object (its first corner's object).
  bool occluder_triangle(size_t t) const {
    const uint32_t object = object_id[triangles[3 * t]];
    return object < object_occluder.size() && object_occluder[object];
  }
};

// A transfer holds one channel (grey albedo everywhere) or three (RGB).
inline constexpr int kMaxChannels = 3;

// Per-vertex exit transfer t_p = (rho_p / pi) * integral V(w) max(0, n.w) Y(w) dw.
// Layout: vertex-major, then channel, then coefficient: t(v, c, k) at (v * channels + c) * coeffs + k,
// so the dot product l.t of one vertex and channel runs over contiguous memory.
struct Transfer {
  int lmax = 0;
  int channels = 0;  // 1 (grey albedo everywhere) or 3 (RGB)
  int bounces = 0;   // interreflection passes included (0: shadowed or unshadowed transfer only)
  std::vector<float> coeffs;

  int coeff_count() const { return ShCoeffCount(lmax); }
  size_t stride() const { return size_t(channels) * size_t(coeff_count()); }
  const float* vertex(size_t v) const { return coeffs.data() + v * stride(); }
  float* vertex(size_t v) { return coeffs.data() + v * stride(); }
};

// The L2 norm of `stride` floats: a transfer vector's, over every coefficient and channel, which
// bounds its radiance under any light of unit power (Cauchy-Schwarz).
double Norm(const float* t, size_t stride);
// The largest Norm of any vertex of `transfer` (0 when it has none).
double LargestNorm(const Transfer& transfer);

// The key of the unordered pair {a, b} of vertex (or position) ids: the same for (a, b) and (b, a),
// ordered by the smaller id first.
inline uint64_t PairKey(uint32_t a, uint32_t b) {
  return a < b ? uint64_t(a) << 32 | b : uint64_t(b) << 32 | a;
}

// Rows `rows` of `values` (`width` values a row), in that order: the per-vertex arrays of a pass
// that renumbers vertices, its vertex v being old vertex rows[v].
template <class T>
std::vector<T> PickRows(const std::vector<T>& values, size_t width, std::span<const uint32_t> rows) {
  std::vector<T> out(rows.size() * width);
  for (size_t v = 0; v < rows.size(); ++v)
    std::copy_n(values.begin() + long(rows[v] * width), width, out.begin() + long(v * width));
  return out;
}
// The same for a transfer's rows.
Transfer PickRows(const Transfer& transfer, std::span<const uint32_t> rows);

// A scene with `scene`'s objects' names, camera, materials, images and BRDF, and no vertex or triangle
// yet: where a pass that renumbers vertices builds its output.
Scene WithSceneFields(const Scene& scene);
// Appends vertex v of `from`, every per-vertex array it has, to `to` (made by WithSceneFields).
void AppendVertex(const Scene& from, uint32_t v, Scene& to);

// The part of `scene` that is written (every object but the occluders) and its vertices' rows of
// `transfer`, renumbered in order. Returns the scene and fills `visible_transfer` and, when given,
// `kept` with the input id of each vertex kept, in their new order.
Scene WithoutOccluders(const Scene& scene, const Transfer& transfer, Transfer& visible_transfer,
                       std::vector<uint32_t>* kept = nullptr);

// Axis-aligned bounds of the scene's vertices; `diagonal` is 0 for an empty scene.
struct Bounds {
  float lo[3] = {0, 0, 0};
  float hi[3] = {0, 0, 0};
  float diagonal() const;
};
Bounds ComputeBounds(std::span<const float> positions);

// The unnormalised normal of triangle (a, b, c), (b - a) x (c - a) in double: it points to the side
// from which the corners turn counter-clockwise, and its length is twice the area.
// Inline so that predicates.cpp (its own library, below this one) can use it.
inline std::array<double, 3> TriangleNormal(const float a[3], const float b[3], const float c[3]) {
  double e1[3], e2[3];
  for (int i = 0; i < 3; ++i) e1[i] = double(b[i]) - a[i], e2[i] = double(c[i]) - a[i];
  return {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
}

// Area of triangle t of the scene, in double.
double TriangleArea(const Scene& scene, size_t t);

// Position, unit normal and albedo of the midpoint of vertices a and b (the normal of a + b
// normalised, a's where they cancel); symmetric in a and b to the bit. Refinement's new vertices
// and every edge sample use it, so a sample and the vertex it becomes agree exactly.
void MidpointAttributes(const Scene& scene, uint32_t a, uint32_t b, float position[3], float normal[3],
                        float albedo[3]);

// The i-th point of the R2 low-discrepancy sequence (Roberts' generalised golden ratio) folded into
// a triangle, as barycentrics: well spread over the triangle for any count of consecutive i.
std::array<double, 3> R2Barycentrics(uint64_t i);

// Position, unit normal and albedo at barycentrics b of triangle t, blended from its corners (the
// normal normalised, the first corner's where the blend cancels).
void SurfaceAttributes(const Scene& scene, size_t t, const float b[3], float position[3], float normal[3],
                       float albedo[3]);

}  // namespace prt
