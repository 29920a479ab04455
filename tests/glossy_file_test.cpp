// Glossy bakes in the file (FORMAT.md, GLOS): the clustered-PCA matrices and every vertex's specular
// come back as written, diffuse files are as they were, and a GLOS chunk or GEOM payload that lies
// is refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "io/mesh_io.h"
#include "io/prts_scene.h"
#include "pipeline/bake.h"
#include "pipeline/describe.h"
#include "pipeline/light.h"
#include "pipeline/transfer/matrix.h"
#include "prts/codec.h"
#include "prts/glossy.h"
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

struct GlossyFile {
  BakeOptions options;
  BakeResult bake;
  std::vector<uint8_t> bytes;
};

// A refined box on a plane with a GGX surface, written in several clusters so that seams carry
// glossy vertices.
Result<GlossyFile> BakeGlossy(Brdf brdf, uint32_t cluster_vertices = 256,
                              const std::string& source = "builtin:box-on-plane", int bounces = 0) {
  GlossyFile out;
  out.options = DefaultBakeOptions(64, 1200);
  out.options.environment = ProceduralSky();
  out.options.source.env = "sky";
  GlossyOptions g;
  g.brdf = brdf;
  g.f0 = {0.9f, 0.5f, 0.1f};
  out.options.glossy = g;
  out.options.compress.cluster_vertices = cluster_vertices;
  out.options.bounces = bounces;
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene(source));
  PRT_ASSIGN_OR_RETURN(out.bake, RunBake(std::move(scene), out.options));
  PRT_ASSIGN_OR_RETURN(out.bytes, WriteBakeToMemory(out.options, out.bake, out.options.compress));
  return out;
}

const Result<GlossyFile>& GgxFile() {
  static const Result<GlossyFile> file = BakeGlossy({BrdfModel::kGgx, 1, 0.4f});
  return file;
}

// The room with one bounce: per-channel matrices.
const Result<GlossyFile>& BouncedFile() {
  static const Result<GlossyFile> file = BakeGlossy({BrdfModel::kGgx, 1, 0.4f}, 256, "builtin:room", 1);
  return file;
}

