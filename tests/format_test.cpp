// The .prts format: CRC, round trip bound to the right vertices, seams, streaming, and rejection
// of damaged files.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <set>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/compress/compress.h"
#include "prts/codec.h"
#include "prts/reader.h"
#include "tests/allocation_probe.h"
#include "tests/fixtures.h"
#include "tests/prts_repair.h"

namespace prt {
namespace {

using testing::Load32;
using testing::Load64;
using testing::RepairCrcs;
using testing::ReplacePayload;
using testing::RewriteDracoCount;
using testing::Store32;
using testing::Store64;

std::span<const uint8_t> Bytes(const char* s) {
  return {reinterpret_cast<const uint8_t*>(s), std::strlen(s)};
}

// Bit-at-a-time CRC-32C: the definition, against which the table-driven one is checked.
uint32_t SlowCrc32c(std::span<const uint8_t> data) {
  uint32_t c = 0xffffffffu;
  for (uint8_t byte : data) {
    c ^= byte;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
  }
  return ~c;
}

TEST(Crc32c, KnownVectors) {
  EXPECT_EQ(Crc32c(Bytes("123456789")), 0xE3069283u);  // the CRC catalogue's check value
  std::vector<uint8_t> zeros(32, 0), ones(32, 0xff), ramp(32);
  for (int i = 0; i < 32; ++i) ramp[i] = uint8_t(i);
  EXPECT_EQ(Crc32c(zeros), 0x8A9136AAu);  // RFC 3720, B.4
  EXPECT_EQ(Crc32c(ones), 0x62A8AB43u);
  EXPECT_EQ(Crc32c(ramp), 0x46DD794Eu);
}

TEST(Crc32c, MatchesBitwiseDefinitionAndChains) {
  std::mt19937 rng(7);
  std::vector<uint8_t> data(1000);
  for (uint8_t& b : data) b = uint8_t(rng());
  for (size_t n : {0, 1, 7, 8, 9, 63, 64, 999, 1000}) {
    const std::span<const uint8_t> part(data.data(), n);
    EXPECT_EQ(Crc32c(part), SlowCrc32c(part)) << n;
  }
  const std::span<const uint8_t> all(data);
  EXPECT_EQ(Crc32c(all.subspan(333), Crc32c(all.first(333))), Crc32c(all));
}

struct Baked {
  BakeResult bake;
  std::vector<uint8_t> file;
  Quantization quant;
};

Result<Baked> BakeToMemory(const std::string& source, size_t budget, uint32_t cluster_vertices, bool colour,
                           uint32_t sh_bits = 10) {
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene(source));
  if (colour)
    for (size_t v = 0; v < scene.vertex_count(); ++v) {
      scene.albedo[3 * v] = 0.9f;
      scene.albedo[3 * v + 1] = 0.2f + 0.6f * float(v % 7) / 7;
      scene.albedo[3 * v + 2] = 0.1f;
    }
  const BakeOptions options = DefaultBakeOptions(64, budget);
  Baked out;
  PRT_ASSIGN_OR_RETURN(out.bake, RunBake(std::move(scene), options));
  CompressOptions c;
  c.cluster_vertices = cluster_vertices;
  c.sh_bits = sh_bits;
  out.quant = MakeQuantization(out.bake.scene, out.bake.transfer, c);
  PRT_ASSIGN_OR_RETURN(out.file, WritePrtsToMemory(out.bake.scene, out.bake.transfer,
                                                   DescribeMetadata(options, out.bake), c, "{\"stats\":1}"));
  return out;
}

// The fixture file every damage test starts from: a refined box on a plane in several clusters.
const Result<Baked>& SmallFile() {
  static const Result<Baked> baked = BakeToMemory("builtin:box-on-plane", 600, 128, false);
  return baked;
}

// Binds `name` to the bake `expr` made, or fails the test with its error.
#define ASSERT_BAKED(name, expr)                                       \
  const Result<Baked>& name##_result = (expr);                         \
  ASSERT_TRUE(name##_result.ok()) << name##_result.status().message(); \
  const Baked& name = name##_result.value()

// Binds each decoded vertex to the original vertex it came from using only geometry (position
// within the grid's bound, the closest normal), then checks SH and albedo against that vertex.
// Fills, per cluster and decoded vertex, the original id.
void CheckBoundToOriginals(const Baked& b, const std::vector<DecodedCluster>& clusters,
                           std::vector<std::vector<uint32_t>>& bound) {
  const Scene& s = b.bake.scene;
  const Transfer& t = b.bake.transfer;
  const Quantization& q = b.quant;
  const double step = q.position_step();
  const auto cell = [&](const float* p) {
    std::array<int64_t, 3> c;
    for (int a = 0; a < 3; ++a) c[a] = std::llround((double(p[a]) - q.position_origin[a]) / step);
    return c;
  };
  std::map<std::array<int64_t, 3>, std::vector<uint32_t>> grid;
  for (uint32_t v = 0; v < s.vertex_count(); ++v) grid[cell(&s.positions[3 * v])].push_back(v);
  const size_t stride = t.stride();
  for (const DecodedCluster& c : clusters) {
    bound.emplace_back(c.vertex_count());
    for (size_t p = 0; p < c.vertex_count(); ++p) {
      const std::array<int64_t, 3> home = cell(&c.positions[3 * p]);
      std::vector<uint32_t> near;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = grid.find({home[0] + dx, home[1] + dy, home[2] + dz});
            if (it == grid.end()) continue;
            for (uint32_t v : it->second) {
              bool close = true;
              for (int a = 0; a < 3; ++a)
                close &= std::abs(double(c.positions[3 * p + a]) - s.positions[3 * v + a]) <=
                         step / 2 + 1e-6 * step;
              if (close) near.push_back(v);
            }
          }
      ASSERT_FALSE(near.empty()) << "decoded vertex " << p << " of cluster " << c.index
                                 << " is off every original";
      uint32_t best = near[0];
      double best_dot = -2;
      int ties = 0;
      for (uint32_t v : near) {
        double dot = 0;
        for (int a = 0; a < 3; ++a) dot += double(c.normals[3 * p + a]) * s.normals[3 * v + a];
        if (dot > best_dot + 1e-9)
          best = v, best_dot = dot, ties = 1;
        else if (std::abs(dot - best_dot) <= 1e-9)
          ++ties;
      }
      ASSERT_EQ(ties, 1) << "two originals share position and normal";
      EXPECT_GT(best_dot, std::cos(1.0 * M_PI / 180)) << "normal off by more than 1 degree";
      for (size_t r = 0; r < stride; ++r)
        EXPECT_LE(std::abs(c.sh[stride * p + r] - t.vertex(best)[r]), q.sh_step[r] / 2 * 1.001 + 1e-7)
            << "coefficient " << r << " of decoded vertex " << p;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(c.albedo[3 * p + k], s.albedo[3 * best + k], 0.6 / 65535);
      bound.back()[p] = best;
    }
  }
}

std::array<uint32_t, 3> Canonical(uint32_t a, uint32_t b, uint32_t c) {
  // Rotate so the smallest id leads; orientation is kept.
  if (b < a && b < c) return {b, c, a};
  if (c < a && c < b) return {c, a, b};
  return {a, b, c};
}

void CheckRoundTrip(const Baked& b) {
  Result<PrtsFile> file = PrtsFile::FromMemory(b.file);
  ASSERT_TRUE(file.ok()) << file.status().message();
  Result<std::vector<DecodedCluster>> clusters = file->DecodeAll(2);
  ASSERT_TRUE(clusters.ok()) << clusters.status().message();
  std::vector<std::vector<uint32_t>> bound;
  CheckBoundToOriginals(b, clusters.value(), bound);
  if (::testing::Test::HasFatalFailure()) return;

  // Every original triangle comes back exactly once, with its orientation.
  std::multiset<std::array<uint32_t, 3>> original, decoded;
  const Scene& s = b.bake.scene;
  for (size_t t = 0; t < s.triangle_count(); ++t)
    original.insert(Canonical(s.triangles[3 * t], s.triangles[3 * t + 1], s.triangles[3 * t + 2]));
  std::map<uint32_t, std::pair<size_t, size_t>> first_copy;
  for (const DecodedCluster& c : clusters.value()) {
    for (size_t t = 0; t < c.triangle_count(); ++t) {
      const auto& id = bound[c.index];
      decoded.insert(
          Canonical(id[c.triangles[3 * t]], id[c.triangles[3 * t + 1]], id[c.triangles[3 * t + 2]]));
    }
    // Seam copies of one original vertex decode to identical bits in every cluster.
    for (size_t v = 0; v < c.vertex_count(); ++v) {
      const auto [it, fresh] = first_copy.emplace(bound[c.index][v], std::pair{size_t(c.index), v});
      if (fresh) continue;
      const DecodedCluster& o = clusters.value()[it->second.first];
      const size_t w = it->second.second, stride = b.bake.transfer.stride();
      EXPECT_EQ(std::memcmp(&c.positions[3 * v], &o.positions[3 * w], 12), 0) << "seam position differs";
      EXPECT_EQ(std::memcmp(&c.normals[3 * v], &o.normals[3 * w], 12), 0) << "seam normal differs";
      EXPECT_EQ(std::memcmp(&c.sh[stride * v], &o.sh[stride * w], 4 * stride), 0) << "seam SH differs";
    }
  }
  EXPECT_EQ(original, decoded);
  EXPECT_EQ(first_copy.size(), s.vertex_count()) << "every vertex is in some cluster";
}

TEST(PrtsRoundTrip, RefinedGreyBakeInManyClusters) {
  ASSERT_BAKED(b, SmallFile());
  Result<PrtsFile> file = PrtsFile::FromMemory(b.file);
  ASSERT_TRUE(file.ok());
  EXPECT_GT(file->info().clusters.size(), 3u);
  EXPECT_EQ(file->info().meta.channels, 1u);
  EXPECT_EQ(file->info().stats_json, "{\"stats\":1}");
  CheckRoundTrip(b);
}

TEST(PrtsRoundTrip, RgbBakeWith16BitSh) {
  ASSERT_BAKED(b, BakeToMemory("builtin:sphere-on-plane", 2000, 300, true, 16));
  CheckRoundTrip(b);
}

TEST(PrtsRoundTrip, EightBitShStaysWithinItsBound) {
  ASSERT_BAKED(b, BakeToMemory("builtin:box-on-plane", 0, 65535, true, 8));
  CheckRoundTrip(b);
}

TEST(PrtsRoundTrip, SameBytesForAnyThreadCount) {
  std::vector<uint8_t> files[2];
  for (int threads : {1, 2}) {
    tbb::task_arena arena(threads);
    ASSERT_BAKED(b, arena.execute([&] { return BakeToMemory("builtin:box-on-plane", 1500, 200, true); }));
    files[threads - 1] = b.file;
  }
  EXPECT_EQ(files[0], files[1]);
}

TEST(PrtsRoundTrip, QuantizeShIsWithinHalfAStep) {
  Quantization q;
  const std::vector<float> values = {-0.3f, 0.7f, 0.1f, 0.2f};  // one range over 4 vertices
  FitShQuantization(values, 1, 10, q);
  for (float v : values) {
    const uint32_t code = QuantizeSh(q, 0, v);
    EXPECT_LE(code, 1023u);
    EXPECT_LE(std::abs(q.sh_min[0] + float(code) * q.sh_step[0] - v), q.sh_step[0] / 2 * 1.001);
  }
  EXPECT_EQ(QuantizeSh(q, 0, -0.3f), 0u);
  EXPECT_EQ(QuantizeSh(q, 0, 0.7f), 1023u);
}

// `count` bow ties (two triangles sharing only a vertex, five vertices each): every shared vertex is
// non-manifold, and Draco's edgebreaker splits it in two.
struct BowTies {
  std::vector<float> positions, normals, albedo, sh;
  std::vector<uint32_t> triangles;
  explicit BowTies(uint32_t count) {
    for (uint32_t i = 0; i < count; ++i) {
      const float x = float(i % 256), z = float(i / 256);
      const float corners[5][2] = {{0, 0}, {0.4f, 0.1f}, {0.4f, 0.4f}, {-0.4f, -0.1f}, {-0.4f, -0.4f}};
      for (const auto& c : corners) {
        positions.insert(positions.end(), {x + c[0], 0, z + c[1]});
        normals.insert(normals.end(), {0, 1, 0});
        albedo.insert(albedo.end(), {0.5f, 0.5f, 0.5f});
        sh.push_back(float(i % 97) / 97);
      }
      const uint32_t a = 5 * i;
      triangles.insert(triangles.end(), {a, a + 2, a + 1, a, a + 4, a + 3});
    }
  }
  ClusterGeometry Geometry() const {
    return {positions, normals, albedo, triangles, sh, {}, {}, {}, {}, {}, {}};
  }
};

// META and QUAN for bow ties: one grey coefficient, a grid over the strip, SH ranges fitted to `ties`.
struct BowTieCodec {
  Metadata meta;
  Quantization quant;
  explicit BowTieCodec(const BowTies& ties) {
    meta.lmax = 0;
    meta.channels = 1;
    quant.position_origin[0] = quant.position_origin[2] = -1;
    quant.position_range = 260;
    FitShQuantization(ties.sh, 1, 10, quant);
  }
};

TEST(PrtsCodec, NonManifoldVerticesNeverPushAClusterPast65535) {
  const BowTies small(100);
  const BowTieCodec codec(small);
  const Metadata& meta = codec.meta;
  const Quantization& q = codec.quant;
  Result<EncodedCluster> split = EncodeCluster(small.Geometry(), meta, q);
  ASSERT_TRUE(split.ok());
  EXPECT_EQ(split->info.vertex_count, 600u) << "edgebreaker splits each shared vertex";
  const BowTies full(13107);  // 65535 vertices: edgebreaker would decode 78642
  Result<EncodedCluster> e = EncodeCluster(full.Geometry(), meta, q);
  ASSERT_TRUE(e.ok()) << e.status().message();
  EXPECT_EQ(e->info.vertex_count, 65535u);
  Result<DecodedCluster> d = DecodeCluster(e->bytes, meta, q, e->info, 0, "");
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->triangle_count(), 2u * 13107u);
}

