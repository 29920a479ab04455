#include "tools/view/views.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "io/mesh_io.h"
#include "pipeline/compress/compress.h"
#include "pipeline/describe.h"
#include "pipeline/light.h"
#include "pipeline/transfer/bounce.h"

namespace prt {

ViewLight MakeViewLight(Environment env, int lmax, double yaw_degrees, double pitch_degrees) {
  ViewLight out;
  out.rotation = RotationYawPitch(yaw_degrees, pitch_degrees);
  out.light = RotateLight(ProjectEnvironment(env, lmax), out.rotation);
  out.env = std::move(env);
  return out;
}

ViewLight MakeViewLight(Environment background, ShLight light, double yaw_degrees, double pitch_degrees) {
  ViewLight out;
  out.rotation = RotationYawPitch(yaw_degrees, pitch_degrees);
  out.light = RotateLight(light, out.rotation);
  out.env = std::move(background);
  return out;
}

Result<SurfaceColour> SurfaceColour::Make(const Scene& scene) {
  SurfaceColour out;
  out.scene_ = &scene;
  std::vector<std::optional<Texture>> decoded(scene.images.size());
  for (size_t i = 0; i < scene.images.size(); ++i) {
    PRT_ASSIGN_OR_RETURN(Texture t, DecodeTexture(scene.images[i].bytes, "image " + std::to_string(i) + " (" +
                                                                             scene.images[i].name + ")"));
    decoded[i] = std::move(t);
  }
  for (const SurfaceMaterial& m : scene.materials) {
    if (m.image < 0) {
      out.textures_.emplace_back();
      continue;
    }
    Texture t = *decoded[size_t(m.image)];
    t.wrap_s = Wrap(m.wrap_s), t.wrap_t = Wrap(m.wrap_t);
    out.textures_.push_back(std::move(t));
  }
  return out;
}

std::array<float, 3> SurfaceColour::At(const Hit& hit) const {
  const Scene& s = *scene_;
  if (!s.textured()) return {1, 1, 1};
  const uint32_t* tri = &s.triangles[3 * size_t(hit.triangle)];
  const uint32_t m = s.material[tri[0]];
  const SurfaceMaterial& material = s.materials[m];
  std::array<float, 3> c = material.base_colour;
  if (!textures_[m]) return c;
  const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
  double u = 0, v = 0;
  for (int k = 0; k < 3; ++k) u += b[k] * s.uv[2 * size_t(tri[k])], v += b[k] * s.uv[2 * size_t(tri[k]) + 1];
  const std::array<float, 3> texel = SampleTexture(*textures_[m], u, v);
  for (int a = 0; a < 3; ++a) c[a] *= texel[a];
  return c;
}

Image RenderInterpolated(const Scene& scene, const Transfer& transfer, const RayScene& rays,
                         const ViewLight& light, const RenderOptions& options, const Lightmap* lightmap) {
  RenderOptions o = options;
  o.background_rotation = light.rotation;
  const std::vector<float> radiance = lightmap ? std::vector<float>{} : VertexRadiance(transfer, light.light);
  const SurfaceShader lit =
      lightmap ? LightmapShader(scene, *lightmap, light.light) : InterpolatingShader(scene, radiance);
  if (!scene.textured()) return RenderSurface(scene, rays, lit, &light.env, o);
  Result<SurfaceColour> colour = SurfaceColour::Make(scene);
  const SurfaceShader shade = [&](const Hit& hit, const std::array<float, 3>& point) {
    std::array<float, 3> rgb = lit(hit, point);
    if (colour.ok())
      for (int a = 0; a < 3; ++a) rgb[a] *= colour->At(hit)[a];
    return rgb;
  };
  return RenderSurface(scene, rays, shade, &light.env, o);
}

std::optional<GroundPlane> OccludingGround(const PrtsInfo& info) {
  const nlohmann::json p = nlohmann::json::parse(info.meta.provenance, nullptr, false);
  if (!p.is_object() || !p.contains("ground") || !p["ground"].is_object()) return std::nullopt;
  const nlohmann::json& g = p["ground"];
  if (g.value("kind", "") != "occluder") return std::nullopt;
  GroundPlane ground;
  ground.occluder = true;
  if (g.contains("scale") && g["scale"].is_number())
    ground.scale = std::clamp(g["scale"].get<float>(), 0.01f, 100.0f);
  if (g.contains("cells") && g["cells"].is_number_integer())
    ground.cells = std::clamp(g["cells"].get<int>(), 1, 1000);
  if (g.contains("albedo") && g["albedo"].is_array() && g["albedo"].size() == 3)
    for (int c = 0; c < 3; ++c)
      if (g["albedo"][c].is_number()) ground.albedo[c] = std::clamp(g["albedo"][c].get<float>(), 0.0f, 1.0f);
  return ground;
}

void InterpolatedSurface(const Scene& scene, const Hit& hit, float normal[3], float albedo[3]) {
  const uint32_t* tri = &scene.triangles[3 * size_t(hit.triangle)];
  const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
  for (int a = 0; a < 3; ++a) normal[a] = albedo[a] = 0;
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) {
      normal[a] += b[k] * scene.normals[3 * size_t(tri[k]) + size_t(a)];
      albedo[a] += b[k] * scene.albedo[3 * size_t(tri[k]) + size_t(a)];
    }
  const float len = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  for (int a = 0; a < 3; ++a) normal[a] /= std::max(len, 1e-20f);
}

