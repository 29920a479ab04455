// prts compare: A | B | reference side by side, each captioned with its error.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "pipeline/core/json_text.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"
#include "tools/prts/view_setup.h"

namespace prt::cli {

using nlohmann::ordered_json;
using prt::Result;
using prt::Status;

namespace {

// Why B is not a bake of A's surface (its bounding box or area differs by more than 1 %; refinement
// keeps both), or empty.
std::string SurfaceDifference(const prt::Scene& a, const prt::Scene& b) {
  const auto measure = [](const prt::Scene& s, double box[6], double& area) {
    for (int i = 0; i < 3; ++i) box[i] = INFINITY, box[3 + i] = -INFINITY;
    for (size_t i = 0; i < s.positions.size(); ++i)
      box[i % 3] = std::min(box[i % 3], double(s.positions[i])),
              box[3 + i % 3] = std::max(box[3 + i % 3], double(s.positions[i]));
    area = 0;
    for (size_t t = 0; t < s.triangle_count(); ++t) area += prt::TriangleArea(s, t);
  };
  double ba[6], bb[6], area_a = 0, area_b = 0;
  measure(a, ba, area_a);
  measure(b, bb, area_b);
  const double diagonal = std::hypot(ba[3] - ba[0], ba[4] - ba[1], ba[5] - ba[2]);
  for (int i = 0; i < 6; ++i)
    if (std::abs(ba[i] - bb[i]) > 0.01 * diagonal) return "their bounding boxes differ";
  if (std::abs(area_a - area_b) > 0.01 * area_a)
    return "their surface areas differ (" + std::to_string(area_a) + " and " + std::to_string(area_b) + ")";
  return "";
}

int Compare(const std::string& path_a, const std::string& path_b, const std::string& output,
            const ViewArgs& a, bool json, bool quiet, unsigned threads) {
  if (Status s = CheckOutputsAreNotInputs({{"a", path_a}, {"b", path_b}, {"--env", a.env}}, {{"-o", output}});
      !s.ok())
    return ReportError("prts compare", s);
  const char* prog = "prts compare";
  Result<LoadedBake> bake_a = LoadBake(path_a, threads);
  if (!bake_a.ok()) return prt::ReportError(prog, bake_a.status());
  Result<LoadedBake> bake_b = LoadBake(path_b, threads);
  if (!bake_b.ok()) return prt::ReportError(prog, bake_b.status());
  // Its panels and reference are the diffuse ones; a glossy file's truth is prts render's.
  for (const auto& [path, loaded] : {std::pair{&path_a, &bake_a.value()}, std::pair{&path_b, &bake_b.value()}})
    if (!loaded->bake.info.glossy.empty())
      return prt::ReportError(prog, prt::Unsupported(*path + ": a glossy file (format 1.4, GLOS); compare shows "
                                                     "diffuse files, prts render --view error shows a glossy "
                                                     "one against its truth"));
  // One camera, light and reference for all three panels: A's geometry, direction set and offset.
  std::vector<std::string> warnings;
  if (const std::string why = SurfaceDifference(bake_a->bake.scene, bake_b->bake.scene); !why.empty())
    warnings.push_back("A and B are not bakes of the same surface: " + why +
                       "; B's error is against A's reference");
  if (bake_a->bake.info.bounces != bake_b->bake.info.bounces)
    warnings.push_back("A has " + std::to_string(bake_a->bake.info.bounces) + " bounces and B " +
                       std::to_string(bake_b->bake.info.bounces) + "; the reference includes A's");
  for (const std::string& w : warnings) std::fprintf(stderr, "prts compare: warning: %s\n", w.c_str());
  Result<View> view = MakeView(a, bake_a->bake.scene, bake_a->bake.info,
                               std::max(bake_a->bake.transfer.lmax, bake_b->bake.transfer.lmax));
  if (!view.ok()) return prt::ReportError(prog, view.status());
  view->render.samples_per_axis = a.samples > 0 ? a.samples : 1;
  const prt::ProgressFn progress = prt::MakeProgressBar(!quiet);
  const prt::Image reference = prt::RenderReference(bake_a->bake.scene, bake_a->bake.info, *bake_a->rays,
                                                    view->light, view->render, progress);
  prt::FinishProgress();
  const float exposure =
      view->exposure ? *view->exposure
                     : prt::SurfaceExposure(bake_a->bake.scene,
                                            prt::VertexRadiance(bake_a->bake.transfer, view->light.light));
  std::vector<prt::Canvas> panels, heatmaps;
  ordered_json report;
  for (const auto& [name, loaded, path] :
       {std::tuple{"A", &bake_a.value(), path_a}, std::tuple{"B", &bake_b.value(), path_b}}) {
    const prt::Image shown = prt::RenderInterpolated(loaded->bake.scene, loaded->bake.transfer, *loaded->rays,
                                                     view->light, view->render);
    const prt::ErrorSummary error = prt::CompareToReference(shown, reference);
    std::string label = std::string(name) + ": " + EstimatorName(loaded->bake.info.meta.estimator);
    for (char& c : label) c = char(std::toupper(static_cast<unsigned char>(c)));
    panels.push_back(
        prt::WithCaption(Tonemapped(shown, exposure),
                         {label + ", " + std::to_string(loaded->bake.scene.triangle_count()) + " TRIANGLES",
                          "RMSE " + prt::Percent(error.rmse) + "  MAX " + prt::Percent(error.max)}));
    if (a.heatmaps)
      heatmaps.push_back(prt::WithCaption(prt::ErrorHeatmap(error, reference, a.error_scale),
                                          {std::string(name) + ": ERROR", "OF THE REFERENCE PEAK"}));
    report[name == std::string("A") ? "a" : "b"] = {{"file", path},
                                                    {"triangles", loaded->bake.scene.triangle_count()},
                                                    {"vertices", loaded->bake.scene.vertex_count()},
                                                    {"error", ErrorJson(error)}};
  }
  panels.push_back(
      prt::WithCaption(Tonemapped(reference, exposure),
                       {"REFERENCE", std::to_string(bake_a->bake.info.meta.rays) + " RAYS PER PIXEL"}));
  report["reference"] = {{"rays_per_pixel", bake_a->bake.info.meta.rays}, {"exposure", exposure}};
  report["warnings"] = warnings;
  const prt::Canvas figure = heatmaps.empty()
                                 ? prt::SideBySide(panels)
                                 : prt::Stacked({prt::SideBySide(panels), prt::SideBySide(heatmaps)});
  if (Status s = WriteCanvas(output, figure); !s.ok()) return prt::ReportError(prog, s);
  if (json)
    std::printf("%s\n", prt::DumpJson(report, 2).c_str());
  else
    std::printf("A %s: RMSE %s; B %s: RMSE %s (against the reference, of its peak)\n", path_a.c_str(),
                prt::Percent(report["a"]["error"]["rmse"].get<double>()).c_str(), path_b.c_str(),
                prt::Percent(report["b"]["error"]["rmse"].get<double>()).c_str());
  return 0;
}

}  // namespace

Command AddCompare(CLI::App& prts, Shared& shared) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = prts.add_subcommand("compare", "A | B | reference side by side, with each one's error");
  cmd->add_option("a", a->path, "first .prts file (its geometry and direction set make the reference)")
      ->required();
  cmd->add_option("b", a->path_b, "second .prts file")->required();
  AddViewOptions(*cmd, *a, shared);
  cmd->add_flag("--heatmaps", a->heatmaps, "add a row with A's and B's error heat maps");
  return {cmd, [=, &shared] {
            return Compare(a->path, a->path_b, a->output, *a, a->json, a->quiet, shared.threads);
          }};
}

}  // namespace prt::cli
