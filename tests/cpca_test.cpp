// Clustered PCA (pipeline/compress/cpca.h) on data whose structure is known, and on a bake's
// transfer matrices.
#include "pipeline/compress/cpca.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <random>
#include <vector>

#include "io/mesh_io.h"
#include "pipeline/glossy.h"
#include "pipeline/transfer/matrix.h"
#include "prts/glossy.h"
#include "tests/fixtures.h"

namespace prt {
namespace {

// n points in `dimension` around `centre` along `axes` orthonormal directions (of the first axes
// of the space, turned by a fixed rotation-free permutation) with standard deviations `sigma`.
std::vector<float> Subspace(size_t n, size_t dimension, float centre, const std::vector<double>& sigma,
                            size_t first_axis, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::vector<float> points(n * dimension, 0.0f);
  for (size_t p = 0; p < n; ++p) {
    for (size_t i = 0; i < dimension; ++i) points[p * dimension + i] = centre;
    for (size_t k = 0; k < sigma.size(); ++k)
      points[p * dimension + (first_axis + k) % dimension] += float(sigma[k] * g(rng));
  }
  return points;
}

// The box-on-plane's glossy matrices at 256 rays (empty if it did not load).
struct BoxMatrices {
  std::vector<float> matrices;
  size_t dimension = 0;
  int lmax = 0;
};
BoxMatrices TracedBoxMatrices() {
  auto traced = testing::LoadTraced("builtin:box-on-plane", 256);
  BoxMatrices box;
  if (!traced.ok()) return box;
  ComputeMatrices(traced.value()->ctx, traced.value()->scene, 0, box.matrices);
  box.dimension = MatrixStride(traced.value()->ctx);
  box.lmax = traced.value()->ctx.options.lmax;
  return box;
}

// One cluster of rank 3 (deviations 3, 2, 1): K = 3 reconstructs it exactly, K = 1 leaves the two
// smaller directions, whose variances (4 + 1) are the mean squared residual.
TEST(Cpca, OneClusterLeavesExactlyTheDiscardedVariance) {
  const std::vector<float> points = Subspace(20000, 12, 0.5f, {3, 2, 1}, 4, 1);
  const Cpca full = CompressCpca(points, 12, {.clusters = 1, .basis = 3});
  EXPECT_LT(MeasureCpca(full, points).rms, 1e-4);
  const Cpca one = CompressCpca(points, 12, {.clusters = 1, .basis = 1});
  EXPECT_NEAR(std::pow(MeasureCpca(one, points).rms, 2), 5.0, 0.15);
  const Cpca none = CompressCpca(points, 12, {.clusters = 1, .basis = 0});
  EXPECT_NEAR(std::pow(MeasureCpca(none, points).rms, 2), 14.0, 0.4);
}

// Two far-apart clusters, each of rank 1 along a different axis: two clusters of one basis vector
// each find them and reconstruct every point; one cluster with one vector cannot.
TEST(Cpca, SeparatedClustersAreFoundAndReconstructed) {
  std::vector<float> points = Subspace(3000, 8, 0, {1}, 0, 2);
  const std::vector<float> other = Subspace(2000, 8, 50, {2}, 5, 3);
  points.insert(points.end(), other.begin(), other.end());
  const Cpca two = CompressCpca(points, 8, {.clusters = 2, .basis = 1});
  EXPECT_LT(MeasureCpca(two, points).rms, 1e-3);
  for (size_t p = 1; p < 3000; ++p) ASSERT_EQ(two.cluster[p], two.cluster[0]);
  for (size_t p = 3001; p < 5000; ++p) ASSERT_EQ(two.cluster[p], two.cluster[3000]);
  EXPECT_NE(two.cluster[0], two.cluster[3000]);
  const Cpca one = CompressCpca(points, 8, {.clusters = 1, .basis = 1});
  EXPECT_GT(MeasureCpca(one, points).rms, 0.5);
}

// Forty far-apart clusters, more than the assignment tries with their bases: each point still finds
// its own, since its nearest mean is its cluster's.
// Above 262,144 points the clusters are found on a sample and every point is assigned to them: the
// structure is still recovered, the one discarded direction is all that is left, and the bits do not
// depend on the thread count.
TEST(Cpca, ManyPointsAreFittedOnASampleAndAssignedEvery) {
  std::vector<float> points;
  for (int c = 0; c < 3; ++c) {
    const std::vector<float> part =
        Subspace(100000, 6, 40.0f * float(c), {2, 1, 0.1}, size_t(2 * c), uint32_t(7 + c));
    points.insert(points.end(), part.begin(), part.end());
  }
  const Cpca large = CompressCpca(points, 6, {.clusters = 3, .basis = 2});
  ASSERT_EQ(large.size(), 300000u);
  // Only the 0.1 direction is left over: mean squared residual 0.01.
  EXPECT_NEAR(std::pow(MeasureCpca(large, points).rms, 2), 0.01, 0.002);
  for (size_t p = 0; p < large.size(); ++p)
    ASSERT_EQ(large.cluster[p], large.cluster[p / 100000 * 100000]) << "point " << p;
  Cpca one;
  tbb::task_arena(1).execute([&] { one = CompressCpca(points, 6, {.clusters = 3, .basis = 2}); });
  EXPECT_EQ(one.weights, large.weights);
  EXPECT_EQ(one.bases, large.bases);
}

TEST(Cpca, ManyClustersAreFoundAlthoughOnlyTheNearestMeansAreTried) {
  std::vector<float> points;
  for (uint32_t c = 0; c < 40; ++c) {
    const std::vector<float> one = Subspace(200, 16, 30.0f * float(c), {1.5}, c % 16, 10 + c);
    points.insert(points.end(), one.begin(), one.end());
  }
  const Cpca cpca = CompressCpca(points, 16, {.clusters = 40, .basis = 1});
  EXPECT_LT(MeasureCpca(cpca, points).rms, 1e-3);
  for (size_t p = 0; p < cpca.size(); ++p) ASSERT_EQ(cpca.cluster[p], cpca.cluster[p - p % 200]) << p;
}

// A bake's matrices: the error falls as K grows and as clusters are added, and the result is the
// same bits on one thread as on all.
TEST(Cpca, TransferMatricesCompressDeterministicallyAndBetterWithMoreTerms) {
  const BoxMatrices box = TracedBoxMatrices();
  ASSERT_FALSE(box.matrices.empty());
  const std::vector<float>& matrices = box.matrices;
  const size_t d = box.dimension;
  double last = 1e30;
  for (const int k : {0, 1, 2, 4, 8}) {
    const double e = MeasureCpca(CompressCpca(matrices, d, {.clusters = 4, .basis = k}), matrices).relative();
    EXPECT_LT(e, last) << "K " << k;
    last = e;
  }
  EXPECT_LT(last, 0.03);
  const double few = MeasureCpca(CompressCpca(matrices, d, {.clusters = 1, .basis = 2}), matrices).rms,
               more = MeasureCpca(CompressCpca(matrices, d, {.clusters = 8, .basis = 2}), matrices).rms;
  EXPECT_LT(more, few);
  const Cpca all = CompressCpca(matrices, d, {.clusters = 6, .basis = 3});
  Cpca single;
  tbb::task_arena(1).execute([&] { single = CompressCpca(matrices, d, {.clusters = 6, .basis = 3}); });
  EXPECT_EQ(all.cluster, single.cluster);
  EXPECT_EQ(all.weights, single.weights);
  EXPECT_EQ(all.bases, single.bases);
  EXPECT_EQ(all.means, single.means);
}

// The runtime's compressed path (prts/glossy.h: per cluster once per light, then per vertex) gives
// what the reconstructed matrix gives applied to the light.
TEST(Cpca, TheRuntimesPerClusterLightEqualsTheReconstructedMatrices) {
  const BoxMatrices box = TracedBoxMatrices();
  ASSERT_FALSE(box.matrices.empty());
  const std::vector<float>& matrices = box.matrices;
  const size_t d = box.dimension;
  const int lmax = box.lmax;
  const size_t k = size_t(ShCoeffCount(lmax));
  const Cpca cpca = CompressCpca(matrices, d, {.clusters = 5, .basis = 3});
  const CpcaMatrices view{{.lmax = lmax}, cpca.basis, cpca.means, cpca.bases, cpca.weights, cpca.cluster};
  std::mt19937 rng(4);
  std::normal_distribution<float> g;
  std::vector<float> light(k), cluster_light, reconstructed(d), direct(k), fast(k);
  for (float& l : light) l = g(rng);
  CpcaClusterLight(view, light.data(), 0, cluster_light);
  for (size_t v = 0; v < cpca.size(); ++v) {
    cpca.Reconstruct(v, reconstructed.data());
    ApplyPackedMatrix(reconstructed.data(), light.data(), lmax, direct.data());
    CpcaTransferred(view, cluster_light, v, fast.data());
    for (size_t i = 0; i < k; ++i) ASSERT_NEAR(fast[i], direct[i], 1e-4f) << "vertex " << v << " " << i;
  }
}

// The chosen compression meets its target, and every cheaper candidate it tried did not.
TEST(Cpca, TheChoiceForATargetIsTheCheapestThatMeetsIt) {
  const BoxMatrices box = TracedBoxMatrices();
  ASSERT_FALSE(box.matrices.empty());
  const std::vector<float>& matrices = box.matrices;
  const size_t d = box.dimension;
  for (const double target : {0.05, 0.01}) {
    std::vector<CpcaTrial> tried;
    const Cpca chosen = ChooseCpca(matrices, d, target, &tried);
    ASSERT_FALSE(tried.empty());
    EXPECT_LE(MeasureCpca(chosen, matrices).relative(), target);
    EXPECT_EQ(tried.back().clusters, chosen.clusters);
    EXPECT_EQ(tried.back().basis, chosen.basis);
    EXPECT_DOUBLE_EQ(tried.back().bytes_per_vertex, CpcaBytesPerVertex(chosen));
    for (size_t i = 0; i + 1 < tried.size(); ++i) {
      EXPECT_GT(tried[i].relative_error, target) << i;
      EXPECT_LE(tried[i].bytes_per_vertex, tried.back().bytes_per_vertex) << i;
    }
  }
}

// Points appended after a fit are projected as a held-out set: appended in chunks they get the bits
// they get appended at once, and their sums are MeasureCpca's of the result.
TEST(Cpca, PointsAppendedAfterAFitGetTheSameClustersInChunksAsAtOnce) {
  const std::vector<float> points = Subspace(3000, 10, 2.0f, {2, 1, 0.5}, 3, 7);
  const std::vector<float> sample(points.begin(), points.begin() + 500 * 10);
  Cpca fitted = CompressCpca(sample, 10, {.clusters = 4, .basis = 2});
  fitted.cluster.clear(), fitted.weights.clear();
  Cpca whole = fitted, chunked = fitted;
  const CpcaSums all = AppendProjected(whole, points);
  CpcaSums sums;
  for (size_t first = 0; first < 3000; first += 700) {
    const size_t count = std::min<size_t>(700, 3000 - first);
    const CpcaSums part = AppendProjected(chunked, std::span(points).subspan(first * 10, count * 10));
    sums.residual += part.residual, sums.norm += part.norm, sums.points += part.points;
  }
  EXPECT_EQ(chunked.cluster, whole.cluster);
  EXPECT_EQ(chunked.weights, whole.weights);
  EXPECT_EQ(sums.points, 3000u);
  EXPECT_NEAR(sums.error().relative(), all.error().relative(), 1e-12);
  EXPECT_NEAR(all.error().relative(), MeasureCpca(whole, points).relative(), 1e-6);
}

// The glossy stage's stream (pipeline/glossy.h), with a sample smaller than the mesh and chunks
// that do not divide it: every vertex's matrix is traced with the bits ComputeMatrices gives it (the
// reported error is MeasureCpca's against them), and one thread gives the bits of all.
TEST(Cpca, StreamedMatricesAreTheHeldOnesCompressedWithoutHoldingThem) {
  auto traced = testing::LoadTraced("builtin:box-on-plane", 64);
  ASSERT_TRUE(traced.ok()) << traced.status().message();
  const TransferContext& ctx = traced.value()->ctx;
  const Scene& scene = traced.value()->scene;
  std::vector<float> held;
  ComputeMatrices(ctx, scene, 0, held);
  const StreamedMatrices streamed = StreamMatrices(ctx, scene, nullptr, 0.02, {}, 200, 333);
  ASSERT_EQ(streamed.cpca.size(), scene.vertex_count());
  EXPECT_NEAR(streamed.relative_error, MeasureCpca(streamed.cpca, held).relative(), 1e-6);
  EXPECT_LT(streamed.relative_error, 0.05);
  StreamedMatrices one;
  tbb::task_arena(1).execute([&] { one = StreamMatrices(ctx, scene, nullptr, 0.02, {}, 200, 333); });
  EXPECT_EQ(one.cpca.cluster, streamed.cpca.cluster);
  EXPECT_EQ(one.cpca.weights, streamed.cpca.weights);
}

}  // namespace
}  // namespace prt
