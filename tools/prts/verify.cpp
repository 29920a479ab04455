// prts verify: every CRC, every cluster decoded, the seams between clusters checked.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "prts/reader.h"
#include "tools/cli_common.h"
#include "tools/prts/commands.h"

namespace prt::cli {

using nlohmann::ordered_json;
using prt::Result;
using prt::Status;

namespace {

// Seams: every position (and texture coordinate) must lie on the file's one grid (a cluster
// quantized on its own grid would open cracks), and copies of a vertex in two clusters (one
// VertexIdentity) must carry the same albedo and SH.
// Whether x is a point of the grid origin + k step, up to float rounding over the grid's range.
bool OnGrid(double x, double origin, double step, double range) {
  const double on_grid = origin + std::round((x - origin) / step) * step;
  return std::abs(x - on_grid) <=
         std::max(1e-3 * step, 8 * std::numeric_limits<float>::epsilon() * (std::abs(origin) + range));
}

struct SeamReport {
  size_t shared_positions = 0;
};

Result<SeamReport> CheckSeams(const prt::PrtsInfo& info, const std::vector<prt::DecodedCluster>& clusters) {
  const prt::Quantization& q = info.quant;
  const double step = q.position_step();
  const size_t stride = info.meta.sh_stride();
  struct Seen {
    uint32_t cluster;
    uint32_t vertex;
  };
  std::unordered_map<std::string, Seen> by_point;  // position + normal bits -> first copy
  std::unordered_map<std::string, uint32_t> position_cluster;
  SeamReport report;
  std::string key;
  for (const prt::DecodedCluster& c : clusters) {
    const prt::ClusterInfo& row = info.clusters[c.index];
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t v = 0; v < c.vertex_count(); ++v) {
      for (int a = 0; a < 3; ++a) {
        if (!OnGrid(c.positions[3 * v + a], q.position_origin[a], step, q.position_range))
          return prt::InvalidInput("cluster " + std::to_string(c.index) + " vertex " + std::to_string(v) +
                                   ": position is off the file's quantization grid (seams would crack)");
        lo[a] = std::min(lo[a], c.positions[3 * v + a]);
        hi[a] = std::max(hi[a], c.positions[3 * v + a]);
      }
      for (int a = 0; a < (c.uv.empty() ? 0 : 2); ++a) {
        const prt::MaterialTable& t = info.materials;
        if (!OnGrid(c.uv[2 * v + size_t(a)], t.uv_origin[a], t.uv_step(), t.uv_range))
          return prt::InvalidInput("cluster " + std::to_string(c.index) + " vertex " + std::to_string(v) +
                                   ": texture coordinate is off the file's grid (seams would show)");
      }
      key.assign(reinterpret_cast<const char*>(&c.positions[3 * v]), 12);
      const auto [pos_it, new_position] = position_cluster.emplace(key, c.index);
      if (!new_position && pos_it->second != c.index) {
        ++report.shared_positions;
        pos_it->second = c.index;
      }
      c.VertexIdentity(v, key);
      const auto [it, inserted] = by_point.emplace(key, Seen{c.index, uint32_t(v)});
      if (inserted || it->second.cluster == c.index) continue;
      const prt::DecodedCluster& other = clusters[it->second.cluster];
      const size_t w = it->second.vertex;
      if (std::memcmp(&c.sh[stride * v], &other.sh[stride * w], 4 * stride) != 0 ||
          std::memcmp(&c.albedo[3 * v], &other.albedo[3 * w], 12) != 0)
        return prt::InvalidInput("cluster " + std::to_string(c.index) + " vertex " + std::to_string(v) +
                                 " and cluster " + std::to_string(it->second.cluster) + " vertex " +
                                 std::to_string(w) +
                                 ": the same seam vertex decodes to different SH or albedo");
    }
    for (int a = 0; a < 3; ++a)
      if (lo[a] != row.bounds_lo[a] || hi[a] != row.bounds_hi[a])
        return prt::InvalidInput("cluster " + std::to_string(c.index) +
                                 ": decoded bounds differ from the cluster table");
  }
  return report;
}

}  // namespace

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
  for (size_t i = 0; i < info.chunks.size(); ++i)
    if (Status s = file->CheckChunk(i); !s.ok()) return fail(s);
  prt::Result<std::vector<prt::DecodedCluster>> clusters = file->DecodeAll(threads);
  if (!clusters.ok()) return fail(clusters.status());
  prt::Result<SeamReport> seams = CheckSeams(info, clusters.value());
  if (!seams.ok()) return fail(seams.status());
  if (!json)
    std::printf("%s: valid (%zu chunks, CRCs match; %zu clusters decode; %zu seam positions match)\n",
                path.c_str(), info.chunks.size(), info.clusters.size(), seams->shared_positions);
  return {ordered_json{{"file", path},
                       {"valid", true},
                       {"chunks", info.chunks.size()},
                       {"clusters", info.clusters.size()},
                       {"vertices", info.meta.vertex_count},
                       {"triangles", info.meta.triangle_count},
                       {"seam_positions", seams->shared_positions}},
          Status::Ok()};
}

}  // namespace

namespace {

int Verify(const std::vector<std::string>& paths, bool json, unsigned threads) {
  ordered_json reports = ordered_json::array();
  Status first;
  for (const std::string& path : paths) {
    auto [report, status] = VerifyOne(path, json, threads);
    if (first.ok() && !status.ok()) first = status;
    reports.push_back(std::move(report));
  }
  if (json) std::printf("%s\n", (paths.size() == 1 ? reports[0] : reports).dump(2).c_str());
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
