#include "tools/view/render.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>

#include "io/mesh_io.h"

namespace prt {
namespace {

using V3 = std::array<float, 3>;
V3 Sub(V3 a, V3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 Cross(V3 a, V3 b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
float Dot(V3 a, V3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 Normalise(V3 a) {
  const float l = std::sqrt(Dot(a, a));
  return {a[0] / l, a[1] / l, a[2] / l};
}

// Distance from p to the line through a and b.
float LineDistance(V3 p, V3 a, V3 b) {
  const V3 ab = Sub(b, a), ap = Sub(p, a);
  const V3 c = Cross(ab, ap);
  return std::sqrt(Dot(c, c) / std::max(Dot(ab, ab), 1e-30f));
}

}  // namespace

Camera AutoCamera(const Scene& scene, float fov_degrees, float aspect) {
  if (scene.camera) return *scene.camera;
  const Bounds b = ComputeBounds(scene.positions);
  Camera cam;
  cam.fov_degrees = fov_degrees;
  cam.target = {0.5f * (b.lo[0] + b.hi[0]), 0.5f * (b.lo[1] + b.hi[1]), 0.5f * (b.lo[2] + b.hi[2])};
  const float radius = 0.5f * std::max(b.diagonal(), 1e-6f);
  const float half = fov_degrees * std::numbers::pi_v<float> / 360;
  const float fit = std::min(std::tan(half), std::tan(half) * std::min(aspect, 1.0f));
  const float distance = radius / std::sin(std::atan(fit)) * 0.92f;
  const V3 dir = Normalise({0.42f, 0.75f, 1.0f});
  for (int a = 0; a < 3; ++a) cam.eye[a] = cam.target[a] + distance * dir[a];
  return cam;
}

std::vector<float> VertexRadiance(const Transfer& transfer, const ShLight& light) {
  const size_t count = transfer.stride() ? transfer.coeffs.size() / transfer.stride() : 0;
  std::vector<float> out(count * 3);
  tbb::parallel_for(size_t(0), count, [&](size_t v) {
    const std::array<float, 3> l = ExitRadiance(light, transfer.vertex(v), transfer.channels);
    for (int c = 0; c < 3; ++c) out[3 * v + c] = l[c];
  });
  return out;
}

SurfaceShader InterpolatingShader(const Scene& scene, const std::vector<float>& vertex_values) {
  return [&scene, &vertex_values](const Hit& hit, const V3&) {
    const uint32_t* tri = &scene.triangles[3 * size_t(hit.triangle)];
    const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
    V3 rgb = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) rgb[c] += b[k] * std::max(0.0f, vertex_values[3 * size_t(tri[k]) + c]);
    return rgb;
  };
}

SurfaceShader LightmapShader(const Scene& scene, const Lightmap& map, const ShLight& light) {
  return [&scene, &map, &light](const Hit& hit, const V3&) {
    const uint32_t* tri = &scene.triangles[3 * size_t(hit.triangle)];
    const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
    double st[2] = {0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 2; ++a) st[a] += b[k] * scene.lightmap_uv[2 * size_t(tri[k]) + size_t(a)];
    float t[kMaxChannels * ShCoeffCount(kMaxLmax)];
    SampleLightmap(map, st[0], st[1], t);
    V3 rgb = ExitRadiance(light, t, map.channels);
    for (float& c : rgb) c = std::max(0.0f, c);
    return rgb;
  };
}

Image RenderSurface(const Scene& scene, const RayScene& rays, const SurfaceShader& shade,
                    const Environment* background, const RenderOptions& options, const ProgressFn& progress) {
  const int w = options.width, h = options.height, s = std::max(1, options.samples_per_axis);
  const Camera cam = options.camera ? *options.camera : AutoCamera(scene, 40, float(w) / float(h));
  const V3 forward = Normalise(Sub(cam.target, cam.eye));
  const V3 right = Normalise(Cross(forward, cam.up));
  const V3 up = Cross(right, forward);
  const float tan_half = std::tan(cam.fov_degrees * std::numbers::pi_v<float> / 360);
  const float pixel_angle = 2 * tan_half / float(h);
  const Mat3 to_map =
      options.background_rotation ? Transpose(*options.background_rotation) : Mat3{1, 0, 0, 0, 1, 0, 0, 0, 1};
  Image image;
  image.width = w;
  image.height = h;
  image.rgb.assign(size_t(w) * h * 3, 0.0f);
  image.hit.assign(size_t(w) * h, 0);
  std::atomic<size_t> rows_done{0};
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      float sum[3] = {0, 0, 0};
      for (int sy = 0; sy < s; ++sy) {
        for (int sx = 0; sx < s; ++sx) {
          const float px = (2 * (float(x) + (float(sx) + 0.5f) / float(s)) / float(w) - 1) * tan_half *
                           float(w) / float(h);
          const float py = (1 - 2 * (float(y) + (float(sy) + 0.5f) / float(s)) / float(h)) * tan_half;
          const V3 dir =
              Normalise({forward[0] + px * right[0] + py * up[0], forward[1] + px * right[1] + py * up[1],
                         forward[2] + px * right[2] + py * up[2]});
          const Hit hit = rays.Intersect(cam.eye.data(), dir.data(), 0.0f);
          V3 rgb = {0, 0, 0};
          if (hit.hit()) {
            if (sy == s / 2 && sx == s / 2) image.hit[size_t(y) * w + x] = 1;
            const uint32_t* tri = &scene.triangles[3 * size_t(hit.triangle)];
            const auto pos = [&](int k) {
              const float* q = &scene.positions[3 * size_t(tri[k])];
              return V3{q[0], q[1], q[2]};
            };
            const float b[3] = {1 - hit.u - hit.v, hit.u, hit.v};
            V3 p = {0, 0, 0};
            for (int k = 0; k < 3; ++k)
              for (int a = 0; a < 3; ++a) p[a] += b[k] * pos(k)[a];
            rgb = shade(hit, p);
            if (options.wireframe) {
              // Lines about one pixel wide at the hit distance, measured in the triangle's plane.
              const float width = 0.6f * hit.t * pixel_angle;
              const float d = std::min({LineDistance(p, pos(0), pos(1)), LineDistance(p, pos(1), pos(2)),
                                        LineDistance(p, pos(2), pos(0))});
              if (d < width)
                for (float& c : rgb) c *= 0.15f;
            }
          } else if (background) {
            const std::array<float, 3> env = Lookup(*background, Apply(to_map, {dir[0], dir[1], dir[2]}));
            for (int c = 0; c < 3; ++c) rgb[c] = env[c];
          }
          for (int c = 0; c < 3; ++c) sum[c] += rgb[c];
        }
      }
      for (int c = 0; c < 3; ++c) image.rgb[(size_t(y) * w + x) * 3 + c] = sum[c] / float(s * s);
    }
    if (progress) progress("render", ++rows_done, size_t(h));
  });
  return image;
}

