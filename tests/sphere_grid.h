// A midpoint rule on a fine (theta, phi) grid of the sphere: a quadrature independent of the
// code under test's own (EvalSh's, the direction sets', the BRDF tables').
#pragma once

#include <cmath>
#include <numbers>

namespace prt::testing {

// Calls f(x, y, z, solid_angle) for the 2 n^2 cells' centres.
template <typename F>
void ForEachGridDirection(int n, F&& f) {
  constexpr double kPi = std::numbers::pi;
  for (int j = 0; j < n; ++j) {
    const double t0 = kPi * j / n, t1 = kPi * (j + 1) / n, theta = 0.5 * (t0 + t1);
    const double solid = (std::cos(t0) - std::cos(t1)) * 2 * kPi / (2 * n);
    for (int i = 0; i < 2 * n; ++i) {
      const double phi = 2 * kPi * (i + 0.5) / (2 * n);
      f(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta), solid);
    }
  }
}

}  // namespace prt::testing
