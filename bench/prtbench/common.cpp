#include "bench/prtbench/common.h"

#include <sys/resource.h>
#include <tbb/global_control.h>

#include <filesystem>
#include <memory>
#include <sstream>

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

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string DataFile(const char* name) {
  return (std::filesystem::path(PRT_SOURCE_DIR) / "tests" / "data" / name).string();
}

SceneSpec ParseScene(const std::string& text, const char* command) {
  if (text == "bunny")
    return {"bunny", DefaultMesh(), true, 10000, Camera{{10, 9, 17}, {0, 3.2f, 0}, {0, 1, 0}, 38}};
  if (text == "room") return {"room", "builtin:room", false, 4000, std::nullopt};
  if (text == "box") return {"box", "builtin:box-on-plane", false, 3000, std::nullopt};
  SceneSpec s;
  const size_t eq = text.find('=');
  if (eq == std::string::npos) {
    std::fprintf(stderr, "prtbench %s: --scene %s: expected bunny, room, box or NAME=INPUT[,...]\n", command,
                 text.c_str());
    std::exit(2);
  }
  s.name = text.substr(0, eq);
  std::stringstream rest(text.substr(eq + 1));
  std::getline(rest, s.input, ',');
  s.budget = 10000;
  for (std::string part; std::getline(rest, part, ',');) {
    if (part == "+ground") {
      s.ground = true;
    } else if (part.starts_with("budget=")) {
      s.budget = std::stoul(part.substr(7));
    } else if (part.starts_with("camera=")) {
      std::string camera = part.substr(7);
      for (std::string more; std::getline(rest, more, ',');) camera += "," + more;
      Result<std::optional<Camera>> parsed = ParseCamera(camera);
      if (!parsed.ok()) {
        std::fprintf(stderr, "prtbench %s: --scene %s: %s\n", command, text.c_str(),
                     parsed.status().message().c_str());
        std::exit(2);
      }
      s.camera = parsed.value();
    }
  }
  return s;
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
