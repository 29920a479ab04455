// Reading .prts files: random access over a whole file (mapped or in memory), or a stream reader
// fed with bytes as they arrive that yields each cluster once its bytes are in. Both validate
// every size, offset and count against the bytes before allocating for it, check CRCs before
// decoding, and report what failed in which chunk at which byte offset.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "prts/format.h"

namespace prt {

// What the prefix of a file says: version, directory, metadata, quantization, cluster table.
struct PrtsInfo {
  uint16_t major = 0, minor = 0;
  uint64_t file_size = 0;
  std::vector<ChunkEntry> chunks;     // directory order (which is file order)
  std::vector<size_t> cluster_chunk;  // chunks[cluster_chunk[i]] is cluster i's GEOM
  Metadata meta;
  Quantization quant;
  std::vector<ClusterInfo> clusters;
  std::string stats_json;           // the STAT chunk, if present and read
  uint32_t bounces = 0;             // the BNCE chunk (1.1): interreflection passes in the transfer
  std::optional<BakedLight> light;  // the LGHT chunk (1.2): the light of the bake
  MaterialTable materials;          // the MATL chunk (1.3): a textured bake's; empty without one
  GlossyTable glossy;               // the GLOS chunk (1.4): a glossy bake's; empty without one
  LightmapTable lightmap;           // the LMAP chunk (1.6): a texel bake's; empty without one
  std::vector<size_t> tile_chunk;   // chunks[tile_chunk[k]] is TILE chunk k
  ClusterExtensions extensions() const {
    return {materials.empty() ? nullptr : &materials, glossy.empty() ? nullptr : &glossy,
            lightmap.empty() ? nullptr : &lightmap};
  }
};

// A whole .prts file in memory or mapped. Opening validates the header, the directory and the
// META, QUAN and CTAB chunks (their CRCs included); cluster payloads are checked when decoded.
// Decoding is const and thread-safe.
class PrtsFile {
 public:
  // Maps the file read-only.
  static Result<PrtsFile> Open(const std::string& path);
  // Takes ownership of `bytes`.
  static Result<PrtsFile> FromMemory(std::vector<uint8_t> bytes);
  // Borrows `bytes`, which must outlive the PrtsFile.
  static Result<PrtsFile> FromBorrowed(std::span<const uint8_t> bytes);

  const PrtsInfo& info() const { return info_; }
  // The payload of chunk `chunk` (index into info().chunks); does not check its CRC.
  std::span<const uint8_t> Payload(size_t chunk) const;
  // Ok when chunk `chunk`'s header matches the directory and its payload CRC matches.
  Status CheckChunk(size_t chunk) const;
  // Checks cluster `index`'s chunk and decodes it.
  Result<DecodedCluster> DecodeCluster(uint32_t index) const;
  // Checks TILE chunk `index`'s chunk and decodes it (FORMAT.md, TILE; prts/lightmap.h).
  Result<DecodedTile> DecodeTile(uint32_t index) const;
  // The whole lightmap, lightmap.size^2 texels of META's sh_stride floats, row-major, every tile
  // decoded into it (absent tiles zero); empty for a file without one.
  Result<std::vector<float>> DecodeLightmap() const;
  // Decodes every cluster on `threads` worker threads (0: one per core), returned in index order;
  // the first error (by cluster index) wins.
  Result<std::vector<DecodedCluster>> DecodeAll(unsigned threads = 0) const;
  // Everything `prts verify` checks, then the clusters: every chunk's header and CRC, every cluster
  // and tile decoded, and the seams (CheckSeams). Every tool that reads a whole file reads it this way, so
  // none accepts a file the verifier rejects. `shared_positions`, when given, receives
  // SeamReport::shared_positions.
  Result<std::vector<DecodedCluster>> DecodeVerified(unsigned threads = 0,
                                                     size_t* shared_positions = nullptr) const;

 private:
  PrtsFile() = default;
  static Result<PrtsFile> Parse(std::shared_ptr<const void> owner, std::span<const uint8_t> bytes);
  std::shared_ptr<const void> owner_;
  std::span<const uint8_t> bytes_;
  PrtsInfo info_;
};

// The checks across clusters: every decoded position (and texture coordinate) lies on the file's one
// grid (a cluster quantized on a grid of its own would open cracks at its seams), copies of one
// vertex in two clusters (one DecodedCluster::VertexIdentity) carry the same albedo and SH, and each
// cluster's decoded bounds are its table row's. Returns how many positions two or more clusters
// share. Errors name the cluster and vertex.
Result<size_t> CheckSeams(const PrtsInfo& info, std::span<const DecodedCluster> clusters);

// Incremental reading from a non-seekable source (a pipe, a socket, a download). Feed() takes bytes
// as they arrive, in any slice sizes; once a cluster's chunk is complete it is checked and handed to
// a decoding worker. Next()/Poll() return decoded clusters in index order. Memory held: the bytes
// of chunks not yet complete plus clusters decoded but not yet taken.
class PrtsStreamReader {
 public:
  // `decode_threads` workers decode clusters (0: decode inside Feed() on the caller's thread).
  explicit PrtsStreamReader(unsigned decode_threads = 1);
  ~PrtsStreamReader();
  PrtsStreamReader(const PrtsStreamReader&) = delete;
  PrtsStreamReader& operator=(const PrtsStreamReader&) = delete;

  // Consumes bytes; fails (and stays failed) on the first invalid byte.
  Status Feed(std::span<const uint8_t> bytes);
  // Declares the end of input: fails if the file is incomplete or has trailing bytes.
  Status Finish();
  // The prefix, once header, directory, META, QUAN and CTAB have arrived; else nullptr.
  const PrtsInfo* info() const;
  // True once every cluster has been returned by Poll or Next.
  bool done() const;
  // The next cluster in index order if it is decoded, or nullopt if it is not ready yet (or done).
  Result<std::optional<DecodedCluster>> Poll();
  // Blocks until the next cluster is decoded; nullopt once every cluster has been returned, or when
  // input ended (Finish) before the next cluster's bytes arrived.
  Result<std::optional<DecodedCluster>> Next();
  // A texel bake's lightmap tiles, which follow the clusters: the next one in index order once its
  // chunk has arrived (checked and decoded in Feed), else nullopt. A tile that does not decode fails
  // Feed, as a cluster's damage does.
  std::optional<DecodedTile> PollTile();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace prt
