#include "prts/writer.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "layout.h"

namespace prt {
namespace {

Status WriteAt(std::FILE* out, uint64_t offset, std::span<const uint8_t> bytes) {
  if (fseeko(out, off_t(offset), SEEK_SET) != 0 ||
      std::fwrite(bytes.data(), 1, bytes.size(), out) != bytes.size())
    return IoError(std::string("writing .prts: ") + std::strerror(errno));
  return Status::Ok();
}

// Header, payload and zero padding of one chunk.
std::vector<uint8_t> Frame(const ChunkEntry& entry, std::span<const uint8_t> payload) {
  std::vector<uint8_t> bytes = layout::EncodeChunkHeader(entry);
  bytes.insert(bytes.end(), payload.begin(), payload.end());
  bytes.resize(layout::ChunkSpan(payload.size()), 0);
  return bytes;
}

}  // namespace

std::vector<uint8_t> EncodeLightChunk(const BakedLight& light) { return layout::EncodeLight(light); }

Result<PrtsWriter> PrtsWriter::Begin(std::FILE* out, const Metadata& meta, const Quantization& quant,
                                     uint32_t cluster_count, std::vector<uint32_t> ancillary,
                                     ClusterExtensions extensions) {
  if (quant.sh_min.size() != meta.sh_stride() || quant.sh_step.size() != meta.sh_stride())
    return Internal("PrtsWriter: quantization ranges do not match lmax and channels");
  PrtsWriter w;
  w.out_ = out;
  w.meta_ = meta;
  w.meta_.cluster_count = cluster_count;
  w.quant_ = quant;
  w.cluster_count_ = cluster_count;
  w.ancillary_ = std::move(ancillary);
  if (extensions.materials) w.materials_ = layout::EncodeMaterials(*extensions.materials);
  if (extensions.glossy) {
    w.glossy_ = layout::EncodeGlossy(*extensions.glossy);
    w.glossy_version_ = extensions.glossy->per_channel ? 2 : 1;
  }
  if (extensions.lightmap) {
    if (extensions.lightmap->min.size() != meta.sh_stride())
      return Internal("PrtsWriter: lightmap ranges do not match lmax and channels");
    w.lightmap_ = layout::EncodeLightmap(*extensions.lightmap);
    w.tile_count_ = uint32_t(extensions.lightmap->tiles.size());
  }
  const size_t prefix_chunks =
      3 + (w.materials_.empty() ? 0 : 1) + (w.glossy_.empty() ? 0 : 1) + (w.lightmap_.empty() ? 0 : 1);
  const size_t chunks = prefix_chunks + size_t(cluster_count) + w.tile_count_ + w.ancillary_.size();
  w.offset_ = kHeaderSize + layout::ChunkSpan(chunks * kDirectoryEntrySize) +
              layout::ChunkSpan(layout::EncodeMetadata(w.meta_).size()) +
              layout::ChunkSpan(layout::EncodeQuantization(quant).size()) +
              layout::ChunkSpan(layout::EncodeClusterTable(std::vector<ClusterInfo>(cluster_count)).size()) +
              (w.materials_.empty() ? 0 : layout::ChunkSpan(w.materials_.size())) +
              (w.glossy_.empty() ? 0 : layout::ChunkSpan(w.glossy_.size())) +
              (w.lightmap_.empty() ? 0 : layout::ChunkSpan(w.lightmap_.size()));
  // The prefix is written last; until then its bytes are zeros, which no reader accepts.
  PRT_RETURN_IF_ERROR(WriteAt(out, 0, std::vector<uint8_t>(w.offset_, 0)));
  return w;
}

Status PrtsWriter::AppendChunk(uint32_t type, uint16_t flags, uint32_t index,
                               std::span<const uint8_t> payload) {
  ChunkEntry e;
  e.type = type;
  e.flags = flags;
  e.index = index;
  e.crc = Crc32c(payload);
  e.offset = offset_;
  e.size = payload.size();
  const std::vector<uint8_t> framed = Frame(e, payload);
  if (std::fwrite(framed.data(), 1, framed.size(), out_) != framed.size())
    return IoError(std::string("writing .prts: ") + std::strerror(errno));
  entries_.push_back(e);
  offset_ += framed.size();
  return Status::Ok();
}

Status PrtsWriter::AppendCluster(const ClusterInfo& info, std::span<const uint8_t> draco_bytes) {
  if (clusters_.size() >= cluster_count_) return Internal("PrtsWriter: more clusters than declared");
  PRT_RETURN_IF_ERROR(AppendChunk(kChunkGeometry, kChunkCritical, uint32_t(clusters_.size()), draco_bytes));
  clusters_.push_back(info);
  return Status::Ok();
}

Status PrtsWriter::AppendTile(std::span<const uint8_t> payload) {
  if (clusters_.size() != cluster_count_ || tiles_ >= tile_count_)
    return Internal("PrtsWriter: a tile before the last cluster, or more tiles than the lightmap lists");
  PRT_RETURN_IF_ERROR(AppendChunk(kChunkTile, kChunkCritical, tiles_, payload));
  ++tiles_;
  return Status::Ok();
}

Status PrtsWriter::AppendAncillary(uint32_t type, std::span<const uint8_t> payload) {
  const size_t next = entries_.size() - clusters_.size() - tiles_;
  if (clusters_.size() != cluster_count_ || tiles_ != tile_count_ || next >= ancillary_.size() ||
      ancillary_[next] != type)
    return Internal("PrtsWriter: ancillary chunk out of the declared order");
  return AppendChunk(type, 0, 0, payload);
}

Status PrtsWriter::Finish() {
  if (clusters_.size() != cluster_count_ || tiles_ != tile_count_ ||
      entries_.size() != clusters_.size() + tiles_ + ancillary_.size())
    return Internal("PrtsWriter: Finish before every declared chunk was appended");
  meta_.vertex_count = meta_.triangle_count = 0;
  for (const ClusterInfo& c : clusters_) {
    meta_.vertex_count += c.vertex_count;
    meta_.triangle_count += c.triangle_count;
  }
  std::vector<std::vector<uint8_t>> payloads = {layout::EncodeMetadata(meta_),
                                                layout::EncodeQuantization(quant_),
                                                layout::EncodeClusterTable(clusters_)};
  std::vector<uint32_t> types = {kChunkMetadata, kChunkQuantization, kChunkClusterTable};
  std::vector<uint16_t> versions = {1, 1, 1};
  if (!materials_.empty())
    payloads.push_back(materials_), types.push_back(kChunkMaterials), versions.push_back(1);
  if (!glossy_.empty())
    payloads.push_back(glossy_), types.push_back(kChunkGlossy), versions.push_back(glossy_version_);
  if (!lightmap_.empty())
    payloads.push_back(lightmap_), types.push_back(kChunkLightmap), versions.push_back(1);
  const size_t prefix_chunks = payloads.size();
  const size_t chunks = prefix_chunks + entries_.size();
  uint64_t at = kHeaderSize + layout::ChunkSpan(chunks * kDirectoryEntrySize);
  std::vector<ChunkEntry> directory;
  std::vector<uint8_t> fixed;
  for (size_t i = 0; i < prefix_chunks; ++i) {
    ChunkEntry e;
    e.type = types[i];
    e.version = versions[i];
    e.flags = kChunkCritical;
    e.crc = Crc32c(payloads[i]);
    e.offset = at;
    e.size = payloads[i].size();
    const std::vector<uint8_t> framed = Frame(e, payloads[i]);
    fixed.insert(fixed.end(), framed.begin(), framed.end());
    at += framed.size();
    directory.push_back(e);
  }
  if (entries_.empty() ? at != offset_ : at != entries_.front().offset)
    return Internal("PrtsWriter: prefix size changed between Begin and Finish");
  directory.insert(directory.end(), entries_.begin(), entries_.end());

  const std::vector<uint8_t> dir_payload = layout::EncodeDirectory(directory);
  ChunkEntry dir;
  dir.type = kChunkDirectory;
  dir.flags = kChunkCritical;
  dir.crc = Crc32c(dir_payload);
  dir.offset = kHeaderSize;
  dir.size = dir_payload.size();
  layout::Header header;
  header.minor = !lightmap_.empty()     ? kPrtsMinorWithTexels
                 : glossy_version_ == 2 ? kPrtsMinorWithPerChannelGlossy
                 : !glossy_.empty()     ? kPrtsMinorWithGlossy
                 : !materials_.empty()  ? kPrtsMinorWithMaterials
                                        : kPrtsMinorWithoutMaterials;
  header.file_size = offset_;
  header.chunk_count = uint32_t(directory.size());
  std::vector<uint8_t> prefix = layout::EncodeHeader(header);
  const std::vector<uint8_t> framed_dir = Frame(dir, dir_payload);
  prefix.insert(prefix.end(), framed_dir.begin(), framed_dir.end());
  prefix.insert(prefix.end(), fixed.begin(), fixed.end());
  PRT_RETURN_IF_ERROR(WriteAt(out_, 0, prefix));
  if (std::fflush(out_) != 0) return IoError(std::string("writing .prts: ") + std::strerror(errno));
  return Status::Ok();
}

}  // namespace prt
