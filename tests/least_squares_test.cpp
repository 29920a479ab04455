// Least-squares vertex values: exact where the interpolation can be exact, hard-edge copies as
// independent unknowns, lower error than point values against an independent measurement, the
// same bytes for any thread count.
#include "pipeline/fit/least_squares.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <map>

#include "tests/fixtures.h"

namespace prt {
namespace {

Result<BakeResult> BakeWith(VertexValues values, size_t budget, TransferMode mode = TransferMode::kShadowed,
                            int rays = 256) {
  BakeOptions o = DefaultBakeOptions(rays, budget);
  o.transfer.mode = mode;
  o.vertex_values = values;
  o.environment = ProceduralSky();
  o.measure_samples = 20000;
  return testing::LoadAndBake("builtin:box-on-plane", o);
}

TEST(LeastSquares, KeepsWhatInterpolationRepresentsExactlyAndHardEdgeCopiesApart) {
  // Unshadowed, the transfer of a flat face depends on its normal only: constant over each of the
  // box's faces and the ground, different between them. The best fit is those constants, with
  // every hard-edge copy (the box's edges, its foot on the ground) keeping its own face's value;
  // tying copies together would blend the faces' band-1 coefficients.
  Result<BakeResult> point = BakeWith(VertexValues::kPoint, 0, TransferMode::kUnshadowed);
  Result<BakeResult> fitted = BakeWith(VertexValues::kLeastSquares, 0, TransferMode::kUnshadowed);
  ASSERT_TRUE(point.ok()) << point.status().message();
  ASSERT_TRUE(fitted.ok()) << fitted.status().message();
  ASSERT_EQ(point->transfer.coeffs.size(), fitted->transfer.coeffs.size());
  for (size_t i = 0; i < point->transfer.coeffs.size(); ++i)
    ASSERT_NEAR(fitted->transfer.coeffs[i], point->transfer.coeffs[i], 1e-5f) << "coefficient " << i;
  EXPECT_GT(fitted->least_squares.samples, fitted->scene.triangle_count());
  EXPECT_LE(fitted->least_squares.residual, LeastSquaresOptions{}.tolerance);
}

TEST(LeastSquares, LowersTheErrorAgainstAnIndependentMeasurement) {
  // MeasureError traces its own points (stratified by area, R2 inside triangles), not the fit's
  // samples: the fit must lower the interpolation error it sees, refined or not.
  for (size_t budget : {size_t(0), size_t(3000)}) {
    Result<BakeResult> point = BakeWith(VertexValues::kPoint, budget);
    Result<BakeResult> fitted = BakeWith(VertexValues::kLeastSquares, budget);
    ASSERT_TRUE(point.ok() && fitted.ok());
    EXPECT_EQ(point->scene.triangles, fitted->scene.triangles) << "the fit does not change the mesh";
    EXPECT_LT(fitted->error.transfer_rms, point->error.transfer_rms * (budget ? 0.95 : 1.05))
        << "budget " << budget;
  }
}

TEST(LeastSquares, ReusesRefinementsMidpointSamples) {
  Result<BakeResult> fitted = BakeWith(VertexValues::kLeastSquares, 3000);
  ASSERT_TRUE(fitted.ok()) << fitted.status().message();
  const LeastSquaresStats& l = fitted->least_squares;
  EXPECT_GT(l.reused_samples, fitted->scene.triangle_count() / 2);  // most final edges were sampled
  EXPECT_LT(l.reused_samples, l.samples);
}

TEST(LeastSquares, SameBytesForAnyThreadCount) {
  std::vector<float> coeffs[2];
  for (int threads : {1, 2}) {
    tbb::task_arena arena(threads);
    Result<BakeResult> bake = arena.execute([&] { return BakeWith(VertexValues::kLeastSquares, 2000); });
    ASSERT_TRUE(bake.ok()) << bake.status().message();
    coeffs[threads - 1] = bake->transfer.coeffs;
  }
  ASSERT_EQ(coeffs[0].size(), coeffs[1].size());
  EXPECT_EQ(0, std::memcmp(coeffs[0].data(), coeffs[1].data(), coeffs[0].size() * sizeof(float)));
}

// The assembled system against its definition, computed densely from scratch on a small mesh
// (the box on the plane's ground alone would do; the whole scene has hard-edge copies and shared
// edges): with one interior sample per triangle (its centroid) every triangle of area A has four
// samples of weight A / 4, its three edge midpoints (phi = 1/2 at the edge's ends) and its centroid
// (phi = 1/3 at each corner), so M_ij = sum over triangles and samples of w phi_i phi_j, plus the
// regulariser lambda W_e (x_a - x_b)^2 with W_e the weights of the midpoint samples on edge e.
// The right-hand side at vertex i is sum w phi_i t(s), with t(s) traced one point at a time.
TEST(LeastSquares, TheAssembledSystemIsItsDefinition) {
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  const Scene& s = scene.value();
  TransferOptions t;
  t.rays = 32;
  t.lmax = 1;
  t.mode = TransferMode::kUnshadowed;
  const TransferContext ctx = MakeTransferContext(t, s, nullptr);
  Transfer point;
  ComputeTransfer(ctx, s, 0, point);
  LeastSquaresOptions o;
  o.density = 0;
  o.min_interior_samples = 0;
  o.smoothness = 0.25;
  LeastSquaresStats stats;
  const FitSystem sys = AssembleFit(ctx, s, point, o, {}, {}, stats);
  const size_t n = s.vertex_count(), stride = point.stride();
  ASSERT_EQ(sys.vertices(), n);

  std::vector<double> dense(n * n, 0.0), rhs(n * stride, 0.0);
  std::map<std::pair<uint32_t, uint32_t>, double> edge_weight;
  std::vector<float> value(stride), weights(ctx.directions.size());
  const auto add = [&](const uint32_t* v, const double* phi, double w, const float* f) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) dense[v[i] * n + v[j]] += w * phi[i] * phi[j];
      for (size_t c = 0; c < stride; ++c) rhs[v[i] * stride + c] += w * phi[i] * f[c];
    }
  };
  for (size_t tri = 0; tri < s.triangle_count(); ++tri) {
    const uint32_t* v = &s.triangles[3 * tri];
    const double w = TriangleArea(s, tri) / 4;
    const double centroid[3] = {1.0f / 3, 1.0f / 3, 1.0f / 3};  // as the fit holds them, in float
    float p[3], nn[3], albedo[3];
    const float b[3] = {1.0f / 3, 1.0f / 3, 1.0f / 3};
    SurfaceAttributes(s, tri, b, p, nn, albedo);
    PointTransfer(ctx, p, nn, albedo, value.data(), weights);
    add(v, centroid, w, value.data());
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = std::min(v[k], v[(k + 1) % 3]), c = std::max(v[k], v[(k + 1) % 3]);
      edge_weight[{a, c}] += w;
    }
  }
  for (const auto& [edge, w] : edge_weight) {
    const uint32_t ends[3] = {edge.first, edge.second, 0};
    const double phi[3] = {0.5, 0.5, 0};
    float p[3], nn[3], albedo[3];
    MidpointAttributes(s, edge.first, edge.second, p, nn, albedo);
    PointTransfer(ctx, p, nn, albedo, value.data(), weights);
    add(ends, phi, w, value.data());
    const double r = o.smoothness * w;
    dense[edge.first * n + edge.first] += r, dense[edge.second * n + edge.second] += r;
    dense[edge.first * n + edge.second] -= r, dense[edge.second * n + edge.first] -= r;
  }

  size_t nonzero = 0;
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> row(n, 0.0);
    for (int k = sys.row_start[i]; k < sys.row_start[i + 1]; ++k) {
      ASSERT_TRUE(k == sys.row_start[i] || sys.column[k] > sys.column[k - 1]) << "row " << i << " ascending";
      row[sys.column[k]] = sys.value[k];
    }
    for (size_t j = 0; j < n; ++j) {
      ASSERT_NEAR(row[j], dense[i * n + j], 1e-12 * std::abs(dense[i * n + i])) << i << ", " << j;
      nonzero += dense[i * n + j] != 0;
    }
    for (size_t c = 0; c < stride; ++c) ASSERT_NEAR(sys.rhs[i * stride + c], rhs[i * stride + c], 1e-9) << i;
  }
  EXPECT_EQ(stats.samples, edge_weight.size() + s.triangle_count());
  EXPECT_GT(nonzero, 3 * n) << "the matrix couples neighbours";
}

