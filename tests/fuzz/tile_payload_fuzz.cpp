// libFuzzer target for the lightmap tile decoder (FORMAT.md, TILE) on its own: the first four bytes
// pick the table (code bits, which of a 100-texel map's 16-texel tiles, the ranges per texel), the
// rest is the payload. Whatever the bytes, DecodeTile must refuse or decode within the tile's size.
#include <cstddef>
#include <cstdint>
#include <span>

#include "prts/lightmap.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  prt::LightmapTable table;
  table.size = 100;
  table.tile = 16;
  table.bits = 1 + data[0] % 16;
  const uint32_t stride = 1 + data[2] % 48;
  table.min.assign(stride, -1.0f);
  table.step.assign(stride, 1.0f / 4096);
  const uint32_t tiles = table.tiles_per_row() * table.tiles_per_row();
  table.tiles = {data[1] % tiles};
  (void)prt::DecodeTile({data + 4, size - 4}, table, data[3] & 1 ? stride : stride + 1, 0, "tile: ");
  return 0;
}
