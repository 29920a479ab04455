// prts verify: every CRC, every cluster decoded, the seams between clusters checked.
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/core/json_text.h"
#include "prts/reader.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"

namespace prt::cli {

using nlohmann::ordered_json;
using prt::Result;
using prt::Status;

namespace {

// One file: its JSON object, and its Status (reported on stderr here when it fails).
std::pair<ordered_json, Status> VerifyOne(const std::string& path, bool json, unsigned threads) {
  const auto fail = [&](const Status& s) {
    prt::ReportError("prts verify", s);
    return std::pair{ordered_json{{"file", path}, {"valid", false}, {"error", s.message()}}, s};
  };
  prt::Result<prt::PrtsFile> file = prt::PrtsFile::Open(path);
  if (!file.ok()) return fail(file.status());
  const prt::PrtsInfo& info = file->info();
  size_t shared_positions = 0;
  prt::Result<std::vector<prt::DecodedCluster>> clusters = file->DecodeVerified(threads, &shared_positions);
  if (!clusters.ok()) return fail(clusters.status());
  if (!json)
    std::printf("%s: valid (%zu chunks, CRCs match; %zu clusters decode; %zu seam positions match)\n",
                path.c_str(), info.chunks.size(), info.clusters.size(), shared_positions);
  return {ordered_json{{"file", path},
                       {"valid", true},
                       {"chunks", info.chunks.size()},
                       {"clusters", info.clusters.size()},
                       {"vertices", info.meta.vertex_count},
                       {"triangles", info.meta.triangle_count},
                       {"seam_positions", shared_positions}},
          Status::Ok()};
}

int Verify(const std::vector<std::string>& paths, bool json, unsigned threads) {
  ordered_json reports = ordered_json::array();
  Status first;
  for (const std::string& path : paths) {
    auto [report, status] = VerifyOne(path, json, threads);
    if (first.ok() && !status.ok()) first = status;
    reports.push_back(std::move(report));
  }
  if (json) std::printf("%s\n", prt::DumpJson(paths.size() == 1 ? reports[0] : reports, 2).c_str());
  return first.exit_code();
}

}  // namespace

Command AddVerify(CLI::App& prts, Shared& shared) {
  auto paths = std::make_shared<std::vector<std::string>>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd =
      prts.add_subcommand("verify", "check CRCs, decode every cluster, check seams; exit 0 if valid");
  cmd->add_option("files", *paths, ".prts files")->required();
  cmd->add_flag("--json", *json, "print one JSON object (an array of them for several files)");
  cmd->add_option("--threads", shared.threads, "decoding threads (0: all cores)");
  return {cmd, [=, &shared] { return Verify(*paths, *json, shared.threads); }};
}

}  // namespace prt::cli
