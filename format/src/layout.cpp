#include "layout.h"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace prt {

std::string ChunkTypeName(uint32_t type) {
  std::string name;
  for (int i = 0; i < 4; ++i) {
    const char c = char((type >> (8 * i)) & 0xff);
    name += (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  return name;
}

const char* TransferModeName(FileTransferMode mode) {
  const auto i = size_t(mode);
  return i < std::size(kFileTransferModeNames) ? kFileTransferModeNames[i] : "unknown";
}

const char* BrdfName(FileBrdf brdf) {
  const auto i = size_t(brdf);
  return i >= 1 && i < std::size(kFileBrdfNames) ? kFileBrdfNames[i] : "unknown";
}

const char* EstimatorName(FileEstimator estimator) {
  const auto i = size_t(estimator);
  return i < std::size(kFileEstimatorNames) ? kFileEstimatorNames[i] : "unknown";
}

namespace layout {
namespace {

bool Finite(float v) { return std::isfinite(v); }

// Known chunk types and the highest version of each this reader understands.
uint16_t KnownVersion(uint32_t type) {
  if (type == kChunkMetadata || type == kChunkQuantization || type == kChunkClusterTable ||
      type == kChunkGeometry || type == kChunkStats || type == kChunkBounces || type == kChunkLight ||
      type == kChunkMaterials || type == kChunkLightmap || type == kChunkTile)
    return 1;
  if (type == kChunkGlossy) return 2;
  return 0;
}

Status Bad(const std::string& where, const std::string& what) { return InvalidInput(where + what); }

// The first 16 bytes of a chunk header and of a directory entry are the same fields.
void PutEntryHead(ByteWriter& w, const ChunkEntry& e) {
  w.Put<uint32_t>(e.type);
  w.Put<uint16_t>(e.version);
  w.Put<uint16_t>(e.flags);
  w.Put<uint32_t>(e.index);
  w.Put<uint32_t>(e.crc);
}

void GetEntryHead(ByteReader& r, ChunkEntry& e) {
  e.type = r.Get<uint32_t>();
  e.version = r.Get<uint16_t>();
  e.flags = r.Get<uint16_t>();
  e.index = r.Get<uint32_t>();
  e.crc = r.Get<uint32_t>();
}

}  // namespace

std::string Where(const ChunkEntry& entry) {
  std::string s = "chunk '" + ChunkTypeName(entry.type) + "'";
  if (entry.type == kChunkGeometry || entry.type == kChunkTile) s += " #" + std::to_string(entry.index);
  return s + " at byte " + std::to_string(entry.offset) + ": ";
}

std::vector<uint8_t> EncodeHeader(const Header& header) {
  ByteWriter w;
  w.PutBytes(kPrtsMagic);
  w.Put<uint16_t>(header.major);
  w.Put<uint16_t>(header.minor);
  w.Put<uint32_t>(uint32_t(kHeaderSize));
  w.Put<uint64_t>(header.file_size);
  w.Put<uint64_t>(header.directory_offset);
  w.Put<uint32_t>(header.chunk_count);
  w.Put<uint32_t>(0);  // flags
  w.Put<uint32_t>(0);  // reserved
  w.Put<uint32_t>(Crc32c(w.bytes));
  return std::move(w.bytes);
}

Result<Header> ParseHeader(std::span<const uint8_t> bytes) {
  if (bytes.size() < kHeaderSize)
    return InvalidInput("header: file is " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                        std::to_string(kHeaderSize) + "-byte header");
  if (!std::equal(kPrtsMagic.begin(), kPrtsMagic.end(), bytes.begin())) {
    if (bytes[0] == kPrtsMagic[0] && bytes[1] == 'P' && bytes[2] == 'R' && bytes[3] == 'T')
      return InvalidInput(
          "header: bad magic at byte 0: the line-ending bytes differ, as after a text-mode transfer");
    return InvalidInput("header: not a .prts file (bad magic at byte 0)");
  }
  ByteReader r(bytes.first(kHeaderSize));
  r.GetBytes(kPrtsMagic.size());
  Header h;
  h.major = r.Get<uint16_t>();
  h.minor = r.Get<uint16_t>();
  const uint32_t header_size = r.Get<uint32_t>();
  h.file_size = r.Get<uint64_t>();
  h.directory_offset = r.Get<uint64_t>();
  h.chunk_count = r.Get<uint32_t>();
  r.Get<uint32_t>();  // flags: none defined in 1.x, ignored so that minor versions can add some
  r.Get<uint32_t>();
  const uint32_t crc = r.Get<uint32_t>();
  if (h.major != kPrtsMajor)
    return Unsupported("header: major version " + std::to_string(h.major) + " (this reader reads version " +
                       std::to_string(kPrtsMajor) + ")");
  if (crc != Crc32c(bytes.first(kHeaderSize - 4)))
    return InvalidInput("header: CRC mismatch (bytes 0-43 are damaged)");
  if (header_size != kHeaderSize) return InvalidInput("header: header size " + std::to_string(header_size));
  if (h.directory_offset != kHeaderSize)
    return InvalidInput("header: directory offset " + std::to_string(h.directory_offset) + ", expected 48");
  if (h.file_size < kHeaderSize + kChunkHeaderSize)
    return InvalidInput("header: file size " + std::to_string(h.file_size) + " is too small");
  if (uint64_t(h.chunk_count) * kDirectoryEntrySize > h.file_size)
    return InvalidInput("header: " + std::to_string(h.chunk_count) + " chunks cannot fit in " +
                        std::to_string(h.file_size) + " bytes");
  return h;
}

std::vector<uint8_t> EncodeChunkHeader(const ChunkEntry& entry) {
  ByteWriter w;
  PutEntryHead(w, entry);
  w.Put<uint64_t>(entry.size);
  w.Put<uint32_t>(0);
  w.Put<uint32_t>(Crc32c(w.bytes));
  return std::move(w.bytes);
}

Result<ChunkEntry> ParseChunkHeader(std::span<const uint8_t> bytes, uint64_t offset) {
  const std::string where = "chunk header at byte " + std::to_string(offset) + ": ";
  if (bytes.size() < kChunkHeaderSize) return Bad(where, "truncated");
  ByteReader r(bytes.first(kChunkHeaderSize));
  ChunkEntry e;
  e.offset = offset;
  GetEntryHead(r, e);
  e.size = r.Get<uint64_t>();
  r.Get<uint32_t>();
  if (r.Get<uint32_t>() != Crc32c(bytes.first(kChunkHeaderSize - 4)))
    return Bad(where, "header CRC mismatch");
  return e;
}

std::vector<uint8_t> EncodeDirectory(std::span<const ChunkEntry> entries) {
  ByteWriter w;
  for (const ChunkEntry& e : entries) {
    PutEntryHead(w, e);
    w.Put<uint64_t>(e.offset);
    w.Put<uint64_t>(e.size);
  }
  return std::move(w.bytes);
}

Result<std::vector<ChunkEntry>> ParseDirectory(std::span<const uint8_t> payload, const Header& header,
                                               uint64_t directory_end) {
  const std::string where = "chunk 'PDIR' at byte " + std::to_string(kHeaderSize) + ": ";
  if (payload.size() != uint64_t(header.chunk_count) * kDirectoryEntrySize)
    return Bad(where, "size " + std::to_string(payload.size()) + " does not hold " +
                          std::to_string(header.chunk_count) + " entries");
  ByteReader r(payload);
  std::vector<ChunkEntry> entries(header.chunk_count);
  uint64_t expected_offset = directory_end;
  uint32_t next_cluster = 0, next_tile = 0;
  for (size_t i = 0; i < entries.size(); ++i) {
    ChunkEntry& e = entries[i];
    GetEntryHead(r, e);
    e.offset = r.Get<uint64_t>();
    e.size = r.Get<uint64_t>();
    const std::string at = where + "entry " + std::to_string(i) + " ('" + ChunkTypeName(e.type) + "'): ";
    // Chunks tile the file in directory order with no gaps, so a stream reader never seeks and no
    // two chunks can overlap.
    if (e.offset != expected_offset)
      return Bad(at, "offset " + std::to_string(e.offset) + ", expected " + std::to_string(expected_offset) +
                         " (chunks must follow each other without gaps or overlap)");
    if (e.size > header.file_size || e.offset + ChunkSpan(e.size) > header.file_size)
      return Bad(at, "size " + std::to_string(e.size) + " runs past the end of the file (" +
                         std::to_string(header.file_size) + " bytes)");
    expected_offset = e.offset + ChunkSpan(e.size);
    static constexpr uint32_t kRequired[3] = {kChunkMetadata, kChunkQuantization, kChunkClusterTable};
    if (i < 3) {
      if (e.type != kRequired[i])
        return Bad(at, "expected '" + ChunkTypeName(kRequired[i]) + "' (the file starts META, QUAN, CTAB)");
    } else if (e.type == kChunkMetadata || e.type == kChunkQuantization || e.type == kChunkClusterTable) {
      return Bad(at, "a second '" + ChunkTypeName(e.type) + "' chunk");
    } else if (e.type == kChunkMaterials && i != 3) {
      return Bad(at, "the material table must follow CTAB, once, before every cluster");
    } else if (e.type == kChunkGlossy && (i != 3 + (entries[3].type == kChunkMaterials ? 1u : 0u))) {
      return Bad(at, "the glossy table must follow CTAB (and MATL), once, before every cluster");
    } else if (e.type == kChunkLightmap &&
               (i < 3 || std::any_of(entries.begin() + 3, entries.begin() + long(i), [](const ChunkEntry& x) {
                  return x.type != kChunkMaterials && x.type != kChunkGlossy;
                }))) {
      return Bad(at, "the lightmap table must follow CTAB (and MATL and GLOS), once, before every cluster");
    } else if (e.type == kChunkGeometry && next_tile > 0) {
      return Bad(at, "a geometry chunk after a tile (tiles follow every cluster)");
    } else if ((e.type == kChunkBounces || e.type == kChunkLight || e.type == kChunkStats) &&
               std::any_of(entries.begin(), entries.begin() + long(i),
                           [&](const ChunkEntry& earlier) { return earlier.type == e.type; })) {
      return Bad(at, "a second '" + ChunkTypeName(e.type) + "' chunk");
    }
    if (e.type != kChunkGeometry && e.type != kChunkTile && e.index != 0)
      return Bad(at,
                 "index " + std::to_string(e.index) + " (only geometry and tile chunks carry one; 0 here)");
    if (e.type == kChunkTile) {
      if (!(e.flags & kChunkCritical)) return Bad(at, "tile chunks must be critical");
      if (e.index != next_tile)
        return Bad(at, "tile index " + std::to_string(e.index) + ", expected " + std::to_string(next_tile));
      if (!std::any_of(entries.begin(), entries.begin() + long(i),
                       [](const ChunkEntry& x) { return x.type == kChunkLightmap; }))
        return Bad(at, "a tile without a lightmap table");
      ++next_tile;
    }
    const uint16_t known = KnownVersion(e.type);
    if ((known == 0 || e.version > known) && (e.flags & kChunkCritical))
      return Unsupported(at + (known ? "version " + std::to_string(e.version) + " of a critical chunk"
                                     : std::string("unknown critical chunk type")));
    if (e.type == kChunkGeometry) {
      if (!(e.flags & kChunkCritical)) return Bad(at, "geometry chunks must be critical");
      if (e.index != next_cluster)
        return Bad(at,
                   "cluster index " + std::to_string(e.index) + ", expected " + std::to_string(next_cluster));
      ++next_cluster;
    }
  }
  if (header.chunk_count < 3) return Bad(where, "the file needs META, QUAN and CTAB chunks");
  if (expected_offset != header.file_size)
    return Bad(where, "chunks end at byte " + std::to_string(expected_offset) + " but the file size is " +
                          std::to_string(header.file_size));
  return entries;
}

std::vector<uint8_t> EncodeMetadata(const Metadata& m) {
  ByteWriter w;
  w.Put<float>(m.metres_per_unit);
  w.Put<uint32_t>(m.sh_convention);
  w.Put<uint32_t>(m.lmax);
  w.Put<uint32_t>(m.channels);
  w.Put<uint32_t>(uint32_t(m.transfer_mode));
  w.Put<uint32_t>(m.rays);
  w.Put<uint64_t>(m.seed);
  w.Put<float>(m.ray_offset);
  w.Put<uint32_t>(uint32_t(m.estimator));
  w.Put<uint64_t>(m.budget);
  w.Put<float>(m.tolerance);
  w.Put<uint32_t>(m.cluster_count);
  w.Put<uint64_t>(m.vertex_count);
  w.Put<uint64_t>(m.triangle_count);
  for (float v : m.bounds_lo) w.Put<float>(v);
  for (float v : m.bounds_hi) w.Put<float>(v);
  w.Put<uint32_t>(uint32_t(m.provenance.size()));
  w.PutBytes({reinterpret_cast<const uint8_t*>(m.provenance.data()), m.provenance.size()});
  return std::move(w.bytes);
}

Result<Metadata> ParseMetadata(std::span<const uint8_t> payload, uint64_t offset) {
  const std::string where = "chunk 'META' at byte " + std::to_string(offset) + ": ";
  ByteReader r(payload);
  Metadata m;
  m.metres_per_unit = r.Get<float>();
  m.sh_convention = r.Get<uint32_t>();
  m.lmax = r.Get<uint32_t>();
  m.channels = r.Get<uint32_t>();
  const uint32_t mode = r.Get<uint32_t>();
  m.rays = r.Get<uint32_t>();
  m.seed = r.Get<uint64_t>();
  m.ray_offset = r.Get<float>();
  const uint32_t estimator = r.Get<uint32_t>();
  m.budget = r.Get<uint64_t>();
  m.tolerance = r.Get<float>();
  m.cluster_count = r.Get<uint32_t>();
  m.vertex_count = r.Get<uint64_t>();
  m.triangle_count = r.Get<uint64_t>();
  for (float& v : m.bounds_lo) v = r.Get<float>();
  for (float& v : m.bounds_hi) v = r.Get<float>();
  const uint32_t text_size = r.Get<uint32_t>();
  if (r.overrun() || r.remaining() != text_size)
    return Bad(where, "payload of " + std::to_string(payload.size()) + " bytes does not match its fields");
  const auto text = r.GetBytes(text_size);
  m.provenance.assign(text.begin(), text.end());
  if (JsonNestingDepth(m.provenance) > kMaxJsonNesting)
    return Bad(where, "the provenance nests deeper than " + std::to_string(kMaxJsonNesting) + " levels");
  if (m.sh_convention != 1) return Unsupported(where + "SH convention " + std::to_string(m.sh_convention));
  if (m.lmax > uint32_t(kMaxLmax))
    return Bad(where, "lmax " + std::to_string(m.lmax) + " exceeds " + std::to_string(kMaxLmax));
  if (m.channels != 1 && m.channels != 3) return Bad(where, "channels " + std::to_string(m.channels));
  if (mode > 1) return Bad(where, "transfer mode " + std::to_string(mode));
  if (estimator > uint32_t(FileEstimator::kUniform))
    return Bad(where, "estimator " + std::to_string(estimator));
  m.transfer_mode = FileTransferMode(mode);
  m.estimator = FileEstimator(estimator);
  if (!Finite(m.metres_per_unit) || !Finite(m.ray_offset) || !Finite(m.tolerance))
    return Bad(where, "non-finite number");
  for (int i = 0; i < 3; ++i)
    if (!Finite(m.bounds_lo[i]) || !Finite(m.bounds_hi[i]) || m.bounds_lo[i] > m.bounds_hi[i])
      return Bad(where, "invalid bounds");
  if (m.triangle_count > 0 && m.cluster_count == 0) return Bad(where, "triangles but no clusters");
  return m;
}

std::vector<uint8_t> EncodeQuantization(const Quantization& q) {
  ByteWriter w;
  w.Put<uint32_t>(q.position_bits);
  for (float v : q.position_origin) w.Put<float>(v);
  w.Put<float>(q.position_range);
  w.Put<uint32_t>(q.normal_bits);
  w.Put<uint32_t>(q.sh_bits);
  w.Put<uint32_t>(uint32_t(q.sh_min.size()));
  for (size_t i = 0; i < q.sh_min.size(); ++i) {
    w.Put<float>(q.sh_min[i]);
    w.Put<float>(q.sh_step[i]);
  }
  return std::move(w.bytes);
}

Result<Quantization> ParseQuantization(std::span<const uint8_t> payload, uint64_t offset,
                                       const Metadata& meta) {
  const std::string where = "chunk 'QUAN' at byte " + std::to_string(offset) + ": ";
  ByteReader r(payload);
  Quantization q;
  q.position_bits = r.Get<uint32_t>();
  for (float& v : q.position_origin) v = r.Get<float>();
  q.position_range = r.Get<float>();
  q.normal_bits = r.Get<uint32_t>();
  q.sh_bits = r.Get<uint32_t>();
  const uint32_t count = r.Get<uint32_t>();
  if (r.overrun() || count != meta.sh_stride() || r.remaining() != uint64_t(count) * 8)
    return Bad(where,
               "expected " + std::to_string(meta.sh_stride()) + " SH ranges (channels x coefficients)");
  q.sh_min.resize(count);
  q.sh_step.resize(count);
  for (uint32_t i = 0; i < count; ++i) {
    q.sh_min[i] = r.Get<float>();
    q.sh_step[i] = r.Get<float>();
    if (!Finite(q.sh_min[i]) || !Finite(q.sh_step[i]) || q.sh_step[i] < 0)
      return Bad(where, "SH range " + std::to_string(i) + " is not finite and non-negative");
  }
  if (q.position_bits < 1 || q.position_bits > 30)
    return Bad(where, "position bits " + std::to_string(q.position_bits));
  if (q.normal_bits < 1 || q.normal_bits > 30)
    return Bad(where, "normal bits " + std::to_string(q.normal_bits));
  if (q.sh_bits < 1 || q.sh_bits > 16) return Bad(where, "SH bits " + std::to_string(q.sh_bits));
  if (!(q.position_range > 0) || !Finite(q.position_range))
    return Bad(where, "position range must be positive");
  for (float v : q.position_origin)
    if (!Finite(v)) return Bad(where, "non-finite position origin");
  return q;
}

std::vector<uint8_t> EncodeLight(const BakedLight& light) {
  ByteWriter w;
  w.Put<uint32_t>(light.lmax);
  w.Put<uint32_t>(uint32_t(light.centre));
  w.Put<uint32_t>(uint32_t(light.source.size()));
  w.PutBytes({reinterpret_cast<const uint8_t*>(light.source.data()), light.source.size()});
  for (const float v : light.coeffs) w.Put<float>(v);
  return w.bytes;
}

Result<BakedLight> ParseLight(std::span<const uint8_t> payload, uint64_t offset) {
  const std::string where = "chunk 'LGHT' at byte " + std::to_string(offset) + ": ";
  ByteReader r(payload);
  BakedLight light;
  light.lmax = r.Get<uint32_t>();
  const uint32_t centre = r.Get<uint32_t>(), name_bytes = r.Get<uint32_t>();
  if (r.overrun()) return Bad(where, "shorter than its 12-byte head");
  if (light.lmax > 7) return Bad(where, "lmax " + std::to_string(light.lmax) + " (at most 7)");
  if (centre > 2) return Bad(where, "image centre " + std::to_string(centre) + " (0 to 2)");
  light.centre = LightCentre(centre);
  if (name_bytes > kMaxLightSourceBytes)
    return Bad(where, "a source name of " + std::to_string(name_bytes) + " bytes (at most 4096)");
  const size_t count = 3 * size_t(ShCoeffCount(int(light.lmax)));
  if (r.remaining() != name_bytes + 4 * count)
    return Bad(where, "expected " + std::to_string(name_bytes) + " name bytes and " + std::to_string(count) +
                          " coefficients, found " + std::to_string(r.remaining()) + " bytes");
  const std::span<const uint8_t> name = r.GetBytes(name_bytes);
  light.source.assign(name.begin(), name.end());
  light.coeffs.resize(count);
  for (float& v : light.coeffs)
    if (v = r.Get<float>(); !Finite(v)) return Bad(where, "a coefficient is not finite");
  return light;
}

std::vector<uint8_t> EncodeMaterials(const MaterialTable& t) {
  ByteWriter w;
  const auto text = [&](const std::string& s) {
    w.Put<uint32_t>(uint32_t(s.size()));
    w.PutBytes({reinterpret_cast<const uint8_t*>(s.data()), s.size()});
  };
  w.Put<uint32_t>(t.uv_bits);
  w.Put<float>(t.uv_origin[0]);
  w.Put<float>(t.uv_origin[1]);
  w.Put<float>(t.uv_range);
  w.Put<uint32_t>(uint32_t(t.materials.size()));
  for (const FileMaterial& m : t.materials) {
    text(m.name);
    for (float c : m.base_colour) w.Put<float>(c);
    w.Put<int32_t>(m.image);
    w.Put<uint32_t>(m.wrap_s);
    w.Put<uint32_t>(m.wrap_t);
  }
  w.Put<uint32_t>(uint32_t(t.images.size()));
  for (const FileImage& image : t.images) {
    w.Put<uint32_t>(uint32_t(image.kind));
    text(image.name);
    w.Put<uint64_t>(image.bytes.size());
    w.PutBytes(image.bytes);
  }
  return std::move(w.bytes);
}

Result<MaterialTable> ParseMaterials(std::span<const uint8_t> payload, uint64_t offset) {
  const std::string where = "chunk 'MATL' at byte " + std::to_string(offset) + ": ";
  ByteReader r(payload);
  MaterialTable t;
  // A name: at most kMaxNameBytes, inside the payload.
  const auto text = [&](const std::string& at, std::string& out) -> Status {
    const uint32_t n = r.Get<uint32_t>();
    if (r.overrun() || n > kMaxNameBytes || n > r.remaining())
      return Bad(at, "a name of " + std::to_string(n) + " bytes (at most " + std::to_string(kMaxNameBytes) +
                         ", inside the chunk)");
    const auto bytes = r.GetBytes(n);
    out.assign(bytes.begin(), bytes.end());
    return Status::Ok();
  };
  t.uv_bits = r.Get<uint32_t>();
  t.uv_origin[0] = r.Get<float>();
  t.uv_origin[1] = r.Get<float>();
  t.uv_range = r.Get<float>();
  const uint32_t materials = r.Get<uint32_t>();
  if (r.overrun()) return Bad(where, "shorter than its 20-byte head");
  if (t.uv_bits < 1 || t.uv_bits > 30)
    return Bad(where, "texture coordinate bits " + std::to_string(t.uv_bits));
  if (!Finite(t.uv_origin[0]) || !Finite(t.uv_origin[1]) || !(t.uv_range > 0) || !Finite(t.uv_range))
    return Bad(where, "the texture coordinates' grid is not finite and positive");
  // Every material takes at least 28 bytes: the count is bounded by the payload before anything is
  // allocated for it.
  if (materials == 0 || materials > kMaxMaterials || materials > r.remaining() / 28)
    return Bad(where, std::to_string(materials) + " materials (1 to 65535, 28 bytes each at least)");
  t.materials.resize(materials);
  for (uint32_t i = 0; i < materials; ++i) {
    FileMaterial& m = t.materials[i];
    const std::string at = where + "material " + std::to_string(i) + ": ";
    PRT_RETURN_IF_ERROR(text(at, m.name));
    for (float& c : m.base_colour) c = r.Get<float>();
    m.image = r.Get<int32_t>();
    m.wrap_s = r.Get<uint32_t>();
    m.wrap_t = r.Get<uint32_t>();
    if (r.overrun()) return Bad(at, "cut short");
    for (float c : m.base_colour)
      if (!(c >= 0 && c <= 1)) return Bad(at, "a base colour outside [0, 1]");
    if (m.wrap_s > 2 || m.wrap_t > 2)
      return Bad(at,
                 "wrap modes " + std::to_string(m.wrap_s) + ", " + std::to_string(m.wrap_t) + " (0 to 2)");
  }
  const uint32_t images = r.Get<uint32_t>();
  if (r.overrun() || images > materials || images > r.remaining() / 16)
    return Bad(where, std::to_string(images) + " images for " + std::to_string(materials) + " materials");
  t.images.resize(images);
  for (uint32_t i = 0; i < images; ++i) {
    FileImage& image = t.images[i];
    const std::string at = where + "image " + std::to_string(i) + ": ";
    const uint32_t kind = r.Get<uint32_t>();
    if (kind != uint32_t(ImageKind::kPng) && kind != uint32_t(ImageKind::kJpeg))
      return Bad(at, "kind " + std::to_string(kind) + " (1 PNG, 2 JPEG)");
    image.kind = ImageKind(kind);
    PRT_RETURN_IF_ERROR(text(at, image.name));
    const uint64_t bytes = r.Get<uint64_t>();
    if (r.overrun() || bytes > kMaxImageBytes || bytes > r.remaining())
      return Bad(at, std::to_string(bytes) + " bytes (at most 256 MiB, inside the chunk)");
    const auto data = r.GetBytes(size_t(bytes));
    image.bytes.assign(data.begin(), data.end());
    static constexpr uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    const bool png = bytes >= 8 && std::equal(kPng, kPng + 8, data.begin());
    const bool jpeg = bytes >= 3 && data[0] == 0xff && data[1] == 0xd8 && data[2] == 0xff;
    if ((image.kind == ImageKind::kPng && !png) || (image.kind == ImageKind::kJpeg && !jpeg))
      return Bad(
          at, "the bytes are not the " + std::string(png || jpeg ? "kind it says" : "PNG or JPEG it says"));
  }
  if (r.remaining() != 0) return Bad(where, std::to_string(r.remaining()) + " bytes after the last image");
  for (size_t i = 0; i < t.materials.size(); ++i)
    if (t.materials[i].image < -1 || t.materials[i].image >= int32_t(images))
      return Bad(where, "material " + std::to_string(i) + ": image " + std::to_string(t.materials[i].image) +
                            " is not in the table (" + std::to_string(images) + ")");
  return t;
}

std::vector<uint8_t> EncodeGlossy(const GlossyTable& t) {
  ByteWriter w;
  w.Put<uint32_t>(uint32_t(t.brdf));
  w.Put<float>(t.parameter_scale);
  w.Put<uint32_t>(t.clusters);
  w.Put<uint32_t>(t.basis);
  for (uint32_t k = 0; k < t.basis; ++k) {
    w.Put<float>(t.weight_min[k]);
    w.Put<float>(t.weight_step[k]);
  }
  for (float v : t.means) w.Put<float>(v);
  for (float v : t.bases) w.Put<float>(v);
  return std::move(w.bytes);
}

std::vector<uint8_t> EncodeLightmap(const LightmapTable& t) {
  ByteWriter w;
  w.Put<uint32_t>(t.size);
  w.Put<uint32_t>(t.tile);
  w.Put<uint32_t>(t.bits);
  w.Put<uint32_t>(uint32_t(t.codec));
  w.Put<uint32_t>(t.charts);
  w.Put<float>(t.utilisation);
  w.Put<float>(t.stretch);
  w.Put<uint32_t>(uint32_t(t.min.size()));
  for (size_t r = 0; r < t.min.size(); ++r) {
    w.Put<float>(t.min[r]);
    w.Put<float>(t.step[r]);
  }
  w.Put<uint32_t>(uint32_t(t.tiles.size()));
  for (uint32_t k : t.tiles) w.Put<uint32_t>(k);
  return std::move(w.bytes);
}

Result<LightmapTable> ParseLightmap(std::span<const uint8_t> payload, uint64_t offset, const Metadata& meta) {
  const std::string where = "chunk 'LMAP' at byte " + std::to_string(offset) + ": ";
  ByteReader r(payload);
  LightmapTable t;
  t.size = r.Get<uint32_t>();
  t.tile = r.Get<uint32_t>();
  t.bits = r.Get<uint32_t>();
  const uint32_t codec = r.Get<uint32_t>();
  t.charts = r.Get<uint32_t>();
  t.utilisation = r.Get<float>();
  t.stretch = r.Get<float>();
  const uint32_t stride = r.Get<uint32_t>();
  if (r.overrun()) return Bad(where, "shorter than its 32-byte head");
  if (t.size < 1 || t.size > kMaxFileLightmapSize)
    return Bad(where, "a map of " + std::to_string(t.size) + " texels (1 to " +
                          std::to_string(kMaxFileLightmapSize) + ")");
  if (t.tile < kMinTileSize || t.tile > kMaxTileSize || (t.tile & (t.tile - 1)))
    return Bad(where, "tiles of " + std::to_string(t.tile) + " texels (a power of two from 16 to 256)");
  if (t.bits < 1 || t.bits > 16) return Bad(where, std::to_string(t.bits) + "-bit codes (1 to 16)");
  if (codec != uint32_t(TileCodec::kZstdPlanes))
    return Bad(where, "tile codec " + std::to_string(codec) + " (1: zstd-compressed code planes)");
  t.codec = TileCodec(codec);
  if (!Finite(t.utilisation) || !Finite(t.stretch)) return Bad(where, "utilisation or stretch is not finite");
  if (stride != meta.sh_stride())
    return Bad(where, std::to_string(stride) + " ranges; META's lmax and channels make " +
                          std::to_string(meta.sh_stride()));
  t.min.resize(stride);
  t.step.resize(stride);
  for (uint32_t k = 0; k < stride; ++k) {
    t.min[k] = r.Get<float>();
    t.step[k] = r.Get<float>();
    if (!Finite(t.min[k]) || !Finite(t.step[k]) || t.step[k] < 0)
      return Bad(where, "range " + std::to_string(k) + " is not finite with a step >= 0");
  }
  const uint32_t count = r.Get<uint32_t>();
  const uint64_t most = uint64_t(t.tiles_per_row()) * t.tiles_per_row();
  if (r.overrun() || count > most || r.remaining() != 4 * uint64_t(count))
    return Bad(where, "a list of " + std::to_string(count) + " tiles that the " +
                          std::to_string(r.remaining()) + " bytes left do not hold exactly (at most " +
                          std::to_string(most) + " tiles)");
  t.tiles.resize(count);
  for (uint32_t k = 0; k < count; ++k) {
    t.tiles[k] = r.Get<uint32_t>();
    if (t.tiles[k] >= most || (k && t.tiles[k] <= t.tiles[k - 1]))
      return Bad(where, "tile " + std::to_string(k) + " is number " + std::to_string(t.tiles[k]) +
                            " (numbers increase, below " + std::to_string(most) + ")");
  }
  return t;
}

Result<GlossyTable> ParseGlossy(std::span<const uint8_t> payload, uint64_t offset, uint16_t version,
                                const Metadata& meta) {
  const std::string where = "chunk 'GLOS' at byte " + std::to_string(offset) + ": ";
  ByteReader r(payload);
  GlossyTable t;
  if (version != 1 && version != 2) return Bad(where, "version " + std::to_string(version) + " (1 or 2)");
  t.per_channel = version == 2;
  const uint32_t brdf = r.Get<uint32_t>();
  t.parameter_scale = r.Get<float>();
  t.clusters = r.Get<uint32_t>();
  t.basis = r.Get<uint32_t>();
  if (r.overrun()) return Bad(where, "shorter than its 16-byte head");
  if (brdf != uint32_t(FileBrdf::kPhong) && brdf != uint32_t(FileBrdf::kGgx))
    return Bad(where, "BRDF " + std::to_string(brdf) + " (1 Phong, 2 GGX)");
  t.brdf = FileBrdf(brdf);
  const float most_scale = t.brdf == FileBrdf::kGgx ? 1.0f : 1e6f;
  if (!(t.parameter_scale >= 0 && t.parameter_scale <= most_scale))
    return Bad(where,
               "parameter scale outside [0, " + std::string(t.brdf == FileBrdf::kGgx ? "1" : "1e6") + "]");
  if (t.clusters < 1 || t.clusters > kMaxCpcaClusters || t.basis < 1 || t.basis > kMaxCpcaBasis)
    return Bad(where, std::to_string(t.clusters) + " clusters of " + std::to_string(t.basis) +
                          " basis matrices (1 to 65535, 1 to 16)");
  // The payload's exact length follows from the counts, so nothing is allocated before it is known
  // to be there.
  const uint64_t matrix = t.form(int(meta.lmax), int(meta.channels)).floats();
  const uint64_t floats = 2 * uint64_t(t.basis) + uint64_t(t.clusters) * (1 + t.basis) * matrix;
  if (r.remaining() != 4 * floats)
    return Bad(where, std::to_string(r.remaining()) + " bytes after the head; " + std::to_string(t.clusters) +
                          " clusters of " + std::to_string(t.basis) + " basis matrices of " +
                          std::to_string(matrix) + " floats take " + std::to_string(4 * floats));
  t.weight_min.resize(t.basis);
  t.weight_step.resize(t.basis);
  for (uint32_t k = 0; k < t.basis; ++k) {
    t.weight_min[k] = r.Get<float>();
    t.weight_step[k] = r.Get<float>();
    if (!Finite(t.weight_min[k]) || !Finite(t.weight_step[k]) || t.weight_step[k] < 0)
      return Bad(where, "weight range " + std::to_string(k) + " is not finite with a step >= 0");
  }
  t.means.resize(size_t(t.clusters) * matrix);
  t.bases.resize(size_t(t.clusters) * t.basis * matrix);
  for (std::vector<float>* values : {&t.means, &t.bases})
    for (float& v : *values)
      if (v = r.Get<float>(); !Finite(v)) return Bad(where, "a matrix entry is not finite");
  return t;
}

std::vector<uint8_t> EncodeClusterTable(std::span<const ClusterInfo> clusters) {
  ByteWriter w;
  w.Put<uint32_t>(uint32_t(clusters.size()));
  for (const ClusterInfo& c : clusters) {
    w.Put<uint32_t>(c.vertex_count);
    w.Put<uint32_t>(c.triangle_count);
    w.Put<uint32_t>(c.sh_bytes);
    for (float v : c.bounds_lo) w.Put<float>(v);
    for (float v : c.bounds_hi) w.Put<float>(v);
  }
  return std::move(w.bytes);
}

Result<std::vector<ClusterInfo>> ParseClusterTable(std::span<const uint8_t> payload, uint64_t offset,
                                                   const Metadata& meta) {
  const std::string where = "chunk 'CTAB' at byte " + std::to_string(offset) + ": ";
  ByteReader r(payload);
  const uint32_t count = r.Get<uint32_t>();
  if (r.overrun() || count != meta.cluster_count || r.remaining() != uint64_t(count) * kClusterRowSize)
    return Bad(where, "does not hold the " + std::to_string(meta.cluster_count) + " clusters META declares");
  std::vector<ClusterInfo> clusters(count);
  uint64_t vertices = 0, triangles = 0;
  for (uint32_t i = 0; i < count; ++i) {
    ClusterInfo& c = clusters[i];
    c.vertex_count = r.Get<uint32_t>();
    c.triangle_count = r.Get<uint32_t>();
    c.sh_bytes = r.Get<uint32_t>();
    for (float& v : c.bounds_lo) v = r.Get<float>();
    for (float& v : c.bounds_hi) v = r.Get<float>();
    const std::string at = where + "cluster " + std::to_string(i) + ": ";
    if (c.vertex_count < 3 || c.vertex_count > kMaxClusterVertices)
      return Bad(at, std::to_string(c.vertex_count) + " vertices (allowed: 3 to 65535)");
    if (c.triangle_count == 0 || c.triangle_count > 4 * uint64_t(c.vertex_count))
      return Bad(at, std::to_string(c.triangle_count) + " triangles for " + std::to_string(c.vertex_count) +
                         " vertices");
    for (int k = 0; k < 3; ++k)
      if (!Finite(c.bounds_lo[k]) || !Finite(c.bounds_hi[k]) || c.bounds_lo[k] > c.bounds_hi[k])
        return Bad(at, "invalid bounds");
    vertices += c.vertex_count;
    triangles += c.triangle_count;
  }
  if (vertices != meta.vertex_count || triangles != meta.triangle_count)
    return Bad(where, "cluster counts sum to " + std::to_string(vertices) + " vertices and " +
                          std::to_string(triangles) + " triangles; META says " +
                          std::to_string(meta.vertex_count) + " and " + std::to_string(meta.triangle_count));
  return clusters;
}

}  // namespace layout
}  // namespace prt
