// Distant lighting: a latitude-longitude radiance map, and a light as SH coefficients (the
// projection, a parallel stage, is pipeline/light.h).
//
// Lat-long convention: +y is up. Pixel (i, j) of a W x H map covers polar angle theta in
// [pi j / H, pi (j+1) / H] from +y (row 0 is the zenith) and azimuth fraction u = (i + 0.5) / W.
// Where u points is the map's LatLongCentre. Blender and three.js (its equirectUv: u =
// atan2(z, x) / 2 pi + 0.5) put the image centre at +x, u growing towards +z:
//   direction = (sin theta cos phi, cos theta, sin theta sin phi),  phi = 2 pi (u - 0.5).
// prtbake before 2026-12 put it at -z, u growing towards +x (the same picture turned 90 degrees
// about +y): direction = (sin theta sin phi, cos theta, -sin theta cos phi). Both are seen
// unmirrored from inside the sphere: right in the image is right for a viewer facing its centre.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "prts/sh.h"
#include "prts/status.h"

namespace prt {

// Where a lat-long map's image centre looks (see above).
enum class LatLongCentre : uint8_t { kPlusX, kMinusZ };

struct Environment {
  int width = 0, height = 0;
  std::vector<float> rgb;  // row-major, 3 floats per pixel, linear radiance, never negative
  LatLongCentre centre = LatLongCentre::kPlusX;
};

// The unit direction at azimuth fraction u (any real: it wraps) and polar angle theta (as its
// cosine and sine) of a map with this centre.
std::array<double, 3> LatLongDirection(LatLongCentre centre, double u, double cos_theta, double sin_theta);
// The azimuth fraction in [0, 1) of direction `dir` (the inverse of LatLongDirection in u).
double LatLongAzimuth(LatLongCentre centre, const std::array<double, 3>& dir);

// SH coefficients of a light, per RGB channel: coeffs[c * coeff_count + k].
struct ShLight {
  int lmax = 0;
  std::vector<float> coeffs;
  int coeff_count() const { return ShCoeffCount(lmax); }
};

// Whether no pixel of `env` holds any light: a bake under it is black whatever the scene.
bool HasNoLight(const Environment& env);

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
