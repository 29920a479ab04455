// The glossy stage's matrices on a mesh too large to hold them (docs/METHOD.md section 10,
// "Compression"): a 1.5M-vertex bake's matrices are 0.8 GB as packed floats, 4.6 GB per channel with
// bounces. They are traced twice over instead: once on a sample of the vertices, on which the CPCA is
// chosen and fitted, and then chunk by chunk over every vertex, each chunk projected onto the fitted
// clusters (its clusters and weights kept) and dropped. The clusters are not refitted on every
// vertex, as CompressCpca's own large path does, since that would need them all at once.
#pragma once

#include <cstddef>

#include "pipeline/compress/cpca.h"
#include "pipeline/core/scene.h"
#include "pipeline/transfer/context.h"
#include "pipeline/transfer/packets.h"

namespace prt {

// Above this many vertices a bake's matrices are streamed (GlossyOptions::stream_above).
inline constexpr size_t kStreamMatricesAbove = size_t(1) << 18;
// The vertices the streamed CPCA is fitted on (every (n / this)-th), and how many a chunk traces.
inline constexpr size_t kStreamSample = size_t(1) << 17, kStreamChunk = size_t(1) << 16;

struct StreamedMatrices {
  Cpca cpca;                  // every vertex's cluster and weights, in vertex order
  double relative_error = 0;  // over every vertex, as MeasureCpca's
  size_t rays = 0;            // the matrices' rays (the sample's included)
  size_t bounced_rays = 0;    // with bounces: the bounced light's
};

// The CPCA (ChooseCpca's choice for `target`, on the sample) of the matrices of every vertex of
// `scene`, traced with `ctx` from the vertices' contact-robust origins: packed symmetric, or with
// `bounced` (the gather source of matrix.h's R) per channel, M + R_c. Never holds more than a sample's
// and a chunk's matrices. Deterministic, and the same for any thread or process count.
StreamedMatrices StreamMatrices(const TransferContext& ctx, const Scene& scene, const GatherSource* bounced,
                                double target, const StageCall& call = {}, size_t sample = kStreamSample,
                                size_t chunk = kStreamChunk);

}  // namespace prt
