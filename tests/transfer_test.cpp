// The transfer stage against analytic values, an independent brute-force visibility integral,
// the furnace test, light rotation and thread-count independence.
#include "pipeline/transfer/transfer.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/core/environment.h"
#include "pipeline/light.h"
#include "pipeline/measure.h"
#include "pipeline/transfer/matrix.h"
#include "prts/sh.h"
#include "tests/fixtures.h"

namespace prt {
namespace {

constexpr double kPi = std::numbers::pi;

TransferContext UnshadowedContext(int lmax, int rays) {
  TransferOptions o;
  o.lmax = lmax;
  o.rays = rays;
  o.mode = TransferMode::kUnshadowed;
  Scene empty;
  return MakeTransferContext(o, empty, nullptr);
}

// docs/METHOD.md's anchors: T_0 = pi Y00, T_2 = 2 pi/3 sqrt(3/4pi), T_6 = pi/4 sqrt(5/4pi); the rest 0.
TEST(Transfer, UnshadowedPlusZMatchesTheClampedCosineZonalCoefficients) {
  const TransferContext ctx = UnshadowedContext(4, 1 << 15);
  const float p[3] = {0, 0, 0}, n[3] = {0, 0, 1}, albedo[3] = {float(kPi), float(kPi), float(kPi)};
  std::vector<float> weights(ctx.directions.size()), t(25);
  PointTransfer(ctx, p, n, albedo, t.data(), weights);  // albedo pi: t = T
  EXPECT_NEAR(t[0], 0.886227, 2e-3);
  EXPECT_NEAR(t[2], 1.023327, 2e-3);
  EXPECT_NEAR(t[6], 0.495416, 2e-3);
  for (int i : {1, 3, 4, 5, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 21, 22, 23, 24})
    EXPECT_NEAR(t[i], 0.0, 3e-3) << i;  // m != 0, and l = 3 (odd l >= 3 vanish)
}

// Point values: these tests are about the transfer traced at the vertices.
Result<BakeResult> Bake(Scene scene, int lmax, int rays, TransferMode mode) {
  BakeOptions o;
  o.vertex_values = VertexValues::kPoint;
  o.transfer.lmax = lmax;
  o.transfer.rays = rays;
  o.transfer.mode = mode;
  return RunBake(std::move(scene), o);
}

TEST(Transfer, ConvexSphereShadowedEqualsUnshadowed) {
  Result<Scene> sphere = LoadScene("builtin:sphere");
  ASSERT_TRUE(sphere.ok());
  auto shadowed = Bake(sphere.value(), 3, 512, TransferMode::kShadowed);
  auto unshadowed = Bake(sphere.value(), 3, 512, TransferMode::kUnshadowed);
  ASSERT_TRUE(shadowed.ok() && unshadowed.ok());
  EXPECT_GT(shadowed->rays_cast, 0u);
  double worst = 0;
  for (size_t i = 0; i < shadowed->transfer.coeffs.size(); ++i)
    worst = std::max(worst, double(std::abs(shadowed->transfer.coeffs[i] - unshadowed->transfer.coeffs[i])));
  EXPECT_LT(worst, 1e-6);
}

TEST(Transfer, FurnaceConvexWhiteSphereUnderUnitLightIsOne) {
  Result<Scene> sphere = LoadScene("builtin:sphere");
  ASSERT_TRUE(sphere.ok());
  for (float& a : sphere->albedo) a = 1.0f;
  auto bake = Bake(sphere.value(), 3, 1024, TransferMode::kShadowed);
  ASSERT_TRUE(bake.ok());
  const ShLight light = ProjectEnvironment(ConstantEnvironment(1.0f), 3);
  for (size_t v = 0; v < bake->scene.vertex_count(); ++v) {
    const auto l = ExitRadiance(light, bake->transfer.vertex(v), bake->transfer.channels);
    for (float c : l) ASSERT_NEAR(c, 1.0, 5e-3) << "vertex " << v;
  }
}

// A ground far larger than a floating square slab [-w,w] x [h, h+0.1] x [-w,w] above it, all as
// simple quads.
Result<Scene> SlabOverGround(float w, float h) {
  RawMesh m;
  const auto quad = [&](std::array<float, 12> c) {
    const uint32_t base = uint32_t(m.positions.size() / 3);
    m.positions.insert(m.positions.end(), c.begin(), c.end());
    m.corner_position.insert(m.corner_position.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
  };
  const float top = h + 0.1f;
  quad({-5, 0, -5, -5, 0, 5, 5, 0, 5, 5, 0, -5});
  quad({-w, h, -w, w, h, -w, w, h, w, -w, h, w});          // bottom (faces down)
  quad({-w, top, -w, -w, top, w, w, top, w, w, top, -w});  // top
  quad({-w, h, -w, -w, top, -w, w, top, -w, w, h, -w});
  quad({-w, h, w, w, h, w, w, top, w, -w, top, w});
  quad({-w, h, -w, -w, h, w, -w, top, w, -w, top, -w});
  quad({w, h, -w, w, top, -w, w, top, w, w, h, w});
  return BuildScene(m, "test", {}, nullptr);
}

// SlabOverGround(w, h) traced at lmax 2 with 16,384 rays per vertex.
Result<std::unique_ptr<testing::TracedScene>> TracedSlab(float w, float h) {
  PRT_ASSIGN_OR_RETURN(Scene scene, SlabOverGround(w, h));
  TransferOptions o;
  o.lmax = 2;
  o.rays = 1 << 14;
  return testing::Traced(std::move(scene), o);
}

// Calls f(dx, dy, dz, solid_angle, blocked) over a fine grid of the upper hemisphere about +y, with
// `blocked` whether the direction from the origin meets the bottom of SlabOverGround(w, h):
// occlusion found analytically, no Embree, no direction set.
template <typename F>
void ForEachDirectionUnderTheSlab(float w, float h, F&& f) {
  const int grid = 1500;
  for (int j = 0; j < grid; ++j) {
    const double t0 = kPi / 2 * j / grid, t1 = kPi / 2 * (j + 1) / grid, theta = 0.5 * (t0 + t1);
    const double solid = (std::cos(t0) - std::cos(t1)) * 2 * kPi / (4 * grid);
    for (int i = 0; i < 4 * grid; ++i) {
      const double phi = 2 * kPi * (i + 0.5) / (4 * grid);
      const double dx = std::sin(theta) * std::cos(phi), dy = std::cos(theta),
                   dz = std::sin(theta) * std::sin(phi);
      const double hx = dx / dy * h, hz = dz / dy * h;  // where the ray meets the plane y = h
      f(dx, dy, dz, solid, std::abs(hx) <= w && std::abs(hz) <= w);
    }
  }
}

// A point at the origin (normal +y) under the slab, against the brute-force visibility integral.
TEST(Transfer, PointUnderABoxMatchesABruteForceVisibilityIntegral) {
  const float w = 0.5f, h = 0.4f;
  auto slab = TracedSlab(w, h);
  ASSERT_TRUE(slab.ok()) << slab.status().message();
  const TransferContext& ctx = slab.value()->ctx;
  const float p[3] = {0, 0, 0}, n[3] = {0, 1, 0}, albedo[3] = {float(kPi), float(kPi), float(kPi)};
  std::vector<float> weights(ctx.directions.size()), open(9), covered(9);
  PointTransfer(ctx, p, n, albedo, covered.data(), weights);
  const float far_point[3] = {3, 0, 3};
  PointTransfer(ctx, far_point, n, albedo, open.data(), weights);

  double ref_open[9] = {}, ref_covered[9] = {}, y[9];
  ForEachDirectionUnderTheSlab(w, h, [&](double dx, double dy, double dz, double solid, bool blocked) {
    EvalSh(2, dx, dy, dz, y);
    for (int k = 0; k < 9; ++k) {
      ref_open[k] += solid * dy * y[k];
      if (!blocked) ref_covered[k] += solid * dy * y[k];
    }
  });
  EXPECT_NEAR(open[0], ref_open[0], 3e-3);
  EXPECT_NEAR(covered[0], ref_covered[0], 5e-3);
  EXPECT_NEAR(covered[0] / open[0], ref_covered[0] / ref_open[0], 5e-3);
  EXPECT_LT(covered[0], 0.6 * open[0]);  // the box really does darken it
  for (int k = 1; k < 9; ++k) EXPECT_NEAR(covered[k], ref_covered[k], 6e-3) << k;
}

// Lighting the scene with the light turned by R equals lighting the scene turned by R^-1.
TEST(Transfer, RotatingTheLightEqualsRotatingTheSceneInversely) {
  Result<Scene> scene = LoadScene("builtin:sphere-on-plane");
  ASSERT_TRUE(scene.ok());
  const Mat3 r = RotationYawPitch(50, 20), inverse = Transpose(r);
  Scene turned = scene.value();
  for (size_t v = 0; v < turned.vertex_count(); ++v) {
    for (std::vector<float>* a : {&turned.positions, &turned.normals}) {
      const auto q = Apply(inverse, {(*a)[3 * v], (*a)[3 * v + 1], (*a)[3 * v + 2]});
      for (int c = 0; c < 3; ++c) (*a)[3 * v + c] = float(q[c]);
    }
  }
  auto base = Bake(scene.value(), 3, 4096, TransferMode::kShadowed);
  auto moved = Bake(turned, 3, 4096, TransferMode::kShadowed);
  ASSERT_TRUE(base.ok() && moved.ok());
  const ShLight light = ProjectEnvironment(ProceduralSky(), 3);
  const ShLight rotated = RotateLight(light, r);
  double peak = 0, worst = 0;
  for (size_t v = 0; v < base->scene.vertex_count(); ++v) {
    const auto a = ExitRadiance(rotated, base->transfer.vertex(v), 1);
    const auto b = ExitRadiance(light, moved->transfer.vertex(v), 1);
    for (int c = 0; c < 3; ++c) {
      peak = std::max(peak, double(std::abs(a[c])));
      worst = std::max(worst, double(std::abs(a[c] - b[c])));
    }
  }
  EXPECT_GT(peak, 0.1);
  EXPECT_LT(worst, 0.02 * peak);  // Monte Carlo noise only: the direction set is fixed in the world
}

TEST(RayScene, PacketQueriesAnswerLikeSingleRays) {
  // Rays from the plane and the box at every angle, many grazing or starting at the contact line:
  // each lane of an 8-ray packet must get exactly the single query's answer.
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  auto rays = RayScene::Build(scene->positions, scene->triangles);
  ASSERT_TRUE(rays.ok());
  const DirectionSet d = MakeDirectionSet(256, 0, 5);
  const float offset = kRayOffsetScale * ComputeBounds(scene->positions).diagonal();
  size_t tested = 0, hits = 0;
  for (size_t v0 = 0; v0 + 8 <= scene->vertex_count(); v0 += 8)
    for (size_t j = 0; j < d.size(); ++j) {
      float origin[3][8], dir[3][8];
      bool active[8], packet[8];
      for (int i = 0; i < 8; ++i) {
        const float* p = &scene->positions[3 * (v0 + i)];
        const float* n = &scene->normals[3 * (v0 + i)];
        for (int a = 0; a < 3; ++a) origin[a][i] = p[a] + offset * n[a];
        dir[0][i] = d.x[j], dir[1][i] = d.y[j], dir[2][i] = d.z[j];
        active[i] = (i + j) % 5 != 0;  // some lanes off
      }
      rays.value()->Occluded8(active, origin, dir, 0.0f, packet);
      for (int i = 0; i < 8; ++i) {
        if (!active[i]) {
          EXPECT_FALSE(packet[i]);
          continue;
        }
        const float o[3] = {origin[0][i], origin[1][i], origin[2][i]},
                    w[3] = {dir[0][i], dir[1][i], dir[2][i]};
        const bool single = rays.value()->Occluded(o, w, 0.0f);
        ASSERT_EQ(packet[i], single) << "vertex " << v0 + i << " direction " << j;
        ++tested;
        hits += single;
      }
    }
  EXPECT_GT(tested, 10000u);
  EXPECT_GT(hits, tested / 10) << "the test must include occluded rays";
  EXPECT_LT(hits, tested) << "and unoccluded ones";
}

TEST(Transfer, PacketedStageEqualsPointTransferBitForBit) {
  // The stage traces 8 vertices per packet; PointTransfer (used by refinement, measurement and
  // reference renders) traces one ray at a time. They must agree exactly.
  Result<Scene> scene = LoadScene("builtin:sphere-on-plane");
  ASSERT_TRUE(scene.ok());
  auto rays = RayScene::Build(scene->positions, scene->triangles);
  ASSERT_TRUE(rays.ok());
  TransferOptions o;
  o.rays = 128;
  const TransferContext ctx = MakeTransferContext(o, scene.value(), rays.value().get());
  Transfer transfer;
  const size_t cast = ComputeTransfer(ctx, scene.value(), 0, transfer);
  std::vector<float> weights(ctx.directions.size()), one(transfer.stride());
  size_t single_cast = 0;
  const PointSectors sectors = VertexSectors(scene.value(), 0, ctx.ray_offset);
  for (size_t v = 0; v < scene->vertex_count(); ++v) {
    single_cast += PointTransfer(ctx, &scene->positions[3 * v], &scene->normals[3 * v], &scene->albedo[3 * v],
                                 one.data(), weights, ViewOf(sectors, v));
    ASSERT_EQ(std::memcmp(one.data(), transfer.vertex(v), 4 * one.size()), 0) << "vertex " << v;
  }
  EXPECT_EQ(cast, single_cast);
  // A later start (as when extending a transfer) gives the same values for the vertices it covers.
  Transfer tail = transfer;
  std::fill(tail.coeffs.begin() + 13 * tail.stride(), tail.coeffs.end(), 0.0f);
  ComputeTransfer(ctx, scene.value(), 13, tail);
  EXPECT_EQ(tail.coeffs, transfer.coeffs);
}

// SpatialOrder is a permutation that walks a line in order however its points arrive, and a batch
// traced in any order gives each point the same bits: packets are grouped by it, not by the batch.
TEST(Transfer, SpatialOrderIsAPermutationAndTheBatchOrderDoesNotMatter) {
  std::vector<float> line;
  for (int i = 99; i >= 0; --i) line.insert(line.end(), {float(i), 0.5f, -2.0f});  // given backwards
  const std::vector<uint32_t> order = SpatialOrder(line);
  ASSERT_EQ(order.size(), 100u);
  for (size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], 99 - i) << "position " << i;
  Result<Scene> scene = LoadScene("builtin:sphere-on-plane");
  ASSERT_TRUE(scene.ok());
  std::vector<uint32_t> all = SpatialOrder(scene->positions);
  std::vector<uint32_t> sorted = all;
  std::sort(sorted.begin(), sorted.end());
  for (size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
  auto rays = RayScene::Build(scene->positions, scene->triangles);
  ASSERT_TRUE(rays.ok());
  TransferOptions o;
  o.rays = 64;
  const TransferContext ctx = MakeTransferContext(o, scene.value(), rays.value().get());
  const size_t n = scene->vertex_count(),
               stride = size_t(ctx.channels) * size_t(ctx.directions.coeff_count());
  std::vector<float> in_order(n * stride), shuffled(n * stride);
  TracePoints(ctx, {scene->positions, scene->normals}, scene->albedo, in_order.data());
  ASSERT_NE(n % 7919, 0u);  // 7919 is prime, so i -> 7919 i mod n permutes [0, n)
  std::vector<uint32_t> permutation(n);
  for (size_t i = 0; i < n; ++i) permutation[i] = uint32_t((i * 7919) % n);
  std::vector<float> p(3 * n), nn(3 * n), a(3 * n);
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      p[3 * i + c] = scene->positions[3 * permutation[i] + c];
      nn[3 * i + c] = scene->normals[3 * permutation[i] + c];
      a[3 * i + c] = scene->albedo[3 * permutation[i] + c];
    }
  TracePoints(ctx, {p, nn}, a, shuffled.data());
  for (size_t i = 0; i < n; ++i)
    ASSERT_EQ(std::memcmp(&shuffled[i * stride], &in_order[permutation[i] * stride], 4 * stride), 0)
        << "point " << i;
}

TEST(Transfer, OneAndTwoThreadsGiveIdenticalBytes) {
  Result<Scene> scene = LoadScene("builtin:sphere-on-plane");
  ASSERT_TRUE(scene.ok());
  std::vector<float> results[2];
  for (int threads : {1, 2}) {
    tbb::task_arena arena(threads);
    arena.execute([&] {
      auto bake = Bake(scene.value(), 3, 256, TransferMode::kShadowed);
      ASSERT_TRUE(bake.ok());
      results[threads - 1] = bake->transfer.coeffs;
    });
  }
  ASSERT_EQ(results[0].size(), results[1].size());
  EXPECT_EQ(0, std::memcmp(results[0].data(), results[1].data(), results[0].size() * sizeof(float)));
}

TEST(Transfer, OpenFlatRegionHasIdenticalTransferEverywhere) {
  // A lone 8 x 8 grid: nothing occludes it, so the shared direction set must give every vertex the
  // same bits (the property refinement relies on to leave open regions alone).
  RawMesh m;
  const int cells = 8;
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i) m.positions.insert(m.positions.end(), {float(i), 0.0f, float(j)});
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      const uint32_t a = uint32_t(j * (cells + 1) + i), b = a + 1, c = a + cells + 1, d = c + 1;
      m.corner_position.insert(m.corner_position.end(), {a, c, d, a, d, b});
    }
  Result<Scene> plane = BuildScene(m, "plane", {}, nullptr);
  ASSERT_TRUE(plane.ok());
  auto bake = Bake(plane.value(), 3, 512, TransferMode::kShadowed);
  ASSERT_TRUE(bake.ok());
  const Transfer& t = bake->transfer;
  for (size_t v = 1; v < bake->scene.vertex_count(); ++v)
    ASSERT_EQ(0, std::memcmp(t.vertex(v), t.vertex(0), t.stride() * sizeof(float))) << v;
}

