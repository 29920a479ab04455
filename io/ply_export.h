// The baked mesh as binary PLY: positions, normals, 8-bit vertex colours, and the exit transfer
// coefficients as float properties t0..t{K-1} (one channel) or t_r0.., t_g0.., t_b0.. (three); a
// glossy bake's also its packed transfer matrix m0..m{P-1} (FORMAT.md, GLOS) and its specular
// f0_r, f0_g, f0_b, brdf_parameter.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/core/scene.h"
#include "prts/format.h"
#include "prts/status.h"

namespace prt {

// `colours` holds 3 bytes per vertex; `matrices` (form.floats() per vertex) and `specular` (4 per
// vertex) are empty for a diffuse bake. Written atomically.
Status WriteBakedPly(const std::string& path, const Scene& scene, const Transfer& transfer,
                     const std::vector<uint8_t>& colours, const std::vector<float>& matrices = {},
                     const MatrixForm& form = {}, const std::vector<float>& specular = {});

}  // namespace prt
