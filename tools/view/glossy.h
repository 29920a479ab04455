// Pictures of a glossy bake (pipeline/transfer/matrix.h, prts/glossy.h): what a runtime shows, with
// the transferred radiance interpolated across triangles and the BRDF evaluated per pixel at its own
// view, and the per-pixel reference that traces the matrix at every hit point.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "pipeline/measure.h"
#include "pipeline/transfer/context.h"
#include "prts/glossy.h"
#include "tools/view/views.h"

namespace prt {

// One specular BRDF over the whole surface, on top of the diffuse transfer (which carries the
// surface's albedo): exit = l.t + sum_c (M l_c) . (f0_c scale + bias).
struct GlossySurface {
  Brdf brdf;
  std::array<float, 3> f0 = {0.04f, 0.04f, 0.04f};  // GGX: Fresnel at normal incidence; Phong: its colour
  // Per vertex of the scene (a glossy file's; empty: `f0` and `brdf` everywhere): F0 RGB and the BRDF
  // parameter, interpolated across each triangle as a runtime interpolates them.
  std::span<const float> specular;
  // The surface at a hit: `brdf` with the parameter there, and F0 there.
  GlossySurface At(const Scene& scene, const Hit& hit) const;
};

// The surface a glossy file describes (its GLOS chunk): the table's BRDF with each vertex's specular
// (`specular`, 4 per vertex, as io/prts_scene.h assembles it; it must outlive the surface).
GlossySurface FileGlossySurface(const GlossyTable& table, std::span<const float> specular);

// What a runtime shows: per vertex, once per light, T_c = M l_c (`matrices` of `form`); per pixel, T,
// the normal and the diffuse radiance interpolated from the corners, and the kernel at the pixel's
// view direction.
Image RenderGlossyInterpolated(const Scene& scene, const Transfer& transfer,
                               const std::vector<float>& matrices, const MatrixForm& form,
                               const RayScene& rays, const ViewLight& light, const GlossySurface& surface,
                               const RenderOptions& options);

// The reference: at every sample's hit point, the diffuse transfer and the matrix traced with
// `ctx` (the bake's directions and offset), the kernel at that point's view. With `bounced`, the
// transfer gathers its last reflection and the matrix its bounced light as the bake's do
// (pipeline/measure.h).
Image RenderGlossyReference(const Scene& scene, const TransferContext& ctx, const RayScene& rays,
                            const ViewLight& light, const GlossySurface& surface,
                            const RenderOptions& options, const ProgressFn& progress = {},
                            const BouncedTruth* bounced = nullptr);

// The truth the two above approximate: at every sample's hit point, the diffuse transfer traced as
// RenderReference does, plus the specular integral of L(s) V(s) f(v, s) max(0, n.s) over s itself,
// with no SH band limit on V or the BRDF: `lobe_samples` directions drawn from the lobe (GGX: its
// half vectors; Phong: the lobe about the mirror direction, clipped at the horizon) on a stratified
// grid, each tested for occlusion. The light is the SH light, so this measures the transfer's
// representation and interpolation, not the light's projection. With `bounced`, the diffuse
// transfer gathers its last reflection from bounced->through, and a lobe direction that meets a
// front face brings that surface's diffuse exit radiance, bounced->total interpolated there.
Image RenderGlossyTruth(const Scene& scene, const TransferContext& ctx, const RayScene& rays,
                        const ViewLight& light, const GlossySurface& surface, int lobe_samples,
                        const RenderOptions& options, const ProgressFn& progress = {},
                        const BouncedTruth* bounced = nullptr);

}  // namespace prt
