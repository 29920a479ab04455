// Refinement: conforming, valid, deterministic, and better than uniform where it matters.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <map>
#include <numbers>
#include <random>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/light.h"
#include "pipeline/measure.h"
#include "pipeline/refine/edge_table.h"
#include "pipeline/refine/flat_table.h"
#include "pipeline/refine/predicates.h"
#include "pipeline/transfer/matrix.h"
#include "tests/fixtures.h"

namespace prt {
namespace {

Result<BakeResult> BakeRefined(const std::string& source, RefineOptions r, int rays = 256) {
  BakeOptions o = DefaultBakeOptions(rays);
  o.vertex_values = VertexValues::kPoint;  // the values refinement itself traced
  o.refine = r;
  return testing::LoadAndBake(source, o);
}

using PosKey = std::array<float, 3>;
PosKey At(const Scene& s, uint32_t v) {
  return {s.positions[3 * v], s.positions[3 * v + 1], s.positions[3 * v + 2]};
}

using DirectedEdges = std::map<std::pair<PosKey, PosKey>, int>;

// How often each directed edge (by position) is used by a triangle.
DirectedEdges CountDirectedEdges(const Scene& s) {
  DirectedEdges directed;
  for (size_t t = 0; t < s.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k)
      ++directed[{At(s, s.triangles[3 * t + k]), At(s, s.triangles[3 * t + (k + 1) % 3])}];
  return directed;
}

// A conforming, consistently oriented mesh uses each interior edge once in each direction and
// each boundary edge once.
void CheckConforming(const Scene& s) {
  for (const auto& [edge, count] : CountDirectedEdges(s))
    EXPECT_EQ(count, 1) << "an edge is used twice in one direction";
}

// Total length of boundary edges: refinement may subdivide the boundary but not add to it.
double BoundaryLength(const Scene& s) {
  const DirectedEdges directed = CountDirectedEdges(s);
  double length = 0;
  for (const auto& [edge, count] : directed)
    if (!directed.count({edge.second, edge.first})) {
      double d = 0;
      for (int a = 0; a < 3; ++a)
        d += (double(edge.first[a]) - edge.second[a]) * (double(edge.first[a]) - edge.second[a]);
      length += std::sqrt(d);
    }
  return length;
}

TEST(Refine, StaysConformingAcrossHardEdgesAfterThousandsOfSplits) {
  Result<Scene> initial = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(initial.ok());
  const double initial_boundary = BoundaryLength(initial.value());
  for (bool uniform : {false, true}) {
    RefineOptions r;
    r.budget = 8000;
    r.uniform = uniform;
    r.min_edge = 0;
    auto bake = BakeRefined("builtin:box-on-plane", r, 64);
    ASSERT_TRUE(bake.ok());
    EXPECT_GT(bake->refine.splits, 2000u);
    CheckConforming(bake->scene);
    // No T-junction and no crack: the only open edges are the initial boundary, subdivided
    // (a crack or a hanging vertex would add open length inside the surface).
    EXPECT_NEAR(BoundaryLength(bake->scene), initial_boundary, 1e-4 * initial_boundary);
  }
}

TEST(Refine, NoDegenerateOrFlippedTriangles) {
  for (const char* source : {"builtin:box-on-plane", "builtin:sphere-on-plane"}) {
    RefineOptions r;
    r.budget = 6000;
    auto bake = BakeRefined(source, r, 64);
    ASSERT_TRUE(bake.ok());
    const Scene& s = bake->scene;
    for (size_t t = 0; t < s.triangle_count(); ++t) {
      const float* p[3];
      for (int k = 0; k < 3; ++k) p[k] = &s.positions[3 * size_t(s.triangles[3 * t + k])];
      ASSERT_FALSE(IsDegenerate(p[0], p[1], p[2])) << source << " triangle " << t;
      double e1[3], e2[3], n[3], vn[3] = {0, 0, 0};
      for (int a = 0; a < 3; ++a) e1[a] = p[1][a] - p[0][a], e2[a] = p[2][a] - p[0][a];
      n[0] = e1[1] * e2[2] - e1[2] * e2[1], n[1] = e1[2] * e2[0] - e1[0] * e2[2],
      n[2] = e1[0] * e2[1] - e1[1] * e2[0];
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) vn[a] += s.normals[3 * size_t(s.triangles[3 * t + k]) + a];
      ASSERT_GT(n[0] * vn[0] + n[1] * vn[1] + n[2] * vn[2], 0)
          << source << " triangle " << t << " is flipped";
    }
  }
}

TEST(Refine, OpenFlatPlaneIsNeverRefined) {
  RawMesh m;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i <= 4; ++i) m.positions.insert(m.positions.end(), {float(i), 0.0f, float(j)});
  for (uint32_t j = 0; j < 4; ++j)
    for (uint32_t i = 0; i < 4; ++i) {
      const uint32_t a = j * 5 + i, b = a + 1, c = a + 5, d = c + 1;
      m.corner_position.insert(m.corner_position.end(), {a, c, d, a, d, b});
    }
  Result<Scene> plane = BuildScene(m, "plane", {}, nullptr);
  ASSERT_TRUE(plane.ok());
  // Glossy too: every matrix is the identity and every transfer the same, and so is what a runtime
  // shows between the vertices.
  for (bool glossy : {false, true})
    for (Estimator e :
         {Estimator::kRelative, Estimator::kAbsolute, Estimator::kCurvature, Estimator::kSampled}) {
      BakeOptions o;
      o.transfer.rays = 256;
      o.refine = RefineOptions{};
      o.refine->budget = 1000;
      o.refine->estimator = e;
      if (glossy) {
        o.glossy = GlossyOptions{.brdf = {BrdfModel::kPhong, 20, 1}, .f0 = {0.9f, 0.9f, 0.9f}};
        o.measure_samples = 500;
        o.environment = ProceduralSky();
      }
      auto bake = RunBake(plane.value(), o);
      ASSERT_TRUE(bake.ok()) << bake.status().message();
      EXPECT_EQ(bake->scene.triangle_count(), 32u) << EstimatorName(e) << (glossy ? " glossy" : "");
      if (glossy) {
        EXPECT_LT(bake->glossy_error.exit_rms, 1e-5) << EstimatorName(e);
      }
    }
}

