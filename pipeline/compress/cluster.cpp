#include "pipeline/compress/cluster.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace prt {
namespace {

struct Builder {
  const Scene& scene;
  uint32_t max_vertices;
  std::vector<std::array<float, 3>> centroid;
  std::vector<uint32_t> stamp;  // stamp[v] == generation: vertex v already counted
  uint32_t generation = 0;
  Clustering out;

  size_t CountVertices(const uint32_t* first, const uint32_t* last) {
    ++generation;
    size_t count = 0;
    for (const uint32_t* t = first; t != last; ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = scene.triangles[3 * size_t(*t) + k];
        if (stamp[v] != generation) stamp[v] = generation, ++count;
      }
    return count;
  }

  // An explicit stack keeps deep inputs (long thin strips) from exhausting the call stack; the
  // right half is pushed first so clusters come out left to right.
  void Run() {
    std::vector<std::pair<uint32_t, uint32_t>> stack = {{0, uint32_t(out.triangle_order.size())}};
    while (!stack.empty()) {
      const auto [lo, hi] = stack.back();
      stack.pop_back();
      uint32_t* first = out.triangle_order.data() + lo;
      uint32_t* last = out.triangle_order.data() + hi;
      if (hi - lo <= 2 * size_t(max_vertices) && CountVertices(first, last) <= max_vertices) {
        out.begin.push_back(lo);
        continue;
      }
      float bmin[3] = {INFINITY, INFINITY, INFINITY}, bmax[3] = {-INFINITY, -INFINITY, -INFINITY};
      for (const uint32_t* t = first; t != last; ++t)
        for (int a = 0; a < 3; ++a) {
          bmin[a] = std::min(bmin[a], centroid[*t][a]);
          bmax[a] = std::max(bmax[a], centroid[*t][a]);
        }
      int axis = 0;
      for (int a = 1; a < 3; ++a)
        if (bmax[a] - bmin[a] > bmax[axis] - bmin[axis]) axis = a;
      const uint32_t mid = lo + (hi - lo) / 2;
      std::nth_element(first, out.triangle_order.data() + mid, last, [&](uint32_t a, uint32_t b) {
        return centroid[a][axis] != centroid[b][axis] ? centroid[a][axis] < centroid[b][axis] : a < b;
      });
      stack.push_back({mid, hi});
      stack.push_back({lo, mid});
    }
    out.begin.push_back(uint32_t(out.triangle_order.size()));
  }
};

}  // namespace

Clustering BuildClusters(const Scene& scene, uint32_t max_vertices) {
  Builder b{scene, std::max(max_vertices, 3u), {}, std::vector<uint32_t>(scene.vertex_count(), 0), 0, {}};
  const size_t n = scene.triangle_count();
  b.centroid.resize(n);
  b.out.triangle_order.resize(n);
  for (size_t t = 0; t < n; ++t) {
    b.out.triangle_order[t] = uint32_t(t);
    for (int a = 0; a < 3; ++a) {
      float s = 0;
      for (int k = 0; k < 3; ++k) s += scene.positions[3 * size_t(scene.triangles[3 * t + k]) + a];
      b.centroid[t][a] = s / 3;
    }
  }
  if (n) b.Run();
  return std::move(b.out);
}

}  // namespace prt
