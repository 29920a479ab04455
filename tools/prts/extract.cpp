// prts extract: one cluster's raw Draco payload, which Draco's own tools read, or a texel bake's
// whole lightmap as raw floats, which any engine's importer reads.
#include <string>

#include "io/atomic_file.h"
#include "prts/reader.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"

namespace prt::cli {

namespace {

Status ExtractCluster(const prt::PrtsFile& file, uint32_t cluster, const std::string& output) {
  const prt::PrtsInfo& info = file.info();
  if (cluster >= info.clusters.size())
    return prt::InvalidInput("--cluster " + std::to_string(cluster) + ": the file has " +
                             std::to_string(info.clusters.size()) + " clusters");
  const size_t chunk = info.cluster_chunk[cluster];
  PRT_RETURN_IF_ERROR(file.CheckChunk(chunk));
  const auto payload = file.Payload(chunk);
  return prt::WriteFileAtomically(output, std::string(payload.begin(), payload.end()));
}

// The lightmap, size^2 texels row by row (row 0 at the map's top), each META's channels x (lmax+1)^2
// little-endian float32 values, channel-major: FORMAT.md's LMAP texels decoded, absent tiles 0.
Status ExtractLightmap(const prt::PrtsFile& file, const std::string& output) {
  if (file.info().lightmap.empty())
    return prt::InvalidInput("--lightmap: the file has no lightmap (bake it with --texels)");
  PRT_ASSIGN_OR_RETURN(const std::vector<float> map, file.DecodeLightmap());
  return prt::WriteFileAtomically(output,
                                  std::string(reinterpret_cast<const char*>(map.data()), 4 * map.size()));
}

}  // namespace

Command AddExtract(CLI::App& prts, Shared&) {
  struct Args {
    std::string path, output;
    std::optional<uint32_t> cluster;
    bool lightmap = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = prts.add_subcommand(
      "extract",
      "write one cluster's raw Draco mesh (.drc), or a texel bake's lightmap as raw float32 texels");
  cmd->add_option("file", a->path, ".prts file")->required();
  CLI::Option* cluster = cmd->add_option("--cluster", a->cluster, "cluster index");
  CLI::Option* lightmap = cmd->add_flag("--lightmap", a->lightmap,
                                        "the lightmap instead: size x size texels, rows from the top, each "
                                        "channels x (lmax+1)^2 little-endian float32 "
                                        "(prts info gives size, lmax and channels)");
  cluster->excludes(lightmap);
  cmd->add_option("-o,--output", a->output, "the file to write")->required();
  return {cmd, [=] {
            if (Status s = CheckOutputsAreNotInputs({{"file", a->path}}, {{"-o", a->output}}); !s.ok())
              return ReportError("prts extract", s);
            if (!a->cluster && !a->lightmap)
              return ReportError("prts extract", prt::InvalidInput("name --cluster I or --lightmap"));
            prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(a->path);
            if (!file.ok()) return prt::ReportError("prts extract", file.status());
            const Status s = a->lightmap ? ExtractLightmap(file.value(), a->output)
                                         : ExtractCluster(file.value(), *a->cluster, a->output);
            return s.ok() ? 0 : prt::ReportError("prts extract", s);
          }};
}

}  // namespace prt::cli