// Measuring the SH bytes encodes the mesh without SH beside it: the payload and the rest of the
// table row stay the same, and the measured share is some but not all of the payload.
TEST(PrtsCodec, MeasuringShBytesLeavesThePayloadAlone) {
  const BowTies ties(300);
  const BowTieCodec codec(ties);
  Result<EncodedCluster> plain = EncodeCluster(ties.Geometry(), codec.meta, codec.quant);
  Result<EncodedCluster> measured = EncodeCluster(ties.Geometry(), codec.meta, codec.quant, true);
  ASSERT_TRUE(plain.ok() && measured.ok());
  EXPECT_EQ(plain->bytes, measured->bytes);
  EXPECT_EQ(plain->info.sh_bytes, 0u) << "0: not measured";
  EXPECT_GT(measured->info.sh_bytes, 0u);
  EXPECT_LT(measured->info.sh_bytes, measured->bytes.size());
  EXPECT_EQ(plain->info.vertex_count, measured->info.vertex_count);
  EXPECT_EQ(plain->info.triangle_count, measured->info.triangle_count);
}

std::vector<DecodedCluster> DecodeAllOrDie(const std::vector<uint8_t>& bytes) {
  Result<PrtsFile> file = PrtsFile::FromBorrowed(bytes);
  EXPECT_TRUE(file.ok());
  Result<std::vector<DecodedCluster>> all = file->DecodeAll(1);
  EXPECT_TRUE(all.ok());
  return std::move(all).value();
}