// Contact: a vertex's value is the limit from its own faces, never the black of an origin on the
// surface it stands on (transfer.h).

// The t0 of every vertex at `where` (within 1e-6) whose normal is `normal`.
std::vector<float> T0At(const BakeResult& b, const float where[3], const float normal[3]) {
  std::vector<float> out;
  for (size_t v = 0; v < b.scene.vertex_count(); ++v) {
    const float* p = &b.scene.positions[3 * v];
    const float* n = &b.scene.normals[3 * v];
    bool match = true;
    for (int a = 0; a < 3; ++a) match &= std::isnan(where[a]) || std::abs(p[a] - where[a]) < 1e-6f;
    for (int a = 0; a < 3; ++a) match &= std::abs(n[a] - normal[a]) < 1e-6f;
    if (match) out.push_back(b.transfer.vertex(v)[0]);
  }
  return out;
}

constexpr float kY0 = 0.28209479f;

TEST(Contact, AWallsBottomVerticesSeeTheUpperHalfOfTheirHemisphere) {
  // The box of builtin:box-on-plane stands on the ground: its walls' bottom rows (y = 0) see the
  // upper half of their hemisphere, t0 = rho Y0 / 2 with rho = 0.8, which an origin on the ground
  // would make 0.
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  auto bake = Bake(scene.value(), 3, 1024, TransferMode::kShadowed);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const float bottom[3] = {NAN, 0, NAN}, front[3] = {0, 0, 1}, side[3] = {1, 0, 0};
  size_t checked = 0;
  for (const float* normal : {front, side}) {
    const std::vector<float> t0 = T0At(bake.value(), bottom, normal);
    ASSERT_EQ(t0.size(), 3u);  // the corners and the middle of the bottom row
    for (float t : t0) EXPECT_NEAR(t, 0.8f * kY0 / 2, 0.02f * 0.8f * kY0 / 2) << "wall bottom vertex";
    checked += t0.size();
  }
  EXPECT_EQ(checked, 6u);
}

