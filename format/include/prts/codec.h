// One cluster's geometry and transfer as a Draco mesh (the payload of a GEOM chunk), and back.
#pragma once

#include <span>
#include <vector>

#include "prts/format.h"

namespace prt {

// One cluster before encoding: flat arrays with cluster-local vertex ids.
struct ClusterGeometry {
  std::span<const float> positions;     // 3 per vertex, inside the quantization cube
  std::span<const float> normals;       // 3 per vertex, unit length
  std::span<const float> albedo;        // 3 per vertex, linear RGB in [0, 1]
  std::span<const uint32_t> triangles;  // 3 per triangle
  std::span<const float> sh;            // meta.sh_stride() per vertex
  // A textured bake's (else empty): 2 per vertex inside the table's grid, and 1 per vertex.
  std::span<const float> uv;
  std::span<const uint32_t> material;
  // A glossy bake's (else empty): 1 per vertex below the table's cluster count, GlossyTable::basis
  // per vertex, 4 per vertex (F0 RGB in [0, 1], the parameter in [0, parameter_scale]).
  std::span<const uint32_t> glossy_cluster;
  std::span<const float> glossy_weights;
  std::span<const float> specular;
  // A texel bake's (else empty): 2 per vertex in [0, 1], stored as 16-bit codes (LightmapTable).
  std::span<const float> lightmap_uv;
};

struct EncodedCluster {
  std::vector<uint8_t> bytes;  // the Draco mesh
  ClusterInfo info;            // counts and bounds as a decoder will see them
};

// Encodes `cluster` as a Draco mesh: positions on the explicit grid of `quant` (shared by all
// clusters, so seam vertices decode to identical bits), octahedral normals, albedo as 16-bit
// linear colour (for reference renders; the SH already include it), and per channel one
// integer generic attribute holding the SH coefficients quantized with quant's per-coefficient
// ranges. Draco reorders vertices; since the SH travel as attributes of the same points, they stay
// bound to their vertices by construction. Decodes its own output to fill `info` and to check it.
// With `measure_sh_bytes` it also encodes the mesh without SH, to fill info.sh_bytes (the
// difference; about 40 % more encoding time); without, info.sh_bytes is 0: not measured.
// With `extensions.materials` (a textured bake's MATL), also the texture coordinates on the table's
// grid and the material index of every vertex, as two more attributes; with `extensions.glossy` then
// the CPCA cluster, the weights on the table's ranges and the specular of every vertex, three more;
// with `extensions.lightmap`, last, the lightmap coordinates as one attribute of two 16-bit codes.
Result<EncodedCluster> EncodeCluster(const ClusterGeometry& cluster, const Metadata& meta,
                                     const Quantization& quant, bool measure_sh_bytes = false,
                                     ClusterExtensions extensions = {});

// Decodes a GEOM payload. Validates the Draco stream against META, QUAN and the cluster's table row
// (counts, attributes, component types, index range, values on the grid and in range) and reports
// failures with `where` in front. Safe on arbitrary bytes.
// With `extensions.materials` (the file's MATL, when it has one) the payload must carry the texture
// coordinates on its grid and material indices below its count; with `extensions.glossy` (GLOS) the
// CPCA clusters below its count, the weights and the specular.
Result<DecodedCluster> DecodeCluster(std::span<const uint8_t> payload, const Metadata& meta,
                                     const Quantization& quant, const ClusterInfo& info, uint32_t index,
                                     const std::string& where, ClusterExtensions extensions = {});

// Quantizes one SH value on range i of `quant` (the writer's side of value = min + q * step).
uint32_t QuantizeSh(const Quantization& quant, size_t range, float value);

// The 16-bit code of weight `k` of a glossy vertex on `table`'s ranges (w = min + code * step).
uint32_t QuantizeGlossyWeight(const GlossyTable& table, uint32_t k, float weight);
// Fits `table`'s weight ranges to cover every weight (table.basis per vertex) of `weights`.
void FitGlossyWeights(std::span<const float> weights, GlossyTable& table);

// Ranges for `bits`-bit SH quantization covering every value of `sh` (sh_stride per vertex).
void FitShQuantization(std::span<const float> sh, uint32_t stride, uint32_t bits, Quantization& quant);

}  // namespace prt
