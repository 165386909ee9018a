// Embree 3 behind a small interface: one device with an error callback, one ROBUST scene
// with a triangle geometry per mesh (geometry id = mesh index), single rays for incoherent
// work and 16-wide packets for coherent camera rays.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <memory>
#include <string>
#include <vector>

#include "core/scene.h"

namespace fdof {

constexpr uint32_t kNoHit = 0xffffffffu;

struct Hit {
  float t = 0.0f;
  uint32_t mesh = kNoHit;  // kNoHit when the ray escaped
  uint32_t triangle = 0;
  float b1 = 0.0f, b2 = 0.0f;  // barycentrics of vertices 1 and 2
  bool valid() const { return mesh != kNoHit; }
};

// For benchmarks: every query a tracer issues, so that a bare loop can replay exactly them.
struct LoggedRay {
  enum Kind : uint8_t { closest, shadow, packet16 } kind;
  uint8_t lane_count;  // packet16: active lanes of the packet that starts here
  glm::vec3 origin;
  glm::vec3 direction;
  float tmin, tmax;
};
struct RayLog;  // per-thread buffers, defined in raytracer.cpp
RayLog* make_ray_log();
void destroy_ray_log(RayLog* log);
std::vector<LoggedRay> collect_ray_log(RayLog* log);  // all threads' rays, per thread in order

struct RayPacket16 {
  glm::vec3 origin[16];
  glm::vec3 direction[16];
  float tmin[16];
  int active = 16;  // the first `active` lanes are traced
};

class RayTracer {
 public:
  explicit RayTracer(const Scene& scene);  // builds the BVH; throws std::runtime_error on Embree errors
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  Hit intersect(glm::vec3 origin, glm::vec3 direction, float tmin, float tmax = 3.0e38f) const;
  bool occluded(glm::vec3 origin, glm::vec3 direction, float tmin, float tmax) const;
  // Coherent camera rays: Embree's packet path with the COHERENT context flag.
  void intersect16(const RayPacket16& packet, Hit hits[16]) const;

  // While a log is set, every query is appended to it (slow; benchmarks only).
  void set_ray_log(RayLog* log) { log_ = log; }

  // Scale of the scene, for ray-origin offsets: the largest coordinate magnitude of its bounds.
  float scene_extent() const { return extent_; }
  float min_offset() const { return extent_ * 1e-7f; }
  // The last error Embree reported through the device callback, empty if none.
  std::string last_error() const;

  struct Impl;  // Embree handles; public so the device's C error callback can reach it

 private:
  std::unique_ptr<Impl> impl_;
  float extent_ = 1.0f;
  RayLog* log_ = nullptr;
};

// A point just off the surface, on the side of `direction`, far enough to escape
// self-intersection at any scene scale: relative to the coordinate magnitude (float
// precision), never less than `min_offset` (pass RayTracer::min_offset()).
glm::vec3 offset_ray_origin(glm::vec3 p, glm::vec3 geometric_normal, glm::vec3 direction, float min_offset);

}  // namespace fdof
