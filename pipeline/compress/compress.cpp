#include "pipeline/compress/compress.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "pipeline/compress/cluster.h"
#include "pipeline/core/stopwatch.h"
#include "prts/codec.h"
#include "prts/lightmap.h"
#include "prts/writer.h"

namespace prt {
namespace {

// One cluster on its way through the pipeline.
struct Work {
  uint32_t index = 0;
  std::vector<float> positions, normals, albedo, sh, uv, weights, specular, lightmap_uv;
  std::vector<uint32_t> triangles, material, glossy_cluster;
  Result<EncodedCluster> encoded = Internal("not encoded");
  double seconds = 0;  // extracting and encoding it
};

// Gathers cluster c's triangles with cluster-local vertex ids (sorted global ids, so the
// extraction does not depend on triangle order within the cluster).
void Extract(const Scene& scene, const Transfer& transfer, const GlossyFileData* glossy,
             const Clustering& clustering, uint32_t c, Work& w) {
  const uint32_t* first = clustering.triangle_order.data() + clustering.begin[c];
  const uint32_t* last = clustering.triangle_order.data() + clustering.begin[c + 1];
  std::vector<uint32_t> ids;
  ids.reserve(3 * size_t(last - first));
  for (const uint32_t* t = first; t != last; ++t)
    for (int k = 0; k < 3; ++k) ids.push_back(scene.triangles[3 * size_t(*t) + k]);
  w.triangles = ids;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  for (uint32_t& v : w.triangles) v = uint32_t(std::lower_bound(ids.begin(), ids.end(), v) - ids.begin());
  const size_t stride = transfer.stride();
  w.positions.resize(3 * ids.size());
  w.normals.resize(3 * ids.size());
  w.albedo.resize(3 * ids.size());
  w.sh.resize(stride * ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    std::copy_n(&scene.positions[3 * size_t(ids[i])], 3, &w.positions[3 * i]);
    std::copy_n(&scene.normals[3 * size_t(ids[i])], 3, &w.normals[3 * i]);
    std::copy_n(&scene.albedo[3 * size_t(ids[i])], 3, &w.albedo[3 * i]);
    std::copy_n(transfer.vertex(ids[i]), stride, &w.sh[stride * i]);
  }
  if (glossy) {
    const size_t basis = glossy->table.basis;
    w.glossy_cluster.resize(ids.size());
    w.weights.resize(basis * ids.size());
    w.specular.resize(4 * ids.size());
    for (size_t i = 0; i < ids.size(); ++i) {
      w.glossy_cluster[i] = glossy->cluster[ids[i]];
      std::copy_n(&glossy->weights[basis * ids[i]], basis, &w.weights[basis * i]);
      std::copy_n(&glossy->specular[4 * size_t(ids[i])], 4, &w.specular[4 * i]);
    }
  }
  if (!scene.lightmap_uv.empty()) {
    w.lightmap_uv.resize(2 * ids.size());
    for (size_t i = 0; i < ids.size(); ++i)
      std::copy_n(&scene.lightmap_uv[2 * size_t(ids[i])], 2, &w.lightmap_uv[2 * i]);
  }
  if (!scene.textured()) return;
  w.uv.resize(2 * ids.size());
  w.material.resize(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    std::copy_n(&scene.uv[2 * size_t(ids[i])], 2, &w.uv[2 * i]);
    w.material[i] = scene.material[ids[i]];
  }
}

// Extracts and encodes cluster w.index into w.encoded, timing it.
// What EncodeWork needs besides the cluster: the file's description and its extensions' data.
struct FileParts {
  const Metadata& meta;
  const Quantization& quant;
  ClusterExtensions extensions;
  const GlossyFileData* glossy;
  bool measure_sh_bytes;
};

void EncodeWork(const Scene& scene, const Transfer& transfer, const Clustering& clustering,
                const FileParts& parts, Work& w) {
  const Stopwatch worker;
  Extract(scene, transfer, parts.glossy, clustering, w.index, w);
  w.encoded = EncodeCluster({w.positions, w.normals, w.albedo, w.triangles, w.sh, w.uv, w.material,
                             w.glossy_cluster, w.weights, w.specular, w.lightmap_uv},
                            parts.meta, parts.quant, parts.measure_sh_bytes, parts.extensions);
  w.seconds = worker.Seconds();
}

// Appends one encoded cluster to the file and counts it.
Status AppendEncoded(PrtsWriter& writer, const EncodedCluster& e, CompressStats& stats) {
  stats.geometry_bytes += e.bytes.size();
  stats.vertices += e.info.vertex_count;
  return writer.AppendCluster(e.info, e.bytes);
}

// The chunks after the clusters (the lightmap's tiles, `tiles`, first), the directory's completion,
// and the file's figures.
Status FinishFile(PrtsWriter& writer, const std::vector<std::vector<uint8_t>>& tiles,
                  const Transfer& transfer, const BakedLight* light, const std::string& stats_json,
                  const Quantization& quant, CompressStats& stats) {
  const Stopwatch finish;
  for (const std::vector<uint8_t>& tile : tiles) {
    PRT_RETURN_IF_ERROR(writer.AppendTile(tile));
    stats.tile_bytes += tile.size();
  }
  stats.tiles = tiles.size();
  if (transfer.bounces) {
    const uint32_t bounces = uint32_t(transfer.bounces);
    PRT_RETURN_IF_ERROR(
        writer.AppendAncillary(kChunkBounces, {reinterpret_cast<const uint8_t*>(&bounces), 4}));
  }
  if (light) PRT_RETURN_IF_ERROR(writer.AppendAncillary(kChunkLight, EncodeLightChunk(*light)));
  if (!stats_json.empty())
    PRT_RETURN_IF_ERROR(writer.AppendAncillary(
        kChunkStats, {reinterpret_cast<const uint8_t*>(stats_json.data()), stats_json.size()}));
  PRT_RETURN_IF_ERROR(writer.Finish());
  stats.seconds_writing += finish.Seconds();
  stats.file_bytes = writer.bytes_written();
  stats.position_error_bound = quant.position_step() / 2;
  for (float step : quant.sh_step) stats.sh_error_bound = std::max(stats.sh_error_bound, double(step) / 2);
  return Status::Ok();
}

// A distributed bake's clusters: each process encodes its block of them in parallel, and the
// first process receives all of them, in order (the others get none). A cluster a process could
// not encode travels as no bytes, and the first process reports it.
Result<std::vector<EncodedCluster>> EncodeSpread(const Scene& scene, const Transfer& transfer,
                                                 const Clustering& clustering, const FileParts& parts,
                                                 Distribution& distribution, CompressStats& stats) {
  const size_t clusters = clustering.cluster_count();
  const Block own = OwnBlock(&distribution, clusters);
  std::vector<std::vector<uint8_t>> items(own.size());
  std::vector<double> seconds(own.size());
  tbb::parallel_for(own.lo, own.hi, [&](size_t c) {
    Work w;
    w.index = uint32_t(c);
    EncodeWork(scene, transfer, clustering, parts, w);
    if (w.encoded.ok()) {  // the table row, then the Draco bytes
      const EncodedCluster& e = w.encoded.value();
      std::vector<uint8_t>& item = items[c - own.lo];
      item.resize(sizeof(ClusterInfo));
      std::memcpy(item.data(), &e.info, sizeof(ClusterInfo));
      item.insert(item.end(), e.bytes.begin(), e.bytes.end());
    }
    seconds[c - own.lo] = w.seconds;
  });
  for (double s : seconds) stats.seconds_encoding += s;
  std::vector<std::vector<uint8_t>> all = distribution.GatherToFirst(std::move(items), clusters);
  std::vector<EncodedCluster> out(all.size());
  for (size_t c = 0; c < all.size(); ++c) {
    if (all[c].size() < sizeof(ClusterInfo))
      return Internal("cluster " + std::to_string(c) + " could not be encoded on the process that had it");
    std::memcpy(&out[c].info, all[c].data(), sizeof(ClusterInfo));
    out[c].bytes.assign(all[c].begin() + sizeof(ClusterInfo), all[c].end());
  }
  return out;
}

}  // namespace

namespace {

// A textured scene's materials, images and the grid its texture coordinates are quantized on: the
// bounding square of every coordinate at 16 bits, a step of about 1/65535 of the texture for
// coordinates in [0, 1] (an image of 4096 texels gets 16 steps per texel).
MaterialTable MaterialTableFor(const Scene& scene) {
  MaterialTable t;
  if (!scene.textured()) return t;
  float lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (size_t i = 0; i < scene.uv.size(); ++i)
    lo[i % 2] = std::min(lo[i % 2], scene.uv[i]), hi[i % 2] = std::max(hi[i % 2], scene.uv[i]);
  const bool any = !scene.uv.empty();
  t.uv_origin[0] = any ? lo[0] : 0, t.uv_origin[1] = any ? lo[1] : 0;
  const float range = any ? std::max(hi[0] - lo[0], hi[1] - lo[1]) : 0;
  t.uv_range = range > 0 ? range : 1;
  for (const SurfaceMaterial& m : scene.materials) {
    FileMaterial f;
    f.name = m.name;
    std::copy(m.base_colour.begin(), m.base_colour.end(), f.base_colour);
    f.image = m.image;
    f.wrap_s = m.wrap_s, f.wrap_t = m.wrap_t;
    t.materials.push_back(f);
  }
  for (const SceneImage& image : scene.images) {
    FileImage f;
    f.kind = image.bytes.size() >= 2 && image.bytes[0] == 0xff && image.bytes[1] == 0xd8 ? ImageKind::kJpeg
                                                                                         : ImageKind::kPng;
    f.name = image.name;
    f.bytes = image.bytes;
    t.images.push_back(std::move(f));
  }
  return t;
}

}  // namespace

namespace {

// The lightmap's table: ranges fitted to its held texels, and the tiles holding any.
LightmapTable LightmapTableFor(const TexelFileData& texels, uint32_t stride, const CompressOptions& options) {
  LightmapTable t;
  t.size = texels.size;
  t.tile = options.tile;
  t.bits = options.texel_bits;
  t.charts = texels.charts;
  t.utilisation = texels.utilisation;
  t.stretch = texels.stretch;
  std::vector<float> held;
  const size_t n = texels.size;
  std::vector<uint8_t> tile_held(size_t(t.tiles_per_row()) * t.tiles_per_row(), 0);
  for (size_t x = 0; x < n * n; ++x) {
    if (texels.state[x] == TexelState::kEmpty) continue;
    held.insert(held.end(), &texels.map[x * stride], &texels.map[x * stride] + stride);
    tile_held[(x / n / t.tile) * t.tiles_per_row() + (x % n) / t.tile] = 1;
  }
  FitLightmapRanges(held, stride, t);
  for (uint32_t k = 0; k < tile_held.size(); ++k)
    if (tile_held[k]) t.tiles.push_back(k);
  return t;
}

}  // namespace

GlossyFileData GlossyFileDataFor(const Cpca& cpca, FileBrdf brdf, float parameter_scale,
                                 std::vector<float> specular) {
  GlossyFileData g;
  g.table.brdf = brdf;
  g.table.parameter_scale = parameter_scale;
  g.table.clusters = uint32_t(cpca.clusters);
  g.table.basis = uint32_t(cpca.basis);
  g.table.means = cpca.means;
  g.table.bases = cpca.bases;
  FitGlossyWeights(cpca.weights, g.table);
  g.cluster = cpca.cluster;
  g.weights = cpca.weights;
  g.specular = std::move(specular);
  return g;
}

namespace {

Quantization QuantizationFor(const Bounds& b, const Transfer& transfer, const CompressOptions& options) {
  Quantization q;
  q.position_bits = options.position_bits;
  q.normal_bits = options.normal_bits;
  float range = 0;
  for (int a = 0; a < 3; ++a) {
    q.position_origin[a] = b.lo[a];
    range = std::max(range, b.hi[a] - b.lo[a]);
  }
  q.position_range = range > 0 ? range : 1.f;
  FitShQuantization(transfer.coeffs, uint32_t(transfer.stride()), options.sh_bits, q);
  return q;
}

}  // namespace

Status CheckCompressOptions(const CompressOptions& options) {
  if (options.sh_bits < kMinShBits || options.sh_bits > kMaxShBits)
    return InvalidInput("SH bits " + std::to_string(options.sh_bits) + ": must be " +
                        std::to_string(kMinShBits) + " to " + std::to_string(kMaxShBits));
  if (options.position_bits < kMinPositionBits || options.position_bits > kMaxPositionBits)
    return InvalidInput("position bits " + std::to_string(options.position_bits) + ": must be " +
                        std::to_string(kMinPositionBits) + " to " + std::to_string(kMaxPositionBits));
  if (options.texel_bits < kMinTexelBits || options.texel_bits > kMaxTexelBits)
    return InvalidInput("texel bits " + std::to_string(options.texel_bits) + ": must be " +
                        std::to_string(kMinTexelBits) + " to " + std::to_string(kMaxTexelBits));
  if (options.cluster_vertices < kMinClusterVertices || options.cluster_vertices > kMaxClusterVertices)
    return InvalidInput("cluster vertices " + std::to_string(options.cluster_vertices) + ": must be " +
                        std::to_string(kMinClusterVertices) + " to " + std::to_string(kMaxClusterVertices));
  return Status::Ok();
}

Result<std::vector<uint8_t>> WritePrtsToMemory(const Scene& scene, const Transfer& transfer,
                                               const Metadata& meta, const CompressOptions& options,
                                               const std::string& stats_json, const BakedLight* light,
                                               const GlossyFileData* glossy, const TexelFileData* texels) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::tmpfile(), &std::fclose);
  if (!file) return IoError("cannot create a temporary file for the .prts bytes");
  PRT_RETURN_IF_ERROR(
      WritePrts(scene, transfer, meta, options, stats_json, file.get(), {}, light, nullptr, glossy, texels)
          .status());
  std::vector<uint8_t> bytes;
  if (std::fseek(file.get(), 0, SEEK_END) != 0) return IoError("cannot seek the temporary .prts file");
  bytes.resize(size_t(std::ftell(file.get())));
  std::rewind(file.get());
  if (std::fread(bytes.data(), 1, bytes.size(), file.get()) != bytes.size())
    return IoError("short read of the temporary .prts file");
  return bytes;
}

