// Streams a .prts file from standard input as a network loader would: bytes go in as they arrive,
// clusters come out decoded (on two worker threads) as soon as their chunk is complete, and each
// is shaded at once under a light given as SH coefficients.
//
//   stream_clusters < bake.prts
#include <prts/reader.h>

#include <cstdio>
#include <vector>

int main() {
  prt::PrtsStreamReader reader(/*decode_threads=*/2);
  // Light: a constant sky of radiance 1, whose only SH coefficient is l_00 = sqrt(4 pi).
  const float l00 = 3.5449077f;
  std::vector<unsigned char> buffer(64 * 1024);
  size_t clusters = 0, vertices = 0;
  double radiance_sum = 0;
  const auto take = [&](const prt::DecodedCluster& c) {
    const prt::Metadata& meta = reader.info()->meta;
    const size_t stride = meta.sh_stride(), coeffs = meta.coeff_count();
    for (size_t v = 0; v < c.vertex_count(); ++v)  // L = l . t, channel 0 only
      radiance_sum += l00 * c.sh[v * stride + 0 * coeffs + 0];
    std::printf("cluster %u: %zu vertices, %zu triangles\n", c.index, c.vertex_count(), c.triangle_count());
    ++clusters;
    vertices += c.vertex_count();
  };
  for (;;) {
    const size_t n = std::fread(buffer.data(), 1, buffer.size(), stdin);
    if (n == 0) break;
    if (prt::Status s = reader.Feed({buffer.data(), n}); !s.ok()) {
      std::fprintf(stderr, "stream_clusters: %s\n", s.message().c_str());
      return 2;
    }
    // Whatever is decoded already, without waiting.
    for (auto next = reader.Poll(); next.ok() && next.value(); next = reader.Poll()) take(*next.value());
  }
  if (prt::Status s = reader.Finish(); !s.ok()) {
    std::fprintf(stderr, "stream_clusters: %s\n", s.message().c_str());
    return 2;
  }
  for (;;) {  // the rest, waiting for the workers
    prt::Result<std::optional<prt::DecodedCluster>> next = reader.Next();
    if (!next.ok()) {
      std::fprintf(stderr, "stream_clusters: %s\n", next.status().message().c_str());
      return 2;
    }
    if (!next.value()) break;
    take(*next.value());
  }
  std::printf("{\"clusters\": %zu, \"vertices\": %zu, \"mean_radiance\": %.6f}\n", clusters, vertices,
              vertices ? radiance_sum / double(vertices) : 0.0);
  return 0;
}