void ExpectSame(const DecodedCluster& a, const DecodedCluster& b) {
  EXPECT_EQ(a.index, b.index);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.albedo, b.albedo);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.sh, b.sh);
}

TEST(PrtsStream, AnySliceSizeYieldsTheSameClustersInOrder) {
  ASSERT_BAKED(b, SmallFile());
  const std::vector<DecodedCluster> expected = DecodeAllOrDie(b.file);
  for (unsigned threads : {0u, 2u})
    for (size_t slice : {size_t(1), size_t(13), size_t(4096), b.file.size()}) {
      PrtsStreamReader reader(threads);
      std::vector<DecodedCluster> got;
      for (size_t at = 0; at < b.file.size(); at += slice) {
        const size_t n = std::min(slice, b.file.size() - at);
        ASSERT_TRUE(reader.Feed({b.file.data() + at, n}).ok());
        for (;;) {  // take whatever is ready without blocking
          Result<std::optional<DecodedCluster>> next = reader.Poll();
          ASSERT_TRUE(next.ok()) << next.status().message();
          if (!next.value()) break;
          got.push_back(std::move(*next.value()));
        }
      }
      ASSERT_TRUE(reader.Finish().ok());
      for (;;) {
        Result<std::optional<DecodedCluster>> next = reader.Next();
        ASSERT_TRUE(next.ok());
        if (!next.value()) break;
        got.push_back(std::move(*next.value()));
      }
      EXPECT_TRUE(reader.done());
      ASSERT_NE(reader.info(), nullptr);
      ASSERT_EQ(got.size(), expected.size()) << "slice " << slice;
      for (size_t i = 0; i < got.size(); ++i) ExpectSame(got[i], expected[i]);
    }
}

