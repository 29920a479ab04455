#include "pipeline/compress/cpca.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

namespace prt {
namespace {

// Points per chunk of a reduction: chunk sums are added in chunk order, so the result does not
// depend on how threads took the chunks.
constexpr size_t kChunk = 1024;

// Above twice this many points, the clusters are found on this many of them (CompressLarge).
constexpr size_t kFitPoints = size_t(1) << 17;

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

Eigen::Map<const Eigen::VectorXf> PointAt(std::span<const float> points, size_t dimension, size_t p) {
  return Eigen::Map<const Eigen::VectorXf>(&points[p * dimension], Eigen::Index(dimension));
}

// Each cluster's basis vectors dotted with its mean (clusters x K): b.(x - mu) = b.x - b.mu.
std::vector<float> BasisDotMean(const Cpca& cpca) {
  const size_t d = cpca.dimension, k = size_t(cpca.basis);
  std::vector<float> out(size_t(cpca.clusters) * k);
  for (size_t c = 0; c < size_t(cpca.clusters); ++c)
    for (size_t j = 0; j < k; ++j)
      out[c * k + j] = Eigen::Map<const Eigen::VectorXf>(&cpca.bases[(c * k + j) * d], Eigen::Index(d))
                           .dot(Eigen::Map<const Eigen::VectorXf>(&cpca.means[c * d], Eigen::Index(d)));
  return out;
}

// The squared distance from x to its projection onto cluster c's mean and basis, given the squared
// distance to the mean: the basis is orthonormal, so the projection removes the weights' squares.
// Writes the weights when asked.
double Residual(const Cpca& cpca, const std::vector<float>& basis_dot_mean, size_t c,
                const Eigen::Map<const Eigen::VectorXf>& x, double distance, float* weights) {
  const size_t d = cpca.dimension, k = size_t(cpca.basis);
  double removed = 0;
  for (size_t j = 0; j < k; ++j) {
    const float w = Eigen::Map<const Eigen::VectorXf>(&cpca.bases[(c * k + j) * d], Eigen::Index(d)).dot(x) -
                    basis_dot_mean[c * k + j];
    removed += double(w) * w;
    if (weights) weights[j] = w;
  }
  return std::max(0.0, distance - removed);
}

// Power steps of the subspace iteration per refit: from a cold start (no basis yet), and from the
// basis the cluster had, which a refit after reassignment barely moves.
constexpr int kColdSteps = 8, kWarmSteps = 2;

// Refits every cluster's mean and basis to the points assigned to it; a cluster left empty keeps
// what it had. The basis is the K leading eigenvectors of the cluster's covariance, found by subspace
// iteration on the centred points Y (Q <- orth(Y^T Y Q), then Rayleigh-Ritz): 2 n d K operations a
// step and no d x d matrix, where a full eigendecomposition costs d^3 per cluster and d^2 memory.
void Refit(Cpca& cpca, std::span<const float> points) {
  const size_t d = cpca.dimension, n = cpca.size(), clusters = size_t(cpca.clusters);
  const Eigen::Index K = cpca.basis, D = Eigen::Index(d);
  std::vector<std::vector<uint32_t>> members(clusters);  // in point order: sums do not depend on threads
  for (size_t p = 0; p < n; ++p) members[cpca.cluster[p]].push_back(uint32_t(p));
  tbb::parallel_for(size_t(0), clusters, [&](size_t c) {
    const std::vector<uint32_t>& own = members[c];
    if (own.empty()) return;
    const Eigen::Index m = Eigen::Index(own.size());
    Vector mean = Vector::Zero(D);
    for (uint32_t p : own) mean += PointAt(points, d, p).cast<double>();
    mean /= double(m);
    for (size_t i = 0; i < d; ++i) cpca.means[c * d + i] = float(mean[Eigen::Index(i)]);
    if (K == 0) return;
    Matrix y(m, D);
    for (Eigen::Index r = 0; r < m; ++r)
      y.row(r) = (PointAt(points, d, own[size_t(r)]).cast<double>() - mean).transpose();
    // The start: the basis the cluster has, or the axes of the largest variances.
    Matrix q(D, K);
    for (Eigen::Index k = 0; k < K; ++k)
      for (Eigen::Index i = 0; i < D; ++i) q(i, k) = cpca.bases[(c * size_t(K) + size_t(k)) * d + size_t(i)];
    const bool warm = q.norm() > 0;
    if (!warm) {
      const Vector variance = y.colwise().squaredNorm().transpose();
      std::vector<Eigen::Index> order(d);
      for (size_t i = 0; i < d; ++i) order[i] = Eigen::Index(i);
      std::stable_sort(order.begin(), order.end(),
                       [&](Eigen::Index a, Eigen::Index b) { return variance[a] > variance[b]; });
      q.setZero();
      for (Eigen::Index k = 0; k < K; ++k) q(order[size_t(k)], k) = 1;
    }
    for (int step = 0; step < (warm ? kWarmSteps : kColdSteps); ++step) {
      const Matrix grown = y.transpose() * (y * q);
      q = Eigen::HouseholderQR<Matrix>(grown).householderQ() * Matrix::Identity(D, K);
    }
    // Rayleigh-Ritz: the directions within the subspace, largest variance first.
    const Matrix z = y * q;
    const Eigen::SelfAdjointEigenSolver<Matrix> solver(z.transpose() * z);
    for (Eigen::Index k = 0; k < K; ++k) {  // the largest eigenvalues come last
      Vector b = q * solver.eigenvectors().col(K - 1 - k);
      b.normalize();
      // A sign fixed by the data, so the basis is the same whatever the solver's: the largest
      // component positive.
      Eigen::Index at = 0;
      b.cwiseAbs().maxCoeff(&at);
      if (b[at] < 0) b = -b;
      for (size_t i = 0; i < d; ++i)
        cpca.bases[(c * size_t(K) + size_t(k)) * d + i] = float(b[Eigen::Index(i)]);
    }
  });
}

// Clusters tried with their bases for a point: those whose means are nearest (and the point's own).
// A projection costs K + 1 dot products, a distance one, and a far mean's basis rarely wins.
constexpr size_t kCandidates = 8;
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// For points [first, first + count): the squared distances to every mean (count x clusters), as
// |x|^2 - 2 x.mu + |mu|^2 with the cross terms one matrix product.
RowMatrix MeanDistances(const Cpca& cpca, std::span<const float> points, size_t first, size_t count) {
  const size_t d = cpca.dimension;
  const Eigen::Map<const RowMatrix> x(&points[first * d], Eigen::Index(count), Eigen::Index(d));
  const Eigen::Map<const RowMatrix> means(cpca.means.data(), cpca.clusters, Eigen::Index(d));
  RowMatrix out = -2.0f * (x * means.transpose());
  out.colwise() += x.rowwise().squaredNorm();
  out.rowwise() += means.rowwise().squaredNorm().transpose();
  return out;
}

// The squared residual of point x in its best cluster among the kCandidates nearest means (by
// `distances`, its row of MeanDistances) and `own` (when given), and that cluster; `weights` (K
// floats, may be null) filled for it.
std::pair<double, uint32_t> BestCluster(const Cpca& cpca, const std::vector<float>& basis_dot_mean,
                                        const Eigen::Map<const Eigen::VectorXf>& x, const float* distances,
                                        std::optional<uint32_t> own, float* weights) {
  const size_t clusters = size_t(cpca.clusters);
  thread_local std::vector<std::pair<float, uint32_t>> nearest;  // per-thread scratch
  nearest.resize(clusters);
  for (uint32_t c = 0; c < clusters; ++c) nearest[c] = {distances[c], c};
  const size_t tried = std::min(kCandidates, clusters);
  std::partial_sort(nearest.begin(), nearest.begin() + ptrdiff_t(tried), nearest.end());
  nearest.resize(tried);
  if (own) nearest.push_back({0.0f, *own});
  double best = std::numeric_limits<double>::infinity();
  uint32_t best_cluster = own ? *own : nearest[0].second;
  for (const auto& candidate : nearest) {
    const uint32_t c = candidate.second;
    const double r = Residual(cpca, basis_dot_mean, c, x, double(std::max(0.0f, distances[c])), nullptr);
    if (r < best || (r == best && c < best_cluster)) best = r, best_cluster = c;
  }
  if (weights) Residual(cpca, basis_dot_mean, best_cluster, x, distances[best_cluster], weights);
  return {best, best_cluster};
}

// Points per block of MeanDistances.
constexpr size_t kBlock = 256;

// With many clusters a point is tried against the clusters whose means are nearest its own
// cluster's mean (this many, its own first), not against every mean: refits move means little, so
// its best cluster is near the one it has, and the distances cost kNeighbours d instead of C d.
constexpr size_t kNeighbours = 24;

// Each cluster's kNeighbours nearest means (itself first; ties by index), cluster-major.
std::vector<uint32_t> NeighbourMeans(const Cpca& cpca) {
  const size_t clusters = size_t(cpca.clusters), d = cpca.dimension;
  std::vector<uint32_t> out(clusters * kNeighbours);
  tbb::parallel_for(size_t(0), clusters, [&](size_t c) {
    const Eigen::Map<const Eigen::VectorXf> mean(&cpca.means[c * d], Eigen::Index(d));
    std::vector<std::pair<float, uint32_t>> by_distance(clusters);
    for (uint32_t o = 0; o < clusters; ++o)
      by_distance[o] = {
          o == c
              ? -1.0f
              : (Eigen::Map<const Eigen::VectorXf>(&cpca.means[o * d], Eigen::Index(d)) - mean).squaredNorm(),
          o};
    std::partial_sort(by_distance.begin(), by_distance.begin() + ptrdiff_t(kNeighbours), by_distance.end());
    for (size_t k = 0; k < kNeighbours; ++k) out[c * kNeighbours + k] = by_distance[k].second;
  });
  return out;
}

// Assigns every point to its best cluster, writing its weights; returns how many changed. With
// `every_mean`, each point is measured against every mean, not only those near its own cluster's
// (for points whose clusters mean nothing yet).
size_t Assign(Cpca& cpca, std::span<const float> points, bool every_mean = false) {
  const size_t d = cpca.dimension, n = cpca.size(), clusters = size_t(cpca.clusters);
  std::vector<uint8_t> changed(n, 0);
  const std::vector<float> basis_dot_mean = BasisDotMean(cpca);
  // Point p to its best cluster by `distances` (to every mean; +inf where not measured).
  const auto assign = [&](size_t p, const float* distances) {
    const uint32_t own = cpca.cluster[p];
    const uint32_t best = BestCluster(cpca, basis_dot_mean, PointAt(points, d, p), distances, own,
                                      &cpca.weights[p * size_t(cpca.basis)])
                              .second;
    changed[p] = best != own;
    cpca.cluster[p] = best;
  };
  if (clusters > 2 * kNeighbours && !every_mean) {
    const std::vector<uint32_t> neighbours = NeighbourMeans(cpca);
    tbb::parallel_for(size_t(0), n, [&](size_t p) {
      thread_local std::vector<float> distances;  // per-thread scratch: +inf but at the neighbours
      distances.assign(clusters, std::numeric_limits<float>::infinity());
      const auto x = PointAt(points, d, p);
      const uint32_t own = cpca.cluster[p];
      for (size_t k = 0; k < kNeighbours; ++k) {
        const uint32_t c = neighbours[own * kNeighbours + k];
        distances[c] =
            (x - Eigen::Map<const Eigen::VectorXf>(&cpca.means[c * d], Eigen::Index(d))).squaredNorm();
      }
      assign(p, distances.data());
    });
  } else {
    tbb::parallel_for(size_t(0), (n + kBlock - 1) / kBlock, [&](size_t block) {
      const size_t first = block * kBlock, count = std::min(kBlock, n - first);
      const RowMatrix distances = MeanDistances(cpca, points, first, count);
      for (size_t i = 0; i < count; ++i) assign(first + i, distances.row(Eigen::Index(i)).data());
    });
  }
  size_t count = 0;
  for (uint8_t c : changed) count += c;
  return count;
}

// Points `cpca` was not fitted to, each in its best cluster: the sums of their squared residuals and
// norms, and (when given) each one's cluster and weights.
CpcaSums Project(const Cpca& cpca, std::span<const float> points, uint32_t* cluster, float* weights) {
  const size_t d = cpca.dimension, n = points.size() / d, k = size_t(cpca.basis);
  std::vector<double> square(n), scale(n);
  const std::vector<float> basis_dot_mean = BasisDotMean(cpca);
  tbb::parallel_for(size_t(0), (n + kBlock - 1) / kBlock, [&](size_t block) {
    const size_t first = block * kBlock, count = std::min(kBlock, n - first);
    const RowMatrix distances = MeanDistances(cpca, points, first, count);
    for (size_t i = 0; i < count; ++i) {
      const size_t p = first + i;
      const auto x = PointAt(points, d, p);
      const auto [residual, best] =
          BestCluster(cpca, basis_dot_mean, x, distances.row(Eigen::Index(i)).data(), std::nullopt,
                      weights ? &weights[p * k] : nullptr);
      square[p] = residual;
      scale[p] = double(x.squaredNorm());
      if (cluster) cluster[p] = best;
    }
  });
  CpcaSums out;
  for (size_t p = 0; p < n; ++p) out.residual += square[p], out.norm += scale[p];  // in point order
  out.points = n;
  return out;
}

CpcaError MeasureProjected(const Cpca& cpca, std::span<const float> points) {
  return Project(cpca, points, nullptr, nullptr).error();
}

}  // namespace

CpcaError CpcaSums::error() const {
  const double n = double(std::max<size_t>(1, points));
  return {std::sqrt(residual / n), std::sqrt(norm / n)};
}

CpcaSums AppendProjected(Cpca& cpca, std::span<const float> points) {
  const size_t held = cpca.size(), n = points.size() / cpca.dimension, k = size_t(cpca.basis);
  cpca.cluster.resize(held + n);
  cpca.weights.resize((held + n) * k);
  return Project(cpca, points, &cpca.cluster[held], cpca.weights.data() + held * k);
}

void Cpca::Reconstruct(size_t p, float* out) const {
  const size_t c = cluster[p];
  for (size_t i = 0; i < dimension; ++i) out[i] = means[c * dimension + i];
  for (int k = 0; k < basis; ++k) {
    const float w = weights[p * size_t(basis) + size_t(k)];
    const float* b = &bases[(c * size_t(basis) + size_t(k)) * dimension];
    for (size_t i = 0; i < dimension; ++i) out[i] += w * b[i];
  }
}

namespace {

// Many points: the clusters found on every (n / kFitPoints)-th point, then every point assigned to
// them (measured against every mean), one refit on all of them and a last assignment. The seeding
// and the iterations, which cost a pass over the points each, run on the sample.
Cpca CompressLarge(std::span<const float> points, size_t dimension, const CpcaOptions& options) {
  const size_t n = points.size() / dimension, stride = n / kFitPoints;
  std::vector<float> sample;
  sample.reserve(kFitPoints * dimension);
  for (size_t i = 0; i < kFitPoints; ++i)
    sample.insert(sample.end(), &points[i * stride * dimension], &points[(i * stride + 1) * dimension]);
  Cpca cpca = CompressCpca(sample, dimension, options);
  cpca.weights.assign(n * size_t(cpca.basis), 0.0f);
  cpca.cluster.assign(n, 0);
  Assign(cpca, points, true);
  Refit(cpca, points);
  Assign(cpca, points);
  return cpca;
}

}  // namespace

// The initial clusters: farthest-point seeds (the first point, then repeatedly the point farthest
// from every seed so far), each point joining its nearest seed; a basis of zeros, so the first
// assignment is plain vector quantisation. Then alternate refitting and reassignment.
Cpca CompressCpca(std::span<const float> points, size_t dimension, const CpcaOptions& options) {
  assert(dimension > 0 && points.size() >= dimension && points.size() % dimension == 0);
  const size_t n = points.size() / dimension;
  if (n > 2 * kFitPoints) return CompressLarge(points, dimension, options);
  Cpca cpca;
  cpca.dimension = dimension;
  cpca.clusters = int(std::clamp<size_t>(size_t(std::max(1, options.clusters)), 1, n));
  cpca.basis = int(std::clamp<size_t>(size_t(std::max(0, options.basis)), 0, dimension));
  const size_t clusters = size_t(cpca.clusters);
  cpca.means.assign(clusters * dimension, 0.0f);
  cpca.bases.assign(clusters * size_t(cpca.basis) * dimension, 0.0f);
  cpca.weights.assign(n * size_t(cpca.basis), 0.0f);
  cpca.cluster.assign(n, 0);
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  size_t seed = 0;
  for (size_t c = 0; c < clusters; ++c) {
    std::copy_n(&points[seed * dimension], dimension, &cpca.means[c * dimension]);
    const auto s = PointAt(points, dimension, seed);
    tbb::parallel_for(size_t(0), n, [&](size_t p) {
      const double d2 = double((PointAt(points, dimension, p) - s).squaredNorm());
      if (d2 < nearest[p]) nearest[p] = d2, cpca.cluster[p] = uint32_t(c);
    });
    seed = size_t(std::max_element(nearest.begin(), nearest.end()) - nearest.begin());
  }
  Assign(cpca, points);
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    Refit(cpca, points);
    // Done when hardly a point moves (one in a thousand): the last moves change the error little.
    if (Assign(cpca, points) <= n / 1000 && iteration > 0) break;
  }
  Refit(cpca, points);
  Assign(cpca, points);
  return cpca;
}

