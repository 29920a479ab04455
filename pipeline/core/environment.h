// Distant lighting: a latitude-longitude radiance map, and a light as SH coefficients (the
// projection, a parallel stage, is pipeline/light.h).
//
// Lat-long convention: +y is up. Pixel (i, j) of a W x H map covers polar angle
// theta in [pi j / H, pi (j+1) / H] from +y and azimuth u = (i + 0.5) / W with
//   direction = (sin theta sin phi, cos theta, -sin theta cos phi),  phi = 2 pi (u - 0.5),
// so the image centre looks along -z and u grows towards +x.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pipeline/core/sh.h"
#include "prts/status.h"

namespace prt {

struct Environment {
  int width = 0, height = 0;
  std::vector<float> rgb;  // row-major, 3 floats per pixel, linear radiance, never negative
};

// SH coefficients of a light, per RGB channel: coeffs[c * coeff_count + k].
struct ShLight {
  int lmax = 0;
  std::vector<float> coeffs;
  int coeff_count() const { return ShCoeffCount(lmax); }
};

// A constant environment of radiance `value` in every direction.
Environment ConstantEnvironment(float value);
// The built-in procedural sky: a blue gradient above the horizon, dusky ground below, and a
// warm sun (2.5 degrees radius) at 40 degrees elevation. Its sun carries about 2/3 of the
// irradiance on an upward-facing surface, so shadows are clear.
Environment ProceduralSky();
std::array<double, 3> SkySunDirection();

// Radiance of the map in direction `dir` (unit), bilinearly interpolated.
std::array<float, 3> Lookup(const Environment& env, const std::array<double, 3>& dir);

// Rotates the light by R: the result lights a scene as the original would light the scene
// turned by R^-1.
ShLight RotateLight(const ShLight& light, const Mat3& rotation);

// Exit radiance per RGB channel of one vertex: L_c = sum_k l_{c,k} t_{c',k}, where c' = c for
// three-channel transfer and 0 for one-channel (grey) transfer.
std::array<float, 3> ExitRadiance(const ShLight& light, const float* vertex_transfer, int channels);

}  // namespace prt