// Distance in the ground plane from (x, z) to the box's footprint [-0.3, 0.3]^2.
double FootprintDistance(float x, float z) {
  const double dx = std::max(0.0, std::abs(x) - 0.3), dz = std::max(0.0, std::abs(z) - 0.3);
  return std::sqrt(dx * dx + dz * dz);
}

TEST(Refine, BoxSceneConcentratesVerticesAroundTheBoxAndItsShadow) {
  RefineOptions r;
  r.budget = 3000;
  auto bake = BakeRefined("builtin:box-on-plane", r);
  ASSERT_TRUE(bake.ok());
  size_t near = 0, far = 0;
  for (size_t v = 0; v < bake->scene.vertex_count(); ++v) {
    const float* p = &bake->scene.positions[3 * v];
    if (p[1] != 0 || std::abs(p[0]) > 1 || std::abs(p[2]) > 1) continue;  // ground only
    const double d = FootprintDistance(p[0], p[2]);
    if (d > 0 && d < 0.25) ++near;
    if (d > 0.6) ++far;
  }
  // Areas of the two regions of the 2 x 2 ground: the ring 0 < d < 0.25 around the 0.6 x 0.6
  // footprint, and what lies beyond d = 0.6 (computed on a fine grid, independently of the mesh).
  double near_area = 0, far_area = 0;
  const int n = 400;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double d = FootprintDistance(float(-1 + 2 * (i + 0.5) / n), float(-1 + 2 * (j + 0.5) / n));
      if (d > 0 && d < 0.25) near_area += 4.0 / (n * n);
      if (d > 0.6) far_area += 4.0 / (n * n);
    }
  EXPECT_GT(double(near) / near_area, 4 * double(far) / far_area);
}

