// libFuzzer target for the Draco payloads of GEOM chunks behind intact framing. Inputs are whole
// .prts files; the custom mutator changes only one GEOM payload (its bytes and its length), moves
// the chunks behind it and repairs every CRC, so every case reaches Draco through the bounded
// decoder with a cluster table that promises small counts. Half of the mutations rewrite one of
// the counts at the head of Draco's connectivity (the varints behind the 11-byte header: faces and
// points, or edgebreaker's vertices, faces, symbols, splits), since those size Draco's buffers and
// random byte changes seldom make a count both huge and consistent; a few grow the payload to the
// bound its cluster's row sets. In a glossy file a quarter of the mutations go to the GLOS table
// instead (its counts near powers of two, or its bytes), which sizes what the clusters' glossy
// attributes are checked against. Run with a malloc limit far below
// what the counts a payload can declare would ask for: an allocation the table does not justify
// is a failure. Decoding runs on worker threads, where an escaping exception would end the process.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "prts/reader.h"
#include "tests/prts_repair.h"

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

// The payload of `entry` in `bytes`.
std::vector<uint8_t> PayloadOf(const std::vector<uint8_t>& bytes, const prt::ChunkEntry& entry) {
  const auto first = bytes.begin() + std::ptrdiff_t(entry.offset + prt::kChunkHeaderSize);
  return std::vector<uint8_t>(first, first + std::ptrdiff_t(entry.size));
}

// libFuzzer's own mutation of `payload`, which may grow it to twice its length.
void MutateBytes(std::vector<uint8_t>& payload) {
  const size_t length = payload.size();
  payload.resize(2 * length + 64);
  payload.resize(LLVMFuzzerMutate(payload.data(), length, payload.size()));
}

// `bytes` with chunk `chunk`'s payload replaced (the chunks behind moved, the CRCs repaired) into
// `data`; its new size, or `size` (unchanged) when it does not fit.
size_t Replaced(std::vector<uint8_t>& bytes, size_t chunk, const std::vector<uint8_t>& payload, uint8_t* data,
                size_t size, size_t max_size) {
  if (!prt::testing::ReplacePayload(bytes, chunk, payload) || bytes.size() > max_size) return size;
  std::memcpy(data, bytes.data(), bytes.size());
  return bytes.size();
}

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size, unsigned seed) {
  std::vector<uint8_t> bytes(data, data + size);
  const prt::Result<prt::PrtsFile> file = prt::PrtsFile::FromBorrowed(bytes);
  if (!file.ok() || file->info().cluster_chunk.empty()) return size;
  const std::vector<size_t>& geom = file->info().cluster_chunk;
  size_t glossy = file->info().chunks.size();
  for (size_t i = 0; i < file->info().chunks.size(); ++i)
    if (file->info().chunks[i].type == prt::kChunkGlossy) glossy = i;
  if (glossy < file->info().chunks.size() && (seed >> 30) == 0) {
    std::vector<uint8_t> payload = PayloadOf(bytes, file->info().chunks[glossy]);
    if ((seed & 1) && payload.size() >= 16) {
      // BRDF, parameter scale, cluster count or basis count.
      const uint32_t value = (1u << ((seed >> 1) % 32)) + (seed >> 6) % 5 - 2;
      std::memcpy(&payload[4 * ((seed >> 9) % 4)], &value, 4);
    } else {
      MutateBytes(payload);
    }
    return Replaced(bytes, glossy, payload, data, size, max_size);
  }
  const size_t chunk = geom[seed % geom.size()];
  std::vector<uint8_t> payload = PayloadOf(bytes, file->info().chunks[chunk]);
  if (seed & 0x100) {
    // A count near a power of two, or near the cluster's own.
    const uint32_t big = (1u << ((seed >> 9) % 32)) + (seed >> 14) % 5 - 2;
    prt::testing::RewriteDracoCount(
        payload, (seed >> 17) % 5,
        (seed & 0x200000) ? big
                          : file->info().clusters[seed % geom.size()].triangle_count * ((seed >> 22) % 4));
  } else if ((seed & 0xff) < 16) {
    // Just past or just inside the longest payload the cluster table allows.
    const prt::PrtsInfo& info = file->info();
    payload.resize(prt::MaxGeometryPayload(info.clusters[seed % geom.size()], info.meta,
                                           !info.materials.empty(), !info.glossy.empty()) +
                   (seed & 0xff) - 8);
  } else {
    MutateBytes(payload);
  }
  return Replaced(bytes, chunk, payload, data, size, max_size);
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  if (prt::Result<prt::PrtsFile> file = prt::PrtsFile::FromBorrowed(bytes); file.ok())
    (void)file->DecodeAll(3);
  prt::PrtsStreamReader reader(2);
  if (reader.Feed(bytes).ok() && reader.Finish().ok())
    for (;;) {
      prt::Result<std::optional<prt::DecodedCluster>> next = reader.Next();
      if (!next.ok() || !next.value()) break;
    }
  return 0;
}
