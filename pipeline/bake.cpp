#include "pipeline/bake.h"

#include <tbb/flow_graph.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>

namespace prt {
namespace {

using Clock = std::chrono::steady_clock;
using Node = tbb::flow::continue_node<tbb::flow::continue_msg>;

// What the nodes share besides the result: the first failure and the timings. A failed node
// still signals its successors (a continue_node fires when all its predecessors have), and they
// skip their work.
class GraphState {
 public:
  explicit GraphState(Clock::time_point start) : start_(start) {}

  // Runs `work` as node `stage` unless an earlier node failed; records its span and status.
  void Run(const char* stage, const std::function<Status()>& work) {
    if (failed_) return;
    const double begin = Since();
    Status s = work();
    const double end = Since();
    std::lock_guard lock(mutex_);
    timeline_.push_back({stage, begin, end});
    seconds_[stage] += end - begin;
    if (!s.ok() && !failed_.exchange(true)) failure_ = std::move(s);
  }
  void AddSeconds(const std::string& stage, double s) {
    std::lock_guard lock(mutex_);
    seconds_[stage] += s;
  }
  double Since() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  // After the graph is done.
  Status failure() const { return failed_ ? failure_ : Status(); }
  std::vector<StageSpan> timeline() && {
    std::sort(timeline_.begin(), timeline_.end(),
              [](const StageSpan& a, const StageSpan& b) { return a.start < b.start; });
    return std::move(timeline_);
  }
  std::map<std::string, double> seconds() && { return std::move(seconds_); }

 private:
  const Clock::time_point start_;
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  Status failure_;
  std::vector<StageSpan> timeline_;
  std::map<std::string, double> seconds_;
};

}  // namespace

Result<BakeResult> RunBake(Scene scene, const BakeOptions& options, const ProgressFn& progress) {
  GraphState state(Clock::now());
  BakeResult result;
  result.scene = std::move(scene);
  result.initial_vertices = result.scene.vertex_count();
  result.initial_triangles = result.scene.triangle_count();
  Scene& mesh = result.scene;
  std::unique_ptr<Refinement> refinement;

  tbb::flow::graph graph;
  tbb::flow::broadcast_node<tbb::flow::continue_msg> start(graph);
  Node bvh(graph, [&](tbb::flow::continue_msg) {
    state.Run("bvh", [&]() -> Status {
      PRT_ASSIGN_OR_RETURN(result.surface_rays, RayScene::Build(mesh.positions, mesh.triangles));
      return {};
    });
  });
  Node transfer(graph, [&](tbb::flow::continue_msg) {
    state.Run("transfer", [&]() -> Status {
      result.context = MakeTransferContext(options.transfer, mesh, result.surface_rays.get());
      result.rays_cast = ComputeTransfer(result.context, mesh, 0, result.transfer, progress);
      return {};
    });
  });
  Node connectivity(graph, [&](tbb::flow::continue_msg) {
    state.Run("connectivity", [&]() -> Status {
      refinement = std::make_unique<Refinement>(*options.refine, mesh);
      return {};
    });
  });
  Node refine(graph, [&](tbb::flow::continue_msg) {
    state.Run("refine", [&]() -> Status {
      result.refine = refinement->Run(result.context, result.transfer, progress);
      result.rays_cast += result.refine.rays_cast;
      state.AddSeconds("scoring", result.refine.seconds_scoring);
      state.AddSeconds("splitting", result.refine.seconds_splitting);
      state.AddSeconds("queue", result.refine.seconds_queue);
      state.AddSeconds("refine_transfer", result.refine.seconds_transfer);
      return {};
    });
  });
  // Freeing the refinement's state (edge table, midpoint samples, queue: hundreds of MiB on large
  // scenes) is serial work of its own, done beside compression.
  Node release(graph, [&](tbb::flow::continue_msg) {
    state.Run("release", [&] {
      refinement.reset();
      return Status::Ok();
    });
  });
  Node final_bvh(graph, [&](tbb::flow::continue_msg) {
    state.Run("final_bvh", [&]() -> Status {
      PRT_ASSIGN_OR_RETURN(result.final_rays_, RayScene::Build(mesh.positions, mesh.triangles));
      return {};
    });
  });
  Node compress(graph, [&](tbb::flow::continue_msg) {
    state.Run("compress", [&] { return options.compress(result); });
  });

  tbb::flow::make_edge(start, bvh);
  tbb::flow::make_edge(bvh, transfer);
  Node* last = &transfer;  // the node after which the mesh and transfer are final
  if (options.refine) {
    tbb::flow::make_edge(start, connectivity);
    tbb::flow::make_edge(transfer, refine);
    tbb::flow::make_edge(connectivity, refine);
    last = &refine;
    tbb::flow::make_edge(refine, release);
    if (options.final_rays) tbb::flow::make_edge(refine, final_bvh);
  }
  if (options.compress) tbb::flow::make_edge(*last, compress);
  start.try_put(tbb::flow::continue_msg());
  graph.wait_for_all();

  result.wall_seconds = state.Since();
  PRT_RETURN_IF_ERROR(state.failure());
  if (options.final_rays) result.rays = options.refine ? result.final_rays_.get() : result.surface_rays.get();
  result.timeline = std::move(state).timeline();
  result.seconds = std::move(state).seconds();
  return result;
}

}  // namespace prt
