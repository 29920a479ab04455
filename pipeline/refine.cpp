#include "pipeline/refine.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <boost/container/small_vector.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <queue>

#include "pipeline/edge_table.h"
#include "pipeline/flat_table.h"
#include "pipeline/predicates.h"

namespace prt {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr uint32_t kNone = UINT32_MAX;

uint64_t PairKey(uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(a) << 32) | b;
}

struct QueueEntry {
  double score;
  uint32_t triangle, version;
  // Highest score first; ties go to the lower triangle id, so the order is total.
  bool operator<(const QueueEntry& o) const {
    return score != o.score ? score < o.score : triangle > o.triangle;
  }
};

}  // namespace

class Refiner {
 public:
  Refiner(const RefineOptions& options, Scene& scene) : options_(options), scene_(scene) {}

  // Reads only the mesh's positions and triangles.
  void BuildConnectivity();
  RefineStats Run(const TransferContext& ctx, Transfer& transfer, const ProgressFn& progress);

 private:
  // --- geometry and connectivity
  const float* Pos(uint32_t v) const { return &scene_.positions[3 * size_t(v)]; }
  uint32_t Corner(uint32_t t, int k) const { return scene_.triangles[3 * size_t(t) + k]; }
  uint64_t EdgeKey(uint32_t t, int k) const {
    return PairKey(position_id_[Corner(t, k)], position_id_[Corner(t, (k + 1) % 3)]);
  }
  double EdgeLength2(uint32_t t, int k) const {
    const float *a = Pos(Corner(t, k)), *b = Pos(Corner(t, (k + 1) % 3));
    double s = 0;
    for (int i = 0; i < 3; ++i) s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
    return s;
  }
  // The local index k of t's longest edge (k -> k+1); ties go to the smaller edge key, so that
  // neighbours agree on which of two equal edges is "the" longest.
  int LongestEdge(uint32_t t) const {
    int best = 0;
    double best_len = EdgeLength2(t, 0);
    for (int k = 1; k < 3; ++k) {
      const double len = EdgeLength2(t, k);
      if (len > best_len || (len == best_len && EdgeKey(t, k) < EdgeKey(t, best))) best = k, best_len = len;
    }
    return best;
  }
  void AddEdge(uint32_t t, int k) { edges_.Add(EdgeKey(t, k), t); }

  // Refines along the longest-edge path until `t` itself is bisected. False if a split was
  // refused (the triangles involved are frozen).
  bool RefineTriangle(uint32_t t);
  bool SplitEdge(uint64_t key);
  uint32_t NewMidpointVertex(uint32_t va, uint32_t vb, uint32_t position_id);
  void Touch(uint32_t t) {
    ++version_[t];
    touched_.push_back(t);
  }

  // --- scoring
  void TraceNewVertices(size_t first);
  // Traces the midpoints of the splittable triangles' edges that have no sample yet; reports
  // progress when given (the initial scoring, which traces as long as the initial transfer).
  void SampleMidpoints(const std::vector<uint32_t>& triangles, const ProgressFn& progress = {});
  void MidpointAttributes(uint32_t va, uint32_t vb, float pos[3], float normal[3], float albedo[3]) const;
  void Score(const std::vector<uint32_t>& triangles);
  bool Splittable(uint32_t t) const;
  double Area(uint32_t t) const { return TriangleArea(scene_, t); }

  const RefineOptions& options_;
  Scene& scene_;
  // Set by Run.
  const TransferContext* ctx_ = nullptr;
  Transfer* transfer_ = nullptr;
  size_t stride_ = 0;
  double t_scale_ = 0;
  double reference_area_ = 1;  // mean area of the initial triangles

  std::vector<uint32_t> position_id_;  // per vertex
  uint32_t position_count_ = 0;
  EdgeTable edges_;                // position edge -> triangles
  std::vector<uint32_t> version_;  // per triangle: bumped on every change
  std::vector<uint8_t> depth_, frozen_;
  std::vector<uint8_t> traced_;  // per vertex: transfer known (from the midpoint cache or traced)
  std::priority_queue<QueueEntry> queue_;
  std::vector<uint32_t> touched_;
  // Midpoint samples by vertex pair: the traced transfer at the midpoint of edge (va, vb).
  FlatTable<uint32_t> sample_of_;
  std::vector<float> samples_;
  RefineStats stats_;
};

