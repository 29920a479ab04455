// prtbench throughput: the transfer stage against raw Embree rtcOccluded1 on the same rays, a
// bounce pass against rtcIntersect1 on them, and the error measurement against rtcOccluded1 on its
// own rays.
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>

#include "bench/prtbench/common.h"
#include "pipeline/core/stopwatch.h"
#include "pipeline/light.h"

namespace prt::bench {
namespace {

// The rays the transfer stage casts, as a flat list: for every vertex, every direction of the set
// above its horizon, from the offset origin.
struct RayList {
  std::vector<float> org, dir;  // 3 floats per ray
  size_t size() const { return org.size() / 3; }
};

RayList TransferRays(const TransferContext& ctx, const Scene& scene) {
  RayList rays;
  const DirectionSet& d = ctx.directions;
  const PointSectors sectors = VertexSectors(scene, 0, ctx.ray_offset);
  for (size_t v = 0; v < scene.vertex_count(); ++v) {
    const float* p = &scene.positions[3 * v];
    const float* n = &scene.normals[3 * v];
    for (size_t j = 0; j < d.size(); ++j) {
      if (n[0] * d.x[j] + n[1] * d.y[j] + n[2] * d.z[j] <= 0) continue;
      float origin[3];
      RayOrigin(ctx, p, n, ViewOf(sectors, v), j, origin);
      rays.org.insert(rays.org.end(), origin, origin + 3);
      rays.dir.insert(rays.dir.end(), {d.x[j], d.y[j], d.z[j]});
    }
  }
  return rays;
}

// The rays the measurement casts at `samples` points: every direction above each point's horizon,
// from p + offset * n (measurement points lie inside triangles and have no sectors).
RayList MeasureRays(const TransferContext& ctx, const Scene& scene, size_t samples) {
  RayList rays;
  const DirectionSet& d = ctx.directions;
  const SurfaceSamples at = PlaceSamples(scene, CumulativeArea(scene), samples, 0, samples);
  for (size_t i = 0; i < at.size(); ++i) {
    const float *p = &at.positions[3 * i], *n = &at.normals[3 * i];
    for (size_t j = 0; j < d.size(); ++j) {
      if (!(n[0] * d.x[j] + n[1] * d.y[j] + n[2] * d.z[j] > 0)) continue;
      float origin[3];
      RayOrigin(ctx, p, n, {}, j, origin);
      rays.org.insert(rays.org.end(), origin, origin + 3);
      rays.dir.insert(rays.dir.end(), {d.x[j], d.y[j], d.z[j]});
    }
  }
  return rays;
}

// Raw Embree: its own device and scene with the flags RayScene uses, rtcOccluded1 per ray (or
// rtcIntersect1 when `nearest`, the query bounce passes make).
double RawEmbreeSeconds(const Scene& scene, const RayList& rays, bool nearest, size_t& hits) {
  RTCDevice device = rtcNewDevice("verbose=0");
  RTCScene rtc = rtcNewScene(device);
  rtcSetSceneFlags(rtc, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(rtc, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, scene.vertex_count()));
  auto* t = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, scene.triangle_count()));
  std::copy(scene.positions.begin(), scene.positions.end(), v);
  std::copy(scene.triangles.begin(), scene.triangles.end(), t);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(rtc, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(rtc);
  std::atomic<size_t> occluded{0};
  Stopwatch clock;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      RTCIntersectContext context;
                      rtcInitIntersectContext(&context);
                      size_t local = 0;
                      for (size_t i = r.begin(); i < r.end(); ++i) {
                        RTCRayHit rh;
                        RTCRay& ray = rh.ray;
                        ray.org_x = rays.org[3 * i];
                        ray.org_y = rays.org[3 * i + 1];
                        ray.org_z = rays.org[3 * i + 2];
                        ray.dir_x = rays.dir[3 * i];
                        ray.dir_y = rays.dir[3 * i + 1];
                        ray.dir_z = rays.dir[3 * i + 2];
                        ray.tnear = 0;
                        ray.tfar = INFINITY;
                        ray.time = 0;
                        ray.mask = UINT32_MAX;
                        ray.id = 0;
                        ray.flags = 0;
                        if (nearest) {
                          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                          rtcIntersect1(rtc, &context, &rh);
                          local += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
                        } else {
                          rtcOccluded1(rtc, &context, &ray);
                          local += ray.tfar < 0;
                        }
                      }
                      occluded += local;
                    });
  const double seconds = clock.Seconds();
  hits = occluded;
  rtcReleaseScene(rtc);
  rtcReleaseDevice(device);
  return seconds;
}

