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
      e.half[3 * t + k] = {PairKey(scene.triangles[3 * t + k], scene.triangles[3 * t + (k + 1) % 3]),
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

constexpr uint32_t kFixed = UINT32_MAX;

// The normal matrix and right-hand sides as they are summed: a diagonal per vertex and one
// off-diagonal value per edge, and stride columns per unknown. row[v] is vertex v's unknown, or
// kFixed for a vertex held at its point value: its terms move to its neighbours' right-hand sides.
struct NormalEquations {
  std::vector<double> diagonal, off, rhs;
  std::vector<uint32_t> row;
  const Transfer* point_values = nullptr;
  size_t stride = 0;
  bool unknown(uint32_t v) const { return row[v] != kFixed; }
  void AddRhs(uint32_t v, double w, const float* f) {
    if (!unknown(v)) return;
    double* r = &rhs[size_t(row[v]) * stride];
    for (size_t c = 0; c < stride; ++c) r[c] += w * f[c];
  }
  // w x_a x_b in the energy's quadratic part, along edge e.
  void Couple(uint32_t a, uint32_t b, size_t e, double w) {
    if (unknown(a) && unknown(b))
      off[e] += w;
    else if (unknown(a))
      AddRhs(a, -w, point_values->vertex(b));
    else if (unknown(b))
      AddRhs(b, -w, point_values->vertex(a));
  }
};

// A chunk of sample points to trace: their attributes and, for edge midpoints, their sectors.
struct Batch {
  std::vector<float> positions, normals, albedo;
  PointSectors sectors;
  bool with_sectors = false;
  size_t size() const { return positions.size() / 3; }
  void Add(const float p[3], const float n[3], const float c[3]) {
    positions.insert(positions.end(), p, p + 3);
    normals.insert(normals.end(), n, n + 3);
    albedo.insert(albedo.end(), c, c + 3);
  }
  void Clear() {
    positions.clear(), normals.clear(), albedo.clear();
    sectors = PointSectors{};
  }
};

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
  if (!(o.ray_share >= 0) || !std::isfinite(o.ray_share))
    return InvalidInput("least-squares ray share " + std::to_string(o.ray_share) +
                        ": must be a finite number >= 0");
  return Status::Ok();
}

