// The radiance estimator every method shares: a unidirectional path tracer with next-event
// estimation and multiple importance sampling (power heuristic), fed camera samples.
#pragma once
#include <atomic>
#include <cstdint>
#include <glm/glm.hpp>
#include <memory>
#include <span>

#include "core/camera.h"
#include "core/lights.h"
#include "core/raytracer.h"
#include "core/scene.h"

namespace fdof {

// Counts of the Embree queries a piece of work issued.
struct RayCounts {
  uint64_t camera = 0;  // primary rays
  uint64_t shadow = 0;  // next-event-estimation visibility queries
  uint64_t bounce = 0;  // BSDF-sampled continuation rays
  RayCounts& operator+=(const RayCounts& o) {
    camera += o.camera;
    shadow += o.shadow;
    bounce += o.bounce;
    return *this;
  }
  uint64_t total() const { return camera + shadow + bounce; }
};

// Per-hit shading data laid out for the path tracer (defined in integrator.cpp).
struct ShadingTables;

// Everything needed to trace: the scene, its BVH and its lights. Build once per scene; the
// camera changes freely (the viewer drags focus and aperture without rebuilding this).
// The scene must stay unchanged while a context built from it is in use.
struct SceneContext {
  const Scene* scene = nullptr;
  std::unique_ptr<RayTracer> tracer;
  LightSet lights;
  // Built by make_scene_context: each triangle's hit data in one record and each mesh's
  // material facts, so that shading a hit reads one record instead of the scattered
  // index, position, normal and uv arrays.
  std::shared_ptr<const ShadingTables> shading;
};
std::unique_ptr<SceneContext> make_scene_context(const Scene& scene);

// A point on a sensor (film, in continuous pixel coordinates) and on the lens (unit square).
struct CameraSample {
  glm::vec2 film{0.0f};
  glm::vec2 lens{0.0f};
};

struct TraceSettings {
  int bounces = 1;  // 0 = direct lighting only; N = paths with up to N indirect bounces
};

// Mean radiance of the samples and the unbiased sample variance of a single sample's
// radiance (per channel, in double: the square of a radiance near the float limit is past it);
// the variance of the mean is variance / count. First-hit aovs
// are averaged over the samples (miss = zero normal, zero albedo, zero coverage).
struct RadianceEstimate {
  glm::vec3 mean{0.0f};
  glm::dvec3 variance{0.0};
  int count = 0;
  glm::vec3 normal{0.0f};
  glm::vec3 albedo{0.0f};
  float coverage = 0.0f;
  RayCounts rays;
};

// Traces one path per camera sample. Sample i's path draws its random numbers from a stream
// keyed by (rng_key, first_index + i), so the same keys give the same result on any thread and
// however the samples are split into calls. Camera rays go in packets of 16.
RadianceEstimate estimate_radiance(const SceneContext& context, const Camera& camera,
                                   const TraceSettings& settings, std::span<const CameraSample> samples,
                                   uint64_t rng_key, uint32_t first_index = 0);

// A camera sample with the key of its path's random stream: its path draws from the stream
// (rng_key, index), exactly as sample `index` of estimate_radiance(..., rng_key, 0) does.
struct KeyedCameraSample {
  CameraSample sample;
  uint64_t rng_key = 0;
  uint32_t index = 0;
};

// One path's radiance and its first hit's aovs (a miss: zero normal, albedo and coverage).
struct PathRadiance {
  glm::vec3 radiance{0.0f};
  float coverage = 0.0f;
  glm::vec3 normal{0.0f};
  glm::vec3 albedo{0.0f};
};

// Traces one path per sample (camera rays in packets of 16) and writes each path's radiance:
// for methods that keep samples apart, such as the adaptive renderer's image samples.
void trace_camera_samples(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                          std::span<const KeyedCameraSample> samples, std::span<PathRadiance> out, RayCounts& rays);

// The direct light along one camera ray, with little noise, for measurements of the radiance
// field itself (the lens variance of `fdof validate`): the emission seen at the first hit plus
// next-event estimation of every light there, without BSDF sampling: each punctual light once,
// exactly, and the emitters and environment by one light sample per entry of `area_numbers`
// (u_select, u.x, u.y in [0, 1)), drawn within their share of the light distribution. Passing
// the same stratified numbers for every ray of a pixel makes the noise common to all of them.
// Unbiased for the direct light of any non-delta BSDF, as the path tracer with bounces = 0.
glm::vec3 trace_direct_light(const SceneContext& context, const Ray& ray, std::span<const glm::vec3> area_numbers,
                             RayCounts& rays);

// Depth written where a pixel's ray escapes the scene: finite, larger than any scene depth.
constexpr float kMissDepth = 3.0e38f;

// Sets flush-to-zero and denormals-are-zero on the calling thread (Embree's advice for speed).
void set_ftz_daz();

}  // namespace fdof
