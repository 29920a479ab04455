// prtbench: end-to-end benchmarks, each printing ratios measured in the same run; one file per
// subcommand beside this one.
//
//   prtbench throughput [--json]   our transfer stage against raw Embree rtcOccluded1 on the same rays,
//                                  a bounce pass against rtcIntersect1 on them, the measurement on its own
//   prtbench scaling    [--json]   1 thread against 2 (and all) per stage
//   prtbench stages     [--json]   share of bake time per stage at 1024 rays per vertex
//   prtbench growth     [--json]   time and peak memory for 10k, 100k, 1M output triangles
//   prtbench loader     [--json]   .prts decode against Draco's decode of the same geometry
//   prtbench stream F   [--json]   a file fed to PrtsStreamReader in slices: first cluster, MB/s
//   prtbench convergence [--json]  error against the bake's converged answer per ray count, 1 thread
//   prtbench frontier   [--json]   the picture's error against CPU time over rays, budgets and vertex
//                                  values, with each scene's Pareto front [--figure F.png]
//   prtbench target     [--json]   bakes to a target error: reached (against a converged truth), and
//                                  their CPU time over the cheapest grid bake that reaches it
//
// Results and the machine they were measured on: docs/BENCHMARKS.md.
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "bench/prtbench/common.h"
#include "tools/cli_common.h"

int main(int argc, char** argv) {
  using namespace prt::bench;
  CLI::App app{"prtbench: end-to-end benchmarks of prtbake (results: docs/BENCHMARKS.md)"};
  app.require_subcommand(1);
  Shared shared;
  shared.self = argv[0];
  const std::vector<Command> commands = {
      AddThroughput(app, shared), AddScaling(app, shared),     AddStages(app, shared), AddGrowth(app, shared),
      AddGrowthOne(app, shared),  AddConvergence(app, shared), AddLoader(app, shared), AddStream(app, shared),
      AddFrontier(app, shared),   AddTarget(app, shared)};
  if (const std::optional<int> ended = prt::ParseOrExit(app, argc, argv)) return *ended;
  tbb::global_control limit(
      tbb::global_control::max_allowed_parallelism,
      shared.threads > 0 ? size_t(shared.threads) : size_t(tbb::info::default_concurrency()));
  const Command* chosen = prt::Chosen(commands);
  return chosen ? chosen->run() : 2;  // CLI11 requires one subcommand
}
