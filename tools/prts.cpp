// prts: inspects, validates and converts .prts files (info, verify, extract, export).
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <tuple>
#include <unordered_map>

#include "io/atomic_file.h"
#include "io/gltf_export.h"
#include "io/image_io.h"
#include "io/ply_export.h"
#include "io/prts_scene.h"
#include "pipeline/lighting.h"
#include "prts/reader.h"
#include "tools/bake_view.h"
#include "tools/cli_common.h"
#include "tools/render.h"

namespace {

using nlohmann::ordered_json;
using prt::Result;
using prt::Status;

const char* ModeName(prt::FileTransferMode m) {
  return m == prt::FileTransferMode::kShadowed ? "shadowed" : "unshadowed";
}

const char* EstimatorName(prt::FileEstimator e) { return prt::kFileEstimatorNames[size_t(e)]; }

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
                   {"transfer", ModeName(m.transfer_mode)},
                   {"rays_per_vertex", m.rays},
                   {"seed", m.seed},
                   {"ray_offset", m.ray_offset},
                   {"estimator", EstimatorName(m.estimator)},
                   {"budget", m.budget},
                   {"tolerance", m.tolerance},
                   {"vertices", m.vertex_count},
                   {"triangles", m.triangle_count},
                   {"clusters", m.cluster_count},
                   {"bounds", Bounds(m.bounds_lo, m.bounds_hi)},
                   {"provenance", provenance.is_discarded() ? ordered_json(m.provenance) : provenance}};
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
  for (size_t i = 0; i < info.clusters.size(); ++i) {
    const prt::ClusterInfo& c = info.clusters[i];
    const uint64_t bytes = info.chunks[info.cluster_chunk[i]].size;
    payload += bytes;
    sh += c.sh_bytes;
    clusters.push_back({{"vertices", c.vertex_count},
                        {"triangles", c.triangle_count},
                        {"bytes", bytes},
                        {"sh_bytes", c.sh_bytes},
                        {"bounds", Bounds(c.bounds_lo, c.bounds_hi)}});
  }
  j["clusters"] = clusters;
  const double v = double(std::max<uint64_t>(m.vertex_count, 1));
  const double raw = double(3 + 3 + 3) * 4 + double(m.sh_stride()) * 4;
  j["bytes_per_vertex"] = {{"file", double(info.file_size) / v},
                           {"geometry", double(payload - sh) / v},
                           {"sh", double(sh) / v},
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
      "  transfer: %s, lmax %u (%u coefficients) x %u channels, %u rays/vertex, seed %llu, estimator %s\n",
      m["transfer"].get<std::string>().c_str(), m["sh"]["lmax"].get<uint32_t>(),
      m["sh"]["coefficients"].get<uint32_t>(), m["sh"]["channels"].get<uint32_t>(),
      m["rays_per_vertex"].get<uint32_t>(), (unsigned long long)m["seed"].get<uint64_t>(),
      m["estimator"].get<std::string>().c_str());
  std::printf(
      "  quantization: positions %u bits (error <= %.3g), normals %u bits, SH %u bits (error <= %.3g)\n",
      q["position_bits"].get<uint32_t>(), q["position_error_bound"].get<double>(),
      q["normal_bits"].get<uint32_t>(), q["sh_bits"].get<uint32_t>(), q["sh_error_bound"].get<double>());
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

// Seams: every position must lie on the file's one grid (a cluster quantized on its own grid would
// open cracks), and copies of a vertex in two clusters (same position and normal) must carry the
// same albedo and SH.
struct SeamReport {
  size_t shared_positions = 0;
};

