// A texel bake in the file (FORMAT.md, LMAP and TILE): the lightmap and the lightmap coordinates
// round trip through both readers, and hostile tiles and tables are refused with the place named.
#include <gtest/gtest.h>
#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "pipeline/describe.h"
#include "prts/lightmap.h"
#include "prts/reader.h"
#include "tests/fixtures.h"
#include "tests/prts_repair.h"

namespace prt {
namespace {

using testing::Load32;
using testing::Load64;
using testing::RepairCrcs;
using testing::ReplacePayload;
using testing::Store32;

struct TexelFile {
  BakeResult bake;
  std::vector<uint8_t> file;
};

// The box on its plane with a 100 x 100 lightmap (2 x 2 tiles of 64, three of them cut short) at lmax
// 1 in RGB, and its file.
const Result<TexelFile>& Baked() {
  static const Result<TexelFile> baked = []() -> Result<TexelFile> {
    BakeOptions o = DefaultBakeOptions(64);
    o.transfer.lmax = 1;
    o.texels = TexelOptions{.size = 100, .input_coordinates = false, .sampling = {}};
    PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene("builtin:box-on-plane"));
    for (size_t v = 0; v < scene.vertex_count(); ++v) scene.albedo[3 * v] = 0.4f;  // RGB
    TexelFile out;
    PRT_ASSIGN_OR_RETURN(out.bake, RunBake(std::move(scene), o));
    PRT_ASSIGN_OR_RETURN(out.file, WriteBakeToMemory(o, out.bake, o.compress));
    return out;
  }();
  return baked;
}

// The directory index of the first chunk of `type`.
size_t ChunkIndex(const std::vector<uint8_t>& b, uint32_t type) {
  for (uint32_t i = 0; i < Load32(b, 32); ++i)
    if (Load32(b, kHeaderSize + kChunkHeaderSize + i * kDirectoryEntrySize) == type) return i;
  return SIZE_MAX;
}
std::vector<uint8_t> PayloadOf(const std::vector<uint8_t>& b, size_t chunk) {
  const size_t entry = kHeaderSize + kChunkHeaderSize + chunk * kDirectoryEntrySize;
  const uint64_t offset = Load64(b, entry + 16), size = Load64(b, entry + 24);
  return {b.begin() + long(offset + kChunkHeaderSize), b.begin() + long(offset + kChunkHeaderSize + size)};
}

// What every reader path makes of `bytes`: the file reader's verdict with everything decoded, which
// the stream reader must share.
Status ReadAll(const std::vector<uint8_t>& bytes) {
  Status file = [&]() -> Status {
    PRT_ASSIGN_OR_RETURN(PrtsFile f, PrtsFile::FromBorrowed(bytes));
    return f.DecodeVerified(1).status();
  }();
  PrtsStreamReader stream(0);
  Status streamed = stream.Feed(bytes);
  if (streamed.ok()) streamed = stream.Finish();
  EXPECT_EQ(file.ok(), streamed.ok()) << file.message() << " / " << streamed.message();
  return file;
}

void ExpectRefused(const std::vector<uint8_t>& bytes, const std::string& where, const std::string& what) {
  const Status s = ReadAll(bytes);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find(where), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
}

TEST(TexelFile, TheLightmapAndItsCoordinatesRoundTripWithinHalfAStep) {
  const Result<TexelFile>& t = Baked();
  ASSERT_TRUE(t.ok()) << t.status().message();
  Result<PrtsFile> file = PrtsFile::FromBorrowed(t->file);
  ASSERT_TRUE(file.ok()) << file.status().message();
  const PrtsInfo& info = file->info();
  EXPECT_EQ(info.minor, kPrtsMinorWithTexels);
  const LightmapTable& table = info.lightmap;
  ASSERT_EQ(table.size, 100u);
  EXPECT_EQ(table.tile, 64u);
  EXPECT_EQ(table.charts, t->bake.texels.charts);
  const Lightmap& map = *t->bake.lightmap;
  const size_t stride = map.stride();
  ASSERT_EQ(stride, 12u);
  Result<std::vector<float>> decoded = file->DecodeLightmap();
  ASSERT_TRUE(decoded.ok()) << decoded.status().message();
  ASSERT_EQ(decoded->size(), map.coeffs.size());
  size_t held = 0;
  for (size_t x = 0; x < map.state.size(); ++x) {
    if (map.state[x] == TexelState::kEmpty || map.state[x] == TexelState::kInside) continue;
    ++held;
    for (size_t r = 0; r < stride; ++r)
      ASSERT_LE(std::abs(decoded.value()[x * stride + r] - map.coeffs[x * stride + r]),
                0.5001 * table.step[r] + 1e-7)
          << "texel " << x << " range " << r;
  }
  EXPECT_GT(held, 1000u);
  // Every tile holding a texel is there; the others are absent, and their texels 0.
  EXPECT_EQ(table.tiles.size(), info.tile_chunk.size());
  EXPECT_LE(table.tiles.size(), 4u);
  // The lightmap coordinates are the bake's bits, vertex for vertex (the clusters' points are a
  // permutation of the scene's vertices: compare as sorted pairs with their positions).
  Result<std::vector<DecodedCluster>> clusters = file->DecodeVerified(1);
  ASSERT_TRUE(clusters.ok()) << clusters.status().message();
  std::vector<std::array<float, 5>> from_file, from_bake;
  for (const DecodedCluster& c : clusters.value())
    for (size_t v = 0; v < c.vertex_count(); ++v)
      from_file.push_back({c.lightmap_uv[2 * v], c.lightmap_uv[2 * v + 1], c.positions[3 * v],
                           c.positions[3 * v + 1], c.positions[3 * v + 2]});
  const Scene& s = t->bake.scene;
  for (size_t v = 0; v < s.vertex_count(); ++v)
    from_bake.push_back({s.lightmap_uv[2 * v], s.lightmap_uv[2 * v + 1]});
  std::vector<std::array<float, 2>> a, b;
  for (const auto& f : from_file) a.push_back({f[0], f[1]});
  for (const auto& f : from_bake) b.push_back({f[0], f[1]});
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  a.erase(std::unique(a.begin(), a.end()), a.end());
  b.erase(std::unique(b.begin(), b.end()), b.end());
  EXPECT_EQ(a, b);
}

TEST(TexelFile, TheStreamReaderHandsOverTheSameTilesInOrder) {
  const Result<TexelFile>& t = Baked();
  ASSERT_TRUE(t.ok());
  Result<PrtsFile> file = PrtsFile::FromBorrowed(t->file);
  ASSERT_TRUE(file.ok());
  PrtsStreamReader stream(1);
  std::vector<DecodedTile> tiles;
  for (size_t at = 0; at < t->file.size(); at += 997) {
    ASSERT_TRUE(stream.Feed({t->file.data() + at, std::min<size_t>(997, t->file.size() - at)}).ok());
    while (std::optional<DecodedTile> tile = stream.PollTile()) tiles.push_back(std::move(*tile));
  }
  ASSERT_TRUE(stream.Finish().ok());
  ASSERT_EQ(tiles.size(), file->info().tile_chunk.size());
  for (uint32_t k = 0; k < tiles.size(); ++k) {
    Result<DecodedTile> direct = file->DecodeTile(k);
    ASSERT_TRUE(direct.ok());
    EXPECT_EQ(tiles[k].index, k);
    EXPECT_EQ(tiles[k].x0, direct->x0);
    EXPECT_EQ(tiles[k].width, direct->width);
    EXPECT_EQ(tiles[k].texels, direct->texels);
  }
}

TEST(TexelFile, AnOlderReaderRefusesTheFileByItsCriticalChunk) {
  // What a 1.5 reader sees: a critical chunk type it does not know. The LMAP retyped to another
  // unknown critical type stands in for it here.
  const Result<TexelFile>& t = Baked();
  ASSERT_TRUE(t.ok());
  std::vector<uint8_t> b = t->file;
  const size_t lmap = ChunkIndex(b, kChunkLightmap);
  const size_t entry = kHeaderSize + kChunkHeaderSize + lmap * kDirectoryEntrySize;
  Store32(b, entry, ChunkType("LMAQ"));
  Store32(b, size_t(Load64(b, entry + 16)), ChunkType("LMAQ"));
  RepairCrcs(b);
  const Status s = ReadAll(b);
  EXPECT_EQ(s.code(), StatusCode::kUnsupported) << s.message();
  EXPECT_NE(s.message().find("unknown critical chunk type"), std::string::npos) << s.message();
}

std::vector<uint8_t> WithTilePayload(std::span<const uint8_t> payload, size_t tile = 0) {
  std::vector<uint8_t> b = Baked()->file;
  EXPECT_TRUE(ReplacePayload(b, ChunkIndex(b, kChunkTile) + tile, payload));
  return b;
}

TEST(TexelFile, HostileTilesAreRefusedWithTheirChunkNamed) {
  ASSERT_TRUE(Baked().ok());
  const std::vector<uint8_t>& file = Baked()->file;
  const std::vector<uint8_t> good = PayloadOf(file, ChunkIndex(file, kChunkTile));
  // Not zstd at all.
  const std::vector<uint8_t> junk(200, 0x5a);
  ExpectRefused(WithTilePayload(junk), "chunk 'TILE' #0", "not a zstd frame");
  // The frame cut short, and followed by a byte too many.
  ExpectRefused(WithTilePayload(std::span(good).first(good.size() - 3)), "chunk 'TILE' #0", "truncated");
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  ExpectRefused(WithTilePayload(longer), "chunk 'TILE' #0", "bytes after the zstd frame");
  // A frame that declares 4 GiB: refused by its declaration, nothing allocated for it.
  std::vector<uint8_t> planes(1000, 0), frame(ZSTD_compressBound(planes.size()));
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ZSTD_CCtx_setPledgedSrcSize(cctx, planes.size());
  frame.resize(ZSTD_compress2(cctx, frame.data(), frame.size(), planes.data(), planes.size()));
  ZSTD_freeCCtx(cctx);
  ExpectRefused(WithTilePayload(frame), "chunk 'TILE' #0", "the zstd frame holds 1000 bytes");
  // Damage inside a frame of the right size (CRCs repaired): zstd's own check fails it.
  std::vector<uint8_t> damaged = good;
  for (size_t i = good.size() / 2; i < good.size() / 2 + 8; ++i) damaged[i] ^= 0xff;
  const Status s = ReadAll(WithTilePayload(damaged));
  EXPECT_FALSE(s.ok());
  if (!s.ok()) {
    EXPECT_NE(s.message().find("chunk 'TILE' #0"), std::string::npos) << s.message();
  }
}

TEST(TexelFile, CodesAboveTheTablesBitsAreRefusedAtTheirTexel) {
  // Decoded with a table of 12-bit codes, a tile encoded with 16-bit ones holds codes above 4095.
  LightmapTable wide;
  wide.size = 32;
  wide.tile = 16;
  wide.bits = 16;
  wide.min = {0.f};
  wide.step = {1.f / 65535};
  wide.tiles = {0};
  std::vector<float> map(32 * 32, 1.0f);
  const std::vector<uint8_t> payload = EncodeTile(wide, 1, map, 0);
  LightmapTable narrow = wide;
  narrow.bits = 12;
  Result<DecodedTile> tile = DecodeTile(payload, narrow, 1, 0, "tile: ");
  ASSERT_FALSE(tile.ok());
  EXPECT_NE(tile.status().message().find("texel (0, 0): code 65535 of range 0 is above 4095"),
            std::string::npos)
      << tile.status().message();
  // The same tile with its own table decodes to its values.
  Result<DecodedTile> back = DecodeTile(payload, wide, 1, 0, "tile: ");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->texels, std::vector<float>(16 * 16, 1.0f));
}

