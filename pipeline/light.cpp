#include "pipeline/light.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "prts/sh.h"

namespace prt {
namespace {
constexpr double kPi = std::numbers::pi;

// The map's own frame: LatLongDirection(u, cos t, sin t) = M (sin t cos p, sin t sin p, cos t) with
// p = 2 pi (u - 1/2), where M's columns are the map's centre, the direction a quarter turn on in p,
// and its pole. M is orthogonal; it is a reflection when the map's azimuth turns clockwise, which
// ShRotation's exact quadrature handles as it does a rotation.
Mat3 MapFrame(LatLongCentre centre) {
  const std::array<double, 3> columns[3] = {LatLongDirection(centre, 0.5, 0, 1),
                                            LatLongDirection(centre, 0.75, 0, 1),
                                            LatLongDirection(centre, 0.5, 1, 0)};
  Mat3 m;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) m[3 * row + col] = columns[col][row];
  return m;
}

}  // namespace

ShLight ProjectEnvironment(const Environment& env, int lmax) {
  // Each pixel is constant over its area, so its exact contribution is L * integral_pixel Y dw.
  // In azimuth the pixel-centre rule is exact once summed over a row (for frequencies m < W);
  // in z = cos(theta) two Gauss-Legendre nodes per row make the rule exact to cubic order, which
  // leaves the higher bands of a constant map below 1e-7 rather than the 1e-4 of centres alone.
  //
  // In the map's own frame (pole up, MapFrame) every Y_lm separates: Y_lm(t, p) = A_lm(cos t) T_m(p)
  // with T_m = cos(m p) for m >= 0 and sin(|m| p) for m < 0. So a row's sum over pixels is, per
  // channel and m, one sum S_m = sum_i L_i T_m(p_i), and the row adds
  //   l_lm += solid_angle * (A_lm(z_0) + A_lm(z_1)) / 2 * S_m
  // over its two nodes z_0, z_1: 3 (2 lmax + 1) products per pixel instead of two SH evaluations.
  // The frame's coefficients then turn to the world's by the SH rotation of M, which is exact.
  const int k = ShCoeffCount(lmax), terms = 2 * lmax + 1;  // T_m for m = -lmax..lmax at index m + lmax
  std::vector<double> trig(size_t(env.width) * terms);
  for (int i = 0; i < env.width; ++i) {
    const double p = 2 * kPi * ((i + 0.5) / env.width - 0.5);
    for (int m = -lmax; m <= lmax; ++m)
      trig[size_t(i) * terms + size_t(m + lmax)] = m >= 0 ? std::cos(m * p) : std::sin(-m * p);
  }
  std::vector<double> rows(size_t(env.height) * 3 * k, 0.0);
  tbb::parallel_for(0, env.height, [&](int j) {
    std::vector<double> s(size_t(3) * terms, 0.0), a(k, 0.0), y(k);
    for (int i = 0; i < env.width; ++i) {
      const float* p = &env.rgb[(size_t(j) * env.width + i) * 3];
      const double* t = &trig[size_t(i) * terms];
      for (int c = 0; c < 3; ++c) {
        const double radiance = std::max(0.0f, p[c]);
        for (int m = 0; m < terms; ++m) s[size_t(c) * terms + m] += radiance * t[m];
      }
    }
    // A_lm(z) read off EvalSh where T_m = 1: at p = 0 for every m >= 0, at p = pi / (2|m|) for m < 0.
    const double z0 = std::cos(kPi * j / env.height), z1 = std::cos(kPi * (j + 1) / env.height);
    const double zmid = 0.5 * (z0 + z1), zhalf = 0.5 * (z0 - z1);
    for (const double z : {zmid - zhalf / std::sqrt(3.0), zmid + zhalf / std::sqrt(3.0)}) {
      const double r = std::sqrt(std::max(0.0, 1 - z * z));
      EvalSh(lmax, r, 0, z, y.data());
      for (int l = 0; l <= lmax; ++l)
        for (int m = 0; m <= l; ++m) a[l * (l + 1) + m] += 0.5 * y[l * (l + 1) + m];
      for (int m = 1; m <= lmax; ++m) {
        const double p = kPi / (2 * m);
        EvalSh(lmax, r * std::cos(p), r * std::sin(p), z, y.data());
        for (int l = m; l <= lmax; ++l) a[l * (l + 1) - m] += 0.5 * y[l * (l + 1) - m];
      }
    }
    const double solid_angle = 2 * kPi / env.width * (z0 - z1);
    double* row = &rows[size_t(j) * 3 * k];
    for (int c = 0; c < 3; ++c)
      for (int l = 0; l <= lmax; ++l)
        for (int m = -l; m <= l; ++m)
          row[c * k + l * (l + 1) + m] = solid_angle * a[l * (l + 1) + m] * s[size_t(c) * terms + m + lmax];
  });
  std::vector<double> sum(size_t(3) * k, 0.0);
  for (int j = 0; j < env.height; ++j)
    for (int q = 0; q < 3 * k; ++q) sum[q] += rows[size_t(j) * 3 * k + q];
  std::vector<float> local(sum.begin(), sum.end());
  ShLight light;
  light.lmax = lmax;
  light.coeffs.resize(sum.size());
  const ShRotation to_world(MapFrame(env.centre), lmax);
  for (int c = 0; c < 3; ++c) to_world.Apply(&local[size_t(c) * k], &light.coeffs[size_t(c) * k]);
  return light;
}

}  // namespace prt
