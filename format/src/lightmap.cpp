#include "prts/lightmap.h"

#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "ranges.h"

namespace prt {

void TileRect(const LightmapTable& table, uint32_t number, uint32_t& x0, uint32_t& y0, uint32_t& width,
              uint32_t& height) {
  const uint32_t per_row = table.tiles_per_row();
  x0 = (number % per_row) * table.tile;
  y0 = (number / per_row) * table.tile;
  width = std::min(table.tile, table.size - x0);
  height = std::min(table.tile, table.size - y0);
}

void FitLightmapRanges(std::span<const float> texels, uint32_t stride, LightmapTable& table) {
  ranges::FitRanges(texels, stride, table.max_code(), table.min, table.step);
}

uint32_t QuantizeTexel(const LightmapTable& table, size_t r, float value) {
  return ranges::QuantizeOnRange(table.min[r], table.step[r], table.max_code(), value);
}

namespace {

// Bytes of one tile's planes: per range, a low-byte plane and, past 8 bits, a high-byte one.
size_t PlaneBytes(const LightmapTable& table, uint32_t stride, uint32_t width, uint32_t height) {
  return size_t(stride) * width * height * (table.bits > 8 ? 2 : 1);
}

}  // namespace

std::vector<uint8_t> EncodeTile(const LightmapTable& table, uint32_t stride, std::span<const float> map,
                                uint32_t number, int level) {
  uint32_t x0, y0, w, h;
  TileRect(table, number, x0, y0, w, h);
  const size_t texels = size_t(w) * h;
  const bool wide = table.bits > 8;
  std::vector<uint8_t> planes(PlaneBytes(table, stride, w, h));
  std::vector<uint16_t> codes(texels);
  for (uint32_t r = 0; r < stride; ++r) {
    for (uint32_t j = 0; j < h; ++j)
      for (uint32_t i = 0; i < w; ++i)
        codes[size_t(j) * w + i] =
            uint16_t(QuantizeTexel(table, r, map[(size_t(y0 + j) * table.size + x0 + i) * stride + r]));
    uint8_t* low = &planes[size_t(r) * texels * (wide ? 2 : 1)];
    uint8_t* high = low + texels;
    for (size_t x = 0; x < texels; ++x) {
      const size_t i = x % w;
      const uint16_t predicted = i > 0 ? codes[x - 1] : x >= w ? codes[x - w] : 0;
      const uint16_t delta = uint16_t(codes[x] - predicted);
      low[x] = uint8_t(delta);
      if (wide) high[x] = uint8_t(delta >> 8);
    }
  }
  std::vector<uint8_t> out(ZSTD_compressBound(planes.size()));
  const size_t n = ZSTD_compress(out.data(), out.size(), planes.data(), planes.size(), level);
  out.resize(ZSTD_isError(n) ? 0 : n);
  return out;
}

Result<DecodedTile> DecodeTile(std::span<const uint8_t> payload, const LightmapTable& table, uint32_t stride,
                               uint32_t index, const std::string& where) {
  const auto bad = [&](const std::string& what) { return InvalidInput(where + what); };
  if (index >= table.tiles.size())
    return bad("tile " + std::to_string(index) + " is not in the lightmap table (" +
               std::to_string(table.tiles.size()) + " tiles)");
  if (stride != table.min.size()) return bad("the lightmap table's ranges do not match META");
  DecodedTile tile;
  tile.index = index;
  TileRect(table, table.tiles[index], tile.x0, tile.y0, tile.width, tile.height);
  const size_t texels = size_t(tile.width) * tile.height,
               expected = PlaneBytes(table, stride, tile.width, tile.height);
  // One frame, declaring its size, exactly the planes' and exactly the payload: nothing is sized by
  // what the payload claims.
  const unsigned long long declared = ZSTD_getFrameContentSize(payload.data(), payload.size());
  if (declared == ZSTD_CONTENTSIZE_ERROR || declared == ZSTD_CONTENTSIZE_UNKNOWN)
    return bad("not a zstd frame that declares its size");
  if (declared != expected)
    return bad("the zstd frame holds " + std::to_string(declared) + " bytes; a tile of " +
               std::to_string(tile.width) + " x " + std::to_string(tile.height) + " texels of " +
               std::to_string(stride) + " " + std::to_string(table.bits) + "-bit codes takes " +
               std::to_string(expected));
  if (ZSTD_findFrameCompressedSize(payload.data(), payload.size()) != payload.size())
    return bad("bytes after the zstd frame, or a truncated frame");
  std::vector<uint8_t> planes(expected);
  const std::unique_ptr<ZSTD_DCtx, size_t (*)(ZSTD_DCtx*)> context(ZSTD_createDCtx(), ZSTD_freeDCtx);
  if (!context) return Status(StatusCode::kOutOfMemory, where + "no memory for a zstd decoder");
  const size_t n =
      ZSTD_decompressDCtx(context.get(), planes.data(), planes.size(), payload.data(), payload.size());
  if (ZSTD_isError(n) || n != expected)
    return bad(std::string("the zstd frame does not decode: ") +
               (ZSTD_isError(n) ? ZSTD_getErrorName(n) : "short"));
  const bool wide = table.bits > 8;
  const uint32_t most = table.max_code();
  tile.texels.resize(texels * stride);
  std::vector<uint16_t> codes(texels);
  for (uint32_t r = 0; r < stride; ++r) {
    const uint8_t* low = &planes[size_t(r) * texels * (wide ? 2 : 1)];
    const uint8_t* high = low + texels;
    for (size_t x = 0; x < texels; ++x) {
      const size_t i = x % tile.width;
      const uint16_t predicted = i > 0 ? codes[x - 1] : x >= tile.width ? codes[x - tile.width] : 0;
      const uint16_t delta = uint16_t(low[x] | (wide ? uint16_t(high[x]) << 8 : 0));
      // Narrow codes wrap at 8 bits, wide ones at 16.
      codes[x] = wide ? uint16_t(predicted + delta) : uint16_t(uint8_t(predicted + delta));
      if (codes[x] > most)
        return bad("texel (" + std::to_string(tile.x0 + i) + ", " + std::to_string(tile.y0 + x / tile.width) +
                   "): code " + std::to_string(codes[x]) + " of range " + std::to_string(r) + " is above " +
                   std::to_string(most));
      tile.texels[x * stride + r] = table.min[r] + float(codes[x]) * table.step[r];
    }
  }
  return tile;
}

void PlaceTile(const DecodedTile& tile, uint32_t size, uint32_t stride, std::span<float> map) {
  for (uint32_t j = 0; j < tile.height; ++j)
    std::copy_n(&tile.texels[size_t(j) * tile.width * stride], size_t(tile.width) * stride,
                &map[(size_t(tile.y0 + j) * size + tile.x0) * stride]);
}

void SampleTexels(std::span<const float> map, uint32_t size, uint32_t stride, double s, double t,
                  float* out) {
  const int64_t n = size;
  const double x = std::clamp(s, 0.0, 1.0) * double(n) - 0.5, y = std::clamp(t, 0.0, 1.0) * double(n) - 0.5;
  const double fx = std::floor(x), fy = std::floor(y), wx = x - fx, wy = y - fy;
  std::fill_n(out, stride, 0.f);
  for (int c = 0; c < 4; ++c) {
    const int64_t i = std::clamp(int64_t(fx) + (c & 1), int64_t(0), n - 1);
    const int64_t j = std::clamp(int64_t(fy) + (c >> 1), int64_t(0), n - 1);
    const double w = ((c & 1) ? wx : 1 - wx) * ((c >> 1) ? wy : 1 - wy);
    const float* v = &map[size_t(j * n + i) * stride];
    for (uint32_t k = 0; k < stride; ++k) out[k] += float(w * v[k]);
  }
}

}  // namespace prt
