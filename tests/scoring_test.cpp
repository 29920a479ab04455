// The four edge-error formulas of docs/METHOD.md section 3, each against values worked out by hand.
#include "pipeline/refine/scoring.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace prt {
namespace {

// Two transfers 5 apart: t1 = (3, 0), t2 = (0, 4), |t1| = 3, |t2| = 4.
constexpr float kT1[2] = {3, 0}, kT2[2] = {0, 4};
constexpr float kX[3] = {1, 0, 0}, kY[3] = {0, 1, 0};

TEST(Scoring, AbsoluteIsTheDistance) {
  EXPECT_DOUBLE_EQ(EdgeError(Estimator::kAbsolute, kT1, kT2, nullptr, 2, kX, kY, 10.0), 5.0);
  EXPECT_DOUBLE_EQ(EdgeError(Estimator::kAbsolute, kT1, kT1, nullptr, 2, kX, kY, 10.0), 0.0);
}

TEST(Scoring, RelativeDividesByTheLargerNormAboveTheFloor) {
  // 5 / max(0.01 * 10, 3, 4) = 1.25
  EXPECT_DOUBLE_EQ(EdgeError(Estimator::kRelative, kT1, kT2, nullptr, 2, kX, kY, 10.0), 1.25);
  // A dark edge: 0.001 / max(0.01 * 10, 0.001, 0) = 0.01, the floor and not the tiny norm.
  const float dim[2] = {0.001f, 0}, black[2] = {0, 0};
  EXPECT_NEAR(EdgeError(Estimator::kRelative, dim, black, nullptr, 2, kX, kY, 10.0), 0.01, 1e-9);
  EXPECT_DOUBLE_EQ(kRelativeFloor, 1e-2);
}

TEST(Scoring, CurvatureDividesByTheNormalsAngleAboveItsFloor) {
  // Normals 90 degrees apart: 5 / (pi / 2).
  EXPECT_NEAR(EdgeError(Estimator::kCurvature, kT1, kT2, nullptr, 2, kX, kY, 10.0), 10.0 / std::numbers::pi,
              1e-12);
  // Parallel normals: the angle floor, 5 / 0.2 = 25.
  EXPECT_NEAR(EdgeError(Estimator::kCurvature, kT1, kT2, nullptr, 2, kX, kX, 10.0), 25.0, 1e-12);
  EXPECT_DOUBLE_EQ(kCurvatureMinAngle, 0.2);
}

TEST(Scoring, SampledIsTheMidpointsDistanceFromTheInterpolation) {
  // (t1 + t2) / 2 = (1.5, 2); the traced midpoint (2, 1) is (0.5, -1) away: sqrt(1.25).
  const float mid[2] = {2, 1};
  EXPECT_NEAR(EdgeError(Estimator::kSampled, kT1, kT2, mid, 2, kX, kY, 10.0), std::sqrt(1.25), 1e-12);
  // A linear transfer along the edge has no error, however far apart its ends are.
  const float linear[2] = {1.5f, 2};
  EXPECT_DOUBLE_EQ(EdgeError(Estimator::kSampled, kT1, kT2, linear, 2, kX, kY, 10.0), 0.0);
}

TEST(Scoring, NormIsEuclideanOverEveryCoefficient) {
  const float t[4] = {1, 2, 2, 4};
  EXPECT_DOUBLE_EQ(Norm(t, 4), 5.0);
}

TEST(Scoring, EveryEstimatorIsParsedByTheNameItIsWrittenAs) {
  for (Estimator e : kEstimators) {
    Result<Estimator> parsed = ParseEstimator(EstimatorName(e));
    ASSERT_TRUE(parsed.ok()) << parsed.status().message();
    EXPECT_EQ(parsed.value(), e);
    EXPECT_STREQ(EstimatorName(e), kFileEstimatorNames[uint32_t(e)]);  // the file's code for it
  }
  Result<Estimator> bogus = ParseEstimator("bogus");
  ASSERT_FALSE(bogus.ok());
  EXPECT_NE(bogus.status().message().find("relative, absolute, curvature, sampled"), std::string::npos)
      << bogus.status().message();
}

}  // namespace
}  // namespace prt