TEST(Contact, AWallVertexInACornerKeepsAQuarterOfItsHemisphere) {
  // Floor y = 0, walls x = 0 and z = 0, all 20 x 20: a wall vertex where the three meet sees only
  // the quadrant away from both others, t0 = rho Y0 / 4, for either wall.
  RawMesh m;
  const float o[3] = {0, 0, 0}, x[3] = {20, 0, 0}, y[3] = {0, 20, 0}, z[3] = {0, 0, 20};
  const float up[3] = {0, 1, 0}, px[3] = {1, 0, 0}, pz[3] = {0, 0, 1};
  testing::AddQuad(m, o, x, z, 8, up);
  testing::AddQuad(m, o, y, z, 8, px);
  testing::AddQuad(m, o, x, y, 8, pz);
  Result<Scene> scene = BuildScene(m, "corner", {}, nullptr);
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  for (float& a : scene->albedo) a = 1.0f;
  auto bake = Bake(scene.value(), 3, 2048, TransferMode::kShadowed);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  for (const float* normal : {px, pz}) {
    const std::vector<float> corner = T0At(bake.value(), o, normal);
    ASSERT_EQ(corner.size(), 1u);
    EXPECT_NEAR(corner[0], kY0 / 4, 0.03f * kY0 / 4);
  }
}

