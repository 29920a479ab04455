#include "pipeline/bake.h"

#include <chrono>

namespace prt {
namespace {
double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

Result<BakeResult> RunBake(Scene scene, const BakeOptions& options, const ProgressFn& progress) {
  BakeResult result;
  auto start = std::chrono::steady_clock::now();
  PRT_ASSIGN_OR_RETURN(result.rays, RayScene::Build(scene.positions, scene.triangles));
  result.seconds["bvh"] = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  result.context = MakeTransferContext(options.transfer, scene, result.rays.get());
  result.rays_cast = ComputeTransfer(result.context, scene, 0, result.transfer, progress);
  result.seconds["transfer"] = SecondsSince(start);
  result.scene = std::move(scene);
  return result;
}

}  // namespace prt
