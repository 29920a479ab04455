// A texel bake's lightmap tiles (FORMAT.md, LMAP and TILE): the codec, and the whole map put back
// together for a reader that wants it at once.
//
// A tile's payload (codec 1) is one zstd frame holding, for each range r = channel * coeff_count + k
// in turn, the tile's codes of that range as planes: each texel's code minus its predictor (the
// texel to its left; in the first column the one above; the first texel 0), modulo 2^16, then the
// low bytes of the whole plane, then (with codes of more than 8 bits) the high bytes. Neighbouring
// texels are alike, so the differences are small and the high-byte planes nearly constant, which is
// what zstd compresses well. Decoding is bounded: the frame must declare exactly the size the tile's
// texels need, fill it exactly and end the payload, and every code must be within the table's bits.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "prts/format.h"

namespace prt {

// The texels tile number `number` of `table` covers (the last row and column of tiles are cut short).
void TileRect(const LightmapTable& table, uint32_t number, uint32_t& x0, uint32_t& y0, uint32_t& width,
              uint32_t& height);

// Fits `table`'s ranges (min, step over table.bits) to cover every value of `texels` (stride floats each).
void FitLightmapRanges(std::span<const float> texels, uint32_t stride, LightmapTable& table);

// The code of `value` on range r of `table`.
uint32_t QuantizeTexel(const LightmapTable& table, size_t r, float value);

// The payload of tile number `number`, whose texels are `map` (the whole map: table.size^2 texels of
// `stride` floats, row-major), compressed at zstd `level`.
std::vector<uint8_t> EncodeTile(const LightmapTable& table, uint32_t stride, std::span<const float> map,
                                uint32_t number, int level = 9);

// Decodes TILE chunk `index` (tile number table.tiles[index]); errors start with `where`. Safe on
// arbitrary bytes: allocates only what the table says the tile holds (at most 256^2 texels).
Result<DecodedTile> DecodeTile(std::span<const uint8_t> payload, const LightmapTable& table, uint32_t stride,
                               uint32_t index, const std::string& where);

// Writes `tile`'s texels into `map` (table.size^2 texels of `stride` floats, row-major).
void PlaceTile(const DecodedTile& tile, uint32_t size, uint32_t stride, std::span<float> map);

// The bilinear filter a runtime applies at lightmap coordinates (s, t), clamped to the map's edges,
// into out[stride]: the four texels around (s size - 1/2, t size - 1/2).
void SampleTexels(std::span<const float> map, uint32_t size, uint32_t stride, double s, double t, float* out);

}  // namespace prt