TEST(Contact, TheRoomsCornerVerticesHoldTheLimitFromTheirFaces) {
  // builtin:room is lit through its open front only. At every vertex where two of its surfaces
  // meet (with origins on the surface they touch, these were black), the value must be the limit
  // from its own faces: checked against an independent estimate, the angle-weighted mean of the
  // transfer traced at points 1% of the room's size inside each of its faces.
  Result<Scene> scene = LoadScene("builtin:room");
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  auto bake = Bake(scene.value(), 3, 1024, TransferMode::kShadowed);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const Scene& s = bake->scene;
  const Transfer& t = bake->transfer;
  const TransferContext& ctx = bake->context;
  std::vector<float> weights(ctx.directions.size()), inside(t.stride());
  size_t corners = 0, lit = 0;
  for (size_t v = 0; v < s.vertex_count(); ++v) {
    const float* p = &s.positions[3 * v];
    if ((std::abs(p[0]) == 1) + (p[1] == 0 || p[1] == 2) + (p[2] == -1) < 2) continue;
    ++corners;
    double limit = 0, total_angle = 0;
    for (size_t f = 0; f < s.triangle_count(); ++f)
      for (int k = 0; k < 3; ++k) {
        if (s.triangles[3 * f + k] != v) continue;
        const float* b = &s.positions[3 * size_t(s.triangles[3 * f + (k + 1) % 3])];
        const float* c = &s.positions[3 * size_t(s.triangles[3 * f + (k + 2) % 3])];
        float q[3], d[3], len = 0;
        for (int a = 0; a < 3; ++a) d[a] = (b[a] + c[a]) / 2 - p[a], len += d[a] * d[a];
        for (int a = 0; a < 3; ++a) q[a] = p[a] + 0.02f * d[a] / std::sqrt(len);
        double e1 = 0, e2 = 0, dot = 0;
        for (int a = 0; a < 3; ++a)
          e1 += (b[a] - p[a]) * (b[a] - p[a]), e2 += (c[a] - p[a]) * (c[a] - p[a]),
              dot += (b[a] - p[a]) * (c[a] - p[a]);
        const double angle = std::acos(dot / std::sqrt(e1 * e2));
        PointTransfer(ctx, q, &s.normals[3 * v], &s.albedo[3 * v], inside.data(), weights);
        limit += angle * inside[0];
        total_angle += angle;
      }
    limit /= total_angle;
    const float got = t.vertex(v)[0];  // red t0
    lit += got > 0;
    EXPECT_NEAR(got, limit, 0.1 * limit + 0.002)
        << s.object_names[s.object_id[v]] << " vertex at " << p[0] << ", " << p[1] << ", " << p[2];
  }
  EXPECT_GE(corners, 5 * 8u);  // every wall's edges on the others
  EXPECT_GE(lit, corners * 9 / 10);
}

