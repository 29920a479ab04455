// prts export: the whole bake as binary glTF or PLY, coloured under an environment.
#include <filesystem>
#include <string>

#include "io/gltf_export.h"
#include "io/image_io.h"
#include "io/ply_export.h"
#include "io/prts_scene.h"
#include "pipeline/light.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"
#include "tools/prts/view_setup.h"
#include "tools/view/render.h"

namespace prt::cli {

namespace {

struct ExportArgs {
  std::string path, output;
  std::string env = "file", env_centre = "+x", light_rotate = "0";
  double exposure = 1;
  bool quantize = false;  // .glb: KHR_mesh_quantization
};

int Export(const std::string& path, const std::string& output, const ExportArgs& a, unsigned threads) {
  const char* prog = "prts export";
  if (Status s = CheckOutputsAreNotInputs({{"file", path}, {"--env", a.env}}, {{"-o", output}}); !s.ok())
    return ReportError(prog, s);
  if (const auto e = std::filesystem::path(output).extension(); e != ".glb" && e != ".ply")
    return prt::ReportError(prog, prt::InvalidInput("-o " + output + ": expected a .glb or .ply name"));
  const Result<prt::YawPitch> turn = prt::ParseYawPitch("--light-rotate", a.light_rotate);
  if (!turn.ok()) return prt::ReportError(prog, turn.status());
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return prt::ReportError(prog, file.status());
  prt::Result<prt::PrtsBake> bake = prt::AssembleBake(file.value(), threads);
  if (!bake.ok()) return prt::ReportError(prog, bake.status());
  prt::Result<prt::ViewLight> light =
      FlagLight(a.env, a.env_centre, bake->info, bake->transfer.lmax, turn->yaw, turn->pitch);
  if (!light.ok()) return prt::ReportError(prog, light.status());
  const std::vector<float> colours =
      prt::ExposedColours(prt::VertexRadiance(bake->transfer, light->light), float(a.exposure));
  const std::string source = a.env != "file"    ? a.env
                             : bake->info.light ? bake->info.light->source
                                                : std::string("sky");
  const prt::GlbLight glb_light{source, light->light, float(a.exposure)};
  const prt::GlbLightmap lightmap{bake->info.lightmap.size, bake->lightmap};
  const Status s = std::filesystem::path(output).extension() == ".glb"
                       ? prt::WriteBakedGlb(output, bake->scene, bake->transfer, colours, a.quantize,
                                            &glb_light, bake->lightmap.empty() ? nullptr : &lightmap)
                       : prt::WriteBakedPly(output, bake->scene, bake->transfer, prt::SrgbBytes(colours),
                                            bake->matrices, bake->matrix_form, bake->specular);
  if (!s.ok()) return prt::ReportError(prog, s);
  return 0;
}

}  // namespace

Command AddExport(CLI::App& prts, Shared& shared) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* cmd = prts.add_subcommand("export",
                                      "write the whole bake as binary glTF (.glb; a texel bake's lightmap as "
                                      "textures) or PLY (as prtbake --export-ply)");
  cmd->add_option("file", a->path, ".prts file")->required();
  cmd->add_option("-o,--output", a->output, "the .glb or .ply file to write")->required();
  cmd->add_option(
         "--env", a->env,
         "lighting for the vertex colours: file (the light the bake was lit by) | sky | constant:V | "
         "FILE.exr")
      ->capture_default_str();
  cmd->add_option("--exposure", a->exposure, "colour = exposure x linear exit radiance, clamped to 1")
      ->check(prt::PositiveNumber())
      ->capture_default_str();
  cmd->add_flag("--quantize", a->quantize,
                ".glb: 16-bit positions and colours, 8-bit normals (KHR_mesh_quantization, required)");
  cmd->add_option("--light-rotate", a->light_rotate, "YAW[,PITCH] in degrees, as prts render")
      ->capture_default_str();
  cmd->add_option("--env-centre", a->env_centre, prt::kEnvCentreHelp)
      ->check(prt::OneOf({"+x", "-z"}))
      ->capture_default_str();
  cmd->add_option("--threads", shared.threads, "decoding threads (0: all cores)");
  return {cmd, [=, &shared] { return Export(a->path, a->output, *a, shared.threads); }};
}

}  // namespace prt::cli