#define ASSERT_GLOSSY(name)                                            \
  const Result<GlossyFile>& name##_result = GgxFile();                 \
  ASSERT_TRUE(name##_result.ok()) << name##_result.status().message(); \
  const GlossyFile& name = name##_result.value()

size_t GlossyChunk(const std::vector<uint8_t>& b) {
  const uint32_t chunks = Load32(b, 32);
  for (size_t i = 0; i < chunks; ++i)
    if (Load32(b, kHeaderSize + kChunkHeaderSize + i * kDirectoryEntrySize) == kChunkGlossy) return i;
  return SIZE_MAX;
}

// The file's table is the written one, in the layout its version names, and every decoded vertex's
// matrix is within the weights' quantization of the written one.
void ExpectComesBackAsWritten(const GlossyFile& g, uint16_t minor, uint16_t version, float parameter) {
  Result<PrtsFile> file = PrtsFile::FromMemory(g.bytes);
  ASSERT_TRUE(file.ok()) << file.status().message();
  const PrtsInfo& info = file->info();
  EXPECT_EQ(info.minor, minor);
  EXPECT_EQ(info.chunks[GlossyChunk(g.bytes)].version, version);
  EXPECT_EQ(info.glossy.per_channel, version == 2);
  const GlossyFileData& written = *g.bake.glossy;
  EXPECT_EQ(info.glossy.brdf, FileBrdf::kGgx);
  EXPECT_EQ(info.glossy.clusters, written.table.clusters);
  EXPECT_EQ(info.glossy.basis, written.table.basis);
  EXPECT_EQ(info.glossy.means, written.table.means);
  EXPECT_EQ(info.glossy.bases, written.table.bases);
  ASSERT_GT(info.clusters.size(), 1u);
  // Each decoded vertex against the written one it was made from (by position and normal, which the
  // assembled bake welds back): its matrix within the weights' quantization, its specular within 16 bits.
  Result<PrtsBake> back = AssembleBake(file.value(), 2);
  ASSERT_TRUE(back.ok()) << back.status().message();
  const Scene& s = g.bake.scene;
  ASSERT_EQ(back->scene.vertex_count(), s.vertex_count());
  const CpcaMatrices cpca = CpcaOf(written.table, info.meta, written.cluster, written.weights);
  const size_t packed = cpca.form.floats();
  EXPECT_EQ(back->matrix_form.floats(), packed);
  EXPECT_EQ(packed, version == 2 ? size_t(info.meta.channels) * 256 : PackedMatrixSize(3));
  std::vector<float> exact(packed);
  double step = 0;
  for (float w : info.glossy.weight_step) step = std::max(step, double(w));
  // The bases are orthonormal, so a weight error of step / 2 moves a matrix by at most that per basis.
  const double bound = double(info.glossy.basis) * step / 2 + 1e-5;
  const double position_step = info.quant.position_step();
  size_t matched = 0;
  for (size_t v = 0; v < s.vertex_count(); ++v) {
    // The written vertex decoded vertex v came from: on its grid cell, with the closest normal.
    size_t best = SIZE_MAX;
    double best_dot = -2;
    for (size_t w = 0; w < s.vertex_count(); ++w) {
      bool near = true;
      for (int a = 0; a < 3; ++a)
        near &= std::abs(double(back->scene.positions[3 * v + a]) - s.positions[3 * w + a]) <= position_step;
      double dot = 0;
      for (int a = 0; a < 3; ++a) dot += double(back->scene.normals[3 * v + a]) * s.normals[3 * w + a];
      if (near && dot > best_dot) best_dot = dot, best = w;
    }
    if (best == SIZE_MAX) continue;
    ++matched;
    CpcaMatrix(cpca, best, exact.data());
    double error = 0;
    for (size_t i = 0; i < packed; ++i) {
      const double e = double(back->matrices[v * packed + i]) - exact[i];
      error += e * e;
    }
    EXPECT_LE(std::sqrt(error), bound) << "vertex " << v;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(back->specular[4 * v + k], g.options.glossy->f0[k], 0.6 / 65535);
    EXPECT_NEAR(back->specular[4 * v + 3], parameter, 1e-6 * parameter);
  }
  EXPECT_EQ(matched, s.vertex_count());
}

TEST(GlossyFile, TheTableAndEveryVertexComeBackAsWritten) {
  ASSERT_GLOSSY(g);
  ExpectComesBackAsWritten(g, 4, 1, 0.4f);
}

// With bounces each vertex's matrix is full and per channel (GLOS version 2, file version 1.5).
TEST(GlossyFile, ABouncedBakesPerChannelMatricesComeBackAsWritten) {
  const Result<GlossyFile>& g = BouncedFile();
  ASSERT_TRUE(g.ok()) << g.status().message();
  ASSERT_EQ(g->bake.transfer.channels, 3) << "the room's coloured walls";
  ExpectComesBackAsWritten(g.value(), 5, 2, 0.4f);
}

// The stream reader sees the glossy table in the prefix and decodes the same clusters.
TEST(GlossyFile, TheStreamReaderDecodesTheSameClusters) {
  ASSERT_GLOSSY(g);
  Result<PrtsFile> file = PrtsFile::FromMemory(g.bytes);
  ASSERT_TRUE(file.ok());
  Result<std::vector<DecodedCluster>> whole = file->DecodeVerified(2);
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  PrtsStreamReader stream(2);
  for (size_t at = 0; at < g.bytes.size(); at += 997)
    ASSERT_TRUE(stream.Feed(std::span(g.bytes).subspan(at, std::min<size_t>(997, g.bytes.size() - at))).ok());
  ASSERT_TRUE(stream.Finish().ok());
  ASSERT_NE(stream.info(), nullptr);
  EXPECT_EQ(stream.info()->glossy.means, file->info().glossy.means);
  for (const DecodedCluster& c : whole.value()) {
    Result<std::optional<DecodedCluster>> next = stream.Next();
    ASSERT_TRUE(next.ok() && next->has_value()) << next.status().message();
    EXPECT_EQ(next.value()->glossy_cluster, c.glossy_cluster);
    EXPECT_EQ(next.value()->glossy_weights, c.glossy_weights);
    EXPECT_EQ(next.value()->specular, c.specular);
  }
}

// Without a glossy BRDF a file is what it was before GLOS existed: version 1.2 and no glossy chunk,
// and the glossy bake's diffuse transfer is the diffuse bake's to the bit.
TEST(GlossyFile, ADiffuseBakeIsWrittenAsBefore) {
  // Refined on the diffuse transfer alone, a glossy bake's mesh and transfer are the diffuse bake's.
  ASSERT_GLOSSY(g);
  BakeOptions diffuse = g.options, on_diffuse = g.options;
  diffuse.glossy.reset();
  on_diffuse.glossy->refine_on_specular = false;
  Result<BakeResult> bake = testing::LoadAndBake("builtin:box-on-plane", diffuse);
  ASSERT_TRUE(bake.ok());
  Result<BakeResult> glossy = testing::LoadAndBake("builtin:box-on-plane", on_diffuse);
  ASSERT_TRUE(glossy.ok());
  EXPECT_EQ(bake->transfer.coeffs, glossy->transfer.coeffs);
  EXPECT_EQ(bake->scene.triangles, glossy->scene.triangles);
  Result<std::vector<uint8_t>> bytes = WriteBakeToMemory(diffuse, bake.value(), diffuse.compress);
  ASSERT_TRUE(bytes.ok());
  Result<PrtsFile> file = PrtsFile::FromMemory(bytes.value());
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->info().minor, 2);
  EXPECT_TRUE(file->info().glossy.empty());
  for (const ChunkEntry& e : file->info().chunks) EXPECT_NE(e.type, kChunkGlossy);
}