TEST(Contact, ALoneConvexObjectIsUnchanged) {
  // Nothing but its own surface: the furnace stays exact with the origins moved into the faces,
  // and shadowed equals unshadowed bit for bit.
  Result<Scene> sphere = LoadScene("builtin:sphere");
  ASSERT_TRUE(sphere.ok()) << sphere.status().message();
  auto shadowed = Bake(sphere.value(), 3, 512, TransferMode::kShadowed);
  auto unshadowed = Bake(sphere.value(), 3, 512, TransferMode::kUnshadowed);
  ASSERT_TRUE(shadowed.ok() && unshadowed.ok());
  EXPECT_EQ(shadowed->transfer.coeffs, unshadowed->transfer.coeffs);
}

TEST(Contact, RefinementsNewVerticesAndSamplesOnAContactLineAreNotBlack) {
  // Refined far enough, the box's walls gain bottom vertices made by splits: traced as new
  // vertices (uniform) or taken from midpoint samples (sampled), each from its edge's faces, so
  // each keeps the half value.
  for (bool uniform : {true, false}) {
    Result<Scene> scene = LoadScene("builtin:box-on-plane");
    ASSERT_TRUE(scene.ok()) << scene.status().message();
    BakeOptions o = DefaultBakeOptions(1024, 20000);
    o.vertex_values = VertexValues::kPoint;
    o.refine->uniform = uniform;
    auto bake = RunBake(std::move(scene).value(), o);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    const float bottom[3] = {NAN, 0, NAN}, front[3] = {0, 0, 1};
    std::vector<float> t0 = T0At(bake.value(), bottom, front);
    ASSERT_GT(t0.size(), 3u) << "refinement added vertices on the contact line";
    for (float t : t0)
      EXPECT_NEAR(t, 0.8f * kY0 / 2, 0.03f * 0.8f * kY0 / 2) << (uniform ? "uniform" : "sampled");
  }
}

