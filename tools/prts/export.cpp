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
  const Status s = std::filesystem::path(output).extension() == ".glb"
                       ? prt::WriteBakedGlb(output, bake->scene, bake->transfer, colours, a.quantize)
                       : prt::WriteBakedPly(output, bake->scene, bake->transfer, prt::SrgbBytes(colours));
  if (!s.ok()) return prt::ReportError(prog, s);
  return 0;
}

}  // namespace prt::cli
