#include "pipeline/core/environment.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace prt {
namespace {

constexpr double kPi = std::numbers::pi;

double Smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

std::array<double, 3> LatLongDirection(LatLongCentre centre, double u, double cos_theta, double sin_theta) {
  const double phi = 2 * kPi * (u - 0.5), c = std::cos(phi), s = std::sin(phi);
  if (centre == LatLongCentre::kPlusX) return {sin_theta * c, cos_theta, sin_theta * s};
  return {sin_theta * s, cos_theta, -sin_theta * c};
}

double LatLongAzimuth(LatLongCentre centre, const std::array<double, 3>& dir) {
  const double phi =
      centre == LatLongCentre::kPlusX ? std::atan2(dir[2], dir[0]) : std::atan2(dir[0], -dir[2]);
  const double u = phi / (2 * kPi) + 0.5;  // in [0, 1]
  return u >= 1 ? u - 1 : u;
}

bool HasNoLight(const Environment& env) {
  return std::all_of(env.rgb.begin(), env.rgb.end(), [](float v) { return !(v > 0); });
}

Environment ConstantEnvironment(float value) {
  Environment env;
  // Fine enough that the per-row midpoint rule leaves higher bands below 1e-4.
  env.width = 256;
  env.height = 128;
  env.rgb.assign(size_t(env.width) * env.height * 3, value);
  return env;
}

std::array<double, 3> SkySunDirection() {
  const double elevation = 40 * kPi / 180, azimuth = 35 * kPi / 180;
  return {std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
          -std::cos(elevation) * std::cos(azimuth)};
}

Environment ProceduralSky() {
  Environment env;
  env.width = 512;
  env.height = 256;
  env.centre = LatLongCentre::kMinusZ;  // as it was first drawn: the same sky, the same bits
  env.rgb.resize(size_t(env.width) * env.height * 3);
  const std::array<double, 3> sun = SkySunDirection();
  const double sun_radius = 2.5 * kPi / 180, sun_cos = std::cos(sun_radius);
  const double sun_cos_inner = std::cos(sun_radius * 0.8);
  // A pixel's direction is {sin t * A[0], cos t, sin t * A[2]} for its column's A at the equator:
  // LatLongDirection's products, so the same bits, without trigonometry per pixel.
  std::vector<std::array<double, 3>> column(env.width);
  for (int i = 0; i < env.width; ++i) column[i] = LatLongDirection(env.centre, (i + 0.5) / env.width, 0, 1);
  for (int j = 0; j < env.height; ++j) {
    const double theta = kPi * (j + 0.5) / env.height, cos_t = std::cos(theta), sin_t = std::sin(theta);
    double row[3];  // the gradient depends on the elevation alone
    if (cos_t >= 0) {
      const double t = std::pow(cos_t, 0.45);  // 0 at the horizon, 1 at the zenith
      const double horizon[3] = {0.85, 0.88, 0.92}, zenith[3] = {0.22, 0.42, 0.85};
      for (int c = 0; c < 3; ++c) row[c] = horizon[c] + (zenith[c] - horizon[c]) * t;
    } else {
      const double t = Smoothstep(0.0, -0.3, cos_t);
      const double near[3] = {0.45, 0.42, 0.38}, far[3] = {0.18, 0.16, 0.14};
      for (int c = 0; c < 3; ++c) row[c] = near[c] + (far[c] - near[c]) * t;
    }
    for (int i = 0; i < env.width; ++i) {
      const std::array<double, 3> d = {sin_t * column[i][0], cos_t, sin_t * column[i][2]};
      double rgb[3] = {row[0], row[1], row[2]};
      const double cos_sun = d[0] * sun[0] + d[1] * sun[1] + d[2] * sun[2];
      const double disk = Smoothstep(sun_cos, sun_cos_inner, cos_sun);
      const double sun_rgb[3] = {1.0, 0.93, 0.82};
      for (int c = 0; c < 3; ++c) rgb[c] += 1100.0 * sun_rgb[c] * disk;
      for (int c = 0; c < 3; ++c) env.rgb[(size_t(j) * env.width + i) * 3 + c] = float(rgb[c]);
    }
  }
  return env;
}

std::array<float, 3> Lookup(const Environment& env, const std::array<double, 3>& dir) {
  // Bilinear between pixel centres, wrapping in azimuth and clamping at the poles.
  const double theta = std::acos(std::clamp(dir[1], -1.0, 1.0));
  const double fx = LatLongAzimuth(env.centre, dir) * env.width - 0.5, fy = theta / kPi * env.height - 0.5;
  const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
  const float ax = float(fx - x0), ay = float(fy - y0);
  std::array<float, 3> out{};
  for (int dy = 0; dy < 2; ++dy) {
    const int y = std::clamp(y0 + dy, 0, env.height - 1);
    for (int dx = 0; dx < 2; ++dx) {
      const int x = ((x0 + dx) % env.width + env.width) % env.width;
      const float w = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
      const float* p = &env.rgb[(size_t(y) * env.width + x) * 3];
      for (int c = 0; c < 3; ++c) out[c] += w * p[c];
    }
  }
  return out;
}

ShLight RotateLight(const ShLight& light, const Mat3& rotation) {
  const ShRotation r(rotation, light.lmax);
  ShLight out = light;
  const int k = light.coeff_count();
  for (int c = 0; c < 3; ++c) r.Apply(&light.coeffs[c * k], &out.coeffs[c * k]);
  return out;
}

std::array<float, 3> ExitRadiance(const ShLight& light, const float* vertex_transfer, int channels) {
  const int k = light.coeff_count();
  std::array<float, 3> out{};
  for (int c = 0; c < 3; ++c) {
    const float* t = vertex_transfer + (channels == 3 ? c * k : 0);
    const float* l = &light.coeffs[c * k];
    float sum = 0;
    for (int q = 0; q < k; ++q) sum += l[q] * t[q];
    out[c] = sum;
  }
  return out;
}

}  // namespace prt
