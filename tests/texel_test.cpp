// The lightmap path: atlases (made and taken from the input), texel coverage and its surface points,
// texel transfer against vertex transfer and against traced truth, gutters and seams.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "io/mesh_io.h"
#include "pipeline/texel/atlas.h"
#include "pipeline/texel/texels.h"
#include "pipeline/transfer/transfer.h"
#include "tests/fixtures.h"

namespace prt {
namespace {

Result<Scene> Load(const std::string& source) { return LoadScene(source); }

// The charts of `atlas` rasterised on a grid four times finer than its texels, independently of the
// atlas's own rasteriser: each sub-sample strictly inside a map triangle is claimed by its chart.
// Counts sub-samples claimed twice (overlaps) and texels whose sub-samples two charts claim (charts
// without a gutter between them).
struct Raster {
  size_t overlaps = 0, shared_texels = 0;
};
Raster RasteriseCharts(const Scene& scene, const LightmapAtlas& atlas) {
  constexpr int kSub = 4;
  const size_t fine = size_t(atlas.size) * kSub;
  std::vector<uint32_t> claim(fine * fine, kNoChart);
  Raster r;
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    if (atlas.chart[t] == kNoChart) continue;
    double p[3][2];
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 2; ++a) p[k][a] = atlas.corner_st[6 * t + 2 * size_t(k) + size_t(a)] * double(fine);
    const double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
    const auto cell = [&](double v) { return size_t(std::clamp(v, 0.0, double(fine - 1))); };
    const size_t lo_x = cell(std::min({p[0][0], p[1][0], p[2][0]})),
                 hi_x = cell(std::max({p[0][0], p[1][0], p[2][0]}));
    const size_t lo_y = cell(std::min({p[0][1], p[1][1], p[2][1]})),
                 hi_y = cell(std::max({p[0][1], p[1][1], p[2][1]}));
    for (size_t y = lo_y; y <= hi_y; ++y)
      for (size_t x = lo_x; x <= hi_x; ++x) {
        // An off-centre sub-sample point: never on an edge of a grid-aligned chart.
        const double q[2] = {double(x) + 0.37, double(y) + 0.61};
        bool inside = area != 0;
        for (int e = 0; e < 3 && inside; ++e) {
          const double* a = p[e];
          const double* b = p[(e + 1) % 3];
          inside = ((b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])) * area > 0;
        }
        if (!inside) continue;
        uint32_t& c = claim[y * fine + x];
        r.overlaps += c != kNoChart;
        c = atlas.chart[t];
      }
  }
  for (size_t j = 0; j < atlas.size; ++j)
    for (size_t i = 0; i < atlas.size; ++i) {
      std::set<uint32_t> charts;
      for (int b = 0; b < kSub; ++b)
        for (int a = 0; a < kSub; ++a) {
          const uint32_t c = claim[(j * kSub + size_t(b)) * fine + i * kSub + size_t(a)];
          if (c != kNoChart) charts.insert(c);
        }
      r.shared_texels += charts.size() > 1;
    }
  return r;
}

TEST(Atlas, MadeChartsNeitherOverlapNorTouchOnEveryBuiltinAndTheBunny) {
  for (const std::string& source :
       std::vector<std::string>{"builtin:box-on-plane", "builtin:room", "builtin:sphere-on-plane",
                                std::string(PRT_TEST_DATA) + "/bunny.obj"}) {
    Result<Scene> scene = Load(source);
    ASSERT_TRUE(scene.ok()) << scene.status().message();
    Result<LightmapAtlas> atlas = MakeAtlas(scene.value(), 512);
    ASSERT_TRUE(atlas.ok()) << source << ": " << atlas.status().message();
    for (float s : atlas->corner_st) ASSERT_TRUE(s >= 0 && s <= 1) << source;
    for (size_t t = 0; t < scene->triangle_count(); ++t) ASSERT_NE(atlas->chart[t], kNoChart) << source;
    const Raster r = RasteriseCharts(scene.value(), atlas.value());
    EXPECT_EQ(r.overlaps, 0u) << source;
    EXPECT_EQ(r.shared_texels, 0u) << source;
    EXPECT_EQ(CountOverlaps(scene.value(), atlas.value()), 0u) << source;
    EXPECT_GT(atlas->utilisation, 0.2) << source << ": " << atlas->charts << " charts";
    EXPECT_LT(atlas->stretch_mean, 1.25) << source;
  }
}

