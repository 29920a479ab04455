#include "prts/reader.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <string>
#include <thread>
#include <unordered_map>

#include "layout.h"
#include "prts/codec.h"
#include "prts/lightmap.h"

namespace prt {
namespace {

// Checks that the chunk header at the start of `framed` (the chunk's bytes, padding included)
// repeats the directory entry, that the payload's CRC matches and that the padding is zero.
Status CheckFramedChunk(const ChunkEntry& entry, std::span<const uint8_t> framed) {
  PRT_ASSIGN_OR_RETURN(const ChunkEntry h, layout::ParseChunkHeader(framed, entry.offset));
  if (h.type != entry.type || h.version != entry.version || h.flags != entry.flags ||
      h.index != entry.index || h.crc != entry.crc || h.size != entry.size)
    return InvalidInput(layout::Where(entry) + "chunk header disagrees with the directory");
  if (framed.size() < layout::ChunkSpan(entry.size)) return InvalidInput(layout::Where(entry) + "truncated");
  if (Crc32c(framed.subspan(kChunkHeaderSize, entry.size)) != entry.crc)
    return InvalidInput(layout::Where(entry) + "payload CRC mismatch (the chunk is damaged)");
  // Padding is outside every CRC; requiring zeros keeps every bit of the file checked.
  for (uint64_t i = kChunkHeaderSize + entry.size; i < layout::ChunkSpan(entry.size); ++i)
    if (framed[i] != 0)
      return InvalidInput(layout::Where(entry) + "non-zero padding at byte " +
                          std::to_string(entry.offset + i));
  return Status::Ok();
}

// Parses one of the fixed prefix chunks (entries 0..2) or an ancillary chunk into `info`.
Status ReadFixedChunk(const ChunkEntry& entry, std::span<const uint8_t> payload, PrtsInfo& info) {
  if (entry.type == kChunkMetadata) {
    PRT_ASSIGN_OR_RETURN(info.meta, layout::ParseMetadata(payload, entry.offset));
  } else if (entry.type == kChunkQuantization) {
    PRT_ASSIGN_OR_RETURN(info.quant, layout::ParseQuantization(payload, entry.offset, info.meta));
  } else if (entry.type == kChunkClusterTable) {
    PRT_ASSIGN_OR_RETURN(info.clusters, layout::ParseClusterTable(payload, entry.offset, info.meta));
    for (size_t i = 0; i < info.chunks.size(); ++i)
      if (info.chunks[i].type == kChunkGeometry) info.cluster_chunk.push_back(i);
    if (info.cluster_chunk.size() != info.meta.cluster_count)
      return InvalidInput(layout::Where(entry) + "the directory lists " +
                          std::to_string(info.cluster_chunk.size()) + " geometry chunks for " +
                          std::to_string(info.meta.cluster_count) + " clusters");
    // Draco sizes some tables from a payload's length (its rANS probability table, up to 256 times
    // it), so no payload may be longer than its cluster's attributes and indices could need.
    const auto in_prefix = [&](uint32_t type) {
      for (size_t i = 3; i < info.chunks.size() && i < 5; ++i)
        if (info.chunks[i].type == type) return true;
      return false;
    };
    const bool textured = in_prefix(kChunkMaterials), glossy = in_prefix(kChunkGlossy);
    bool lightmap = false;
    for (size_t i = 3; i < info.chunks.size() && i < 6; ++i)
      lightmap |= info.chunks[i].type == kChunkLightmap;
    for (size_t i = 0; i < info.clusters.size(); ++i) {
      const ChunkEntry& geom = info.chunks[info.cluster_chunk[i]];
      const uint64_t most = MaxGeometryPayload(info.clusters[i], info.meta, textured, glossy, lightmap);
      if (geom.size > most)
        return InvalidInput(layout::Where(geom) + "payload of " + std::to_string(geom.size) +
                            " bytes, more than its cluster's " +
                            std::to_string(info.clusters[i].vertex_count) + " vertices and " +
                            std::to_string(info.clusters[i].triangle_count) + " triangles can need (" +
                            std::to_string(most) + ")");
    }
  } else if (entry.type == kChunkMaterials) {
    PRT_ASSIGN_OR_RETURN(info.materials, layout::ParseMaterials(payload, entry.offset));
  } else if (entry.type == kChunkGlossy) {
    PRT_ASSIGN_OR_RETURN(info.glossy, layout::ParseGlossy(payload, entry.offset, entry.version, info.meta));
  } else if (entry.type == kChunkLightmap) {
    PRT_ASSIGN_OR_RETURN(info.lightmap, layout::ParseLightmap(payload, entry.offset, info.meta));
    for (size_t i = 0; i < info.chunks.size(); ++i)
      if (info.chunks[i].type == kChunkTile) info.tile_chunk.push_back(i);
    if (info.tile_chunk.size() != info.lightmap.tiles.size())
      return InvalidInput(layout::Where(entry) + "the directory lists " +
                          std::to_string(info.tile_chunk.size()) + " tile chunks for " +
                          std::to_string(info.lightmap.tiles.size()) + " tiles");
    // A tile's payload can be no longer than its planes stored raw (zstd's bound) and a frame header.
    for (size_t k = 0; k < info.tile_chunk.size(); ++k) {
      const ChunkEntry& tile = info.chunks[info.tile_chunk[k]];
      const uint64_t planes = uint64_t(info.lightmap.tile) * info.lightmap.tile * info.meta.sh_stride() * 2;
      if (tile.size > planes + planes / 128 + 1024)
        return InvalidInput(layout::Where(tile) + "payload of " + std::to_string(tile.size) +
                            " bytes, more than a tile's codes can take compressed");
    }
  } else if (entry.type == kChunkBounces && entry.version == 1) {
    if (payload.size() != 4)
      return InvalidInput(layout::Where(entry) + "must hold one u32, the bounce count");
    std::memcpy(&info.bounces, payload.data(), 4);
    if (info.bounces > kMaxBounceCount)
      return InvalidInput(layout::Where(entry) + std::to_string(info.bounces) + " bounces (at most " +
                          std::to_string(kMaxBounceCount) + ")");
  } else if (entry.type == kChunkLight && entry.version == 1) {
    PRT_ASSIGN_OR_RETURN(info.light, layout::ParseLight(payload, entry.offset));
  } else if (entry.type == kChunkStats && entry.version == 1) {
    info.stats_json.assign(payload.begin(), payload.end());
    if (JsonNestingDepth(info.stats_json) > kMaxJsonNesting)
      return InvalidInput(layout::Where(entry) + "JSON nested deeper than " +
                          std::to_string(kMaxJsonNesting) + " levels");
  }
  return Status::Ok();
}

// Whether x is a point of the grid origin + k step, up to float rounding over the grid's range.
bool OnGrid(double x, double origin, double step, double range) {
  const double on_grid = origin + std::round((x - origin) / step) * step;
  return std::abs(x - on_grid) <=
         std::max(1e-3 * step, 8 * std::numeric_limits<float>::epsilon() * (std::abs(origin) + range));
}

}  // namespace

Result<size_t> CheckSeams(const PrtsInfo& info, std::span<const DecodedCluster> clusters) {
  const Quantization& q = info.quant;
  const double step = q.position_step();
  const size_t stride = info.meta.sh_stride();
  const auto at = [](const DecodedCluster& c, size_t v) {
    return "cluster " + std::to_string(c.index) + " vertex " + std::to_string(v);
  };
  struct Seen {
    uint32_t cluster;
    uint32_t vertex;
  };
  std::unordered_map<std::string, Seen> by_identity;  // VertexIdentity -> first copy
  std::unordered_map<std::string, uint32_t> position_cluster;
  size_t shared_positions = 0;
  std::string key;
  for (const DecodedCluster& c : clusters) {
    const ClusterInfo& row = info.clusters[c.index];
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t v = 0; v < c.vertex_count(); ++v) {
      for (int a = 0; a < 3; ++a) {
        if (!OnGrid(c.positions[3 * v + a], q.position_origin[a], step, q.position_range))
          return InvalidInput(at(c, v) +
                              ": position is off the file's quantization grid (seams would crack)");
        lo[a] = std::min(lo[a], c.positions[3 * v + a]);
        hi[a] = std::max(hi[a], c.positions[3 * v + a]);
      }
      for (int a = 0; a < (c.uv.empty() ? 0 : 2); ++a) {
        const MaterialTable& t = info.materials;
        if (!OnGrid(c.uv[2 * v + size_t(a)], t.uv_origin[a], t.uv_step(), t.uv_range))
          return InvalidInput(at(c, v) + ": texture coordinate is off the file's grid (seams would show)");
      }
      key.assign(reinterpret_cast<const char*>(&c.positions[3 * v]), 12);
      const auto [pos_it, new_position] = position_cluster.emplace(key, c.index);
      if (!new_position && pos_it->second != c.index) {
        ++shared_positions;
        pos_it->second = c.index;
      }
      c.VertexIdentity(v, key);
      const auto [it, inserted] = by_identity.emplace(key, Seen{c.index, uint32_t(v)});
      if (inserted || it->second.cluster == c.index) continue;
      const DecodedCluster& other = clusters[it->second.cluster];
      const size_t w = it->second.vertex;
      if (std::memcmp(&c.sh[stride * v], &other.sh[stride * w], 4 * stride) != 0 ||
          std::memcmp(&c.albedo[3 * v], &other.albedo[3 * w], 12) != 0)
        return InvalidInput(at(c, v) + " and " + at(other, w) +
                            ": the same seam vertex decodes to different SH or albedo");
      const size_t basis = info.glossy.basis;
      if (!c.glossy_cluster.empty() &&
          (c.glossy_cluster[v] != other.glossy_cluster[w] ||
           std::memcmp(&c.glossy_weights[basis * v], &other.glossy_weights[basis * w], 4 * basis) != 0 ||
           std::memcmp(&c.specular[4 * v], &other.specular[4 * w], 16) != 0))
        return InvalidInput(at(c, v) + " and " + at(other, w) +
                            ": the same seam vertex decodes to a different glossy matrix or specular");
    }
    for (int a = 0; a < 3; ++a)
      if (lo[a] != row.bounds_lo[a] || hi[a] != row.bounds_hi[a])
        return InvalidInput("cluster " + std::to_string(c.index) +
                            ": decoded bounds differ from the cluster table");
  }
  return shared_positions;
}