// The halves' difference is what two contexts holding only the even- and only the odd-numbered
// directions (each weighted twice, each ray from the sector its own index picks) give one ray at a
// time; the transfer beside it keeps TracePoints' bits.
TEST(Transfer, HalvesAreTheEvenAndOddDirectionsTracedApart) {
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  auto rays = RayScene::Build(scene->positions, scene->triangles);
  ASSERT_TRUE(rays.ok());
  TransferOptions o;
  o.rays = 64;
  const TransferContext ctx = MakeTransferContext(o, scene.value(), rays.value().get());
  const size_t n = scene->vertex_count(), stride = ctx.stride();
  const PointSectors sectors = VertexSectors(scene.value(), 0, ctx.ray_offset);
  std::vector<float> plain(n * stride), both(2 * n * stride);
  TracePoints(ctx, {scene->positions, scene->normals, &sectors}, scene->albedo, plain.data());
  TracePointsWithHalves(ctx, {scene->positions, scene->normals, &sectors}, scene->albedo, both.data());
  TransferContext half[2] = {ctx, ctx};
  for (int parity = 0; parity < 2; ++parity) {
    DirectionSet& d = half[parity].directions;
    d = {};
    d.lmax = ctx.directions.lmax;
    d.weight = 2 * ctx.directions.weight;
    half[parity].sector_u.clear();
    for (size_t j = size_t(parity); j < ctx.directions.size(); j += 2) {
      d.x.push_back(ctx.directions.x[j]), d.y.push_back(ctx.directions.y[j]),
          d.z.push_back(ctx.directions.z[j]);
      const size_t k = size_t(d.coeff_count());
      d.sh.insert(d.sh.end(), &ctx.directions.sh[j * k], &ctx.directions.sh[(j + 1) * k]);
      half[parity].sector_u.push_back(ctx.sector_u[j]);
    }
  }
  double largest = 0, worst = 0, differing = 0;
  for (size_t v = 0; v < n; ++v) {
    ASSERT_EQ(std::memcmp(&both[2 * v * stride], &plain[v * stride], 4 * stride), 0) << "vertex " << v;
    std::vector<float> a(stride), b(stride), weights(half[0].directions.size());
    PointTransfer(half[0], &scene->positions[3 * v], &scene->normals[3 * v], &scene->albedo[3 * v], a.data(),
                  weights, ViewOf(sectors, v));
    PointTransfer(half[1], &scene->positions[3 * v], &scene->normals[3 * v], &scene->albedo[3 * v], b.data(),
                  weights, ViewOf(sectors, v));
    for (size_t q = 0; q < stride; ++q) {
      largest = std::max(largest, double(std::abs(a[q])));
      worst = std::max(worst, std::abs(double(a[q] - b[q]) - both[(2 * v + 1) * stride + q]));
      differing += a[q] != b[q];
    }
  }
  EXPECT_GT(differing, 0);  // the halves do disagree: the test compares something
  EXPECT_LT(worst, 1e-5 * largest);
}

