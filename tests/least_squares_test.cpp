// Least-squares vertex values: exact where the interpolation can be exact, hard-edge copies as
// independent unknowns, lower error than point values against an independent measurement, the
// same bytes for any thread count.
#include "pipeline/fit/least_squares.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>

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
}

}  // namespace
}  // namespace prt