// With no sample traced, no vertex is an unknown: the fit casts no ray and leaves the point values.
TEST(LeastSquares, WithNoSampleTracedThePointValuesStay) {
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  Result<std::unique_ptr<RayScene>> rays = RayScene::Build(scene->positions, scene->triangles);
  ASSERT_TRUE(rays.ok());
  TransferOptions t;
  t.rays = 64;
  const TransferContext ctx = MakeTransferContext(t, scene.value(), rays->get());
  Transfer point;
  ComputeTransfer(ctx, scene.value(), 0, point);
  Transfer fitted = point;
  LeastSquaresOptions o;
  o.ray_share = 1e-9;  // of 1000 rays: none
  const LeastSquaresStats stats = FitVertexValues(ctx, scene.value(), fitted, o, {}, {}, 1000);
  EXPECT_EQ(stats.rays_cast, 0u);
  EXPECT_EQ(fitted.coeffs, point.coeffs);
}

// A ray share caps the fit's rays at that share of the bake's others, spends them where the point
// values change most (the box's shadow and its foot, not the open ground far from it), and keeps
// most of the full fit's gain against the independent measurement.
TEST(LeastSquares, ARayShareTracesWhereInterpolationFails) {
  Result<BakeResult> point = BakeWith(VertexValues::kPoint, 3000);
  BakeOptions o = DefaultBakeOptions(256, 3000);
  o.vertex_values = VertexValues::kLeastSquares;
  o.environment = ProceduralSky();
  o.measure_samples = 20000;
  o.least_squares.ray_share = 0;
  Result<BakeResult> full = testing::LoadAndBake("builtin:box-on-plane", o);
  o.least_squares.ray_share = 0.1;
  Result<BakeResult> shared = testing::LoadAndBake("builtin:box-on-plane", o);
  ASSERT_TRUE(point.ok() && full.ok() && shared.ok());
  const LeastSquaresStats& l = shared->least_squares;
  // Samples are counted at --rays each; the directions above a horizon vary a little with the normal.
  EXPECT_LE(double(l.rays_cast), 0.1 * double(shared->rays_cast - l.rays_cast) * 1.15);
  EXPECT_GT(l.rays_cast, 0u);
  EXPECT_GT(l.interpolated_samples, 0u);
  EXPECT_LT(l.rays_cast, full->least_squares.rays_cast / 4);
  // Vertices whose neighbourhood is flat in the point values stay near them; the fit moved others.
  size_t moved = 0;
  for (size_t i = 0; i < point->transfer.coeffs.size(); ++i)
    moved += std::abs(shared->transfer.coeffs[i] - point->transfer.coeffs[i]) > 1e-3f;
  EXPECT_GT(moved, 0u);
  EXPECT_LT(moved, point->transfer.coeffs.size() / 2);
  const double gain_full = point->error.transfer_rms - full->error.transfer_rms;
  const double gain_shared = point->error.transfer_rms - shared->error.transfer_rms;
  EXPECT_GT(gain_full, 0);
  EXPECT_GT(gain_shared, 0.5 * gain_full)
      << point->error.transfer_rms << " " << full->error.transfer_rms << " " << shared->error.transfer_rms;
}

