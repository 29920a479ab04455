// Byte-level encoding of the header, chunk headers and fixed chunks, shared by the writer and
// every reader path. Parsers validate everything they read against the bytes they were given and
// against each other, and name the chunk and file offset in their errors.
#pragma once

#include <bit>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "prts/format.h"

namespace prt::layout {

static_assert(std::endian::native == std::endian::little, "the .prts codec assumes a little-endian host");

struct Header {
  uint16_t major = kPrtsMajor, minor = kPrtsMinor;
  uint64_t file_size = 0;
  uint64_t directory_offset = kHeaderSize;
  uint32_t chunk_count = 0;  // directory entries (the directory itself not counted)
};

class ByteWriter {
 public:
  template <typename T>
  void Put(T value) {
    const size_t at = bytes.size();
    bytes.resize(at + sizeof(T));
    std::memcpy(bytes.data() + at, &value, sizeof(T));
  }
  void PutBytes(std::span<const uint8_t> data) { bytes.insert(bytes.end(), data.begin(), data.end()); }
  std::vector<uint8_t> bytes;
};

// Reads little-endian fields; any read past the end sets `overrun` and yields zeros, so a parser
// checks once at the end instead of after every field.
class ByteReader {
 public:
  explicit ByteReader(std::span<const uint8_t> data) : data_(data) {}
  template <typename T>
  T Get() {
    T value{};
    if (data_.size() - pos_ < sizeof(T)) {
      overrun_ = true;
      pos_ = data_.size();
      return value;
    }
    std::memcpy(&value, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::span<const uint8_t> GetBytes(size_t n) {
    if (data_.size() - pos_ < n) {
      overrun_ = true;
      pos_ = data_.size();
      return {};
    }
    const auto out = data_.subspan(pos_, n);
    pos_ += n;
    return out;
  }
  size_t remaining() const { return data_.size() - pos_; }
  bool overrun() const { return overrun_; }

 private:
  std::span<const uint8_t> data_;
  size_t pos_ = 0;
  bool overrun_ = false;
};

inline constexpr size_t kClusterRowSize = 36;  // CTAB row

inline uint64_t AlignUp(uint64_t n) { return (n + kAlignment - 1) / kAlignment * kAlignment; }
// Bytes a chunk occupies in the file: header, payload, zero padding to the alignment.
inline uint64_t ChunkSpan(uint64_t payload_size) { return kChunkHeaderSize + AlignUp(payload_size); }

std::vector<uint8_t> EncodeHeader(const Header& header);
// Validates magic, version and CRC of the first kHeaderSize bytes.
Result<Header> ParseHeader(std::span<const uint8_t> bytes);

std::vector<uint8_t> EncodeChunkHeader(const ChunkEntry& entry);
// Parses the chunk header found at file offset `offset`; checks its CRC.
Result<ChunkEntry> ParseChunkHeader(std::span<const uint8_t> bytes, uint64_t offset);

std::vector<uint8_t> EncodeDirectory(std::span<const ChunkEntry> entries);
// Parses and validates the directory: entries aligned, in file order, not overlapping each other or
// the header and directory, inside file_size, the required chunks present once, clusters in order.
Result<std::vector<ChunkEntry>> ParseDirectory(std::span<const uint8_t> payload, const Header& header,
                                               uint64_t directory_end);

std::vector<uint8_t> EncodeMetadata(const Metadata& meta);
Result<Metadata> ParseMetadata(std::span<const uint8_t> payload, uint64_t offset);

std::vector<uint8_t> EncodeQuantization(const Quantization& quant);
Result<Quantization> ParseQuantization(std::span<const uint8_t> payload, uint64_t offset,
                                       const Metadata& meta);

std::vector<uint8_t> EncodeLight(const BakedLight& light);
Result<BakedLight> ParseLight(std::span<const uint8_t> payload, uint64_t offset);

std::vector<uint8_t> EncodeMaterials(const MaterialTable& table);
Result<MaterialTable> ParseMaterials(std::span<const uint8_t> payload, uint64_t offset);
std::vector<uint8_t> EncodeGlossy(const GlossyTable& table);
// GLOS of chunk version `version` (1 or 2) in a file whose META is `meta` (its lmax and channels size
// the matrices).
Result<GlossyTable> ParseGlossy(std::span<const uint8_t> payload, uint64_t offset, uint16_t version,
                                const Metadata& meta);

std::vector<uint8_t> EncodeLightmap(const LightmapTable& table);
// LMAP in a file whose META is `meta` (its sh_stride sizes the ranges).
Result<LightmapTable> ParseLightmap(std::span<const uint8_t> payload, uint64_t offset, const Metadata& meta);

std::vector<uint8_t> EncodeClusterTable(std::span<const ClusterInfo> clusters);
Result<std::vector<ClusterInfo>> ParseClusterTable(std::span<const uint8_t> payload, uint64_t offset,
                                                   const Metadata& meta);

// "chunk 'GEOM' #3 at byte 1234: " (a tile's too carries its index) — the prefix every chunk-level error
// starts with.
std::string Where(const ChunkEntry& entry);

}  // namespace prt::layout