Result<SeamReport> CheckSeams(const prt::PrtsInfo& info, const std::vector<prt::DecodedCluster>& clusters) {
  const prt::Quantization& q = info.quant;
  const double step = q.position_step();
  const size_t stride = info.meta.sh_stride();
  struct Seen {
    uint32_t cluster;
    uint32_t vertex;
  };
  std::unordered_map<std::string, Seen> by_point;  // position + normal bits -> first copy
  std::unordered_map<std::string, uint32_t> position_cluster;
  SeamReport report;
  std::string key;
  for (const prt::DecodedCluster& c : clusters) {
    const prt::ClusterInfo& row = info.clusters[c.index];
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t v = 0; v < c.vertex_count(); ++v) {
      for (int a = 0; a < 3; ++a) {
        const double x = c.positions[3 * v + a], o = q.position_origin[a];
        const double on_grid = o + std::round((x - o) / step) * step;
        const double slack = std::max(
            1e-3 * step, 8 * std::numeric_limits<float>::epsilon() * (std::abs(o) + q.position_range));
        if (std::abs(x - on_grid) > slack)
          return prt::InvalidInput("cluster " + std::to_string(c.index) + " vertex " + std::to_string(v) +
                                   ": position is off the file's quantization grid (seams would crack)");
        lo[a] = std::min(lo[a], c.positions[3 * v + a]);
        hi[a] = std::max(hi[a], c.positions[3 * v + a]);
      }
      key.assign(reinterpret_cast<const char*>(&c.positions[3 * v]), 12);
      const auto [pos_it, new_position] = position_cluster.emplace(key, c.index);
      if (!new_position && pos_it->second != c.index) {
        ++report.shared_positions;
        pos_it->second = c.index;
      }
      key.append(reinterpret_cast<const char*>(&c.normals[3 * v]), 12);
      const auto [it, inserted] = by_point.emplace(key, Seen{c.index, uint32_t(v)});
      if (inserted || it->second.cluster == c.index) continue;
      const prt::DecodedCluster& other = clusters[it->second.cluster];
      const size_t w = it->second.vertex;
      if (std::memcmp(&c.sh[stride * v], &other.sh[stride * w], 4 * stride) != 0 ||
          std::memcmp(&c.albedo[3 * v], &other.albedo[3 * w], 12) != 0)
        return prt::InvalidInput("cluster " + std::to_string(c.index) + " vertex " + std::to_string(v) +
                                 " and cluster " + std::to_string(it->second.cluster) + " vertex " +
                                 std::to_string(w) +
                                 ": the same seam vertex decodes to different SH or albedo");
    }
    for (int a = 0; a < 3; ++a)
      if (lo[a] != row.bounds_lo[a] || hi[a] != row.bounds_hi[a])
        return prt::InvalidInput("cluster " + std::to_string(c.index) +
                                 ": decoded bounds differ from the cluster table");
  }
  return report;
}

int Info(const std::string& path, bool json) {
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return prt::ReportError("prts info", file.status());
  const ordered_json j = Describe(path, file.value());
  if (json)
    std::printf("%s\n", j.dump(2).c_str());
  else
    PrintInfo(j);
  return 0;
}

int Verify(const std::string& path, bool json, unsigned threads) {
  const auto fail = [&](const Status& s) {
    if (json)
      std::printf("%s\n",
                  ordered_json{{"file", path}, {"valid", false}, {"error", s.message()}}.dump(2).c_str());
    return prt::ReportError("prts verify", s);
  };
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return fail(file.status());
  const prt::PrtsInfo& info = file->info();
  for (size_t i = 0; i < info.chunks.size(); ++i)
    if (Status s = file->CheckChunk(i); !s.ok()) return fail(s);
  prt::Result<std::vector<prt::DecodedCluster>> clusters = file->DecodeAll(threads);
  if (!clusters.ok()) return fail(clusters.status());
  prt::Result<SeamReport> seams = CheckSeams(info, clusters.value());
  if (!seams.ok()) return fail(seams.status());
  if (json)
    std::printf("%s\n", ordered_json{{"file", path},
                                     {"valid", true},
                                     {"chunks", info.chunks.size()},
                                     {"clusters", info.clusters.size()},
                                     {"vertices", info.meta.vertex_count},
                                     {"triangles", info.meta.triangle_count},
                                     {"seam_positions", seams->shared_positions}}
                            .dump(2)
                            .c_str());
  else
    std::printf("%s: valid (%zu chunks, CRCs match; %zu clusters decode; %zu seam positions match)\n",
                path.c_str(), info.chunks.size(), info.clusters.size(), seams->shared_positions);
  return 0;
}

int Extract(const std::string& path, uint32_t cluster, const std::string& output) {
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return prt::ReportError("prts extract", file.status());
  const prt::PrtsInfo& info = file->info();
  if (cluster >= info.clusters.size())
    return prt::ReportError("prts extract",
                            prt::InvalidInput("--cluster " + std::to_string(cluster) + ": the file has " +
                                              std::to_string(info.clusters.size()) + " clusters"));
  const size_t chunk = info.cluster_chunk[cluster];
  if (Status s = file->CheckChunk(chunk); !s.ok()) return prt::ReportError("prts extract", s);
  const auto payload = file->Payload(chunk);
  if (Status s = prt::WriteFileAtomically(output, std::string(payload.begin(), payload.end())); !s.ok())
    return prt::ReportError("prts extract", s);
  return 0;
}

