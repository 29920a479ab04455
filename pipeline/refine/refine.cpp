#include "pipeline/refine/refine.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <queue>
#include <string>

#include "pipeline/core/names.h"
#include "pipeline/core/stopwatch.h"
#include "pipeline/refine/bisection.h"
#include "pipeline/refine/flat_table.h"
#include "pipeline/transfer/matrix.h"

namespace prt {
namespace {

struct QueueEntry {
  double score;
  uint32_t triangle, version;
  // Highest score first; ties go to the lower triangle id, so the order is total.
  bool operator<(const QueueEntry& o) const {
    return score != o.score ? score < o.score : triangle > o.triangle;
  }
};

}  // namespace

Result<Priority> ParsePriority(std::string_view name) {
  PRT_ASSIGN_OR_RETURN(const uint32_t i, ParseName(kPriorityNames, "priority", name));
  return Priority(i);
}

const char* PriorityName(Priority priority) { return kPriorityNames[size_t(priority)]; }

double MinEdgeFor(const RefineOptions& options, const Scene& scene) {
  return options.min_edge ? *options.min_edge
                          : kDefaultMinEdgeFraction * ComputeBounds(scene.positions).diagonal();
}

Status CheckRefineOptions(const RefineOptions& options) {
  if (!(options.tolerance >= 0) || !std::isfinite(options.tolerance))
    return InvalidInput("tolerance " + std::to_string(options.tolerance) + ": must be a finite number >= 0");
  if (options.min_edge && (!(*options.min_edge >= 0) || !std::isfinite(*options.min_edge)))
    return InvalidInput("min edge " + std::to_string(*options.min_edge) + ": must be a finite length >= 0");
  if (!(options.target_rms >= 0) || !std::isfinite(options.target_rms))
    return InvalidInput("target RMS " + std::to_string(options.target_rms) +
                        ": must be a finite number >= 0");
  if (options.target_rms > 0 && (options.uniform || options.estimator != Estimator::kSampled))
    return InvalidInput("a target RMS needs the sampled estimator and adaptive refinement");
  if (options.max_depth < 1 || options.max_depth > kMaxDepth)
    return InvalidInput("max depth " + std::to_string(options.max_depth) + ": must be 1 to " +
                        std::to_string(kMaxDepth));
  return Status::Ok();
}

class Refiner {
 public:
  // Builds the connectivity; reads only the mesh's positions and triangles.
  Refiner(const RefineOptions& options, Scene& scene);
  RefineStats Run(const TransferContext& ctx, Transfer& transfer, const StageCall& call,
                  const GatherSource* gather, const GlossyRefinement* glossy);
  const float* MidpointSample(uint32_t a, uint32_t b) const {
    const uint32_t* sample = sample_of_.Find(PairKey(a, b));
    return sample ? &samples_[size_t(*sample) * stride_] : nullptr;
  }

