#include "pipeline/transfer/raycast.h"

#include <embree3/rtcore.h>

#include <cstring>
#include <string>

namespace prt {

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

RayScene::~RayScene() = default;

Result<std::unique_ptr<RayScene>> RayScene::Build(std::span<const float> positions,
                                                  std::span<const uint32_t> triangles) {
  std::unique_ptr<RayScene> rs(new RayScene());
  rs->impl_ = std::make_unique<Impl>();
  Impl& impl = *rs->impl_;
  impl.device = rtcNewDevice("verbose=0");
  if (!impl.device) return Internal("Embree: cannot create a device");
  impl.scene = rtcNewScene(impl.device);
  rtcSetSceneFlags(impl.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl.scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(impl.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  const size_t vertex_count = positions.size() / 3, triangle_count = triangles.size() / 3;
  // Embree allocates these buffers itself, padded for its 16-byte vector loads.
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), vertex_count));
  auto* t = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(uint32_t), triangle_count));
  if (!v || !t) {
    rtcReleaseGeometry(geom);
    return Internal("Embree: cannot allocate geometry buffers for " + std::to_string(triangle_count) +
                    " triangles");
  }
  std::memcpy(v, positions.data(), positions.size_bytes());
  std::memcpy(t, triangles.data(), triangles.size_bytes());
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl.scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl.scene);
  if (rtcGetDeviceError(impl.device) != RTC_ERROR_NONE) return Internal("Embree: building the scene failed");
  return rs;
}

namespace {
RTCRay MakeRay(const float origin[3], const float dir[3], float tnear, float tfar) {
  RTCRay ray;
  ray.org_x = origin[0];
  ray.org_y = origin[1];
  ray.org_z = origin[2];
  ray.dir_x = dir[0];
  ray.dir_y = dir[1];
  ray.dir_z = dir[2];
  ray.tnear = tnear;
  ray.tfar = tfar;
  ray.time = 0;
  ray.mask = UINT32_MAX;
  ray.id = 0;
  ray.flags = 0;
  return ray;
}
}  // namespace

bool RayScene::Occluded(const float origin[3], const float dir[3], float tnear, float tfar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = MakeRay(origin, dir, tnear, tfar);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0;  // Embree sets tfar to -inf on a hit
}

namespace {
// Packet lanes from SoA origins and directions, each over [tnear, inf).
void FillRay8(const bool active[RayScene::kPacket], const float origin[3][RayScene::kPacket],
              const float dir[3][RayScene::kPacket], float tnear, int valid[RayScene::kPacket],
              RTCRay8& ray) {
  for (int i = 0; i < RayScene::kPacket; ++i) {
    valid[i] = active[i] ? -1 : 0;
    ray.org_x[i] = origin[0][i];
    ray.org_y[i] = origin[1][i];
    ray.org_z[i] = origin[2][i];
    ray.dir_x[i] = dir[0][i];
    ray.dir_y[i] = dir[1][i];
    ray.dir_z[i] = dir[2][i];
    ray.tnear[i] = tnear;
    ray.tfar[i] = std::numeric_limits<float>::infinity();
    ray.time[i] = 0;
    ray.mask[i] = UINT32_MAX;
    ray.id[i] = unsigned(i);
    ray.flags[i] = 0;
  }
}
}  // namespace

void RayScene::Occluded8(const bool active[kPacket], const float origin[3][kPacket],
                         const float dir[3][kPacket], float tnear, bool occluded[kPacket]) const {
  alignas(32) int valid[kPacket];
  alignas(32) RTCRay8 ray;
  FillRay8(active, origin, dir, tnear, valid, ray);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcOccluded8(valid, impl_->scene, &context, &ray);
  for (int i = 0; i < kPacket; ++i) occluded[i] = active[i] && ray.tfar[i] < 0;
}

Hit RayScene::Intersect(const float origin[3], const float dir[3], float tnear) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray = MakeRay(origin, dir, tnear, std::numeric_limits<float>::infinity());
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  Hit hit;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    hit.triangle = rh.hit.primID;
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
    hit.t = rh.ray.tfar;
  }
  return hit;
}

void RayScene::Intersect8(const bool active[kPacket], const float origin[3][kPacket],
                          const float dir[3][kPacket], float tnear, Hit hits[kPacket]) const {
  alignas(32) int valid[kPacket];
  alignas(32) RTCRayHit8 rh;
  FillRay8(active, origin, dir, tnear, valid, rh.ray);
  for (int i = 0; i < kPacket; ++i) rh.hit.geomID[i] = rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcIntersect8(valid, impl_->scene, &context, &rh);
  for (int i = 0; i < kPacket; ++i) {
    hits[i] = Hit{};
    if (active[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
      hits[i].triangle = rh.hit.primID[i];
      hits[i].u = rh.hit.u[i];
      hits[i].v = rh.hit.v[i];
      hits[i].t = rh.ray.tfar[i];
    }
  }
}

}  // namespace prt
