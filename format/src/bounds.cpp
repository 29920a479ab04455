// Bounds every reader applies before it trusts a count: how deep a JSON text nests, how long a
// cluster's GEOM payload may be.
#include <algorithm>
#include <string_view>

#include "prts/format.h"

namespace prt {

size_t JsonNestingDepth(std::string_view json) {
  size_t depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : json) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

uint64_t MaxGeometryPayload(const ClusterInfo& row, const Metadata& meta, bool textured, bool glossy,
                            bool lightmap) {
  const uint64_t per_vertex = 12 + 12 + 6 + 2 * uint64_t(meta.sh_stride()) + (textured ? 8 + 2 : 0) +
                              (glossy ? 2 + 2 * uint64_t(kMaxCpcaBasis) + 8 : 0) + (lightmap ? 4 : 0);
  return 4096 + 2 * (uint64_t(row.vertex_count) * per_vertex + uint64_t(row.triangle_count) * 12);
}

}  // namespace prt
