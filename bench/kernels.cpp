// Google Benchmark microbenchmarks of the hot kernels: SH evaluation per lmax, environment
// projection, edge scoring, CRC-32C, SH quantization, cluster encode and decode, one point's
// transfer and glossy matrix, the runtime's glossy kernel, splitting. Run: build/bin/prt_kernels (results:
// docs/BENCHMARKS.md).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/core/environment.h"
#include "pipeline/describe.h"
#include "pipeline/light.h"
#include "pipeline/refine/scoring.h"
#include "pipeline/transfer/matrix.h"
#include "prts/codec.h"
#include "prts/glossy.h"
#include "prts/reader.h"
#include "prts/sh.h"

namespace prt {
namespace {

void BM_EvalSh(benchmark::State& state) {
  const int lmax = int(state.range(0));
  double out[ShCoeffCount(kMaxLmax)];
  double z = 0.3;
  for (auto _ : state) {
    z = z > 0.9 ? -0.9 : z + 1e-3;
    const double r = std::sqrt(1 - z * z);
    EvalSh(lmax, r * 0.6, z, r * 0.8, out);
    benchmark::DoNotOptimize(out);
  }
  state.SetItemsProcessed(int64_t(state.iterations()));
}
BENCHMARK(BM_EvalSh)->DenseRange(1, 7, 2);

void BM_ProjectEnvironment(benchmark::State& state) {
  const Environment sky = ProceduralSky();
  for (auto _ : state) benchmark::DoNotOptimize(ProjectEnvironment(sky, int(state.range(0))));
  state.SetItemsProcessed(int64_t(state.iterations()) * sky.width * sky.height);
}
BENCHMARK(BM_ProjectEnvironment)->Arg(3)->Arg(7)->Unit(benchmark::kMillisecond);

void BM_EdgeError(benchmark::State& state) {
  const Estimator e = Estimator(state.range(0));
  std::mt19937 rng(1);
  std::vector<float> t(3 * 48);
  for (float& v : t) v = float(rng() % 1000) / 1000.0f;
  const float n1[3] = {0, 1, 0}, n2[3] = {0.6f, 0.8f, 0};
  for (auto _ : state)
    benchmark::DoNotOptimize(EdgeError(e, t.data(), t.data() + 48, t.data() + 96, 48, n1, n2, 1.0));
  state.SetItemsProcessed(int64_t(state.iterations()));
}
BENCHMARK(BM_EdgeError)->DenseRange(0, 3);

void BM_Crc32c(benchmark::State& state) {
  std::vector<uint8_t> data(size_t(1) << 20);
  std::mt19937 rng(2);
  for (uint8_t& b : data) b = uint8_t(rng());
  for (auto _ : state) benchmark::DoNotOptimize(Crc32c(data));
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(data.size()));
}
BENCHMARK(BM_Crc32c);

void BM_QuantizeSh(benchmark::State& state) {
  std::vector<float> sh(16 * 4096);
  std::mt19937 rng(3);
  for (float& v : sh) v = float(rng() % 10000) / 5000.0f - 1.0f;
  Quantization q;
  FitShQuantization(sh, 16, 10, q);
  for (auto _ : state) {
    uint32_t sum = 0;
    for (size_t i = 0; i < sh.size(); ++i) sum += QuantizeSh(q, i % 16, sh[i]);
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(sh.size()));
}
BENCHMARK(BM_QuantizeSh);

// One refined box-on-plane bake shared by the codec and transfer kernels.
const BakeResult& Bake() {
  static const BakeResult bake = [] {
    BakeOptions o;
    o.transfer.rays = 256;
    RefineOptions r;
    r.budget = 20000;
    r.min_edge = 0;
    o.refine = r;
    return std::move(RunBake(LoadScene("builtin:box-on-plane").value(), o)).value();
  }();
  return bake;
}

// The bake's whole mesh as one cluster, with the metadata and quantization to encode it.
struct WholeCluster {
  Metadata meta;
  Quantization quant;
  ClusterGeometry geometry;
  explicit WholeCluster(const BakeResult& b)
      : geometry{b.scene.positions,
                 b.scene.normals,
                 b.scene.albedo,
                 b.scene.triangles,
                 b.transfer.coeffs,
                 {},
                 {},
                 {},
                 {},
                 {},
                 {}} {
    meta.lmax = uint32_t(b.transfer.lmax);
    meta.channels = uint32_t(b.transfer.channels);
    quant.position_range = 10;
    for (float& o : quant.position_origin) o = -5;
    FitShQuantization(b.transfer.coeffs, meta.sh_stride(), 10, quant);
  }
};

void BM_EncodeCluster(benchmark::State& state) {
  const WholeCluster c(Bake());
  for (auto _ : state) benchmark::DoNotOptimize(EncodeCluster(c.geometry, c.meta, c.quant));
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(Bake().scene.vertex_count()));
}
BENCHMARK(BM_EncodeCluster)->Unit(benchmark::kMillisecond);