CpcaError MeasureCpca(const Cpca& cpca, std::span<const float> points) {
  double square = 0, scale = 0;
  std::vector<float> r(cpca.dimension);
  for (size_t p = 0; p < cpca.size(); ++p) {
    cpca.Reconstruct(p, r.data());
    for (size_t i = 0; i < cpca.dimension; ++i) {
      const double x = points[p * cpca.dimension + i];
      square += (x - r[i]) * (x - r[i]);
      scale += x * x;
    }
  }
  const double n = double(std::max<size_t>(1, cpca.size()));
  return {std::sqrt(square / n), std::sqrt(scale / n)};
}

namespace {

// 16-bit weights and cluster id per vertex, and the clusters' float means and bases shared out.
double BytesPerVertex(int clusters, int basis, size_t dimension, size_t points) {
  const double shared = double(clusters) * (basis + 1) * double(dimension) * 4;
  return 2.0 * basis + 2 + shared / double(std::max<size_t>(1, points));
}

}  // namespace

double CpcaBytesPerVertex(const Cpca& cpca) {
  return BytesPerVertex(cpca.clusters, cpca.basis, cpca.dimension, cpca.size());
}

// Points the candidates are tried on first, and as many held out to measure them: a candidate's error
// on points it was not fitted to, so that many small clusters are not flattered by fitting few points.
constexpr size_t kTrialPoints = 4096;
// Below twice this many points every candidate is tried on all of them.
constexpr size_t kMinTrialPoints = 1024;
// Reassignments in a trial: its error is an estimate that decides where the full search starts.
constexpr int kTrialIterations = 4;

