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
  result.initial_vertices = scene.vertex_count();
  result.initial_triangles = scene.triangle_count();
  if (options.refine) {
    start = std::chrono::steady_clock::now();
    result.refine = Refine(result.context, *options.refine, scene, result.transfer, progress);
    result.rays_cast += result.refine.rays_cast;
    result.seconds["refine"] = SecondsSince(start);
    result.seconds["scoring"] = result.refine.seconds_scoring;
    result.seconds["splitting"] = result.refine.seconds_splitting;
    result.seconds["queue"] = result.refine.seconds_queue;
    result.seconds["refine_transfer"] = result.refine.seconds_transfer;
    // The surface is unchanged (new vertices lie on their parents), but renderers need the
    // final triangles: rebuild, and let later transfer queries use the new structure.
    start = std::chrono::steady_clock::now();
    PRT_ASSIGN_OR_RETURN(result.rays, RayScene::Build(scene.positions, scene.triangles));
    result.context.rays = result.rays.get();
    result.seconds["bvh"] += SecondsSince(start);
  }
  result.scene = std::move(scene);
  return result;
}

}  // namespace prt
