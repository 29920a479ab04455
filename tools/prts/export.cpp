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
#include "tools/view/render.h"

namespace prt::cli {

int Export(const std::string& path, const std::string& output, const std::string& env,
           const std::string& env_centre, unsigned threads) {
  if (Status s = CheckOutputsAreNotInputs({{"file", path}, {"--env", env}}, {{"-o", output}}); !s.ok())
    return ReportError("prts export", s);
  if (const auto e = std::filesystem::path(output).extension(); e != ".glb" && e != ".ply")
    return prt::ReportError("prts export",
                            prt::InvalidInput("-o " + output + ": expected a .glb or .ply name"));
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return prt::ReportError("prts export", file.status());
  prt::Result<prt::PrtsBake> bake = prt::AssembleBake(file.value(), threads);
  if (!bake.ok()) return prt::ReportError("prts export", bake.status());
  prt::Result<prt::LatLongCentre> centre = prt::ParseLatLongCentre(env_centre);
  if (!centre.ok()) return prt::ReportError("prts export", prt::WithFlag("--env-centre", centre.status()));
  prt::Result<prt::Environment> environment = prt::LoadEnvironment(env, centre.value());
  if (!environment.ok()) return prt::ReportError("prts export", prt::WithFlag("--env", environment.status()));
  const prt::ShLight light = prt::ProjectEnvironment(environment.value(), bake->transfer.lmax);
  const std::vector<uint8_t> colours = prt::VertexColours(prt::VertexRadiance(bake->transfer, light));
  const Status s = std::filesystem::path(output).extension() == ".glb"
                       ? prt::WriteBakedGlb(output, bake->scene, bake->transfer, colours)
                       : prt::WriteBakedPly(output, bake->scene, bake->transfer, colours);
  if (!s.ok()) return prt::ReportError("prts export", s);
  return 0;
}

}  // namespace prt::cli
