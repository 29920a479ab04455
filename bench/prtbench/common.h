// What prtbench's subcommands share: registering a subcommand, loading the scene, printing a table
// or JSON, and a bake timed as prtbake runs it. One file per subcommand beside this one.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/core/scene.h"
#include "tools/cli_common.h"

namespace prt::bench {

using nlohmann::ordered_json;

// The bunny from the source tree, or a built-in scene when the tree is not there.
std::string DefaultMesh();

using Command = Subcommand;
// What the subcommands share: --threads (0: all), applied by main before a run, and argv[0].
struct Shared {
  int threads = 0;
  std::string self;
};

// The flags most subcommands take; a subcommand sets its own defaults.
struct BakeArgs {
  std::string mesh = DefaultMesh();
  int rays = 1024;
  size_t budget = 0;
  int repeats = 3;
  bool no_ground = false;
  bool json = false;
};
// Which of the optional flags a subcommand takes besides --mesh, --rays, --budget, --threads, --json.
enum BakeFlags : unsigned { kNoExtras = 0, kRepeats = 1, kNoGround = 2 };
// Registers the subcommand `name` with those flags, starting from `defaults`; the values go to the
// returned arguments, which its run reads.
std::shared_ptr<BakeArgs> AddBakeCommand(CLI::App& app, Shared& shared, const char* name, const char* help,
                                         BakeArgs defaults, unsigned extras, CLI::App*& cmd);

Command AddThroughput(CLI::App& app, Shared& shared);
Command AddScaling(CLI::App& app, Shared& shared);
Command AddStages(CLI::App& app, Shared& shared);
Command AddGrowth(CLI::App& app, Shared& shared);
Command AddGrowthOne(CLI::App& app, Shared& shared);
Command AddConvergence(CLI::App& app, Shared& shared);
Command AddLoader(CLI::App& app, Shared& shared);
Command AddStream(CLI::App& app, Shared& shared);
Command AddFrontier(CLI::App& app, Shared& shared);
Command AddTarget(CLI::App& app, Shared& shared);

// The threads the bench runs on.
int ThreadCount();
// How a table names the scene.
std::string MeshName(const std::string& input, bool ground);
// The scene, with a ground plane under it when `ground`; exits 2 saying why when it cannot load.
Scene LoadOrDie(const std::string& input, bool ground);
// Prints `j` as JSON when `json`, else `table`.
void Emit(bool json, const ordered_json& j, const std::string& table);

// A scene of a sweep (frontier, target): what to load and how to look at it.
struct SceneSpec {
  std::string name, input;
  bool ground = false;
  size_t budget = 0;  // a sweep's budgets are multiples of it
  std::optional<Camera> camera;
};
// NAME=INPUT[,+ground][,budget=N][,camera=E,T,U,FOV] or one of bunny, room, box; exits 2 saying why
// when it cannot parse, as `command` (the subcommand's name).
SceneSpec ParseScene(const std::string& text, const char* command);

// User + sys seconds of the whole process so far.
double CpuSeconds();
// A file of the source tree's tests/data.
std::string DataFile(const char* name);

struct TimedBake {
  std::map<std::string, double> seconds;
  std::vector<StageSpan> timeline;
  double wall = 0;  // the graph, from the first node's start to the last node's end
  size_t rays = 0, vertices = 0, triangles = 0, bytes = 0;
};

// The bake as prtbake runs it: the task graph with the .prts file written by its compression node
// (into a temporary file); exits on failure.
BakeResult BakeIntoTemporary(const Scene& input, BakeOptions o);
// BakeIntoTemporary at the default options with `rays` and `budget`, its stage seconds kept.
TimedBake BakeAndWrite(const Scene& input, int rays, size_t budget);
// m[key], 0 when absent.
double Get(const std::map<std::string, double>& m, const char* key);

// Node durations and, inside refine and compress, their parts. Nodes can overlap, so these need not
// add up to the wall time; compress_encoding_cpu is summed over the workers that encode in parallel.
inline constexpr const char* kStages[] = {
    "bvh",   "connectivity", "transfer",         "refine_transfer",       "scoring",         "splitting",
    "queue", "compress",     "compress_prepare", "compress_encoding_cpu", "compress_writing"};

}  // namespace prt::bench