 private:
  // The new vertex's transfer: the midpoint sample of (a, b) when there is one, else traced
  // with the round's other new vertices (TraceNewVertices).
  void OnNewVertex(uint32_t v, uint32_t a, uint32_t b, std::span<const uint32_t> opposite);
  // Adds a point on the edge (a, b) to `sectors`: the corners at `p` of the triangles a split at p
  // would make of the triangles on the edge, whose corners opposite it are `opposite` (transfer.h).
  void AddEdgePoint(const float p[3], uint32_t a, uint32_t b, std::span<const uint32_t> opposite,
                    PointSectors& sectors) const;
  void TraceNewVertices(size_t first);
  // Traces the midpoints of `triangles`' edges that have no sample yet: the splittable triangles', and
  // with `with_stuck` also those that cannot be split, whose error the target's estimate needs.
  // Reports progress when asked (the initial scoring, which traces as long as the initial transfer).
  void SampleMidpoints(const std::vector<uint32_t>& triangles, bool report = false, bool with_stuck = false);
  // How this process traces a batch of points, with progress when `report`: their transfer into
  // `out` and, in a glossy bake, their matrices into `matrices_out`. Returns the rays cast.
  size_t Trace(const PointSet& points, std::span<const float> albedo, float* out, float* matrices_out,
               std::string_view label, bool report);
  // The edge (a, b)'s error by the estimator, `mid` its midpoint sample's index (kSampled only).
  double EdgeScore(uint32_t a, uint32_t b, uint32_t mid) const;
  // A glossy edge's error with the midpoint's transfer and matrix `mid` (read by kSampled only).
  double GlossyEdgeScore(uint32_t a, uint32_t b, GlossyValue mid) const;
  // A glossy vertex's value and specular weights (SpecularWeights::Of of its specular).
  GlossyValue Glossy(uint32_t v) const {
    return {transfer_->vertex(v), &(*matrices_)[size_t(v) * matrix_stride_]};
  }
  void WeightsOf(uint32_t v, float* out) const;
  void Score(const std::vector<uint32_t>& triangles);
  // Updates the surface's squared error sum with `triangles`' new scores (-1: not splittable) and,
  // for those that cannot be split, the score their samples give (-1: none).
  void Account(const std::vector<uint32_t>& triangles, const std::vector<double>& scores,
               const std::vector<double>& stuck_scores);
  double EstimatedRms() const { return counted_area_ > 0 ? std::sqrt(square_sum_ / counted_area_) : 0.0; }
  bool TargetMet() const { return options_.target_rms > 0 && EstimatedRms() <= options_.target_rms; }
  // The triangles that cannot be split alone hold more than the target: no split can reach it.
  bool TargetOutOfReach() const {
    return options_.target_rms > 0 && counted_area_ > 0 &&
           std::sqrt(stuck_sum_ / counted_area_) > options_.target_rms;
  }
  bool Splittable(uint32_t t) const;
  uint32_t Corner(uint32_t t, int k) const { return scene_.triangles[3 * size_t(t) + k]; }
  const float* Pos(uint32_t v) const { return &scene_.positions[3 * size_t(v)]; }
  double Area(uint32_t t) const { return TriangleArea(scene_, t); }
  bool Sampled() const { return !options_.uniform && options_.estimator == Estimator::kSampled; }
  // The triangles the budget counts: all but the occluders'.
  size_t Counted() const { return scene_.triangle_count() - occluder_triangles_; }

  const RefineOptions options_;
  const double min_edge_;
  Scene& scene_;
  Bisection bisection_;
  const NewVertexFn on_new_vertex_;
  // Set by Run.
  const TransferContext* ctx_ = nullptr;
  const StageCall* call_ = nullptr;
  const GatherSource* gather_ = nullptr;
  Transfer* transfer_ = nullptr;
  size_t stride_ = 0;
  // A glossy bake's: its options and every vertex's matrix; with the sampled estimator, each
  // midpoint sample's edge score (at the index of its transfer in samples_), computed as it is
  // traced so that its matrix need not be kept.
  const GlossyRefinement* glossy_ = nullptr;
  std::optional<SpecularWeights> weights_;
  std::vector<float>* matrices_ = nullptr;
  size_t matrix_stride_ = 0;
  std::vector<double> sample_scores_;
  double t_scale_ = 0;
  double reference_area_ = 1;  // mean area of the initial triangles

