#include "pipeline/transfer/spatial_order.h"

#include <algorithm>
#include <numeric>

#include "pipeline/core/scene.h"

namespace prt {

std::vector<uint32_t> SpatialOrder(std::span<const float> positions) {
  const size_t count = positions.size() / 3;
  const Bounds b = ComputeBounds(positions);
  std::vector<uint64_t> key(count);  // Morton code << 32 | index: sorting it sorts by code, then index
  for (size_t v = 0; v < count; ++v) {
    uint64_t code = 0;
    uint32_t cell[3];
    for (int a = 0; a < 3; ++a) {
      const float extent = b.hi[a] - b.lo[a];
      const float t = extent > 0 ? (positions[3 * v + a] - b.lo[a]) / extent : 0.0f;
      cell[a] = uint32_t(std::clamp(t, 0.0f, 1.0f) * 1023.0f);
    }
    for (int bit = 9; bit >= 0; --bit)
      for (int a = 0; a < 3; ++a) code = code << 1 | ((cell[a] >> bit) & 1u);
    key[v] = code << 32 | v;
  }
  std::sort(key.begin(), key.end());
  std::vector<uint32_t> order(count);
  for (size_t i = 0; i < count; ++i) order[i] = uint32_t(key[i] & 0xffffffffu);
  return order;
}

std::vector<uint32_t> IdentityOrder(size_t count) {
  std::vector<uint32_t> order(count);
  std::iota(order.begin(), order.end(), 0u);
  return order;
}

}  // namespace prt