Result<std::vector<DecodedCluster>> PrtsFile::DecodeVerified(unsigned threads,
                                                             size_t* shared_positions) const {
  for (size_t i = 0; i < info_.chunks.size(); ++i) PRT_RETURN_IF_ERROR(CheckChunk(i));
  for (uint32_t k = 0; k < info_.tile_chunk.size(); ++k) PRT_RETURN_IF_ERROR(DecodeTile(k).status());
  PRT_ASSIGN_OR_RETURN(std::vector<DecodedCluster> clusters, DecodeAll(threads));
  PRT_ASSIGN_OR_RETURN(const size_t shared, CheckSeams(info_, clusters));
  if (shared_positions) *shared_positions = shared;
  return clusters;
}

namespace {

// Never throws: it runs on worker threads, where an escaping exception (Draco's std::bad_alloc on
// a hostile payload) would end the process, so it becomes this cluster's error.
Result<DecodedCluster> DecodeFromInfo(const PrtsInfo& info, uint32_t index,
                                      std::span<const uint8_t> payload) {
  const ChunkEntry& entry = info.chunks[info.cluster_chunk[index]];
  try {
    return DecodeCluster(payload, info.meta, info.quant, info.clusters[index], index, layout::Where(entry),
                         info.extensions());
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kOutOfMemory,
                  layout::Where(entry) + "decoding the cluster needs more memory than there is");
  } catch (const std::exception& e) {
    return InvalidInput(layout::Where(entry) + e.what());
  }
}