void Refiner::BuildConnectivity() {
  // Position ids: vertices with bit-identical positions share one, numbered in order of each
  // position's first vertex. Sorting by (bits, vertex id) puts every position's vertices together,
  // its first vertex leading.
  const uint32_t vertices = uint32_t(scene_.vertex_count());
  const auto bits = [&](uint32_t v) {
    std::array<uint32_t, 3> b;
    std::memcpy(b.data(), Pos(v), 12);
    return b;
  };
  std::vector<uint32_t> order(vertices);
  for (uint32_t v = 0; v < vertices; ++v) order[v] = v;
  tbb::parallel_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const auto ba = bits(a), bb = bits(b);
    return ba != bb ? ba < bb : a < b;
  });
  std::vector<uint32_t> first_of(vertices);  // the lowest vertex id at v's position
  for (size_t i = 0; i < order.size(); ++i)
    first_of[order[i]] = i > 0 && bits(order[i]) == bits(order[i - 1]) ? first_of[order[i - 1]] : order[i];
  position_id_.resize(vertices);
  for (uint32_t v = 0; v < vertices; ++v)
    position_id_[v] = first_of[v] == v ? position_count_++ : position_id_[first_of[v]];
  const uint32_t triangles = uint32_t(scene_.triangle_count());
  edges_.Reserve(size_t(triangles) * 3 / 2 + 16);  // most edges are shared by two triangles
  for (uint32_t t = 0; t < triangles; ++t)
    for (int k = 0; k < 3; ++k) AddEdge(t, k);
  version_.assign(triangles, 0);
  depth_.assign(triangles, 0);
  frozen_.assign(triangles, 0);
  traced_.assign(scene_.vertex_count(), 1);
  double total_area = 0;
  for (uint32_t i = 0; i < triangles; ++i) total_area += Area(i);
  if (total_area > 0) reference_area_ = total_area / double(triangles);
}

void Refiner::MidpointAttributes(uint32_t va, uint32_t vb, float pos[3], float normal[3],
                                 float albedo[3]) const {
  const float *a = Pos(va), *b = Pos(vb);
  const float *na = &scene_.normals[3 * size_t(va)], *nb = &scene_.normals[3 * size_t(vb)];
  const float *ca = &scene_.albedo[3 * size_t(va)], *cb = &scene_.albedo[3 * size_t(vb)];
  // Written symmetrically in a and b, so both orders give the same bits.
  float n[3];
  for (int i = 0; i < 3; ++i) {
    pos[i] = 0.5f * (a[i] + b[i]);
    n[i] = na[i] + nb[i];
    albedo[i] = 0.5f * (ca[i] + cb[i]);
  }
  const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int i = 0; i < 3; ++i) normal[i] = len > 0 ? n[i] / len : na[i];
}

uint32_t Refiner::NewMidpointVertex(uint32_t va, uint32_t vb, uint32_t position_id) {
  float p[3], n[3], c[3];
  MidpointAttributes(va, vb, p, n, c);
  const uint32_t v = uint32_t(scene_.vertex_count());
  scene_.positions.insert(scene_.positions.end(), p, p + 3);
  scene_.normals.insert(scene_.normals.end(), n, n + 3);
  scene_.albedo.insert(scene_.albedo.end(), c, c + 3);
  scene_.object_id.push_back(scene_.object_id[va]);
  position_id_.push_back(position_id);
  transfer_->coeffs.resize(transfer_->coeffs.size() + stride_);
  if (const uint32_t* sample = sample_of_.Find(PairKey(va, vb))) {
    std::memcpy(transfer_->vertex(v), &samples_[size_t(*sample) * stride_], stride_ * sizeof(float));
    traced_.push_back(1);
  } else {
    traced_.push_back(0);
  }
  return v;
}

bool Refiner::SplitEdge(uint64_t key) {
  const EdgeTable::Triangles incident = edges_.Get(key);
  // Check every child of every incident triangle first: all or nothing.
  struct Plan {
    uint32_t t;
    int k;  // local index of the split edge
  };
  boost::container::small_vector<Plan, 2> plans;
  for (uint32_t t : incident) {
    int k = 0;
    while (EdgeKey(t, k) != key) ++k;
    plans.push_back({t, k});
    const uint32_t a = Corner(t, k), b = Corner(t, (k + 1) % 3), c = Corner(t, (k + 2) % 3);
    float m[3], n[3], al[3];
    MidpointAttributes(a, b, m, n, al);
    if (!SameOrientation(Pos(a), m, Pos(c), Pos(a), Pos(b), Pos(c)) ||
        !SameOrientation(m, Pos(b), Pos(c), Pos(a), Pos(b), Pos(c))) {
      for (uint32_t u : incident) {
        frozen_[u] = 1;
        ++version_[u];
      }
      ++stats_.refused_splits;
      return false;
    }
  }
  edges_.Erase(key);
  const uint32_t mid_position = position_count_++;
  // One midpoint vertex per distinct vertex pair on the edge (copies along hard edges).
  boost::container::small_vector<std::pair<uint64_t, uint32_t>, 2> mids;
  for (const Plan& plan : plans) {
    const uint32_t t = plan.t;
    const int k = plan.k;
    const uint32_t a = Corner(t, k), b = Corner(t, (k + 1) % 3), c = Corner(t, (k + 2) % 3);
    const uint64_t pair = PairKey(a, b);
    uint32_t m = kNone;
    for (const auto& [p, v] : mids)
      if (p == pair) m = v;
    if (m == kNone) {
      m = NewMidpointVertex(std::min(a, b), std::max(a, b), mid_position);
      mids.push_back({pair, m});
    }
    // t = (a, b, c) becomes (a, m, c) and the new triangle u = (m, b, c), same orientation.
    const uint32_t u = uint32_t(scene_.triangle_count());
    const uint64_t bc = EdgeKey(t, (k + 1) % 3);
    scene_.triangles[3 * size_t(t)] = a;
    scene_.triangles[3 * size_t(t) + 1] = m;
    scene_.triangles[3 * size_t(t) + 2] = c;
    scene_.triangles.insert(scene_.triangles.end(), {m, b, c});
    version_.push_back(0);
    depth_.push_back(uint8_t(std::min(255, depth_[t] + 1)));
    depth_[t] = depth_[u];
    frozen_.push_back(0);
    edges_.Replace(bc, t, u);
    AddEdge(t, 0);  // (a, m)
    AddEdge(t, 1);  // (m, c), shared with u
    AddEdge(u, 0);  // (m, b)
    AddEdge(u, 2);  // (c, m); u's (b, c) took t's place above
    Touch(t);
    Touch(u);
  }
  ++stats_.splits;
  return true;
}

