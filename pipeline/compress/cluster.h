// Clustering for the compression stage: the final mesh cut into spatially coherent pieces that a
// loader can decode independently and in any order.
#pragma once

#include <cstdint>
#include <vector>

#include "pipeline/core/scene.h"

namespace prt {

// Cluster c is the triangles triangle_order[begin[c] .. begin[c + 1]).
struct Clustering {
  std::vector<uint32_t> triangle_order;
  std::vector<uint32_t> begin;  // cluster_count() + 1 entries

  size_t cluster_count() const { return begin.empty() ? 0 : begin.size() - 1; }
};

// Splits the triangles by recursive median cuts of their centroids along the longest axis of the
// centroids' bounds, until every piece references at most `max_vertices` vertices and has at most
// 2 * max_vertices triangles. Deterministic: ties are broken by triangle id.
Clustering BuildClusters(const Scene& scene, uint32_t max_vertices);

}  // namespace prt