namespace {

// Per triangle: how many interior samples it gets, every one of its samples' weight A / (3 + n),
// and whether they are traced.
struct Quadrature {
  std::vector<uint32_t> interior;
  std::vector<double> weight;
  std::vector<uint8_t> traced;
  std::vector<uint8_t> unknown;  // per vertex: solved for, or held at its point value
  size_t interior_samples = 0;
};

Quadrature TriangleQuadrature(const Scene& scene, const LeastSquaresOptions& options) {
  const size_t triangles = scene.triangle_count();
  std::vector<double> area(triangles);
  double total_area = 0;
  for (size_t t = 0; t < triangles; ++t) total_area += area[t] = TriangleArea(scene, t);
  const double mean_area = total_area / double(triangles);
  const double density = std::max(options.density, double(options.min_interior_samples) / double(triangles));
  Quadrature q;
  q.interior.resize(triangles);
  q.weight.resize(triangles);
  for (size_t t = 0; t < triangles; ++t) {
    const double share = mean_area > 0 ? density * area[t] / mean_area : 1.0;
    q.interior[t] = std::clamp<uint32_t>(uint32_t(std::llround(share)), 1, kMaxInterior);
    q.weight[t] = area[t] / (3.0 + q.interior[t]);
    q.interior_samples += q.interior[t];
  }
  q.traced.assign(triangles, 1);
  q.unknown.assign(scene.vertex_count(), 1);
  return q;
}

// The midpoints refinement traced on the final mesh's edges, per edge an offset into `values`, or
// kNone.
struct ReusedMidpoints {
  static constexpr uint32_t kNone = UINT32_MAX;
  std::vector<uint32_t> at;
  std::vector<float> values;
  const float* of(size_t e, size_t stride) const {
    return at[e] == kNone ? nullptr : &values[size_t(at[e]) * stride];
  }
};

// Those midpoints copied out of refinement's cache, so that the cache can be freed before the fit
// builds its own edge list: their pair keys ascending, `stride` values each.
struct CopiedMidpoints {
  std::vector<uint64_t> keys;
  std::vector<float> values;
};

CopiedMidpoints CopyMidpoints(const Scene& scene, const MidpointSamples& reuse, size_t stride) {
  CopiedMidpoints c;
  if (!reuse) return c;
  for (size_t t = 0; t < scene.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint64_t key = PairKey(scene.triangles[3 * t + k], scene.triangles[3 * t + (k + 1) % 3]);
      if (reuse(uint32_t(key >> 32), uint32_t(key))) c.keys.push_back(key);
    }
  std::sort(c.keys.begin(), c.keys.end());
  c.keys.erase(std::unique(c.keys.begin(), c.keys.end()), c.keys.end());
  c.keys.shrink_to_fit();
  c.values.reserve(c.keys.size() * stride);
  for (const uint64_t key : c.keys) {
    const float* f = reuse(uint32_t(key >> 32), uint32_t(key));
    c.values.insert(c.values.end(), f, f + stride);
  }
  return c;
}

// The copied midpoints matched to `edges`, which ascend by pair key as the copies do.
ReusedMidpoints MatchToEdges(const Edges& edges, CopiedMidpoints copied) {
  ReusedMidpoints r;
  r.at.assign(edges.size(), ReusedMidpoints::kNone);
  size_t i = 0;
  for (size_t e = 0; e < edges.size() && i < copied.keys.size(); ++e) {
    const uint64_t key = PairKey(edges.a[e], edges.b[e]);
    while (i < copied.keys.size() && copied.keys[i] < key) ++i;
    if (i < copied.keys.size() && copied.keys[i] == key) r.at[e] = uint32_t(i);
  }
  r.values = std::move(copied.values);
  return r;
}

// Marks the triangles whose samples are traced when at most `max_samples` new samples may be: in
// the order of the largest squared difference of point values along any of their edges (ties by
// index, so the same for any thread count), each costing its interior samples and its edges that
// neither refinement traced nor an earlier triangle paid for.
void ChooseTracedTriangles(const Scene& scene, const Transfer& transfer, const Edges& edges,
                           const ReusedMidpoints& reused, size_t max_samples, Quadrature& q) {
  const size_t triangles = scene.triangle_count(), stride = transfer.stride();
  std::vector<double> edge_change(edges.size());
  for (size_t e = 0; e < edges.size(); ++e) {
    const float *a = transfer.vertex(edges.a[e]), *b = transfer.vertex(edges.b[e]);
    double d = 0;
    for (size_t c = 0; c < stride; ++c) d += double(a[c] - b[c]) * double(a[c] - b[c]);
    edge_change[e] = d;
  }
  std::vector<double> change(triangles);
  for (size_t t = 0; t < triangles; ++t)
    change[t] = std::max({edge_change[edges.of_corner[3 * t]], edge_change[edges.of_corner[3 * t + 1]],
                          edge_change[edges.of_corner[3 * t + 2]]});
  std::vector<uint32_t> order(triangles);
  for (size_t t = 0; t < triangles; ++t) order[t] = uint32_t(t);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return change[x] > change[y]; });
  std::vector<uint8_t> edge_paid(edges.size(), 0);
  for (size_t e = 0; e < edges.size(); ++e) edge_paid[e] = reused.at[e] != ReusedMidpoints::kNone;
  // The unknowns: the ends of refinement's traced midpoints and the corners of traced triangles.
  q.unknown.assign(scene.vertex_count(), 0);
  for (size_t e = 0; e < edges.size(); ++e)
    if (edge_paid[e]) q.unknown[edges.a[e]] = q.unknown[edges.b[e]] = 1;
  q.traced.assign(triangles, 0);
  size_t samples = 0;
  for (const uint32_t t : order) {
    size_t cost = q.interior[t];
    for (int k = 0; k < 3; ++k) cost += !edge_paid[edges.of_corner[3 * t + k]];
    if (samples + cost > max_samples) break;
    samples += cost;
    q.traced[t] = 1;
    for (int k = 0; k < 3; ++k) {
      edge_paid[edges.of_corner[3 * t + k]] = 1;
      q.unknown[scene.triangles[3 * t + k]] = 1;
    }
  }
}

