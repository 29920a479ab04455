// prtbench scaling: 1 thread against 2 (and all) per stage of a refined bake.
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "bench/prtbench/common.h"

namespace prt::bench {
namespace {

int Scaling(const std::string& input, bool ground, int rays, size_t budget, bool json) {
  const Scene scene = LoadOrDie(input, ground);
  const std::string mesh = MeshName(input, ground);
  const int all = tbb::info::default_concurrency();
  std::vector<int> counts = {1, 2};
  if (all > 2) counts.push_back(all);
  std::vector<TimedBake> runs;
  for (int threads : counts) {
    tbb::task_arena arena(threads);
    arena.execute([&] { runs.push_back(BakeAndWrite(scene, rays, budget)); });
  }
  ordered_json j = {{"mesh", mesh}, {"rays_per_vertex", rays}, {"budget", budget}};
  std::string table = Format("thread scaling: %s, %d rays/vertex, refined to %zu triangles\n  %-22s",
                             mesh.c_str(), rays, budget, "stage");
  for (int t : counts) table += Format("%9d thr", t);
  table += Format("  speedup (1 -> %d)\n", counts[1]);
  const auto row = [&](const std::string& name, auto value) {
    table += Format("  %-22s", name.c_str());
    ordered_json r;
    for (size_t i = 0; i < runs.size(); ++i) {
      table += Format("%11.3fs", value(runs[i]));
      r[std::to_string(counts[i]) + "_threads_s"] = value(runs[i]);
    }
    const double speedup = value(runs[1]) > 0 ? value(runs[0]) / value(runs[1]) : 0.0;
    r["speedup_2"] = speedup;
    table += Format("  %6.2fx\n", speedup);
    j["stages"][name] = r;
  };
  for (const char* stage : kStages) row(stage, [&](const TimedBake& b) { return Get(b.seconds, stage); });
  row("total (wall)", [&](const TimedBake& b) { return b.wall; });
  Emit(json, j, table);
  return 0;
}

}  // namespace

Command AddScaling(CLI::App& app, Shared& shared) {
  CLI::App* cmd;
  const auto a = AddBakeCommand(app, shared, "scaling", "1 vs 2 (and all) threads, per stage",
                                {.budget = 30000}, kNoGround, cmd);
  return {cmd, [a] { return Scaling(a->mesh, !a->no_ground, a->rays, a->budget, a->json); }};
}

}  // namespace prt::bench
