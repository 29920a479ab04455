// Clustered principal component analysis (Sloan, Hall, Hart & Snyder 2003) of per-vertex vectors,
// the glossy transfer matrices above all: each vertex p belongs to one cluster c and is stored as
// x_p ~= mean_c + sum_k w_pk basis_ck, K weights and a cluster id instead of the whole vector. A
// runtime then applies a light to the cluster's K + 1 vectors once per light change and each vertex
// takes K multiply-adds of the results: for matrices, M_p l = mean_c l + sum_k w_pk (basis_ck l).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace prt {

struct CpcaOptions {
  int clusters = 16;    // at most the point count
  int basis = 8;        // K, at most the dimension
  int iterations = 12;  // of reassignment and refitting after the initial clustering
};

// The compressed form: clusters x dimension means, clusters x K x dimension orthonormal bases,
// and per point its cluster and K weights.
struct Cpca {
  size_t dimension = 0;
  int clusters = 0, basis = 0;
  std::vector<float> means, bases, weights;
  std::vector<uint32_t> cluster;
  size_t size() const { return cluster.size(); }
  // Point p's reconstruction into out[dimension].
  void Reconstruct(size_t p, float* out) const;
};

// Compresses `points` (point-major, `dimension` floats each, at least one point) with `options`
// (clusters and basis clamped to what the data allows). Deterministic: the same bits for any thread
// count. Each iteration assigns every point to the cluster whose mean and basis reconstruct it best,
// then refits each cluster's mean and its K leading principal directions. Above 262,144 points the
// iterations run on 131,072 of them, and every point is then assigned, refitted once and assigned
// again.
Cpca CompressCpca(std::span<const float> points, size_t dimension, const CpcaOptions& options);

// The RMS over points of |x_p - reconstruction_p|, and the RMS of |x_p| for scale.
struct CpcaError {
  double rms = 0, scale = 0;
  double relative() const { return scale > 0 ? rms / scale : 0.0; }
};
CpcaError MeasureCpca(const Cpca& cpca, std::span<const float> points);

// The sums behind a CpcaError, which chunks of points add up.
struct CpcaSums {
  double residual = 0, norm = 0;  // over the points: |x_p - reconstruction_p|^2 and |x_p|^2
  size_t points = 0;
  CpcaError error() const;
};

// Appends `points` to `cpca` after the points it holds, as points it was not fitted to: each in the
// cluster whose mean and basis reconstruct it best (every mean tried), with its weights. Returns
// their sums. So a caller can compress points it cannot hold at once: fit on a sample, clear the
// sample's clusters and weights, then append chunk after chunk. Deterministic.
CpcaSums AppendProjected(Cpca& cpca, std::span<const float> points);

// Bytes a vertex costs stored with 16-bit weights and cluster id, the clusters' float means and
// bases shared out over `points` vertices.
double CpcaBytesPerVertex(const Cpca& cpca);

// The cheapest compression (by CpcaBytesPerVertex) among clusters in {1, 4, 16, 64, 256} and K in
// {1, 2, 4, 8, 12, 16} (those the data allows) whose relative error is at most `target`, tried from
// the cheapest up; with none, the most accurate one tried. `tried` (may be null) gets each one's
// (clusters, K, bytes, relative error).
struct CpcaTrial {
  int clusters = 0, basis = 0;
  double bytes_per_vertex = 0, relative_error = 0;
};
Cpca ChooseCpca(std::span<const float> points, size_t dimension, double target,
                std::vector<CpcaTrial>* tried = nullptr);

}  // namespace prt
