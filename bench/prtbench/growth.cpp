// prtbench growth: time and peak memory for 10k, 100k and 1M output triangles, each size baked in a
// child process (growth-one) for its own peak memory.
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>

#include "bench/prtbench/common.h"
#include "pipeline/core/stopwatch.h"

extern char** environ;

namespace prt::bench {
namespace {

int GrowthOne(const std::string& input, int rays, size_t budget) {
  const Scene scene = LoadOrDie(input, true);
  Stopwatch clock;
  const TimedBake b = BakeAndWrite(scene, rays, budget);
  std::printf("%s\n", ordered_json{{"seconds", clock.Seconds()},
                                   {"triangles", b.triangles},
                                   {"vertices", b.vertices},
                                   {"bytes", b.bytes},
                                   {"rays", b.rays}}
                          .dump()
                          .c_str());
  return 0;
}

int Growth(const char* self, const std::string& input, int rays, bool json) {
  ordered_json j = {
      {"mesh", input + " + ground"}, {"rays_per_vertex", rays}, {"runs", ordered_json::array()}};
  std::string table = Format(
      "growth: %s + ground refined to N triangles, %d rays/vertex, one process per size\n"
      "  %10s %10s %9s %10s %14s %16s\n",
      input.c_str(), rays, "triangles", "vertices", "seconds", "peak MiB", "bytes/vertex",
      "s / (n log2 n) ns");
  for (size_t budget : {size_t(10000), size_t(100000), size_t(1000000)}) {
    int fds[2];
    if (pipe(fds) != 0) return 1;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    const std::string b = std::to_string(budget), r = std::to_string(rays);
    const char* argv[] = {self,      "growth-one", "--mesh",  input.c_str(), "--rays",
                          r.c_str(), "--budget",   b.c_str(), nullptr};
    pid_t pid;
    if (posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, const_cast<char**>(argv), environ) != 0)
      return 1;
    close(fds[1]);
    std::string out;
    char buf[4096];
    for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) out.append(buf, size_t(n));
    close(fds[0]);
    int status = 0;
    struct rusage usage {};
    wait4(pid, &status, 0, &usage);
    posix_spawn_file_actions_destroy(&actions);
    ordered_json run = ordered_json::parse(out, nullptr, false);
    if (run.is_discarded() || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return 1;
    const double peak = double(usage.ru_maxrss) * 1024;  // KiB
    const double n = run["triangles"].get<double>();
    run["peak_bytes"] = peak;
    run["peak_bytes_per_vertex"] = peak / run["vertices"].get<double>();
    run["seconds_per_n_log_n_ns"] = run["seconds"].get<double>() / (n * std::log2(n)) * 1e9;
    table += Format("  %10.0f %10.0f %9.2f %10.1f %14.0f %16.3f\n", n, run["vertices"].get<double>(),
                    run["seconds"].get<double>(), peak / 1048576, run["peak_bytes_per_vertex"].get<double>(),
                    run["seconds_per_n_log_n_ns"].get<double>());
    j["runs"].push_back(run);
  }
  Emit(json, j, table);
  return 0;
}

}  // namespace

Command AddGrowth(CLI::App& app, Shared& shared) {
  CLI::App* cmd;
  const auto a = AddBakeCommand(app, shared, "growth", "time and peak memory for 10k, 100k, 1M triangles",
                                {.rays = 64}, kNoExtras, cmd);
  return {cmd, [a, &shared] { return Growth(shared.self.c_str(), a->mesh, a->rays, a->json); }};
}

Command AddGrowthOne(CLI::App& app, Shared& shared) {
  CLI::App* cmd;
  const auto a = AddBakeCommand(app, shared, "growth-one", "one growth run (used by growth)",
                                {.rays = 64, .budget = 10000}, kNoExtras, cmd);
  cmd->group("");
  return {cmd, [a] { return GrowthOne(a->mesh, a->rays, a->budget); }};
}

}  // namespace prt::bench
