// Images in and out: lat-long environment maps from OpenEXR, PNG (8-bit sRGB) and EXR (linear
// float) output. Outputs are written atomically.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/core/environment.h"
#include "prts/status.h"

namespace prt {

// "sky" (built-in procedural sky), "constant:V" (radiance V everywhere) or a path to a 2:1
// lat-long OpenEXR map (half or float; R,G,B or Y; negative pixels clamped to 0) whose image
// centre looks along `centre` (environment.h; +x as in Blender and three.js by default).
Result<Environment> LoadEnvironment(const std::string& spec, LatLongCentre centre = LatLongCentre::kPlusX);

// "+x" or "-z" (the --env-centre flag's values) as a LatLongCentre, and back.
Result<LatLongCentre> ParseLatLongCentre(const std::string& text);
const char* LatLongCentreName(LatLongCentre centre);

// The widest environment map read (its height is half).
inline constexpr int64_t kMaxEnvironmentWidth = 8192;
// The brightest radiance a light may hold (a map's pixel, constant:V). Its SH projection to band 7
// has |l_k| <= sqrt(4 pi (2l + 1)) L_max < 14 L_max (Cauchy-Schwarz per coefficient, and a band's
// norm survives rotation), and a product with any transfer of 64 coefficients stays some 10^5 below
// float's largest value: every coefficient and radiance a bake writes stays finite.
inline constexpr float kMaxRadiance = 1e30f;

Result<Environment> ReadExrEnvironment(const std::string& path);

// Writes 8-bit RGB rows (3 bytes per pixel, top row first), sRGB.
Status WritePng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb);
// The PNG WritePng writes, in memory. With `channels` 4, RGBA rows and no sRGB chunk: data, such as a
// glb's lightmap coefficients, rather than colour.
Result<std::vector<uint8_t>> EncodePng(int width, int height, const std::vector<uint8_t>& rgb,
                                       int channels = 3);
// Writes linear float RGB as a 32-bit float OpenEXR image.
Status WriteExr(const std::string& path, int width, int height, const std::vector<float>& rgb);

}  // namespace prt
