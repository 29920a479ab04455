// prts extract: one cluster's raw Draco payload, which Draco's own tools read.
#include <string>

#include "io/atomic_file.h"
#include "prts/reader.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"

namespace prt::cli {

namespace {

int Extract(const std::string& path, uint32_t cluster, const std::string& output) {
  if (Status s = CheckOutputsAreNotInputs({{"file", path}}, {{"-o", output}}); !s.ok())
    return ReportError("prts extract", s);
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return prt::ReportError("prts extract", file.status());
  const prt::PrtsInfo& info = file->info();
  if (cluster >= info.clusters.size())
    return prt::ReportError("prts extract",
                            prt::InvalidInput("--cluster " + std::to_string(cluster) + ": the file has " +
                                              std::to_string(info.clusters.size()) + " clusters"));
  const size_t chunk = info.cluster_chunk[cluster];
  if (Status s = file->CheckChunk(chunk); !s.ok()) return prt::ReportError("prts extract", s);
  const auto payload = file->Payload(chunk);
  if (Status s = prt::WriteFileAtomically(output, std::string(payload.begin(), payload.end())); !s.ok())
    return prt::ReportError("prts extract", s);
  return 0;
}

}  // namespace

Command AddExtract(CLI::App& prts, Shared&) {
  struct Args {
    std::string path, output;
    uint32_t cluster = 0;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = prts.add_subcommand("extract", "write one cluster's raw Draco mesh (.drc)");
  cmd->add_option("file", a->path, ".prts file")->required();
  cmd->add_option("--cluster", a->cluster, "cluster index")->required();
  cmd->add_option("-o,--output", a->output, "the .drc file to write")->required();
  return {cmd, [=] { return Extract(a->path, a->cluster, a->output); }};
}

}  // namespace prt::cli