  std::vector<uint8_t> traced_;  // per vertex: transfer known (from the midpoint cache or traced)
  // Per vertex made since the last trace and not yet traced: the ends of the edge it split, then
  // the corners opposite that edge (for its sectors), at [opposite_begin_[v], opposite_begin_[v + 1]).
  std::vector<uint32_t> opposite_begin_, opposite_;
  std::priority_queue<QueueEntry> queue_;
  // Midpoint samples by vertex pair: the traced transfer at the midpoint of edge (va, vb).
  FlatTable<uint32_t> sample_of_;
  std::vector<float> samples_;
  RefineStats stats_;
  size_t occluder_triangles_ = 0;
  // With a target RMS, per triangle: its estimated mean squared error (kScoreToRms * score)^2, -1
  // before it has one, and area times that as added to square_sum_.
  std::vector<float> density_, contribution_;
  std::vector<uint8_t> stuck_;  // not splittable: its contribution is also in stuck_sum_
  double square_sum_ = 0, stuck_sum_ = 0, counted_area_ = 0;
};

Refiner::Refiner(const RefineOptions& options, Scene& scene)
    : options_(options),
      min_edge_(MinEdgeFor(options, scene)),
      scene_(scene),
      bisection_(scene),
      on_new_vertex_([this](uint32_t v, uint32_t a, uint32_t b, std::span<const uint32_t> opposite) {
        OnNewVertex(v, a, b, opposite);
      }) {
  traced_.assign(scene_.vertex_count(), 1);
  const size_t triangles = scene_.triangle_count();
  double total_area = 0;
  for (size_t i = 0; i < triangles; ++i) total_area += Area(uint32_t(i));
  if (total_area > 0) reference_area_ = total_area / double(triangles);
  stats_.min_edge = min_edge_;
}

void Refiner::OnNewVertex(uint32_t v, uint32_t va, uint32_t vb, std::span<const uint32_t> opposite) {
  transfer_->coeffs.resize(transfer_->coeffs.size() + stride_);
  if (matrices_) matrices_->resize(matrices_->size() + matrix_stride_);
  opposite_begin_.resize(v, uint32_t(opposite_.size()));  // earlier vertices: no corners
  opposite_begin_.push_back(uint32_t(opposite_.size()));
  // A glossy bake keeps no sample's matrix: its new vertices are traced, transfer and matrix alike.
  const uint32_t* sample = matrices_ ? nullptr : sample_of_.Find(PairKey(va, vb));
  if (sample) {
    std::memcpy(transfer_->vertex(v), &samples_[size_t(*sample) * stride_], stride_ * sizeof(float));
    traced_.push_back(1);
  } else {
    traced_.push_back(0);
    opposite_.insert(opposite_.end(), {va, vb});
    opposite_.insert(opposite_.end(), opposite.begin(), opposite.end());
  }
}

void Refiner::AddEdgePoint(const float p[3], uint32_t a, uint32_t b, std::span<const uint32_t> opposite,
                           PointSectors& sectors) const {
  for (uint32_t c : opposite) AddEdgeSectors(p, Pos(a), Pos(b), Pos(c), ctx_->ray_offset, sectors);
  sectors.EndPoint();
}

bool Refiner::Splittable(uint32_t t) const {
  if (bisection_.frozen(t) || bisection_.depth(t) >= options_.max_depth || scene_.occluder_triangle(t))
    return false;
  return bisection_.LongestEdgeLength2(t) >= min_edge_ * min_edge_;
}

void Refiner::TraceNewVertices(size_t first) {
  std::vector<uint32_t> pending;
  std::vector<float> positions, normals, albedo;
  PointSectors sectors;
  opposite_begin_.resize(scene_.vertex_count() + 1, uint32_t(opposite_.size()));
  for (size_t v = first; v < scene_.vertex_count(); ++v) {
    if (traced_[v]) continue;
    pending.push_back(uint32_t(v));
    positions.insert(positions.end(), Pos(uint32_t(v)), Pos(uint32_t(v)) + 3);
    normals.insert(normals.end(), &scene_.normals[3 * v], &scene_.normals[3 * v + 3]);
    albedo.insert(albedo.end(), &scene_.albedo[3 * v], &scene_.albedo[3 * v + 3]);
    const std::span<const uint32_t> edge = std::span<const uint32_t>(opposite_).subspan(
        opposite_begin_[v], opposite_begin_[v + 1] - opposite_begin_[v]);
    AddEdgePoint(Pos(uint32_t(v)), edge[0], edge[1], edge.subspan(2), sectors);
  }
  std::vector<float> out(pending.size() * stride_), matrices(matrices_ ? pending.size() * matrix_stride_ : 0);
  stats_.rays_cast +=
      Trace({positions, normals, &sectors}, albedo, out.data(), matrices.data(), "new vertices", false);
  for (size_t i = 0; i < pending.size(); ++i) {
    std::copy_n(&out[i * stride_], stride_, transfer_->vertex(pending[i]));
    if (matrices_)
      std::copy_n(&matrices[i * matrix_stride_], matrix_stride_, &(*matrices_)[pending[i] * matrix_stride_]);
    traced_[pending[i]] = 1;
  }
  // Every vertex so far is traced: the opposite corners are no longer needed.
  opposite_.clear();
  opposite_begin_.assign(scene_.vertex_count(), 0);
}

size_t Refiner::Trace(const PointSet& points, std::span<const float> albedo, float* out, float* matrices_out,
                      std::string_view label, bool report) {
  StageCall call{.distribution = call_->distribution, .label = label};
  if (report) call.progress = call_->progress;
  // The matrices come from the transfer's own rays (a glossy bake has no gather source).
  if (matrices_) return TraceTransferAndMatrices(*ctx_, points, albedo, out, matrices_out, call);
  return TracePoints(*ctx_, points, albedo, out, call, gather_);
}

void Refiner::SampleMidpoints(const std::vector<uint32_t>& triangles, bool report, bool with_stuck) {
  std::vector<std::pair<uint32_t, uint32_t>> missing;
  for (uint32_t t : triangles) {
    if (!Splittable(t) && !(with_stuck && !scene_.occluder_triangle(t))) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = Corner(t, k), b = Corner(t, (k + 1) % 3);
      if (sample_of_.Insert(PairKey(a, b), uint32_t(samples_.size() / stride_ + missing.size())).second)
        missing.push_back({std::min(a, b), std::max(a, b)});
    }
  }
  const size_t base = samples_.size() / stride_;
  samples_.resize(samples_.size() + missing.size() * stride_);
  std::vector<float> matrices(matrices_ ? missing.size() * matrix_stride_ : 0);
  std::vector<float> positions(3 * missing.size()), normals(3 * missing.size()), albedo(3 * missing.size());
  PointSectors sectors;
  boost::container::small_vector<uint32_t, 4> opposite;
  for (size_t i = 0; i < missing.size(); ++i) {
    bisection_.MidpointAttributes(missing[i].first, missing[i].second, &positions[3 * i], &normals[3 * i],
                                  &albedo[3 * i]);
    bisection_.OppositeCorners(missing[i].first, missing[i].second, opposite);
    AddEdgePoint(&positions[3 * i], missing[i].first, missing[i].second,
                 std::span<const uint32_t>(opposite.data(), opposite.size()), sectors);
  }
  stats_.rays_cast += Trace({positions, normals, &sectors}, albedo, &samples_[base * stride_],
                            matrices.data(), "midpoint samples", report);
  stats_.midpoint_samples += missing.size();
  if (!matrices_) return;
  sample_scores_.resize(base + missing.size());
  tbb::parallel_for(size_t(0), missing.size(), [&](size_t i) {
    sample_scores_[base + i] =
        GlossyEdgeScore(missing[i].first, missing[i].second,
                        {&samples_[(base + i) * stride_], &matrices[i * matrix_stride_]});
  });
}

