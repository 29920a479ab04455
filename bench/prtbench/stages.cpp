// prtbench stages: the share of a refined bake's time per stage, and the task graph's time line.
#include "bench/prtbench/common.h"

namespace prt::bench {
namespace {

int Stages(const std::string& input, bool ground, int rays, size_t budget, bool json) {
  const Scene scene = LoadOrDie(input, ground);
  const std::string mesh = MeshName(input, ground);
  const TimedBake b = BakeAndWrite(scene, rays, budget);
  const double tracing = Get(b.seconds, "transfer") + Get(b.seconds, "refine_transfer");
  const double total = b.wall;
  ordered_json j = {{"mesh", mesh},     {"rays_per_vertex", rays},
                    {"budget", budget}, {"triangles", b.triangles},
                    {"rays", b.rays},   {"total_s", total}};
  std::string table = Format("stage breakdown: %s refined to %zu triangles, %d rays/vertex, %d threads\n",
                             mesh.c_str(), b.triangles, rays, ThreadCount());
  for (const char* stage : kStages) {
    const double s = Get(b.seconds, stage);
    j["share"][stage] = s / total;
    table += Format("  %-22s %8.3f s  %5.1f%%\n", stage, s, 100 * s / total);
  }
  j["not_ray_casting_share"] = 1 - tracing / total;
  table += Format("  everything but ray casting: %.1f%% of %.3f s (the graph's wall time)\n",
                  100 * (1 - tracing / total), total);
  // The graph's nodes on one time line: which ran concurrently.
  double busy = 0;
  table += "  task graph (seconds since the bake began):\n";
  for (const StageSpan& span : b.timeline) {
    busy += span.end - span.start;
    j["timeline"].push_back({{"node", span.stage}, {"start_s", span.start}, {"end_s", span.end}});
    table += Format("    %-14s %8.3f -> %8.3f\n", span.stage.c_str(), span.start, span.end);
  }
  j["node_seconds_over_wall"] = busy / total;
  table += Format("  node time / wall time: %.3f (above 1: nodes overlapped)\n", busy / total);
  Emit(json, j, table);
  return 0;
}

}  // namespace

Command AddStages(CLI::App& app, Shared& shared) {
  CLI::App* cmd;
  const auto a = AddBakeCommand(app, shared, "stages", "share of bake time per stage", {.budget = 30000},
                                kNoGround, cmd);
  return {cmd, [a] { return Stages(a->mesh, !a->no_ground, a->rays, a->budget, a->json); }};
}

}  // namespace prt::bench