// The box scene with a black albedo and a glossy BRDF: its diffuse transfer is zero everywhere, and
// only the specular shows the box's shadow and contact.
Result<BakeResult> BakeBlackGlossyBox(bool refine_on_specular, size_t budget) {
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene("builtin:box-on-plane"));
  std::fill(scene.albedo.begin(), scene.albedo.end(), 0.0f);
  BakeOptions o = DefaultBakeOptions(128, budget);
  o.vertex_values = VertexValues::kPoint;
  o.glossy = GlossyOptions{
      .brdf = {BrdfModel::kGgx, 1, 0.5f}, .f0 = {0.9f, 0.9f, 0.9f}, .refine_on_specular = refine_on_specular};
  return RunBake(std::move(scene), o);
}

TEST(Refine, AGlossyBakeRefinesWhereOnlyTheSpecularChanges) {
  // Scored on the diffuse transfer alone, nothing differs from anything: nothing is split.
  auto diffuse = BakeBlackGlossyBox(false, 3000);
  ASSERT_TRUE(diffuse.ok()) << diffuse.status().message();
  EXPECT_EQ(diffuse->scene.triangle_count(), diffuse->initial_triangles);
  // Scored on the exit radiance, the budget goes around the box, as a diffuse bake's does.
  auto glossy = BakeBlackGlossyBox(true, 3000);
  ASSERT_TRUE(glossy.ok()) << glossy.status().message();
  const Scene& s = glossy->scene;
  EXPECT_GE(s.triangle_count(), 3000u);
  CheckConforming(s);
  size_t near = 0, far = 0;
  for (size_t v = glossy->initial_vertices; v < s.vertex_count(); ++v) {
    const float* p = &s.positions[3 * v];
    if (p[1] != 0) continue;  // ground only
    const double d = FootprintDistance(p[0], p[2]);
    near += d > 0 && d < 0.25;
    far += d > 0.6;
  }
  EXPECT_GT(near, 4 * far) << near << " near the box, " << far << " far from it";
  // Every new vertex's matrix was traced where it stands: tracing it again from its faces in the
  // final mesh gives the same bits for most (NewVerticesCarryTheirOwnTracedTransfer says why not all).
  ASSERT_EQ(glossy->matrices.size(), s.vertex_count() * MatrixStride(glossy->context));
  const PointSectors sectors = VertexSectors(s, 0, glossy->context.ray_offset);
  const size_t stride = MatrixStride(glossy->context);
  std::vector<float> m(stride);
  size_t compared = 0, identical = 0;
  for (size_t v = glossy->initial_vertices; v < s.vertex_count(); v += 3, ++compared) {
    PointMatrix(glossy->context, &s.positions[3 * v], &s.normals[3 * v], m.data(), ViewOf(sectors, v));
    identical += std::memcmp(m.data(), &glossy->matrices[v * stride], stride * sizeof(float)) == 0;
  }
  EXPECT_GT(compared, 100u);
  EXPECT_GT(identical, compared * 8 / 10);
}

TEST(Refine, GlossyRefinementLowersTheMeasuredExitErrorBelowUniforms) {
  // At the same triangle count, against the exit radiance traced at 4,000 points and 16 views each.
  double error[2];
  for (bool uniform : {false, true}) {
    Result<Scene> scene = LoadScene("builtin:box-on-plane");
    ASSERT_TRUE(scene.ok());
    BakeOptions o = DefaultBakeOptions(128, 3000);
    o.vertex_values = VertexValues::kPoint;
    o.refine->uniform = uniform;
    o.glossy = GlossyOptions{.brdf = {BrdfModel::kPhong, 16, 1}, .f0 = {0.5f, 0.5f, 0.5f}};
    o.measure_samples = 4000;
    o.environment = ProceduralSky();
    auto bake = RunBake(std::move(scene.value()), o);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    error[uniform] = bake->glossy_error.exit_rms;
  }
  EXPECT_GT(error[0], 0);
  EXPECT_LT(error[0], 0.8 * error[1]) << "adaptive " << error[0] << ", uniform " << error[1];
}