// The sums the samples feed, with progress: traced in chunks of kChunk points, added in a fixed
// order (reused samples at once, traced ones chunk by chunk), so the same for any thread count.
class SampleSums {
 public:
  SampleSums(const TransferContext& ctx, const Scene& scene, const Transfer& point_values, const Edges& edges,
             const Quadrature& q, const StageCall& call, LeastSquaresStats& stats)
      : ctx_(ctx),
        scene_(scene),
        point_values_(point_values),
        edges_(edges),
        q_(q),
        call_(call),
        stats_(stats) {
    const size_t stride = point_values.stride();
    eq.stride = stride;
    eq.point_values = &point_values;
    interpolated_.resize(stride);
    eq.diagonal.assign(scene.vertex_count(), 0.0);
    eq.off.assign(edges.size(), 0.0);
    eq.row.resize(scene.vertex_count());
    uint32_t unknowns = 0;
    for (size_t v = 0; v < scene.vertex_count(); ++v) eq.row[v] = q.unknown[v] ? unknowns++ : kFixed;
    eq.rhs.assign(size_t(unknowns) * stride, 0.0);
    edge_weight.assign(edges.size(), 0.0);
    for (size_t e = 0; e < edges.size(); ++e)
      for (uint32_t h = edges.first[e]; h < edges.first[e + 1]; ++h)
        edge_weight[e] += q.weight[edges.half[h].triangle];
    stats.samples = edges.size() + q.interior_samples;
  }

  // Edge midpoints: phi = 1/2 at both ends. Reused where refinement traced them, else traced from
  // the faces on either side.
  void EdgeMidpoints(const ReusedMidpoints& reused) {
    batch_.with_sectors = true;
    std::vector<uint32_t> pending;
    const auto flush = [&] {
      Trace();
      for (size_t i = 0; i < pending.size(); ++i) AddEdgeSample(pending[i], &values_[i * eq.stride]);
      Report(pending.size());
      pending.clear();
    };
    for (size_t e = 0; e < edges_.size(); ++e) {
      const uint32_t a = edges_.a[e], b = edges_.b[e];
      if (!eq.unknown(a) && !eq.unknown(b)) {  // a sample between fixed vertices changes nothing
        Report(1);
        continue;
      }
      if (const float* known = reused.of(e, eq.stride)) {
        AddEdgeSample(e, known);
        ++stats_.reused_samples;
        Report(1);
        continue;
      }
      bool traced = false;
      for (uint32_t h = edges_.first[e]; h < edges_.first[e + 1]; ++h)
        traced |= q_.traced[edges_.half[h].triangle];
      if (!traced) {
        const std::array<uint32_t, 3> ends = {a, b, b};
        AddEdgeSample(e, Interpolated(ends, {0.5f, 0.5f, 0.0f}));
        ++stats_.interpolated_samples;
        Report(1);
        continue;
      }
      float p[3], n[3], c[3];
      MidpointAttributes(scene_, a, b, p, n, c);
      batch_.Add(p, n, c);
      for (uint32_t h = edges_.first[e]; h < edges_.first[e + 1]; ++h) {
        const size_t t = edges_.half[h].triangle;
        const uint32_t opposite = scene_.triangles[3 * t + (edges_.half[h].corner + 2) % 3];
        AddEdgeSectors(p, &scene_.positions[3 * size_t(a)], &scene_.positions[3 * size_t(b)],
                       &scene_.positions[3 * size_t(opposite)], ctx_.ray_offset, batch_.sectors);
      }
      batch_.sectors.EndPoint();
      pending.push_back(uint32_t(e));
      if (pending.size() == kChunk) flush();
    }
    if (!pending.empty()) flush();
  }

  // Interior points: phi = their barycentrics; inside one face, so no sectors.
  void InteriorPoints() {
    batch_.with_sectors = false;
    struct Pending {
      uint32_t triangle;
      std::array<float, 3> bary;
    };
    std::vector<Pending> pending;
    const auto flush = [&] {
      Trace();
      for (size_t i = 0; i < pending.size(); ++i)
        AddInteriorSample(pending[i].triangle, pending[i].bary, &values_[i * eq.stride]);
      Report(pending.size());
      pending.clear();
    };
    for (size_t t = 0; t < scene_.triangle_count(); ++t) {
      const std::array<uint32_t, 3> corners = {scene_.triangles[3 * t], scene_.triangles[3 * t + 1],
                                               scene_.triangles[3 * t + 2]};
      for (uint32_t i = 0; i < q_.interior[t]; ++i) {
        const std::array<float, 3> l = InteriorPoint(i, q_.interior[t]);
        if (!eq.unknown(corners[0]) && !eq.unknown(corners[1]) && !eq.unknown(corners[2])) {
          Report(1);
          continue;
        }
        if (!q_.traced[t]) {
          AddInteriorSample(t, l, Interpolated(corners, l));
          ++stats_.interpolated_samples;
          Report(1);
          continue;
        }
        float p[3], n[3], c[3];
        SurfaceAttributes(scene_, t, l.data(), p, n, c);
        batch_.Add(p, n, c);
        pending.push_back({uint32_t(t), l});
        if (pending.size() == kChunk) flush();
      }
    }
    if (!pending.empty()) flush();
  }

