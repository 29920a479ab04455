// The .prts container: the constants and the decoded forms of its fixed chunks. The normative
// description is format/FORMAT.md; every number here is named there.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "prts/status.h"

namespace prt {

// PNG-style: a non-ASCII first byte, the name, CR LF (damaged by text-mode transfers), ^Z (stops
// DOS `type`), LF (damaged by LF -> CR LF conversion).
inline constexpr std::array<uint8_t, 8> kPrtsMagic = {0x89, 'P', 'R', 'T', 0x0D, 0x0A, 0x1A, 0x0A};
inline constexpr uint16_t kPrtsMajor = 1;
inline constexpr uint16_t kPrtsMinor = 6;  // what this reader knows
// A file is written as the oldest minor version that can hold it, so older readers read it: 6 with
// a lightmap (LMAP and TILE), 5 with per-channel glossy matrices (GLOS version 2, a glossy bake with
// bounces), 4 with glossy transfer (GLOS version 1), 3 with materials (MATL) alone, 2 without either.
inline constexpr uint16_t kPrtsMinorWithTexels = 6;
inline constexpr uint16_t kPrtsMinorWithPerChannelGlossy = 5;
inline constexpr uint16_t kPrtsMinorWithGlossy = 4;
inline constexpr uint16_t kPrtsMinorWithMaterials = 3;
inline constexpr uint16_t kPrtsMinorWithoutMaterials = 2;
inline constexpr size_t kHeaderSize = 48;
inline constexpr size_t kChunkHeaderSize = 32;
inline constexpr size_t kDirectoryEntrySize = 32;
inline constexpr size_t kAlignment = 16;
// A cluster's vertex count fits 16-bit indices in a runtime's index buffer.
inline constexpr uint32_t kMaxClusterVertices = 65535;
// The highest SH band a file (and the bake) holds: SH of band l have 2l+1 coefficients, so up
// to band lmax there are ShCoeffCount(lmax) = (lmax+1)^2.
inline constexpr int kMaxLmax = 7;
constexpr int ShCoeffCount(int lmax) { return (lmax + 1) * (lmax + 1); }
// Floats in a packed symmetric transfer matrix of lmax: the upper triangle, row by row.
constexpr size_t PackedMatrixSize(int lmax) {
  return size_t(ShCoeffCount(lmax)) * (size_t(ShCoeffCount(lmax)) + 1) / 2;
}
// How a vertex's transfer matrix is laid out (FORMAT.md, GLOS): one symmetric matrix for every
// colour channel, packed (GLOS version 1), or, where bounced light makes it neither symmetric nor
// grey, a full n x n matrix per channel, row-major, one channel after the other (version 2).
struct MatrixForm {
  int lmax = 0;
  bool per_channel = false;
  int channels = 1;  // the file's (META's); used when per_channel
  constexpr size_t floats() const {
    const size_t n = size_t(ShCoeffCount(lmax));
    return per_channel ? size_t(channels) * n * n : PackedMatrixSize(lmax);
  }
};

// Chunk types are four ASCII bytes read as a little-endian uint32.
constexpr uint32_t ChunkType(const char (&name)[5]) {
  return uint32_t(uint8_t(name[0])) | uint32_t(uint8_t(name[1])) << 8 | uint32_t(uint8_t(name[2])) << 16 |
         uint32_t(uint8_t(name[3])) << 24;
}
inline constexpr uint32_t kChunkDirectory = ChunkType("PDIR");
inline constexpr uint32_t kChunkMetadata = ChunkType("META");
inline constexpr uint32_t kChunkQuantization = ChunkType("QUAN");
inline constexpr uint32_t kChunkClusterTable = ChunkType("CTAB");
inline constexpr uint32_t kChunkGeometry = ChunkType("GEOM");
inline constexpr uint32_t kChunkStats = ChunkType("STAT");
// Since 1.1: the interreflection passes the transfer holds (absent: 0, shadowed transfer only).
inline constexpr uint32_t kChunkBounces = ChunkType("BNCE");
// Since 1.2: the light the file was baked under (absent: not recorded).
inline constexpr uint32_t kChunkLight = ChunkType("LGHT");
// Since 1.3, critical: the materials and images of a bake that keeps its textures (absent: none).
inline constexpr uint32_t kChunkMaterials = ChunkType("MATL");
// Since 1.4, critical: a glossy bake's BRDF and clustered-PCA transfer matrices (absent: diffuse).
inline constexpr uint32_t kChunkGlossy = ChunkType("GLOS");
// Since 1.6, critical: a texel bake's lightmap, its quantization and the tiles present (absent: none);
// and its tiles, one chunk each, after the clusters.
inline constexpr uint32_t kChunkLightmap = ChunkType("LMAP");
inline constexpr uint32_t kChunkTile = ChunkType("TILE");
// BNCE: at most this many interreflection passes (prtbake's own limit).
inline constexpr uint32_t kMaxBounceCount = 16;
// The provenance (META) and STAT are JSON nested at most this deep: a parser's recursion and a
// printer's indentation stay bounded by the file's size.
inline constexpr size_t kMaxJsonNesting = 64;
inline constexpr uint16_t kChunkCritical = 1;  // chunk flag: a reader that does not know the type must refuse

std::string ChunkTypeName(uint32_t type);

// The LGHT chunk: the environment a bake was lit by, as the user named it, and its radiance SH
// projection (FORMAT.md's convention, the light l of L = l . t, channel-major R, G, B).
inline constexpr uint32_t kMaxLightSourceBytes = 4096;
enum class LightCentre : uint32_t { kNone = 0, kPlusX = 1, kMinusZ = 2 };  // a map's image centre
struct BakedLight {
  std::string source;  // "sky", "constant:V" or the map's path as given (UTF-8)
  LightCentre centre = LightCentre::kNone;
  uint32_t lmax = 0;
  std::vector<float> coeffs;  // 3 * (lmax + 1)^2
};

// The MATL chunk (1.3): a textured bake's materials. Its transfer leaves the surface's own albedo
// out; a runtime shows base_colour (times the image at the vertex's texture coordinate, when the
// material has one) times L = l . t. With MATL, every GEOM payload also carries each vertex's texture
// coordinate (quantized on one grid for all clusters) and material index.
inline constexpr uint32_t kMaxMaterials = 65535, kMaxNameBytes = 4096;
inline constexpr uint64_t kMaxImageBytes = uint64_t(256) << 20;
enum class ImageKind : uint32_t { kPng = 1, kJpeg = 2 };
struct FileMaterial {
  std::string name;
  float base_colour[3] = {1, 1, 1};  // linear, in [0, 1]
  int32_t image = -1;                // into images; -1: none
  uint32_t wrap_s = 0, wrap_t = 0;   // 0 repeat, 1 clamp to edge, 2 mirrored repeat
};
struct FileImage {
  ImageKind kind = ImageKind::kPng;
  std::string name;            // where the bake took it from
  std::vector<uint8_t> bytes;  // the PNG or JPEG as the input held it
};
struct MaterialTable {
  // Texture coordinates in image units ((0, 0) the image's top left): the grid every cluster's
  // TEX_COORD is quantized on, so that a seam vertex decodes to the same bits in each cluster.
  uint32_t uv_bits = 16;
  float uv_origin[2] = {0, 0};
  float uv_range = 1;  // square edge; step = range / (2^bits - 1)
  std::vector<FileMaterial> materials;
  std::vector<FileImage> images;
  bool empty() const { return materials.empty(); }
  double uv_step() const { return double(uv_range) / double((1u << uv_bits) - 1); }
};

// The GLOS chunk (1.4; version 2, with per-channel matrices, 1.5): a glossy bake. Every vertex has a
// transfer matrix M_p (prts/glossy.h says how a runtime lights it), stored by clustered PCA: M_p = mean_c +
// sum_k w_pk basis_ck for the vertex's cluster c, and a specular colour F0 and BRDF parameter of its own.
// With GLOS, every GEOM payload also carries each vertex's cluster, its `basis` weights (16-bit codes on the
// ranges below) and its specular (F0 RGB and the parameter, 16-bit each).
inline constexpr uint32_t kMaxCpcaClusters = 65535, kMaxCpcaBasis = 16;
enum class FileBrdf : uint32_t { kPhong = 1, kGgx = 2 };
inline constexpr const char* kFileBrdfNames[] = {"lambert", "phong", "ggx"};
struct GlossyTable {
  FileBrdf brdf = FileBrdf::kGgx;
  // A vertex's parameter is code / 65535 * parameter_scale: GGX's roughness (scale 1) or Phong's
  // exponent (scale the largest exponent).
  float parameter_scale = 1;
  // The chunk's version: false (1) packed symmetric matrices, true (2) full ones per channel.
  bool per_channel = false;
  uint32_t clusters = 0, basis = 0;
  std::vector<float> weight_min, weight_step;  // per basis vector: w = min + code * step
  std::vector<float> means;                    // clusters x form(...).floats()
  std::vector<float> bases;                    // clusters x basis x form(...).floats()
  bool empty() const { return clusters == 0; }
  MatrixForm form(int lmax, int channels) const { return {lmax, per_channel, channels}; }
};
const char* BrdfName(FileBrdf brdf);

// The LMAP chunk (1.6): a texel bake's lightmap. The map is size x size texels of transfer vectors
// (META's lmax and channels, the same layout as a vertex's), cut into tiles of tile x tile texels
// (the last row and column of tiles cut short by the map's edge). Only tiles holding some texel are
// stored, each in a TILE chunk: `tiles` lists their numbers (ty * tiles_per_row + tx), increasing,
// and TILE chunk k holds tile tiles[k]. A texel's value is min[r] + code * step[r] for range r =
// channel * coeff_count + k; an absent tile's texels are 0. With LMAP, every GEOM payload also carries
// each vertex's lightmap coordinates, (s, t) = codes / 65535, (0, 0) the map's top-left corner: texel
// (i, j) spans [i, i + 1] / size x [j, j + 1] / size.
inline constexpr uint32_t kMaxFileLightmapSize = 16384;
// A lightmap coordinate's code: s = code / kLightmapCodeMax.
inline constexpr double kLightmapCodeMax = 65535.0;
inline constexpr uint32_t kMinTileSize = 16, kMaxTileSize = 256;
enum class TileCodec : uint32_t { kZstdPlanes = 1 };
struct LightmapTable {
  uint32_t size = 0, tile = 64, bits = 12;
  TileCodec codec = TileCodec::kZstdPlanes;
  // Informative: the atlas's charts, the share of texels a triangle covers, its mean stretch.
  uint32_t charts = 0;
  float utilisation = 0, stretch = 1;
  std::vector<float> min, step;  // per channel and coefficient (META's sh_stride)
  std::vector<uint32_t> tiles;
  bool empty() const { return size == 0; }
  uint32_t tiles_per_row() const { return (size + tile - 1) / tile; }
  uint32_t max_code() const { return uint32_t((uint64_t(1) << bits) - 1); }
};

// One decoded tile: texels [x0, x0 + width) x [y0, y0 + height) of the map, row-major, each
// META's sh_stride floats.
struct DecodedTile {
  uint32_t index = 0;  // its TILE chunk's
  uint32_t x0 = 0, y0 = 0, width = 0, height = 0;
  std::vector<float> texels;
};

// What a file's critical extension chunks add to each of its GEOM payloads (null: the file has none).
struct ClusterExtensions {
  const MaterialTable* materials = nullptr;
  const GlossyTable* glossy = nullptr;
  const LightmapTable* lightmap = nullptr;
};

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), continuing from `crc` (0 to start).
uint32_t Crc32c(std::span<const uint8_t> bytes, uint32_t crc = 0);