std::unique_ptr<FileTracing> TracingOf(const Scene& scene, const PrtsInfo& info, const RayScene& rays) {
  auto out = std::make_unique<FileTracing>();
  const Metadata& meta = info.meta;
  // A bake over an occluding ground (prtbake --ground-occluder) wrote the asset alone and recorded
  // the ground: it is put back for the transfer's rays, not the camera's.
  out->traced = scene;
  out->rays = &rays;
  if (const std::optional<GroundPlane> ground = OccludingGround(info)) {
    AddGroundPlane(out->traced, *ground);
    Result<std::unique_ptr<RayScene>> built = RayScene::Build(out->traced.positions, out->traced.triangles);
    if (built.ok()) out->own_rays = std::move(built).value(), out->rays = out->own_rays.get();
  }
  out->ctx = MakeTransferContext(TransferOptionsOf(meta), out->rays, meta.ray_offset, int(meta.channels),
                                 !scene.textured());
  return out;
}

ReferenceBounces TraceReferenceBounces(const FileTracing& tracing, int bounces, bool total,
                                       const ProgressFn& progress) {
  ReferenceBounces out;
  const StageCall call{.progress = progress};
  Transfer& traced = total ? out.total : out.through;
  ComputeTransfer(tracing.ctx, tracing.traced, 0, traced, call);
  if (Result<BounceStats> s =
          AddBounces(tracing.ctx, *tracing.rays, tracing.traced, total ? bounces : bounces - 1, traced, call,
                     total ? &out.through : nullptr);
      !s.ok())
    std::abort();  // unreachable: the transfer was just traced without bounces
  return out;
}

Image RenderReference(const Scene& scene, const PrtsInfo& info, const RayScene& rays, const ViewLight& light,
                      const RenderOptions& options, const ProgressFn& progress) {
  const std::unique_ptr<FileTracing> tracing = TracingOf(scene, info, rays);
  Scene& traced = tracing->traced;
  const RayScene& transfer_rays = *tracing->rays;
  const TransferContext& ctx = tracing->ctx;
  const TransferOptions& t = ctx.options;
  const Result<SurfaceColour> colour = SurfaceColour::Make(scene);
  // With N bounces a point's transfer is its direct transfer plus one gather from T^(N-1), the
  // total through N - 1 bounces (the passes are linear), which is traced here on the file's own
  // vertices (and the ground's) so the reference does not lean on the transfer it is checking.
  ReferenceBounces bounces;
  if (info.bounces > 0) bounces = TraceReferenceBounces(*tracing, int(info.bounces), false, progress);
  const GatherSource source{&traced, &transfer_rays, &bounces.through};
  const GatherSource* gather = info.bounces > 0 ? &source : nullptr;
  const SurfaceShader shade = [&](const Hit& hit, const std::array<float, 3>& point) {
    // Per-thread scratch, sized for this context on first use by each thread.
    thread_local std::vector<float> weights, transfer;
    weights.resize(ctx.directions.size());
    transfer.resize(size_t(ctx.channels) * size_t(ShCoeffCount(t.lmax)));
    float normal[3], albedo[3];
    InterpolatedSurface(scene, hit, normal, albedo);
    PointTransfer(ctx, point.data(), normal, albedo, transfer.data(), weights, {}, gather);
    std::array<float, 3> rgb = ExitRadiance(light.light, transfer.data(), ctx.channels);
    const std::array<float, 3> surface = colour.ok() ? colour->At(hit) : std::array<float, 3>{1, 1, 1};
    for (int a = 0; a < 3; ++a) rgb[a] = std::max(0.0f, rgb[a]) * surface[a];
    return rgb;
  };
  RenderOptions o = options;
  o.background_rotation = light.rotation;
  return RenderSurface(scene, rays, shade, &light.env, o, progress);
}