TEST(Atlas, FlatChartsAreNotStretched) {
  Result<Scene> scene = Load("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  Result<LightmapAtlas> atlas = MakeAtlas(scene.value(), 256);
  ASSERT_TRUE(atlas.ok()) << atlas.status().message();
  // Every chart of a box and a plane is flat: the map is one similarity per chart, up to the 16-bit
  // grid (a texel is 256 codes here).
  EXPECT_LT(atlas->stretch_max, 1.01);
  EXPECT_LE(atlas->charts, 8u);  // the plane, five faces of the box, and possibly its bottom
}

TEST(Atlas, ANonManifoldFanGetsChartsWithoutOverlap) {
  // Three quads hinged on one edge: the edge is shared by three triangles, so no chart crosses it.
  RawMesh m;
  const float o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1},
              d[3] = {-0.7f, -0.7f, 0};
  const float ny[3] = {0, 0, 1}, nz[3] = {0, -1, 0}, nd[3] = {0.7f, -0.7f, 0};
  testing::AddQuad(m, o, y, z, 4, x);
  testing::AddQuad(m, o, x, z, 4, nz);
  testing::AddQuad(m, o, d, z, 4, nd);
  (void)ny;
  Result<Scene> scene = BuildScene(std::move(m), "fan", {}, nullptr);
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  Result<LightmapAtlas> atlas = MakeAtlas(scene.value(), 64);
  ASSERT_TRUE(atlas.ok()) << atlas.status().message();
  EXPECT_GE(atlas->charts, 3u);
  EXPECT_EQ(RasteriseCharts(scene.value(), atlas.value()).overlaps, 0u);
}

TEST(Atlas, TooManyChartsForTheMapAreRefusedWithTheCount) {
  Result<Scene> scene = Load(std::string(PRT_TEST_DATA) + "/bunny.obj");
  ASSERT_TRUE(scene.ok());
  Result<LightmapAtlas> atlas = MakeAtlas(scene.value(), 8);
  ASSERT_FALSE(atlas.ok());
  EXPECT_NE(atlas.status().message().find("charts"), std::string::npos) << atlas.status().message();
  EXPECT_FALSE(MakeAtlas(scene.value(), 100000).ok());
}

// A unit plane in x-z (y = 0, facing +y), n x n cells, with its own lightmap coordinates s = x, t = z
// per corner.
Scene LitPlane(int n, std::vector<float>& corner_st) {
  RawMesh m;
  const float o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, z[3] = {0, 0, 1}, up[3] = {0, 1, 0};
  testing::AddQuad(m, o, x, z, n, up);
  Result<Scene> scene = BuildScene(std::move(m), "plane", {}, nullptr);
  EXPECT_TRUE(scene.ok());
  corner_st.clear();
  for (uint32_t v : scene->triangles) {
    corner_st.push_back(scene->positions[3 * v]);
    corner_st.push_back(scene->positions[3 * v + 2]);
  }
  return std::move(scene).value();
}

TEST(Atlas, TheInputsOwnCoordinatesAreTakenWhenTheyFitAndRefusedWhenTheyDoNot) {
  std::vector<float> st;
  const Scene plane = LitPlane(4, st);
  Result<LightmapAtlas> atlas = CheckInputLightmap(plane, st, 64);
  ASSERT_TRUE(atlas.ok()) << atlas.status().message();
  EXPECT_TRUE(atlas->from_input);
  EXPECT_EQ(atlas->charts, 1u);
  EXPECT_NEAR(atlas->utilisation, 1.0, 1e-9);
  // Outside [0, 1].
  std::vector<float> shifted = st;
  shifted[7] = 1.5f;
  Result<LightmapAtlas> outside = CheckInputLightmap(plane, shifted, 64);
  ASSERT_FALSE(outside.ok());
  EXPECT_NE(outside.status().message().find("triangle 1"), std::string::npos) << outside.status().message();
  // Every triangle squeezed into the same corner: they overlap.
  std::vector<float> folded = st;
  for (size_t t = 0; t < plane.triangle_count(); ++t) {
    const float corner[6] = {0.1f, 0.1f, 0.4f, 0.1f, 0.4f, 0.4f};
    std::copy_n(corner, 6, &folded[6 * t]);
  }
  Result<LightmapAtlas> overlapping = CheckInputLightmap(plane, folded, 64);
  ASSERT_FALSE(overlapping.ok());
  EXPECT_NE(overlapping.status().message().find("overlap"), std::string::npos)
      << overlapping.status().message();
}