// One slice holding the whole of a file of many small chunks (over 150 clusters of at most 64 vertices):
// the reader parses them all from that one buffer and yields every cluster, the same as the
// whole-file reader, also when the slice boundaries fall one byte into each chunk.
TEST(PrtsStream, OneLargeSliceOfManySmallChunks) {
  ASSERT_BAKED(b, BakeToMemory("builtin:sphere", 12000, kMinClusterVertices, false));
  Result<PrtsFile> file = PrtsFile::FromBorrowed(b.file);
  ASSERT_TRUE(file.ok()) << file.status().message();
  ASSERT_GT(file->info().clusters.size(), 150u);
  const std::vector<DecodedCluster> expected = DecodeAllOrDie(b.file);
  // The whole file at once, then: the first chunk's offset + 1 bytes, and the rest in one slice.
  for (const size_t first_slice : {b.file.size(), size_t(file->info().chunks[1].offset + 1)}) {
    PrtsStreamReader reader(0);
    ASSERT_TRUE(reader.Feed({b.file.data(), first_slice}).ok());
    if (first_slice < b.file.size()) {
      ASSERT_TRUE(reader.Feed({b.file.data() + first_slice, b.file.size() - first_slice}).ok());
    }
    ASSERT_TRUE(reader.Finish().ok());
    std::vector<DecodedCluster> got;
    for (;;) {
      Result<std::optional<DecodedCluster>> next = reader.Next();
      ASSERT_TRUE(next.ok()) << next.status().message();
      if (!next.value()) break;
      got.push_back(std::move(*next.value()));
    }
    ASSERT_EQ(got.size(), expected.size());
    for (size_t i = 0; i < got.size(); ++i) ExpectSame(got[i], expected[i]);
  }
}

// Using the value of a failed Result is a programming error that ends the process, saying so.
TEST(StatusDeathTest, TheValueOfAFailedResultEndsTheProcess) {
  EXPECT_DEATH((void)Result<int>(InvalidInput("no value here")).value(),
               "value of a failed Result was used: no value here");
}

TEST(PrtsStream, ClustersArriveBeforeTheEndOfTheFile) {
  ASSERT_BAKED(b, SmallFile());
  Result<PrtsFile> file = PrtsFile::FromBorrowed(b.file);
  ASSERT_TRUE(file.ok());
  const ChunkEntry& first = file->info().chunks[file->info().cluster_chunk[0]];
  PrtsStreamReader reader(0);
  // Exactly the bytes up to the end of cluster 0's chunk: cluster 0 is out, cluster 1 is not.
  ASSERT_TRUE(
      reader.Feed({b.file.data(), first.offset + kChunkHeaderSize + ((first.size + 15) / 16) * 16}).ok());
  Result<std::optional<DecodedCluster>> c0 = reader.Poll();
  ASSERT_TRUE(c0.ok());
  ASSERT_TRUE(c0.value().has_value());
  EXPECT_EQ(c0.value()->index, 0u);
  Result<std::optional<DecodedCluster>> c1 = reader.Poll();
  ASSERT_TRUE(c1.ok());
  EXPECT_FALSE(c1.value().has_value());
  EXPECT_FALSE(reader.Finish().ok()) << "the rest never came";
}

// ---- damaged files ----------------------------------------------------------------------------

// Every reader path: whole-file open + full check + decode, and the stream reader.
Status ReadEverything(const std::vector<uint8_t>& bytes) {
  Status whole;
  Result<PrtsFile> file = PrtsFile::FromBorrowed(bytes);
  if (!file.ok()) {
    whole = file.status();
  } else {
    for (size_t i = 0; i < file->info().chunks.size() && whole.ok(); ++i) whole = file->CheckChunk(i);
    if (whole.ok()) {
      Result<std::vector<DecodedCluster>> all = file->DecodeAll(1);
      if (!all.ok()) whole = all.status();
    }
  }
  PrtsStreamReader reader(0);
  Status streamed = reader.Feed(bytes);
  if (streamed.ok()) streamed = reader.Finish();
  while (streamed.ok()) {
    Result<std::optional<DecodedCluster>> next = reader.Next();
    if (!next.ok())
      streamed = next.status();
    else if (!next.value())
      break;
  }
  EXPECT_EQ(whole.ok(), streamed.ok())
      << "the two readers disagree: " << whole.message() << " / " << streamed.message();
  return whole;
}

TEST(PrtsDamage, TheIntactFileReads) {
  ASSERT_BAKED(small, SmallFile());
  EXPECT_TRUE(ReadEverything(small.file).ok());
}

TEST(PrtsDamage, EveryPrefixIsRejected) {
  ASSERT_BAKED(small, SmallFile());
  const std::vector<uint8_t>& full = small.file;
  for (size_t n = 0; n < full.size(); ++n) {
    const std::vector<uint8_t> prefix(full.begin(), full.begin() + std::ptrdiff_t(n));
    const Status s = ReadEverything(prefix);
    ASSERT_FALSE(s.ok()) << "prefix of " << n << " bytes accepted";
    ASSERT_EQ(s.code(), StatusCode::kInvalidInput) << s.message();
  }
}

