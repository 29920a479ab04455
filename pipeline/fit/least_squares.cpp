#include "pipeline/fit/least_squares.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "pipeline/core/names.h"
#include "pipeline/core/stopwatch.h"

namespace prt {
namespace {

// Samples are traced this many at a time: bounded memory, enough points to keep every core busy.
constexpr size_t kChunk = 1 << 15;
// The most interior samples one triangle gets, however large it is.
constexpr uint32_t kMaxInterior = 64;

uint64_t VertexPairKey(uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(a) << 32) | b;
}

struct HalfEdge {
  uint64_t key;
  uint32_t triangle;
  uint32_t corner;  // the edge runs from corner k to corner k + 1
};

// The mesh's edges by vertex id: edge e joins vertices a[e] < b[e] and is shared by the triangles of
// half-edges [first[e], first[e + 1]) of `half` (sorted by key, then triangle).
struct Edges {
  std::vector<HalfEdge> half;
  std::vector<uint32_t> first, a, b;
  std::vector<uint32_t> of_corner;  // per triangle corner k: the edge from corner k to k + 1
  size_t size() const { return a.size(); }
};

Edges BuildEdges(const Scene& scene) {
  const size_t triangles = scene.triangle_count();
  Edges e;
  e.half.resize(3 * triangles);
  for (size_t t = 0; t < triangles; ++t)
    for (uint32_t k = 0; k < 3; ++k)
      e.half[3 * t + k] = {VertexPairKey(scene.triangles[3 * t + k], scene.triangles[3 * t + (k + 1) % 3]),
                           uint32_t(t), k};
  tbb::parallel_sort(e.half.begin(), e.half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key             ? x.key < y.key
           : x.triangle != y.triangle ? x.triangle < y.triangle
                                      : x.corner < y.corner;
  });
  e.of_corner.resize(3 * triangles);
  for (size_t i = 0; i < e.half.size(); ++i) {
    if (i == 0 || e.half[i].key != e.half[i - 1].key) {
      e.first.push_back(uint32_t(i));
      e.a.push_back(uint32_t(e.half[i].key >> 32));
      e.b.push_back(uint32_t(e.half[i].key));
    }
    e.of_corner[3 * size_t(e.half[i].triangle) + e.half[i].corner] = uint32_t(e.a.size() - 1);
  }
  e.first.push_back(uint32_t(e.half.size()));
  return e;
}

// The n-th of a triangle's `count` interior points as barycentrics (the centroid when it is the
// only one, else the R2 low-discrepancy sequence from its second point on: its first is on an edge).
std::array<float, 3> InteriorPoint(uint32_t n, uint32_t count) {
  if (count == 1) return {1.0f / 3, 1.0f / 3, 1.0f / 3};
  const std::array<double, 3> b = R2Barycentrics(n + 1);
  return {float(b[0]), float(b[1]), float(b[2])};
}

// The normal matrix and right-hand sides as they are summed: a diagonal and one off-diagonal
// value per edge, and stride columns per vertex.
struct NormalEquations {
  std::vector<double> diagonal, off, rhs;
  size_t stride = 0;
  void AddRhs(uint32_t v, double w, const float* f) {
    double* row = &rhs[size_t(v) * stride];
    for (size_t c = 0; c < stride; ++c) row[c] += w * f[c];
  }
};

// Traces the points in `batch` and hands each one's value to `use` in order.
struct Batch {
  std::vector<float> positions, normals, albedo;
  PointSectors sectors;
  bool with_sectors = false;
  size_t size() const { return positions.size() / 3; }
  void Clear() {
    positions.clear(), normals.clear(), albedo.clear();
    sectors = PointSectors{};
  }
};

size_t Trace(const TransferContext& ctx, const StageCall& call, Batch& batch, size_t stride,
             std::vector<float>& out) {
  out.resize(batch.size() * stride);
  return TracePoints(ctx, {batch.positions, batch.normals, batch.with_sectors ? &batch.sectors : nullptr},
                     batch.albedo, out.data(), {.distribution = call.distribution, .label = "least squares"});
}

}  // namespace

Result<VertexValues> ParseVertexValues(std::string_view name) {
  PRT_ASSIGN_OR_RETURN(const uint32_t i, ParseName(kVertexValuesNames, "vertex values", name));
  return VertexValues(i);
}

const char* VertexValuesName(VertexValues values) { return kVertexValuesNames[size_t(values)]; }

Status CheckLeastSquaresOptions(const LeastSquaresOptions& o) {
  if (!(o.density >= 0) || !std::isfinite(o.density) || o.density > kMaxInterior)
    return InvalidInput("least-squares density " + std::to_string(o.density) + ": must be 0 to " +
                        std::to_string(kMaxInterior));
  if (!(o.smoothness >= 0) || !std::isfinite(o.smoothness))
    return InvalidInput("least-squares smoothness: must be a finite number >= 0");
  if (!(o.tolerance > 0) || !(o.tolerance < 1))
    return InvalidInput("least-squares tolerance: must be in (0, 1)");
  if (o.max_iterations < 1) return InvalidInput("least-squares iterations: must be at least 1");
  return Status::Ok();
}

