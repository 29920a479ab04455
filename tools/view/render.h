// A small ray-cast renderer for looking at bakes: each pixel shows the per-vertex exit radiance
// interpolated across the hit triangle (Gouraud, what a runtime does), optionally with the mesh's
// edges drawn over it. Multithreaded, deterministic (a fixed sub-pixel pattern, rows by index).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "pipeline/core/environment.h"
#include "pipeline/core/progress.h"
#include "pipeline/core/scene.h"
#include "pipeline/texel/texels.h"
#include "pipeline/transfer/raycast.h"

namespace prt {

// The scene's own camera when it has one (a built-in's, recorded in the .prts file); otherwise
// looks at the scene's bounding sphere from above and in front (+z, slightly +x), far enough to
// fit it in the view.
Camera AutoCamera(const Scene& scene, float fov_degrees = 40, float aspect = 4.0f / 3.0f);

struct RenderOptions {
  int width = 960, height = 720;
  int samples_per_axis = 2;  // supersampling for anti-aliased silhouettes and wires
  bool wireframe = false;
  std::optional<Camera> camera;  // AutoCamera when empty
  // Background lookups turn by this rotation (the rotation applied to the SH light), so that the
  // visible environment stays consistent with the lighting.
  std::optional<Mat3> background_rotation;
};

struct Image {
  int width = 0, height = 0;
  std::vector<float> rgb;    // linear, 3 floats per pixel, top row first
  std::vector<uint8_t> hit;  // 1 where the centre sample hit the scene
};

// What a sample shows where its ray hits the surface: linear RGB. `point` is the hit point
// interpolated from the triangle's corners. Called from worker threads.
using SurfaceShader = std::function<std::array<float, 3>(const Hit& hit, const std::array<float, 3>& point)>;

// Renders the surface with `shade` (wires drawn over it if asked); `background` (may be null)
// fills missed samples. Rows run in parallel; `progress` counts rows.
Image RenderSurface(const Scene& scene, const RayScene& rays, const SurfaceShader& shade,
                    const Environment* background, const RenderOptions& options,
                    const ProgressFn& progress = {});

// Gouraud shading of per-vertex values (3 floats per vertex) interpolated across the hit triangle.
SurfaceShader InterpolatingShader(const Scene& scene, const std::vector<float>& vertex_values);

// A texel bake as a runtime shows it: the lightmap filtered bilinearly at the hit's lightmap
// coordinates (the scene's lightmap_uv interpolated), lit by `light`.
SurfaceShader LightmapShader(const Scene& scene, const Lightmap& map, const ShLight& light);

// `vertex_radiance` holds 3 floats per vertex: RenderSurface with InterpolatingShader.
Image RenderRadiance(const Scene& scene, const RayScene& rays, const std::vector<float>& vertex_radiance,
                     const Environment* background, const RenderOptions& options);

// What --exposure auto means, in prts render, prtbake --render and the web viewer alike: the
// exposure that maps the 95th percentile of exit radiance luminance over the surface to 0.7 (which
// the filmic curve shows at about 60% grey, leaving headroom so shadows keep their contrast). Each
// vertex stands for a third of the area of its triangles, so the percentile is the surface's, not
// the vertices': a refined corner does not outvote a plain wall. It depends on the file and the
// light, not on the camera, so every picture of one bake under one light has the same exposure.
// For a bake that kept its textures it is the radiance of the material-free surface (the transfer
// times the light, before the material multiplies in): a dark texture shows dark.
// `vertex_radiance`: 3 floats per vertex.
float SurfaceExposure(const Scene& scene, const std::vector<float>& vertex_radiance);
// Exposure, a filmic curve (Narkowicz's ACES fit) and sRGB encoding to 8 bits.
std::vector<uint8_t> ToneMap(const Image& image, float exposure);
float FilmicCurve(float x);

// Exit radiance of every vertex under `light` (3 floats per vertex).
std::vector<float> VertexRadiance(const Transfer& transfer, const ShLight& light);
// Vertex colours for export: `radiance` (3 per vertex) times `exposure`, clamped to [0, 1]. Linear
// and not tone-mapped, so that assets baked and exported apart at one exposure match in one scene.
std::vector<float> ExposedColours(const std::vector<float>& radiance, float exposure);
// Linear values in [0, 1] as 8-bit sRGB.
std::vector<uint8_t> SrgbBytes(const std::vector<float>& linear);

}  // namespace prt
