// Decoding a Draco mesh from untrusted bytes without letting the bytes choose the allocation.
// Draco sizes its buffers from counts in the stream (faces, vertices, attributes and their
// components) before it checks them against anything, so a few kilobytes can ask for gigabytes.
// The bounded decoder stops Draco at two points, before those allocations: at the connectivity
// header, whose counts must be the ones the container promises, and after the attribute
// descriptors, which the caller checks. What Draco allocates after that is proportional to the
// promised counts. Used by the .prts codec and by the glTF check in io; it includes Draco's
// headers, so it stays out of the public API.
#pragma once

#include <draco/compression/decode.h>
#include <draco/compression/mesh/mesh_edgebreaker_decoder.h>
#include <draco/compression/mesh/mesh_sequential_decoder.h>
#include <draco/core/varint_decoding.h>
#include <draco/mesh/mesh.h>

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <type_traits>

#include "prts/status.h"

namespace prt::draco_bounds {

// What a Draco mesh stream must declare before Draco may allocate for it.
struct Limits {
  uint32_t faces = 0;   // exactly this many triangles
  uint32_t points = 0;  // exactly this many points (edgebreaker: at most this many encoded vertices)
  uint32_t attribute_connectivities = 0;      // edgebreaker's per-attribute seam tables, at most
  bool allow_metadata = false;                // Draco's metadata block (decoded before any count)
  std::string promised_by = "the container";  // who promised the counts, for the messages
  // Empty if the attributes Draco is about to fill (types and component counts known, no values
  // yet) are acceptable, else why not.
  std::function<std::string(const draco::PointCloud&)> attributes;
};

template <class DracoDecoder>
class BoundedDecoder : public DracoDecoder {
 public:
  explicit BoundedDecoder(const Limits& limits) : limits_(limits) {}
  // Why decoding stopped before Draco allocated, or empty.
  const std::string& refusal() const { return refusal_; }

 protected:
  bool DecodeConnectivity() override {
    // The connectivity head differs between bitstream versions; this is the layout of 2.2.
    if (this->bitstream_version() != DRACO_BITSTREAM_VERSION(2, 2))
      return Refuse("Draco bitstream version " + std::to_string(this->bitstream_version() >> 8) + "." +
                    std::to_string(this->bitstream_version() & 0xff) + " (this reader knows 2.2)");
    draco::DecoderBuffer peek(*this->buffer());
    if constexpr (std::is_same_v<DracoDecoder, draco::MeshSequentialDecoder>) {
      // num_faces, num_points.
      uint32_t faces = 0, points = 0;
      if (!draco::DecodeVarint(&faces, &peek) || !draco::DecodeVarint(&points, &peek))
        return Refuse("truncated Draco connectivity header");
      if (faces != limits_.faces || points != limits_.points) return RefuseCounts(faces, points);
    } else {
      // num_encoded_vertices, num_faces, num_attribute_data, num_encoded_symbols,
      // num_encoded_split_symbols. Edgebreaker splits non-manifold vertices, so its vertices
      // may be fewer than the points they decode to, never more; symbols and splits count faces.
      uint32_t vertices = 0, faces = 0, symbols = 0, splits = 0;
      uint8_t attribute_data = 0;
      if (!draco::DecodeVarint(&vertices, &peek) || !draco::DecodeVarint(&faces, &peek) ||
          !peek.Decode(&attribute_data) || !draco::DecodeVarint(&symbols, &peek) ||
          !draco::DecodeVarint(&splits, &peek))
        return Refuse("truncated Draco connectivity header");
      if (faces != limits_.faces || vertices > limits_.points) return RefuseCounts(faces, vertices);
      if (symbols > faces || splits > symbols || attribute_data > limits_.attribute_connectivities)
        return Refuse("Draco connectivity header declares " + std::to_string(symbols) + " symbols, " +
                      std::to_string(splits) + " splits and " + std::to_string(attribute_data) +
                      " attribute connectivities for " + std::to_string(faces) + " triangles");
    }
    return DracoDecoder::DecodeConnectivity();
  }

  bool DecodeAllAttributes() override {
    const draco::PointCloud& pc = *this->point_cloud();
    if (pc.num_points() != limits_.points) return RefuseCounts(limits_.faces, pc.num_points());
    if (limits_.attributes)
      if (std::string why = limits_.attributes(pc); !why.empty()) return Refuse(why);
    return DracoDecoder::DecodeAllAttributes();
  }

 private:
  bool Refuse(std::string why) {
    refusal_ = std::move(why);
    return false;
  }
  bool RefuseCounts(uint32_t faces, uint32_t vertices) {
    return Refuse("Draco stream declares " + std::to_string(vertices) + " vertices and " +
                  std::to_string(faces) + " triangles; " + limits_.promised_by + " says " +
                  std::to_string(limits_.points) + " and " + std::to_string(limits_.faces));
  }

  const Limits& limits_;
  std::string refusal_;
};

// Decodes `bytes` as a Draco triangle mesh within `limits`, refusing before Draco allocates for
// anything larger. Never throws for any bytes.
inline Result<std::unique_ptr<draco::Mesh>> DecodeMesh(std::span<const uint8_t> bytes, const Limits& limits) {
  draco::DecoderBuffer in;
  in.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  draco::DracoHeader header;
  draco::DecoderBuffer peek(in);
  if (!draco::PointCloudDecoder::DecodeHeader(&peek, &header).ok() ||
      header.encoder_type != draco::TRIANGULAR_MESH)
    return InvalidInput("not a Draco triangle mesh");
  if ((header.flags & METADATA_FLAG_MASK) && !limits.allow_metadata)
    return InvalidInput("Draco stream with metadata, which this container never holds");
  if (header.flags & ~METADATA_FLAG_MASK)
    return InvalidInput("Draco stream with unknown flags " + std::to_string(header.flags));
  const auto decode = [&](auto& decoder) -> Result<std::unique_ptr<draco::Mesh>> {
    auto mesh = std::make_unique<draco::Mesh>();
    const draco::DecoderOptions options;
    draco::Status s;
    try {
      s = decoder.Decode(options, &in, mesh.get());
    } catch (const std::bad_alloc&) {
      return Status(StatusCode::kOutOfMemory, "decoding the Draco mesh needs more memory than there is");
    }
    if (!decoder.refusal().empty()) return InvalidInput(decoder.refusal());
    if (!s.ok()) return InvalidInput(std::string("Draco: ") + s.error_msg());
    return mesh;
  };
  if (header.encoder_method == draco::MESH_SEQUENTIAL_ENCODING) {
    BoundedDecoder<draco::MeshSequentialDecoder> decoder(limits);
    return decode(decoder);
  }
  if (header.encoder_method == draco::MESH_EDGEBREAKER_ENCODING) {
    BoundedDecoder<draco::MeshEdgebreakerDecoder> decoder(limits);
    return decode(decoder);
  }
  return InvalidInput("unknown Draco mesh method " + std::to_string(header.encoder_method));
}

}  // namespace prt::draco_bounds