Result<PrtsInfo> ParseDirectoryChunk(const layout::Header& header, std::span<const uint8_t> framed) {
  PRT_ASSIGN_OR_RETURN(const ChunkEntry dir, layout::ParseChunkHeader(framed, kHeaderSize));
  if (dir.type != kChunkDirectory || !(dir.flags & kChunkCritical) || dir.version != 1)
    return InvalidInput("chunk at byte " + std::to_string(kHeaderSize) +
                        ": expected the directory ('PDIR', version 1, critical)");
  if (dir.size != uint64_t(header.chunk_count) * kDirectoryEntrySize)
    return InvalidInput("chunk 'PDIR' at byte " + std::to_string(kHeaderSize) +
                        ": size disagrees with the header's chunk count");
  if (framed.size() < kChunkHeaderSize + dir.size)
    return InvalidInput("chunk 'PDIR' at byte " + std::to_string(kHeaderSize) + ": truncated");
  const auto payload = framed.subspan(kChunkHeaderSize, dir.size);
  if (Crc32c(payload) != dir.crc)
    return InvalidInput("chunk 'PDIR' at byte " + std::to_string(kHeaderSize) + ": payload CRC mismatch");
  PrtsInfo info;
  info.major = header.major;
  info.minor = header.minor;
  info.file_size = header.file_size;
  PRT_ASSIGN_OR_RETURN(info.chunks,
                       layout::ParseDirectory(payload, header, kHeaderSize + layout::ChunkSpan(dir.size)));
  return info;
}

}  // namespace