int Export(const std::string& path, const std::string& output, const std::string& env, unsigned threads) {
  if (const auto e = std::filesystem::path(output).extension(); e != ".glb" && e != ".ply")
    return prt::ReportError("prts export",
                            prt::InvalidInput("-o " + output + ": expected a .glb or .ply name"));
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return prt::ReportError("prts export", file.status());
  prt::Result<prt::PrtsBake> bake = prt::AssembleBake(file.value(), threads);
  if (!bake.ok()) return prt::ReportError("prts export", bake.status());
  prt::Result<prt::Environment> environment = prt::LoadEnvironment(env);
  if (!environment.ok()) return prt::ReportError("prts export", environment.status());
  const prt::ShLight light = prt::ProjectEnvironment(environment.value(), bake->transfer.lmax);
  const std::vector<uint8_t> colours = prt::VertexColours(prt::VertexRadiance(bake->transfer, light));
  const Status s = std::filesystem::path(output).extension() == ".glb"
                       ? prt::WriteBakedGlb(output, bake->scene, bake->transfer, colours)
                       : prt::WriteBakedPly(output, bake->scene, bake->transfer, colours);
  if (!s.ok()) return prt::ReportError("prts export", s);
  return 0;
}

// ---- render and compare ----------------------------------------------------------------------

struct ViewArgs {
  std::string env = "sky", light_rotate = "0", size = "960x720", camera = "auto", exposure = "auto";
  std::string view = "radiance";
  bool wireframe = false, reference = false, heatmaps = false;
  int samples = 0;  // per axis; 0: 2 for interpolated radiance, 1 where a reference is traced
  double error_scale = 0.1;
};

struct LoadedBake {
  prt::PrtsBake bake;
  std::unique_ptr<prt::RayScene> rays;
};

Result<LoadedBake> LoadBake(const std::string& path, unsigned threads) {
  PRT_ASSIGN_OR_RETURN(prt::PrtsFile file, prt::PrtsFile::Open(path));
  LoadedBake out;
  PRT_ASSIGN_OR_RETURN(out.bake, prt::AssembleBake(file, threads));
  if (out.bake.scene.triangle_count() == 0) return prt::InvalidInput(path + ": the bake has no triangles");
  PRT_ASSIGN_OR_RETURN(out.rays, prt::RayScene::Build(out.bake.scene.positions, out.bake.scene.triangles));
  return out;
}

Status ParseNumbers(const std::string& flag, const std::string& text, std::vector<double>& out,
                    size_t min_count, size_t max_count) {
  out.clear();
  size_t at = 0;
  while (at <= text.size()) {
    const size_t comma = std::min(text.find(',', at), text.size());
    const std::string part = text.substr(at, comma - at);
    char* end = nullptr;
    const double v = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(v))
      return prt::InvalidInput(flag + " " + text + ": expected numbers separated by commas");
    out.push_back(v);
    at = comma + 1;
  }
  if (out.size() < min_count || out.size() > max_count)
    return prt::InvalidInput(flag + " " + text + ": expected " + std::to_string(min_count) +
                             (max_count > min_count ? " to " + std::to_string(max_count) : std::string()) +
                             " numbers");
  return Status::Ok();
}

// Render options and light shared by render and compare.
struct View {
  prt::RenderOptions render;
  prt::ViewLight light;
  std::optional<float> exposure;
};

Result<View> MakeView(const ViewArgs& a, const prt::Scene& scene, int lmax) {
  View v;
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(a.size.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 16384 || h > 16384)
    return prt::InvalidInput("--size " + a.size + ": expected WxH, each 1 to 16384");
  v.render.width = w;
  v.render.height = h;
  v.render.wireframe = a.wireframe;
  std::vector<double> n;
  PRT_RETURN_IF_ERROR(ParseNumbers("--light-rotate", a.light_rotate, n, 1, 2));
  const double yaw = n[0], pitch = n.size() > 1 ? n[1] : 0.0;
  if (a.camera != "auto") {
    PRT_RETURN_IF_ERROR(ParseNumbers("--camera", a.camera, n, 9, 10));
    prt::Camera c;
    for (int i = 0; i < 3; ++i)
      c.eye[i] = float(n[i]), c.target[i] = float(n[3 + i]), c.up[i] = float(n[6 + i]);
    if (n.size() == 10) c.fov_degrees = float(n[9]);
    if (!(c.fov_degrees > 1 && c.fov_degrees < 179))
      return prt::InvalidInput("--camera: field of view must be in (1, 179) degrees");
    v.render.camera = c;
  } else {
    v.render.camera = prt::AutoCamera(scene, 40, float(w) / float(h));
  }
  if (a.exposure != "auto") {
    PRT_RETURN_IF_ERROR(ParseNumbers("--exposure", a.exposure, n, 1, 1));
    if (!(n[0] > 0)) return prt::InvalidInput("--exposure must be positive");
    v.exposure = float(n[0]);
  }
  PRT_ASSIGN_OR_RETURN(prt::Environment env, prt::LoadEnvironment(a.env));
  v.light = prt::MakeViewLight(std::move(env), lmax, yaw, pitch);
  return v;
}

