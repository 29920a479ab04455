// What the tests share: scenes loaded and baked, and files written, as Results, so that a fixture
// that fails says why (ASSERT_TRUE(x.ok()) << x.status().message()) instead of dereferencing an
// error.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/describe.h"

namespace prt::testing {

// The scene `source` names (a file or builtin:NAME) baked under `options`.
inline Result<BakeResult> LoadAndBake(const std::string& source, const BakeOptions& options) {
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene(source));
  return RunBake(std::move(scene), options);
}

// A scene with its ray structure and a transfer context (LoadTraced: `rays` rays per vertex, the rest
// of the options at their defaults), for tests that trace points themselves. Held by pointer: the context
// points at the ray structure.
struct TracedScene {
  Scene scene;
  std::unique_ptr<RayScene> rays;
  TransferContext ctx;
};
inline Result<std::unique_ptr<TracedScene>> Traced(Scene scene, const TransferOptions& options) {
  auto traced = std::make_unique<TracedScene>();
  traced->scene = std::move(scene);
  PRT_ASSIGN_OR_RETURN(traced->rays, RayScene::Build(traced->scene.positions, traced->scene.triangles));
  traced->ctx = MakeTransferContext(options, traced->scene, traced->rays.get());
  return traced;
}
inline Result<std::unique_ptr<TracedScene>> LoadTraced(const std::string& source, int rays) {
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene(source));
  TransferOptions o;
  o.rays = rays;
  return Traced(std::move(scene), o);
}

// Quads from `corner` spanning u and v (n x n cells each), facing `normal`, added to `m`.
inline void AddQuad(RawMesh& m, const float corner[3], const float u[3], const float v[3], int n,
                    const float normal[3]) {
  const uint32_t base = uint32_t(m.positions.size() / 3), nid = uint32_t(m.normals.size() / 3);
  m.normals.insert(m.normals.end(), normal, normal + 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      for (int a = 0; a < 3; ++a)
        m.positions.push_back(corner[a] + u[a] * float(i) / float(n) + v[a] * float(j) / float(n));
  const float uxv[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const bool flip = uxv[0] * normal[0] + uxv[1] * normal[1] + uxv[2] * normal[2] < 0;
  const auto at = [&](int i, int j) { return base + uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      for (const auto& t : {std::array<uint32_t, 3>{at(i, j), at(i + 1, j), at(i + 1, j + 1)},
                            std::array<uint32_t, 3>{at(i, j), at(i + 1, j + 1), at(i, j + 1)}}) {
        m.corner_position.insert(m.corner_position.end(), {t[0], flip ? t[2] : t[1], flip ? t[1] : t[2]});
        m.corner_normal.insert(m.corner_normal.end(), {nid, nid, nid});
      }
}

}  // namespace prt::testing
