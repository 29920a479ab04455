// Interpolation error against ground truth: sample points spread over the surface by area,
// the exact exit transfer traced there (same direction set and offset as the bake, through the
// packet driver), compared with the barycentric interpolation of the vertex values a runtime
// would show.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "pipeline/core/distribution.h"
#include "pipeline/core/environment.h"
#include "pipeline/texel/texels.h"
#include "pipeline/transfer/transfer.h"
#include "prts/glossy.h"

namespace prt {

struct ErrorStats {
  size_t samples = 0;
  // |t_interp - t_true|_2 over all coefficients and channels, divided by the largest |t_true|
  // among the samples.
  double transfer_rms = 0, transfer_max = 0;
  // |L_interp - L_true|_2 over RGB under the given light, divided by the largest |L_true|.
  double radiance_rms = 0, radiance_max = 0;
  // The ray noise: the RMS distance, estimated, of the traced transfer from its converged value (what
  // more rays would approach), relative as transfer_rms, from how far the two halves of the
  // direction set disagree at each sample (TracePointsWithHalves), times kHalvesToNoise. The truth
  // above shares the vertices' directions, so transfer_rms sees interpolation error and not this;
  // the error against the converged transfer is about sqrt(transfer_rms^2 + noise_rms^2). With
  // bounces it is the direct transfer's noise only.
  double noise_rms = 0;
  // With a truth over an independent direction set (BakeOptions::measure_rays): the estimated RMS
  // error of the interpolated transfer against the converged one, relative as transfer_rms. Then
  // transfer_rms^2 is about error_rms^2 plus the truth's own noise^2 (the two sets' errors are
  // independent), so error_rms = sqrt(max(0, transfer_rms^2 - noise_rms^2)). 0 otherwise.
  double error_rms = 0;
  size_t rays_cast = 0;
  // Measuring a lightmap: the samples left out, inside closed geometry (none of the figures above
  // counts them).
  size_t inside = 0;
};

// The RMS error of a full set's estimate per unit RMS of its halves' difference |A - B|. Were the
// halves independent Monte Carlo estimates it would be 1/2 (A - B has twice a half's variance, the
// full set half of it); the lattice's full set does better than two halves, and `prtbench
// convergence` measures 0.21-0.38 against the converged transfer from 64 to 4,096 rays on the bunny
// and the box-on-plane scene, 0.25-0.34 from 128 to 2,048 (docs/BENCHMARKS.md, "Ray noise from the
// halves"). This is the upper middle of that range.
inline constexpr double kHalvesToNoise = 0.33;

// The most measurement points a bake accepts (each traces a vertex's worth of rays).
inline constexpr size_t kMaxMeasureSamples = size_t(1) << 26;

// Where measurement samples [first, first + count) of `total` lie: sample i is in the triangle
// where (i + 1/2) / total of the surface's cumulative area falls (`cumulative`, per triangle, as
// CumulativeArea gives: occluders count no area), at the R2 sequence's i-th point inside it.
struct SurfaceSamples {
  std::vector<uint32_t> triangle;
  std::vector<std::array<float, 3>> barycentrics;
  std::vector<float> positions, normals, albedo;  // 3 each per sample
  size_t size() const { return triangle.size(); }
};
std::vector<double> CumulativeArea(const Scene& scene);
SurfaceSamples PlaceSamples(const Scene& scene, const std::vector<double>& cumulative, size_t total,
                            size_t first, size_t count);

// `samples` points: a stratified pass over the cumulative triangle area with an R2 low-discrepancy
// sequence inside each triangle; deterministic and the same for any thread or process count.
// With `gather`, the truth is the total transfer through its bounces (bounce.h); distributed as `call`
// says, every process traces its share of each chunk of samples. Progress is reported as "measure".
// With `lightmap`, what is measured is the lightmap filtered bilinearly at the sample's lightmap
// coordinates (the scene's lightmap_uv interpolated), as a runtime shows a texel bake, instead of
// the vertices' values; samples inside closed geometry (InsideGeometry), which no view sees and
// whose texels hold their neighbours' light, are then left out.
ErrorStats MeasureError(const TransferContext& ctx, const Scene& scene, const Transfer& transfer,
                        const ShLight& light, size_t samples, const StageCall& call = {},
                        const GatherSource* gather = nullptr, const Lightmap* lightmap = nullptr);

// How many views a glossy measurement looks from at each sample.
inline constexpr size_t kMeasureViews = 16;

struct GlossyErrorStats {
  size_t samples = 0;
  // |L_interp - L_true|_2 over RGB of the exit radiance, diffuse and specular, under the light:
  // the RMS over the samples and their views, and the largest sample's RMS over its views, divided
  // by the largest |L_true|.
  double exit_rms = 0, exit_max = 0;
  size_t rays_cast = 0;  // the truth's transfer and matrices (on one set of rays without bounces)
};

// Where the truth of a glossy bake with bounces gathers from: its transfer's last reflection from
// `through` (MeasureError's `gather`), its matrix's bounced light from `total` (matrix.h's R, the
// blockers' total transfer).
struct BouncedTruth {
  GatherSource through, total;
};

// A glossy bake's interpolation error as a runtime shows it: at MeasureError's points, the exit
// radiance of the barycentric interpolation of the vertices' transfer, matrices and specular (4
// floats per vertex: F0 RGB and `model`'s parameter) against the transfer and matrix traced there,
// each towards kMeasureViews directions of a fixed spherical set, those below the sample's
// horizon mirrored above it. `matrix_of` gives a vertex's matrix, of `form`: packed symmetric, or
// per channel with `bounced`, whose sources the truth then gathers from. Deterministic; the same for
// any thread or process count.
using VertexMatrix = std::function<void(uint32_t vertex, float* out)>;
GlossyErrorStats MeasureGlossyError(const TransferContext& ctx, const Scene& scene, const Transfer& transfer,
                                    const MatrixForm& form, const VertexMatrix& matrix_of,
                                    std::span<const float> specular, BrdfModel model, const ShLight& light,
                                    size_t samples, const StageCall& call = {},
                                    const BouncedTruth* bounced = nullptr);

}  // namespace prt