// ---- PrtsFile -------------------------------------------------------------------------------

Result<PrtsFile> PrtsFile::Open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return IoError(path + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return IoError(path + ": not a regular file");
  }
  const size_t size = size_t(st.st_size);
  if (size == 0) {
    ::close(fd);
    return InvalidInput(path + ": empty file");
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) return IoError(path + ": mmap: " + std::strerror(errno));
  std::shared_ptr<const void> owner(map, [size](const void* p) { ::munmap(const_cast<void*>(p), size); });
  Result<PrtsFile> file = Parse(owner, {static_cast<const uint8_t*>(map), size});
  if (!file.ok()) return Status(file.status().code(), path + ": " + file.status().message());
  return file;
}

Result<PrtsFile> PrtsFile::FromMemory(std::vector<uint8_t> bytes) {
  auto owned = std::make_shared<const std::vector<uint8_t>>(std::move(bytes));
  return Parse(owned, *owned);
}

Result<PrtsFile> PrtsFile::FromBorrowed(std::span<const uint8_t> bytes) { return Parse(nullptr, bytes); }

Result<PrtsFile> PrtsFile::Parse(std::shared_ptr<const void> owner, std::span<const uint8_t> bytes) {
  PRT_ASSIGN_OR_RETURN(const layout::Header header, layout::ParseHeader(bytes));
  if (header.file_size != bytes.size())
    return InvalidInput("header: the file is " + std::to_string(bytes.size()) +
                        " bytes but its header says " + std::to_string(header.file_size) +
                        (bytes.size() < header.file_size ? " (truncated)" : " (trailing bytes)"));
  PrtsFile f;
  f.owner_ = std::move(owner);
  f.bytes_ = bytes;
  PRT_ASSIGN_OR_RETURN(f.info_, ParseDirectoryChunk(header, bytes.subspan(kHeaderSize)));
  for (size_t i = 0; i < f.info_.chunks.size(); ++i) {
    const ChunkEntry& e = f.info_.chunks[i];
    if (e.type == kChunkGeometry) continue;
    PRT_RETURN_IF_ERROR(f.CheckChunk(i));
    PRT_RETURN_IF_ERROR(ReadFixedChunk(e, f.Payload(i), f.info_));
  }
  return f;
}

std::span<const uint8_t> PrtsFile::Payload(size_t chunk) const {
  const ChunkEntry& e = info_.chunks[chunk];
  return bytes_.subspan(e.offset + kChunkHeaderSize, e.size);
}

