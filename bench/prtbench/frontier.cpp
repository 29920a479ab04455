// prtbench frontier: what a bake's error costs. For each scene and map, a sweep of rays per vertex,
// budgets and vertex values; each bake's CPU seconds (user + sys of the whole process while it
// runs, on the threads --threads gives) against the RMSE of the picture a runtime shows and against
// --measure's points. Prints every bake and each scene's Pareto front, and draws error against time
// (log-log, one curve per family of rays and vertex values) when asked.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "bench/prtbench/common.h"
#include "io/image_io.h"
#include "pipeline/core/stopwatch.h"
#include "pipeline/describe.h"
#include "pipeline/measure.h"
#include "tools/view/figure.h"
#include "tools/view/views.h"

namespace prt::bench {
namespace {

struct Point {
  std::string family;  // "point 256", "least-squares 1024"
  size_t budget = 0, triangles = 0;
  double cpu = 0, wall = 0, rmse = 0, measured = 0;
};

struct Args {
  std::vector<std::string> scenes, envs;
  std::vector<int> rays = {256, 1024};
  std::vector<double> budgets = {0.5, 1, 2};
  std::string size = "320x240";
  int reference_rays = 2048;
  size_t measure = 20000;
  std::string figure;
  bool json = false;
};

// The points that no point at most as costly (in CPU time) beats in error.
std::vector<Point> ParetoFront(const std::vector<Point>& points) {
  std::vector<Point> front;
  for (const Point& p : points)
    if (std::none_of(points.begin(), points.end(),
                     [&](const Point& q) { return q.cpu <= p.cpu && q.rmse < p.rmse; }))
      front.push_back(p);
  return front;
}

// Error against CPU seconds, both axes logarithmic, one polyline per family; the front's points
// ringed.
Canvas Plot(const std::string& title, const std::vector<Point>& points) {
  const int w = 420, h = 300, left = 56, right = 12, top = 22, bottom = 36;
  Canvas c(w, h, 255);
  double x0 = INFINITY, x1 = 0, y0 = INFINITY, y1 = 0;
  for (const Point& p : points) {
    x0 = std::min(x0, p.cpu), x1 = std::max(x1, p.cpu);
    y0 = std::min(y0, p.rmse), y1 = std::max(y1, p.rmse);
  }
  x0 = std::log10(x0) - 0.05, x1 = std::log10(x1) + 0.05, y0 = std::log10(y0) - 0.05,
  y1 = std::log10(y1) + 0.05;
  const auto px = [&](double cpu) {
    return left + int((std::log10(cpu) - x0) / (x1 - x0) * (w - left - right));
  };
  const auto py = [&](double e) {
    return h - bottom - int((std::log10(e) - y0) / (y1 - y0) * (h - top - bottom));
  };
  const auto dot = [&](int x, int y, std::array<uint8_t, 3> colour, int r) {
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (x + dx >= 0 && x + dx < w && y + dy >= 0 && y + dy < h && dx * dx + dy * dy <= r * r)
          std::copy(colour.begin(), colour.end(), c.at(x + dx, y + dy));
  };
  const auto line = [&](int xa, int ya, int xb, int yb, std::array<uint8_t, 3> colour) {
    const int steps = std::max({std::abs(xb - xa), std::abs(yb - ya), 1});
    for (int i = 0; i <= steps; ++i) dot(xa + (xb - xa) * i / steps, ya + (yb - ya) * i / steps, colour, 0);
  };
  const std::array<uint8_t, 3> ink = {40, 40, 40}, grid = {225, 225, 225};
  // Gridlines and labels at 1, 2 and 5 times each power of ten.
  for (int decade = int(std::floor(x0)); decade <= int(std::ceil(x1)); ++decade)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * std::pow(10.0, decade);
      if (std::log10(v) < x0 || std::log10(v) > x1) continue;
      line(px(v), top, px(v), h - bottom, grid);
      DrawText(c, px(v) - 6, h - bottom + 5, Format("%g", v), 1, ink);
    }
  for (int decade = int(std::floor(y0)); decade <= int(std::ceil(y1)); ++decade)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * std::pow(10.0, decade);
      if (std::log10(v) < y0 || std::log10(v) > y1) continue;
      line(left, py(v), w - right, py(v), grid);
      DrawText(c, 4, py(v) - 2, Format("%g", 100 * v), 1, ink);
    }
  line(left, h - bottom, w - right, h - bottom, ink);
  line(left, top, left, h - bottom, ink);
  DrawText(c, left + 40, 4, title, 2, ink);
  DrawText(c, w / 2 - 40, h - 14, "CPU SECONDS", 1, ink);
  DrawText(c, 4, top - 8, "RMSE IN PERCENT", 1, ink);
  std::vector<std::string> families;
  for (const Point& p : points)
    if (std::find(families.begin(), families.end(), p.family) == families.end()) families.push_back(p.family);
  for (size_t f = 0; f < families.size(); ++f) {
    const std::array<uint8_t, 3> colour =
        ColourMap(0.15f + 0.7f * float(f) / float(std::max<size_t>(1, families.size() - 1)));
    std::vector<Point> mine;
    for (const Point& p : points)
      if (p.family == families[f]) mine.push_back(p);
    std::sort(mine.begin(), mine.end(), [](const Point& a, const Point& b) { return a.budget < b.budget; });
    for (size_t i = 0; i < mine.size(); ++i) {
      dot(px(mine[i].cpu), py(mine[i].rmse), colour, 3);
      if (i > 0) line(px(mine[i - 1].cpu), py(mine[i - 1].rmse), px(mine[i].cpu), py(mine[i].rmse), colour);
    }
    dot(w - right - 130, top + 8 + 10 * int(f), colour, 3);
    DrawText(c, w - right - 122, top + 6 + 10 * int(f), families[f], 1, ink);
  }
  for (const Point& p : ParetoFront(points)) {
    const int x = px(p.cpu), y = py(p.rmse);
    for (int a = 0; a < 24; ++a)
      dot(x + int(std::lround(5 * std::cos(a * M_PI / 12))),
          y + int(std::lround(5 * std::sin(a * M_PI / 12))), ink, 0);
  }
  return c;
}