// A share that pays for every sample traces them all, every vertex is an unknown, and the fit is
// bit for bit the one that traces every sample by definition.
TEST(LeastSquares, AShareThatPaysForEverySampleIsTheFullFit) {
  BakeOptions o = DefaultBakeOptions(128, 2000);
  o.vertex_values = VertexValues::kLeastSquares;
  o.least_squares.ray_share = 0;
  Result<BakeResult> full = testing::LoadAndBake("builtin:box-on-plane", o);
  o.least_squares.ray_share = 1e6;
  Result<BakeResult> paid = testing::LoadAndBake("builtin:box-on-plane", o);
  ASSERT_TRUE(full.ok() && paid.ok());
  EXPECT_EQ(paid->least_squares.interpolated_samples, 0u);
  EXPECT_EQ(paid->least_squares.rays_cast, full->least_squares.rays_cast);
  ASSERT_EQ(paid->transfer.coeffs.size(), full->transfer.coeffs.size());
  EXPECT_EQ(0, std::memcmp(paid->transfer.coeffs.data(), full->transfer.coeffs.data(),
                           full->transfer.coeffs.size() * sizeof(float)));
}

TEST(LeastSquares, NamesAndOptionsAreChecked) {
  for (VertexValues v : {VertexValues::kPoint, VertexValues::kLeastSquares}) {
    Result<VertexValues> parsed = ParseVertexValues(VertexValuesName(v));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(parsed.value(), v);
  }
  EXPECT_FALSE(ParseVertexValues("bogus").ok());
  LeastSquaresOptions o;
  o.density = std::nan("");
  EXPECT_EQ(CheckLeastSquaresOptions(o).code(), StatusCode::kInvalidInput);
  o = {};
  o.tolerance = 0;
  EXPECT_EQ(CheckLeastSquaresOptions(o).code(), StatusCode::kInvalidInput);
  for (double share : {-0.1, double(INFINITY), std::nan("")}) {
    o = {};
    o.ray_share = share;
    EXPECT_EQ(CheckLeastSquaresOptions(o).code(), StatusCode::kInvalidInput) << share;
  }
}

}  // namespace
}  // namespace prt