int Throughput(const std::string& input, int rays_per_vertex, int repeats, bool json) {
  const Scene scene = LoadOrDie(input, false);
  Result<std::unique_ptr<RayScene>> rs = RayScene::Build(scene.positions, scene.triangles);
  if (!rs.ok()) return 2;
  TransferOptions o;
  o.rays = rays_per_vertex;
  const TransferContext ctx = MakeTransferContext(o, scene, rs->get());
  const RayList rays = TransferRays(ctx, scene);
  // The measurement at as many points as the mesh has vertices, and its rays from those points.
  const size_t samples = scene.vertex_count();
  const RayList measure_rays = MeasureRays(ctx, scene, samples);
  const ShLight sky = ProjectEnvironment(ProceduralSky(), o.lmax);
  double ours = INFINITY, raw = INFINITY, bounce = INFINITY, raw_nearest = INFINITY, measure = INFINITY,
         raw_measure = INFINITY;
  size_t cast = 0, hits = 0, bounce_cast = 0, nearest_hits = 0, measure_cast = 0, measure_hits = 0;
  const PointSectors sectors = VertexSectors(scene, 0, ctx.ray_offset);
  for (int r = 0; r < repeats; ++r) {
    Transfer transfer;
    Stopwatch clock;
    cast = ComputeTransfer(ctx, scene, 0, transfer);
    ours = std::min(ours, clock.Seconds());
    raw = std::min(raw, RawEmbreeSeconds(scene, rays, false, hits));
    // One bounce pass from this transfer: the same rays, nearest hits, the gather included.
    std::vector<float> next;
    Stopwatch pass;
    bounce_cast = BouncePass(ctx, *rs.value(), scene, sectors, transfer, next);
    bounce = std::min(bounce, pass.Seconds());
    raw_nearest = std::min(raw_nearest, RawEmbreeSeconds(scene, rays, true, nearest_hits));
    Stopwatch measuring;
    measure_cast = MeasureError(ctx, scene, transfer, sky, samples).rays_cast;
    measure = std::min(measure, measuring.Seconds());
    raw_measure = std::min(raw_measure, RawEmbreeSeconds(scene, measure_rays, false, measure_hits));
  }
  const double ours_rate = double(cast) / ours / 1e6, raw_rate = double(rays.size()) / raw / 1e6;
  const double bounce_rate = double(bounce_cast) / bounce / 1e6,
               raw_nearest_rate = double(rays.size()) / raw_nearest / 1e6;
  const double measure_rate = double(measure_cast) / measure / 1e6,
               raw_measure_rate = double(measure_rays.size()) / raw_measure / 1e6;
  ordered_json j = {{"mesh", input},
                    {"vertices", scene.vertex_count()},
                    {"triangles", scene.triangle_count()},
                    {"rays_per_vertex", rays_per_vertex},
                    {"rays", cast},
                    {"raw_rays", rays.size()},
                    {"occluded_fraction", double(hits) / double(std::max<size_t>(rays.size(), 1))},
                    {"threads", ThreadCount()},
                    {"raw_mrays_per_s", raw_rate},
                    {"transfer_mrays_per_s", ours_rate},
                    {"ratio", ours_rate / raw_rate},
                    {"raw_intersect_mrays_per_s", raw_nearest_rate},
                    {"bounce_mrays_per_s", bounce_rate},
                    {"bounce_ratio", bounce_rate / raw_nearest_rate},
                    {"measure_samples", samples},
                    {"raw_measure_mrays_per_s", raw_measure_rate},
                    {"measure_mrays_per_s", measure_rate},
                    {"measure_ratio", measure_rate / raw_measure_rate}};
  Emit(json, j,
       Format("throughput on %s (%zu vertices, %zu triangles, %d rays/vertex, %d threads, best of %d)\n"
              "  raw Embree rtcOccluded1 : %8.2f Mrays/s (%zu rays)\n"
              "  transfer stage          : %8.2f Mrays/s (%zu rays, SH projection included)\n"
              "  ratio                   : %8.3f\n"
              "  raw Embree rtcIntersect1: %8.2f Mrays/s (%zu rays)\n"
              "  bounce pass             : %8.2f Mrays/s (%zu rays, interpolation and gather included)\n"
              "  ratio                   : %8.3f\n"
              "  raw Embree rtcOccluded1 : %8.2f Mrays/s (%zu rays from %zu measurement points)\n"
              "  measurement             : %8.2f Mrays/s (%zu rays, interpolation and errors included)\n"
              "  ratio                   : %8.3f\n",
              input.c_str(), scene.vertex_count(), scene.triangle_count(), rays_per_vertex, ThreadCount(),
              repeats, raw_rate, rays.size(), ours_rate, cast, ours_rate / raw_rate, raw_nearest_rate,
              rays.size(), bounce_rate, bounce_cast, bounce_rate / raw_nearest_rate, raw_measure_rate,
              measure_rays.size(), samples, measure_rate, measure_cast, measure_rate / raw_measure_rate));
  return 0;
}

}  // namespace

Command AddThroughput(CLI::App& app, Shared& shared) {
  CLI::App* cmd;
  const auto a = AddBakeCommand(app, shared, "throughput", "transfer stage vs raw Embree on the same rays",
                                {}, kRepeats, cmd);
  return {cmd, [a] { return Throughput(a->mesh, a->rays, a->repeats, a->json); }};
}

}  // namespace prt::bench
