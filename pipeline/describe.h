// What a bake writes about itself, from its options and its result: META and the STAT chunk in
// the .prts file, and the stats JSON of a run (docs/STATS.md).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>

#include "pipeline/bake_options.h"
#include "prts/format.h"

namespace prt {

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

}  // namespace prt