Cpca ChooseCpca(std::span<const float> points, size_t dimension, double target,
                std::vector<CpcaTrial>* tried) {
  const size_t n = points.size() / dimension;
  std::vector<CpcaTrial> candidates;
  for (const int clusters : {1, 4, 16, 64, 256})
    for (const int k : {1, 2, 4, 8, 12, 16})
      if (size_t(clusters) <= n && size_t(k) <= dimension)
        candidates.push_back({clusters, k, BytesPerVertex(clusters, k, dimension, n), 0});
  std::stable_sort(candidates.begin(), candidates.end(), [](const CpcaTrial& a, const CpcaTrial& b) {
    return a.bytes_per_vertex < b.bytes_per_vertex;
  });
  size_t first = 0;
  if (n >= 2 * kMinTrialPoints) {
    // Every (n / 2 m)-th point, alternately to the trial and the held-out set.
    std::vector<float> trial, held_out;
    const size_t m = std::min(kTrialPoints, n / 2), stride = n / (2 * m);
    for (size_t i = 0; i < 2 * m; ++i) {
      std::vector<float>& to = i % 2 ? held_out : trial;
      to.insert(to.end(), &points[i * stride * dimension], &points[(i * stride + 1) * dimension]);
    }
    while (first + 1 < candidates.size()) {
      const CpcaTrial& c = candidates[first];
      const Cpca fitted = CompressCpca(
          trial, dimension, {.clusters = c.clusters, .basis = c.basis, .iterations = kTrialIterations});
      if (MeasureProjected(fitted, held_out).relative() <= target) break;
      ++first;
    }
  }
  // From the cheapest candidate the trials did not rule out, on every point.
  Cpca best;
  double best_error = std::numeric_limits<double>::infinity();
  for (size_t i = first; i < candidates.size(); ++i) {
    CpcaTrial& trial = candidates[i];
    Cpca cpca = CompressCpca(points, dimension, {.clusters = trial.clusters, .basis = trial.basis});
    trial.relative_error = MeasureCpca(cpca, points).relative();
    if (tried) tried->push_back(trial);
    if (trial.relative_error <= target) return cpca;
    if (trial.relative_error < best_error) best_error = trial.relative_error, best = std::move(cpca);
  }
  return best;
}

}  // namespace prt