// kHalvesToNoise times the halves' RMS difference predicts the RMS distance of the vertices' transfer
// from a converged one (traced with 64 times the rays), within the spread docs/BENCHMARKS.md measures.
TEST(Transfer, HalvesPredictTheDistanceFromTheConvergedTransfer) {
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  auto rays = RayScene::Build(scene->positions, scene->triangles);
  ASSERT_TRUE(rays.ok());
  const PointSectors sectors =
      VertexSectors(scene.value(), 0, MakeTransferContext({}, scene.value(), rays->get()).ray_offset);
  const size_t n = scene->vertex_count();
  for (const int count : {128, 512}) {
    TransferOptions o;
    o.rays = count;
    const TransferContext ctx = MakeTransferContext(o, scene.value(), rays->get());
    o.rays = 64 * count;
    o.seed = 2;  // converged, so any set will do: a different one keeps its error independent
    const TransferContext converged = MakeTransferContext(o, scene.value(), rays->get());
    const size_t stride = ctx.stride();
    std::vector<float> both(2 * n * stride), truth(n * stride);
    TracePointsWithHalves(ctx, {scene->positions, scene->normals, &sectors}, scene->albedo, both.data());
    TracePoints(converged, {scene->positions, scene->normals, &sectors}, scene->albedo, truth.data());
    double actual = 0, halves = 0;
    for (size_t v = 0; v < n; ++v)
      for (size_t q = 0; q < stride; ++q) {
        actual += std::pow(double(both[2 * v * stride + q]) - truth[v * stride + q], 2);
        halves += std::pow(double(both[(2 * v + 1) * stride + q]), 2);
      }
    const double predicted = kHalvesToNoise * std::sqrt(halves), measured = std::sqrt(actual);
    EXPECT_GT(predicted, 0.6 * measured) << count << " rays";
    EXPECT_LT(predicted, 1.6 * measured) << count << " rays";
  }
}

// The transfer matrix under the slab against c I + (1 - c) (integral of Y Y^T over the open
// directions) - c (the same over the blocked ones), c the open share of the hemisphere, all found
// analytically; the slab's top sees nothing and gets the identity exactly, as an unshadowed bake does.
TEST(Matrix, PointUnderABoxMatchesTheOpenAndBlockedIntegrals) {
  const float w = 0.5f, h = 0.4f;
  auto slab = TracedSlab(w, h);
  ASSERT_TRUE(slab.ok()) << slab.status().message();
  const TransferContext& ctx = slab.value()->ctx;
  const float p[3] = {0, 0, 0}, n[3] = {0, 1, 0}, on_top[3] = {0, h + 0.1f, 0};
  std::vector<float> covered(MatrixStride(ctx)), open(MatrixStride(ctx)), unshadowed(MatrixStride(ctx));
  PointMatrix(ctx, p, n, covered.data());
  EXPECT_GT(PointMatrix(ctx, on_top, n, open.data()), 0u);  // rays cast, none blocked
  EXPECT_EQ(PointMatrix(UnshadowedContext(2, 1 << 10), p, n, unshadowed.data()), 0u);
  double blocked[9][9] = {}, visible[9][9] = {}, blocked_solid = 0, y[9];
  ForEachDirectionUnderTheSlab(w, h, [&](double dx, double dy, double dz, double solid, bool hit) {
    EvalSh(2, dx, dy, dz, y);
    blocked_solid += hit ? solid : 0;
    for (int a = 0; a < 9; ++a)
      for (int b = 0; b < 9; ++b) (hit ? blocked : visible)[a][b] += solid * y[a] * y[b];
  });
  const double c = 1 - blocked_solid / (2 * kPi);
  EXPECT_NEAR(covered[0], c, 5e-3);  // the DC entry is the open share
  EXPECT_LT(c, 0.8);                 // the slab blocks a real share of the sky
  for (size_t a = 0; a < 9; ++a)
    for (size_t b = a; b < 9; ++b) {
      const float identity = a == b ? 1.0f : 0.0f;
      EXPECT_NEAR(covered[PackedIndex(a, b, 9)], c * identity + (1 - c) * visible[a][b] - c * blocked[a][b],
                  5e-3)
          << a << "," << b;
      EXPECT_EQ(open[PackedIndex(a, b, 9)], identity) << a << "," << b;
      EXPECT_EQ(unshadowed[PackedIndex(a, b, 9)], identity) << a << "," << b;
    }
}