// The plane above under a 0.4-wide box hovering 0.1 above its middle (an occluder, not mapped).
Result<std::unique_ptr<testing::TracedScene>> PlaneUnderBox(int cells, std::vector<float>& corner_st,
                                                            int rays) {
  Scene scene = LitPlane(cells, corner_st);
  RawMesh box;
  const float lo[3] = {0.3f, 0.1f, 0.3f};
  const float ex[3] = {0.4f, 0, 0}, ey[3] = {0, 0.4f, 0}, ez[3] = {0, 0, 0.4f};
  const float down[3] = {0, -1, 0}, up[3] = {0, 1, 0}, mx[3] = {-1, 0, 0}, px[3] = {1, 0, 0},
              mz[3] = {0, 0, -1}, pz[3] = {0, 0, 1};
  const float top[3] = {0.3f, 0.5f, 0.3f}, right[3] = {0.7f, 0.1f, 0.3f}, back[3] = {0.3f, 0.1f, 0.7f};
  testing::AddQuad(box, lo, ex, ez, 1, down);
  testing::AddQuad(box, top, ex, ez, 1, up);
  testing::AddQuad(box, lo, ey, ez, 1, mx);
  testing::AddQuad(box, right, ey, ez, 1, px);
  testing::AddQuad(box, lo, ex, ey, 1, mz);
  testing::AddQuad(box, back, ex, ey, 1, pz);
  PRT_ASSIGN_OR_RETURN(Scene b, BuildScene(std::move(box), "box", {}, nullptr));
  const uint32_t base = uint32_t(scene.vertex_count());
  scene.positions.insert(scene.positions.end(), b.positions.begin(), b.positions.end());
  scene.normals.insert(scene.normals.end(), b.normals.begin(), b.normals.end());
  scene.albedo.insert(scene.albedo.end(), b.albedo.begin(), b.albedo.end());
  scene.object_id.resize(scene.vertex_count(), 1);
  for (uint32_t v : b.triangles) scene.triangles.push_back(base + v);
  scene.object_names = {"plane", "box"};
  scene.object_occluder = {0, 1};
  corner_st.resize(6 * scene.triangle_count(), 0.f);
  TransferOptions o;
  o.rays = rays;
  return testing::Traced(std::move(scene), o);
}

// Relative RMS over `points` random surface points of the mapped triangles: the lightmap sampled
// bilinearly through the triangle's coordinates against the transfer traced at the point itself.
double LightmapError(const TransferContext& ctx, const Scene& scene, const LightmapAtlas& atlas,
                     const Lightmap& map, size_t points) {
  std::vector<uint32_t> mapped;
  for (size_t t = 0; t < scene.triangle_count(); ++t)
    if (atlas.chart[t] != kNoChart) mapped.push_back(uint32_t(t));
  std::vector<float> truth(ctx.stride()), sampled(ctx.stride()), weights(ctx.directions.size());
  double difference = 0, values = 0;
  for (size_t k = 0; k < points; ++k) {
    const size_t t = mapped[(k * 7919) % mapped.size()];
    const std::array<double, 3> bd = R2Barycentrics(k);
    const float b[3] = {float(bd[0]), float(bd[1]), float(bd[2])};
    float position[3], normal[3], albedo[3];
    SurfaceAttributes(scene, t, b, position, normal, albedo);
    PointTransfer(ctx, position, normal, albedo, truth.data(), weights);
    double s = 0, u = 0;
    for (int c = 0; c < 3; ++c) {
      s += b[c] * atlas.corner_st[6 * t + 2 * size_t(c)];
      u += b[c] * atlas.corner_st[6 * t + 2 * size_t(c) + 1];
    }
    SampleLightmap(map, s, u, sampled.data());
    for (size_t i = 0; i < ctx.stride(); ++i) {
      difference += double(truth[i] - sampled[i]) * double(truth[i] - sampled[i]);
      values += double(truth[i]) * truth[i];
    }
  }
  return std::sqrt(difference / values);
}

