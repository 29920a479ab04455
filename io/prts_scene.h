// A .prts file back as one mesh: the clusters decoded (in parallel) and their seam copies welded,
// for tools that work on the whole bake (export, render, compare).
#pragma once

#include <string>

#include "pipeline/core/scene.h"
#include "prts/reader.h"

namespace prt {

struct PrtsBake {
  PrtsInfo info;
  Scene scene;  // one object; albedo as stored; a textured bake's uv, materials and images
  Transfer transfer;
  // A glossy bake's (else empty): per vertex its transfer matrix rebuilt from the CPCA
  // (matrix_form.floats()) and its specular (F0 RGB and the BRDF parameter).
  std::vector<float> matrices, specular;
  MatrixForm matrix_form;
  // A texel bake's (else empty): the lightmap, info.lightmap.size^2 texels of the transfer's stride,
  // row-major; the scene then has its lightmap_uv.
  std::vector<float> lightmap;
  size_t welded = 0;  // seam copies merged
};

// Decodes every cluster of `file` and concatenates them, merging vertices that are bit-identical
// in position, normal, albedo, SH, (textured) texture coordinate and material and (glossy) CPCA
// cluster, weights and specular: the copies of a vertex on a cluster seam (VertexIdentity: with a
// lightmap, its coordinates too). A texel bake's tiles are decoded into its lightmap.
Result<PrtsBake> AssembleBake(const PrtsFile& file, unsigned threads = 0);

}  // namespace prt
