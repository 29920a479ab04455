// Interreflected transfer: the integrating sphere's closed form, energy, colour bleeding, back
// faces, and the same bits for any thread count.
#include "pipeline/transfer/bounce.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "pipeline/bake.h"
#include "pipeline/transfer/matrix.h"
#include "prts/sh.h"
#include "tests/fixtures.h"

namespace prt {
namespace {

// t_0 of exit radiance L under a constant environment of radiance 1: L = sqrt(4 pi) t_0.
double Radiance(const Transfer& t, size_t v, int channel = 0) {
  return std::sqrt(4 * std::numbers::pi) * t.vertex(v)[size_t(channel) * size_t(t.coeff_count())];
}

Result<BakeResult> Bake(const std::string& source, int rays, float grey = -1) {
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene(source));
  if (grey >= 0) std::fill(scene.albedo.begin(), scene.albedo.end(), grey);
  BakeOptions o = DefaultBakeOptions(rays);
  o.transfer.lmax = 1;
  o.vertex_values = VertexValues::kPoint;
  return RunBake(std::move(scene), o);
}

// Inside a sphere of albedo rho with an opening of area fraction f under a constant environment
// of radiance 1, every wall point sees the opening with form factor f, so after k bounces
//   L_k = rho f sum_{j=0..k} (rho (1 - f))^j.
// The noise is the shared direction set's: from a wall vertex the opening is a small target (a
// few dozen of 512 directions), so the direct term (k = 0, exact too) deviates per vertex. Its
// RMS relative deviation sigma_0 is measured here; every vertex must be within 1 % + 4 sigma_0 at
// every k, and the mean over the vertices within 1 %. Measured at 512 rays: sigma_0 = 3.5 % (worst
// vertex 12.6 %), the mean within 0.12 % of the closed form for k = 0..4 at both albedos, and the
// per-vertex spread shrinking with k (at rho 0.8, k = 4: RMS 1.0 %, worst 3.6 %).
TEST(Bounce, IntegratingSphereMatchesTheClosedFormForFourBounces) {
  constexpr double f = 0.1;
  for (const float rho : {0.5f, 0.8f}) {
    Result<BakeResult> bake = Bake("builtin:integrating-sphere", 512, rho);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    const BakeResult& b = bake.value();
    const PointSectors sectors = VertexSectors(b.scene, 0, b.context.ray_offset);
    Transfer total = b.transfer, pass = b.transfer;
    std::vector<float> next;
    double expected = rho * f, term = rho * f, sigma0 = 0;
    for (int k = 0; k <= 4; ++k) {
      if (k) {
        BouncePass(b.context, *b.rays, b.scene, sectors, pass, next);
        pass.coeffs = next;
        for (size_t i = 0; i < next.size(); ++i) total.coeffs[i] += next[i];
        term *= rho * (1 - f);
        expected += term;
      }
      double mean = 0, worst = 0, square = 0;
      for (size_t v = 0; v < b.scene.vertex_count(); ++v) {
        const double deviation = Radiance(total, v) / expected - 1;
        mean += Radiance(total, v);
        square += deviation * deviation;
        worst = std::max(worst, std::abs(deviation));
      }
      mean /= double(b.scene.vertex_count());
      if (k == 0) sigma0 = std::sqrt(square / double(b.scene.vertex_count()));
      EXPECT_NEAR(mean / expected, 1.0, 0.01) << "rho " << rho << ", " << k << " bounces";
      EXPECT_LT(worst, 0.01 + 4 * sigma0) << "rho " << rho << ", " << k << " bounces: the worst vertex";
    }
    EXPECT_LT(sigma0, 0.05) << "the direction set's noise";
  }
}

TEST(Bounce, EachPassAddsLessThanTheLast) {
  Result<BakeResult> bake = Bake("builtin:room", 128);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  BakeResult& b = bake.value();
  const Result<BounceStats> stats = AddBounces(b.context, *b.rays, b.scene, 4, b.transfer);
  ASSERT_TRUE(stats.ok()) << stats.status().message();
  const BounceStats& s = stats.value();
  ASSERT_EQ(s.mean_added.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_GT(s.mean_added[k], 0) << "pass " << k + 1;
    if (k) {
      EXPECT_LT(s.mean_added[k], s.mean_added[k - 1]) << "pass " << k + 1;
    }
  }
}

// The floor beside the red wall (x = -1) of the room: redder with bounces.
TEST(Bounce, TheWhiteFloorNextToTheRedWallTurnsRed) {
  Result<BakeResult> bake = Bake("builtin:room", 256);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  BakeResult& b = bake.value();
  ASSERT_EQ(b.transfer.channels, 3);
  const auto redness = [&] {
    double r = 0, g = 0;
    for (size_t v = 0; v < b.scene.vertex_count(); ++v)
      if (b.scene.object_id[v] == 0 && b.scene.positions[3 * v] < -0.4f)
        r += Radiance(b.transfer, v, 0), g += Radiance(b.transfer, v, 1);
    return r / g;
  };
  const double direct = redness();
  ASSERT_TRUE(AddBounces(b.context, *b.rays, b.scene, 1, b.transfer).ok());
  const double bounced = redness();
  // The floor's own albedo is 0.725 : 0.71; the red wall's 0.63 : 0.065.
  EXPECT_NEAR(direct, 0.725 / 0.71, 0.01);
  EXPECT_GT(bounced, direct * 1.05) << "direct " << direct << ", one bounce " << bounced;
}

// Two parallel quads over each other. Facing the same way, each sees the other's back (or
// nothing), and a bounce adds nothing; the roof turned to face the floor lights it.
TEST(Bounce, TheBackOfASurfaceReflectsNothing) {
  for (const bool facing : {false, true}) {
    RawMesh m;
    m.positions = {-1, 0, -1, 1, 0, -1, 1, 0, 1, -1, 0, 1, -1, 1, -1, 1, 1, -1, 1, 1, 1, -1, 1, 1};
    m.normals = {0, 1, 0, 0, facing ? -1.0f : 1.0f, 0};
    m.corner_position = {0, 2, 1, 0, 3, 2, 4, 6, 5, 4, 7, 6};
    if (facing) m.corner_position = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7};
    m.corner_normal = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1};
    Result<Scene> scene = BuildScene(m, "two quads", {}, nullptr);
    ASSERT_TRUE(scene.ok()) << scene.status().message();
    BakeOptions o = DefaultBakeOptions(64);
    o.transfer.lmax = 0;
    o.vertex_values = VertexValues::kPoint;
    Result<BakeResult> bake = RunBake(std::move(scene).value(), o);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    BakeResult& b = bake.value();
    const std::vector<float> direct = b.transfer.coeffs;
    ASSERT_TRUE(AddBounces(b.context, *b.rays, b.scene, 1, b.transfer).ok());
    double added = 0;
    for (size_t i = 0; i < direct.size(); ++i) added += b.transfer.coeffs[i] - direct[i];
    if (facing) {
      EXPECT_GT(added, 0.01);
    } else {
      EXPECT_EQ(added, 0.0);
    }
  }
}

