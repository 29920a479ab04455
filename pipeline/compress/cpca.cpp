#include "pipeline/compress/cpca.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

namespace prt {
namespace {

// Points per chunk of a reduction: chunk sums are added in chunk order, so the result does not
// depend on how threads took the chunks.
constexpr size_t kChunk = 1024;

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

Eigen::Map<const Eigen::VectorXf> PointAt(std::span<const float> points, size_t dimension, size_t p) {
  return Eigen::Map<const Eigen::VectorXf>(&points[p * dimension], Eigen::Index(dimension));
}

// The squared distance from x to its projection onto cluster c's mean and basis, and its weights.
double Residual(const Cpca& cpca, size_t c, const Eigen::Map<const Eigen::VectorXf>& x, float* weights) {
  const size_t d = cpca.dimension;
  Eigen::VectorXf r = x - Eigen::Map<const Eigen::VectorXf>(&cpca.means[c * d], Eigen::Index(d));
  for (int k = 0; k < cpca.basis; ++k) {
    const Eigen::Map<const Eigen::VectorXf> b(&cpca.bases[(c * size_t(cpca.basis) + size_t(k)) * d],
                                              Eigen::Index(d));
    const float w = b.dot(r);
    r -= w * b;
    if (weights) weights[k] = w;
  }
  return double(r.squaredNorm());
}

// Refits every cluster's mean and basis to the points assigned to it; a cluster left empty keeps
// what it had.
void Refit(Cpca& cpca, std::span<const float> points) {
  const size_t d = cpca.dimension, n = cpca.size(), chunks = (n + kChunk - 1) / kChunk;
  const size_t clusters = size_t(cpca.clusters);
  // Per chunk and cluster: the count, the sum and the sum of outer products.
  std::vector<std::vector<size_t>> counts(chunks, std::vector<size_t>(clusters, 0));
  std::vector<std::vector<Vector>> sums(chunks, std::vector<Vector>(clusters, Vector::Zero(Eigen::Index(d))));
  std::vector<std::vector<Matrix>> outer(chunks, std::vector<Matrix>(clusters));
  tbb::parallel_for(size_t(0), chunks, [&](size_t chunk) {
    for (size_t p = chunk * kChunk; p < std::min(n, (chunk + 1) * kChunk); ++p) {
      const uint32_t c = cpca.cluster[p];
      const Vector x = PointAt(points, d, p).cast<double>();
      if (outer[chunk][c].size() == 0) outer[chunk][c] = Matrix::Zero(Eigen::Index(d), Eigen::Index(d));
      ++counts[chunk][c];
      sums[chunk][c] += x;
      outer[chunk][c].selfadjointView<Eigen::Lower>().rankUpdate(x);
    }
  });
  tbb::parallel_for(size_t(0), clusters, [&](size_t c) {
    size_t count = 0;
    Vector sum = Vector::Zero(Eigen::Index(d));
    Matrix scatter = Matrix::Zero(Eigen::Index(d), Eigen::Index(d));
    for (size_t chunk = 0; chunk < chunks; ++chunk) {
      count += counts[chunk][c];
      sum += sums[chunk][c];
      if (outer[chunk][c].size()) scatter += outer[chunk][c];
    }
    if (count == 0) return;
    const Vector mean = sum / double(count);
    Matrix covariance = scatter.selfadjointView<Eigen::Lower>();
    covariance = covariance / double(count) - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Matrix> solver(covariance);
    for (size_t i = 0; i < d; ++i) cpca.means[c * d + i] = float(mean[Eigen::Index(i)]);
    for (int k = 0; k < cpca.basis; ++k) {  // the largest eigenvalues come last
      Vector b = solver.eigenvectors().col(Eigen::Index(d) - 1 - k);
      // A sign fixed by the data, so the basis is the same whatever the solver's: the largest
      // component positive.
      Eigen::Index at = 0;
      b.cwiseAbs().maxCoeff(&at);
      if (b[at] < 0) b = -b;
      for (size_t i = 0; i < d; ++i)
        cpca.bases[(c * size_t(cpca.basis) + size_t(k)) * d + i] = float(b[Eigen::Index(i)]);
    }
  });
}

// Assigns every point to its best cluster, writing its weights; returns how many changed. Only the
// kCandidates clusters whose means are nearest (and the point's own) are tried with their bases: a
// projection costs K + 1 dot products, a distance one, and a far mean's basis rarely wins.
constexpr size_t kCandidates = 8;
size_t Assign(Cpca& cpca, std::span<const float> points) {
  std::vector<uint8_t> changed(cpca.size(), 0);
  const size_t d = cpca.dimension, clusters = size_t(cpca.clusters);
  tbb::parallel_for(size_t(0), cpca.size(), [&](size_t p) {
    const auto x = PointAt(points, d, p);
    std::vector<std::pair<float, uint32_t>> nearest(clusters);
    for (uint32_t c = 0; c < clusters; ++c)
      nearest[c] = {
          (x - Eigen::Map<const Eigen::VectorXf>(&cpca.means[c * d], Eigen::Index(d))).squaredNorm(), c};
    const size_t tried = std::min(kCandidates, clusters);
    std::partial_sort(nearest.begin(), nearest.begin() + ptrdiff_t(tried), nearest.end());
    nearest.resize(tried);
    nearest.push_back({0.0f, cpca.cluster[p]});
    double best = std::numeric_limits<double>::infinity();
    uint32_t best_cluster = cpca.cluster[p];
    for (const auto& candidate : nearest) {
      const uint32_t c = candidate.second;
      const double r = Residual(cpca, c, x, nullptr);
      if (r < best || (r == best && c < best_cluster)) best = r, best_cluster = c;
    }
    changed[p] = best_cluster != cpca.cluster[p];
    cpca.cluster[p] = best_cluster;
    Residual(cpca, best_cluster, x, &cpca.weights[p * size_t(cpca.basis)]);
  });
  size_t count = 0;
  for (uint8_t c : changed) count += c;
  return count;
}

}  // namespace

void Cpca::Reconstruct(size_t p, float* out) const {
  const size_t c = cluster[p];
  for (size_t i = 0; i < dimension; ++i) out[i] = means[c * dimension + i];
  for (int k = 0; k < basis; ++k) {
    const float w = weights[p * size_t(basis) + size_t(k)];
    const float* b = &bases[(c * size_t(basis) + size_t(k)) * dimension];
    for (size_t i = 0; i < dimension; ++i) out[i] += w * b[i];
  }
}

// The initial clusters: farthest-point seeds (the first point, then repeatedly the point farthest
// from every seed so far), each point joining its nearest seed; a basis of zeros, so the first
// assignment is plain vector quantisation. Then alternate refitting and reassignment.
Cpca CompressCpca(std::span<const float> points, size_t dimension, const CpcaOptions& options) {
  assert(dimension > 0 && points.size() >= dimension && points.size() % dimension == 0);
  Cpca cpca;
  cpca.dimension = dimension;
  const size_t n = points.size() / dimension;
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
    if (Assign(cpca, points) == 0 && iteration > 0) break;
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
  Cpca best;
  double best_error = std::numeric_limits<double>::infinity();
  for (CpcaTrial& trial : candidates) {
    Cpca cpca = CompressCpca(points, dimension, {.clusters = trial.clusters, .basis = trial.basis});
    trial.relative_error = MeasureCpca(cpca, points).relative();
    if (tried) tried->push_back(trial);
    if (trial.relative_error <= target) return cpca;
    if (trial.relative_error < best_error) best_error = trial.relative_error, best = std::move(cpca);
  }
  return best;
}

}  // namespace prt
