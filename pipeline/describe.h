// What a bake writes about itself, from its options and its result: META and the STAT chunk in
// the .prts file, and the stats JSON of a run (docs/STATS.md).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>

#include "pipeline/bake_options.h"
#include "prts/format.h"

namespace prt {

// Fills META's record of how the transfer was traced (mode, rays, seed, ray offset), so that a
// reader can trace the same directions again.
void DescribeTransfer(const TransferContext& ctx, Metadata& meta);
// The transfer options that reproduce the direction set META records (for reference renders).
TransferOptions TransferOptionsOf(const Metadata& meta);

// META's record of the bake: how the transfer was traced (mode, rays, seed, ray offset), the
// refinement's estimator and limits, and the provenance (tool, version, input, env, priority).
// WritePrts fills in the counts, bounds and SH layout.
Metadata DescribeMetadata(const BakeOptions& options, const BakeResult& result);

// The LGHT chunk: the environment by its source name and centre, with its SH projection; empty
// when the bake had no environment.
std::optional<BakedLight> DescribeLight(const BakeOptions& options, const BakeResult& result);

// What the bake made, with nothing that depends on time or thread count (it is the STAT chunk,
// and files are byte-identical for any thread count): inputs, counts, the transfer and refinement
// settings in force, refinement's statistics, the measured error.
nlohmann::ordered_json DescribeBake(const BakeOptions& options, const BakeResult& result);

// DescribeBake plus what this run measured: ray throughput, `threads`, the file written, and the
// seconds of every graph node ("bake": the graph's wall time) with the caller's own timings
// (`caller_seconds`: loading, rendering, the total) merged in.
nlohmann::ordered_json DescribeRun(const BakeOptions& options, const BakeResult& result, int threads,
                                   const std::map<std::string, double>& caller_seconds);

// The bake as a .prts file: its mesh and transfer through WritePrts with the META, LGHT and STAT
// above, encoded with `compress`, written to the seekable `out` (a distributed bake: see WritePrts).
Result<CompressStats> WriteBake(const BakeOptions& options, const BakeResult& result,
                                const CompressOptions& compress, std::FILE* out,
                                const ProgressFn& progress = {}, Distribution* distribution = nullptr);
// WriteBake into memory: the file's bytes.
Result<std::vector<uint8_t>> WriteBakeToMemory(const BakeOptions& options, const BakeResult& result,
                                               const CompressOptions& compress);

}  // namespace prt
