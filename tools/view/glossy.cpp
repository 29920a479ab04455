#include "tools/view/glossy.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>

#include "pipeline/transfer/bounce.h"
#include "pipeline/transfer/matrix.h"
#include "prts/sh.h"

namespace prt {
namespace {

// The camera both renders and shaders use: the one asked for, or the automatic one.
RenderOptions WithCamera(const Scene& scene, RenderOptions options, const ViewLight& light) {
  if (!options.camera) options.camera = AutoCamera(scene, 40, float(options.width) / float(options.height));
  options.background_rotation = light.rotation;
  return options;
}

// The specular exit radiance of three channels of transferred radiance `t` (channel-major) at a
// point with normal n seen from `eye`.
std::array<float, 3> Specular(const GlossySurface& surface, const GgxTable* ggx, int lmax, const float* t,
                              const float normal[3], const std::array<float, 3>& point,
                              const std::array<float, 3>& eye) {
  float view[3] = {eye[0] - point[0], eye[1] - point[1], eye[2] - point[2]};
  const float length = std::sqrt(view[0] * view[0] + view[1] * view[1] + view[2] * view[2]);
  for (float& c : view) c /= std::max(length, 1e-20f);
  float scale[ShCoeffCount(kMaxLmax)], bias[ShCoeffCount(kMaxLmax)];
  BrdfKernel(surface.brdf, ggx, lmax, normal, view, scale, bias);
  const int k = ShCoeffCount(lmax);
  std::array<float, 3> out{};
  for (int c = 0; c < 3; ++c)
    out[size_t(c)] = TransferredExit(&t[c * k], lmax, scale, bias, surface.f0[size_t(c)]);
  return out;
}

// At a hit point: its interpolated normal, and its diffuse exit radiance traced with `ctx`, its last
// reflection gathered from `gather` when given.
std::array<float, 3> TracedDiffuse(const Scene& scene, const TransferContext& ctx, const ShLight& light,
                                   const Hit& hit, const std::array<float, 3>& point, float normal[3],
                                   const GatherSource* gather) {
  thread_local std::vector<float> weights, diffuse;  // per-thread scratch
  weights.resize(ctx.directions.size());
  diffuse.resize(ctx.stride());
  float albedo[3];
  InterpolatedSurface(scene, hit, normal, albedo);
  PointTransfer(ctx, point.data(), normal, albedo, diffuse.data(), weights, {}, gather);
  return ExitRadiance(light, diffuse.data(), ctx.channels);
}

// The GGX table of `lmax` when the surface needs one, built once per process and lmax: every
// picture of a run shares it.
const GgxTable* TableFor(const GlossySurface& surface, int lmax) {
  if (surface.brdf.model != BrdfModel::kGgx) return nullptr;
  static std::array<std::once_flag, kMaxLmax + 1> built;
  static std::array<std::unique_ptr<GgxTable>, kMaxLmax + 1> tables;
  std::call_once(built[size_t(lmax)], [&] { tables[size_t(lmax)] = std::make_unique<GgxTable>(lmax); });
  return tables[size_t(lmax)].get();
}

// The diffuse radiance `rgb` at a hit times the surface's colour where the bake kept its textures
// (the specular is not coloured by them: F0 holds its colour).
void ColourDiffuse(const Result<SurfaceColour>& colour, const Hit& hit, std::array<float, 3>& rgb) {
  if (!colour.ok()) return;
  const std::array<float, 3> c = colour->At(hit);
  for (size_t a = 0; a < 3; ++a) rgb[a] *= c[a];
}

}  // namespace

GlossySurface FileGlossySurface(const GlossyTable& table, std::span<const float> specular) {
  GlossySurface s;
  s.brdf.model = ModelOf(table.brdf);
  s.specular = specular;
  return s;
}

GlossySurface GlossySurface::At(const Scene& scene, const Hit& hit) const {
  if (specular.empty()) return *this;
  GlossySurface out = *this;
  out.specular = {};
  const uint32_t* tri = &scene.triangles[3 * size_t(hit.triangle)];
  const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
  float s[4] = {0, 0, 0, 0};
  for (int corner = 0; corner < 3; ++corner)
    for (int i = 0; i < 4; ++i) s[i] += b[corner] * specular[4 * size_t(tri[corner]) + size_t(i)];
  std::copy_n(s, 3, out.f0.begin());
  (brdf.model == BrdfModel::kPhong ? out.brdf.exponent : out.brdf.roughness) = s[3];
  return out;
}

Image RenderGlossyInterpolated(const Scene& scene, const Transfer& transfer,
                               const std::vector<float>& matrices, const MatrixForm& form,
                               const RayScene& rays, const ViewLight& light, const GlossySurface& surface,
                               const RenderOptions& options) {
  const int lmax = transfer.lmax, k = ShCoeffCount(lmax);
  const size_t stride = form.floats(), vertices = scene.vertex_count();
  const GgxTable* ggx = TableFor(surface, lmax);
  // The per-light work: each vertex's transferred radiance and diffuse exit radiance.
  std::vector<float> transferred(vertices * 3 * size_t(k));
  const std::vector<float> diffuse = VertexRadiance(transfer, light.light);
  for (size_t v = 0; v < vertices; ++v)
    for (int c = 0; c < 3; ++c)
      ApplyMatrix(form, &matrices[v * stride], c, &light.light.coeffs[size_t(c * k)],
                  &transferred[(v * 3 + size_t(c)) * size_t(k)]);
  const RenderOptions o = WithCamera(scene, options, light);
  const std::array<float, 3> eye = o.camera->eye;
  const Result<SurfaceColour> colour = SurfaceColour::Make(scene);
  const SurfaceShader shade = [&](const Hit& hit, const std::array<float, 3>& point) {
    const uint32_t* tri = &scene.triangles[3 * size_t(hit.triangle)];
    const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
    float normal[3] = {0, 0, 0}, t[3 * ShCoeffCount(kMaxLmax)] = {};
    std::array<float, 3> rgb{};
    for (int corner = 0; corner < 3; ++corner) {
      const size_t v = tri[corner];
      for (int a = 0; a < 3; ++a) {
        normal[a] += b[corner] * scene.normals[3 * v + size_t(a)];
        rgb[size_t(a)] += b[corner] * diffuse[3 * v + size_t(a)];
      }
      for (int i = 0; i < 3 * k; ++i) t[i] += b[corner] * transferred[v * 3 * size_t(k) + size_t(i)];
    }
    ColourDiffuse(colour, hit, rgb);
    const std::array<float, 3> specular = Specular(surface.At(scene, hit), ggx, lmax, t, normal, point, eye);
    for (int a = 0; a < 3; ++a) rgb[size_t(a)] = std::max(0.0f, rgb[size_t(a)] + specular[size_t(a)]);
    return rgb;
  };
  return RenderSurface(scene, rays, shade, &light.env, o);
}

Image RenderGlossyReference(const Scene& scene, const TransferContext& ctx, const RayScene& rays,
                            const ViewLight& light, const GlossySurface& surface,
                            const RenderOptions& options, const ProgressFn& progress,
                            const BouncedTruth* bounced) {
  const int lmax = ctx.options.lmax, k = ShCoeffCount(lmax);
  const GgxTable* ggx = TableFor(surface, lmax);
  const RenderOptions o = WithCamera(scene, options, light);
  const std::array<float, 3> eye = o.camera->eye;
  const MatrixForm form = bounced ? BouncedForm(ctx) : MatrixForm{lmax, false, ctx.channels};
  const Result<SurfaceColour> colour = SurfaceColour::Make(scene);
  const SurfaceShader shade = [&](const Hit& hit, const std::array<float, 3>& point) {
    thread_local std::vector<float> matrix, packed;
    matrix.resize(form.floats());
    packed.resize(MatrixStride(ctx));
    float normal[3];
    std::array<float, 3> rgb =
        TracedDiffuse(scene, ctx, light.light, hit, point, normal, bounced ? &bounced->through : nullptr);
    ColourDiffuse(colour, hit, rgb);
    PointMatrix(ctx, point.data(), normal, packed.data());
    if (bounced) {
      PointBouncedLight(ctx, bounced->total, point.data(), normal, matrix.data());
      AddSymmetric(lmax, ctx.channels, packed.data(), matrix.data());
    } else {
      matrix = packed;
    }
    float t[3 * ShCoeffCount(kMaxLmax)];
    for (int c = 0; c < 3; ++c)
      ApplyMatrix(form, matrix.data(), c, &light.light.coeffs[size_t(c * k)], &t[c * k]);
    const std::array<float, 3> specular = Specular(surface.At(scene, hit), ggx, lmax, t, normal, point, eye);
    for (int a = 0; a < 3; ++a) rgb[size_t(a)] = std::max(0.0f, rgb[size_t(a)] + specular[size_t(a)]);
    return rgb;
  };
  return RenderSurface(scene, rays, shade, &light.env, o, progress);
}

Image RenderGlossyTruth(const Scene& scene, const TransferContext& ctx, const RayScene& rays,
                        const ViewLight& light, const GlossySurface& surface, int lobe_samples,
                        const RenderOptions& options, const ProgressFn& progress,
                        const BouncedTruth* bounced) {
  const int lmax = ctx.options.lmax, k = ShCoeffCount(lmax);
  const int strata = std::max(1, int(std::lround(std::sqrt(lobe_samples / 2.0))));
  const RenderOptions o = WithCamera(scene, options, light);
  const std::array<float, 3> eye = o.camera->eye;
  const Result<SurfaceColour> colour = SurfaceColour::Make(scene);
  const SurfaceShader shade = [&](const Hit& hit, const std::array<float, 3>& point) {
    const GlossySurface here = surface.At(scene, hit);
    const Brdf& brdf = here.brdf;
    thread_local std::vector<double> basis;
    basis.resize(size_t(k));
    float normal[3];
    std::array<float, 3> rgb =
        TracedDiffuse(scene, ctx, light.light, hit, point, normal, bounced ? &bounced->through : nullptr);
    ColourDiffuse(colour, hit, rgb);
    double v[3] = {eye[0] - point[0], eye[1] - point[1], eye[2] - point[2]};
    const double vl = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (double& c : v) c /= vl;
    const double n[3] = {normal[0], normal[1], normal[2]},
                 nv = std::max(1e-6, n[0] * v[0] + n[1] * v[1] + n[2] * v[2]);
    // The lobe's own frame: z its axis (GGX: the normal, for half vectors; Phong: the mirror direction).
    double axis[3] = {n[0], n[1], n[2]};
    if (brdf.model == BrdfModel::kPhong)
      for (int a = 0; a < 3; ++a) axis[a] = 2 * nv * n[a] - v[a];
    double x[3] = {std::abs(axis[0]) < 0.9 ? 1.0 : 0.0, std::abs(axis[0]) < 0.9 ? 0.0 : 1.0, 0};
    const double d = x[0] * axis[0] + x[1] * axis[1];
    for (int a = 0; a < 3; ++a) x[a] -= d * axis[a];
    const double xl = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    for (double& c : x) c /= xl;
    const double y[3] = {axis[1] * x[2] - axis[2] * x[1], axis[2] * x[0] - axis[0] * x[2],
                         axis[0] * x[1] - axis[1] * x[0]};
    const double alpha = std::max(1e-3, double(brdf.roughness) * brdf.roughness), alpha2 = alpha * alpha;
    float origin[3];
    for (int a = 0; a < 3; ++a) origin[a] = point[size_t(a)] + ctx.ray_offset * normal[a];
    double specular[3] = {0, 0, 0};
    const int count = 2 * strata * strata;
    for (int iu = 0; iu < strata; ++iu)
      for (int iw = 0; iw < 2 * strata; ++iw) {
        const double u = (iu + 0.5) / strata, phi = 2 * std::numbers::pi * (iw + 0.5) / (2 * strata);
        // The sample's cosine from the lobe's axis, and what it weighs with its density cancelled.
        const double c = brdf.model == BrdfModel::kPhong ? std::pow(u, 1 / (double(brdf.exponent) + 1))
                                                         : 1 / std::sqrt(1 + alpha2 * u / (1 - u));
        const double sn = std::sqrt(std::max(0.0, 1 - c * c));
        double w[3], s[3];
        for (int a = 0; a < 3; ++a)
          w[a] = sn * std::cos(phi) * x[a] + sn * std::sin(phi) * y[a] + c * axis[a];
        double fresnel_scale = 1, fresnel_bias = 0, weight = 1;
        if (brdf.model == BrdfModel::kPhong) {
          for (int a = 0; a < 3; ++a) s[a] = w[a];
        } else {  // w is the half vector
          const double vh = v[0] * w[0] + v[1] * w[1] + v[2] * w[2];
          if (vh <= 0) continue;
          for (int a = 0; a < 3; ++a) s[a] = 2 * vh * w[a] - v[a];
          const double nl = n[0] * s[0] + n[1] * s[1] + n[2] * s[2];
          if (nl <= 0) continue;
          const double gv = nl * std::sqrt(nv * nv * (1 - alpha2) + alpha2),
                       gl = nv * std::sqrt(nl * nl * (1 - alpha2) + alpha2);
          weight = 4 * (0.5 / (gv + gl)) * nl * vh / c;
          fresnel_bias = std::pow(1 - vh, 5);
          fresnel_scale = 1 - fresnel_bias;
        }
        if (n[0] * s[0] + n[1] * s[1] + n[2] * s[2] <= 0) continue;
        const float dir[3] = {float(s[0]), float(s[1]), float(s[2])};
        // What arrives along s: the light, or with bounces the blocker's diffuse exit radiance
        // towards the point (its total transfer interpolated there; none from a back face).
        double radiance[3] = {0, 0, 0};
        Hit blocker;
        const bool blocked = bounced ? (blocker = bounced->total.rays->Intersect(origin, dir, 0.0f)).hit()
                                     : ctx.rays->Occluded(origin, dir, 0.0f);
        if (!blocked) {
          EvalSh(lmax, s[0], s[1], s[2], basis.data());
          for (int ch = 0; ch < 3; ++ch)
            for (int i = 0; i < k; ++i)
              radiance[ch] += light.light.coeffs[size_t(ch * k + i)] * basis[size_t(i)];
        } else if (bounced) {
          thread_local std::vector<double> t;
          t.assign(size_t(ctx.stride()), 0.0);
          if (!GatherHit(bounced->total, blocker, dir, 1.0f, t.data(), !ctx.receiver_albedo)) continue;
          for (int ch = 0; ch < 3; ++ch)
            for (int i = 0; i < k; ++i)
              radiance[ch] += light.light.coeffs[size_t(ch * k + i)] * t[size_t((ch % ctx.channels) * k + i)];
        } else {
          continue;
        }
        for (int ch = 0; ch < 3; ++ch)
          specular[ch] +=
              weight * (here.f0[size_t(ch)] * fresnel_scale + fresnel_bias) * radiance[ch] / count;
      }
    for (int a = 0; a < 3; ++a) rgb[size_t(a)] = std::max(0.0f, rgb[size_t(a)] + float(specular[a]));
    return rgb;
  };
  return RenderSurface(scene, rays, shade, &light.env, o, progress);
}

}  // namespace prt