TEST(PrtsDamage, EverySingleBitFlipIsRejected) {
  ASSERT_BAKED(small, SmallFile());
  // Every byte is under a CRC or must be zero padding, so no single flipped bit goes unnoticed.
  const std::vector<uint8_t>& full = small.file;
  std::mt19937 rng(42);
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<uint8_t> bytes = full;
    const size_t at = rng() % bytes.size();
    bytes[at] ^= uint8_t(1u << (rng() % 8));
    const Status s = ReadEverything(bytes);
    ASSERT_FALSE(s.ok()) << "flip at byte " << at << " accepted";
  }
}

TEST(PrtsDamage, BehindRepairedCrcsBothReadersGiveTheSameVerdict) {
  ASSERT_BAKED(small, SmallFile());
  // Overwrite a few bytes and repair every CRC, so the damage reaches the checks behind them.
  // Much of it is legal (a changed SH range, provenance text, Draco residuals); what matters is a
  // clean verdict, the same from both readers (checked in ReadEverything), and no UB in the
  // sanitizer build and the fuzzer, which run the same paths.
  const std::vector<uint8_t>& full = small.file;
  std::mt19937 rng(3);
  int rejected = 0;
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<uint8_t> bytes = full;
    for (int k = 0; k < 4; ++k) bytes[rng() % bytes.size()] = uint8_t(rng());
    RepairCrcs(bytes);
    rejected += !ReadEverything(bytes).ok();
  }
  EXPECT_GT(rejected, 100);
}

std::vector<uint8_t> Edited(const Baked& small, const std::function<void(std::vector<uint8_t>&)>& edit) {
  std::vector<uint8_t> bytes = small.file;
  edit(bytes);
  RepairCrcs(bytes);
  return bytes;
}

// Byte offset of directory entry i.
size_t Entry(size_t i) { return kHeaderSize + kChunkHeaderSize + i * kDirectoryEntrySize; }

void ExpectRejected(const std::vector<uint8_t>& bytes, StatusCode code, const std::string& words) {
  const Status s = ReadEverything(bytes);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), code) << s.message();
  EXPECT_NE(s.message().find(words), std::string::npos) << s.message();
}

TEST(PrtsDamage, WrongMagic) {
  ASSERT_BAKED(small, SmallFile());
  std::vector<uint8_t> bytes = small.file;
  bytes[0] = 'X';
  ExpectRejected(bytes, StatusCode::kInvalidInput, "not a .prts file");
}

TEST(PrtsDamage, TextModeLineEndings) {
  ASSERT_BAKED(small, SmallFile());
  std::vector<uint8_t> bytes = small.file;
  bytes.erase(bytes.begin() + 4);  // CR LF -> LF
  ExpectRejected(bytes, StatusCode::kInvalidInput, "text-mode");
}

TEST(PrtsDamage, NewerMajorVersionIsUnsupported) {
  ASSERT_BAKED(small, SmallFile());
  ExpectRejected(Edited(small, [](auto& b) { b[8] = 2; }), StatusCode::kUnsupported, "major version 2");
}

TEST(PrtsDamage, NewerMinorVersionReads) {
  ASSERT_BAKED(small, SmallFile());
  EXPECT_TRUE(ReadEverything(Edited(small, [](auto& b) { b[10] = 9; })).ok());
}

size_t StatEntry(const Baked& small) {
  Result<PrtsFile> f = PrtsFile::FromBorrowed(small.file);
  return f.ok() ? f->info().chunks.size() - 1 : 0;  // written last
}

// The fixture with its STAT chunk (written last) given another type and flags, in its directory
// entry and its chunk header alike, CRCs repaired.
std::vector<uint8_t> WithStatRetyped(const Baked& small, uint32_t type, uint8_t flags) {
  const size_t i = StatEntry(small);
  return Edited(small, [&](auto& b) {
    const uint64_t at = Load64(b, Entry(i) + 16);
    for (size_t where : {Entry(i), size_t(at)}) {
      Store32(b, where, type);
      b[where + 6] = flags;
    }
  });
}

TEST(PrtsDamage, UnknownCriticalChunkIsUnsupported) {
  ASSERT_BAKED(small, SmallFile());
  ExpectRejected(WithStatRetyped(small, ChunkType("ZZZZ"), kChunkCritical), StatusCode::kUnsupported,
                 "unknown critical chunk");
}

TEST(PrtsDamage, ABounceChunkOfTheWrongSizeIsRefused) {
  ASSERT_BAKED(small, SmallFile());
  // An ancillary chunk this reader knows, so its payload must be one u32.
  ExpectRejected(WithStatRetyped(small, kChunkBounces, 0), StatusCode::kInvalidInput,
                 "must hold one u32, the bounce count");
}

// The fixture with an LGHT chunk in place of its STAT: `payload`, CRCs repaired.
std::vector<uint8_t> WithLightPayload(const Baked& small, std::span<const uint8_t> payload) {
  std::vector<uint8_t> b = WithStatRetyped(small, kChunkLight, 0);
  EXPECT_TRUE(ReplacePayload(b, StatEntry(small), payload));
  return b;
}

std::vector<uint8_t> LightBytes(uint32_t lmax, uint32_t centre, const std::string& name, size_t floats,
                                float value = 0.5f) {
  std::vector<uint8_t> out(12 + name.size() + 4 * floats);
  const uint32_t head[3] = {lmax, centre, uint32_t(name.size())};
  std::memcpy(out.data(), head, 12);
  std::memcpy(out.data() + 12, name.data(), name.size());
  for (size_t i = 0; i < floats; ++i) std::memcpy(out.data() + 12 + name.size() + 4 * i, &value, 4);
  return out;
}