void Refiner::Score(const std::vector<uint32_t>& triangles) {
  std::vector<double> scores(triangles.size(), -1.0), stuck_scores(triangles.size(), -1.0),
      keys(triangles.size(), 0.0);
  // The sum of the edges' errors, or -1 when an edge's midpoint was not sampled.
  const auto edge_sum = [&](uint32_t t) {
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = Corner(t, k), b = Corner(t, (k + 1) % 3);
      uint32_t mid = 0;
      if (options_.estimator == Estimator::kSampled) {
        const uint32_t* sample = sample_of_.Find(PairKey(a, b));
        if (!sample) return -1.0;
        mid = *sample;
      }
      sum += EdgeScore(a, b, mid);
    }
    return sum / (options_.estimator == Estimator::kRelative ? 1.0 : t_scale_);
  };
  tbb::parallel_for(size_t(0), triangles.size(), [&](size_t i) {
    const uint32_t t = triangles[i];
    if (!Splittable(t)) {
      if (options_.target_rms > 0 && !scene_.occluder_triangle(t)) stuck_scores[i] = edge_sum(t);
      return;
    }
    const double area = Area(t);
    if (options_.uniform) {
      scores[i] = keys[i] = area;
      return;
    }
    scores[i] = edge_sum(t);  // every splittable triangle's midpoints are sampled before scoring
    keys[i] =
        options_.priority == Priority::kErrorArea ? scores[i] * std::sqrt(area / reference_area_) : scores[i];
  });
  if (options_.target_rms > 0) Account(triangles, scores, stuck_scores);
  for (size_t i = 0; i < triangles.size(); ++i)
    if (scores[i] >= 0 && (options_.uniform || scores[i] > options_.tolerance))
      queue_.push({keys[i], triangles[i], bisection_.version(triangles[i])});
}

void Refiner::WeightsOf(uint32_t v, float* out) const {
  if (scene_.specular.empty())
    weights_->Of(glossy_->f0.data(), glossy_->parameter, out);
  else
    weights_->Of(&scene_.specular[4 * size_t(v)], scene_.specular[4 * size_t(v) + 3], out);
}

