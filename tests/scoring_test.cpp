// The four edge-error formulas of docs/METHOD.md section 3, each against values worked out by hand.
#include "pipeline/refine/scoring.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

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

// Glossy values of lmax 3 with grey-free (RGB) transfer: 48 transfer floats, 136 matrix floats.
constexpr int kLmax = 3;
constexpr size_t kN = 16, kPacked = 136, kStride = 3 * kN;
constexpr float kF0[3] = {0.9f, 0.5f, 0.1f};

// Band l's diagonal, times alpha, as a packed matrix.
std::vector<float> BandIdentity(int l, float alpha) {
  std::vector<float> m(kPacked, 0.0f);
  for (size_t i = size_t(l * l); i < size_t((l + 1) * (l + 1)); ++i) m[PackedIndex(i, i, kN)] = alpha;
  return m;
}

TEST(Scoring, AGlossyChangeWithoutAMatrixChangeIsTheDiffuseOne) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> t1(kStride), t2(kStride), tm(kStride), zero(kPacked, 0.0f);
  for (size_t i = 0; i < kStride; ++i) t1[i] = u(rng), t2[i] = u(rng), tm[i] = u(rng);
  const SpecularWeights weights(BrdfModel::kGgx, kLmax, 0.5f, 0.5f);
  std::vector<float> w(weights.size());
  weights.Of(kF0, 0.5f, w.data());
  for (Estimator e : kEstimators)
    EXPECT_NEAR(GlossyEdgeError(e, {t1.data(), zero.data()}, {t2.data(), zero.data()},
                                {tm.data(), zero.data()}, 3, kLmax, w.data(), kX, kY, 10.0),
                EdgeError(e, t1.data(), t2.data(), tm.data(), kStride, kX, kY, 10.0), 1e-9)
        << EstimatorName(e);
}

TEST(Scoring, PhongWeightsGiveABandIdentitysExitChangeAtEveryView) {
  // dM = alpha on band l's diagonal changes the exit radiance of channel c by alpha |F0_c k_l(v)|
  // under the worst unit light, whatever the view: Phong's kernel is zonal about the mirror
  // direction, and BrdfKernel evaluates it there independently of the weights.
  const SpecularWeights weights(BrdfModel::kPhong, kLmax, 12, 12);
  std::vector<float> w(weights.size());
  weights.Of(kF0, 12, w.data());
  const float n[3] = {0, 0, 1}, view[3] = {0.6f, 0.0f, 0.8f};
  float scale[kN], bias[kN];
  BrdfKernel({BrdfModel::kPhong, 12, 1}, nullptr, kLmax, n, view, scale, bias);
  const std::vector<float> t(kStride, 0.0f), zero(kPacked, 0.0f);
  for (int l = 0; l <= kLmax; ++l) {
    double band = 0;
    for (size_t i = size_t(l * l); i < size_t((l + 1) * (l + 1)); ++i) band += double(scale[i]) * scale[i];
    double expected = 0;
    for (float f : kF0) expected += double(f) * f * band * 0.25;  // alpha = 0.5
    const std::vector<float> mid = BandIdentity(l, 0.5f);
    EXPECT_NEAR(GlossyEdgeError(Estimator::kSampled, {t.data(), zero.data()}, {t.data(), zero.data()},
                                {t.data(), mid.data()}, 3, kLmax, w.data(), n, n, 1.0),
                std::sqrt(expected), 1e-6)
        << "band " << l;
  }
}

TEST(Scoring, GgxWeightsGiveTheViewRmsOfAnIdentitysExitChange) {
  // dM = alpha I changes channel c's exit radiance by alpha |k_c(v)| under the worst unit light; the
  // estimate is its RMS over views uniform on the hemisphere, here integrated over 2,048 views
  // through BrdfKernel (the table looked up and rotated) instead of the weights' band norms.
  const GgxTable table(kLmax);
  for (float roughness : {0.3f, 0.7f}) {
    const SpecularWeights weights(BrdfModel::kGgx, kLmax, roughness, roughness);
    std::vector<float> w(weights.size());
    weights.Of(kF0, roughness, w.data());
    const float n[3] = {0, 0, 1};
    double sum = 0;
    constexpr int kViews = 2048;
    for (int i = 0; i < kViews; ++i) {
      const double cos_t = (i + 0.5) / kViews, sin_t = std::sqrt(1 - cos_t * cos_t), phi = 2.399963 * i;
      const float view[3] = {float(sin_t * std::cos(phi)), float(sin_t * std::sin(phi)), float(cos_t)};
      float scale[kN], bias[kN];
      BrdfKernel({BrdfModel::kGgx, 1, roughness}, &table, kLmax, n, view, scale, bias);
      for (float f : kF0)
        for (size_t k = 0; k < kN; ++k) sum += std::pow(double(f) * scale[k] + bias[k], 2);
    }
    std::vector<float> identity(kPacked, 0.0f);
    for (size_t i = 0; i < kN; ++i) identity[PackedIndex(i, i, kN)] = 1;
    const std::vector<float> t(kStride, 0.0f), zero(kPacked, 0.0f);
    const double expected = std::sqrt(sum / kViews);
    EXPECT_NEAR(GlossyEdgeError(Estimator::kAbsolute, {t.data(), identity.data()}, {t.data(), zero.data()},
                                {}, 3, kLmax, w.data(), n, n, 1.0),
                expected, 0.01 * expected)
        << "roughness " << roughness;
  }
}

}  // namespace
}  // namespace prt