TEST(PrtsDamage, ALightChunkIsCheckedFieldByField) {
  ASSERT_BAKED(small, SmallFile());
  EXPECT_TRUE(ReadEverything(WithLightPayload(small, LightBytes(1, 1, "sky", 12))).ok());
  ExpectRejected(WithLightPayload(small, LightBytes(1, 1, "sky", 11)), StatusCode::kInvalidInput,
                 "expected 3 name bytes and 12 coefficients");
  ExpectRejected(WithLightPayload(small, LightBytes(8, 1, "sky", 243)), StatusCode::kInvalidInput, "lmax 8");
  ExpectRejected(WithLightPayload(small, LightBytes(0, 3, "sky", 3)), StatusCode::kInvalidInput,
                 "image centre 3");
  ExpectRejected(WithLightPayload(small, LightBytes(0, 0, std::string(5000, 'a'), 3)),
                 StatusCode::kInvalidInput, "a source name of 5000 bytes");
  ExpectRejected(WithLightPayload(small, LightBytes(0, 0, "sky", 3, std::nanf(""))),
                 StatusCode::kInvalidInput, "not finite");
  std::vector<uint8_t> lying = LightBytes(0, 0, "sky", 3);
  Store32(lying, 8, 0xfffffff0u);  // a name longer than the chunk
  ExpectRejected(WithLightPayload(small, lying), StatusCode::kInvalidInput, "source name");
  ExpectRejected(WithLightPayload(small, std::vector<uint8_t>(7)), StatusCode::kInvalidInput, "12-byte head");
}

// The light a bake was lit by comes back from the file as written, and the stream reader sees it.
TEST(PrtsLight, TheBakesLightRoundTrips) {
  Result<Scene> scene = LoadScene("builtin:box-on-plane");
  ASSERT_TRUE(scene.ok());
  BakeOptions o = DefaultBakeOptions(32);
  o.environment = ProceduralSky();
  o.source.env = "sky";
  Result<BakeResult> bake = RunBake(std::move(scene).value(), o);
  ASSERT_TRUE(bake.ok()) << bake.status().message();
  Result<std::vector<uint8_t>> bytes = WriteBakeToMemory(o, bake.value(), o.compress);
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  Result<PrtsFile> file = PrtsFile::FromMemory(bytes.value());
  ASSERT_TRUE(file.ok()) << file.status().message();
  ASSERT_TRUE(file->info().light.has_value());
  const BakedLight& l = *file->info().light;
  EXPECT_EQ(l.source, "sky");
  EXPECT_EQ(l.centre, LightCentre::kNone);
  EXPECT_EQ(int(l.lmax), bake->light.lmax);
  EXPECT_EQ(l.coeffs, bake->light.coeffs);
  EXPECT_EQ(file->info().minor, 2);
  PrtsStreamReader stream(0);
  ASSERT_TRUE(stream.Feed(bytes.value()).ok());
  ASSERT_TRUE(stream.Finish().ok());
  ASSERT_NE(stream.info(), nullptr);
  ASSERT_TRUE(stream.info()->light.has_value());
  EXPECT_EQ(stream.info()->light->coeffs, l.coeffs);
}

// A lit bake: LGHT then STAT (written last).
const Result<std::vector<uint8_t>>& LitFile() {
  static const Result<std::vector<uint8_t>> bytes = []() -> Result<std::vector<uint8_t>> {
    PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene("builtin:box-on-plane"));
    BakeOptions o = DefaultBakeOptions(16);
    o.environment = ProceduralSky();
    o.source.env = "sky";
    PRT_ASSIGN_OR_RETURN(BakeResult bake, RunBake(std::move(scene), o));
    return WriteBakeToMemory(o, bake, o.compress);
  }();
  return bytes;
}

TEST(PrtsDamage, AnAncillaryChunkTheReaderKnowsAppearsOnce) {
  const Result<std::vector<uint8_t>>& lit = LitFile();
  ASSERT_TRUE(lit.ok()) << lit.status().message();
  std::vector<uint8_t> b = lit.value();
  const size_t last = Load32(b, 32) - 1;
  ASSERT_EQ(Load32(b, Entry(last - 1)), kChunkLight);
  for (size_t where : {Entry(last), size_t(Load64(b, Entry(last) + 16))}) {
    Store32(b, where, kChunkLight);
    b[where + 6] = 0;
  }
  RepairCrcs(b);
  ExpectRejected(b, StatusCode::kInvalidInput, "a second 'LGHT' chunk");
}

TEST(PrtsDamage, OnlyGeometryAndTileChunksCarryAnIndex) {
  ASSERT_BAKED(small, SmallFile());
  ExpectRejected(Edited(small, [&](auto& b) { Store32(b, Entry(StatEntry(small)) + 8, 7); }),
                 StatusCode::kInvalidInput, "index 7 (only geometry and tile chunks carry one");
}

TEST(PrtsDamage, ABounceCountPastTheLimitIsRefused) {
  ASSERT_BAKED(small, SmallFile());
  const auto with_count = [&](uint32_t count) {
    std::vector<uint8_t> b = WithStatRetyped(small, kChunkBounces, 0);
    uint8_t payload[4];
    std::memcpy(payload, &count, 4);
    EXPECT_TRUE(ReplacePayload(b, StatEntry(small), payload));
    return b;
  };
  EXPECT_TRUE(ReadEverything(with_count(kMaxBounceCount)).ok());
  ExpectRejected(with_count(kMaxBounceCount + 1), StatusCode::kInvalidInput, "17 bounces (at most 16)");
  ExpectRejected(with_count(0xffffffffu), StatusCode::kInvalidInput, "4294967295 bounces");
}

std::vector<uint8_t> Nested(size_t depth) {
  const std::string open = "{\"k\":[", close = "]}";
  std::string text;
  for (size_t i = 0; i < depth / 2; ++i) text += open;
  text += "\"]}[\\\"{\"";  // brackets in a string, with an escaped quote, do not nest
  for (size_t i = 0; i < depth / 2; ++i) text += close;
  return {text.begin(), text.end()};
}