LeastSquaresStats FitVertexValues(const TransferContext& ctx, const Scene& scene, Transfer& transfer,
                                  const LeastSquaresOptions& options, const MidpointSamples& reuse,
                                  const StageCall& call) {
  LeastSquaresStats stats;
  Stopwatch clock;
  const size_t vertices = scene.vertex_count(), triangles = scene.triangle_count(),
               stride = transfer.stride();
  if (vertices == 0 || triangles == 0) return stats;

  // Each triangle's interior sample count and its points' weight A / (3 + n).
  std::vector<double> area(triangles);
  double total_area = 0;
  for (size_t t = 0; t < triangles; ++t) total_area += area[t] = TriangleArea(scene, t);
  const double mean_area = total_area / double(triangles);
  const double density = std::max(options.density, double(options.min_interior_samples) / double(triangles));
  std::vector<uint32_t> interior(triangles);
  std::vector<double> weight(triangles);
  for (size_t t = 0; t < triangles; ++t) {
    const double share = mean_area > 0 ? density * area[t] / mean_area : 1.0;
    interior[t] = std::clamp<uint32_t>(uint32_t(std::llround(share)), 1, kMaxInterior);
    weight[t] = area[t] / (3.0 + interior[t]);
  }

  const Edges edges = BuildEdges(scene);
  NormalEquations eq;
  eq.stride = stride;
  eq.diagonal.assign(vertices, 0.0);
  eq.off.assign(edges.size(), 0.0);
  eq.rhs.assign(vertices * stride, 0.0);
  std::vector<double> edge_weight(edges.size(), 0.0);
  for (size_t e = 0; e < edges.size(); ++e)
    for (uint32_t h = edges.first[e]; h < edges.first[e + 1]; ++h)
      edge_weight[e] += weight[edges.half[h].triangle];
  const size_t total_samples = edges.size() + [&] {
    size_t n = 0;
    for (uint32_t c : interior) n += c;
    return n;
  }();
  stats.samples = total_samples;
  size_t done = 0;
  const auto report = [&](size_t n) {
    done += n;
    if (call.progress) call.progress("least squares", done, total_samples);
  };

  // Edge midpoints: phi = 1/2 at both ends. Reused where refinement traced them, else traced from
  // the faces on either side.
  Batch batch;
  batch.with_sectors = true;
  std::vector<uint32_t> batch_edges;
  std::vector<float> values;
  const auto add_edge_sample = [&](size_t e, const float* f) {
    const double w = edge_weight[e];
    const uint32_t a = edges.a[e], b = edges.b[e];
    eq.diagonal[a] += w / 4, eq.diagonal[b] += w / 4, eq.off[e] += w / 4;
    eq.AddRhs(a, w / 2, f);
    eq.AddRhs(b, w / 2, f);
  };
  const auto flush_edges = [&] {
    stats.rays_cast += Trace(ctx, call, batch, stride, values);
    for (size_t i = 0; i < batch_edges.size(); ++i) add_edge_sample(batch_edges[i], &values[i * stride]);
    report(batch_edges.size());
    batch.Clear();
    batch_edges.clear();
  };
  for (size_t e = 0; e < edges.size(); ++e) {
    const uint32_t a = edges.a[e], b = edges.b[e];
    if (const float* known = reuse ? reuse(a, b) : nullptr) {
      // Summed now, the traced ones batch by batch: a fixed order, whatever the thread count.
      add_edge_sample(e, known);
      ++stats.reused_samples;
      report(1);
      continue;
    }
    float p[3], n[3], c[3];
    MidpointAttributes(scene, a, b, p, n, c);
    batch.positions.insert(batch.positions.end(), p, p + 3);
    batch.normals.insert(batch.normals.end(), n, n + 3);
    batch.albedo.insert(batch.albedo.end(), c, c + 3);
    for (uint32_t h = edges.first[e]; h < edges.first[e + 1]; ++h) {
      const size_t t = edges.half[h].triangle;
      const uint32_t opposite = scene.triangles[3 * t + (edges.half[h].corner + 2) % 3];
      AddEdgeSectors(p, &scene.positions[3 * size_t(a)], &scene.positions[3 * size_t(b)],
                     &scene.positions[3 * size_t(opposite)], ctx.ray_offset, batch.sectors);
    }
    batch.sectors.EndPoint();
    batch_edges.push_back(uint32_t(e));
    if (batch_edges.size() == kChunk) flush_edges();
  }
  if (!batch_edges.empty()) flush_edges();

  // Interior points: phi = their barycentrics; inside one face, so no sectors.
  batch.with_sectors = false;
  struct InteriorSample {
    uint32_t triangle;
    std::array<float, 3> bary;
  };
  std::vector<InteriorSample> batch_points;
  const auto flush_interior = [&] {
    stats.rays_cast += Trace(ctx, call, batch, stride, values);
    for (size_t i = 0; i < batch_points.size(); ++i) {
      const size_t t = batch_points[i].triangle;
      const std::array<float, 3>& l = batch_points[i].bary;
      const double w = weight[t];
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = scene.triangles[3 * t + k];
        eq.diagonal[v] += w * l[k] * l[k];
        eq.off[edges.of_corner[3 * t + k]] += w * l[k] * l[(k + 1) % 3];
        eq.AddRhs(v, w * l[k], &values[i * stride]);
      }
    }
    report(batch_points.size());
    batch.Clear();
    batch_points.clear();
  };
  for (size_t t = 0; t < triangles; ++t) {
    for (uint32_t i = 0; i < interior[t]; ++i) {
      const std::array<float, 3> l = InteriorPoint(i, interior[t]);
      float p[3], n[3], c[3];
      SurfaceAttributes(scene, t, l.data(), p, n, c);
      batch.positions.insert(batch.positions.end(), p, p + 3);
      batch.normals.insert(batch.normals.end(), n, n + 3);
      batch.albedo.insert(batch.albedo.end(), c, c + 3);
      batch_points.push_back({uint32_t(t), l});
      if (batch_points.size() == kChunk) flush_interior();
    }
  }
  if (!batch_points.empty()) flush_interior();
  stats.seconds_tracing = clock.Seconds();
  clock.Restart();

  // The regulariser, then the matrix row by row: the diagonal and each edge's value both ways.
  for (size_t e = 0; e < edges.size(); ++e) {
    const double r = options.smoothness * edge_weight[e];
    eq.diagonal[edges.a[e]] += r, eq.diagonal[edges.b[e]] += r, eq.off[e] -= r;
  }
  std::vector<uint32_t> row_start(vertices + 1, 0);
  for (size_t e = 0; e < edges.size(); ++e)
    if (edges.a[e] != edges.b[e]) ++row_start[edges.a[e] + 1], ++row_start[edges.b[e] + 1];
  for (size_t v = 0; v < vertices; ++v) row_start[v + 1] += row_start[v];
  std::vector<std::pair<uint32_t, uint32_t>> neighbour(row_start.back());  // (column, edge)
  {
    std::vector<uint32_t> fill(row_start.begin(), row_start.end() - 1);
    for (size_t e = 0; e < edges.size(); ++e) {
      if (edges.a[e] == edges.b[e]) continue;
      neighbour[fill[edges.a[e]]++] = {edges.b[e], uint32_t(e)};
      neighbour[fill[edges.b[e]]++] = {edges.a[e], uint32_t(e)};
    }
  }
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  const auto n = Eigen::Index(vertices);
  Matrix m(n, n);
  m.reserve(Eigen::Index(vertices + neighbour.size()));
  // A vertex no triangle of positive area reaches keeps its point value (a 1 on the diagonal and
  // its value on the right).
  std::vector<uint8_t> isolated(vertices, 0);
  for (size_t v = 0; v < vertices; ++v) {
    if (!(eq.diagonal[v] > 0)) {
      isolated[v] = 1;
      eq.diagonal[v] = 1;
      for (size_t c = 0; c < stride; ++c) eq.rhs[v * stride + c] = transfer.vertex(v)[c];
    }
    std::sort(neighbour.begin() + row_start[v], neighbour.begin() + row_start[v + 1]);
    m.startVec(Eigen::Index(v));
    bool diagonal_done = false;
    for (uint32_t i = row_start[v]; i < row_start[v + 1]; ++i) {
      const auto [column, e] = neighbour[i];
      if (!diagonal_done && column > v) {
        m.insertBack(Eigen::Index(v), Eigen::Index(v)) = eq.diagonal[v];
        diagonal_done = true;
      }
      m.insertBack(Eigen::Index(v), Eigen::Index(column)) = isolated[v] || isolated[column] ? 0.0 : eq.off[e];
    }
    if (!diagonal_done) m.insertBack(Eigen::Index(v), Eigen::Index(v)) = eq.diagonal[v];
  }
  m.finalize();
  std::vector<double>().swap(eq.off);
  std::vector<double>().swap(eq.diagonal);

  // One solve per column (a coefficient of a channel), each serial, so the result does not depend
  // on how the columns are spread over threads.
  std::vector<size_t> iterations(stride, 0);
  std::vector<double> residual(stride, 0.0);
  tbb::parallel_for(size_t(0), stride, [&](size_t c) {
    Eigen::ConjugateGradient<Matrix, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg;
    cg.setTolerance(options.tolerance);
    cg.setMaxIterations(options.max_iterations);
    cg.compute(m);
    Eigen::VectorXd b(n), guess(n);
    for (size_t v = 0; v < vertices; ++v) {
      b[Eigen::Index(v)] = eq.rhs[v * stride + c];
      guess[Eigen::Index(v)] = transfer.vertex(v)[c];
    }
    const Eigen::VectorXd x = cg.solveWithGuess(b, guess);
    iterations[c] = size_t(cg.iterations());
    residual[c] = cg.error();
    for (size_t v = 0; v < vertices; ++v) transfer.vertex(v)[c] = float(x[Eigen::Index(v)]);
  });
  stats.iterations = *std::max_element(iterations.begin(), iterations.end());
  stats.residual = *std::max_element(residual.begin(), residual.end());
  stats.seconds_solving = clock.Seconds();
  return stats;
}

}  // namespace prt