int Frontier(const Args& a) {
  int width = 0, height = 0;
  if (std::sscanf(a.size.c_str(), "%dx%d", &width, &height) != 2 || width < 8 || height < 8) {
    std::fprintf(stderr, "prtbench frontier: --size %s: expected WxH\n", a.size.c_str());
    return 2;
  }
  ordered_json j = {{"threads", ThreadCount()},
                    {"size", a.size},
                    {"reference_rays", a.reference_rays},
                    {"measure_samples", a.measure},
                    {"scenes", ordered_json::array()}};
  std::string table = Format(
      "frontier on %d threads: CPU s (user + sys) against the picture's RMSE (%s, against a "
      "%d-ray per-pixel reference) and --measure's radiance RMS (%zu points)\n",
      ThreadCount(), a.size.c_str(), a.reference_rays, a.measure);
  std::vector<Canvas> panels;
  for (const std::string& scene_text : a.scenes) {
    const SceneSpec spec = ParseScene(scene_text, "frontier");
    const Scene input = LoadOrDie(spec.input, spec.ground);
    for (const std::string& env_spec : a.envs) {
      Result<Environment> env = LoadEnvironment(env_spec);
      if (!env.ok()) {
        std::fprintf(stderr, "prtbench frontier: %s\n", env.status().message().c_str());
        return 2;
      }
      const std::string env_name = std::filesystem::path(env_spec).stem().string();
      const ViewLight light = MakeViewLight(env.value(), 3, 0, 0);
      RenderOptions view;
      view.width = width, view.height = height, view.samples_per_axis = 1;
      view.camera = spec.camera    ? spec.camera
                    : input.camera ? input.camera
                                   : AutoCamera(input, 40, float(width) / float(height));
      std::unique_ptr<RayScene> input_rays = RayScene::Build(input.positions, input.triangles).value();
      Image reference;
      std::vector<Point> points;
      for (const int rays : a.rays)
        for (const double factor : a.budgets)
          for (const VertexValues values : {VertexValues::kPoint, VertexValues::kLeastSquares}) {
            BakeOptions o = DefaultBakeOptions(rays, size_t(std::llround(factor * double(spec.budget))));
            o.vertex_values = values;
            o.environment = env.value();
            std::fprintf(stderr, "frontier: %s, %s, %d rays, budget %zu, %s\n", spec.name.c_str(),
                         env_name.c_str(), rays, o.refine->budget, VertexValuesName(values));
            const double cpu_before = CpuSeconds();
            const Stopwatch clock;
            const BakeResult bake = BakeIntoTemporary(input, o);
            Point p{Format("%s %d", VertexValuesName(values), rays), o.refine->budget,
                    bake.scene.triangle_count(), CpuSeconds() - cpu_before, clock.Seconds()};
            if (reference.rgb.empty()) {
              // The truth on the input surface, traced with this scene's direction set and offset.
              PrtsInfo info;
              info.meta = DescribeMetadata(o, bake);
              info.meta.rays = uint32_t(a.reference_rays);
              info.meta.lmax = uint32_t(bake.transfer.lmax);
              info.meta.channels = uint32_t(bake.transfer.channels);
              std::fprintf(stderr, "frontier: the reference (%d rays per pixel)...\n", a.reference_rays);
              reference = RenderReference(input, info, *input_rays, light, view);
            }
            std::unique_ptr<RayScene> baked_rays =
                RayScene::Build(bake.scene.positions, bake.scene.triangles).value();
            p.rmse = CompareToReference(
                         RenderInterpolated(bake.scene, bake.transfer, *baked_rays, light, view), reference)
                         .rmse;
            p.measured =
                MeasureError(bake.context, bake.scene, bake.transfer, bake.light, a.measure).radiance_rms;
            points.push_back(p);
          }
      ordered_json rows = ordered_json::array(), front = ordered_json::array();
      table += Format("\n%s under %s\n  %-20s %8s %9s %8s %8s %9s %s\n", spec.name.c_str(), env_name.c_str(),
                      "family", "budget", "triangles", "cpu s", "wall s", "rmse", "measured");
      const std::vector<Point> best = ParetoFront(points);
      for (const Point& p : points) {
        const bool on_front = std::any_of(best.begin(), best.end(), [&](const Point& b) {
          return b.family == p.family && b.budget == p.budget;
        });
        table +=
            Format("  %-20s %8zu %9zu %8.2f %8.2f %8.3f%% %8.3f%%%s\n", p.family.c_str(), p.budget,
                   p.triangles, p.cpu, p.wall, 100 * p.rmse, 100 * p.measured, on_front ? "  front" : "");
        rows.push_back({{"family", p.family},
                        {"budget", p.budget},
                        {"triangles", p.triangles},
                        {"cpu_s", p.cpu},
                        {"wall_s", p.wall},
                        {"rmse", p.rmse},
                        {"measured_radiance_rms", p.measured},
                        {"front", on_front}});
      }
      j["scenes"].push_back({{"scene", spec.name}, {"env", env_name}, {"bakes", rows}});
      panels.push_back(Plot(spec.name + " " + env_name, points));
    }
  }
  if (!a.figure.empty()) {
    std::vector<Canvas> rows;
    for (size_t i = 0; i < panels.size(); i += 2)
      rows.push_back(SideBySide(std::vector<Canvas>(panels.begin() + long(i),
                                                    panels.begin() + long(std::min(i + 2, panels.size())))));
    const Canvas figure = Stacked(rows);
    if (Status s = WritePng(a.figure, figure.width, figure.height, figure.rgb); !s.ok()) {
      std::fprintf(stderr, "prtbench frontier: %s\n", s.message().c_str());
      return s.exit_code();
    }
  }
  Emit(a.json, j, table);
  return 0;
}

}  // namespace

