// Views of a bake for `prts render` and `prts compare`: the interpolated radiance a runtime
// shows, the ground truth traced per pixel, and scalar views (error, vertex density) as
// colour-mapped pictures.
#pragma once

#include <optional>
#include <string>

#include "io/mesh_io.h"
#include "io/texture.h"
#include "pipeline/transfer/transfer.h"
#include "prts/format.h"
#include "prts/reader.h"
#include "tools/view/figure.h"
#include "tools/view/render.h"

namespace prt {

// The lighting of a view: the environment (for the background), its SH projection rotated by
// `rotation` (yaw about +y, then pitch), and the rotation itself.
struct ViewLight {
  Environment env;
  Mat3 rotation{};
  ShLight light;
};
ViewLight MakeViewLight(Environment env, int lmax, double yaw_degrees, double pitch_degrees);
// The same for a light already projected (`light`, e.g. a file's LGHT), with `background` drawn
// behind the mesh.
ViewLight MakeViewLight(Environment background, ShLight light, double yaw_degrees, double pitch_degrees);

// The colour a textured bake's runtime multiplies its lighting by at a surface point: the hit
// triangle's material, its base colour times its image (bilinear, wrapped as the material says)
// at the interpolated texture coordinate. White for a scene without kept textures.
class SurfaceColour {
 public:
  // Decodes the scene's images; fails naming one that does not decode.
  static Result<SurfaceColour> Make(const Scene& scene);
  std::array<float, 3> At(const Hit& hit) const;

 private:
  const Scene* scene_ = nullptr;
  std::vector<std::optional<Texture>> textures_;  // per material: its image, sampled its way
};

// The unit normal and the albedo at a hit, interpolated from the triangle's corners: the surface
// point the per-pixel references trace from.
void InterpolatedSurface(const Scene& scene, const Hit& hit, float normal[3], float albedo[3]);

// Exit radiance l.t per vertex interpolated across triangles (what a runtime shows), times the
// surface's colour where the bake kept its textures. With `lightmap` (a texel bake's, over the
// scene's lightmap_uv), l.t of the lightmap filtered bilinearly instead of the vertices'.
Image RenderInterpolated(const Scene& scene, const Transfer& transfer, const RayScene& rays,
                         const ViewLight& light, const RenderOptions& options,
                         const Lightmap* lightmap = nullptr);

// The ground truth: at every sample's hit point (normal and albedo interpolated from the
// corners), the exit transfer traced with the bake's own direction set and ray offset (from
// `info`), lit by the same light (times the surface's colour where the bake kept its textures). Parallel over
// rows; slow (the bake's rays per sample). With info.bounces = N > 0 it adds, at each hit point, one gather
// over the same directions with nearest hits (PointGather) from T^(N-1): the direct transfer plus N - 1
// bounce passes, traced first on the file's vertices. So it checks how the final transfer interpolates across
// triangles, not the N - 1 passes it shares with the bake (docs/METHOD.md section 8).
// The occluding ground a file was baked over (its provenance's "ground" of kind "occluder", which
// prtbake --ground-occluder records), or none.
std::optional<GroundPlane> OccludingGround(const PrtsInfo& info);

Image RenderReference(const Scene& scene, const PrtsInfo& info, const RayScene& rays, const ViewLight& light,
                      const RenderOptions& options, const ProgressFn& progress = {});

// What a reference traces a file's transfer against: the file's surface `scene` (whose BVH is `rays`)
// with the occluding ground it was baked over put back, and the context of its META's directions and
// ray offset over that. Held by pointer: the context points into it.
struct FileTracing {
  Scene traced;                        // the surface, with its occluding ground
  std::unique_ptr<RayScene> own_rays;  // over `traced`, when it differs from the file's surface
  const RayScene* rays = nullptr;      // what the transfer's rays hit
  TransferContext ctx;
};
std::unique_ptr<FileTracing> TracingOf(const Scene& scene, const PrtsInfo& info, const RayScene& rays);

// A reference's own interreflected transfer of `tracing.traced`'s vertices (the file's and the
// ground's), so that it does not lean on the transfer it checks: `through`, the total through
// bounces - 1 passes, and with `total` also `total`, through all of them. Requires bounces >= 1.
struct ReferenceBounces {
  Transfer through, total;
};
ReferenceBounces TraceReferenceBounces(const FileTracing& tracing, int bounces, bool total,
                                       const ProgressFn& progress = {});

struct ErrorSummary {
  double rmse = 0, max = 0;  // over pixels both images hit, relative to the reference's peak
  size_t pixels = 0;
  std::vector<float> per_pixel;  // |shown - reference|_2 (RGB) / peak; 0 where either missed
};
ErrorSummary CompareToReference(const Image& shown, const Image& reference);

// The relative error colour-mapped on [0, scale], with a labelled colour bar; misses are grey.
Canvas ErrorHeatmap(const ErrorSummary& error, const Image& reference, double scale);

// Vertices per unit area around each vertex: 3 / (area of its triangles), as 3 equal floats.
std::vector<float> VertexDensity(const Scene& scene);
// `image` (a density render) colour-mapped on a log scale between its extremes, with a colour bar.
Canvas DensityMap(const Image& image);

}  // namespace prt