Status PrtsFile::CheckChunk(size_t chunk) const {
  const ChunkEntry& e = info_.chunks[chunk];
  return CheckFramedChunk(e, bytes_.subspan(e.offset, layout::ChunkSpan(e.size)));
}

Result<DecodedCluster> PrtsFile::DecodeCluster(uint32_t index) const {
  if (index >= info_.clusters.size())
    return InvalidInput("cluster " + std::to_string(index) + " does not exist (the file has " +
                        std::to_string(info_.clusters.size()) + ")");
  PRT_RETURN_IF_ERROR(CheckChunk(info_.cluster_chunk[index]));
  return DecodeFromInfo(info_, index, Payload(info_.cluster_chunk[index]));
}

Result<DecodedTile> PrtsFile::DecodeTile(uint32_t index) const {
  if (index >= info_.tile_chunk.size())
    return InvalidInput("tile " + std::to_string(index) + " does not exist (the file has " +
                        std::to_string(info_.tile_chunk.size()) + ")");
  const size_t chunk = info_.tile_chunk[index];
  PRT_RETURN_IF_ERROR(CheckChunk(chunk));
  return prt::DecodeTile(Payload(chunk), info_.lightmap, info_.meta.sh_stride(), index,
                         layout::Where(info_.chunks[chunk]));
}

Result<std::vector<float>> PrtsFile::DecodeLightmap() const {
  const LightmapTable& t = info_.lightmap;
  const uint32_t stride = info_.meta.sh_stride();
  std::vector<float> map(size_t(t.size) * t.size * stride, 0.f);
  for (uint32_t k = 0; k < info_.tile_chunk.size(); ++k) {
    PRT_ASSIGN_OR_RETURN(const DecodedTile tile, DecodeTile(k));
    PlaceTile(tile, t.size, stride, map);
  }
  return map;
}