// The names below are the project's one spelling of each value: prtbake's options, `prts info`,
// the stats JSON and the docs use them.
enum class FileTransferMode : uint32_t { kUnshadowed = 0, kShadowed = 1 };
inline constexpr const char* kFileTransferModeNames[] = {"unshadowed", "shadowed"};
enum class FileEstimator : uint32_t { kNone = 0, kRelative, kAbsolute, kCurvature, kSampled, kUniform };
inline constexpr const char* kFileEstimatorNames[] = {"none",      "relative", "absolute",
                                                      "curvature", "sampled",  "uniform"};
// The name of a value as read from a file; "unknown" for a value this reader does not know.
const char* TransferModeName(FileTransferMode mode);
const char* EstimatorName(FileEstimator estimator);

// META: what the coefficients mean and how they were made.
struct Metadata {
  // Frame: right-handed, +y up, lengths in the input mesh's units (metres_per_unit 0: unknown).
  float metres_per_unit = 0;
  // SH: real, orthonormal over the sphere, Condon-Shortley phase, coefficient k = l(l+1)+m,
  // t = exit transfer with rho/pi folded in (so L = l.t). Only convention 1 exists.
  uint32_t sh_convention = 1;
  uint32_t lmax = 0;
  uint32_t channels = 0;  // 1: grey, 3: RGB (channel-major within a vertex)
  FileTransferMode transfer_mode = FileTransferMode::kShadowed;
  uint32_t rays = 0;  // rays above the horizon per vertex (the direction set holds 2x)
  uint64_t seed = 0;
  float ray_offset = 0;  // absolute, along the normal
  FileEstimator estimator = FileEstimator::kNone;
  uint64_t budget = 0;  // triangles, 0: none
  float tolerance = 0;
  uint64_t vertex_count = 0;    // sum over clusters (seam vertices count once per cluster)
  uint64_t triangle_count = 0;  // sum over clusters
  uint32_t cluster_count = 0;
  float bounds_lo[3] = {0, 0, 0}, bounds_hi[3] = {0, 0, 0};
  std::string provenance;  // UTF-8 JSON object: tool, version, input, options