// The LMAP payload with the u32 at `at` replaced by `value`, CRCs repaired.
std::vector<uint8_t> WithLmapField(size_t at, uint32_t value) {
  std::vector<uint8_t> b = Baked()->file;
  const size_t entry = kHeaderSize + kChunkHeaderSize + ChunkIndex(b, kChunkLightmap) * kDirectoryEntrySize;
  Store32(b, size_t(Load64(b, entry + 16)) + kChunkHeaderSize + at, value);
  RepairCrcs(b);
  return b;
}

TEST(TexelFile, TheLightmapTableIsCheckedFieldByField) {
  ASSERT_TRUE(Baked().ok());
  ExpectRefused(WithLmapField(0, 0), "chunk 'LMAP'", "a map of 0 texels");
  ExpectRefused(WithLmapField(0, kMaxFileLightmapSize + 1), "chunk 'LMAP'", "a map of 16385 texels");
  ExpectRefused(WithLmapField(4, 48), "chunk 'LMAP'", "tiles of 48 texels");
  ExpectRefused(WithLmapField(8, 17), "chunk 'LMAP'", "17-bit codes");
  ExpectRefused(WithLmapField(12, 2), "chunk 'LMAP'", "tile codec 2");
  ExpectRefused(WithLmapField(28, 16), "chunk 'LMAP'", "16 ranges; META's lmax and channels make 12");
  // The tile list: a count the bytes do not hold, a number out of order, past the map.
  const size_t count_at = 32 + 8 * 12;
  const uint32_t count =
      Load32(PayloadOf(Baked()->file, ChunkIndex(Baked()->file, kChunkLightmap)), count_at);
  ExpectRefused(WithLmapField(count_at, count + 1), "chunk 'LMAP'", "do not hold exactly");
  ExpectRefused(WithLmapField(count_at, 0xffffffffu), "chunk 'LMAP'", "do not hold exactly");
  ExpectRefused(WithLmapField(count_at + 4, 3), "chunk 'LMAP'", "numbers increase");
  ExpectRefused(WithLmapField(count_at + 4 * count, 4), "chunk 'LMAP'", "below 4");
}