TEST(Refine, AdaptiveBeatsUniformOnTheBoxSceneAtTheSameBudget) {
  const ShLight light = ProjectEnvironment(ProceduralSky(), 3);
  double rms[2];
  for (bool uniform : {false, true}) {
    RefineOptions r;
    r.budget = 3000;
    r.uniform = uniform;
    auto bake = BakeRefined("builtin:box-on-plane", r, 512);
    ASSERT_TRUE(bake.ok());
    rms[uniform] = MeasureError(bake->context, bake->scene, bake->transfer, light, 8000).transfer_rms;
  }
  EXPECT_LT(rms[0], 0.65 * rms[1]) << "adaptive " << rms[0] << " uniform " << rms[1];
}

// A budget the input already meets refines nothing and traces no midpoint: the bake casts the
// initial transfer's rays and no more.
TEST(Refine, ABudgetAtOrBelowTheInputsCountTracesNoMidpoint) {
  for (const size_t budget : {size_t(100), size_t(240)}) {  // the box on its plane has 240 triangles
    RefineOptions r;
    r.budget = budget;
    auto bake = BakeRefined("builtin:box-on-plane", r, 64);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    EXPECT_EQ(bake->scene.triangle_count(), 240u);
    EXPECT_EQ(bake->refine.midpoint_samples, 0u) << "budget " << budget;
    EXPECT_EQ(bake->refine.rays_cast, 0u) << "budget " << budget;
  }
}

TEST(Refine, BudgetIsMetWithinOneLongestEdgePath) {
  for (size_t budget : {500u, 1234u, 4000u}) {
    RefineOptions r;
    r.budget = budget;
    auto bake = BakeRefined("builtin:sphere-on-plane", r, 64);
    ASSERT_TRUE(bake.ok());
    EXPECT_GE(bake->scene.triangle_count(), budget);
    EXPECT_LE(bake->scene.triangle_count(), budget + 64);
    EXPECT_EQ(bake->refine.overshoot, bake->scene.triangle_count() - budget);
  }
}

TEST(Refine, OneAndTwoThreadsGiveIdenticalMeshesAndTransfer) {
  BakeResult results[2];
  for (int threads : {1, 2}) {
    tbb::task_arena arena(threads);
    arena.execute([&] {
      RefineOptions r;
      r.budget = 2500;
      auto bake = BakeRefined("builtin:sphere-on-plane", r, 128);
      ASSERT_TRUE(bake.ok());
      results[threads - 1] = std::move(bake).value();
    });
  }
  EXPECT_EQ(results[0].scene.triangles, results[1].scene.triangles);
  ASSERT_EQ(results[0].scene.positions.size(), results[1].scene.positions.size());
  EXPECT_EQ(0, std::memcmp(results[0].scene.positions.data(), results[1].scene.positions.data(),
                           results[0].scene.positions.size() * sizeof(float)));
  ASSERT_EQ(results[0].transfer.coeffs.size(), results[1].transfer.coeffs.size());
  EXPECT_EQ(0, std::memcmp(results[0].transfer.coeffs.data(), results[1].transfer.coeffs.data(),
                           results[0].transfer.coeffs.size() * sizeof(float)));
}