double Refiner::EdgeScore(uint32_t a, uint32_t b, uint32_t mid) const {
  if (!glossy_)
    return EdgeError(options_.estimator, transfer_->vertex(a), transfer_->vertex(b),
                     samples_.data() + size_t(mid) * stride_, stride_, &scene_.normals[3 * size_t(a)],
                     &scene_.normals[3 * size_t(b)], t_scale_);
  return options_.estimator == Estimator::kSampled ? sample_scores_[mid] : GlossyEdgeScore(a, b, {});
}

double Refiner::GlossyEdgeScore(uint32_t a, uint32_t b, GlossyValue mid) const {
  // The midpoint's specular is halfway between the ends' (Bisection's), and so are its weights,
  // which are linear in F0 and nearly so in the parameter.
  float wa[3 * (kMaxLmax + 1)], wb[3 * (kMaxLmax + 1)];
  WeightsOf(a, wa);
  WeightsOf(b, wb);
  for (size_t i = 0; i < weights_->size(); ++i) wa[i] = 0.5f * (wa[i] + wb[i]);
  return GlossyEdgeError(options_.estimator, Glossy(a), Glossy(b), mid, transfer_->channels, transfer_->lmax,
                         wa, &scene_.normals[3 * size_t(a)], &scene_.normals[3 * size_t(b)], t_scale_);
}

void Refiner::Account(const std::vector<uint32_t>& triangles, const std::vector<double>& scores,
                      const std::vector<double>& stuck_scores) {
  density_.resize(scene_.triangle_count(), -1.0f);
  contribution_.resize(scene_.triangle_count(), 0.0f);
  stuck_.resize(scene_.triangle_count(), 0);
  // Read every inherited density before any is replaced, so none inherits a sibling's new one.
  std::vector<float> density(triangles.size());
  for (size_t i = 0; i < triangles.size(); ++i) {
    const uint32_t t = triangles[i];
    const float own = density_[t], from = density_[bisection_.parent(t)];
    const double score = scores[i] >= 0 ? scores[i] : stuck_scores[i];
    density[i] = score >= 0  ? float(std::pow(kScoreToRms * score, 2))
                 : own >= 0  ? own
                 : from >= 0 ? from
                             : 0.0f;
  }
  for (size_t i = 0; i < triangles.size(); ++i) {
    const uint32_t t = triangles[i];
    const float contribution = scene_.occluder_triangle(t) ? 0.0f : float(Area(t) * density[i]);
    square_sum_ += double(contribution) - double(contribution_[t]);
    // A triangle that cannot be split now never will be: its share stays in the sum.
    if (stuck_[t]) stuck_sum_ -= double(contribution_[t]);
    stuck_[t] = scores[i] < 0;
    if (stuck_[t]) stuck_sum_ += double(contribution);
    contribution_[t] = contribution;
    density_[t] = density[i];
  }
}

