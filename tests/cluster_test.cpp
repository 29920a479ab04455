// Clustering for compression: every triangle in exactly one cluster, the vertex and triangle caps
// kept, seams short (the pieces are spatially coherent), the same clusters every time.
#include "pipeline/compress/cluster.h"

#include <gtest/gtest.h>

#include <set>
#include <vector>

namespace prt {
namespace {

// An n x n grid of quads on the unit square, two triangles each, (n+1)^2 shared vertices.
Scene Grid(int n) {
  Scene s;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      s.positions.insert(s.positions.end(), {float(i) / float(n), 0, float(j) / float(n)});
  s.normals.assign(s.positions.size(), 0);
  for (size_t v = 0; v < s.vertex_count(); ++v) s.normals[3 * v + 1] = 1;
  s.albedo.assign(s.positions.size(), 0.5f);
  s.object_id.assign(s.vertex_count(), 0);
  const auto at = [&](int i, int j) { return uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      s.triangles.insert(s.triangles.end(), {at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j), at(i, j + 1),
                                             at(i + 1, j + 1)});
  return s;
}

// Per cluster, the vertices its triangles use.
std::vector<std::set<uint32_t>> ClusterVertices(const Scene& s, const Clustering& c) {
  std::vector<std::set<uint32_t>> out(c.cluster_count());
  for (size_t k = 0; k < c.cluster_count(); ++k)
    for (uint32_t i = c.begin[k]; i < c.begin[k + 1]; ++i)
      for (int corner = 0; corner < 3; ++corner)
        out[k].insert(s.triangles[3 * size_t(c.triangle_order[i]) + corner]);
  return out;
}

TEST(Cluster, EveryTriangleOnceAndTheCapsKept) {
  const Scene s = Grid(64);  // 4225 vertices, 8192 triangles
  const uint32_t cap = 500;
  const Clustering c = BuildClusters(s, cap);
  ASSERT_GE(c.cluster_count(), 9u);  // 4225 / 500
  ASSERT_EQ(c.begin.front(), 0u);
  ASSERT_EQ(c.begin.back(), s.triangle_count());
  std::vector<int> seen(s.triangle_count(), 0);
  for (uint32_t t : c.triangle_order) ++seen[t];
  for (size_t t = 0; t < seen.size(); ++t) EXPECT_EQ(seen[t], 1) << "triangle " << t;
  const auto vertices = ClusterVertices(s, c);
  for (size_t k = 0; k < c.cluster_count(); ++k) {
    EXPECT_LE(vertices[k].size(), cap) << "cluster " << k;
    EXPECT_LE(c.begin[k + 1] - c.begin[k], 2 * cap) << "cluster " << k;
    EXPECT_GT(c.begin[k + 1], c.begin[k]) << "cluster " << k << " is empty";
  }
}

TEST(Cluster, SeamsAreShortBecauseThePiecesAreCoherent) {
  const Scene s = Grid(64);
  const Clustering c = BuildClusters(s, 500);
  size_t copies = 0;
  for (const auto& v : ClusterVertices(s, c)) copies += v.size();
  const size_t seam = copies - s.vertex_count();  // extra copies of vertices on seams
  EXPECT_GT(seam, 0u);
  // Median cuts of a square into ~16 pieces of ~16 x 16 quads cut ~6 grid lines of 65 vertices;
  // a random partition would copy most vertices several times.
  EXPECT_LT(seam, s.vertex_count() / 5) << seam << " seam copies";
}

TEST(Cluster, OneClusterWhenEverythingFits) {
  const Scene s = Grid(8);  // 81 vertices, 128 triangles
  const Clustering c = BuildClusters(s, 81);
  ASSERT_EQ(c.cluster_count(), 1u);
  EXPECT_EQ(ClusterVertices(s, c)[0].size(), 81u);
}

TEST(Cluster, TrianglesOverTwiceTheVertexCapAreSplitEvenWhenTheyShareFewVertices) {
  // 300 copies of one triangle: 3 vertices, but a cluster holds at most 2 x cap triangles.
  Scene s = Grid(1);
  const std::vector<uint32_t> one(s.triangles.begin(), s.triangles.begin() + 3);
  s.triangles.clear();
  for (int i = 0; i < 300; ++i) s.triangles.insert(s.triangles.end(), one.begin(), one.end());
  const Clustering c = BuildClusters(s, 64);
  for (size_t k = 0; k < c.cluster_count(); ++k) EXPECT_LE(c.begin[k + 1] - c.begin[k], 128u);
  EXPECT_EQ(c.begin.back(), 300u);
}

TEST(Cluster, TheSameClustersEveryTime) {
  const Scene s = Grid(40);
  const Clustering a = BuildClusters(s, 300), b = BuildClusters(s, 300);
  EXPECT_EQ(a.triangle_order, b.triangle_order);
  EXPECT_EQ(a.begin, b.begin);
}

}  // namespace
}  // namespace prt