bool Refiner::RefineTriangle(uint32_t t0) {
  const uint32_t start_version = version_[t0];
  for (int guard = 0; guard < 4096 && version_[t0] == start_version; ++guard) {
    uint32_t t = t0;
    for (int step = 0;; ++step) {
      const uint64_t key = EdgeKey(t, LongestEdge(t));
      const EdgeTable::Triangles incident = edges_.Get(key);
      uint32_t next = kNone;
      for (uint32_t u : incident)
        if (u != t && EdgeKey(u, LongestEdge(u)) != key) {
          next = u;
          break;
        }
      if (next == kNone || step > 4096) {
        if (!SplitEdge(key)) {
          if (!frozen_[t0]) frozen_[t0] = 1, ++version_[t0];
          return false;
        }
        break;
      }
      t = next;
    }
  }
  return true;
}

bool Refiner::Splittable(uint32_t t) const {
  if (frozen_[t] || depth_[t] >= options_.max_depth) return false;
  return EdgeLength2(t, LongestEdge(t)) >= options_.min_edge * options_.min_edge;
}

void Refiner::TraceNewVertices(size_t first) {
  std::vector<uint32_t> pending;
  std::vector<float> positions, normals, albedo;
  for (size_t v = first; v < scene_.vertex_count(); ++v) {
    if (traced_[v]) continue;
    pending.push_back(uint32_t(v));
    positions.insert(positions.end(), Pos(uint32_t(v)), Pos(uint32_t(v)) + 3);
    normals.insert(normals.end(), &scene_.normals[3 * v], &scene_.normals[3 * v + 3]);
    albedo.insert(albedo.end(), &scene_.albedo[3 * v], &scene_.albedo[3 * v + 3]);
  }
  std::vector<float> out(pending.size() * stride_);
  stats_.rays_cast += TracePoints(*ctx_, positions, normals, albedo, out.data());
  for (size_t i = 0; i < pending.size(); ++i) {
    std::copy_n(&out[i * stride_], stride_, transfer_->vertex(pending[i]));
    traced_[pending[i]] = 1;
  }
}

void Refiner::SampleMidpoints(const std::vector<uint32_t>& triangles, const ProgressFn& progress) {
  std::vector<std::pair<uint32_t, uint32_t>> missing;
  for (uint32_t t : triangles) {
    if (!Splittable(t)) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = Corner(t, k), b = Corner(t, (k + 1) % 3);
      if (sample_of_.Insert(PairKey(a, b), uint32_t(samples_.size() / stride_ + missing.size())).second)
        missing.push_back({std::min(a, b), std::max(a, b)});
    }
  }
  const size_t base = samples_.size() / stride_;
  samples_.resize(samples_.size() + missing.size() * stride_);
  std::vector<float> positions(3 * missing.size()), normals(3 * missing.size()), albedo(3 * missing.size());
  for (size_t i = 0; i < missing.size(); ++i)
    MidpointAttributes(missing[i].first, missing[i].second, &positions[3 * i], &normals[3 * i],
                       &albedo[3 * i]);
  stats_.rays_cast +=
      TracePoints(*ctx_, positions, normals, albedo, &samples_[base * stride_], progress, "midpoint samples");
  stats_.midpoint_samples += missing.size();
}