TEST(Texels, APlaneUnderABoxConvergesToTheTracedTruthAsTheMapGrows) {
  std::vector<float> st;
  Result<std::unique_ptr<testing::TracedScene>> traced = PlaneUnderBox(4, st, 256);
  ASSERT_TRUE(traced.ok()) << traced.status().message();
  const testing::TracedScene& s = *traced.value();
  double previous = INFINITY;
  for (const uint32_t size : {32u, 128u, 512u}) {
    Result<LightmapAtlas> atlas = CheckInputLightmap(s.scene, st, size);
    ASSERT_TRUE(atlas.ok()) << atlas.status().message();
    TexelStats stats;
    const Lightmap map = BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, stats);
    EXPECT_EQ(stats.samples, size_t(size) * size);  // the plane fills its own map
    const double error = LightmapError(s.ctx, s.scene, atlas.value(), map, 4000);
    // The shadow's edge is a discontinuity in the gradient: bilinear error falls at least like the
    // texel size's square root.
    EXPECT_LT(error, previous / 1.8) << size;
    previous = error;
  }
  EXPECT_LT(previous, 0.01);
}

TEST(Texels, TexelCentresHoldTheVertexBakesValuesAtTheSamePoints) {
  // The plane's vertices sit at the centres of a 16 x 16 map's texels: its lightmap coordinates
  // run from half a texel in to half a texel from the far edge.
  constexpr int kCells = 15;
  constexpr uint32_t kSize = 16;
  std::vector<float> st;
  Result<std::unique_ptr<testing::TracedScene>> traced = PlaneUnderBox(kCells, st, 512);
  ASSERT_TRUE(traced.ok());
  const testing::TracedScene& s = *traced.value();
  for (size_t t = 0; t < s.scene.triangle_count(); ++t)
    if (!s.scene.occluder_triangle(t))
      for (int i = 0; i < 6; ++i) st[6 * t + size_t(i)] = (0.5f + st[6 * t + size_t(i)] * kCells) / kSize;
  Result<LightmapAtlas> atlas = CheckInputLightmap(s.scene, st, kSize);
  ASSERT_TRUE(atlas.ok()) << atlas.status().message();
  TexelStats stats;
  const Lightmap map = BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, stats);
  Transfer vertices;
  ComputeTransfer(s.ctx, s.scene, 0, vertices);
  double difference = 0, values = 0, largest = 0;
  size_t compared = 0;
  for (size_t v = 0; v < s.scene.vertex_count(); ++v) {
    if (s.scene.object_id[v] != 0) continue;
    const long i = std::lround(s.scene.positions[3 * v] * kCells),
               j = std::lround(s.scene.positions[3 * v + 2] * kCells);
    const float* texel = map.texel(size_t(j) * kSize + size_t(i));
    ASSERT_EQ(map.state[size_t(j) * kSize + size_t(i)], TexelState::kTraced);
    double d = 0, n = 0;
    for (size_t c = 0; c < map.stride(); ++c)
      d += double(texel[c] - vertices.vertex(v)[c]) * double(texel[c] - vertices.vertex(v)[c]),
          n += double(vertices.vertex(v)[c]) * vertices.vertex(v)[c];
    difference += d, values += n, ++compared;
    largest = std::max(largest, std::sqrt(d / std::max(n, 1e-12)));
  }
  EXPECT_EQ(compared, size_t(kSize) * kSize);
  // The same rays but for the vertices' step into their faces (at most half the ray offset).
  EXPECT_LT(std::sqrt(difference / values), 2e-3);
  EXPECT_LT(largest, 0.05);
}

