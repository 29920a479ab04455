// What the tests share: scenes loaded and baked, and files written, as Results, so that a fixture
// that fails says why (ASSERT_TRUE(x.ok()) << x.status().message()) instead of dereferencing an
// error.
#pragma once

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

}  // namespace prt::testing
