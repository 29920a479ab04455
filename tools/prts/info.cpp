// prts info: the header, metadata, chunks, clusters, sizes and error bounds of a .prts file.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <vector>

#include "pipeline/core/json_text.h"
#include "prts/reader.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"

namespace prt::cli {

using nlohmann::ordered_json;
using prt::Result;
using prt::Status;

namespace {

ordered_json Bounds(const float lo[3], const float hi[3]) {
  return {{"lo", {lo[0], lo[1], lo[2]}}, {"hi", {hi[0], hi[1], hi[2]}}};
}

// Largest quantization error of any SH coefficient in band l (step / 2 over its ranges).
std::vector<double> BandErrorBounds(const prt::PrtsInfo& info) {
  const uint32_t coeffs = info.meta.coeff_count();
  std::vector<double> bands(info.meta.lmax + 1, 0.0);
  for (size_t r = 0; r < info.quant.sh_step.size(); ++r) {
    const size_t k = r % coeffs;
    const size_t l = size_t(std::sqrt(double(k)));
    bands[l] = std::max(bands[l], double(info.quant.sh_step[r]) / 2);
  }
  return bands;
}

ordered_json Describe(const std::string& path, const prt::PrtsFile& file) {
  const prt::PrtsInfo& info = file.info();
  const prt::Metadata& m = info.meta;
  ordered_json j;
  j["file"] = path;
  j["bytes"] = info.file_size;
  j["version"] = std::to_string(info.major) + "." + std::to_string(info.minor);
  ordered_json provenance = ordered_json::parse(m.provenance, nullptr, false);
  j["metadata"] = {{"frame", "right-handed, +y up"},
                   {"metres_per_unit", m.metres_per_unit},
                   {"sh",
                    {{"basis", "real orthonormal, Condon-Shortley phase"},
                     {"ordering", "k = l(l+1)+m"},
                     {"lmax", m.lmax},
                     {"coefficients", m.coeff_count()},
                     {"channels", m.channels},
                     {"meaning", "exit transfer with albedo/pi folded in: L = l . t"}}},
                   {"transfer", prt::TransferModeName(m.transfer_mode)},
                   {"bounces", info.bounces},
                   {"rays_per_vertex", m.rays},
                   {"seed", m.seed},
                   {"ray_offset", m.ray_offset},
                   {"estimator", prt::EstimatorName(m.estimator)},
                   {"budget", m.budget},
                   {"tolerance", m.tolerance},
                   {"vertices", m.vertex_count},
                   {"triangles", m.triangle_count},
                   {"clusters", m.cluster_count},
                   {"bounds", Bounds(m.bounds_lo, m.bounds_hi)},
                   {"provenance", provenance.is_discarded() ? ordered_json(m.provenance) : provenance}};
  if (info.light) {
    const prt::BakedLight& l = *info.light;
    const size_t count = size_t(prt::ShCoeffCount(int(l.lmax)));
    const auto channel = [&](int c) {
      return std::vector<float>(l.coeffs.begin() + long(c * count), l.coeffs.begin() + long((c + 1) * count));
    };
    const char* centres[] = {"", "+x", "-z"};
    j["light"] = {{"source", l.source}, {"env_centre", centres[uint32_t(l.centre)]},
                  {"lmax", l.lmax},     {"meaning", "radiance SH (FORMAT.md): L = l . t"},
                  {"r", channel(0)},    {"g", channel(1)},
                  {"b", channel(2)}};
  }
  if (!info.materials.empty()) {
    const prt::MaterialTable& t = info.materials;
    const char* wraps[] = {"repeat", "clamp", "mirror"};
    ordered_json materials = ordered_json::array(), images = ordered_json::array();
    for (const prt::FileMaterial& mat : t.materials)
      materials.push_back({{"name", mat.name},
                           {"base_colour", {mat.base_colour[0], mat.base_colour[1], mat.base_colour[2]}},
                           {"image", mat.image >= 0 ? ordered_json(mat.image) : ordered_json(nullptr)},
                           {"wrap", {wraps[mat.wrap_s], wraps[mat.wrap_t]}}});
    for (const prt::FileImage& image : t.images)
      images.push_back({{"name", image.name},
                        {"kind", image.kind == prt::ImageKind::kPng ? "png" : "jpeg"},
                        {"bytes", image.bytes.size()}});
    j["materials"] = {{"meaning",
                       "the transfer leaves the surface's albedo out: radiance = base_colour x "
                       "image(uv) x (l . t) (FORMAT.md, MATL)"},
                      {"uv_bits", t.uv_bits},
                      {"uv_origin", {t.uv_origin[0], t.uv_origin[1]}},
                      {"uv_range", t.uv_range},
                      {"uv_error_bound", t.uv_step() / 2},
                      {"materials", materials},
                      {"images", images}};
  }
  if (!info.glossy.empty()) {
    const prt::GlossyTable& g = info.glossy;
    uint64_t chunk_bytes = 0;
    for (const prt::ChunkEntry& e : info.chunks)
      if (e.type == prt::kChunkGlossy) chunk_bytes = e.size;
    j["glossy"] = {{"meaning",
                    "a transfer matrix per vertex, M = mean_c + sum_k w_k basis_ck; specular radiance = "
                    "(M l) . (F0 scale + bias) of the BRDF's kernel at the view (FORMAT.md, GLOS)"},
                   {"brdf", prt::BrdfName(g.brdf)},
                   {"parameter_scale", g.parameter_scale},
                   {"cpca_clusters", g.clusters},
                   {"cpca_basis", g.basis},
                   {"matrix_form", g.per_channel ? "per-channel" : "symmetric"},
                   {"matrix_floats", g.form(int(info.meta.lmax), int(info.meta.channels)).floats()},
                   {"table_bytes", chunk_bytes}};
  }
  if (!info.lightmap.empty()) {
    const prt::LightmapTable& t = info.lightmap;
    uint64_t tile_bytes = 0;
    for (size_t k : info.tile_chunk) tile_bytes += info.chunks[k].size;
    double bound = 0;
    for (float s : t.step) bound = std::max(bound, double(s) / 2);
    j["lightmap"] = {{"meaning",
                      "the transfer in the texels of a size x size map, sampled bilinearly at each vertex's "
                      "interpolated lightmap coordinates (FORMAT.md, LMAP and TILE)"},
                     {"size", t.size},
                     {"tile", t.tile},
                     {"tiles", t.tiles.size()},
                     {"tiles_possible", uint64_t(t.tiles_per_row()) * t.tiles_per_row()},
                     {"bits", t.bits},
                     {"error_bound", bound},
                     {"charts", t.charts},
                     {"utilisation", t.utilisation},
                     {"stretch", t.stretch},
                     {"tile_bytes", tile_bytes}};
  }
  const prt::Quantization& q = info.quant;
  double sh_bound = 0;
  for (float s : q.sh_step) sh_bound = std::max(sh_bound, double(s) / 2);
  j["quantization"] = {
      {"position_bits", q.position_bits},
      {"position_origin", {q.position_origin[0], q.position_origin[1], q.position_origin[2]}},
      {"position_range", q.position_range},
      {"position_error_bound", q.position_step() / 2},
      {"normal_bits", q.normal_bits},
      {"sh_bits", q.sh_bits},
      {"sh_error_bound", sh_bound},
      {"sh_error_bound_per_band", BandErrorBounds(info)}};
  ordered_json chunks = ordered_json::array();
  for (const prt::ChunkEntry& e : info.chunks) {
    char crc[16];
    std::snprintf(crc, sizeof crc, "%08x", e.crc);
    chunks.push_back({{"type", prt::ChunkTypeName(e.type)},
                      {"index", e.index},
                      {"offset", e.offset},
                      {"size", e.size},
                      {"crc32c", crc},
                      {"critical", bool(e.flags & prt::kChunkCritical)}});
  }
  j["chunks"] = chunks;
  ordered_json clusters = ordered_json::array();
  uint64_t payload = 0, sh = 0;
  bool sh_measured = !info.clusters.empty();  // 0 SH bytes: the writer did not measure them
  for (size_t i = 0; i < info.clusters.size(); ++i) {
    const prt::ClusterInfo& c = info.clusters[i];
    const uint64_t bytes = info.chunks[info.cluster_chunk[i]].size;
    payload += bytes;
    sh += c.sh_bytes;
    sh_measured &= c.sh_bytes > 0;
    clusters.push_back({{"vertices", c.vertex_count},
                        {"triangles", c.triangle_count},
                        {"bytes", bytes},
                        {"sh_bytes", c.sh_bytes ? ordered_json(c.sh_bytes) : ordered_json(nullptr)},
                        {"bounds", Bounds(c.bounds_lo, c.bounds_hi)}});
  }
  j["clusters"] = clusters;
  const double v = double(std::max<uint64_t>(m.vertex_count, 1));
  const double raw = double(3 + 3 + 3) * 4 + double(m.sh_stride()) * 4;
  // Without the writer's measurement the GEOM payloads are one figure: geometry and SH together.
  j["bytes_per_vertex"] = {
      {"file", double(info.file_size) / v},
      {"geometry", sh_measured ? ordered_json(double(payload - sh) / v) : ordered_json(nullptr)},
      {"sh", sh_measured ? ordered_json(double(sh) / v) : ordered_json(nullptr)},
      {"geometry_and_sh", double(payload) / v},
      {"raw_float32", raw}};
  if (!info.stats_json.empty()) {
    ordered_json stats = ordered_json::parse(info.stats_json, nullptr, false);
    if (!stats.is_discarded()) j["stats"] = stats;
  }
  return j;
}

void PrintInfo(const ordered_json& j) {
  const auto& m = j["metadata"];
  const auto& q = j["quantization"];
  const auto& b = j["bytes_per_vertex"];
  std::printf("%s: .prts %s, %llu bytes\n", j["file"].get<std::string>().c_str(),
              j["version"].get<std::string>().c_str(), (unsigned long long)j["bytes"].get<uint64_t>());
  std::printf("  mesh: %llu vertices, %llu triangles in %u clusters\n",
              (unsigned long long)m["vertices"].get<uint64_t>(),
              (unsigned long long)m["triangles"].get<uint64_t>(), m["clusters"].get<uint32_t>());
  std::printf(
      "  transfer: %s + %u bounces, lmax %u (%u coefficients) x %u channels, %u rays/vertex, seed %llu, "
      "estimator %s\n",
      m["transfer"].get<std::string>().c_str(), m["bounces"].get<uint32_t>(), m["sh"]["lmax"].get<uint32_t>(),
      m["sh"]["coefficients"].get<uint32_t>(), m["sh"]["channels"].get<uint32_t>(),
      m["rays_per_vertex"].get<uint32_t>(), (unsigned long long)m["seed"].get<uint64_t>(),
      m["estimator"].get<std::string>().c_str());
  if (j.contains("light"))
    std::printf("  light: %s (lmax %u; prts info --json lists its SH)\n",
                j["light"]["source"].get<std::string>().c_str(), j["light"]["lmax"].get<uint32_t>());
  if (j.contains("materials")) {
    const auto& t = j["materials"];
    uint64_t image_bytes = 0;
    for (const auto& image : t["images"]) image_bytes += image["bytes"].get<uint64_t>();
    std::printf(
        "  materials: %zu, %zu images (%llu bytes), texture coordinates %u bits (error <= %.3g); the "
        "transfer leaves their albedo out\n",
        t["materials"].size(), t["images"].size(), (unsigned long long)image_bytes,
        t["uv_bits"].get<uint32_t>(), t["uv_error_bound"].get<double>());
  }
  if (j.contains("glossy")) {
    const auto& g = j["glossy"];
    std::printf(
        "  glossy: %s; %s transfer matrices (%u floats) as %u CPCA clusters of %u basis matrices (%llu "
        "bytes)\n",
        g["brdf"].get<std::string>().c_str(), g["matrix_form"].get<std::string>().c_str(),
        g["matrix_floats"].get<uint32_t>(), g["cpca_clusters"].get<uint32_t>(),
        g["cpca_basis"].get<uint32_t>(), (unsigned long long)g["table_bytes"].get<uint64_t>());
  }
  if (j.contains("lightmap")) {
    const auto& t = j["lightmap"];
    std::printf(
        "  lightmap: %u x %u texels, %zu of %llu tiles of %u (%llu bytes), %u-bit codes (error <= %.3g); "
        "atlas of %u "
        "charts, %.1f%% covered, stretch %.3f\n",
        t["size"].get<uint32_t>(), t["size"].get<uint32_t>(), t["tiles"].get<size_t>(),
        (unsigned long long)t["tiles_possible"].get<uint64_t>(), t["tile"].get<uint32_t>(),
        (unsigned long long)t["tile_bytes"].get<uint64_t>(), t["bits"].get<uint32_t>(),
        t["error_bound"].get<double>(), t["charts"].get<uint32_t>(), 100 * t["utilisation"].get<double>(),
        t["stretch"].get<double>());
  }
  std::printf(
      "  quantization: positions %u bits (error <= %.3g), normals %u bits, SH %u bits (error <= %.3g)\n",
      q["position_bits"].get<uint32_t>(), q["position_error_bound"].get<double>(),
      q["normal_bits"].get<uint32_t>(), q["sh_bits"].get<uint32_t>(), q["sh_error_bound"].get<double>());
  if (b["sh"].is_null())
    std::printf(
        "  bytes/vertex: %.2f in the file = %.2f geometry and SH + framing (raw float32: %.0f; the split: "
        "prtbake "
        "--measure-sh-bytes)\n",
        b["file"].get<double>(), b["geometry_and_sh"].get<double>(), b["raw_float32"].get<double>());
  else
    std::printf("  bytes/vertex: %.2f in the file = %.2f geometry + %.2f SH + framing (raw float32: %.0f)\n",
                b["file"].get<double>(), b["geometry"].get<double>(), b["sh"].get<double>(),
                b["raw_float32"].get<double>());
  std::printf("  chunks:\n");
  size_t shown = 0;
  for (const auto& c : j["chunks"]) {
    if (++shown > 12 && shown < j["chunks"].size()) {
      if (shown == 13) std::printf("    ... %zu more\n", j["chunks"].size() - 13);
      continue;
    }
    std::printf("    %-4s #%-5u offset %10llu size %10llu crc %s%s\n", c["type"].get<std::string>().c_str(),
                c["index"].get<uint32_t>(), (unsigned long long)c["offset"].get<uint64_t>(),
                (unsigned long long)c["size"].get<uint64_t>(), c["crc32c"].get<std::string>().c_str(),
                c["critical"].get<bool>() ? "" : " (ancillary)");
  }
}

}  // namespace

namespace {

int Info(const std::string& path, bool json) {
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return prt::ReportError("prts info", file.status());
  const ordered_json j = Describe(path, file.value());
  if (json)
    std::printf("%s\n", prt::DumpJson(j, 2).c_str());
  else
    PrintInfo(j);
  return 0;
}

}  // namespace

Command AddInfo(CLI::App& prts, Shared&) {
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = prts.add_subcommand("info", "header, metadata, chunks, clusters, sizes and error bounds");
  cmd->add_option("file", *path, ".prts file")->required();
  cmd->add_flag("--json", *json, "print one JSON object");
  return {cmd, [=] { return Info(*path, *json); }};
}

}  // namespace prt::cli
