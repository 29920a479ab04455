// The bake's task graph: the same result as the stages run one after another, in dependency
// order, with the compression node writing the final mesh and its description, and bad options
// refused before any work.
#include "pipeline/bake.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>

#include "io/mesh_io.h"
#include "pipeline/light.h"
#include "pipeline/measure.h"
#include "pipeline/target.h"
#include "pipeline/transfer/matrix.h"
#include "prts/reader.h"
#include "tests/fixtures.h"

namespace prt {
namespace {

BakeOptions RefinedOptions(size_t budget) {
  BakeOptions o = DefaultBakeOptions(128, budget);
  o.refine->min_edge = 1e-3;
  return o;
}

Result<BakeResult> BakeBox(const BakeOptions& o) { return testing::LoadAndBake("builtin:box-on-plane", o); }

// The lone sphere over an orange ground plane, an occluding one or one baked with it, under `o`.
Result<BakeResult> BakeSphereOnGround(bool occluder, const BakeOptions& o) {
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene("builtin:sphere"));
  GroundPlane g;
  g.occluder = occluder;
  g.albedo = {0.9f, 0.5f, 0.2f};
  AddGroundPlane(scene, g);
  return RunBake(std::move(scene), o);
}

// An unnamed temporary file that closes itself.
using TempFile = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;
TempFile Temporary() { return TempFile(std::tmpfile(), &std::fclose); }

TEST(Bake, GraphEqualsTheStagesRunOneAfterAnother) {
  BakeOptions o = RefinedOptions(3000);
  o.vertex_values = VertexValues::kPoint;
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  auto rays = RayScene::Build(scene->positions, scene->triangles);
  ASSERT_TRUE(rays.ok()) << rays.status().message();
  const TransferContext ctx = MakeTransferContext(o.transfer, scene.value(), rays.value().get());
  Transfer transfer;
  const size_t initial_rays = ComputeTransfer(ctx, scene.value(), 0, transfer);
  const RefineStats stats = Refine(ctx, *o.refine, scene.value(), transfer);

  for (int threads : {1, 2}) {
    tbb::task_arena arena(threads);
    Result<BakeResult> bake = arena.execute([&] { return BakeBox(o); });
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    EXPECT_GT(bake->scene.triangle_count(), 2 * bake->initial_triangles);
    EXPECT_EQ(bake->scene.positions, scene->positions);
    EXPECT_EQ(bake->scene.normals, scene->normals);
    EXPECT_EQ(bake->scene.triangles, scene->triangles);
    EXPECT_EQ(bake->transfer.coeffs, transfer.coeffs);
    EXPECT_EQ(bake->rays_cast, initial_rays + stats.rays_cast);
    EXPECT_EQ(bake->refine.splits, stats.splits);
  }
}

TEST(Bake, EveryNodeStartsAfterTheNodesItDependsOn) {
  BakeOptions o = RefinedOptions(2000);
  o.environment = ProceduralSky();
  o.measure_samples = 500;
  TempFile file = Temporary();
  ASSERT_TRUE(file);
  o.output = file.get();
  Result<BakeResult> bake = BakeBox(o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  std::map<std::string, StageSpan> span;
  for (const StageSpan& s : bake->timeline) {
    EXPECT_LE(s.start, s.end) << s.stage;
    EXPECT_TRUE(span.emplace(s.stage, s).second) << s.stage << " ran twice";
  }
  ASSERT_EQ(span.size(), 10u);
  const auto after = [&](const char* node, const char* input) {
    ASSERT_TRUE(span.count(node) && span.count(input)) << node << " " << input;
    EXPECT_GE(span[node].start, span[input].end) << node << " started before " << input << " ended";
  };
  after("transfer", "bvh");
  after("refine", "transfer");
  after("refine", "connectivity");
  after("fit", "refine");
  after("measure", "fit");
  after("release", "fit");
  after("measure", "light");
  after("compress", "measure");
  after("final_bvh", "refine");
  after("release", "refine");
  EXPECT_LE(span["compress"].end, bake->wall_seconds);
}

TEST(Bake, CompressionWritesTheFinalMeshWithItsDescription) {
  BakeOptions o = RefinedOptions(2000);
  o.environment = ConstantEnvironment(1.0f);
  o.measure_samples = 300;
  o.source.input = "the box";
  TempFile file = Temporary();
  ASSERT_TRUE(file);
  o.output = file.get();
  Result<BakeResult> bake = BakeBox(o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  std::vector<uint8_t> bytes(bake->written.file_bytes);
  std::rewind(file.get());
  ASSERT_EQ(std::fread(bytes.data(), 1, bytes.size(), file.get()), bytes.size());
  Result<PrtsFile> read = PrtsFile::FromMemory(std::move(bytes));
  ASSERT_TRUE(read.ok()) << read.status().message();
  const PrtsInfo& info = read->info();
  EXPECT_EQ(info.meta.triangle_count, bake->scene.triangle_count());
  EXPECT_EQ(info.meta.estimator, FileEstimator::kSampled);
  EXPECT_EQ(info.meta.budget, 2000u);
  // STAT holds what the bake made, the measurement (which ran before compression) included.
  const nlohmann::ordered_json stat = nlohmann::ordered_json::parse(info.stats_json);
  EXPECT_EQ(stat["input"], "the box");
  EXPECT_EQ(stat["triangles"], bake->scene.triangle_count());
  EXPECT_EQ(stat["error"]["samples"], 300);
  EXPECT_GT(stat["error"]["transfer_rms"].get<double>(), 0);
  EXPECT_EQ(stat.dump(), DescribeBake(o, bake.value()).dump());
}

TEST(Bake, MeasureNodeEqualsTheMeasurementRunAfterwards) {
  BakeOptions o = RefinedOptions(1500);
  o.environment = ProceduralSky();
  o.measure_samples = 400;
  Result<BakeResult> bake = BakeBox(o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const ErrorStats again = MeasureError(bake->context, bake->scene, bake->transfer,
                                        ProjectEnvironment(*o.environment, o.transfer.lmax), 400);
  EXPECT_EQ(bake->error.samples, 400u);
  EXPECT_EQ(bake->error.transfer_rms, again.transfer_rms);
  EXPECT_EQ(bake->error.radiance_max, again.radiance_max);
  EXPECT_EQ(bake->error.rays_cast, again.rays_cast);
}

// The measurement traces its samples through the packet driver; here the same statistics from
// scratch, one sample and one ray at a time (PointTransfer at each PlaceSamples point against the
// interpolated vertex values): the same bits, and the same rays.
TEST(Bake, MeasurementEqualsASampleBySampleSlowPath) {
  BakeOptions o = RefinedOptions(1200);
  o.environment = ProceduralSky();
  Result<BakeResult> bake = BakeBox(o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const BakeResult& b = bake.value();
  const size_t samples = 700, stride = b.transfer.stride();
  const ErrorStats fast = MeasureError(b.context, b.scene, b.transfer, b.light, samples);
  const SurfaceSamples at = PlaceSamples(b.scene, CumulativeArea(b.scene), samples, 0, samples);
  std::vector<float> weights(b.context.directions.size()), truth(stride), interp(stride);
  double tscale = 0, rscale = 1e-30, tsum = 0, rmax = 0;
  std::vector<double> terr(samples), rerr(samples);
  size_t rays = 0;
  for (size_t i = 0; i < samples; ++i) {
    rays += PointTransfer(b.context, &at.positions[3 * i], &at.normals[3 * i], &at.albedo[3 * i],
                          truth.data(), weights);
    std::fill(interp.begin(), interp.end(), 0.0f);
    for (int c = 0; c < 3; ++c)
      for (size_t q = 0; q < stride; ++q)
        interp[q] += at.barycentrics[i][c] * b.transfer.vertex(b.scene.triangles[3 * at.triangle[i] + c])[q];
    double d2 = 0;
    for (size_t q = 0; q < stride; ++q) d2 += double(interp[q] - truth[q]) * (interp[q] - truth[q]);
    terr[i] = std::sqrt(d2);
    tscale = std::max(tscale, Norm(truth.data(), stride));
    const auto li = ExitRadiance(b.light, interp.data(), b.transfer.channels);
    const auto lt = ExitRadiance(b.light, truth.data(), b.transfer.channels);
    double r2 = 0, l2 = 0;
    for (int c = 0; c < 3; ++c) r2 += double(li[c] - lt[c]) * (li[c] - lt[c]), l2 += double(lt[c]) * lt[c];
    rerr[i] = std::sqrt(r2);
    rscale = std::max(rscale, std::sqrt(l2));
  }
  for (size_t i = 0; i < samples; ++i) tsum += terr[i] * terr[i], rmax = std::max(rmax, rerr[i] / rscale);
  EXPECT_EQ(fast.rays_cast, rays);
  EXPECT_EQ(fast.transfer_rms, std::sqrt(tsum / double(samples)) / tscale);
  EXPECT_EQ(fast.radiance_max, rmax);
  EXPECT_GT(fast.transfer_rms, 0);
}

// An occluding ground shadows and reflects exactly as a baked one does: the sphere's own vertices
// get the same bits either way, direct and bounced. But it is neither refined nor counted in the
// budget nor written: the result and the file hold the sphere alone, refined to the budget.
TEST(Bake, AnOccludingGroundShadowsButIsNotRefinedCountedOrWritten) {
  const auto bake = [](bool occluder, size_t budget, int bounces) {
    BakeOptions o = DefaultBakeOptions(64, budget);
    o.vertex_values = VertexValues::kPoint;
    o.bounces = bounces;
    return BakeSphereOnGround(occluder, o);
  };
  Result<Scene> sphere = LoadScene("builtin:sphere");
  ASSERT_TRUE(sphere.ok());
  const size_t n = sphere->vertex_count();
  for (int bounces : {0, 1}) {
    Result<BakeResult> mesh = bake(false, 0, bounces), occluder = bake(true, 0, bounces);
    ASSERT_TRUE(mesh.ok() && occluder.ok());
    ASSERT_EQ(occluder->scene.vertex_count(), n) << "the ground is not in the result";
    EXPECT_EQ(occluder->scene.triangle_count(), sphere->triangle_count());
    const size_t stride = mesh->transfer.stride();
    EXPECT_EQ(0, std::memcmp(mesh->transfer.coeffs.data(), occluder->transfer.coeffs.data(), n * stride * 4))
        << bounces << " bounces: the sphere's transfer differs";
    EXPECT_NE(mesh->transfer.channels, 1) << "the ground's colour reaches the sphere";
  }
  // Refined to a budget: every triangle of it on the sphere, none written for the ground.
  Result<BakeResult> refined = bake(true, 3000, 0);
  ASSERT_TRUE(refined.ok()) << refined.status().message();
  EXPECT_GE(refined->scene.triangle_count(), 3000u);
  EXPECT_LT(refined->scene.triangle_count(), 3100u);
  for (float y : refined->scene.positions) ASSERT_TRUE(std::isfinite(y));
  const Bounds b = ComputeBounds(refined->scene.positions);
  EXPECT_LT(b.hi[0] - b.lo[0], 2.01f) << "only the unit sphere is left";
  ASSERT_NE(refined->rays, nullptr);
}

TEST(Bake, AWriteErrorFailsTheBakeWithItsMessage) {
  BakeOptions o = RefinedOptions(2000);
  TempFile full(std::fopen("/dev/full", "w+b"), &std::fclose);  // every write: no space left
  ASSERT_TRUE(full);
  o.output = full.get();
  Result<BakeResult> bake = BakeBox(o);
  ASSERT_FALSE(bake.ok());
  EXPECT_EQ(bake.status().code(), StatusCode::kIoError) << bake.status().message();
}

TEST(Bake, WithoutRefinementCompressionFollowsTheTransfer) {
  BakeOptions o = DefaultBakeOptions(64);
  TempFile file = Temporary();
  ASSERT_TRUE(file);
  o.output = file.get();
  Result<BakeResult> bake = BakeBox(o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  EXPECT_EQ(bake->written.vertices, bake->scene.vertex_count());
  EXPECT_EQ(bake->rays, bake->surface_rays.get());  // one structure serves both
  for (const StageSpan& s : bake->timeline) EXPECT_NE(s.stage, "refine");
}

TEST(Bake, RefusesBeforeAnyWorkWhatTheMemoryModelSaysWillNotFit) {
  BakeOptions o = RefinedOptions(100000);
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  const double need = EstimatedPeakBytes(scene.value(), o);
  EXPECT_GT(need, EstimatedPeakBytes(scene.value(), RefinedOptions(1000)));  // refinement's growth counts
  o.max_memory_bytes = need * 0.99;
  Result<BakeResult> refused = BakeBox(o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kOutOfMemory);
  EXPECT_NE(refused.status().message().find("MiB"), std::string::npos) << refused.status().message();
}

TEST(Bake, OptionsOutOfRangeAreRefusedNamingTheQuantity) {
  const auto refused = [](const BakeOptions& o, const std::string& quantity) {
    const Status s = CheckBakeOptions(o);
    EXPECT_EQ(s.code(), StatusCode::kInvalidInput) << quantity;
    EXPECT_EQ(s.message().rfind(quantity, 0), 0u) << s.message();
  };
  BakeOptions o = RefinedOptions(1000);
  o.refine->tolerance = std::nan("");
  refused(o, "tolerance");
  o = RefinedOptions(1000);
  o.refine->min_edge = -1;
  refused(o, "min edge");
  o = RefinedOptions(1000);
  o.transfer.lmax = kMaxLmax + 1;
  refused(o, "lmax");
  o = RefinedOptions(1000);
  o.compress.sh_bits = 7;
  refused(o, "SH bits");
  o = RefinedOptions(1000);
  o.measure_samples = 10;
  refused(o, "the error measurement needs an environment");
  o = RefinedOptions(1000);
  o.bounces = kMaxBounces + 1;
  refused(o, "bounces 17");
  o = RefinedOptions(1000);
  o.bounces = 1;
  o.transfer.mode = TransferMode::kUnshadowed;
  refused(o, "bounces need shadowed transfer");
  o = RefinedOptions(1000);
  o.refine_on_total = true;
  refused(o, "refining on the total transfer needs bounces");
  o = DefaultBakeOptions(128);
  o.bounces = 1;
  o.refine_on_total = true;
  refused(o, "refining on the total transfer needs bounces and refinement");
  EXPECT_TRUE(CheckBakeOptions(RefinedOptions(1000)).ok());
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

// A bake to a target error reaches it by its own measure and against a truth it never saw: the
// transfer traced with 32 times its rays over another direction set, at points of its final mesh.
TEST(Bake, ATargetBakeReachesItsTargetAgainstAConvergedTruth) {
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  BakeOptions o = DefaultBakeOptions(64);
  o.environment = ProceduralSky();
  for (const double target : {0.03, 0.015}) {
    TargetReport report;
    Result<BakeResult> bake = BakeToTarget(scene.value(), o, target, report);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    EXPECT_TRUE(report.met) << target;
    EXPECT_LE(report.reached, target);
    EXPECT_TRUE(report.limit.empty()) << report.limit;
    EXPECT_EQ(bake->context.options.rays, report.rays);
    EXPECT_GE(bake->error.samples, kTargetSamples);
    TransferOptions truth = bake->context.options;
    truth.rays = 32 * report.rays;
    truth.seed = 7;
    const TransferContext converged = MakeTransferContext(truth, bake->scene, bake->surface_rays.get());
    const double true_error =
        MeasureError(converged, bake->scene, bake->transfer, bake->light, 8000).transfer_rms;
    // The measurement's own truth has a third of the noise: it reads high rather than low (its 8,192
    // points against these 8,000: a few per cent either way).
    EXPECT_LT(true_error, 1.05 * target) << "the measured " << report.reached;
    EXPECT_LT(true_error, 1.05 * report.reached);
    EXPECT_GT(true_error, 0.8 * report.reached);
  }
}

// What stops a bake short of its target is said, and the bake it made is returned.
TEST(Bake, ATargetBakeSaysWhatStoppedItShort) {
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  BakeOptions o = DefaultBakeOptions(64);
  o.environment = ProceduralSky();
  o.max_memory_bytes = 72.0 * (1 << 20);  // room for several thousand triangles beyond the fixed 64 MiB
  TargetReport report;
  Result<BakeResult> bake = BakeToTarget(scene.value(), o, 0.01, report);  // needs ~35k triangles
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  EXPECT_FALSE(report.met);
  EXPECT_NE(report.limit.find("memory"), std::string::npos) << report.limit;
  EXPECT_GT(bake->scene.triangle_count(), 240u);
  EXPECT_LE(EstimatedPeakBytes(scene.value(),
                               [&] {
                                 BakeOptions used = o;
                                 used.refine = RefineOptions{};
                                 used.refine->budget = bake->scene.triangle_count();
                                 return used;
                               }()),
            1.01 * o.max_memory_bytes);
  EXPECT_EQ(report.passes, 1);
  EXPECT_FALSE(BakeToTarget(scene.value(), o, 0, report).ok());
  EXPECT_FALSE(BakeToTarget(scene.value(), o, 1, report).ok());
}

TEST(Bake, FinalRaysAreOverTheRefinedTriangles) {
  Result<BakeResult> bake = BakeBox(RefinedOptions(3000));
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  ASSERT_NE(bake->rays, nullptr);
  const std::vector<uint32_t> final_hits = TrianglesHitFromAbove(*bake->rays);
  const std::vector<uint32_t> input_hits = TrianglesHitFromAbove(*bake->surface_rays);
  ASSERT_FALSE(final_hits.empty());
  ASSERT_EQ(final_hits.size(), input_hits.size());  // the same surface
  EXPECT_GE(*std::max_element(final_hits.begin(), final_hits.end()), bake->initial_triangles);
  EXPECT_LT(*std::max_element(input_hits.begin(), input_hits.end()), bake->initial_triangles);
}

// Bounces follow refinement and measurement, on the refined mesh, and the file records them.
TEST(Bake, BouncesRunOnTheRefinedMeshAndTheFileSaysSo) {
  BakeOptions o = RefinedOptions(1500);
  o.bounces = 2;
  o.final_rays = false;
  Result<BakeResult> bake = testing::LoadAndBake("builtin:room", o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  EXPECT_EQ(bake->transfer.bounces, 2);
  ASSERT_EQ(bake->bounce.rays.size(), 2u);
  EXPECT_GT(bake->bounce.rays[0], bake->scene.vertex_count());
  std::map<std::string, double> start;
  for (const StageSpan& s : bake->timeline) start[s.stage] = s.start;
  EXPECT_GT(start["bounce"], start["final_bvh"]);
  EXPECT_GT(start["bounce"], start["fit"]);
  Result<std::vector<uint8_t>> bytes = WriteBakeToMemory(o, bake.value(), o.compress);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  Result<PrtsFile> file = PrtsFile::FromMemory(bytes.value());
  ASSERT_TRUE(file.ok()) << file.status().message();
  EXPECT_EQ(file->info().bounces, 2u);
  EXPECT_EQ(file->info().minor, kPrtsMinorWithoutMaterials);  // untextured
  // Without bounces there is no BNCE chunk, and the reader says 0.
  bake->transfer.bounces = 0;
  bytes = WriteBakeToMemory(o, bake.value(), o.compress);
  ASSERT_TRUE(bytes.ok());
  file = PrtsFile::FromMemory(bytes.value());
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->info().bounces, 0u);
  for (const ChunkEntry& e : file->info().chunks) EXPECT_NE(e.type, kChunkBounces);
}

// With bounces the measurement's truth includes them: the bounced vertex values are far closer
// to it than to the direct transfer at the same points.
TEST(Bake, TheMeasurementOfABouncedBakeIsAgainstTheBouncedTruth) {
  BakeOptions o = RefinedOptions(2000);
  o.bounces = 1;
  o.measure_samples = 3000;
  o.environment = ConstantEnvironment(1.0f);
  Result<BakeResult> bake = testing::LoadAndBake("builtin:room", o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  const BakeResult& b = bake.value();
  const ErrorStats against_direct = MeasureError(b.context, b.scene, b.transfer, b.light, o.measure_samples);
  EXPECT_EQ(b.error.rays_cast, 2 * against_direct.rays_cast) << "each point gathers over its directions too";
  EXPECT_LT(b.error.transfer_rms, 0.5 * against_direct.transfer_rms)
      << "bounced truth " << b.error.transfer_rms << ", direct " << against_direct.transfer_rms;
}

// Refining on the total: the same bits on one and two threads, other triangles than refining on
// the direct transfer, and a final transfer that holds the bounces once (not the input mesh's
// bounces plus the final mesh's).
TEST(Bake, RefiningOnTheTotalTransfer) {
  const auto run = [](int threads, bool total) {
    tbb::task_arena arena(threads);
    Result<BakeResult> out = InvalidInput("not run");
    arena.execute([&] {
      BakeOptions o = RefinedOptions(1500);
      o.bounces = 1;
      o.refine_on_total = total;
      out = testing::LoadAndBake("builtin:room", o);
    });
    return out;
  };
  Result<BakeResult> one = run(1, true), two = run(2, true), direct = run(2, false);
  ASSERT_TRUE(one.ok()) << one.status().message();
  ASSERT_TRUE(two.ok()) << two.status().message();
  ASSERT_TRUE(direct.ok()) << direct.status().message();
  ASSERT_EQ(one->transfer.coeffs.size(), two->transfer.coeffs.size());
  EXPECT_EQ(one->scene.positions, two->scene.positions);
  EXPECT_EQ(0, std::memcmp(one->transfer.coeffs.data(), two->transfer.coeffs.data(),
                           one->transfer.coeffs.size() * sizeof(float)));
  EXPECT_EQ(one->transfer.bounces, 1);
  EXPECT_NE(one->scene.positions, direct->scene.positions) << "the total changes where refinement splits";
  EXPECT_GT(one->rays_cast, direct->rays_cast);
  // The mean t_0 over the vertices: the direct transfer plus one pass, like the direct-refined bake.
  const auto mean_t0 = [](const BakeResult& b) {
    double sum = 0;
    for (size_t v = 0; v < b.scene.vertex_count(); ++v) sum += b.transfer.vertex(v)[0];
    return sum / double(b.scene.vertex_count());
  };
  EXPECT_NEAR(mean_t0(one.value()) / mean_t0(direct.value()), 1.0, 0.05);
}

TEST(Bake, FinalRaysCanBeSkipped) {
  BakeOptions o = RefinedOptions(2000);
  o.final_rays = false;
  Result<BakeResult> bake = BakeBox(o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  EXPECT_EQ(bake->rays, nullptr);
  for (const StageSpan& s : bake->timeline) EXPECT_NE(s.stage, "final_bvh");
}

// A bake with glossy matrices holds one per final vertex, the same bits on one thread as on all;
// an open vertex's is the identity (the box's top), and the memory estimate counts them.
TEST(Bake, GlossyMatricesCoverTheFinalMeshAndDoNotDependOnThreads) {
  BakeOptions o = RefinedOptions(1200);
  o.glossy = GlossyOptions{};
  auto all = BakeBox(o);
  ASSERT_TRUE(all.ok()) << all.status().message();
  const size_t stride = MatrixStride(all->context);
  ASSERT_EQ(all->matrices.size(), all->scene.vertex_count() * stride);
  // Refined on the specular, every matrix came from its transfer's rays; refined on the diffuse
  // transfer alone, the matrices are traced afterwards with rays of their own.
  EXPECT_EQ(all->matrix_rays, 0u);
  BakeOptions afterwards = o;
  afterwards.glossy->refine_on_specular = false;
  auto traced_after = BakeBox(afterwards);
  ASSERT_TRUE(traced_after.ok()) << traced_after.status().message();
  EXPECT_GT(traced_after->matrix_rays, 0u);
  Result<BakeResult> one = InvalidInput("not run");
  tbb::task_arena(1).execute([&] { one = BakeBox(o); });
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one->matrices, all->matrices);
  size_t open = 0;
  for (size_t v = 0; v < all->scene.vertex_count(); ++v) open += all->matrices[v * stride] == 1.0f;
  EXPECT_GT(open, 0u);
  EXPECT_LT(open, all->scene.vertex_count());
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  BakeOptions diffuse = o;
  diffuse.glossy.reset();
  EXPECT_GT(EstimatedPeakBytes(scene.value(), o),
            EstimatedPeakBytes(scene.value(), diffuse) + 4.0 * double(stride) * 600);
}

// On the field's 1.5M vertices in RGB with a bounce, 768 floats a matrix: held whole they would take
// 9 GB with the CPCA's copy, streamed a sample's and a chunk's.
TEST(Bake, TheMemoryEstimateCountsStreamedMatricesAsASample) {
  Scene field;
  field.positions.assign(3 * 1500000, 0.0f);
  field.triangles.assign(3 * 3000000, 0);
  field.albedo.assign(3 * 1500000, 0.5f);
  field.albedo[0] = 0.9f;  // coloured: three channels
  BakeOptions o = DefaultBakeOptions(64);
  o.bounces = 1;
  o.glossy = GlossyOptions{};
  BakeOptions held = o;
  held.glossy->stream_above = 2000000;
  const double matrices = 8.0 * 768 * 1.5e6;
  EXPECT_GT(EstimatedPeakBytes(field, held), matrices);
  // 4.1 GB against 12.3 GB when written: the sample, twice, is 0.8 GB of it.
  EXPECT_LT(EstimatedPeakBytes(field, o), 0.4 * EstimatedPeakBytes(field, held));
}

// Above GlossyOptions::stream_above vertices the matrices are streamed into their CPCA and never
// held: on a sphere over an occluding ground, with and without bounces, the result holds no matrices,
// the file's clusters and weights cover the written vertices (the ground's are stripped), the
// reported error is the one the streamed CPCA has against the matrices held whole, the estimate
// counts a sample instead of every matrix, and the bytes do not depend on the thread count.
TEST(Bake, LargeGlossyBakesStreamTheirMatricesIntoTheirCpca) {
  // Refined on the exit score with bounces, refinement's matrices give way to the stream.
  for (const auto& [bounces, budget] : {std::pair{0, 0}, {1, 0}, {1, 1500}}) {
    const auto bake = [&](size_t stream_above) {
      BakeOptions o = DefaultBakeOptions(64, size_t(budget));
      o.bounces = bounces;
      o.glossy = GlossyOptions{.stream_above = stream_above};
      return BakeSphereOnGround(true, o);
    };
    Result<BakeResult> held = bake(kStreamMatricesAbove), streamed = bake(100);
    ASSERT_TRUE(held.ok() && streamed.ok()) << streamed.status().message();
    ASSERT_FALSE(held->matrices.empty());
    EXPECT_TRUE(streamed->matrices.empty());
    EXPECT_EQ(streamed->matrix_form.per_channel, bounces > 0);
    if (!budget) {
      EXPECT_EQ(streamed->matrix_rays, held->matrix_rays * 2)
          << "a sample of every vertex, then every vertex";
    }
    const GlossyFileData& g = *streamed->glossy;
    ASSERT_EQ(g.cluster.size(), streamed->scene.vertex_count());
    ASSERT_EQ(g.weights.size(), streamed->scene.vertex_count() * g.table.basis);
    // The streamed clusters against the matrices held whole: what the stream reports.
    const size_t floats = held->matrix_form.floats();
    double residual = 0, norm = 0;
    std::vector<float> back(floats);
    const CpcaMatrices cpca{.form = held->matrix_form,
                            .basis = int(g.table.basis),
                            .means = g.table.means,
                            .bases = g.table.bases,
                            .weights = g.weights,
                            .cluster = g.cluster};
    for (size_t v = 0; v < streamed->scene.vertex_count(); ++v) {
      CpcaMatrix(cpca, v, back.data());
      for (size_t i = 0; i < floats; ++i) {
        const double x = held->matrices[v * floats + i];
        residual += (back[i] - x) * (back[i] - x), norm += x * x;
      }
    }
    EXPECT_LT(std::sqrt(residual / norm), 0.02 + 1e-3) << "bounces " << bounces;
    EXPECT_GT(streamed->cpca_error, 0.0);
    BakeOptions small = DefaultBakeOptions(64, size_t(budget));
    small.bounces = bounces;
    small.glossy = GlossyOptions{.stream_above = 100};
    Result<std::vector<uint8_t>> file = WriteBakeToMemory(small, streamed.value(), small.compress);
    ASSERT_TRUE(file.ok()) << file.status().message();
    Result<BakeResult> one = InvalidInput("not run");
    tbb::task_arena(1).execute([&] { one = bake(100); });
    ASSERT_TRUE(one.ok());
    Result<std::vector<uint8_t>> one_file = WriteBakeToMemory(small, one.value(), small.compress);
    ASSERT_TRUE(one_file.ok());
    EXPECT_EQ(one_file.value(), file.value()) << "bounces " << bounces;
  }
}

}  // namespace
}  // namespace prt