prt::Canvas Tonemapped(const prt::Image& image, float exposure) {
  prt::Canvas c(image.width, image.height);
  c.rgb = prt::ToneMap(image, exposure);
  return c;
}

bool IsExr(const std::string& path) { return std::filesystem::path(path).extension() == ".exr"; }

Status WriteCanvas(const std::string& path, const prt::Canvas& c) {
  return prt::WritePng(path, c.width, c.height, c.rgb);
}

// A scalar per pixel as a grey linear EXR.
Status WriteScalarExr(const std::string& path, int w, int h, const std::vector<float>& values) {
  std::vector<float> rgb(values.size() * 3);
  for (size_t i = 0; i < values.size(); ++i) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = values[i];
  return prt::WriteExr(path, w, h, rgb);
}

ordered_json ErrorJson(const prt::ErrorSummary& e) {
  return {{"rmse", e.rmse}, {"max", e.max}, {"pixels", e.pixels}};
}

int Render(const std::string& path, const std::string& output, const ViewArgs& a, bool json, bool quiet,
           unsigned threads) {
  const char* prog = "prts render";
  if (a.view != "radiance" && a.view != "error" && a.view != "density")
    return prt::ReportError(prog,
                            prt::InvalidInput("--view " + a.view + ": expected radiance, error or density"));
  Result<LoadedBake> loaded = LoadBake(path, threads);
  if (!loaded.ok()) return prt::ReportError(prog, loaded.status());
  const prt::PrtsBake& bake = loaded->bake;
  Result<View> view = MakeView(a, bake.scene, bake.transfer.lmax);
  if (!view.ok()) return prt::ReportError(prog, view.status());
  const bool traces = a.reference || a.view == "error";
  view->render.samples_per_axis = a.samples > 0 ? a.samples : (traces ? 1 : 2);
  const prt::ProgressFn progress = prt::MakeProgressBar(!quiet);
  const prt::RayScene& rays = *loaded->rays;
  Status written;
  ordered_json report = {{"file", path}, {"output", output}, {"view", a.view}};
  if (a.view == "density") {
    const std::vector<float> density = prt::VertexDensity(bake.scene);
    const prt::Image image = prt::RenderSurface(
        bake.scene, rays, prt::InterpolatingShader(bake.scene, density), nullptr, view->render);
    std::vector<float> grey(image.hit.size());
    for (size_t i = 0; i < grey.size(); ++i) grey[i] = image.rgb[3 * i];
    written = IsExr(output) ? WriteScalarExr(output, image.width, image.height, grey)
                            : WriteCanvas(output, prt::DensityMap(image));
  } else if (a.view == "error") {
    const prt::Image shown =
        prt::RenderInterpolated(bake.scene, bake.transfer, rays, view->light, view->render);
    const prt::Image reference =
        prt::RenderReference(bake.scene, bake.info.meta, rays, view->light, view->render, progress);
    prt::FinishProgress();
    const prt::ErrorSummary error = prt::CompareToReference(shown, reference);
    report["error"] = ErrorJson(error);
    report["error_scale"] = a.error_scale;
    written = IsExr(output) ? WriteScalarExr(output, reference.width, reference.height, error.per_pixel)
                            : WriteCanvas(output, prt::ErrorHeatmap(error, reference, a.error_scale));
    if (!json)
      std::printf(
          "%s: error against the reference over %zu pixels: RMSE %s, max %s (of the reference's peak)\n",
          path.c_str(), error.pixels, prt::Percent(error.rmse).c_str(), prt::Percent(error.max).c_str());
  } else {
    const prt::Image image =
        a.reference
            ? prt::RenderReference(bake.scene, bake.info.meta, rays, view->light, view->render, progress)
            : prt::RenderInterpolated(bake.scene, bake.transfer, rays, view->light, view->render);
    prt::FinishProgress();
    const float exposure = view->exposure ? *view->exposure : prt::AutoExposure(image);
    report["exposure"] = exposure;
    written = IsExr(output) ? prt::WriteExr(output, image.width, image.height, image.rgb)
                            : WriteCanvas(output, Tonemapped(image, exposure));
  }
  if (!written.ok()) return prt::ReportError(prog, written);
  if (json) std::printf("%s\n", report.dump(2).c_str());
  return 0;
}