TEST(GlossyFile, PhongKeepsItsExponent) {
  const Result<GlossyFile> g = BakeGlossy({BrdfModel::kPhong, 24, 1});
  ASSERT_TRUE(g.ok()) << g.status().message();
  Result<PrtsFile> file = PrtsFile::FromMemory(g->bytes);
  ASSERT_TRUE(file.ok());
  EXPECT_EQ(file->info().glossy.brdf, FileBrdf::kPhong);
  Result<PrtsBake> back = AssembleBake(file.value(), 1);
  ASSERT_TRUE(back.ok());
  for (size_t v = 0; v < back->scene.vertex_count(); ++v) EXPECT_FLOAT_EQ(back->specular[4 * v + 3], 24.0f);
}

// ---- hostile files -------------------------------------------------------------------------------

Status ReadAll(const std::vector<uint8_t>& bytes) {
  Result<PrtsFile> file = PrtsFile::FromMemory(bytes);
  if (!file.ok()) return file.status();
  return file->DecodeVerified(2).status();
}

// The GLOS payload with `edit` applied, put back behind repaired CRCs.
std::vector<uint8_t> WithGlossy(const GlossyFile& g, const std::function<void(std::vector<uint8_t>&)>& edit) {
  std::vector<uint8_t> b = g.bytes;
  const size_t chunk = GlossyChunk(b);
  const size_t entry = kHeaderSize + kChunkHeaderSize + chunk * kDirectoryEntrySize;
  const uint64_t offset = Load64(b, entry + 16), size = Load64(b, entry + 24);
  std::vector<uint8_t> payload(b.begin() + long(offset + kChunkHeaderSize),
                               b.begin() + long(offset + kChunkHeaderSize + size));
  edit(payload);
  EXPECT_TRUE(ReplacePayload(b, chunk, payload));
  RepairCrcs(b);
  return b;
}

void ExpectRefused(const std::vector<uint8_t>& bytes, const std::string& words) {
  const Status s = ReadAll(bytes);
  ASSERT_FALSE(s.ok()) << "accepted; expected: " << words;
  EXPECT_NE(s.message().find(words), std::string::npos) << s.message();
  PrtsStreamReader stream(0);  // decodes inside Feed, so every cluster is ready once fed
  Status streamed = stream.Feed(bytes);
  while (streamed.ok()) {
    Result<std::optional<DecodedCluster>> next = stream.Poll();
    if (!next.ok()) streamed = next.status();
    if (!next.ok() || !next->has_value()) break;
  }
  if (streamed.ok()) streamed = stream.Finish();
  EXPECT_FALSE(streamed.ok()) << "the stream reader accepted it; expected: " << words;
}

TEST(GlossyFile, AGlossyTableThatLiesIsRefusedByName) {
  ASSERT_GLOSSY(g);
  ASSERT_TRUE(ReadAll(g.bytes).ok());
  ASSERT_NE(GlossyChunk(g.bytes), SIZE_MAX);
  // Field offsets: brdf 0, parameter scale 4, clusters 8, basis 12, then the weight ranges.
  ExpectRefused(WithGlossy(g, [](auto& p) { Store32(p, 0, 7); }), "BRDF 7");
  ExpectRefused(WithGlossy(g, [](auto& p) { Store32(p, 8, 0); }), "0 clusters");
  ExpectRefused(WithGlossy(g, [](auto& p) { Store32(p, 8, 0xffffffffu); }), "clusters of");
  ExpectRefused(WithGlossy(g, [](auto& p) { Store32(p, 12, 17); }), "17 basis matrices");
  // One cluster more than the payload holds: refused by the length, before anything is allocated.
  ExpectRefused(WithGlossy(g, [](auto& p) { Store32(p, 8, Load32(p, 8) + 1); }), "take");
  ExpectRefused(WithGlossy(g, [](auto& p) { p.resize(p.size() - 4); }), "take");
  ExpectRefused(WithGlossy(g, [](auto& p) { p.resize(10); }), "16-byte head");
  const float nan = std::nanf("");
  ExpectRefused(WithGlossy(g, [&](auto& p) { std::memcpy(&p[p.size() - 4], &nan, 4); }), "not finite");
  ExpectRefused(WithGlossy(g, [&](auto& p) { std::memcpy(&p[4], &nan, 4); }), "parameter scale");
  // Fewer clusters in the table than the vertices name: the table shrunk by one cluster's matrices.
  ExpectRefused(WithGlossy(g,
                           [&](auto& p) {
                             const uint32_t clusters = Load32(p, 8), basis = Load32(p, 12);
                             const size_t packed = PackedMatrixSize(g.options.transfer.lmax);
                             Store32(p, 8, clusters - 1);
                             const size_t means = 16 + 8 * basis;
                             p.erase(p.begin() + long(means + (clusters - 1) * packed * 4),
                                     p.begin() + long(means + clusters * packed * 4));
                             p.resize(p.size() - basis * packed * 4);
                           }),
                "is not in the glossy table");
}