Result<std::vector<DecodedCluster>> PrtsFile::DecodeAll(unsigned threads) const {
  const size_t n = info_.clusters.size();
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = unsigned(std::min<size_t>(threads, std::max<size_t>(n, 1)));
  std::vector<std::optional<Result<DecodedCluster>>> results(n);
  std::atomic<size_t> next{0};
  const auto work = [&] {
    for (size_t i = next++; i < n; i = next++) results[i] = DecodeCluster(uint32_t(i));
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  std::vector<DecodedCluster> out;
  out.reserve(n);
  for (auto& r : results) {
    if (!r->ok()) return r->status();
    out.push_back(std::move(*r).value());
  }
  return out;
}

// ---- PrtsStreamReader -----------------------------------------------------------------------

struct PrtsStreamReader::State {
  enum class Phase { kHeader, kDirectory, kChunks, kDone };
  Phase phase = Phase::kHeader;
  layout::Header header;
  // Bytes received and not yet parsed: pending[head ..] is the file from offset `consumed` on. The
  // parsed prefix is dropped only once it is at least half of the buffer, so that parsing many
  // small chunks from one large slice stays linear rather than moving the rest after each one.
  std::vector<uint8_t> pending;
  size_t head = 0;
  std::span<const uint8_t> Unparsed() const { return std::span<const uint8_t>(pending).subspan(head); }
  uint64_t consumed = 0;
  size_t next_chunk = 0;
  bool have_prefix = false;
  Status failure;
  bool finished = false;

  // Decoding: jobs in, results out, returned in index order.
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::pair<uint32_t, std::vector<uint8_t>>> jobs;
  std::map<uint32_t, Result<DecodedCluster>> results;
  uint32_t submitted = 0, returned = 0;
  std::deque<DecodedTile> tiles;  // decoded, not yet taken
  bool stopping = false;
  std::vector<std::thread> workers;
  PrtsInfo info;

  void Worker() {
    std::unique_lock lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return stopping || !jobs.empty(); });
      if (stopping) return;
      auto [index, payload] = std::move(jobs.front());
      jobs.pop_front();
      lock.unlock();
      Result<DecodedCluster> r = DecodeFromInfo(info, index, payload);
      lock.lock();
      results.emplace(index, std::move(r));
      changed.notify_all();
    }
  }

  void Submit(uint32_t index, std::vector<uint8_t> payload) {
    if (workers.empty()) {
      Result<DecodedCluster> r = DecodeFromInfo(info, index, payload);
      std::lock_guard lock(mutex);
      results.emplace(index, std::move(r));
      ++submitted;
      return;
    }
    std::lock_guard lock(mutex);
    jobs.emplace_back(index, std::move(payload));
    ++submitted;
    changed.notify_all();
  }

  // Parses as much of `pending` as is complete.
  Status Advance() {
    for (;;) {
      if (phase == Phase::kHeader) {
        if (Unparsed().size() < kHeaderSize) return Status::Ok();
        PRT_ASSIGN_OR_RETURN(header, layout::ParseHeader(Unparsed()));
        Drop(kHeaderSize);
        phase = Phase::kDirectory;
      } else if (phase == Phase::kDirectory) {
        const uint64_t need =
            kChunkHeaderSize + layout::AlignUp(uint64_t(header.chunk_count) * kDirectoryEntrySize);
        if (Unparsed().size() < kChunkHeaderSize) return Status::Ok();
        if (kHeaderSize + need > header.file_size)
          return InvalidInput("chunk 'PDIR' at byte " + std::to_string(kHeaderSize) +
                              ": runs past the end of the file");
        if (Unparsed().size() < need) return Status::Ok();
        PRT_ASSIGN_OR_RETURN(PrtsInfo parsed, ParseDirectoryChunk(header, Unparsed()));
        info.major = parsed.major;
        info.minor = parsed.minor;
        info.file_size = parsed.file_size;
        info.chunks = std::move(parsed.chunks);
        Drop(need);
        phase = Phase::kChunks;
      } else if (phase == Phase::kChunks) {
        if (next_chunk == info.chunks.size()) {
          phase = Phase::kDone;
          continue;
        }
        const ChunkEntry& e = info.chunks[next_chunk];
        const uint64_t need = layout::ChunkSpan(e.size);
        if (Unparsed().size() < need) return Status::Ok();
        const std::span<const uint8_t> framed = Unparsed().first(need);
        PRT_RETURN_IF_ERROR(CheckFramedChunk(e, framed));
        const auto payload = framed.subspan(kChunkHeaderSize, e.size);
        if (e.type == kChunkGeometry) {
          if (!have_prefix) return InvalidInput(layout::Where(e) + "geometry before the cluster table");
          Submit(e.index, std::vector<uint8_t>(payload.begin(), payload.end()));
        } else if (e.type == kChunkTile) {
          PRT_ASSIGN_OR_RETURN(DecodedTile tile, DecodeTile(payload, info.lightmap, info.meta.sh_stride(),
                                                            e.index, layout::Where(e)));
          std::lock_guard lock(mutex);
          tiles.push_back(std::move(tile));
        } else {
          PRT_RETURN_IF_ERROR(ReadFixedChunk(e, payload, info));
          // The prefix ends with CTAB, or with the material, glossy or lightmap table when they follow it.
          const auto extension = [](uint32_t type) {
            return type == kChunkMaterials || type == kChunkGlossy || type == kChunkLightmap;
          };
          const bool in_prefix = e.type == kChunkClusterTable || extension(e.type);
          const bool extension_follows =
              next_chunk + 1 < info.chunks.size() && extension(info.chunks[next_chunk + 1].type);
          if (in_prefix && !extension_follows) {
            std::lock_guard lock(mutex);
            have_prefix = true;
          }
        }
        Drop(need);
        ++next_chunk;
      } else {
        if (!Unparsed().empty())
          return InvalidInput("trailing bytes after the end of the file at byte " + std::to_string(consumed));
        return Status::Ok();
      }
    }
  }

  void Drop(uint64_t n) {
    head += size_t(n);
    consumed += n;
    if (head >= pending.size() - head) {
      pending.erase(pending.begin(), pending.begin() + std::ptrdiff_t(head));
      head = 0;
    }
  }

  // Locked. What Next/Poll return when no decoded cluster is waiting, if anything.
  std::optional<Result<std::optional<DecodedCluster>>> Settled() {
    if (!failure.ok()) return Result<std::optional<DecodedCluster>>(failure);
    if (have_prefix && returned == info.clusters.size())
      return Result<std::optional<DecodedCluster>>(std::nullopt);
    if (finished && returned == submitted) return Result<std::optional<DecodedCluster>>(std::nullopt);
    return std::nullopt;
  }

  std::optional<Result<std::optional<DecodedCluster>>> Take() {
    auto it = results.find(returned);
    if (it == results.end()) return Settled();
    Result<DecodedCluster> r = std::move(it->second);
    results.erase(it);
    ++returned;
    if (!r.ok()) return Result<std::optional<DecodedCluster>>(r.status());
    return Result<std::optional<DecodedCluster>>(std::optional<DecodedCluster>(std::move(r).value()));
  }
};

