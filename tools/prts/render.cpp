// prts render: a picture of a bake: the radiance a runtime shows, the per-pixel reference, the
// error against it, or the vertex density.
#include <cstdio>

#include "io/image_io.h"
#include "pipeline/core/json_text.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"
#include "tools/prts/view_setup.h"
#include "tools/view/glossy.h"

namespace prt::cli {

using nlohmann::ordered_json;
using prt::Result;
using prt::Status;

namespace {

// What a runtime shows of the bake, and the truth: for a diffuse file the transfer interpolated and
// traced per pixel; for a glossy one the view-dependent exit radiance with the transferred radiance
// interpolated, and the lobe integrated per pixel with `lobe_samples` occlusion-tested directions.
struct Pictures {
  const PrtsBake& bake;
  const RayScene& rays;
  const View& view;
  int lobe_samples;
  bool glossy() const { return !bake.info.glossy.empty(); }
  Image Shown() const {
    if (!bake.lightmap.empty()) {
      // A texel bake shows its lightmap, filtered bilinearly as a runtime samples it.
      const Lightmap map{.size = bake.info.lightmap.size,
                         .lmax = bake.transfer.lmax,
                         .channels = bake.transfer.channels,
                         .coeffs = bake.lightmap,
                         .state = {}};
      return RenderInterpolated(bake.scene, bake.transfer, rays, view.light, view.render, &map);
    }
    if (!glossy()) return RenderInterpolated(bake.scene, bake.transfer, rays, view.light, view.render);
    return RenderGlossyInterpolated(bake.scene, bake.transfer, bake.matrices, bake.matrix_form, rays,
                                    view.light, FileGlossySurface(bake.info.glossy, bake.specular),
                                    view.render);
  }
  Image Reference(const ProgressFn& progress) const {
    if (!glossy()) return RenderReference(bake.scene, bake.info, rays, view.light, view.render, progress);
    const std::unique_ptr<FileTracing> tracing = TracingOf(bake.scene, bake.info, rays);
    // With bounces, blocked directions bring the blockers' diffuse light (pipeline/transfer/matrix.h).
    ReferenceBounces bounces;
    if (bake.info.bounces > 0)
      bounces = TraceReferenceBounces(*tracing, int(bake.info.bounces), true, progress);
    const BouncedTruth bounced{{&tracing->traced, tracing->rays, &bounces.through},
                               {&tracing->traced, tracing->rays, &bounces.total}};
    return RenderGlossyTruth(bake.scene, tracing->ctx, rays, view.light,
                             FileGlossySurface(bake.info.glossy, bake.specular), lobe_samples, view.render,
                             progress, bake.info.bounces > 0 ? &bounced : nullptr);
  }
};

int Render(const std::string& path, const std::string& output, const ViewArgs& a, int lobe_samples, bool json,
           bool quiet, unsigned threads) {
  if (Status s = CheckOutputsAreNotInputs({{"file", path}, {"--env", a.env}}, {{"-o", output}}); !s.ok())
    return ReportError("prts render", s);
  const char* prog = "prts render";
  if (a.view != "radiance" && a.view != "error" && a.view != "density")
    return prt::ReportError(prog,
                            prt::InvalidInput("--view " + a.view + ": expected radiance, error or density"));
  Result<LoadedBake> loaded = LoadBake(path, threads);
  if (!loaded.ok()) return prt::ReportError(prog, loaded.status());
  const prt::PrtsBake& bake = loaded->bake;
  Result<View> view = MakeView(a, bake.scene, bake.info, bake.transfer.lmax);
  if (!view.ok()) return prt::ReportError(prog, view.status());
  const bool traces = a.reference || a.view == "error";
  view->render.samples_per_axis = a.samples > 0 ? a.samples : (traces ? 1 : 2);
  const prt::ProgressFn progress = prt::MakeProgressBar(!quiet);
  const prt::RayScene& rays = *loaded->rays;
  Status written;
  ordered_json report = {{"file", path}, {"output", output}, {"view", a.view}};
  if (a.view == "density") {
    const std::vector<float> density = prt::VertexDensity(bake.scene);
    const prt::Image image = prt::RenderSurface(
        bake.scene, rays, prt::InterpolatingShader(bake.scene, density), nullptr, view->render);
    std::vector<float> grey(image.hit.size());
    for (size_t i = 0; i < grey.size(); ++i) grey[i] = image.rgb[3 * i];
    written = IsExr(output) ? WriteScalarExr(output, image.width, image.height, grey)
                            : WriteCanvas(output, prt::DensityMap(image));
  } else if (a.view == "error") {
    const Pictures pictures{bake, rays, view.value(), lobe_samples};
    const prt::Image shown = pictures.Shown();
    const prt::Image reference = pictures.Reference(progress);
    prt::FinishProgress();
    const prt::ErrorSummary error = prt::CompareToReference(shown, reference);
    report["error"] = ErrorJson(error);
    report["error_scale"] = a.error_scale;
    written = IsExr(output) ? WriteScalarExr(output, reference.width, reference.height, error.per_pixel)
                            : WriteCanvas(output, prt::ErrorHeatmap(error, reference, a.error_scale));
    if (!json)
      std::printf(
          "%s: error against the reference over %zu pixels: RMSE %s, max %s (of the reference's peak)\n",
          path.c_str(), error.pixels, prt::Percent(error.rmse).c_str(), prt::Percent(error.max).c_str());
  } else {
    const Pictures pictures{bake, rays, view.value(), lobe_samples};
    const prt::Image image = a.reference ? pictures.Reference(progress) : pictures.Shown();
    prt::FinishProgress();
    const float exposure =
        view->exposure
            ? *view->exposure
            : prt::SurfaceExposure(bake.scene, prt::VertexRadiance(bake.transfer, view->light.light));
    report["exposure"] = exposure;
    written = IsExr(output) ? prt::WriteExr(output, image.width, image.height, image.rgb)
                            : WriteCanvas(output, Tonemapped(image, exposure));
  }
  if (!written.ok()) return prt::ReportError(prog, written);
  if (json) std::printf("%s\n", prt::DumpJson(report, 2).c_str());
  return 0;
}

}  // namespace

Command AddRender(CLI::App& prts, Shared& shared) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd =
      prts.add_subcommand("render", "render a bake: radiance, ground-truth reference, error or density");
  cmd->add_option("file", a->path, ".prts file")->required();
  AddViewOptions(*cmd, *a, shared);
  cmd->add_option("--view", a->view, "radiance | error (against the reference) | density (vertices per area)")
      ->check(prt::OneOf({"radiance", "error", "density"}))
      ->capture_default_str();
  cmd->add_flag("--wireframe", a->wireframe, "draw the mesh's edges");
  cmd->add_flag(
      "--reference", a->reference,
      "ray trace the exact transfer per pixel (the bake's directions; a glossy file's specular lobe "
      "integrated with its own rays)");
  auto lobe_samples = std::make_shared<int>(512);
  cmd->add_option("--lobe-samples", *lobe_samples,
                  "a glossy file's reference: directions per pixel drawn from the BRDF's lobe")
      ->check(CLI::Range(8, 65536))
      ->capture_default_str();
  return {cmd, [=, &shared] {
            return Render(a->path, a->output, *a, *lobe_samples, a->json, a->quiet, shared.threads);
          }};
}

}  // namespace prt::cli