TEST(Refine, NewVerticesCarryTheirOwnTracedTransfer) {
  // A new vertex is traced where it stands (or is its midpoint sample, traced there), never
  // interpolated. Tracing it again from its faces in the final mesh gives the same bits where the
  // origins' tangent steps (transfer.h) change no ray, and within a few rays' worth where a ray
  // grazes an edge: its faces at the split and in the final mesh differ. Vertices at contacts,
  // whose one-sided limits differ, are left out (the trace from the point itself differs there).
  for (Estimator e : {Estimator::kSampled, Estimator::kCurvature}) {
    RefineOptions r;
    r.budget = 1500;
    r.estimator = e;
    auto bake = BakeRefined("builtin:box-on-plane", r, 128);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    const Scene& s = bake->scene;
    const PointSectors sectors = VertexSectors(s, 0, bake->context.ray_offset);
    std::vector<float> weights(bake->context.directions.size()), t(bake->transfer.stride());
    std::vector<float> from_point(t.size());
    // t0 of one ray straight along the normal: (rho / pi) Y0 (4 pi / directions).
    const double one_ray = 0.8 / std::numbers::pi * 0.282095 * bake->context.directions.weight;
    size_t compared = 0, identical = 0;
    for (size_t v = bake->initial_vertices; v < s.vertex_count(); v += 3) {
      PointTransfer(bake->context, &s.positions[3 * v], &s.normals[3 * v], &s.albedo[3 * v], t.data(),
                    weights, ViewOf(sectors, v));
      PointTransfer(bake->context, &s.positions[3 * v], &s.normals[3 * v], &s.albedo[3 * v],
                    from_point.data(), weights);
      if (std::abs(t[0] - from_point[0]) > 3 * one_ray) continue;  // at a contact
      ++compared;
      identical += std::memcmp(t.data(), bake->transfer.vertex(v), t.size() * sizeof(float)) == 0;
      EXPECT_NEAR(t[0], bake->transfer.vertex(v)[0], 3 * one_ray) << EstimatorName(e) << " vertex " << v;
    }
    EXPECT_GT(compared, 100u);
    EXPECT_GT(identical, compared * 8 / 10) << EstimatorName(e);
  }
}

TEST(Refine, ToleranceStopsRefinementAndTighterMeansFiner) {
  size_t triangles[2];
  int i = 0;
  for (double tolerance : {0.2, 0.05}) {
    RefineOptions r;
    r.tolerance = tolerance;
    auto bake = BakeRefined("builtin:box-on-plane", r, 128);
    ASSERT_TRUE(bake.ok());
    triangles[i++] = bake->scene.triangle_count();
  }
  EXPECT_GT(triangles[0], 240u);
  EXPECT_GT(triangles[1], triangles[0]);
}

// A target RMS stops refinement once the sampled estimate of the surface's RMS interpolation error
// reaches it, a tighter one refines further, and the estimate agrees with the error measured at
// points spread over the surface (against their own traced transfer) within a factor of two.
TEST(Refine, TargetRmsStopsAtItsEstimateAndTheEstimateIsMeasured) {
  const ShLight light = ProjectEnvironment(ProceduralSky(), 3);
  size_t triangles[2];
  int i = 0;
  for (const double target : {0.02, 0.01}) {
    RefineOptions r;
    r.target_rms = target;
    auto bake = BakeRefined("builtin:box-on-plane", r, 512);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    EXPECT_EQ(bake->refine.stop, RefineStop::kTarget);
    EXPECT_LE(bake->refine.estimated_rms, target);
    EXPECT_GT(bake->refine.estimated_rms, 0.5 * target);  // it stopped once there, not long after
    const double measured =
        MeasureError(bake->context, bake->scene, bake->transfer, light, 8000).transfer_rms;
    EXPECT_GT(measured, 0.5 * bake->refine.estimated_rms) << target;
    EXPECT_LT(measured, 2.0 * bake->refine.estimated_rms) << target;
    triangles[i++] = bake->scene.triangle_count();
  }
  EXPECT_GT(triangles[0], 240u);
  EXPECT_GT(triangles[1], triangles[0]);
  RefineOptions r;
  r.target_rms = 0.01;
  r.estimator = Estimator::kRelative;
  EXPECT_FALSE(CheckRefineOptions(r).ok());
  r.estimator = Estimator::kSampled;
  r.target_rms = -1;
  EXPECT_FALSE(CheckRefineOptions(r).ok());
}