TEST(Texels, BilinearReadsInsideEveryTriangleTouchOnlyHeldTexels) {
  Result<std::unique_ptr<testing::TracedScene>> traced = testing::LoadTraced("builtin:room", 64);
  ASSERT_TRUE(traced.ok());
  const testing::TracedScene& s = *traced.value();
  Result<LightmapAtlas> atlas = MakeAtlas(s.scene, 256);
  ASSERT_TRUE(atlas.ok()) << atlas.status().message();
  TexelStats stats;
  const Lightmap map = BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, stats);
  const int64_t n = map.size;
  for (size_t t = 0; t < s.scene.triangle_count(); ++t)
    for (uint64_t k = 0; k < 64; ++k) {
      const std::array<double, 3> b = R2Barycentrics(k);
      double p[2] = {0, 0};
      for (int c = 0; c < 3; ++c)
        for (int a = 0; a < 2; ++a) p[a] += b[c] * atlas->corner_st[6 * t + 2 * size_t(c) + size_t(a)];
      const int64_t i = int64_t(std::floor(p[0] * double(n) - 0.5)),
                    j = int64_t(std::floor(p[1] * double(n) - 0.5));
      for (int c = 0; c < 4; ++c) {
        const int64_t x = std::clamp(i + (c & 1), int64_t(0), n - 1),
                      y = std::clamp(j + (c >> 1), int64_t(0), n - 1);
        ASSERT_NE(map.state[size_t(y * n + x)], TexelState::kEmpty) << "triangle " << t << " sample " << k;
      }
    }
}

// A unit cube of six flat faces (split vertices: one normal per face), 2 x 2 cells each.
Scene Cube() {
  RawMesh m;
  const float o[3] = {0, 0, 0}, ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1};
  const float x1[3] = {1, 0, 0}, y1[3] = {0, 1, 0}, z1[3] = {0, 0, 1};
  const float mx[3] = {-1, 0, 0}, my[3] = {0, -1, 0}, mz[3] = {0, 0, -1};
  testing::AddQuad(m, o, ey, ez, 2, mx);
  testing::AddQuad(m, x1, ey, ez, 2, ex);
  testing::AddQuad(m, o, ex, ez, 2, my);
  testing::AddQuad(m, y1, ex, ez, 2, ey);
  testing::AddQuad(m, o, ex, ey, 2, mz);
  testing::AddQuad(m, z1, ex, ey, 2, ez);
  Result<Scene> scene = BuildScene(std::move(m), "cube", {}, nullptr);
  EXPECT_TRUE(scene.ok());
  return std::move(scene).value();
}

