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

Result<Environment> ReadExrEnvironment(const std::string& path);

// Writes 8-bit RGB rows (3 bytes per pixel, top row first).
Status WritePng(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb);
// Writes linear float RGB as a 32-bit float OpenEXR image.
Status WriteExr(const std::string& path, int width, int height, const std::vector<float>& rgb);

}  // namespace prt
