#include "pipeline/light.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace prt {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

ShLight ProjectEnvironment(const Environment& env, int lmax) {
  // Each pixel is constant over its area, so its exact contribution is L * integral_pixel Y dw.
  // In azimuth the pixel-centre rule is exact once summed over a row (for frequencies m < W);
  // in z = cos(theta) two Gauss-Legendre nodes per row make the rule exact to cubic order, which
  // leaves the higher bands of a constant map below 1e-7 rather than the 1e-4 of centres alone.
  const int k = ShCoeffCount(lmax);
  std::vector<double> rows(size_t(env.height) * 3 * k, 0.0);
  tbb::parallel_for(0, env.height, [&](int j) {
    std::vector<double> y(k), ypix(k);
    double* row = &rows[size_t(j) * 3 * k];
    const double z0 = std::cos(kPi * j / env.height), z1 = std::cos(kPi * (j + 1) / env.height);
    const double zmid = 0.5 * (z0 + z1), zhalf = 0.5 * (z0 - z1);
    const double nodes[2] = {zmid - zhalf / std::sqrt(3.0), zmid + zhalf / std::sqrt(3.0)};
    const double solid_angle = 2 * kPi / env.width * (z0 - z1);
    for (int i = 0; i < env.width; ++i) {
      const double u = (i + 0.5) / env.width;
      std::fill(ypix.begin(), ypix.end(), 0.0);
      for (const double z : nodes) {
        const std::array<double, 3> d =
            LatLongDirection(env.centre, u, z, std::sqrt(std::max(0.0, 1 - z * z)));
        EvalSh(lmax, d[0], d[1], d[2], y.data());
        for (int q = 0; q < k; ++q) ypix[q] += 0.5 * y[q];
      }
      const float* p = &env.rgb[(size_t(j) * env.width + i) * 3];
      for (int c = 0; c < 3; ++c) {
        const double radiance = std::max(0.0f, p[c]) * solid_angle;
        for (int q = 0; q < k; ++q) row[c * k + q] += radiance * ypix[q];
      }
    }
  });
  std::vector<double> sum(size_t(3) * k, 0.0);
  for (int j = 0; j < env.height; ++j)
    for (int q = 0; q < 3 * k; ++q) sum[q] += rows[size_t(j) * 3 * k + q];
  ShLight light;
  light.lmax = lmax;
  light.coeffs.resize(sum.size());
  for (size_t q = 0; q < sum.size(); ++q) light.coeffs[q] = float(sum[q]);
  return light;
}

}  // namespace prt