// Triangles that can never be split still count in the target's estimate: an input that --min-edge
// keeps whole estimates its own error (near the measured one) and stops as out of reach, not as met.
// A glossy bake's target is met on its exit score (the samples scored as they are traced, the stuck
// triangles' included), and a tighter one costs more triangles and measures less exit error.
TEST(Refine, AGlossyTargetRmsStopsAtItsEstimate) {
  double measured[2];
  size_t triangles[2];
  int i = 0;
  for (const double target : {0.03, 0.015}) {
    BakeOptions o = DefaultBakeOptions(256);
    o.vertex_values = VertexValues::kPoint;
    o.refine = RefineOptions{};
    o.refine->target_rms = target;
    o.glossy = GlossyOptions{.brdf = {BrdfModel::kPhong, 16, 1}, .f0 = {0.5f, 0.5f, 0.5f}};
    o.measure_samples = 4000;
    o.environment = ProceduralSky();
    auto bake = testing::LoadAndBake("builtin:box-on-plane", o);
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    EXPECT_EQ(bake->refine.stop, RefineStop::kTarget) << target;
    EXPECT_LE(bake->refine.estimated_rms, target);
    EXPECT_GT(bake->refine.estimated_rms, 0.5 * target);
    measured[i] = bake->glossy_error.exit_rms;
    triangles[i++] = bake->scene.triangle_count();
  }
  EXPECT_GT(triangles[1], triangles[0]);
  EXPECT_LT(measured[1], measured[0]);
}

TEST(Refine, TargetRmsCountsTheTrianglesThatCannotBeSplit) {
  RefineOptions r;
  r.target_rms = 0.001;
  r.min_edge = 100;
  auto bake = BakeRefined("builtin:box-on-plane", r, 512);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  EXPECT_EQ(bake->scene.triangle_count(), 240u);
  EXPECT_EQ(bake->refine.stop, RefineStop::kNothingLeft);
  const double measured =
      MeasureError(bake->context, bake->scene, bake->transfer, ProjectEnvironment(ProceduralSky(), 3), 8000)
          .transfer_rms;
  EXPECT_GT(bake->refine.estimated_rms, 0.5 * measured);
  EXPECT_LT(bake->refine.estimated_rms, 2.0 * measured);
}

// The edge table against a std::map on random adds, replacements and erasures, with edges of up to
// five triangles (the side list) and growth from empty (rehashing).
TEST(EdgeTable, AgreesWithAMapUnderRandomAddsReplacesAndErases) {
  EdgeTable table;
  std::map<uint64_t, std::vector<uint32_t>> reference;
  std::mt19937_64 rng(7);
  const auto random_key = [&] { return (uint64_t(rng() % 300) << 32) | (rng() % 300); };
  for (int op = 0; op < 200000; ++op) {
    const uint64_t key = random_key();
    auto it = reference.find(key);
    const int what = int(rng() % 10);
    if (what < 6 && (it == reference.end() || it->second.size() < 5)) {
      const uint32_t t = uint32_t(rng() % 1000000);
      table.Add(key, t);
      reference[key].push_back(t);
    } else if (what < 8 && it != reference.end()) {
      const uint32_t from = it->second[rng() % it->second.size()], to = uint32_t(rng() % 1000000);
      table.Replace(key, from, to);
      for (uint32_t& t : it->second)
        if (t == from) t = to;
    } else if (it != reference.end()) {
      table.Erase(key);
      reference.erase(it);
    } else {
      EXPECT_FALSE(table.Contains(key));
    }
  }
  ASSERT_EQ(table.size(), reference.size());
  ASSERT_GT(reference.size(), 10000u);
  for (const auto& [key, triangles] : reference) {
    const EdgeTable::Triangles got = table.Get(key);
    ASSERT_EQ(std::vector<uint32_t>(got.begin(), got.end()), triangles) << key;
  }
  EXPECT_THROW(table.Get(UINT64_MAX - 1), std::out_of_range);
}

