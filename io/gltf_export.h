// The baked mesh as binary glTF 2.0 (.glb), for any glTF viewer:
// - POSITION, NORMAL; COLOR_0 = the baked colours (linear float RGB in [0, 1]: exit radiance under
//   the chosen light times a fixed exposure) shown as is through an unlit material
//   (KHR_materials_unlit), so the bake is not relit;
// - the exit transfer coefficients as application-specific attributes, four per VEC4 float
//   accessor in coefficient order k = l(l+1)+m: _T0 (k 0-3), _T1 (k 4-7), ... for one channel,
//   or _TR0.., _TG0.., _TB0.. for three; the last group is padded with zeros;
// - a textured bake (Scene::textured): TEXCOORD_0, and one primitive per material whose unlit
//   material has the input's base colour and image, which glTF multiplies with COLOR_0 (the baked
//   lighting of the material-free surface), the images embedded as they came;
// - triangles as 32-bit indices. The asset's `extras` record lmax, channels, the SH convention and
//   the light that goes with the transfer (prt_light).
// - a texel bake (`lightmap`): the lightmap coordinates (TEXCOORD_1 in a textured bake, else
//   TEXCOORD_0: extras' prt_lightmap.texcoord says which), and the lightmap as 8-bit
//   RGBA PNG textures, one per channel and group of four coefficients (as _T*), sampled bilinearly
//   (LINEAR, clamp to edge, no mipmaps); the asset's extras' prt_lightmap lists them with each
//   coefficient's value = offset + scale * (byte / 255). A runtime sums the light with those values
//   per pixel instead of with _T* per vertex.
// three.js's GLTFLoader lower-cases application-specific attribute names: _T0 arrives as _t0.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pipeline/core/environment.h"
#include "pipeline/core/scene.h"
#include "prts/status.h"

namespace prt {

// What the glb says about the light beside the transfer, in the asset's extras (prt_light): the
// light the colours were made with, in this format's SH convention, which is the light a runtime
// dots with _T* (L = l . t per channel), and the exposure the colours have.
struct GlbLight {
  std::string source;  // sky, constant:V or the map's name
  ShLight light;
  float exposure = 1;
};

// A texel bake's lightmap for WriteBakedGlb: size^2 texels of the transfer's stride, row-major (row 0
// at the top), over the scene's lightmap_uv.
struct GlbLightmap {
  uint32_t size = 0;
  std::span<const float> texels;
};

// `colours` holds 3 linear floats in [0, 1] per vertex (COLOR_0). Written atomically.
// `quantize`: KHR_mesh_quantization (required by the file): positions as normalized 16-bit integers
// on the mesh's bounding cube (read as q / 32767 in [-1, 1]), which the node's translation and
// uniform scale (the cube's half extent) undo; normals as
// normalized bytes; colours as normalized 16-bit; 16-bit indices when they fit. The transfer stays
// float. About half the bytes of the geometry; three.js's GLTFLoader reads it as is.
Status WriteBakedGlb(const std::string& path, const Scene& scene, const Transfer& transfer,
                     const std::vector<float>& colours, bool quantize = false,
                     const GlbLight* light = nullptr, const GlbLightmap* lightmap = nullptr);

}  // namespace prt