TEST(Texels, ACubesFacesHoldTheirOwnValuesRightUpToTheChartSeams) {
  // On a cube on a ground (so its transfer varies over each face), points a quarter of a texel
  // from a face's edge read the same as points in the middle of the face's texels: against the
  // traced truth, no worse than twice the face's overall error. An empty gutter texel pulled in by
  // the filter would make that edge error a quarter of the value or more.
  Scene cube = Cube();
  AddGroundPlane(cube, {.scale = 3, .cells = 4});
  TransferOptions o;
  o.rays = 256;
  Result<std::unique_ptr<testing::TracedScene>> traced = testing::Traced(std::move(cube), o);
  ASSERT_TRUE(traced.ok());
  const testing::TracedScene& s = *traced.value();
  Result<LightmapAtlas> atlas = MakeAtlas(s.scene, 128);
  ASSERT_TRUE(atlas.ok()) << atlas.status().message();
  EXPECT_EQ(atlas->charts, 7u);  // six faces and the ground
  TexelStats stats;
  const Lightmap map = BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, stats);
  std::vector<float> truth(s.ctx.stride()), sampled(s.ctx.stride()), weights(s.ctx.directions.size());
  double edge[2] = {0, 0}, inner[2] = {0, 0};
  for (size_t t = 0; t < s.scene.triangle_count(); ++t) {
    if (s.scene.object_id[s.scene.triangles[3 * t]] != 0) continue;
    for (uint64_t k = 0; k < 32; ++k) {
      // Along each edge of the triangle that is a face's edge (both ends on the cube's frame).
      for (int e = 0; e < 3; ++e) {
        const float* a = &s.scene.positions[3 * s.scene.triangles[3 * t + size_t(e)]];
        const float* b = &s.scene.positions[3 * s.scene.triangles[3 * t + size_t(e + 1) % 3]];
        int shared = 0;
        for (int axis = 0; axis < 3; ++axis) shared += (a[axis] == 0 || a[axis] == 1) && a[axis] == b[axis];
        if (shared < 2) continue;  // an edge inside a face
        const double u = (double(k) + 0.5) / 32;
        // A quarter texel into the triangle from the edge: in barycentrics, a quarter of a texel
        // over the opposite corner's distance in the map.
        const float* c = &atlas->corner_st[6 * t];
        const int ia = e, ib = (e + 1) % 3, ic = (e + 2) % 3;
        const double ex0 = c[2 * ib] - c[2 * ia], ey0 = c[2 * ib + 1] - c[2 * ia + 1];
        const double height =
            std::abs(ex0 * (c[2 * ic + 1] - c[2 * ia + 1]) - ey0 * (c[2 * ic] - c[2 * ia])) /
            std::sqrt(ex0 * ex0 + ey0 * ey0);
        const double w = 0.25 / map.size / height;
        for (int which = 0; which < 2; ++which) {
          const double into = which == 0 ? w : 0.5;
          float bary[3];
          bary[ic] = float(into);
          bary[ia] = float((1 - into) * (1 - u));
          bary[ib] = float((1 - into) * u);
          float position[3], normal[3], albedo[3];
          SurfaceAttributes(s.scene, t, bary, position, normal, albedo);
          PointTransfer(s.ctx, position, normal, albedo, truth.data(), weights);
          double p[2] = {0, 0};
          for (int q = 0; q < 3; ++q)
            for (int axis = 0; axis < 2; ++axis) p[axis] += bary[q] * c[2 * q + axis];
          SampleLightmap(map, p[0], p[1], sampled.data());
          double* sum = which == 0 ? edge : inner;
          for (size_t i = 0; i < s.ctx.stride(); ++i)
            sum[0] += double(truth[i] - sampled[i]) * double(truth[i] - sampled[i]),
                sum[1] += double(truth[i]) * truth[i];
        }
      }
    }
  }
  const double edge_error = std::sqrt(edge[0] / edge[1]), inner_error = std::sqrt(inner[0] / inner[1]);
  EXPECT_LT(edge_error, 2 * inner_error + 0.01) << "inner " << inner_error;
  EXPECT_LT(edge_error, 0.05);
}

TEST(Texels, SmoothSeamsAgreeOnBothSidesAndTheMapIsTheSameOnAnyThreadCount) {
  Result<std::unique_ptr<testing::TracedScene>> traced = testing::LoadTraced("builtin:sphere-on-plane", 128);
  ASSERT_TRUE(traced.ok());
  const testing::TracedScene& s = *traced.value();
  Result<LightmapAtlas> atlas = MakeAtlas(s.scene, 256);
  ASSERT_TRUE(atlas.ok()) << atlas.status().message();
  TexelStats one, two;
  Lightmap a, b;
  tbb::task_arena(1).execute([&] { a = BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, one); });
  tbb::task_arena(2).execute([&] { b = BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, two); });
  ASSERT_EQ(a.coeffs.size(), b.coeffs.size());
  EXPECT_EQ(0, std::memcmp(a.coeffs.data(), b.coeffs.data(), a.coeffs.size() * sizeof(float)));
  EXPECT_GT(one.seams.points, 100u);
  // Each side's filtered value is off the surface's true transfer by its interpolation error; the
  // two sides disagree by no more than two independent such errors would (sqrt 2 times one), plus
  // a margin. A seam artefact (a gutter read, a shifted chart) would be many times that.
  std::vector<SeamPoint> where;
  MeasureSeams(s.scene, atlas.value(), a, &where);
  ASSERT_EQ(where.size(), one.seams.points);
  std::vector<float> truth(s.ctx.stride()), sampled(s.ctx.stride()), weights(s.ctx.directions.size());
  double off = 0, values = 0;
  for (const SeamPoint& p : where)
    for (int side = 0; side < 2; ++side) {
      const uint32_t t = p.triangle[side];
      float position[3], normal[3], albedo[3];
      SurfaceAttributes(s.scene, t, p.barycentric[side], position, normal, albedo);
      PointTransfer(s.ctx, position, normal, albedo, truth.data(), weights);
      double st[2] = {0, 0};
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 2; ++k)
          st[k] += p.barycentric[side][c] * atlas->corner_st[6 * t + 2 * size_t(c) + size_t(k)];
      SampleLightmap(a, st[0], st[1], sampled.data());
      for (size_t i = 0; i < s.ctx.stride(); ++i)
        off += double(truth[i] - sampled[i]) * double(truth[i] - sampled[i]),
            values += double(truth[i]) * truth[i];
    }
  const double side_error = std::sqrt(off / values);
  EXPECT_LT(one.seams.relative_rms, 1.6 * side_error + 0.002);
}