Command AddFrontier(CLI::App& app, Shared& shared) {
  auto a = std::make_shared<Args>();
  a->scenes = {"bunny", "room", "box"};
  a->envs = {DataFile("studio.exr"), DataFile("forest.exr")};
  if (!std::filesystem::exists(a->envs[0])) a->envs = {"sky"};
  CLI::App* cmd =
      app.add_subcommand("frontier", "error against CPU time over rays, budgets and vertex values");
  cmd->add_option(
         "--scene", a->scenes,
         "bunny | room | box | NAME=INPUT[,+ground][,budget=N][,camera=EYE,TARGET,UP,FOV] (repeatable)")
      ->capture_default_str();
  cmd->add_option("--env", a->envs, "environments (repeatable)")->capture_default_str();
  cmd->add_option("--rays", a->rays, "rays per vertex to sweep (a list: 256,1024)")
      ->delimiter(',')
      ->check(CLI::Range(kMinRays, kMaxRays))
      ->capture_default_str();
  cmd->add_option("--budgets", a->budgets, "budgets to sweep, as multiples of each scene's (a list: 0.5,1,2)")
      ->delimiter(',')
      ->check(CLI::Validator(
          [](std::string& text) {
            const double v = std::atof(text.c_str());
            return v > 0 && std::isfinite(v) ? std::string() : "a budget multiple must be a positive number";
          },
          "POSITIVE"))
      ->capture_default_str();
  cmd->add_option("--size", a->size, "the pictures compared, WxH")->capture_default_str();
  cmd->add_option("--reference-rays", a->reference_rays, "rays per pixel of the reference")
      ->check(CLI::Range(kMinRays, kMaxRays))
      ->capture_default_str();
  cmd->add_option("--measure", a->measure, "--measure's points per bake")->capture_default_str();
  cmd->add_option("--figure", a->figure, "write the error-time curves as a PNG");
  cmd->add_option("--threads", shared.threads, "threads (0: all)");
  cmd->add_flag("--json", a->json, "print one JSON object");
  return {cmd, [a] { return Frontier(*a); }};
}

}  // namespace prt::bench