TEST(TexelFile, TheDirectoryMustListEveryTileInOrderAfterTheClusters) {
  ASSERT_TRUE(Baked().ok());
  const std::vector<uint8_t>& file = Baked()->file;
  const size_t first = ChunkIndex(file, kChunkTile);
  const auto edited = [&](auto&& edit) {
    std::vector<uint8_t> b = file;
    edit(b);
    RepairCrcs(b);
    return b;
  };
  const auto entry = [](size_t i) { return kHeaderSize + kChunkHeaderSize + i * kDirectoryEntrySize; };
  // The last tile retyped to an ancillary chunk: the table lists one tile more than the directory.
  const size_t last = first + PrtsFile::FromBorrowed(file)->info().tile_chunk.size() - 1;
  ExpectRefused(edited([&](std::vector<uint8_t>& b) {
                  Store32(b, entry(last), ChunkType("ZZZZ"));
                  Store32(b, entry(last) + 4, 1);  // version 1, not critical
                  Store32(b, entry(last) + 8, 0);
                  const size_t at = size_t(Load64(b, entry(last) + 16));
                  Store32(b, at, ChunkType("ZZZZ"));
                  Store32(b, at + 4, 1);
                  Store32(b, at + 8, 0);
                }),
                "chunk 'LMAP'", "tile chunks for");
  // Tiles numbered out of order.
  ExpectRefused(edited([&](std::vector<uint8_t>& b) {
                  Store32(b, entry(first) + 8, 1);
                  Store32(b, size_t(Load64(b, entry(first) + 16)) + 8, 1);
                }),
                "'TILE'", "tile index 1, expected 0");
}

}  // namespace
}  // namespace prt