void Refiner::Score(const std::vector<uint32_t>& triangles) {
  std::vector<double> scores(triangles.size(), -1.0), keys(triangles.size(), 0.0);
  tbb::parallel_for(size_t(0), triangles.size(), [&](size_t i) {
    const uint32_t t = triangles[i];
    if (!Splittable(t)) return;
    const double area = Area(t);
    if (options_.uniform) {
      scores[i] = keys[i] = area;
      return;
    }
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = Corner(t, k), b = Corner(t, (k + 1) % 3);
      const float* mid = nullptr;
      if (options_.estimator == Estimator::kSampled)
        mid = &samples_[size_t(*sample_of_.Find(PairKey(a, b))) * stride_];  // sampled before scoring
      sum += EdgeError(options_.estimator, transfer_->vertex(a), transfer_->vertex(b), mid, stride_,
                       &scene_.normals[3 * size_t(a)], &scene_.normals[3 * size_t(b)], t_scale_);
    }
    scores[i] = sum / (options_.estimator == Estimator::kRelative ? 1.0 : t_scale_);
    keys[i] = options_.area_weighted ? scores[i] * std::sqrt(area / reference_area_) : scores[i];
  });
  for (size_t i = 0; i < triangles.size(); ++i)
    if (scores[i] >= 0 && (options_.uniform || scores[i] > options_.tolerance))
      queue_.push({keys[i], triangles[i], version_[triangles[i]]});
}

RefineStats Refiner::Run(const TransferContext& ctx, Transfer& transfer, const ProgressFn& progress) {
  ctx_ = &ctx;
  transfer_ = &transfer;
  stride_ = transfer.stride();
  auto t = Clock::now();
  for (size_t v = 0; v < scene_.vertex_count(); ++v)
    t_scale_ = std::max(t_scale_, Norm(transfer_->vertex(v), stride_));
  if (t_scale_ == 0) t_scale_ = 1;
  stats_.seconds_splitting += Since(t);

  std::vector<uint32_t> all(scene_.triangle_count());
  for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  t = Clock::now();
  if (!options_.uniform && options_.estimator == Estimator::kSampled) SampleMidpoints(all, progress);
  stats_.seconds_transfer += Since(t);
  t = Clock::now();
  Score(all);
  stats_.seconds_scoring += Since(t);

  const size_t budget = options_.budget ? options_.budget : SIZE_MAX;
  const size_t initial = scene_.triangle_count();
  while (!queue_.empty() && scene_.triangle_count() < budget) {
    ++stats_.rounds;
    // A batch proportional to the queue, so rounds stay few while the queue is large and the
    // order stays close to strict worst-first as it drains.
    const size_t batch = std::clamp<size_t>(queue_.size() / 8, 16, 8192);
    const size_t first_vertex = scene_.vertex_count();
    touched_.clear();
    t = Clock::now();
    std::vector<QueueEntry> popped;
    while (!queue_.empty() && popped.size() < batch) {
      const QueueEntry e = queue_.top();
      queue_.pop();
      if (e.version == version_[e.triangle]) popped.push_back(e);
    }
    stats_.seconds_queue += Since(t);
    t = Clock::now();
    for (const QueueEntry& e : popped) {
      if (scene_.triangle_count() >= budget) {
        queue_.push(e);  // keep it for a later call's accounting; the loop ends below
        break;
      }
      if (e.version != version_[e.triangle]) continue;  // changed earlier in this round
      RefineTriangle(e.triangle);
    }
    stats_.seconds_splitting += Since(t);
    t = Clock::now();
    TraceNewVertices(first_vertex);
    std::sort(touched_.begin(), touched_.end());
    touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
    if (!options_.uniform && options_.estimator == Estimator::kSampled) SampleMidpoints(touched_);
    stats_.seconds_transfer += Since(t);
    t = Clock::now();
    Score(touched_);
    stats_.seconds_scoring += Since(t);
    if (progress) {
      const size_t goal =
          options_.budget ? budget - initial : scene_.triangle_count() - initial + queue_.size();
      progress("refine", std::min(goal, scene_.triangle_count() - initial), goal);
    }
  }
  if (options_.budget && scene_.triangle_count() > options_.budget)
    stats_.overshoot = scene_.triangle_count() - options_.budget;
  return stats_;
}

Refinement::Refinement(const RefineOptions& options, Scene& scene)
    : impl_(std::make_unique<Refiner>(options, scene)) {
  impl_->BuildConnectivity();
}

Refinement::~Refinement() = default;

RefineStats Refinement::Run(const TransferContext& ctx, Transfer& transfer, const ProgressFn& progress) {
  return impl_->Run(ctx, transfer, progress);
}

RefineStats Refine(const TransferContext& ctx, const RefineOptions& options, Scene& scene, Transfer& transfer,
                   const ProgressFn& progress) {
  return Refinement(options, scene).Run(ctx, transfer, progress);
}

}  // namespace prt
