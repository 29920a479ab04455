// Test helper: recomputes every CRC of a (deliberately edited) .prts image, so that a test or the
// fuzzer can reach the checks behind the CRCs: sizes, offsets, counts, versions, Draco payloads.
// Walks the layout without trusting it; out-of-range fields are left alone.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "prts/format.h"

namespace prt::testing {

inline uint32_t Load32(const std::vector<uint8_t>& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}
inline uint64_t Load64(const std::vector<uint8_t>& b, size_t at) {
  uint64_t v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}
inline void Store32(std::vector<uint8_t>& b, size_t at, uint32_t v) { std::memcpy(b.data() + at, &v, 4); }
inline void Store64(std::vector<uint8_t>& b, size_t at, uint64_t v) { std::memcpy(b.data() + at, &v, 8); }

inline uint32_t CrcOf(const std::vector<uint8_t>& b, size_t at, size_t n) {
  return Crc32c(std::span<const uint8_t>(b.data() + at, n));
}

inline void RepairCrcs(std::vector<uint8_t>& b) {
  if (b.size() < kHeaderSize) return;
  const uint32_t chunks = Load32(b, 32);
  const size_t dir = kHeaderSize, dir_payload = dir + kChunkHeaderSize;
  if (b.size() >= dir_payload) {
    const uint64_t dir_size = Load64(b, dir + 16);
    const uint64_t entries_size = uint64_t(chunks) * kDirectoryEntrySize;
    const uint64_t listed = std::min<uint64_t>(chunks, dir_size / kDirectoryEntrySize);
    for (uint64_t i = 0; i < listed && dir_payload + (i + 1) * kDirectoryEntrySize <= b.size(); ++i) {
      const size_t entry = dir_payload + i * kDirectoryEntrySize;
      const uint64_t offset = Load64(b, entry + 16), size = Load64(b, entry + 24);
      if (offset > b.size() || b.size() - offset < kChunkHeaderSize ||
          size > b.size() - offset - kChunkHeaderSize)
        continue;
      const uint32_t crc = CrcOf(b, offset + kChunkHeaderSize, size);
      Store32(b, entry + 12, crc);
      Store32(b, offset + 12, crc);
      Store32(b, offset + 28, CrcOf(b, offset, 28));
    }
    if (dir_size <= b.size() - dir_payload && dir_size == entries_size)
      Store32(b, dir + 12, CrcOf(b, dir_payload, dir_size));
    Store32(b, dir + 28, CrcOf(b, dir, 28));
  }
  Store32(b, 44, CrcOf(b, 0, 44));
}

}  // namespace prt::testing
