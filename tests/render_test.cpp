// The renderer: furnace (uniform radiance renders as exactly that), requested sizes, wireframe.
#include "tools/view/render.h"

#include <gtest/gtest.h>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/light.h"

namespace prt {
namespace {

TEST(Render, FurnaceSphereRendersOneWhereverHit) {
  Result<Scene> sphere = LoadScene("builtin:sphere");
  ASSERT_TRUE(sphere.ok());
  for (float& a : sphere->albedo) a = 1.0f;
  BakeOptions o;
  o.transfer.rays = 1024;
  auto bake = RunBake(sphere.value(), o);
  ASSERT_TRUE(bake.ok());
  const ShLight light = ProjectEnvironment(ConstantEnvironment(1.0f), 3);
  RenderOptions ro;
  ro.width = 64;
  ro.height = 48;
  ro.samples_per_axis = 1;
  const Image image =
      RenderRadiance(bake->scene, *bake->rays, VertexRadiance(bake->transfer, light), nullptr, ro);
  ASSERT_EQ(image.width, 64);
  ASSERT_EQ(image.height, 48);
  ASSERT_EQ(image.rgb.size(), 64u * 48u * 3u);
  size_t hits = 0;
  for (size_t i = 0; i < image.hit.size(); ++i) {
    if (!image.hit[i]) continue;
    ++hits;
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(image.rgb[3 * i + c], 1.0f, 5e-3f);
  }
  EXPECT_GT(hits, image.hit.size() / 5);  // the auto camera frames the sphere
  EXPECT_LT(hits, image.hit.size());      // and leaves some background
}

TEST(Render, WireframeDarkensSomePixelsOnly) {
  Result<Scene> box = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(box.ok());
  BakeOptions o;
  o.transfer.rays = 64;
  auto bake = RunBake(box.value(), o);
  ASSERT_TRUE(bake.ok());
  const std::vector<float> radiance = VertexRadiance(bake->transfer, ProjectEnvironment(ProceduralSky(), 3));
  RenderOptions ro;
  ro.width = 120;
  ro.height = 90;
  const Image plain = RenderRadiance(bake->scene, *bake->rays, radiance, nullptr, ro);
  ro.wireframe = true;
  const Image wired = RenderRadiance(bake->scene, *bake->rays, radiance, nullptr, ro);
  size_t darker = 0, same = 0;
  for (size_t i = 0; i < plain.rgb.size(); ++i) {
    EXPECT_LE(wired.rgb[i], plain.rgb[i] + 1e-6f);
    (wired.rgb[i] < plain.rgb[i] - 1e-6f ? darker : same)++;
  }
  EXPECT_GT(darker, plain.rgb.size() / 100);
  EXPECT_GT(same, plain.rgb.size() / 2);
}

TEST(Render, ToneMappingIsMonotoneAndSrgbEndpointsExact) {
  EXPECT_EQ(EncodeSrgb8(0.0f), 0);
  EXPECT_EQ(EncodeSrgb8(1.0f), 255);
  EXPECT_EQ(EncodeSrgb8(0.5f), 188);  // 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354
  float previous = -1;
  for (float x = 0; x < 20; x += 0.01f) {
    const float y = FilmicCurve(x);
    EXPECT_GE(y, previous);
    previous = y;
  }
}

}  // namespace
}  // namespace prt