  uint32_t coeff_count() const { return uint32_t(ShCoeffCount(int(lmax))); }
  uint32_t sh_stride() const { return channels * coeff_count(); }
};

// QUAN: one quantization for every cluster, so that a vertex on a seam decodes to the same bits
// on both sides.
struct Quantization {
  uint32_t position_bits = 14;
  float position_origin[3] = {0, 0, 0};
  float position_range = 1;   // cube edge; grid step = range / (2^bits - 1)
  uint32_t normal_bits = 10;  // Draco octahedral
  uint32_t sh_bits = 10;
  // Per channel and coefficient (index c * coeff_count + k): value = sh_min + q * sh_step.
  std::vector<float> sh_min, sh_step;

  double position_step() const { return double(position_range) / double((1u << position_bits) - 1); }
};

// CTAB: one row per cluster.
struct ClusterInfo {
  uint32_t vertex_count = 0;
  uint32_t triangle_count = 0;
  // Informative: payload bytes spent on the SH attributes (the payload's size minus that of the
  // same mesh encoded without them, as measured by the writer).
  uint32_t sh_bytes = 0;
  float bounds_lo[3] = {0, 0, 0}, bounds_hi[3] = {0, 0, 0};
};

// One entry of the chunk directory (and, with the same fields, one chunk's header).
struct ChunkEntry {
  uint32_t type = 0;
  uint16_t version = 1;
  uint16_t flags = 0;
  uint32_t index = 0;   // cluster index for GEOM, else 0
  uint32_t crc = 0;     // CRC-32C of the payload
  uint64_t offset = 0;  // of the chunk header, from the start of the file
  uint64_t size = 0;    // payload bytes, without header and padding
};

