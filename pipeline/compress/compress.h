// The compression stage: clusters the final mesh, encodes clusters (Draco geometry with the
// quantized SH as attributes of the same points) in parallel, and streams them into a .prts file
// in cluster order, holding at most a few encoded clusters at a time.
#pragma once

#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "pipeline/compress/cpca.h"
#include "pipeline/core/distribution.h"
#include "pipeline/core/progress.h"
#include "pipeline/core/scene.h"
#include "pipeline/texel/texels.h"
#include "pipeline/transfer/transfer.h"
#include "prts/format.h"

namespace prt {

// The ranges CheckCompressOptions accepts.
inline constexpr uint32_t kMinShBits = 8, kMaxShBits = 16;
inline constexpr uint32_t kMinPositionBits = 8, kMaxPositionBits = 24;
inline constexpr uint32_t kMinClusterVertices = 64;
inline constexpr uint32_t kMinTexelBits = 6, kMaxTexelBits = 16;

struct CompressOptions {
  uint32_t position_bits = 14;  // grid over the scene's bounding cube
  uint32_t normal_bits = 10;
  uint32_t sh_bits = 10;  // bits per quantized SH coefficient, range fitted per coefficient
  uint32_t cluster_vertices = kMaxClusterVertices;  // most vertices per cluster
  // A texel bake's lightmap: bits per texel code (range fitted per coefficient) and tile edge.
  uint32_t texel_bits = 10;
  uint32_t tile = 64;
  // Record each cluster's SH bytes in CTAB (an informative field; measuring it encodes every
  // cluster twice, so it is off unless asked for).
  bool measure_sh_bytes = false;
};

// Fails, naming the quantity, when an option is outside the range above.
Status CheckCompressOptions(const CompressOptions& options);

struct CompressStats {
  size_t clusters = 0;
  uint64_t file_bytes = 0;
  uint64_t geometry_bytes = 0;  // GEOM payloads (Draco: positions, normals, connectivity and SH)
  uint64_t tile_bytes = 0;      // TILE payloads (a texel bake's lightmap)
  size_t tiles = 0;
  uint64_t vertices = 0;  // written, seam vertices once per cluster
  double position_error_bound = 0;
  double sh_error_bound = 0;  // max over coefficients of step / 2
  // Where the time went: bounds, quantization fit and clustering (wall); extraction and encoding
  // summed over the workers that ran them in parallel; the in-order writing (serial).
  double seconds_prepare = 0, seconds_encoding = 0, seconds_writing = 0, seconds_tiles = 0;
};

// A glossy bake's part of the file (FORMAT.md, GLOS): the table and, per vertex of the scene written,
// its CPCA cluster, weights and specular.
struct GlossyFileData {
  GlossyTable table;
  std::vector<uint32_t> cluster;  // per vertex
  std::vector<float> weights;     // table.basis per vertex
  std::vector<float> specular;    // 4 per vertex: F0 RGB, the BRDF parameter
};

// A texel bake's part of the file (FORMAT.md, LMAP and TILE): the map, size^2 texels of the
// transfer's stride, row-major; each texel's state (every one but an empty one holds a value; tiles
// holding none are left out); and what the atlas reports.
struct TexelFileData {
  uint32_t size = 0;
  std::span<const float> map;
  std::span<const TexelState> state;
  uint32_t charts = 0;
  float utilisation = 0, stretch = 1;
};

// The file's glossy data from the matrices' compression `cpca` (one point per vertex), the BRDF and
// each vertex's specular (4 floats); the weight ranges fitted to the weights.
GlossyFileData GlossyFileDataFor(const Cpca& cpca, FileBrdf brdf, float parameter_scale,
                                 std::vector<float> specular);

// Writes `scene` with `transfer` as a .prts file to the seekable `out`. `meta` supplies the bake's
// description; counts, bounds and SH layout are filled in here. `stats_json`, if not empty, is
// stored as a STAT chunk, and `light`, if given, as LGHT. Same bytes for any thread count.
// With a `distribution` of several processes it is collective: each process encodes its block of
// the clusters, and the first one, whose `out` must be set, receives and writes them all (the
// others pass a null `out`). Same bytes for any process count. With `glossy` (its arrays per vertex of
// `scene`), the file holds glossy transfer (version 1.4); with `texels` (and the scene's
// lightmap_uv), a lightmap (version 1.6).
Result<CompressStats> WritePrts(const Scene& scene, const Transfer& transfer, Metadata meta,
                                const CompressOptions& options, const std::string& stats_json, std::FILE* out,
                                const ProgressFn& progress = {}, const BakedLight* light = nullptr,
                                Distribution* distribution = nullptr, const GlossyFileData* glossy = nullptr,
                                const TexelFileData* texels = nullptr);

// WritePrts into memory (through an unnamed temporary file): the file's bytes.
Result<std::vector<uint8_t>> WritePrtsToMemory(const Scene& scene, const Transfer& transfer,
                                               const Metadata& meta, const CompressOptions& options,
                                               const std::string& stats_json = "",
                                               const BakedLight* light = nullptr,
                                               const GlossyFileData* glossy = nullptr,
                                               const TexelFileData* texels = nullptr);

// The quantization WritePrts uses for `scene` and `transfer`.
Quantization MakeQuantization(const Scene& scene, const Transfer& transfer, const CompressOptions& options);

}  // namespace prt
