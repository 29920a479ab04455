// Test helper: recomputes every CRC of a (deliberately edited) .prts image, so that a test or the
// fuzzer can reach the checks behind the CRCs: sizes, offsets, counts, versions, Draco payloads.
// Walks the layout without trusting it; out-of-range fields are left alone.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>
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

// Replaces the payload of directory entry `chunk` in an image laid out as the writer lays it out
// (directory first, chunks behind it), moves the chunks behind that one, updates the sizes and
// offsets and repairs every CRC. Returns false and leaves `b` alone if the layout is not that.
inline bool ReplacePayload(std::vector<uint8_t>& b, size_t chunk, std::span<const uint8_t> payload) {
  const auto align = [](uint64_t n) { return (n + kAlignment - 1) / kAlignment * kAlignment; };
  if (b.size() < kHeaderSize + kChunkHeaderSize) return false;
  const uint64_t chunks = Load32(b, 32), entries = kHeaderSize + kChunkHeaderSize;
  const uint64_t entries_end = entries + chunks * kDirectoryEntrySize;
  if (chunk >= chunks || entries_end > b.size()) return false;
  const size_t entry = entries + chunk * kDirectoryEntrySize;
  const uint64_t offset = Load64(b, entry + 16), size = Load64(b, entry + 24);
  if (offset < entries_end || offset > b.size() || size > b.size() ||
      b.size() - offset < kChunkHeaderSize + align(size))
    return false;
  const uint64_t old_end = offset + kChunkHeaderSize + align(size);
  std::vector<uint8_t> out(b.begin(), b.begin() + std::ptrdiff_t(offset + kChunkHeaderSize));
  out.insert(out.end(), payload.begin(), payload.end());
  out.resize(offset + kChunkHeaderSize + align(payload.size()), 0);
  out.insert(out.end(), b.begin() + std::ptrdiff_t(old_end), b.end());
  const uint64_t new_end = offset + kChunkHeaderSize + align(payload.size());
  for (uint64_t i = 0; i < chunks; ++i) {
    const size_t e = entries + i * kDirectoryEntrySize;
    if (const uint64_t at = Load64(out, e + 16); at >= old_end) Store64(out, e + 16, at - old_end + new_end);
  }
  Store64(out, entry + 24, payload.size());
  Store64(out, offset + 16, payload.size());
  Store64(out, 16, out.size());
  b = std::move(out);
  RepairCrcs(b);
  return true;
}

// Overwrites count `which` at the head of a Draco mesh's connectivity with `value`: the varints
// behind the 11-byte header (faces, points; or edgebreaker's encoded vertices, faces, attribute
// connectivities (one byte), symbols, split symbols, after its traversal byte). Draco sizes its
// buffers from these. Leaves a payload too short to hold them alone.
inline void RewriteDracoCount(std::vector<uint8_t>& payload, unsigned which, uint32_t value) {
  constexpr size_t kDracoHeader = 11;
  if (payload.size() < kDracoHeader + 1) return;
  const bool edgebreaker = payload[8] == 1;
  size_t at = kDracoHeader + (edgebreaker ? 1 : 0);
  const auto skip = [&](unsigned field) {
    if (edgebreaker && field == 2) return at + 1;
    size_t end = at;
    while (end < payload.size() && (payload[end] & 0x80)) ++end;
    return end + 1;
  };
  for (unsigned i = 0; i < which && at < payload.size(); ++i) at = skip(i);
  const size_t end = skip(which);
  if (end > payload.size()) return;
  std::vector<uint8_t> encoded;
  if (edgebreaker && which == 2) {
    encoded.push_back(uint8_t(value));
  } else {
    do {
      encoded.push_back(uint8_t((value & 0x7f) | (value > 0x7f ? 0x80 : 0)));
      value >>= 7;
    } while (value);
  }
  payload.erase(payload.begin() + std::ptrdiff_t(at), payload.begin() + std::ptrdiff_t(end));
  payload.insert(payload.begin() + std::ptrdiff_t(at), encoded.begin(), encoded.end());
}

}  // namespace prt::testing