// A GLOS chunk moved behind the clusters, a second one, or one in a file whose GEOM payloads lack the
// glossy attributes.
TEST(GlossyFile, AGlossyTableOutOfPlaceOrWithoutItsAttributesIsRefused) {
  ASSERT_GLOSSY(g);
  std::vector<uint8_t> b = g.bytes;
  const size_t chunk = GlossyChunk(b);
  // Retype STAT (last) as a second GLOS.
  const uint32_t chunks = Load32(b, 32);
  const size_t last = kHeaderSize + kChunkHeaderSize + (chunks - 1) * kDirectoryEntrySize;
  for (size_t where : {last, size_t(Load64(b, last + 16))}) {
    Store32(b, where, kChunkGlossy);
    b[where + 6] = 1;
  }
  RepairCrcs(b);
  ExpectRefused(b, "the glossy table must follow CTAB");
  // A diffuse file's cluster under a glossy table: take the diffuse bake's GEOM payloads.
  BakeOptions diffuse = g.options;
  diffuse.glossy.reset();
  Result<std::vector<uint8_t>> plain = WriteBakeToMemory(diffuse, g.bake, diffuse.compress);
  ASSERT_TRUE(plain.ok());
  Result<PrtsFile> plain_file = PrtsFile::FromMemory(plain.value());
  ASSERT_TRUE(plain_file.ok());
  std::vector<uint8_t> mixed = g.bytes;
  const size_t first_geom = chunk + 1;
  ASSERT_TRUE(ReplacePayload(mixed, first_geom, plain_file->Payload(plain_file->info().cluster_chunk[0])));
  RepairCrcs(mixed);
  ExpectRefused(mixed, "lacks its CPCA cluster, weights or specular");
}

// An older reader's view: a glossy file announces itself as 1.4 and its GLOS is critical, so a reader
// that does not know it refuses the file by the chunk's name instead of drawing it diffuse.
TEST(GlossyFile, TheGlossyTableIsCritical) {
  ASSERT_GLOSSY(g);
  Result<PrtsFile> file = PrtsFile::FromMemory(g.bytes);
  ASSERT_TRUE(file.ok());
  const ChunkEntry& e = file->info().chunks[GlossyChunk(g.bytes)];
  EXPECT_EQ(e.flags & kChunkCritical, kChunkCritical);
  std::vector<uint8_t> renamed = g.bytes;
  const size_t entry = kHeaderSize + kChunkHeaderSize + GlossyChunk(g.bytes) * kDirectoryEntrySize;
  for (size_t where : {entry, size_t(Load64(renamed, entry + 16))})
    Store32(renamed, where, ChunkType("GLOX"));
  RepairCrcs(renamed);
  const Status s = ReadAll(renamed);
  EXPECT_EQ(s.code(), StatusCode::kUnsupported) << s.message();
  EXPECT_NE(s.message().find("unknown critical chunk"), std::string::npos) << s.message();
}

// The chunk's version names its matrices' layout: a reader refuses a version it does not know (as a
// 1.4 reader refuses a bounced file's version 2), and a version that lies about the layout is
// refused by the payload's length.
TEST(GlossyFile, TheGlossyTablesVersionNamesItsLayout) {
  const Result<GlossyFile>& g = BouncedFile();
  ASSERT_TRUE(g.ok()) << g.status().message();
  const size_t entry = kHeaderSize + kChunkHeaderSize + GlossyChunk(g->bytes) * kDirectoryEntrySize;
  const auto with_version = [&](uint16_t version) {
    std::vector<uint8_t> b = g->bytes;
    for (size_t where : {entry, size_t(Load64(b, entry + 16))}) std::memcpy(&b[where + 4], &version, 2);
    RepairCrcs(b);
    return b;
  };
  const Status three = ReadAll(with_version(3));
  EXPECT_EQ(three.code(), StatusCode::kUnsupported) << three.message();
  EXPECT_NE(three.message().find("version 3 of a critical chunk"), std::string::npos) << three.message();
  ExpectRefused(with_version(1), "take");
  ExpectRefused(with_version(0), "version 0 (1 or 2)");
}

}  // namespace
}  // namespace prt
