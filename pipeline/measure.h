// Interpolation error against ground truth: sample points spread over the surface by area,
// the exact exit transfer traced there (same direction set and offset as the bake), compared
// with the barycentric interpolation of the vertex values a runtime would show.
#pragma once

#include <cstddef>

#include "pipeline/core/environment.h"
#include "pipeline/transfer/transfer.h"

namespace prt {

struct ErrorStats {
  size_t samples = 0;
  // |t_interp - t_true|_2 over all coefficients and channels, divided by the largest |t_true|
  // among the samples and vertices.
  double transfer_rms = 0, transfer_max = 0;
  // |L_interp - L_true|_2 over RGB under the given light, divided by the largest |L_true|.
  double radiance_rms = 0, radiance_max = 0;
  size_t rays_cast = 0;
};

// The most measurement points a bake accepts (each traces a vertex's worth of rays).
inline constexpr size_t kMaxMeasureSamples = size_t(1) << 26;

// `samples` points: a stratified pass over the cumulative triangle area with an R2 low-discrepancy
// sequence inside each triangle; deterministic and the same for any thread count.
ErrorStats MeasureError(const TransferContext& ctx, const Scene& scene, const Transfer& transfer,
                        const ShLight& light, size_t samples);

}  // namespace prt