// The diffuse transfer and the matrix from the same rays, related exactly. With H the sum over the
// directions above the horizon of w Y Y^T and c = M_00 (the open share), the blocked directions'
// sum is B = c I + (1 - c) H - M. With n.w written in band 1, n.w = (4 pi / 3) sum_m Y_1m(n) Y_1m(w),
// the blocked rays' cosine-weighted sum is B's band-1 rows, so
// t_k = u_k - (1 / pi) (4 pi / 3) sum_m Y_1m(n) B_{1m,k}, u the unoccluded transfer.
TEST(Matrix, AgreesWithTheDiffuseTransferOnTheSameRays) {
  auto traced = testing::LoadTraced("builtin:box-on-plane", 512);
  ASSERT_TRUE(traced.ok()) << traced.status().message();
  const Scene& mesh = traced.value()->scene;
  TransferContext& ctx = traced.value()->ctx;
  ctx.receiver_albedo = false;
  Transfer transfer;
  ComputeTransfer(ctx, mesh, 0, transfer);
  std::vector<float> matrices;
  ComputeMatrices(ctx, mesh, 0, matrices);
  const DirectionSet& d = ctx.directions;
  const size_t k = size_t(d.coeff_count()), stride = MatrixStride(ctx);
  size_t occluded_vertices = 0;
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    const float* n = &mesh.normals[3 * v];
    const float* m = &matrices[v * stride];
    const double c = m[0];
    double y1[16];
    EvalSh(1, n[0], n[1], n[2], y1);
    occluded_vertices += c < 0.999;
    for (size_t q = 0; q < k; ++q) {
      double open = 0, above[4] = {};
      for (size_t j = 0; j < d.size(); ++j) {
        const float cosine = n[0] * d.x[j] + n[1] * d.y[j] + n[2] * d.z[j];
        if (!(cosine > 0)) continue;
        open += double(cosine) * d.sh[j * k + q];
        for (size_t r = 1; r <= 3; ++r) above[r] += d.weight * d.sh[j * k + r] * d.sh[j * k + q];
      }
      open *= d.weight / kPi;
      double blocked = 0;
      for (size_t r = 1; r <= 3; ++r)
        blocked += y1[r] * ((r == q ? c : 0.0) + (1 - c) * above[r] -
                            m[PackedIndex(std::min(r, q), std::max(r, q), k)]);
      EXPECT_NEAR(transfer.vertex(v)[q], open - 4.0 / 3.0 * blocked, 2e-5) << "vertex " << v << " k " << q;
    }
  }
  EXPECT_GT(occluded_vertices, 20u);
}

// The packet stage and the one-ray path agree bit for bit, for any start and thread count.
TEST(Matrix, PacketsEqualOneRayAtATimeBitForBit) {
  auto traced = testing::LoadTraced("builtin:box-on-plane", 128);
  ASSERT_TRUE(traced.ok()) << traced.status().message();
  const Scene& mesh = traced.value()->scene;
  const TransferContext& ctx = traced.value()->ctx;
  std::vector<float> matrices, one(MatrixStride(ctx)), tail, single;
  const size_t cast = ComputeMatrices(ctx, mesh, 0, matrices);
  size_t single_cast = 0;
  const PointSectors sectors = VertexSectors(mesh, 0, ctx.ray_offset);
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    single_cast +=
        PointMatrix(ctx, &mesh.positions[3 * v], &mesh.normals[3 * v], one.data(), ViewOf(sectors, v));
    ASSERT_EQ(std::memcmp(one.data(), &matrices[v * one.size()], 4 * one.size()), 0) << "vertex " << v;
  }
  EXPECT_EQ(cast, single_cast);
  tail = matrices;
  std::fill(tail.begin() + 13 * ptrdiff_t(one.size()), tail.end(), 0.0f);
  ComputeMatrices(ctx, mesh, 13, tail);
  EXPECT_EQ(tail, matrices);
  tbb::task_arena one_thread(1);
  one_thread.execute([&] { ComputeMatrices(ctx, mesh, 0, single); });
  EXPECT_EQ(single, matrices);
}

// One set of rays for both: the transfer's bits and the matrices' bits, and the rays of one of them.
TEST(Matrix, TransferAndMatricesOnOneSetOfRaysAreEachAloneBitForBit) {
  auto traced = testing::LoadTraced("builtin:box-on-plane", 128);
  ASSERT_TRUE(traced.ok()) << traced.status().message();
  const Scene& mesh = traced.value()->scene;
  const TransferContext& ctx = traced.value()->ctx;
  Transfer transfer, both_transfer;
  std::vector<float> matrices, both_matrices;
  const size_t transfer_rays = ComputeTransfer(ctx, mesh, 0, transfer);
  const size_t matrix_rays = ComputeMatrices(ctx, mesh, 0, matrices);
  EXPECT_EQ(ComputeTransferAndMatrices(ctx, mesh, 0, both_transfer, both_matrices), transfer_rays);
  EXPECT_EQ(transfer_rays, matrix_rays);
  EXPECT_EQ(both_transfer.coeffs, transfer.coeffs);
  EXPECT_EQ(both_matrices, matrices);
}

}  // namespace
}  // namespace prt