TEST(PrtsDamage, JsonNestingIsBoundedInEveryChunkThatHoldsIt) {
  const std::vector<uint8_t> ten = Nested(10);
  EXPECT_EQ(JsonNestingDepth({reinterpret_cast<const char*>(ten.data()), ten.size()}), 10u);
  EXPECT_EQ(JsonNestingDepth("[\"[[[\\\"[[\", {}]"), 2u);
  ASSERT_BAKED(small, SmallFile());
  const auto with_stats = [&](const std::vector<uint8_t>& text) {
    std::vector<uint8_t> b = small.file;
    EXPECT_TRUE(ReplacePayload(b, StatEntry(small), text));
    return b;
  };
  EXPECT_TRUE(ReadEverything(with_stats(Nested(kMaxJsonNesting))).ok());
  ExpectRejected(with_stats(Nested(kMaxJsonNesting + 2)), StatusCode::kInvalidInput,
                 "JSON nested deeper than 64");
  // The provenance closes META: fixed fields, its u32 length, its text.
  const auto with_provenance = [&](const std::vector<uint8_t>& text) {
    std::vector<uint8_t> b = small.file;
    const size_t payload = Load64(b, Entry(0) + 16) + kChunkHeaderSize;
    const uint32_t old_size = Load32(b, payload + 96);
    std::vector<uint8_t> meta(b.begin() + long(payload), b.begin() + long(payload + 100));
    EXPECT_EQ(Load64(b, Entry(0) + 24), 100 + old_size);
    Store32(meta, 96, uint32_t(text.size()));
    meta.insert(meta.end(), text.begin(), text.end());
    EXPECT_TRUE(ReplacePayload(b, 0, meta));
    return b;
  };
  EXPECT_TRUE(ReadEverything(with_provenance(Nested(kMaxJsonNesting))).ok());
  ExpectRejected(with_provenance(Nested(kMaxJsonNesting + 2)), StatusCode::kInvalidInput,
                 "the provenance nests deeper than 64 levels");
}

TEST(PrtsDamage, AGeometryPayloadLongerThanItsClusterCanNeedIsRefusedBeforeDecoding) {
  ASSERT_BAKED(small, SmallFile());
  std::vector<uint8_t> b = small.file;
  const size_t at = Load64(b, Entry(3) + 16) + kChunkHeaderSize;
  std::vector<uint8_t> payload(b.begin() + long(at), b.begin() + long(at + Load64(b, Entry(3) + 24)));
  payload.resize(payload.size() + (1 << 20));
  ASSERT_TRUE(ReplacePayload(b, 3, payload));
  ExpectRejected(b, StatusCode::kInvalidInput, "more than its cluster's");
}

TEST(PrtsDamage, UnknownAncillaryChunkIsSkipped) {
  ASSERT_BAKED(small, SmallFile());
  EXPECT_TRUE(ReadEverything(WithStatRetyped(small, ChunkType("zzzz"), 0)).ok());
}

TEST(PrtsDamage, ChunkSizeBeyondTheFile) {
  ASSERT_BAKED(small, SmallFile());
  ExpectRejected(Edited(small, [](auto& b) { Store64(b, Entry(3) + 24, uint64_t(1) << 40); }),
                 StatusCode::kInvalidInput, "past the end");
}

TEST(PrtsDamage, OverlappingChunks) {
  ASSERT_BAKED(small, SmallFile());
  ExpectRejected(Edited(small, [](auto& b) { Store64(b, Entry(4) + 16, Load64(b, Entry(4) + 16) - 16); }),
                 StatusCode::kInvalidInput, "overlap");
}

TEST(PrtsDamage, AbsurdChunkCount) {
  ASSERT_BAKED(small, SmallFile());
  ExpectRejected(Edited(small, [](auto& b) { Store32(b, 32, 0xffffffffu); }), StatusCode::kInvalidInput,
                 "cannot fit");
}

TEST(PrtsDamage, AbsurdClusterCount) {
  ASSERT_BAKED(small, SmallFile());
  // META's cluster count drives the cluster table's size; it must agree with the directory.
  ExpectRejected(Edited(small,
                        [](auto& b) {
                          const uint64_t meta = Load64(b, Entry(0) + 16) + kChunkHeaderSize;
                          Store32(b, meta + 52, 0x7fffffffu);
                        }),
                 StatusCode::kInvalidInput, "CTAB");
}

TEST(PrtsDamage, BadDracoPayloadNamesItsChunk) {
  ASSERT_BAKED(small, SmallFile());
  ExpectRejected(Edited(small,
                        [](auto& b) {
                          const uint64_t geom = Load64(b, Entry(3) + 16) + kChunkHeaderSize;
                          for (size_t k = 0; k < 40; ++k) b[geom + 8 + k] ^= 0x5a;
                        }),
                 StatusCode::kInvalidInput, "'GEOM' #0");
}

TEST(PrtsDamage, ClusterTableDisagreesWithDraco) {
  ASSERT_BAKED(small, SmallFile());
  ExpectRejected(Edited(small,
                        [](auto& b) {
                          const uint64_t ctab = Load64(b, Entry(2) + 16) + kChunkHeaderSize;
                          Store32(b, ctab + 4, Load32(b, ctab + 4) + 1);            // cluster 0 vertices + 1
                          Store32(b, ctab + 4 + 36, Load32(b, ctab + 4 + 36) - 1);  // keep META's sum
                        }),
                 StatusCode::kInvalidInput, "cluster table says");
}

