// prtbench stream: a .prts file fed to PrtsStreamReader in slices as a runtime receives it.
#include <cmath>
#include <fstream>
#include <iterator>

#include "bench/prtbench/common.h"
#include "pipeline/core/stopwatch.h"
#include "prts/reader.h"

namespace prt::bench {
namespace {

// A file as a runtime receives it: fed to PrtsStreamReader in slices, each cluster taken as soon as
// it is decoded. Time to the first cluster and throughput, decoded on the feeding thread (as the
// web viewer's page decodes) and on one worker.
int Stream(const std::string& path, size_t slice, int repeats, bool json) {
  const auto fail = [](const Status& s) {
    std::fprintf(stderr, "prtbench stream: error: %s\n", s.message().c_str());
    return s.exit_code();
  };
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) return fail(IoError(path + ": cannot read"));
  ordered_json j = {
      {"file", path}, {"bytes", bytes.size()}, {"slice_bytes", slice}, {"runs", ordered_json::array()}};
  std::string table;
  uint64_t vertices = 0;
  for (const unsigned workers : {0u, 1u}) {
    double first = INFINITY, total = INFINITY;
    for (int rep = 0; rep < repeats; ++rep) {
      PrtsStreamReader reader(workers);
      Stopwatch clock;
      double first_at = -1;
      uint64_t seen = 0;
      const auto take = [&]() -> Status {
        for (;;) {
          PRT_ASSIGN_OR_RETURN(std::optional<DecodedCluster> c, reader.Poll());
          if (!c) return Status::Ok();
          if (first_at < 0) first_at = clock.Seconds();
          seen += c->vertex_count();
        }
      };
      for (size_t at = 0; at < bytes.size(); at += slice) {
        if (Status s = reader.Feed({bytes.data() + at, std::min(slice, bytes.size() - at)}); !s.ok())
          return fail(s);
        if (Status s = take(); !s.ok()) return fail(s);
      }
      if (Status s = reader.Finish(); !s.ok()) return fail(s);
      while (!reader.done()) {
        Result<std::optional<DecodedCluster>> c = reader.Next();
        if (!c.ok()) return fail(c.status());
        if (!c.value()) break;
        if (first_at < 0) first_at = clock.Seconds();
        seen += c.value()->vertex_count();
      }
      first = std::min(first, first_at);
      total = std::min(total, clock.Seconds());
      vertices = seen;
    }
    j["runs"].push_back({{"decode_workers", workers},
                         {"first_cluster_s", first},
                         {"total_s", total},
                         {"mb_per_s", double(bytes.size()) / total / 1e6},
                         {"vertices_per_s", double(vertices) / total}});
    table += Format("  %-28s first cluster %8.2f ms, all %8.1f ms: %7.1f MB/s, %6.2f Mvertices/s\n",
                    workers ? "1 decoding worker" : "decoded on the feeding thread", 1e3 * first, 1e3 * total,
                    double(bytes.size()) / total / 1e6, double(vertices) / total / 1e6);
  }
  j["vertices"] = vertices;
  Emit(json, j,
       Format("stream: %s, %zu bytes, %llu vertices, fed in %zu-byte slices, best of %d\n", path.c_str(),
              bytes.size(), static_cast<unsigned long long>(vertices), slice, repeats) +
           table);
  return 0;
}

}  // namespace

Command AddStream(CLI::App& app, Shared&) {
  struct Args {
    std::string file;
    size_t slice = 65536;
    int repeats = 3;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("stream", "a .prts fed to PrtsStreamReader in slices: first cluster, MB/s");
  cmd->add_option("file", a->file, ".prts file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--slice", a->slice, "bytes per Feed")
      ->check(CLI::Range(size_t(1), size_t(1) << 30))
      ->capture_default_str();
  cmd->add_option("--repeats", a->repeats, "best of N")->capture_default_str();
  cmd->add_flag("--json", a->json, "print one JSON object");
  return {cmd, [a] { return Stream(a->file, a->slice, a->repeats, a->json); }};
}

}  // namespace prt::bench