RefineStats Refiner::Run(const TransferContext& ctx, Transfer& transfer, const StageCall& call,
                         const GatherSource* gather, const GlossyRefinement* glossy) {
  ctx_ = &ctx;
  call_ = &call;
  gather_ = gather;
  transfer_ = &transfer;
  stride_ = transfer.stride();
  Stopwatch t;
  if (glossy) {
    glossy_ = glossy;
    // Refinement interpolates the specular, so the input's range holds every new vertex's.
    float lowest = glossy->parameter, highest = glossy->parameter;
    if (!scene_.specular.empty()) {
      lowest = highest = scene_.specular[3];
      for (size_t v = 0; v < scene_.vertex_count(); ++v) {
        lowest = std::min(lowest, scene_.specular[4 * v + 3]);
        highest = std::max(highest, scene_.specular[4 * v + 3]);
      }
    }
    weights_.emplace(glossy->model, transfer.lmax, lowest, highest);
    matrices_ = glossy->matrices;
    matrix_stride_ = MatrixStride(ctx);
    // The largest exit radiance any vertex sends under a unit-power light, the diffuse bake's
    // LargestNorm with the specular.
    float w[3 * (kMaxLmax + 1)];
    for (uint32_t v = 0; v < scene_.vertex_count(); ++v) {
      WeightsOf(v, w);
      t_scale_ = std::max(t_scale_, GlossyNorm(Glossy(v), transfer.channels, transfer.lmax, w));
    }
  } else {
    t_scale_ = LargestNorm(transfer);
  }
  if (t_scale_ == 0) t_scale_ = 1;
  stats_.seconds_splitting += t.Seconds();

  // A budget the mesh already meets refines nothing: no midpoint is worth tracing.
  // Occluders are never split, and the budget is the rest's.
  occluder_triangles_ = 0;
  for (size_t tri = 0; tri < scene_.triangle_count(); ++tri)
    occluder_triangles_ += scene_.occluder_triangle(tri);
  if (options_.budget && Counted() >= options_.budget) {
    stats_.overshoot = Counted() - options_.budget;
    stats_.stop = RefineStop::kBudget;
    return stats_;
  }
  if (options_.target_rms > 0)
    for (size_t tri = 0; tri < scene_.triangle_count(); ++tri)
      counted_area_ += scene_.occluder_triangle(tri) ? 0.0 : Area(uint32_t(tri));
  std::vector<uint32_t> all(scene_.triangle_count());
  for (uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  t.Restart();
  // The target's estimate needs the initial triangles that cannot be split too: no parent's
  // density stands in for theirs.
  if (Sampled()) SampleMidpoints(all, true, options_.target_rms > 0);
  stats_.seconds_transfer += t.Seconds();
  t.Restart();
  Score(all);
  stats_.seconds_scoring += t.Seconds();

  const size_t budget = options_.budget ? options_.budget : SIZE_MAX;
  const size_t initial = Counted();
  while (!queue_.empty() && Counted() < budget && !TargetMet() && !TargetOutOfReach()) {
    ++stats_.rounds;
    // A batch proportional to the queue, so rounds stay few while the queue is large and the
    // order stays close to strict worst-first as it drains.
    const size_t batch = std::clamp<size_t>(queue_.size() / 8, 16, 8192);
    const size_t first_vertex = scene_.vertex_count();
    bisection_.ClearTouched();
    t.Restart();
    std::vector<QueueEntry> popped;
    while (!queue_.empty() && popped.size() < batch) {
      const QueueEntry e = queue_.top();
      queue_.pop();
      if (e.version == bisection_.version(e.triangle)) popped.push_back(e);
    }
    stats_.seconds_queue += t.Seconds();
    t.Restart();
    for (const QueueEntry& e : popped) {
      if (Counted() >= budget) {
        queue_.push(e);  // keep it for a later call's accounting; the loop ends below
        break;
      }
      if (e.version != bisection_.version(e.triangle)) continue;  // changed earlier in this round
      bisection_.RefineTriangle(e.triangle, on_new_vertex_);
    }
    stats_.seconds_splitting += t.Seconds();
    t.Restart();
    TraceNewVertices(first_vertex);
    std::vector<uint32_t>& touched = bisection_.touched();
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    if (Sampled()) SampleMidpoints(touched);
    stats_.seconds_transfer += t.Seconds();
    t.Restart();
    Score(touched);
    stats_.seconds_scoring += t.Seconds();
    if (call.progress) {
      const size_t goal = options_.budget ? budget - initial : Counted() - initial + queue_.size();
      call.progress("refine", std::min(goal, Counted() - initial), goal);
    }
  }
  if (options_.budget && Counted() > options_.budget) stats_.overshoot = Counted() - options_.budget;
  stats_.stop = TargetMet()           ? RefineStop::kTarget
                : Counted() >= budget ? RefineStop::kBudget
                                      : RefineStop::kNothingLeft;
  stats_.estimated_rms = EstimatedRms();
  stats_.splits = bisection_.splits();
  stats_.refused_splits = bisection_.refused_splits();
  return stats_;
}

Refinement::Refinement(const RefineOptions& options, Scene& scene)
    : impl_(std::make_unique<Refiner>(options, scene)) {}

Refinement::~Refinement() = default;

RefineStats Refinement::Run(const TransferContext& ctx, Transfer& transfer, const StageCall& call,
                            const GatherSource* gather, const GlossyRefinement* glossy) {
  return impl_->Run(ctx, transfer, call, gather, glossy);
}

const float* Refinement::MidpointSample(uint32_t a, uint32_t b) const { return impl_->MidpointSample(a, b); }

RefineStats Refine(const TransferContext& ctx, const RefineOptions& options, Scene& scene, Transfer& transfer,
                   const StageCall& call) {
  return Refinement(options, scene).Run(ctx, transfer, call, nullptr);
}

}  // namespace prt