// The file with the Draco payload of cluster `cluster` edited by `edit`, chunks moved and CRCs
// repaired: damage that only Draco's decoder, or the checks in front of it, can see.
std::vector<uint8_t> WithEditedPayload(const std::vector<uint8_t>& file, uint32_t cluster,
                                       const std::function<void(std::vector<uint8_t>&)>& edit) {
  Result<PrtsFile> f = PrtsFile::FromBorrowed(file);
  if (!f.ok() || cluster >= f->info().cluster_chunk.size()) return {};
  const size_t chunk = f->info().cluster_chunk[cluster];
  const std::span<const uint8_t> old = f->Payload(chunk);
  std::vector<uint8_t> payload(old.begin(), old.end()), bytes = file;
  edit(payload);
  return ReplacePayload(bytes, chunk, payload) ? bytes : std::vector<uint8_t>{};
}

TEST(PrtsDracoPayload, EditingHelperKeepsAnUneditedFileIdentical) {
  ASSERT_BAKED(small, SmallFile());
  EXPECT_EQ(WithEditedPayload(small.file, 1, [](auto&) {}), small.file);
  // A longer payload moves the chunks behind it, and the file still reads.
  size_t before = 0;
  const std::vector<uint8_t> longer = WithEditedPayload(small.file, 0, [&](auto& p) {
    before = p.size();
    p.resize(p.size() + 37, 0);
  });
  ASSERT_FALSE(longer.empty());
  const auto padded = [](size_t n) { return (n + kAlignment - 1) / kAlignment * kAlignment; };
  EXPECT_EQ(longer.size(), small.file.size() + padded(before + 37) - padded(before));
  EXPECT_TRUE(ReadEverything(longer).ok());
}

TEST(PrtsDracoPayload, ForgedCountsAreRefusedBeforeDracoAllocatesForThem) {
  ASSERT_BAKED(small, SmallFile());
  // Faces (every count Draco sizes buffers with) near 2^29: Draco's own checks pass when the
  // symbol count agrees, and it would reserve gigabytes.
  for (const auto& [field, value] :
       std::vector<std::pair<unsigned, uint32_t>>{{1, 1u << 29}, {0, 1u << 29}}) {
    const std::vector<uint8_t> bytes = WithEditedPayload(small.file, 0, [&](auto& p) {
      RewriteDracoCount(p, field, value);
      if (p[8] == 1) RewriteDracoCount(p, 3, value);  // edgebreaker: as many symbols
    });
    ASSERT_FALSE(bytes.empty());
    testing::ResetLargestAllocation();
    const Status s = ReadEverything(bytes);
    EXPECT_LT(testing::LargestAllocation(), size_t(4) << 20) << "field " << field;
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find("'GEOM' #0"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("Draco stream declares"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("the cluster table says"), std::string::npos) << s.message();
  }
}

TEST(PrtsDracoPayload, MetadataIsRefusedBeforeDracoReadsIt) {
  ASSERT_BAKED(small, SmallFile());
  // Draco's flags are a little-endian uint16 at byte 9; metadata is bit 15.
  ExpectRejected(WithEditedPayload(small.file, 0, [](auto& p) { p[10] |= 0x80; }), StatusCode::kInvalidInput,
                 "with metadata");
  ExpectRejected(WithEditedPayload(small.file, 0, [](auto& p) { p[9] |= 0x01; }), StatusCode::kInvalidInput,
                 "unknown flags 1");
}

TEST(PrtsDracoPayload, AWrongBitstreamVersionIsNamed) {
  ASSERT_BAKED(small, SmallFile());
  const std::vector<uint8_t> bytes = WithEditedPayload(small.file, 0, [](auto& p) { p[6] = 1; });
  ExpectRejected(bytes, StatusCode::kInvalidInput, "version 2.1");
}

TEST(PrtsDracoPayload, DamageFoundOnWorkerThreadsIsReportedAsOnOne) {
  ASSERT_BAKED(small, SmallFile());
  Result<PrtsFile> intact = PrtsFile::FromBorrowed(small.file);
  ASSERT_TRUE(intact.ok());
  ASSERT_GE(intact->info().clusters.size(), 4u);
  // Clusters 1 and 3 damaged: every thread count reports cluster 1, and the stream reader too.
  std::vector<uint8_t> bytes =
      WithEditedPayload(small.file, 3, [](auto& p) { RewriteDracoCount(p, 1, 1u << 20); });
  bytes = WithEditedPayload(bytes, 1, [](auto& p) { p.resize(p.size() / 2); });
  Result<PrtsFile> file = PrtsFile::FromBorrowed(bytes);
  ASSERT_TRUE(file.ok()) << file.status().message();
  const Result<std::vector<DecodedCluster>> one = file->DecodeAll(1);
  ASSERT_FALSE(one.ok());
  EXPECT_NE(one.status().message().find("'GEOM' #1"), std::string::npos) << one.status().message();
  for (unsigned threads : {2u, 4u, 8u}) {
    const Result<std::vector<DecodedCluster>> many = file->DecodeAll(threads);
    ASSERT_FALSE(many.ok());
    EXPECT_EQ(many.status().message(), one.status().message()) << threads << " threads";
    PrtsStreamReader reader(threads);
    Status streamed = reader.Feed(bytes);
    if (streamed.ok()) streamed = reader.Finish();
    size_t clusters = 0;
    while (streamed.ok()) {
      Result<std::optional<DecodedCluster>> next = reader.Next();
      if (!next.ok())
        streamed = next.status();
      else if (!next.value())
        break;
      else
        ++clusters;
    }
    EXPECT_EQ(clusters, 1u) << "cluster 0 arrives, then the error";
    EXPECT_EQ(streamed.message(), one.status().message()) << threads << " stream threads";
  }
}

}  // namespace
}  // namespace prt
