// prtbench loader: .prts decoding (CRC, validation, Draco, dequantization) against Draco's own
// decode of the same payloads, and of the geometry alone.
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include <cmath>

#include "bench/prtbench/common.h"
#include "pipeline/core/stopwatch.h"
#include "prts/reader.h"

namespace prt::bench {
namespace {

int Loader(const std::string& input, size_t budget, int repeats, bool json) {
  const Scene scene = LoadOrDie(input, true);
  Result<BakeResult> bake = RunBake(scene, DefaultBakeOptions(64, budget));
  if (!bake.ok()) return 2;
  Result<std::vector<uint8_t>> written =
      WritePrtsToMemory(bake->scene, bake->transfer, Metadata{}, CompressOptions{});
  if (!written.ok()) return 2;
  std::vector<uint8_t> bytes = std::move(written).value();
  Result<PrtsFile> file = PrtsFile::FromBorrowed(bytes);
  if (!file.ok()) return 2;
  const PrtsInfo& info = file->info();
  // Draco alone on the same payloads (geometry and SH), and on the geometry alone (the same
  // clusters re-encoded without the SH attributes).
  std::vector<std::vector<char>> geometry_only;
  for (uint32_t c = 0; c < info.clusters.size(); ++c) {
    Result<DecodedCluster> d = file->DecodeCluster(c);
    if (!d.ok()) return 2;
    draco::Mesh mesh;
    mesh.set_num_points(uint32_t(d->vertex_count()));
    for (size_t t = 0; t < d->triangle_count(); ++t)
      mesh.AddFace({draco::PointIndex(d->triangles[3 * t]), draco::PointIndex(d->triangles[3 * t + 1]),
                    draco::PointIndex(d->triangles[3 * t + 2])});
    for (auto [type, data] : {std::pair{draco::GeometryAttribute::POSITION, &d->positions},
                              std::pair{draco::GeometryAttribute::NORMAL, &d->normals}}) {
      draco::GeometryAttribute ga;
      ga.Init(type, nullptr, 3, draco::DT_FLOAT32, false, 12, 0);
      const int id = mesh.AddAttribute(ga, true, uint32_t(d->vertex_count()));
      for (size_t v = 0; v < d->vertex_count(); ++v)
        mesh.attribute(id)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(v)), &(*data)[3 * v]);
    }
    draco::Encoder encoder;
    encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION,
                                             int(info.quant.position_bits), 3, info.quant.position_origin,
                                             info.quant.position_range);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, int(info.quant.normal_bits));
    draco::EncoderBuffer buffer;
    if (!encoder.EncodeMeshToBuffer(mesh, &buffer).ok()) return 2;
    geometry_only.emplace_back(buffer.data(), buffer.data() + buffer.size());
  }
  const auto draco_decode = [&](const auto& payload) {
    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(payload.data()), payload.size());
    draco::Decoder decoder;
    return decoder.DecodeMeshFromBuffer(&in).ok();
  };
  double ours = INFINITY, draco_full = INFINITY, draco_geometry = INFINITY;
  for (int rep = 0; rep < repeats; ++rep) {
    Stopwatch clock;
    if (!file->DecodeAll(1).ok()) return 2;
    ours = std::min(ours, clock.Seconds());
    clock.Restart();
    for (size_t c = 0; c < info.clusters.size(); ++c)
      if (!draco_decode(file->Payload(info.cluster_chunk[c]))) return 2;
    draco_full = std::min(draco_full, clock.Seconds());
    clock.Restart();
    for (const auto& g : geometry_only)
      if (!draco_decode(g)) return 2;
    draco_geometry = std::min(draco_geometry, clock.Seconds());
  }
  const double v = double(info.meta.vertex_count);
  ordered_json j = {{"mesh", input + " + ground"},
                    {"vertices", info.meta.vertex_count},
                    {"clusters", info.clusters.size()},
                    {"file_bytes", bytes.size()},
                    {"prts_vertices_per_s", v / ours},
                    {"draco_same_payload_vertices_per_s", v / draco_full},
                    {"draco_geometry_only_vertices_per_s", v / draco_geometry},
                    {"overhead_vs_draco_same_payload", ours / draco_full - 1},
                    {"ratio_vs_draco_geometry_only", ours / draco_geometry}};
  Emit(json, j,
       Format(
           "loader: %s + ground refined to %zu triangles, %.0f vertices in %zu clusters, one thread, best of "
           "%d\n"
           "  prts (CRC, validation, Draco, dequantization): %6.2f Mvertices/s\n"
           "  Draco alone, same payloads (geometry + SH)   : %6.2f Mvertices/s -> the format adds %.1f%%\n"
           "  Draco alone, geometry without SH             : %6.2f Mvertices/s -> prts takes %.2fx as long\n",
           input.c_str(), budget, v, info.clusters.size(), repeats, v / ours / 1e6, v / draco_full / 1e6,
           100 * (ours / draco_full - 1), v / draco_geometry / 1e6, ours / draco_geometry));
  return 0;
}

}  // namespace

Command AddLoader(CLI::App& app, Shared& shared) {
  CLI::App* cmd;
  const auto a = AddBakeCommand(app, shared, "loader", ".prts decode vs Draco decode",
                                {.rays = 64, .budget = 200000}, kRepeats, cmd);
  return {cmd, [a] { return Loader(a->mesh, a->budget, a->repeats, a->json); }};
}

}  // namespace prt::bench
