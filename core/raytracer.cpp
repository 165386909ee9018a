#include "core/raytracer.h"

#include <embree3/rtcore.h>

#include <tbb/enumerable_thread_specific.h>

#include <cmath>
#include <mutex>
#include <stdexcept>

namespace fdof {

struct RayTracer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  mutable std::mutex error_mutex;
  std::string error;  // written by the device callback, which must never throw
};

struct RayLog {
  tbb::enumerable_thread_specific<std::vector<LoggedRay>> rays;
};
RayLog* make_ray_log() { return new RayLog; }
void destroy_ray_log(RayLog* log) { delete log; }
std::vector<LoggedRay> collect_ray_log(RayLog* log) {
  std::vector<LoggedRay> all;
  for (auto& v : log->rays) all.insert(all.end(), v.begin(), v.end());
  return all;
}

namespace {

void log_ray(RayLog* log, LoggedRay::Kind kind, uint8_t lanes, glm::vec3 o, glm::vec3 d, float tmin, float tmax) {
  log->rays.local().push_back(LoggedRay{kind, lanes, o, d, tmin, tmax});
}

void embree_error(void* user, RTCError code, const char* message) noexcept {
  auto* impl = static_cast<RayTracer::Impl*>(user);
  std::lock_guard<std::mutex> lock(impl->error_mutex);
  impl->error = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "");
}

}  // namespace

RayTracer::RayTracer(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw std::runtime_error("Embree: cannot create a device");
  rtcSetDeviceErrorFunction(impl_->device, embree_error, impl_.get());
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);

  Bounds bounds;
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
    auto* indices = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangles.size()));
    if (!vertices || !indices) {
      rtcReleaseGeometry(geometry);
      throw std::runtime_error("Embree: cannot allocate geometry for mesh '" + mesh.name + "': " + last_error());
    }
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      vertices[3 * i + 0] = mesh.positions[i].x;
      vertices[3 * i + 1] = mesh.positions[i].y;
      vertices[3 * i + 2] = mesh.positions[i].z;
      bounds.extend(mesh.positions[i]);
    }
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      indices[3 * i + 0] = mesh.triangles[i].x;
      indices[3 * i + 1] = mesh.triangles[i].y;
      indices[3 * i + 2] = mesh.triangles[i].z;
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(impl_->scene, geometry, unsigned(m));
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(impl_->scene);
  if (!last_error().empty()) throw std::runtime_error("Embree: " + last_error());
  if (!bounds.empty()) extent_ = std::max(glm::length(bounds.max - bounds.min), 1e-30f);
}

RayTracer::~RayTracer() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

std::string RayTracer::last_error() const {
  std::lock_guard<std::mutex> lock(impl_->error_mutex);
  return impl_->error;
}

// What Embree accepts (its RayK::valid(): coordinates and tnear within 1.844e18, tfar above
// -1.844e18); its Debian build asserts on anything else and aborts the process. Rays outside it
// (a NaN from a degenerate camera or shading frame) are answered as misses instead.
static bool traceable(glm::vec3 o, glm::vec3 d, float tmin, float tmax) {
  constexpr float kLarge = 1.8e18f;
  const bool finite_o = std::abs(o.x) <= kLarge && std::abs(o.y) <= kLarge && std::abs(o.z) <= kLarge;
  const bool finite_d = std::abs(d.x) <= kLarge && std::abs(d.y) <= kLarge && std::abs(d.z) <= kLarge;
  return finite_o && finite_d && std::abs(tmin) <= kLarge && tmax > -kLarge;
}

static void fill_ray(RTCRay& ray, glm::vec3 o, glm::vec3 d, float tmin, float tmax) {
  ray.org_x = o.x;
  ray.org_y = o.y;
  ray.org_z = o.z;
  ray.dir_x = d.x;
  ray.dir_y = d.y;
  ray.dir_z = d.z;
  ray.tnear = tmin;
  ray.tfar = tmax;
  ray.time = 0.0f;
  ray.mask = 0xffffffffu;
  ray.id = 0;
  ray.flags = 0;
}

Hit RayTracer::intersect(glm::vec3 origin, glm::vec3 direction, float tmin, float tmax) const {
  if (log_) log_ray(log_, LoggedRay::closest, 1, origin, direction, tmin, tmax);
  if (!traceable(origin, direction, tmin, tmax)) return Hit{};
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rayhit;
  fill_ray(rayhit.ray, origin, direction, tmin, tmax);
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rayhit);
  Hit hit;
  if (rayhit.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    hit.t = rayhit.ray.tfar;
    hit.mesh = rayhit.hit.geomID;
    hit.triangle = rayhit.hit.primID;
    hit.b1 = rayhit.hit.u;
    hit.b2 = rayhit.hit.v;
  }
  return hit;
}

bool RayTracer::occluded(glm::vec3 origin, glm::vec3 direction, float tmin, float tmax) const {
  if (log_) log_ray(log_, LoggedRay::shadow, 1, origin, direction, tmin, tmax);
  if (!traceable(origin, direction, tmin, tmax)) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  fill_ray(ray, origin, direction, tmin, tmax);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

void RayTracer::intersect16(const RayPacket16& packet, Hit hits[16]) const {
  if (log_)
    for (int i = 0; i < packet.active; ++i)
      log_ray(log_, LoggedRay::packet16, i == 0 ? uint8_t(packet.active) : 0, packet.origin[i], packet.direction[i],
              packet.tmin[i], 3.0e38f);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  for (int i = 0; i < 16; ++i) {
    // Inactive lanes repeat lane 0; untraceable lanes are inactive (and so misses).
    const int src = i < packet.active ? i : 0;
    valid[i] = i < packet.active && traceable(packet.origin[i], packet.direction[i], packet.tmin[i], 3.0e38f) ? -1 : 0;
    const glm::vec3 o = packet.origin[src];
    const glm::vec3 d = packet.direction[src];
    rh.ray.org_x[i] = o.x;
    rh.ray.org_y[i] = o.y;
    rh.ray.org_z[i] = o.z;
    rh.ray.dir_x[i] = d.x;
    rh.ray.dir_y[i] = d.y;
    rh.ray.dir_z[i] = d.z;
    rh.ray.tnear[i] = packet.tmin[src];
    rh.ray.tfar[i] = 3.0e38f;
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = 0xffffffffu;
    rh.ray.id[i] = unsigned(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(valid, impl_->scene, &context, &rh);
  for (int i = 0; i < packet.active; ++i) {
    Hit hit;
    if (rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID) {
      hit.t = rh.ray.tfar[i];
      hit.mesh = rh.hit.geomID[i];
      hit.triangle = rh.hit.primID[i];
      hit.b1 = rh.hit.u[i];
      hit.b2 = rh.hit.v[i];
    }
    hits[i] = hit;
  }
}

glm::vec3 offset_ray_origin(glm::vec3 p, glm::vec3 geometric_normal, glm::vec3 direction, float min_offset) {
  // Float coordinates carry about 2^-23 relative error and Embree's watertight test a few ulps
  // more; 2^-16 of the magnitude clears both with margin, with a floor for points near 0.
  const float magnitude = glm::max(glm::max(std::abs(p.x), std::abs(p.y)), glm::max(std::abs(p.z), 1e-20f));
  const float eps = glm::max(magnitude * (1.0f / 65536.0f), min_offset);
  const glm::vec3 n = glm::dot(geometric_normal, direction) < 0.0f ? -geometric_normal : geometric_normal;
  return p + eps * n;
}

}  // namespace fdof
