#include "pipeline/describe.h"

#include "pipeline/core/json_text.h"

namespace prt {
namespace {

FileEstimator EstimatorCode(const std::optional<RefineOptions>& refine) {
  if (!refine) return FileEstimator::kNone;
  return refine->uniform ? FileEstimator::kUniform : FileEstimator(uint32_t(refine->estimator));
}

}  // namespace

void DescribeTransfer(const TransferContext& ctx, Metadata& meta) {
  meta.transfer_mode = FileTransferMode(uint32_t(ctx.options.mode));
  meta.rays = uint32_t(ctx.options.rays);
  meta.seed = ctx.options.seed;
  meta.ray_offset = ctx.ray_offset;
}

TransferOptions TransferOptionsOf(const Metadata& meta) {
  TransferOptions t;
  t.lmax = int(meta.lmax);
  t.rays = int(meta.rays);
  t.mode = TransferMode(uint32_t(meta.transfer_mode));
  t.seed = meta.seed;
  return t;
}

Metadata DescribeMetadata(const BakeOptions& options, const BakeResult& result) {
  Metadata meta;
  DescribeTransfer(result.context, meta);
  meta.estimator = EstimatorCode(options.refine);
  meta.budget = options.refine ? options.refine->budget : 0;
  meta.tolerance = options.refine ? float(options.refine->tolerance) : 0.0f;
  const Priority priority = options.refine ? options.refine->priority : RefineOptions{}.priority;
  nlohmann::ordered_json provenance = {{"tool", "prtbake"},
                                       {"version", PRTBAKE_VERSION},
                                       {"input", options.source.input},
                                       {"env", options.source.env},
                                       {"priority", PriorityName(priority)}};
  if (!options.source.env_centre.empty()) provenance["env_centre"] = options.source.env_centre;
  if (const std::optional<BakeSource::Ground>& g = options.source.ground)
    provenance["ground"] = {{"kind", g->occluder ? "occluder" : "mesh"},
                            {"scale", g->scale},
                            {"cells", g->cells},
                            {"albedo", g->albedo}};
  if (const std::optional<Camera>& c = result.scene.camera)
    provenance["camera"] = {
        {"eye", c->eye}, {"target", c->target}, {"up", c->up}, {"fov_degrees", c->fov_degrees}};
  meta.provenance = DumpJson(provenance);
  return meta;
}

std::optional<BakedLight> DescribeLight(const BakeOptions& options, const BakeResult& result) {
  if (!options.has_light()) return std::nullopt;
  BakedLight light;
  // FORMAT.md: UTF-8, at most 4096 bytes. An escaped name that long (only a path near PATH_MAX
  // of bytes that are not UTF-8 gets there) keeps its start; the provenance keeps it whole.
  light.source = EscapeInvalidUtf8(options.source.env);
  if (light.source.size() > kMaxLightSourceBytes) {
    size_t cut = kMaxLightSourceBytes - 3;
    while (cut > 0 && (uint8_t(light.source[cut]) & 0xc0) == 0x80) --cut;
    light.source.resize(cut);
    light.source += "\u2026";
  }
  light.centre = options.source.env_centre == "+x"   ? LightCentre::kPlusX
                 : options.source.env_centre == "-z" ? LightCentre::kMinusZ
                                                     : LightCentre::kNone;
  light.lmax = uint32_t(result.light.lmax);
  light.coeffs = result.light.coeffs;
  return light;
}

nlohmann::ordered_json DescribeBake(const BakeOptions& options, const BakeResult& result) {
  nlohmann::ordered_json j;
  j["input"] = options.source.input;
  j["vertices"] = result.scene.vertex_count();
  j["triangles"] = result.scene.triangle_count();
  j["lmax"] = options.transfer.lmax;
  j["coefficients"] = result.transfer.coeff_count();
  j["channels"] = result.transfer.channels;
  j["transfer"] = TransferModeName(options.transfer.mode);
  j["rays_per_vertex"] = options.transfer.rays;
  j["rays_cast"] = result.rays_cast;
  j["seed"] = options.transfer.seed;
  j["env"] = options.source.env;
  if (!options.source.warnings.empty()) j["warnings"] = options.source.warnings;
  if (!options.source.env_centre.empty()) j["env_centre"] = options.source.env_centre;
  j["degenerate_dropped"] = options.source.degenerate_dropped;
  j["initial"] = {{"vertices", result.initial_vertices}, {"triangles", result.initial_triangles}};
  if (const std::optional<RefineOptions>& r = options.refine) {
    j["estimator"] = EstimatorName(EstimatorCode(r));
    j["budget"] = r->budget;
    j["tolerance"] = r->tolerance;
    j["min_edge"] = result.refine.min_edge;
    j["max_depth"] = r->max_depth;
    j["priority"] = PriorityName(r->priority);
    j["rounds"] = result.refine.rounds;
    j["splits"] = result.refine.splits;
    j["refused_splits"] = result.refine.refused_splits;
    j["midpoint_samples"] = result.refine.midpoint_samples;
    j["budget_overshoot"] = result.refine.overshoot;
  }
  j["vertex_values"] = VertexValuesName(options.vertex_values);
  if (options.vertex_values == VertexValues::kLeastSquares) {
    const LeastSquaresStats& l = result.least_squares;
    j["least_squares"] = {{"density", options.least_squares.density},
                          {"smoothness", options.least_squares.smoothness},
                          {"ray_share", options.least_squares.ray_share},
                          {"samples", l.samples},
                          {"reused_samples", l.reused_samples},
                          {"interpolated_samples", l.interpolated_samples},
                          {"rays_cast", l.rays_cast},
                          {"iterations", l.iterations},
                          {"residual", l.residual}};
  }
  if (options.glossy && result.glossy) {
    const GlossyTable& t = result.glossy->table;
    const Brdf& b = options.glossy->brdf;
    const bool material = options.glossy->from_material;
    j["glossy"] = {
        {"brdf", BrdfName(t.brdf)},
        {"specular_from", material ? "material" : "brdf"},
        {"parameter", material
                          ? nlohmann::ordered_json(nullptr)
                          : nlohmann::ordered_json(b.model == BrdfModel::kPhong ? b.exponent : b.roughness)},
        {"f0", material ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(options.glossy->f0)},
        {"matrix_rays", result.matrix_rays},
        {"refined_on", options.refine ? (options.glossy->refine_on_specular ? "exit" : "diffuse")
                                      : nlohmann::ordered_json(nullptr)},
        {"cpca_clusters", t.clusters},
        {"cpca_basis", t.basis},
        {"cpca_target_error", options.glossy->cpca_error},
        {"cpca_error", result.cpca_error}};
    // Light bounced onto glossy receivers (matrix.h): per-channel matrices, gathered on rays of their own.
    if (options.bounces) j["glossy"]["bounced_light_rays"] = result.bounced_light_rays;
  }
  if (result.lightmap) {
    const TexelStats& x = result.texels;
    j["texels"] = {{"size", result.lightmap->size},
                   {"coordinates", x.from_input ? "input" : "atlas"},
                   {"charts", x.charts},
                   {"utilisation", x.utilisation},
                   {"stretch_mean", x.stretch_mean},
                   {"stretch_max", x.stretch_max},
                   {"samples", x.samples},
                   {"traced", x.traced},
                   {"tolerance", options.texels->sampling.tolerance},
                   {"budget", options.texels->sampling.budget},
                   {"inside", x.inside},
                   {"rays_cast", x.rays},
                   {"seam_difference", x.seams.relative_rms},
                   {"seam_points", x.seams.points},
                   {"tiles", result.written.tiles},
                   {"tile_bytes", result.written.tile_bytes}};
    if (!result.warnings.empty()) j["texels"]["warnings"] = result.warnings;
  }
  j["bounces"] = options.bounces;
  if (options.bounces)
    j["bounce"] = {{"rays_cast", result.bounce.rays},
                   {"mean_t0_added", result.bounce.mean_added},
                   {"refined_on", options.refine_on_total ? "total" : "direct"}};
  if (options.measure_samples) {
    const ErrorStats& e = result.error;
    j["error"] = {{"samples", e.samples},           {"transfer_rms", e.transfer_rms},
                  {"transfer_max", e.transfer_max}, {"radiance_rms", e.radiance_rms},
                  {"radiance_max", e.radiance_max}, {"ray_noise_rms", e.noise_rms},
                  {"rays_cast", e.rays_cast}};
    if (result.lightmap) j["error"]["inside_skipped"] = e.inside;
    if (options.measure_rays) {
      j["error"]["truth_rays"] = options.measure_rays;
      j["error"]["error_rms"] = e.error_rms;
    }
    if (options.glossy) {
      const GlossyErrorStats& g = result.glossy_error;
      j["error"]["exit_rms"] = g.exit_rms;
      j["error"]["exit_max"] = g.exit_max;
      j["error"]["exit_views"] = kMeasureViews;
      j["error"]["exit_rays_cast"] = g.rays_cast;
    }
  }
  return j;
}

nlohmann::ordered_json DescribeRun(const BakeOptions& options, const BakeResult& result, int threads,
                                   const std::map<std::string, double>& caller_seconds) {
  nlohmann::ordered_json j = DescribeBake(options, result);
  const double tracing = result.TracingSeconds();
  j["mrays_per_second"] = tracing > 0 ? double(result.rays_cast) / tracing / 1e6 : 0.0;
  j["threads"] = threads;
  const CompressStats& w = result.written;
  j["output"] = {{"path", options.source.output},      {"bytes", w.file_bytes},
                 {"geometry_bytes", w.geometry_bytes}, {"clusters", w.clusters},
                 {"vertices_written", w.vertices},     {"position_error_bound", w.position_error_bound},
                 {"sh_error_bound", w.sh_error_bound}};
  std::map<std::string, double> seconds = result.seconds;
  seconds["bake"] = result.wall_seconds;
  seconds.insert(caller_seconds.begin(), caller_seconds.end());
  j["seconds"] = seconds;
  if (options.bounces) j["bounce"]["seconds"] = result.bounce.seconds;
  return j;
}

namespace {

// A texel bake's lightmap as the file stores it; none without one.
std::optional<TexelFileData> TexelsOf(const BakeResult& result) {
  if (!result.lightmap) return std::nullopt;
  const Lightmap& map = *result.lightmap;
  return TexelFileData{.size = map.size,
                       .map = map.coeffs,
                       .state = map.state,
                       .charts = result.texels.charts,
                       .utilisation = float(result.texels.utilisation),
                       .stretch = float(result.texels.stretch_mean)};
}

}  // namespace

Result<CompressStats> WriteBake(const BakeOptions& options, const BakeResult& result,
                                const CompressOptions& compress, std::FILE* out, const ProgressFn& progress,
                                Distribution* distribution) {
  const std::optional<BakedLight> light = DescribeLight(options, result);
  const std::optional<TexelFileData> texels = TexelsOf(result);
  return WritePrts(result.scene, result.transfer, DescribeMetadata(options, result), compress,
                   DumpJson(DescribeBake(options, result)), out, progress, light ? &*light : nullptr,
                   distribution, options.glossy && result.glossy ? &*result.glossy : nullptr,
                   texels ? &*texels : nullptr);
}

Result<std::vector<uint8_t>> WriteBakeToMemory(const BakeOptions& options, const BakeResult& result,
                                               const CompressOptions& compress) {
  const std::optional<BakedLight> light = DescribeLight(options, result);
  const std::optional<TexelFileData> texels = TexelsOf(result);
  return WritePrtsToMemory(result.scene, result.transfer, DescribeMetadata(options, result), compress,
                           DumpJson(DescribeBake(options, result)), light ? &*light : nullptr,
                           options.glossy && result.glossy ? &*result.glossy : nullptr,
                           texels ? &*texels : nullptr);
}

}  // namespace prt