// The per-pixel reference's single-ray gather against the packet pass it must agree with: at a
// vertex, with the vertex's sectors, the same rays and the same sums.
TEST(Bounce, PointGatherAtAVertexGivesThePassesBits) {
  Result<BakeResult> bake = Bake("builtin:room", 64);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const BakeResult& b = bake.value();
  const PointSectors sectors = VertexSectors(b.scene, 0, b.context.ray_offset);
  std::vector<float> pass;
  BouncePass(b.context, *b.rays, b.scene, sectors, b.transfer, pass);
  const size_t stride = b.transfer.stride();
  std::vector<float> point(stride);
  std::vector<double> sum(stride);
  size_t gathered = 0;
  const GatherSource source{&b.scene, b.rays, &b.transfer};
  for (size_t v = 0; v < b.scene.vertex_count(); v += 3) {
    PointGather(b.context, source, &b.scene.positions[3 * v], &b.scene.normals[3 * v], &b.scene.albedo[3 * v],
                point.data(), sum, ViewOf(sectors, v));
    ASSERT_EQ(0, std::memcmp(point.data(), &pass[v * stride], stride * sizeof(float))) << "vertex " << v;
    gathered += point[0] != 0;
  }
  EXPECT_GT(gathered, b.scene.vertex_count() / 6) << "most of the room's vertices see another wall";
}

