#include "pipeline/scene.h"

#include <algorithm>
#include <cmath>

namespace prt {

float Bounds::diagonal() const {
  const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Bounds ComputeBounds(const std::vector<float>& positions) {
  Bounds b;
  if (positions.empty()) return b;
  for (int a = 0; a < 3; ++a) b.lo[a] = b.hi[a] = positions[a];
  for (size_t i = 0; i < positions.size(); i += 3) {
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = std::min(b.lo[a], positions[i + a]);
      b.hi[a] = std::max(b.hi[a], positions[i + a]);
    }
  }
  return b;
}

}  // namespace prt