PrtsStreamReader::PrtsStreamReader(unsigned decode_threads) : state_(std::make_unique<State>()) {
  for (unsigned t = 0; t < decode_threads; ++t)
    state_->workers.emplace_back([s = state_.get()] { s->Worker(); });
}

PrtsStreamReader::~PrtsStreamReader() {
  {
    std::lock_guard lock(state_->mutex);
    state_->stopping = true;
  }
  state_->changed.notify_all();
  for (std::thread& t : state_->workers) t.join();
}

Status PrtsStreamReader::Feed(std::span<const uint8_t> bytes) {
  State& s = *state_;
  if (!s.failure.ok()) return s.failure;
  if (s.finished) return Internal("PrtsStreamReader: Feed after Finish");
  // Never hold more than the header says the file has.
  Status st;
  if (s.phase != State::Phase::kHeader &&
      s.consumed + s.Unparsed().size() + bytes.size() > s.header.file_size) {
    st = InvalidInput("trailing bytes after the " + std::to_string(s.header.file_size) +
                      " bytes the header declares");
  } else {
    s.pending.insert(s.pending.end(), bytes.begin(), bytes.end());
    st = s.Advance();
  }
  if (!st.ok()) {
    std::lock_guard lock(s.mutex);
    s.failure = st;
    s.changed.notify_all();
  }
  return st;
}

Status PrtsStreamReader::Finish() {
  State& s = *state_;
  {
    std::lock_guard lock(s.mutex);
    s.finished = true;
    if (s.failure.ok() && s.phase != State::Phase::kDone) {
      const uint64_t have = s.consumed + s.Unparsed().size();
      s.failure =
          InvalidInput("input ended after " + std::to_string(have) + " bytes" +
                       (s.phase == State::Phase::kHeader
                            ? std::string(", inside the header")
                            : " of the " + std::to_string(s.header.file_size) + " the header declares"));
    }
    s.changed.notify_all();
  }
  return s.failure;
}

const PrtsInfo* PrtsStreamReader::info() const {
  std::lock_guard lock(state_->mutex);
  return state_->have_prefix ? &state_->info : nullptr;
}

bool PrtsStreamReader::done() const {
  std::lock_guard lock(state_->mutex);
  return state_->have_prefix && state_->returned == state_->info.clusters.size();
}

Result<std::optional<DecodedCluster>> PrtsStreamReader::Poll() {
  std::lock_guard lock(state_->mutex);
  if (auto r = state_->Take()) return std::move(*r);
  return std::optional<DecodedCluster>();
}

std::optional<DecodedTile> PrtsStreamReader::PollTile() {
  std::lock_guard lock(state_->mutex);
  if (state_->tiles.empty()) return std::nullopt;
  DecodedTile tile = std::move(state_->tiles.front());
  state_->tiles.pop_front();
  return tile;
}

Result<std::optional<DecodedCluster>> PrtsStreamReader::Next() {
  std::unique_lock lock(state_->mutex);
  std::optional<Result<std::optional<DecodedCluster>>> r;
  state_->changed.wait(lock, [&] { return (r = state_->Take()).has_value(); });
  return std::move(*r);
}

}  // namespace prt
