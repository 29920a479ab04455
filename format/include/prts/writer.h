// Writes a .prts file in one pass over a seekable stream: the fixed prefix (header, directory,
// META, QUAN, CTAB) is reserved first, clusters are appended as they are encoded, and Finish()
// writes the prefix once every size and count is known. Only one cluster's bytes are held at a
// time. Atomicity (temporary file + rename) is the caller's: hand in the temporary's FILE*.
#pragma once

#include <cstdio>
#include <span>
#include <vector>

#include "prts/format.h"

namespace prt {

// The LGHT chunk's payload for `light`.
std::vector<uint8_t> EncodeLightChunk(const BakedLight& light);

class PrtsWriter {
 public:
  // Reserves the prefix for `cluster_count` clusters and `ancillary` ancillary chunk types (appended
  // after the clusters, in this order). `meta` counts and `quant` are final except the per-cluster
  // totals, which Finish() fills in from the appended clusters.
  // With `extensions.materials` (a textured bake's), the prefix also holds the MATL chunk after CTAB,
  // with `extensions.glossy` the GLOS chunk after those, and with `extensions.lightmap` the LMAP chunk
  // last, whose tiles (one TILE chunk per entry of its list) are appended after the clusters. The
  // file is version 1.6 with LMAP, else 1.5 with GLOS version 2, 1.4 with GLOS, 1.3 with MATL, else 1.2.
  static Result<PrtsWriter> Begin(std::FILE* out, const Metadata& meta, const Quantization& quant,
                                  uint32_t cluster_count, std::vector<uint32_t> ancillary = {},
                                  ClusterExtensions extensions = {});

  // Appends cluster `index`'s GEOM chunk; clusters arrive in index order.
  Status AppendCluster(const ClusterInfo& info, std::span<const uint8_t> draco_bytes);
  // Appends the next of the lightmap's tiles (TILE chunk index k, in order), after every cluster.
  Status AppendTile(std::span<const uint8_t> payload);
  // Appends the next declared ancillary chunk, after every cluster and tile.
  Status AppendAncillary(uint32_t type, std::span<const uint8_t> payload);
  // Writes the prefix and flushes. The file is complete only after this returns Ok.
  Status Finish();

  uint64_t bytes_written() const { return offset_; }

 private:
  PrtsWriter() = default;
  Status AppendChunk(uint32_t type, uint16_t flags, uint32_t index, std::span<const uint8_t> payload);

  std::FILE* out_ = nullptr;
  Metadata meta_;
  Quantization quant_;
  uint32_t cluster_count_ = 0;
  std::vector<uint32_t> ancillary_;
  std::vector<uint8_t> materials_;  // the MATL payload; empty: none
  std::vector<uint8_t> glossy_;     // the GLOS payload; empty: none
  uint16_t glossy_version_ = 1;     // 2: per-channel matrices
  std::vector<uint8_t> lightmap_;   // the LMAP payload; empty: none
  uint32_t tile_count_ = 0, tiles_ = 0;
  std::vector<ClusterInfo> clusters_;
  std::vector<ChunkEntry> entries_;
  uint64_t offset_ = 0;
};

}  // namespace prt