  NormalEquations eq;
  std::vector<double> edge_weight;

 private:
  void AddEdgeSample(size_t e, const float* f) {
    const double w = edge_weight[e];
    const uint32_t a = edges_.a[e], b = edges_.b[e];
    eq.diagonal[a] += w / 4, eq.diagonal[b] += w / 4;
    eq.Couple(a, b, e, w / 4);
    eq.AddRhs(a, w / 2, f);
    eq.AddRhs(b, w / 2, f);
  }
  void AddInteriorSample(size_t t, const std::array<float, 3>& l, const float* f) {
    const double w = q_.weight[t];
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = scene_.triangles[3 * t + k];
      eq.diagonal[v] += w * l[k] * l[k];
      eq.Couple(v, scene_.triangles[3 * t + (k + 1) % 3], edges_.of_corner[3 * t + k],
                w * l[k] * l[(k + 1) % 3]);
      eq.AddRhs(v, w * l[k], f);
    }
  }
  // What a runtime shows at barycentrics l of the triangle with these corners, from the point values.
  const float* Interpolated(const std::array<uint32_t, 3>& corners, const std::array<float, 3>& l) {
    for (size_t c = 0; c < eq.stride; ++c)
      interpolated_[c] = l[0] * point_values_.vertex(corners[0])[c] +
                         l[1] * point_values_.vertex(corners[1])[c] +
                         l[2] * point_values_.vertex(corners[2])[c];
    return interpolated_.data();
  }
  void Trace() {
    values_.resize(batch_.size() * eq.stride);
    stats_.rays_cast += TracePoints(
        ctx_, {batch_.positions, batch_.normals, batch_.with_sectors ? &batch_.sectors : nullptr},
        batch_.albedo, values_.data(), {.distribution = call_.distribution, .label = "least squares"});
    batch_.Clear();
  }
  void Report(size_t n) {
    done_ += n;
    if (call_.progress) call_.progress("least squares", done_, stats_.samples);
  }

  const TransferContext& ctx_;
  const Scene& scene_;
  const Transfer& point_values_;
  const Edges& edges_;
  const Quadrature& q_;
  const StageCall& call_;
  LeastSquaresStats& stats_;
  Batch batch_;
  std::vector<float> values_, interpolated_;
  size_t done_ = 0;
};

// The regulariser added to `eq`, then its matrix as CSR rows over the unknowns: the diagonal and
// each edge's value both ways. An unknown no triangle of positive area reaches gets the identity's
// row and its point value.
FitSystem AssembleRows(NormalEquations& eq, const std::vector<double>& edge_weight, const Edges& edges,
                       const Transfer& transfer, double smoothness) {
  const size_t vertices = eq.diagonal.size(), stride = eq.stride;
  for (size_t e = 0; e < edges.size(); ++e) {
    const double r = smoothness * edge_weight[e];
    eq.diagonal[edges.a[e]] += r, eq.diagonal[edges.b[e]] += r;
    eq.Couple(edges.a[e], edges.b[e], e, -r);
  }
  FitSystem out;
  out.stride = stride;
  for (size_t v = 0; v < vertices; ++v)
    if (eq.unknown(uint32_t(v))) out.vertex.push_back(uint32_t(v));
  const size_t unknowns = out.vertex.size();
  const auto coupled = [&](size_t e) {
    return edges.a[e] != edges.b[e] && eq.unknown(edges.a[e]) && eq.unknown(edges.b[e]);
  };
  std::vector<uint32_t> row_start(unknowns + 1, 0);
  for (size_t e = 0; e < edges.size(); ++e)
    if (coupled(e)) ++row_start[eq.row[edges.a[e]] + 1], ++row_start[eq.row[edges.b[e]] + 1];
  for (size_t r = 0; r < unknowns; ++r) row_start[r + 1] += row_start[r];
  std::vector<std::pair<uint32_t, uint32_t>> neighbour(row_start.back());  // (column, edge)
  {
    std::vector<uint32_t> fill(row_start.begin(), row_start.end() - 1);
    for (size_t e = 0; e < edges.size(); ++e) {
      if (!coupled(e)) continue;
      const uint32_t ra = eq.row[edges.a[e]], rb = eq.row[edges.b[e]];
      neighbour[fill[ra]++] = {rb, uint32_t(e)};
      neighbour[fill[rb]++] = {ra, uint32_t(e)};
    }
  }
  std::vector<uint8_t> isolated(unknowns, 0);
  for (size_t r = 0; r < unknowns; ++r) {
    const uint32_t v = out.vertex[r];
    if (eq.diagonal[v] > 0) continue;
    isolated[r] = 1;
    eq.diagonal[v] = 1;
    for (size_t c = 0; c < stride; ++c) eq.rhs[r * stride + c] = transfer.vertex(v)[c];
  }
  out.row_start.reserve(unknowns + 1);
  out.column.reserve(unknowns + neighbour.size());
  out.value.reserve(unknowns + neighbour.size());
  out.row_start.push_back(0);
  for (size_t r = 0; r < unknowns; ++r) {
    const double diagonal = eq.diagonal[out.vertex[r]];
    std::sort(neighbour.begin() + row_start[r], neighbour.begin() + row_start[r + 1]);
    bool diagonal_done = false;
    for (uint32_t i = row_start[r]; i < row_start[r + 1]; ++i) {
      const auto [column, e] = neighbour[i];
      if (!diagonal_done && column > r) {
        out.column.push_back(int(r)), out.value.push_back(diagonal);
        diagonal_done = true;
      }
      out.column.push_back(int(column));
      out.value.push_back(isolated[r] || isolated[column] ? 0.0 : eq.off[e]);
    }
    if (!diagonal_done) out.column.push_back(int(r)), out.value.push_back(diagonal);
    out.row_start.push_back(int(out.column.size()));
  }
  out.rhs = std::move(eq.rhs);
  return out;
}

}  // namespace

