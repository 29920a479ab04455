// make_field: writes a large test scene as OBJ: a field of randomly turned and scaled copies of a
// mesh (the Stanford bunny) standing on rolling terrain. The default is 24 x 24 bunnies on a
// 512 x 512 terrain: 2.6M triangles.
//
//   build/bin/make_field tests/data/bunny.obj -o field.obj [--rows 24] [--terrain 512] [--seed 1]
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>

#include "io/atomic_file.h"
#include "io/mesh_io.h"
#include "tools/cli_common.h"

namespace {

// Terrain height: a few long sine waves, gentle enough that every copy stands on it.
float Height(float x, float z, float scale) {
  return scale * (0.05f * std::sin(x / scale * 2.1f) * std::cos(z / scale * 1.7f) +
                  0.02f * std::sin((x + 2 * z) / scale * 5.3f));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"make_field: a field of mesh copies on terrain, as OBJ, for large-scene bakes"};
  std::string mesh, output;
  int rows = 24, terrain = 512;
  uint64_t seed = 1;
  app.add_option("mesh", mesh, "the mesh to copy (e.g. tests/data/bunny.obj)")->required();
  app.add_option("-o,--output", output, "the OBJ file to write")->required();
  app.add_option("--rows", rows, "copies per side")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--terrain", terrain, "terrain quads per side")
      ->check(CLI::Range(1, 8192))
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of the copies' turns and sizes")->capture_default_str();
  if (const std::optional<int> ended = prt::ParseOrExit(app, argc, argv)) return *ended;
  return prt::RunReportingExceptions("make_field", [&] {
    prt::Result<prt::Scene> loaded = prt::LoadScene(mesh);
    if (!loaded.ok()) return prt::ReportError("make_field", loaded.status());
    const prt::Scene& m = loaded.value();
    const prt::Bounds b = prt::ComputeBounds(m.positions);
    const float size = std::max(b.hi[0] - b.lo[0], b.hi[2] - b.lo[2]);
    const float spacing = 1.6f * size, half = 0.5f * spacing * float(rows);
    const float cx = 0.5f * (b.lo[0] + b.hi[0]), cz = 0.5f * (b.lo[2] + b.hi[2]);

    std::string text;
    text.reserve(size_t(rows) * rows * m.positions.size() * 12 + size_t(terrain) * terrain * 60);
    char line[128];
    size_t vertices = 0;
    // Terrain: (terrain + 1)^2 vertices, two triangles per quad, counter-clockwise from above.
    const int n = terrain + 1;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const float x = -half + 2 * half * float(i) / float(terrain),
                    z = -half + 2 * half * float(j) / float(terrain);
        text.append(line,
                    size_t(std::snprintf(line, sizeof line, "v %.6g %.6g %.6g\n", x, Height(x, z, half), z)));
      }
    for (int j = 0; j < terrain; ++j)
      for (int i = 0; i < terrain; ++i) {
        const size_t a = size_t(j) * n + i + 1, c = a + size_t(n);
        text.append(line, size_t(std::snprintf(line, sizeof line, "f %zu %zu %zu\nf %zu %zu %zu\n", a, c,
                                               a + 1, a + 1, c, c + 1)));
      }
    vertices = size_t(n) * n;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> turn(0, 2 * std::numbers::pi_v<float>), scale(0.8f, 1.2f),
        jitter(-0.2f, 0.2f);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < rows; ++c) {
        const float yaw = turn(rng), s = scale(rng);
        const float px = -half + spacing * (float(c) + 0.5f + jitter(rng)),
                    pz = -half + spacing * (float(r) + 0.5f + jitter(rng));
        // Sink the copy slightly so that it stands on the slope under all of its footprint.
        const float base = Height(px, pz, half) - 0.08f * size - s * b.lo[1];
        const float cs = std::cos(yaw), sn = std::sin(yaw);
        for (size_t v = 0; v < m.vertex_count(); ++v) {
          const float x = (m.positions[3 * v] - cx) * s, y = m.positions[3 * v + 1] * s,
                      z = (m.positions[3 * v + 2] - cz) * s;
          text.append(line, size_t(std::snprintf(line, sizeof line, "v %.6g %.6g %.6g\n",
                                                 px + cs * x + sn * z, base + y, pz - sn * x + cs * z)));
        }
        for (size_t t = 0; t < m.triangle_count(); ++t)
          text.append(line,
                      size_t(std::snprintf(
                          line, sizeof line, "f %zu %zu %zu\n", vertices + m.triangles[3 * t] + 1,
                          vertices + m.triangles[3 * t + 1] + 1, vertices + m.triangles[3 * t + 2] + 1)));
        vertices += m.vertex_count();
      }
    if (prt::Status s = prt::WriteFileAtomically(output, text); !s.ok())
      return prt::ReportError("make_field", s);
    const size_t triangles = size_t(terrain) * terrain * 2 + size_t(rows) * rows * m.triangle_count();
    std::fprintf(stderr, "wrote %s: %zu vertices, %zu triangles\n", output.c_str(), vertices, triangles);
    return 0;
  });
}