// The total transfer through the packet driver (occlusion and the gathered reflection in one
// pass) against PointTransfer with the same source, one ray at a time: the same bits and rays,
// at vertices with their sectors and at points inside triangles without.
TEST(Bounce, PacketedTotalTransferEqualsPointTransferWithItsGather) {
  Result<BakeResult> bake = Bake("builtin:room", 64);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const BakeResult& b = bake.value();
  const GatherSource source{&b.scene, b.rays, &b.transfer};
  const size_t stride = b.transfer.stride(), n = b.scene.vertex_count();
  const PointSectors sectors = VertexSectors(b.scene, 0, b.context.ray_offset);
  std::vector<float> packed(n * stride), one(stride), weights(b.context.directions.size());
  const size_t cast = TracePoints(b.context, {b.scene.positions, b.scene.normals, &sectors}, b.scene.albedo,
                                  packed.data(), {}, &source);
  size_t single_cast = 0, brighter = 0;
  for (size_t v = 0; v < n; ++v) {
    single_cast += PointTransfer(b.context, &b.scene.positions[3 * v], &b.scene.normals[3 * v],
                                 &b.scene.albedo[3 * v], one.data(), weights, ViewOf(sectors, v), &source);
    ASSERT_EQ(0, std::memcmp(one.data(), &packed[v * stride], stride * sizeof(float))) << "vertex " << v;
    brighter += one[0] > b.transfer.vertex(v)[0];
  }
  EXPECT_EQ(cast, single_cast);
  EXPECT_GT(cast, 2 * n * 32) << "every direction above the horizon casts an occlusion and a gather ray";
  EXPECT_GT(brighter, n / 2) << "the gathered reflection adds light at most of the room's vertices";
}

TEST(Bounce, PassesGatherFromTheDirectTransferOnly) {
  Result<BakeResult> bake = Bake("builtin:room", 32);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  BakeResult& b = bake.value();
  ASSERT_TRUE(AddBounces(b.context, *b.rays, b.scene, 1, b.transfer).ok());
  const Result<BounceStats> again = AddBounces(b.context, *b.rays, b.scene, 1, b.transfer);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.status().message().find("already holds 1 bounces"), std::string::npos);
}

TEST(Bounce, OneAndTwoThreadsGiveTheSameBits) {
  const auto run = [](int threads) {
    tbb::task_arena arena(threads);
    Result<BakeResult> out = InvalidInput("not run");
    arena.execute([&] {
      Result<Scene> scene = LoadScene("builtin:room");
      if (!scene.ok()) return;
      BakeOptions o = DefaultBakeOptions(64, 800);
      o.bounces = 2;
      out = RunBake(std::move(scene).value(), o);
    });
    return out;
  };
  Result<BakeResult> one = run(1), two = run(2);
  ASSERT_TRUE(one.ok()) << one.status().message();
  ASSERT_TRUE(two.ok()) << two.status().message();
  EXPECT_EQ(one->transfer.bounces, 2);
  ASSERT_EQ(one->transfer.coeffs.size(), two->transfer.coeffs.size());
  EXPECT_EQ(0, std::memcmp(one->transfer.coeffs.data(), two->transfer.coeffs.data(),
                           one->transfer.coeffs.size() * sizeof(float)));
  EXPECT_EQ(one->bounce.rays, two->bounce.rays);
}

