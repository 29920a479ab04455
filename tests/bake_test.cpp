// The bake's task graph: the same result as the stages run one after another, in dependency
// order, with the compression node seeing the final mesh and its errors failing the bake.
#include "pipeline/bake.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <map>

#include "io/mesh_io.h"

namespace prt {
namespace {

BakeOptions RefinedOptions(size_t budget) {
  BakeOptions o;
  o.transfer.rays = 128;
  RefineOptions r;
  r.budget = budget;
  r.min_edge = 1e-3;
  o.refine = r;
  return o;
}

Scene Box() { return LoadScene("builtin:box-on-plane").value(); }

TEST(Bake, GraphEqualsTheStagesRunOneAfterAnother) {
  const BakeOptions o = RefinedOptions(3000);
  Scene scene = Box();
  auto rays = RayScene::Build(scene.positions, scene.triangles);
  ASSERT_TRUE(rays.ok());
  const TransferContext ctx = MakeTransferContext(o.transfer, scene, rays.value().get());
  Transfer transfer;
  const size_t initial_rays = ComputeTransfer(ctx, scene, 0, transfer);
  const RefineStats stats = Refine(ctx, *o.refine, scene, transfer);

  for (int threads : {1, 2}) {
    tbb::task_arena arena(threads);
    Result<BakeResult> bake = arena.execute([&] { return RunBake(Box(), o); });
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    EXPECT_GT(bake->scene.triangle_count(), 2 * bake->initial_triangles);
    EXPECT_EQ(bake->scene.positions, scene.positions);
    EXPECT_EQ(bake->scene.normals, scene.normals);
    EXPECT_EQ(bake->scene.triangles, scene.triangles);
    EXPECT_EQ(bake->transfer.coeffs, transfer.coeffs);
    EXPECT_EQ(bake->rays_cast, initial_rays + stats.rays_cast);
    EXPECT_EQ(bake->refine.splits, stats.splits);
  }
}

TEST(Bake, EveryNodeStartsAfterTheNodesItDependsOn) {
  BakeOptions o = RefinedOptions(2000);
  o.compress = [](const BakeResult&) { return Status::Ok(); };
  Result<BakeResult> bake = RunBake(Box(), o);
  ASSERT_TRUE(bake.ok());
  std::map<std::string, StageSpan> span;
  for (const StageSpan& s : bake->timeline) {
    EXPECT_LE(s.start, s.end) << s.stage;
    EXPECT_TRUE(span.emplace(s.stage, s).second) << s.stage << " ran twice";
  }
  ASSERT_EQ(span.size(), 7u);
  const auto after = [&](const char* node, const char* input) {
    ASSERT_TRUE(span.count(node) && span.count(input)) << node << " " << input;
    EXPECT_GE(span[node].start, span[input].end) << node << " started before " << input << " ended";
  };
  after("transfer", "bvh");
  after("refine", "transfer");
  after("refine", "connectivity");
  after("compress", "refine");
  after("final_bvh", "refine");
  after("release", "refine");
  EXPECT_LE(span["compress"].end, bake->wall_seconds);
}

TEST(Bake, CompressionSeesTheFinalMeshWithItsTransfer) {
  BakeOptions o = RefinedOptions(2000);
  size_t seen_triangles = 0, seen_coeffs = 0;
  o.compress = [&](const BakeResult& b) {
    seen_triangles = b.scene.triangle_count();
    seen_coeffs = b.transfer.coeffs.size();
    return Status::Ok();
  };
  Result<BakeResult> bake = RunBake(Box(), o);
  ASSERT_TRUE(bake.ok());
  EXPECT_EQ(seen_triangles, bake->scene.triangle_count());
  EXPECT_EQ(seen_coeffs, bake->scene.vertex_count() * bake->transfer.stride());
}

TEST(Bake, CompressionErrorFailsTheBakeWithItsMessage) {
  BakeOptions o = RefinedOptions(2000);
  o.compress = [](const BakeResult&) { return InvalidInput("disk full"); };
  Result<BakeResult> bake = RunBake(Box(), o);
  ASSERT_FALSE(bake.ok());
  EXPECT_EQ(bake.status().message(), "disk full");
}

TEST(Bake, WithoutRefinementCompressionFollowsTheTransfer) {
  BakeOptions o;
  o.transfer.rays = 64;
  bool called = false;
  o.compress = [&](const BakeResult& b) {
    called = b.transfer.coeffs.size() == b.scene.vertex_count() * b.transfer.stride();
    return Status::Ok();
  };
  Result<BakeResult> bake = RunBake(Box(), o);
  ASSERT_TRUE(bake.ok());
  EXPECT_TRUE(called);
  EXPECT_EQ(bake->rays, bake->surface_rays.get());  // one structure serves both
}

// Rays straight down onto the plane, on a grid: the triangles they hit.
std::vector<uint32_t> TrianglesHitFromAbove(const RayScene& rays) {
  std::vector<uint32_t> hit;
  const float down[3] = {0, -1, 0};
  for (int i = 0; i < 64; ++i)
    for (int k = 0; k < 64; ++k) {
      const float origin[3] = {-0.95f + 1.9f * float(i) / 63, 10, -0.95f + 1.9f * float(k) / 63};
      const Hit h = rays.Intersect(origin, down, 0);
      if (h.hit()) hit.push_back(h.triangle);
    }
  return hit;
}

TEST(Bake, FinalRaysAreOverTheRefinedTriangles) {
  Result<BakeResult> bake = RunBake(Box(), RefinedOptions(3000));
  ASSERT_TRUE(bake.ok());
  ASSERT_NE(bake->rays, nullptr);
  const std::vector<uint32_t> final_hits = TrianglesHitFromAbove(*bake->rays);
  const std::vector<uint32_t> input_hits = TrianglesHitFromAbove(*bake->surface_rays);
  ASSERT_FALSE(final_hits.empty());
  ASSERT_EQ(final_hits.size(), input_hits.size());  // the same surface
  EXPECT_GE(*std::max_element(final_hits.begin(), final_hits.end()), bake->initial_triangles);
  EXPECT_LT(*std::max_element(input_hits.begin(), input_hits.end()), bake->initial_triangles);
}

TEST(Bake, FinalRaysCanBeSkipped) {
  BakeOptions o = RefinedOptions(2000);
  o.final_rays = false;
  Result<BakeResult> bake = RunBake(Box(), o);
  ASSERT_TRUE(bake.ok());
  EXPECT_EQ(bake->rays, nullptr);
  for (const StageSpan& s : bake->timeline) EXPECT_NE(s.stage, "final_bvh");
}

}  // namespace
}  // namespace prt
