// Test helper: a bake written to an in-memory .prts file through the real compression stage.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "pipeline/bake.h"
#include "pipeline/compress.h"

namespace prt::testing {

// The bytes WritePrts produces for `bake` (through a temporary file, as prtbake writes them).
inline Result<std::vector<uint8_t>> WriteToMemory(const BakeResult& bake, const CompressOptions& options,
                                                  const std::string& stats_json = "") {
  std::FILE* f = std::tmpfile();
  if (!f) return IoError("tmpfile failed");
  Metadata meta;
  DescribeTransfer(bake.context, meta);
  meta.provenance = "{\"test\":true}";
  Result<CompressStats> written = WritePrts(bake.scene, bake.transfer, meta, options, stats_json, f);
  std::vector<uint8_t> bytes;
  if (written.ok()) {
    std::fseek(f, 0, SEEK_END);
    bytes.resize(size_t(std::ftell(f)));
    std::rewind(f);
    if (std::fread(bytes.data(), 1, bytes.size(), f) != bytes.size()) written = IoError("short read");
  }
  std::fclose(f);
  if (!written.ok()) return written.status();
  return bytes;
}

}  // namespace prt::testing