// A scene that keeps its textures traces the transfer of a white receiver (the runtime multiplies
// the surface's albedo back in), while light bounced off a surface still takes that surface's
// albedo. So, on the same mesh and rays, the plain scene's transfer is the vertex albedo times the
// textured one's, channel by channel: direct alone (a grey textured transfer) and with bounces.
TEST(Bounce, ATexturedScenesTransferTimesTheAlbedoIsThePlainScenes) {
  Result<Scene> loaded = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(loaded.ok());
  Scene plain = loaded.value();
  for (size_t v = 0; v < plain.vertex_count(); ++v) {  // colours that vary over the surface
    plain.albedo[3 * v] = 0.3f + 0.1f * std::abs(plain.positions[3 * v]);
    plain.albedo[3 * v + 1] = 0.6f;
    plain.albedo[3 * v + 2] = 0.2f + 0.5f * float(v % 2);
  }
  Scene textured = plain;
  textured.materials = {SurfaceMaterial{}};
  textured.material.assign(plain.vertex_count(), 0);
  textured.uv.assign(2 * plain.vertex_count(), 0.0f);
  auto rays = RayScene::Build(plain.positions, plain.triangles);
  ASSERT_TRUE(rays.ok());
  TransferOptions o;
  o.rays = 64;
  for (const int bounces : {0, 2}) {
    Transfer with, without;
    const TransferContext plain_ctx = MakeTransferContext(o, plain, rays.value().get(), bounces);
    const TransferContext textured_ctx = MakeTransferContext(o, textured, rays.value().get(), bounces);
    ASSERT_EQ(plain_ctx.channels, 3);
    ASSERT_EQ(textured_ctx.channels, bounces ? 3 : 1) << "grey unless bounced light brings colour";
    ComputeTransfer(plain_ctx, plain, 0, with);
    ComputeTransfer(textured_ctx, textured, 0, without);
    if (bounces) {
      ASSERT_TRUE(AddBounces(plain_ctx, *rays.value(), plain, bounces, with).ok());
      ASSERT_TRUE(AddBounces(textured_ctx, *rays.value(), textured, bounces, without).ok());
    }
    const size_t k = size_t(with.coeff_count());
    const double scale = LargestNorm(with);
    double worst = 0;
    for (size_t v = 0; v < plain.vertex_count(); ++v)
      for (size_t c = 0; c < 3; ++c)
        for (size_t i = 0; i < k; ++i) {
          const double expected =
              double(plain.albedo[3 * v + c]) * without.vertex(v)[(bounces ? c : 0) * k + i];
          worst = std::max(worst, std::abs(with.vertex(v)[c * k + i] - expected));
        }
    EXPECT_LT(worst, 1e-5 * scale) << bounces << " bounces";
    EXPECT_GT(scale, 0.1);
  }
}

// ---- light bounced onto glossy receivers (matrix.h's R) ----------------------------------------