TEST(Texels, AdaptiveSamplingTracesFewerTexelsForTheSameErrorAgainstTheConvergedTransfer) {
  // The plane under the hovering box at 256 x 256 and 256 rays: every texel traced, against blocks of
  // 8 traced at their corners and split where their midpoints disagree with the corners'
  // interpolation. The error that matters is against the converged transfer (8192 rays of another
  // rotation): there the 256-ray estimate's own noise is part of every texel's error, and
  // interpolating between traced corners costs nothing measurable.
  std::vector<float> st;
  Result<std::unique_ptr<testing::TracedScene>> traced = PlaneUnderBox(4, st, 256);
  ASSERT_TRUE(traced.ok());
  const testing::TracedScene& s = *traced.value();
  Result<LightmapAtlas> atlas = CheckInputLightmap(s.scene, st, 256);
  ASSERT_TRUE(atlas.ok());
  TransferOptions converged = s.ctx.options;
  converged.rays = 8192;
  converged.seed = 77;
  const TransferContext truth = MakeTransferContext(converged, s.scene, s.rays.get());
  TexelStats every, adaptive, budgeted;
  const Lightmap all = BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, every);
  const Lightmap some = BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, adaptive, {.tolerance = 0.02});
  const double all_error = LightmapError(truth, s.scene, atlas.value(), all, 2000);
  EXPECT_EQ(every.traced, every.samples);
  EXPECT_LT(adaptive.traced, every.traced / 2);
  EXPECT_LT(adaptive.rays, every.rays / 2);
  EXPECT_LT(LightmapError(truth, s.scene, atlas.value(), some, 2000), 1.05 * all_error);
  // Against the bake's own directions the interpolation shows: the adaptive map is further off.
  EXPECT_GT(LightmapError(s.ctx, s.scene, atlas.value(), some, 2000),
            LightmapError(s.ctx, s.scene, atlas.value(), all, 2000));
  // Traced texels hold exactly what tracing every texel gives them.
  size_t same = 0;
  for (size_t x = 0; x < all.state.size(); ++x)
    same += std::memcmp(all.texel(x), some.texel(x), all.stride() * sizeof(float)) == 0;
  EXPECT_GE(same, adaptive.traced);
  // A budget of an eighth of the texels is kept (to the planning's granularity; the blocks along the
  // map's far edges, whose corners lie past it, take half of it).
  const size_t budget = every.samples / 8;
  const Lightmap eighth =
      BakeTexels(s.ctx, s.scene, atlas.value(), {}, nullptr, budgeted, {.budget = budget});
  EXPECT_LE(budgeted.traced, budget + budget / 10);
  EXPECT_GT(budgeted.traced, budget / 2);
  EXPECT_LT(LightmapError(truth, s.scene, atlas.value(), eighth, 2000), 1.5 * all_error);
}

}  // namespace
}  // namespace prt