void BM_DecodeCluster(benchmark::State& state) {
  const WholeCluster c(Bake());
  const EncodedCluster e = EncodeCluster(c.geometry, c.meta, c.quant).value();
  for (auto _ : state) benchmark::DoNotOptimize(DecodeCluster(e.bytes, c.meta, c.quant, e.info, 0, ""));
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(e.info.vertex_count));
}
BENCHMARK(BM_DecodeCluster)->Unit(benchmark::kMillisecond);

void BM_PointTransfer(benchmark::State& state) {
  const BakeResult& b = Bake();
  std::vector<float> weights(b.context.directions.size()), out(b.transfer.stride());
  size_t v = 0, rays = 0;
  for (auto _ : state) {
    v = (v + 97) % b.scene.vertex_count();
    rays += PointTransfer(b.context, &b.scene.positions[3 * v], &b.scene.normals[3 * v],
                          &b.scene.albedo[3 * v], out.data(), weights);
  }
  state.counters["rays/s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PointTransfer);

// The same points' glossy transfer matrices: the same rays, a (K^2 + K) / 2 projection per ray.
void BM_PointMatrix(benchmark::State& state) {
  const BakeResult& b = Bake();
  std::vector<float> out(MatrixStride(b.context));
  size_t v = 0, rays = 0;
  for (auto _ : state) {
    v = (v + 97) % b.scene.vertex_count();
    rays += PointMatrix(b.context, &b.scene.positions[3 * v], &b.scene.normals[3 * v], out.data());
  }
  state.counters["rays/s"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PointMatrix);

// A runtime's per-pixel glossy work at lmax 3: the BRDF's kernel at (n, v), then one channel's exit.
void BM_GlossyKernel(benchmark::State& state) {
  const Brdf brdf = state.range(0) ? Brdf{BrdfModel::kGgx, 1, 0.4f} : Brdf{BrdfModel::kPhong, 16, 1};
  static const GgxTable table(3);
  std::vector<float> matrix(PackedMatrixSize(3), 0.01f), light(16, 0.3f), scale(16), bias(16);
  const float n[3] = {0, 0.6f, 0.8f};
  float v[3] = {0.3f, 0.9f, 0.3f}, sum = 0;
  for (auto _ : state) {
    v[0] = -v[0];
    BrdfKernel(brdf, &table, 3, n, v, scale.data(), bias.data());
    sum += GlossyExit({.lmax = 3}, matrix.data(), 0, light.data(), scale.data(), bias.data(), 0.5f);
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(BM_GlossyKernel)->Arg(0)->Arg(1);

// A whole .prts file of N small clusters (64 vertices at most) fed to PrtsStreamReader as one
// slice and read to the end: the reader's cost per chunk must not grow with the bytes behind it
// (Complexity reports the fit; it was quadratic while parsed chunks were erased from the front).
void BM_StreamOneSlice(benchmark::State& state) {
  Scene scene = LoadScene("builtin:sphere").value();
  BakeOptions o = DefaultBakeOptions(16, size_t(state.range(0)));
  o.transfer.mode = TransferMode::kUnshadowed;
  o.transfer.lmax = 1;
  o.vertex_values = VertexValues::kPoint;
  const BakeResult b = RunBake(std::move(scene), o).value();
  CompressOptions c;
  c.cluster_vertices = kMinClusterVertices;
  const std::vector<uint8_t> file = WritePrtsToMemory(b.scene, b.transfer, DescribeMetadata(o, b), c).value();
  size_t clusters = 0;
  for (auto _ : state) {
    PrtsStreamReader reader(0);
    if (!reader.Feed(file).ok() || !reader.Finish().ok()) state.SkipWithError("the file does not read");
    for (;;) {
      Result<std::optional<DecodedCluster>> next = reader.Next();
      if (!next.ok() || !next.value()) break;
      ++clusters;
    }
  }
  state.SetComplexityN(state.range(0));
  state.SetItemsProcessed(int64_t(clusters));
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(file.size()));
}
BENCHMARK(BM_StreamOneSlice)
    ->RangeMultiplier(4)
    ->Range(4096, 262144)
    ->Complexity()
    ->Unit(benchmark::kMillisecond);

// The splitting machinery alone: uniform (area-ordered) refinement of the box scene to N
// triangles, with unshadowed transfer so that new vertices cast no rays. Includes building the
// connectivity; items are edge bisections.
void BM_UniformSplitting(benchmark::State& state) {
  const Scene input = LoadScene("builtin:box-on-plane").value();
  TransferOptions t;
  t.mode = TransferMode::kUnshadowed;
  t.rays = 16;
  const TransferContext ctx = MakeTransferContext(t, input, nullptr);
  Transfer initial;
  ComputeTransfer(ctx, input, 0, initial);
  RefineOptions r;
  r.uniform = true;
  r.min_edge = 0;
  r.budget = size_t(state.range(0));
  size_t splits = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Scene scene = input;
    Transfer transfer = initial;
    state.ResumeTiming();
    splits += Refine(ctx, r, scene, transfer).splits;
  }
  state.SetItemsProcessed(int64_t(splits));
}
BENCHMARK(BM_UniformSplitting)->Arg(20000)->Arg(200000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace prt

BENCHMARK_MAIN();