// From the bottom pole of the integrating sphere, looking up, the walls block the hemisphere save a
// cone of half-angle a about the normal (the opening's rim at y = 0.8, radius 0.6, seen from 1.8
// below it). Walls whose transfer is a_c e_0 in channel c send the radiance a_c l_0 from every
// blocked direction, so by Funk-Hecke R_c,i0 = a_c lambda_l Y_i(n) with
//   lambda_l = 2 pi integral from 0 to cos a of P_l(x) dx,
// and R_c,ik = 0 for k > 0. The direction set integrates an indicator, so within its lattice's error.
TEST(GlossyBounce, UnderTheIntegratingSpheresOpeningTheBouncedLightIsTheWallsIntegral) {
  Result<Scene> scene = LoadScene("builtin:integrating-sphere");
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  for (size_t v = 0; v < scene->vertex_count(); ++v)
    std::copy_n(std::array<float, 3>{0.5f, 0.6f, 0.7f}.data(), 3, &scene->albedo[3 * v]);
  TransferOptions options;
  options.rays = 4096;
  options.lmax = 3;
  Result<std::unique_ptr<testing::TracedScene>> traced = testing::Traced(std::move(scene).value(), options);
  ASSERT_TRUE(traced.ok()) << traced.status().message();
  const TransferContext& ctx = traced.value()->ctx;
  ASSERT_EQ(ctx.channels, 3);
  const Scene& sphere = traced.value()->scene;
  const float a[3] = {0.1f, 0.2f, 0.3f};
  Transfer walls;
  walls.lmax = 3;
  walls.channels = 3;
  walls.coeffs.assign(sphere.vertex_count() * 48, 0.0f);
  for (size_t v = 0; v < sphere.vertex_count(); ++v)
    for (size_t c = 0; c < 3; ++c) walls.coeffs[v * 48 + c * 16] = a[c];
  const GatherSource source{&sphere, traced.value()->rays.get(), &walls};
  const float pole[3] = {0, -0.999f, 0}, up[3] = {0, 1, 0};
  std::vector<float> r(BouncedForm(ctx).floats());
  ASSERT_EQ(r.size(), 3u * 256u);
  EXPECT_GT(PointBouncedLight(ctx, source, pole, up, r.data()), 4000u);
  const double c = 1.8 / std::sqrt(1.8 * 1.8 + 0.6 * 0.6), pi = std::numbers::pi;
  const double lambda[4] = {2 * pi * c, 2 * pi * c * c / 2, 2 * pi * (c * c * c - c) / 2,
                            2 * pi * (5 * std::pow(c, 4) / 4 - 3 * c * c / 2) / 2};
  double y[16];
  EvalSh(3, 0, 1, 0, y);
  for (size_t ch = 0; ch < 3; ++ch)
    for (int l = 0; l <= 3; ++l)
      for (int m = -l; m <= l; ++m) {
        const size_t i = size_t(l * (l + 1) + m);
        EXPECT_NEAR(r[(ch * 16 + i) * 16], a[ch] * lambda[l] * y[i], 0.01 * a[ch])
            << "channel " << ch << ", band " << l << ", m " << m;
        for (size_t k = 1; k < 16; ++k) ASSERT_EQ(r[(ch * 16 + i) * 16 + k], 0.0f) << "column " << k;
      }
}

// The packets against one ray at a time: the same bits and rays, at the room's vertices with their
// sectors; most of them see another wall.
TEST(GlossyBounce, PacketsEqualOneRayAtATimeBitForBit) {
  Result<BakeResult> bake = Bake("builtin:room", 64);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const BakeResult& b = bake.value();
  const GatherSource source{&b.scene, b.rays, &b.transfer};
  const size_t n = b.scene.vertex_count(), floats = BouncedForm(b.context).floats();
  const PointSectors sectors = VertexSectors(b.scene, 0, b.context.ray_offset);
  std::vector<float> packed(n * floats), one(floats);
  const size_t cast = TraceBouncedLight(b.context, source, VertexPoints(b.scene, 0, sectors), packed.data());
  size_t single_cast = 0, lit = 0;
  for (size_t v = 0; v < n; ++v) {
    single_cast += PointBouncedLight(b.context, source, &b.scene.positions[3 * v], &b.scene.normals[3 * v],
                                     one.data(), ViewOf(sectors, v));
    ASSERT_EQ(0, std::memcmp(one.data(), &packed[v * floats], floats * sizeof(float))) << "vertex " << v;
    lit += one[0] > 0;
  }
  EXPECT_EQ(cast, single_cast);
  EXPECT_GT(lit, n / 2);
  std::vector<float> two(n * floats);
  tbb::task_arena(1).execute(
      [&] { TraceBouncedLight(b.context, source, VertexPoints(b.scene, 0, sectors), two.data()); });
  EXPECT_EQ(two, packed) << "one thread and all";
}

}  // namespace
}  // namespace prt
