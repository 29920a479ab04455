// The baked mesh as binary PLY: positions, normals, 8-bit vertex colours, and the exit transfer
// coefficients as float properties t0..t{K-1} (one channel) or t_r0.., t_g0.., t_b0.. (three).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/core/scene.h"
#include "prts/status.h"

namespace prt {

// `colours` holds 3 bytes per vertex. Written atomically.
Status WriteBakedPly(const std::string& path, const Scene& scene, const Transfer& transfer,
                     const std::vector<uint8_t>& colours);

}  // namespace prt