// Three fins on one spine (a non-manifold edge): every split of the spine reaches all three.
TEST(Refine, NonManifoldSpineSplitsInEveryFin) {
  Scene scene;
  const float tips[3][3] = {{1, 0.5f, 0}, {-0.5f, 0.5f, 0.87f}, {-0.5f, 0.5f, -0.87f}};
  for (const auto& tip : tips) {
    const uint32_t base = uint32_t(scene.vertex_count());
    scene.positions.insert(scene.positions.end(), {0, 0, 0, 0, 1, 0, tip[0], tip[1], tip[2]});
    const std::array<double, 3> n = TriangleNormal(&scene.positions[3 * base], &scene.positions[3 * base + 3],
                                                   &scene.positions[3 * base + 6]);
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; ++k) {
      scene.normals.insert(scene.normals.end(), {float(n[0] / len), float(n[1] / len), float(n[2] / len)});
      scene.albedo.insert(scene.albedo.end(), {0.8f, 0.8f, 0.8f});
      scene.object_id.push_back(0);
    }
    scene.triangles.insert(scene.triangles.end(), {base, base + 1, base + 2});
  }
  scene.object_names = {"fins"};
  BakeOptions o;
  o.transfer.rays = 16;
  o.transfer.mode = TransferMode::kUnshadowed;
  RefineOptions r;
  r.uniform = true;
  r.budget = 300;
  o.refine = r;
  Result<BakeResult> bake = RunBake(scene, o);
  ASSERT_TRUE(bake.ok());
  // Triangles per undirected position edge, and the length of the edges that three share.
  std::map<std::pair<PosKey, PosKey>, int> count;
  const Scene& s = bake->scene;
  for (size_t t = 0; t < s.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      PosKey a = At(s, s.triangles[3 * t + k]), b = At(s, s.triangles[3 * t + (k + 1) % 3]);
      if (b < a) std::swap(a, b);
      ++count[{a, b}];
    }
  double spine = 0;
  int spine_edges = 0;
  for (const auto& [edge, n] : count) {
    ASSERT_LE(n, 3);
    if (n == 3) {
      ++spine_edges;
      spine += std::sqrt(std::pow(edge.first[0] - edge.second[0], 2) +
                         std::pow(edge.first[1] - edge.second[1], 2) +
                         std::pow(edge.first[2] - edge.second[2], 2));
    }
  }
  EXPECT_GE(spine_edges, 4);  // the spine was split, and every split reached all three fins
  EXPECT_NEAR(spine, 1.0, 1e-5);
}

// The flat table keeps the first value stored under a key, finds what it holds and nothing else,
// and survives erasures in the middle of probe runs (many keys in a small table).
TEST(FlatTable, InsertKeepsTheFirstValueAndEraseKeepsTheRestReachable) {
  FlatTable<uint32_t> table;
  std::map<uint64_t, uint32_t> reference;
  std::mt19937_64 rng(11);
  for (int op = 0; op < 100000; ++op) {
    const uint64_t key = rng() % 5000;
    if (rng() % 3) {
      const uint32_t value = uint32_t(rng());
      const auto [stored, inserted] = table.Insert(key, value);
      const auto [it, reference_inserted] = reference.emplace(key, value);
      ASSERT_EQ(inserted, reference_inserted);
      ASSERT_EQ(*stored, it->second);
    } else {
      ASSERT_EQ(table.Erase(key), reference.erase(key) == 1);
    }
  }
  ASSERT_EQ(table.size(), reference.size());
  for (uint64_t key = 0; key < 5000; ++key) {
    const uint32_t* found = table.Find(key);
    const auto it = reference.find(key);
    ASSERT_EQ(found != nullptr, it != reference.end()) << key;
    if (found) {
      EXPECT_EQ(*found, it->second);
    }
  }
}
}  // namespace
}  // namespace prt
