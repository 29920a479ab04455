#include "bench/prtbench/common.h"

#include <tbb/global_control.h>

#include <filesystem>
#include <memory>

namespace prt::bench {

std::shared_ptr<BakeArgs> AddBakeCommand(CLI::App& app, Shared& shared, const char* name, const char* help,
                                         BakeArgs defaults, unsigned extras, CLI::App*& cmd) {
  auto args = std::make_shared<BakeArgs>(std::move(defaults));
  cmd = app.add_subcommand(name, help);
  cmd->add_option("--mesh", args->mesh, "input mesh")->capture_default_str();
  cmd->add_option("--rays", args->rays, "rays per vertex")->capture_default_str();
  cmd->add_option("--budget", args->budget, "refine to this many triangles (0: no refinement)")
      ->capture_default_str();
  cmd->add_option("--threads", shared.threads, "threads (0: all)");
  cmd->add_flag("--json", args->json, "print one JSON object");
  if (extras & kRepeats) cmd->add_option("--repeats", args->repeats, "best of N")->capture_default_str();
  if (extras & kNoGround)
    cmd->add_flag("--no-ground", args->no_ground,
                  "bake the mesh as it is (default: with a ground plane under it)");
  return args;
}

int ThreadCount() {
  return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

std::string DefaultMesh() {
  const std::filesystem::path bunny = std::filesystem::path(PRT_SOURCE_DIR) / "tests" / "data" / "bunny.obj";
  return std::filesystem::exists(bunny) ? bunny.string() : "builtin:sphere-on-plane";
}

std::string MeshName(const std::string& input, bool ground) { return ground ? input + " + ground" : input; }

Scene LoadOrDie(const std::string& input, bool ground) {
  Result<Scene> scene = LoadScene(input);
  if (!scene.ok()) {
    std::fprintf(stderr, "prtbench: %s\n", scene.status().message().c_str());
    std::exit(2);
  }
  if (ground) AddGroundPlane(scene.value());
  return std::move(scene).value();
}

void Emit(bool json, const ordered_json& j, const std::string& table) {
  if (json)
    std::printf("%s\n", j.dump(2).c_str());
  else
    std::printf("%s", table.c_str());
}

BakeResult BakeIntoTemporary(const Scene& input, BakeOptions o) {
  o.final_rays = false;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::tmpfile(), &std::fclose);
  o.output = file.get();
  Result<BakeResult> bake = RunBake(input, o);
  if (!bake.ok()) {
    std::fprintf(stderr, "prtbench: %s\n", bake.status().message().c_str());
    std::exit(2);
  }
  return std::move(bake).value();
}

TimedBake BakeAndWrite(const Scene& input, int rays, size_t budget) {
  const BakeResult bake = BakeIntoTemporary(input, DefaultBakeOptions(rays, budget));
  TimedBake out;
  out.seconds = bake.seconds;
  out.timeline = bake.timeline;
  out.wall = bake.wall_seconds;
  out.rays = bake.rays_cast;
  out.vertices = bake.scene.vertex_count();
  out.triangles = bake.scene.triangle_count();
  const CompressStats& compressed = bake.written;
  out.bytes = compressed.file_bytes;
  out.seconds["compress_prepare"] = compressed.seconds_prepare;
  out.seconds["compress_encoding_cpu"] = compressed.seconds_encoding;
  out.seconds["compress_writing"] = compressed.seconds_writing;
  return out;
}

double Get(const std::map<std::string, double>& m, const char* key) {
  const auto it = m.find(key);
  return it == m.end() ? 0.0 : it->second;
}

}  // namespace prt::bench