Quantization MakeQuantization(const Scene& scene, const Transfer& transfer, const CompressOptions& options) {
  return QuantizationFor(ComputeBounds(scene.positions), transfer, options);
}

Result<CompressStats> WritePrts(const Scene& scene, const Transfer& transfer, Metadata meta,
                                const CompressOptions& options, const std::string& stats_json, std::FILE* out,
                                const ProgressFn& progress, const BakedLight* light,
                                Distribution* distribution, const GlossyFileData* glossy,
                                const TexelFileData* texels) {
  PRT_RETURN_IF_ERROR(CheckCompressOptions(options));
  if (texels && (scene.lightmap_uv.size() != 2 * scene.vertex_count() ||
                 texels->map.size() != size_t(texels->size) * texels->size * transfer.stride() ||
                 texels->state.size() != size_t(texels->size) * texels->size))
    return Internal("WritePrts: the lightmap does not match the scene");
  if (glossy && (glossy->cluster.size() != scene.vertex_count() ||
                 glossy->weights.size() != scene.vertex_count() * glossy->table.basis ||
                 glossy->specular.size() != 4 * scene.vertex_count() ||
                 glossy->table.means.size() !=
                     glossy->table.clusters * glossy->table.form(transfer.lmax, transfer.channels).floats()))
    return Internal("WritePrts: the glossy data does not match the scene");
  const Stopwatch clock;
  meta.lmax = uint32_t(transfer.lmax);
  meta.channels = uint32_t(transfer.channels);
  const Bounds bounds = ComputeBounds(scene.positions);
  std::copy_n(bounds.lo, 3, meta.bounds_lo);
  std::copy_n(bounds.hi, 3, meta.bounds_hi);
  // Both serial, independent of each other.
  Quantization quant;
  Clustering clustering;
  tbb::parallel_invoke([&] { quant = QuantizationFor(bounds, transfer, options); },
                       [&] { clustering = BuildClusters(scene, options.cluster_vertices); });
  const uint32_t clusters = uint32_t(clustering.cluster_count());
  const MaterialTable table = MaterialTableFor(scene);
  const LightmapTable lightmap =
      texels ? LightmapTableFor(*texels, uint32_t(transfer.stride()), options) : LightmapTable{};
  const FileParts parts{
      meta,
      quant,
      {table.empty() ? nullptr : &table, glossy ? &glossy->table : nullptr, texels ? &lightmap : nullptr},
      glossy,
      options.measure_sh_bytes};
  CompressStats stats;
  stats.clusters = clusters;
  // The tiles, each compressed on its own worker, are written after the clusters (by the process
  // that writes the file).
  std::vector<std::vector<uint8_t>> tiles(lightmap.tiles.size());
  const auto encode_tiles = [&] {
    const Stopwatch tiling;
    tbb::parallel_for(size_t(0), tiles.size(), [&](size_t k) {
      tiles[k] = EncodeTile(lightmap, uint32_t(transfer.stride()), texels->map, lightmap.tiles[k]);
    });
    stats.seconds_tiles = tiling.Seconds();
  };
  std::vector<uint32_t> ancillary;
  if (transfer.bounces) ancillary.push_back(kChunkBounces);
  if (light) ancillary.push_back(kChunkLight);
  if (!stats_json.empty()) ancillary.push_back(kChunkStats);
  if (distribution && distribution->size() > 1) {
    stats.seconds_prepare = clock.Seconds();
    PRT_ASSIGN_OR_RETURN(std::vector<EncodedCluster> encoded,
                         EncodeSpread(scene, transfer, clustering, parts, *distribution, stats));
    if (!out) return stats;  // another process writes the file
    encode_tiles();
    PRT_ASSIGN_OR_RETURN(PrtsWriter writer,
                         PrtsWriter::Begin(out, meta, quant, clusters, ancillary, parts.extensions));
    const Stopwatch writing;
    for (size_t c = 0; c < encoded.size(); ++c) {
      PRT_RETURN_IF_ERROR(AppendEncoded(writer, encoded[c], stats));
      if (progress) progress("compress", c + 1, clusters);
    }
    stats.seconds_writing += writing.Seconds();
    PRT_RETURN_IF_ERROR(FinishFile(writer, tiles, transfer, light, stats_json, quant, stats));
    return stats;
  }
  encode_tiles();
  PRT_ASSIGN_OR_RETURN(PrtsWriter writer,
                       PrtsWriter::Begin(out, meta, quant, clusters, ancillary, parts.extensions));
  stats.seconds_prepare = clock.Seconds();
  Status failure;                   // written by the output stage only
  std::atomic<bool> failed{false};  // read by the input stage, which runs concurrently with it
  uint32_t next = 0;
  std::atomic<size_t> done{0};
  // Clusters are numbered in order, extracted and encoded on every worker, and written in order.
  // The token count bounds how many clusters are in flight, hence the memory.
  const size_t tokens = 2 * size_t(tbb::this_task_arena::max_concurrency());
  const auto number = [&](tbb::flow_control& fc) -> std::shared_ptr<Work> {
    if (next == clusters || failed) {
      fc.stop();
      return nullptr;
    }
    auto w = std::make_shared<Work>();
    w->index = next++;
    return w;
  };
  const auto encode = [&](std::shared_ptr<Work> w) {
    EncodeWork(scene, transfer, clustering, parts, *w);
    return w;
  };
  const auto write = [&](std::shared_ptr<Work> w) {
    if (failed) return;
    const Stopwatch writing;
    stats.seconds_encoding += w->seconds;
    failure = w->encoded.ok() ? AppendEncoded(writer, w->encoded.value(), stats) : w->encoded.status();
    failed = !failure.ok();
    stats.seconds_writing += writing.Seconds();
    if (progress) progress("compress", ++done, clusters);
  };
  tbb::parallel_pipeline(
      tokens,
      tbb::make_filter<void, std::shared_ptr<Work>>(tbb::filter_mode::serial_in_order, number) &
          tbb::make_filter<std::shared_ptr<Work>, std::shared_ptr<Work>>(tbb::filter_mode::parallel, encode) &
          tbb::make_filter<std::shared_ptr<Work>, void>(tbb::filter_mode::serial_in_order, write));
  PRT_RETURN_IF_ERROR(failure);
  PRT_RETURN_IF_ERROR(FinishFile(writer, tiles, transfer, light, stats_json, quant, stats));
  return stats;
}

}  // namespace prt