int Compare(const std::string& path_a, const std::string& path_b, const std::string& output,
            const ViewArgs& a, bool json, bool quiet, unsigned threads) {
  const char* prog = "prts compare";
  Result<LoadedBake> bake_a = LoadBake(path_a, threads);
  if (!bake_a.ok()) return prt::ReportError(prog, bake_a.status());
  Result<LoadedBake> bake_b = LoadBake(path_b, threads);
  if (!bake_b.ok()) return prt::ReportError(prog, bake_b.status());
  // One camera, light and reference for all three panels: A's geometry, direction set and offset.
  Result<View> view =
      MakeView(a, bake_a->bake.scene, std::max(bake_a->bake.transfer.lmax, bake_b->bake.transfer.lmax));
  if (!view.ok()) return prt::ReportError(prog, view.status());
  view->render.samples_per_axis = a.samples > 0 ? a.samples : 1;
  const prt::ProgressFn progress = prt::MakeProgressBar(!quiet);
  const prt::Image reference = prt::RenderReference(bake_a->bake.scene, bake_a->bake.info.meta, *bake_a->rays,
                                                    view->light, view->render, progress);
  prt::FinishProgress();
  const float exposure = view->exposure ? *view->exposure : prt::AutoExposure(reference);
  std::vector<prt::Canvas> panels, heatmaps;
  ordered_json report;
  for (const auto& [name, loaded, path] :
       {std::tuple{"A", &bake_a.value(), path_a}, std::tuple{"B", &bake_b.value(), path_b}}) {
    const prt::Image shown = prt::RenderInterpolated(loaded->bake.scene, loaded->bake.transfer, *loaded->rays,
                                                     view->light, view->render);
    const prt::ErrorSummary error = prt::CompareToReference(shown, reference);
    std::string label = std::string(name) + ": " + EstimatorName(loaded->bake.info.meta.estimator);
    for (char& c : label) c = char(std::toupper(static_cast<unsigned char>(c)));
    panels.push_back(
        prt::WithCaption(Tonemapped(shown, exposure),
                         {label + ", " + std::to_string(loaded->bake.scene.triangle_count()) + " TRIANGLES",
                          "RMSE " + prt::Percent(error.rmse) + "  MAX " + prt::Percent(error.max)}));
    if (a.heatmaps)
      heatmaps.push_back(prt::WithCaption(prt::ErrorHeatmap(error, reference, a.error_scale),
                                          {std::string(name) + ": ERROR", "OF THE REFERENCE PEAK"}));
    report[name == std::string("A") ? "a" : "b"] = {{"file", path},
                                                    {"triangles", loaded->bake.scene.triangle_count()},
                                                    {"vertices", loaded->bake.scene.vertex_count()},
                                                    {"error", ErrorJson(error)}};
  }
  panels.push_back(
      prt::WithCaption(Tonemapped(reference, exposure),
                       {"REFERENCE", std::to_string(bake_a->bake.info.meta.rays) + " RAYS PER PIXEL"}));
  report["reference"] = {{"rays_per_pixel", bake_a->bake.info.meta.rays}, {"exposure", exposure}};
  const prt::Canvas figure = heatmaps.empty()
                                 ? prt::SideBySide(panels)
                                 : prt::Stacked({prt::SideBySide(panels), prt::SideBySide(heatmaps)});
  if (Status s = WriteCanvas(output, figure); !s.ok()) return prt::ReportError(prog, s);
  if (json)
    std::printf("%s\n", report.dump(2).c_str());
  else
    std::printf("A %s: RMSE %s; B %s: RMSE %s (against the reference, of its peak)\n", path_a.c_str(),
                prt::Percent(report["a"]["error"]["rmse"].get<double>()).c_str(), path_b.c_str(),
                prt::Percent(report["b"]["error"]["rmse"].get<double>()).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"prts: inspect, verify and convert .prts baked-transfer files"};
  app.require_subcommand(1);
  std::string path, output, env = "sky";
  bool json = false;
  uint32_t cluster = 0;
  unsigned threads = 0;

  CLI::App* info = app.add_subcommand("info", "header, metadata, chunks, clusters, sizes and error bounds");
  info->add_option("file", path, ".prts file")->required();
  info->add_flag("--json", json, "print one JSON object");

  CLI::App* verify =
      app.add_subcommand("verify", "check CRCs, decode every cluster, check seams; exit 0 if valid");
  verify->add_option("file", path, ".prts file")->required();
  verify->add_flag("--json", json, "print one JSON object");
  verify->add_option("--threads", threads, "decoding threads (0: all cores)");

  CLI::App* extract = app.add_subcommand("extract", "write one cluster's raw Draco mesh (.drc)");
  extract->add_option("file", path, ".prts file")->required();
  extract->add_option("--cluster", cluster, "cluster index")->required();
  extract->add_option("-o,--output", output, "the .drc file to write")->required();

  CLI::App* exporter = app.add_subcommand(
      "export", "write the whole bake as binary glTF (.glb) or PLY (as prtbake --export-ply)");
  exporter->add_option("file", path, ".prts file")->required();
  exporter->add_option("-o,--output", output, "the .glb or .ply file to write")->required();
  exporter->add_option("--env", env, "lighting for the vertex colours: sky | constant:V | FILE.exr")
      ->capture_default_str();
  exporter->add_option("--threads", threads, "decoding threads (0: all cores)");
  ViewArgs view;
  bool quiet = false;
  std::string path_b;
  const auto add_view_options = [&](CLI::App* cmd) {
    cmd->add_option("-o,--output", output, "the picture to write: .png (tone-mapped sRGB) or .exr (linear)")
        ->required();
    cmd->add_option("--env", view.env, "lighting: sky | constant:V | FILE.exr (2:1 lat-long, +y up)")
        ->capture_default_str();
    cmd->add_option("--light-rotate", view.light_rotate,
                    "YAW[,PITCH] in degrees: rotates the lighting, not the mesh")
        ->capture_default_str();
    cmd->add_option("--size", view.size, "WxH in pixels")->capture_default_str();
    cmd->add_option("--camera", view.camera, "auto | EYE,TARGET,UP[,FOV] (9 or 10 numbers)")
        ->capture_default_str();
    cmd->add_option("--exposure", view.exposure, "E | auto (the 95th percentile to 0.7)")
        ->capture_default_str();
    cmd->add_option("--samples", view.samples,
                    "samples per pixel axis (default 2; 1 where a reference is traced)");
    cmd->add_option("--error-scale", view.error_scale,
                    "relative error at the top of the heat map's colour bar")
        ->capture_default_str();
    cmd->add_option("--threads", threads, "threads (0: all cores)");
    cmd->add_flag("--json", json, "print a JSON report on stdout");
    cmd->add_flag("--quiet", quiet, "no progress on stderr");
  };
  CLI::App* render =
      app.add_subcommand("render", "render a bake: radiance, ground-truth reference, error or density");
  render->add_option("file", path, ".prts file")->required();
  add_view_options(render);
  render
      ->add_option("--view", view.view,
                   "radiance | error (against the reference) | density (vertices per area)")
      ->capture_default_str();
  render->add_flag("--wireframe", view.wireframe, "draw the mesh's edges");
  render->add_flag("--reference", view.reference,
                   "ray trace the exact transfer per pixel (the bake's directions)");

  CLI::App* compare = app.add_subcommand("compare", "A | B | reference side by side, with each one's error");
  compare->add_option("a", path, "first .prts file (its geometry and direction set make the reference)")
      ->required();
  compare->add_option("b", path_b, "second .prts file")->required();
  add_view_options(compare);
  compare->add_flag("--heatmaps", view.heatmaps, "add a row with A's and B's error heat maps");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            threads ? size_t(threads) : size_t(tbb::info::default_concurrency()));
  return prt::RunReportingExceptions("prts", [&] {
    if (*render) return Render(path, output, view, json, quiet, threads);
    if (*compare) return Compare(path, path_b, output, view, json, quiet, threads);
    if (*info) return Info(path, json);
    if (*verify) return Verify(path, json, threads);
    if (*extract) return Extract(path, cluster, output);
    return Export(path, output, env, threads);
  });
}