ErrorSummary CompareToReference(const Image& shown, const Image& reference) {
  ErrorSummary out;
  const size_t n = reference.hit.size();
  out.per_pixel.assign(n, 0.0f);
  double peak = 0;
  const auto norm = [](const float* p) {
    return std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]);
  };
  for (size_t i = 0; i < n; ++i)
    if (reference.hit[i]) peak = std::max(peak, norm(&reference.rgb[3 * i]));
  if (peak <= 0) return out;
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!reference.hit[i] || !shown.hit[i]) continue;
    const float d[3] = {shown.rgb[3 * i] - reference.rgb[3 * i],
                        shown.rgb[3 * i + 1] - reference.rgb[3 * i + 1],
                        shown.rgb[3 * i + 2] - reference.rgb[3 * i + 2]};
    const double e = norm(d) / peak;
    out.per_pixel[i] = float(e);
    sum += e * e;
    out.max = std::max(out.max, e);
    ++out.pixels;
  }
  out.rmse = out.pixels ? std::sqrt(sum / double(out.pixels)) : 0.0;
  return out;
}

Canvas ErrorHeatmap(const ErrorSummary& error, const Image& reference, double scale) {
  Canvas canvas(reference.width, reference.height, 60);
  for (size_t i = 0; i < reference.hit.size(); ++i) {
    if (!reference.hit[i]) continue;
    const auto c = ColourMap(float(error.per_pixel[i] / scale));
    std::copy(c.begin(), c.end(), &canvas.rgb[3 * i]);
  }
  return WithColourBar(canvas, Percent(scale), "0");
}

std::vector<float> VertexDensity(const Scene& scene) {
  std::vector<double> area(scene.vertex_count(), 0.0);
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    const double a = TriangleArea(scene, t);
    for (int k = 0; k < 3; ++k) area[scene.triangles[3 * t + k]] += a;
  }
  std::vector<float> out(3 * scene.vertex_count(), 0.0f);
  for (size_t v = 0; v < area.size(); ++v)
    if (area[v] > 0) out[3 * v] = out[3 * v + 1] = out[3 * v + 2] = float(3.0 / area[v]);
  return out;
}

Canvas DensityMap(const Image& image) {
  float lo = INFINITY, hi = 0;
  for (size_t i = 0; i < image.hit.size(); ++i)
    if (image.hit[i] && image.rgb[3 * i] > 0) {
      lo = std::min(lo, image.rgb[3 * i]);
      hi = std::max(hi, image.rgb[3 * i]);
    }
  Canvas canvas(image.width, image.height, 60);
  if (!(hi > 0)) return WithColourBar(canvas, "-", "-");
  const double span = std::max(1e-6, std::log(double(hi) / lo));
  for (size_t i = 0; i < image.hit.size(); ++i) {
    if (!image.hit[i]) continue;
    const double v = image.rgb[3 * i] > 0 ? std::log(double(image.rgb[3 * i]) / lo) / span : 0.0;
    const auto c = ColourMap(float(v));
    std::copy(c.begin(), c.end(), &canvas.rgb[3 * i]);
  }
  char top[32], bottom[32];
  std::snprintf(top, sizeof top, "%.1e", double(hi));
  std::snprintf(bottom, sizeof bottom, "%.1e", double(lo));
  return WithColourBar(canvas, top, bottom);
}

}  // namespace prt