Image RenderRadiance(const Scene& scene, const RayScene& rays, const std::vector<float>& vertex_radiance,
                     const Environment* background, const RenderOptions& options) {
  return RenderSurface(scene, rays, InterpolatingShader(scene, vertex_radiance), background, options);
}

float SurfaceExposure(const Scene& scene, const std::vector<float>& vertex_radiance) {
  const size_t n = scene.vertex_count();
  std::vector<double> weight(n, 0.0);
  double total = 0;
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    const double third = TriangleArea(scene, t) / 3;
    for (int k = 0; k < 3; ++k) weight[scene.triangles[3 * t + size_t(k)]] += third;
    total += 3 * third;
  }
  std::vector<std::pair<float, double>> lum(n);  // (luminance, weight)
  for (size_t v = 0; v < n; ++v) {
    const float* p = &vertex_radiance[3 * v];
    lum[v] = {0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2], weight[v]};
  }
  std::sort(lum.begin(), lum.end());
  double below = 0;
  for (const auto& [l, w] : lum) {
    below += w;
    if (below >= 0.95 * total) return l > 0 ? 0.7f / l : 1.0f;
  }
  return 1.0f;
}

float FilmicCurve(float x) {
  x = std::max(0.0f, x);
  return std::clamp((x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f), 0.0f, 1.0f);
}

std::vector<uint8_t> ToneMap(const Image& image, float exposure) {
  std::vector<uint8_t> out(image.rgb.size());
  for (size_t i = 0; i < image.rgb.size(); ++i) out[i] = EncodeSrgb8(FilmicCurve(image.rgb[i] * exposure));
  return out;
}

std::vector<float> ExposedColours(const std::vector<float>& radiance, float exposure) {
  std::vector<float> out(radiance.size());
  for (size_t i = 0; i < radiance.size(); ++i) out[i] = std::clamp(radiance[i] * exposure, 0.0f, 1.0f);
  return out;
}

std::vector<uint8_t> SrgbBytes(const std::vector<float>& linear) {
  std::vector<uint8_t> out(linear.size());
  for (size_t i = 0; i < linear.size(); ++i) out[i] = EncodeSrgb8(linear[i]);
  return out;
}

}  // namespace prt