FitSystem AssembleFit(const TransferContext& ctx, const Scene& scene, const Transfer& transfer,
                      const LeastSquaresOptions& options, const MidpointSamples& reuse, const StageCall& call,
                      LeastSquaresStats& stats, size_t prior_rays,
                      const std::function<void()>& release_reuse) {
  const Stopwatch clock;
  Quadrature q = TriangleQuadrature(scene, options);
  CopiedMidpoints copied = CopyMidpoints(scene, reuse, transfer.stride());
  if (release_reuse) release_reuse();
  const Edges edges = BuildEdges(scene);
  const ReusedMidpoints reused = MatchToEdges(edges, std::move(copied));
  if (options.ray_share > 0)
    ChooseTracedTriangles(scene, transfer, edges, reused,
                          size_t(options.ray_share * double(prior_rays) / double(ctx.options.rays)), q);
  SampleSums sums(ctx, scene, transfer, edges, q, call, stats);
  sums.EdgeMidpoints(reused);
  sums.InteriorPoints();
  stats.seconds_tracing = clock.Seconds();
  return AssembleRows(sums.eq, sums.edge_weight, edges, transfer, options.smoothness);
}

void SolveFit(const FitSystem& system, Transfer& transfer, const LeastSquaresOptions& options,
              LeastSquaresStats& stats) {
  const Stopwatch clock;
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  const size_t vertices = system.vertices(), stride = system.stride;
  if (vertices == 0) return;
  const auto n = Eigen::Index(vertices);
  const Eigen::Map<const Matrix> m(n, n, Eigen::Index(system.value.size()), system.row_start.data(),
                                   system.column.data(), system.value.data());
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
    for (size_t r = 0; r < vertices; ++r) {
      b[Eigen::Index(r)] = system.rhs[r * stride + c];
      guess[Eigen::Index(r)] = transfer.vertex(system.vertex[r])[c];
    }
    const Eigen::VectorXd x = cg.solveWithGuess(b, guess);
    iterations[c] = size_t(cg.iterations());
    residual[c] = cg.error();
    for (size_t r = 0; r < vertices; ++r) transfer.vertex(system.vertex[r])[c] = float(x[Eigen::Index(r)]);
  });
  stats.iterations = *std::max_element(iterations.begin(), iterations.end());
  stats.residual = *std::max_element(residual.begin(), residual.end());
  stats.seconds_solving = clock.Seconds();
}

LeastSquaresStats FitVertexValues(const TransferContext& ctx, const Scene& scene, Transfer& transfer,
                                  const LeastSquaresOptions& options, const MidpointSamples& reuse,
                                  const StageCall& call, size_t prior_rays,
                                  const std::function<void()>& release_reuse) {
  LeastSquaresStats stats;
  if (scene.vertex_count() == 0 || scene.triangle_count() == 0) return stats;
  SolveFit(AssembleFit(ctx, scene, transfer, options, reuse, call, stats, prior_rays, release_reuse),
           transfer, options, stats);
  return stats;
}

}  // namespace prt