// One decoded cluster, as flat arrays in Draco's decoded vertex order.
struct DecodedCluster {
  uint32_t index = 0;
  std::vector<float> positions;     // 3 per vertex
  std::vector<float> normals;       // 3 per vertex, unit length
  std::vector<float> albedo;        // 3 per vertex, linear RGB, on a 1/65535 grid
  std::vector<uint32_t> triangles;  // 3 per triangle
  std::vector<float> sh;            // sh_stride per vertex: vertex, then channel, then coefficient
  // With MATL (else empty): 2 per vertex, the texture coordinate; 1 per vertex, the material.
  std::vector<float> uv;
  std::vector<uint32_t> material;
  // With GLOS (else empty): per vertex its CPCA cluster, GlossyTable::basis weights, and 4 specular
  // values (F0 red, green, blue and the BRDF parameter).
  std::vector<uint32_t> glossy_cluster;
  std::vector<float> glossy_weights;
  std::vector<float> specular;
  // With LMAP (else empty): 2 per vertex, the lightmap coordinates.
  std::vector<float> lightmap_uv;

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  // Replaces `key` with the bits that say where vertex v is and which surface it shows: its
  // position and normal, and its texture coordinate and material when the file has them. Copies of
  // one vertex in two clusters (a seam) have the same identity, and must then carry the same albedo
  // and SH: they were quantized from the same floats on the same grids.
  void VertexIdentity(size_t v, std::string& key) const {
    key.assign(reinterpret_cast<const char*>(&positions[3 * v]), 12);
    key.append(reinterpret_cast<const char*>(&normals[3 * v]), 12);
    if (!uv.empty()) {
      key.append(reinterpret_cast<const char*>(&uv[2 * v]), 8);
      key.append(reinterpret_cast<const char*>(&material[v]), 4);
    }
    if (!lightmap_uv.empty()) key.append(reinterpret_cast<const char*>(&lightmap_uv[2 * v]), 8);
  }
};

// The longest GEOM payload a cluster of `row`'s counts may have (FORMAT.md, GEOM): twice its
// attributes and indices stored raw (float positions and normals, 16-bit albedo and SH codes, with
// materials a float texture coordinate and a 16-bit material, glossy a 16-bit cluster, at most
// kMaxCpcaBasis 16-bit weights and 4 16-bit specular values, with a lightmap two 16-bit lightmap
// coordinates; 32-bit indices), plus 4 KiB of headers.
uint64_t MaxGeometryPayload(const ClusterInfo& row, const Metadata& meta, bool textured, bool glossy,
                            bool lightmap = false);

// The deepest nesting of [ and { in `json` (brackets inside strings not counted), in one pass; the
// text need not be valid JSON.
size_t JsonNestingDepth(std::string_view json);

}  // namespace prt
