#include "core/integrator.h"

#include <pmmintrin.h>
#include <xmmintrin.h>

#include <cmath>

#include "core/material.h"
#include "core/sampling.h"

namespace fdof {
namespace {

constexpr float kInfinity = 3.0e38f;

struct SurfacePoint {
  glm::vec3 p;
  glm::vec3 ng;  // geometric normal, unit, facing the incoming ray
  ShadingFrame frame;
  glm::vec2 uv;
  const Material* material;
};

float power_heuristic(float pdf_a, float pdf_b) {
  const float a = pdf_a * pdf_a;
  const float b = pdf_b * pdf_b;
  return a + b > 0.0f ? a / (a + b) : 0.0f;
}

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

SurfacePoint make_surface_point(const Scene& scene, const Hit& hit, glm::vec3 origin, glm::vec3 direction) {
  const Mesh& mesh = scene.meshes[hit.mesh];
  const glm::uvec3 tri = mesh.triangles[hit.triangle];
  const float b0 = 1.0f - hit.b1 - hit.b2;
  const glm::vec3 p0 = mesh.positions[tri.x];
  const glm::vec3 e1 = mesh.positions[tri.y] - p0;
  const glm::vec3 e2 = mesh.positions[tri.z] - p0;
  SurfacePoint sp;
  // Barycentric interpolation is more accurate than origin + t * direction far from the origin.
  sp.p = p0 + hit.b1 * e1 + hit.b2 * e2;
  (void)origin;
  glm::vec3 ng = glm::cross(e1, e2);
  const float ng_len = glm::length(ng);
  ng = ng_len > 0.0f ? ng / ng_len : -direction;
  if (glm::dot(ng, direction) > 0.0f) ng = -ng;
  sp.ng = ng;
  glm::vec3 ns = b0 * mesh.normals[tri.x] + hit.b1 * mesh.normals[tri.y] + hit.b2 * mesh.normals[tri.z];
  sp.uv = glm::vec2(0.0f);
  glm::vec3 tangent(0.0f);
  if (!mesh.uvs.empty()) {
    const glm::vec2 uv0 = mesh.uvs[tri.x];
    const glm::vec2 duv1 = mesh.uvs[tri.y] - uv0;
    const glm::vec2 duv2 = mesh.uvs[tri.z] - uv0;
    sp.uv = uv0 + hit.b1 * duv1 + hit.b2 * duv2;
    const float det = duv1.x * duv2.y - duv1.y * duv2.x;
    if (std::abs(det) > 1e-20f) tangent = (e1 * duv2.y - e2 * duv1.y) / det;
  }
  sp.material = &scene.materials[mesh.material];
  const float ns_len = glm::length(ns);
  ns = ns_len > 0.0f && std::isfinite(ns_len) ? ns / ns_len : ng;
  if (glm::dot(ns, ng) < 0.0f) ns = -ns;  // two-sided shading: the shading normal faces the viewer
  if (sp.material->normal_texture >= 0 && !mesh.uvs.empty()) {
    const ShadingFrame f = make_frame(ns, tangent);
    const glm::vec4 t = eval_texture(scene.textures[sp.material->normal_texture], sp.uv);
    glm::vec3 local(2.0f * t.x - 1.0f, 2.0f * t.y - 1.0f, 2.0f * t.z - 1.0f);
    local.x *= sp.material->normal_scale;
    local.y *= sp.material->normal_scale;
    const glm::vec3 mapped = local.x * f.t + local.y * f.b + local.z * f.n;
    const float len = glm::length(mapped);
    if (len > 1e-6f && std::isfinite(len)) {
      glm::vec3 n = mapped / len;
      // Keep the mapped normal on the viewer's side so that neither side of the shading
      // hemisphere test loses the whole lobe.
      if (glm::dot(n, ng) > 0.05f) ns = n;
    }
  }
  sp.frame = make_frame(ns, tangent);
  return sp;
}

Bsdf eval_material(const Scene& scene, const Material& m, glm::vec2 uv) {
  glm::vec3 base = m.base_color;
  if (m.base_color_texture >= 0) base *= glm::vec3(eval_texture(scene.textures[m.base_color_texture], uv));
  float metallic = m.metallic;
  float roughness = m.roughness;
  if (m.metallic_roughness_texture >= 0) {
    const glm::vec4 t = eval_texture(scene.textures[m.metallic_roughness_texture], uv);
    roughness *= t.y;
    metallic *= t.z;
  }
  return make_bsdf(m, base, metallic, roughness);
}

// Emission seen from direction -wo at a surface point, zero from the back of an emitter.
glm::vec3 emitted(const Scene& scene, const LightSet& lights, const Hit& hit, const SurfacePoint& sp, glm::vec3 wo,
                  float* cos_light) {
  *cos_light = 0.0f;
  if (!material_is_emissive(scene, *sp.material)) return glm::vec3(0.0f);
  const int first = lights.first_emitter_of_mesh[hit.mesh];
  if (first < 0) return glm::vec3(0.0f);
  const glm::vec3 front = lights.triangles[size_t(first) + hit.triangle].front;
  const float c = glm::dot(front, wo);
  if (c <= 0.0f) return glm::vec3(0.0f);
  *cos_light = c;
  return eval_emission(scene, *sp.material, sp.uv);
}

struct PathState {
  glm::vec3 radiance{0.0f};
  glm::vec3 normal{0.0f};
  glm::vec3 albedo{0.0f};
  float coverage = 0.0f;
};

// Continues a path whose camera ray (origin, direction) hit `hit` (or missed).
PathState trace_path(const SceneContext& ctx, const TraceSettings& settings, glm::vec3 origin, glm::vec3 direction,
                     Hit hit, Rng& rng, RayCounts& rays) {
  const Scene& scene = *ctx.scene;
  const LightSet& lights = ctx.lights;
  const RayTracer& tracer = *ctx.tracer;
  const float min_offset = tracer.min_offset();
  PathState out;
  glm::vec3 beta(1.0f);
  float prev_bsdf_pdf = 0.0f;  // 0 for the camera ray: emission seen directly takes full weight
  const int max_vertices = settings.bounces + 1;

  for (int vertex = 1;; ++vertex) {
    if (!hit.valid()) {
      if (lights.has_environment()) {
        const float w = prev_bsdf_pdf > 0.0f ? power_heuristic(prev_bsdf_pdf, pdf_environment(lights)) : 1.0f;
        out.radiance += beta * lights.environment * w;
      }
      break;
    }
    const glm::vec3 wo = -direction;
    const SurfacePoint sp = make_surface_point(scene, hit, origin, direction);
    float cos_light = 0.0f;
    const glm::vec3 le = emitted(scene, lights, hit, sp, wo, &cos_light);
    if (le.x > 0.0f || le.y > 0.0f || le.z > 0.0f) {
      float w = 1.0f;
      if (prev_bsdf_pdf > 0.0f) {
        w = power_heuristic(prev_bsdf_pdf, pdf_emissive_triangle(lights, hit.mesh, hit.triangle, hit.t, cos_light));
      }
      out.radiance += beta * le * w;
    }
    if (vertex > max_vertices) break;

    const Bsdf bsdf = eval_material(scene, *sp.material, sp.uv);
    if (vertex == 1) {
      out.normal = sp.frame.n;
      out.albedo = bsdf.diffuse + bsdf.f0 * (1.0f - glm::vec3(bsdf.diffuse));
      out.coverage = 1.0f;
    }

    // Next-event estimation.
    if (!lights.empty()) {
      const float u_select = rng.next_float();
      const glm::vec2 u(rng.next_float(), rng.next_float());
      const LightSample ls = sample_light(lights, scene, sp.p, u_select, u);
      if (ls.pdf > 0.0f && glm::dot(ls.wi, sp.ng) > 0.0f) {
        const BsdfEval be = eval_bsdf(bsdf, sp.frame, wo, ls.wi);
        const glm::vec3 f = be.f_cos;
        if (f.x > 0.0f || f.y > 0.0f || f.z > 0.0f) {
          const glm::vec3 o = offset_ray_origin(sp.p, sp.ng, ls.wi, min_offset);
          // Stop short of the emitter's own surface.
          const float tmax = ls.distance >= kInfinity ? kInfinity : ls.distance * (1.0f - 1e-4f);
          ++rays.shadow;
          if (!tracer.occluded(o, ls.wi, 0.0f, tmax)) {
            if (ls.delta) {
              out.radiance += beta * f * ls.radiance / ls.pdf;
            } else {
              const float w = power_heuristic(ls.pdf, be.pdf);
              out.radiance += beta * f * ls.radiance * (w / ls.pdf);
            }
          }
        }
      }
    }

    // BSDF sampling: finds emitters for MIS at this vertex and continues the path.
    const glm::vec2 u(rng.next_float(), rng.next_float());
    const BsdfSample bs = sample_bsdf(bsdf, sp.frame, wo, u, rng.next_float());
    if (!bs.valid() || glm::dot(bs.wi, sp.ng) <= 0.0f) break;
    beta *= bs.weight;
    if (!finite(beta) || (beta.x <= 0.0f && beta.y <= 0.0f && beta.z <= 0.0f)) break;
    // Russian roulette after the third vertex keeps long paths affordable.
    if (vertex >= 3) {
      const float q = std::min(std::max(std::max(beta.x, beta.y), beta.z), 0.95f);
      if (rng.next_float() >= q) break;
      beta /= q;
    }
    prev_bsdf_pdf = bs.pdf;
    origin = offset_ray_origin(sp.p, sp.ng, bs.wi, min_offset);
    direction = bs.wi;
    ++rays.bounce;
    hit = tracer.intersect(origin, direction, 0.0f);
  }
  if (!finite(out.radiance)) out.radiance = glm::vec3(0.0f);
  return out;
}

}  // namespace

void set_ftz_daz() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

std::unique_ptr<SceneContext> make_scene_context(const Scene& scene) {
  auto ctx = std::make_unique<SceneContext>();
  ctx->scene = &scene;
  ctx->tracer = std::make_unique<RayTracer>(scene);
  ctx->lights = make_light_set(scene);
  return ctx;
}

RadianceEstimate estimate_radiance(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                                   std::span<const CameraSample> samples, uint64_t rng_key, uint32_t first_index) {
  RadianceEstimate est;
  // Welford's running mean and variance: stable for many samples of very different sizes.
  glm::dvec3 mean(0.0), m2(0.0);
  glm::dvec3 normal(0.0), albedo(0.0);
  double coverage = 0.0;
  int n = 0;
  RayPacket16 packet;
  Hit hits[16];
  for (size_t start = 0; start < samples.size(); start += 16) {
    const int count = int(std::min<size_t>(16, samples.size() - start));
    packet.active = count;
    for (int i = 0; i < count; ++i) {
      const Ray ray = generate_camera_ray(camera, samples[start + i].film, samples[start + i].lens);
      packet.origin[i] = ray.origin;
      packet.direction[i] = ray.direction;
      packet.tmin[i] = ray.tmin;
    }
    context.tracer->intersect16(packet, hits);
    est.rays.camera += uint64_t(count);
    for (int i = 0; i < count; ++i) {
      Rng rng(hash_keys(rng_key, uint64_t(first_index) + start + size_t(i)), 0);
      const PathState path = trace_path(context, settings, packet.origin[i], packet.direction[i], hits[i], rng, est.rays);
      ++n;
      const glm::dvec3 x(path.radiance);
      const glm::dvec3 delta = x - mean;
      mean += delta / double(n);
      m2 += delta * (x - mean);
      normal += glm::dvec3(path.normal);
      albedo += glm::dvec3(path.albedo);
      coverage += path.coverage;
    }
  }
  est.count = n;
  if (n > 0) {
    est.mean = glm::vec3(mean);
    est.variance = n > 1 ? glm::vec3(m2 / double(n - 1)) : glm::vec3(0.0f);
    est.normal = glm::vec3(normal / double(n));
    est.albedo = glm::vec3(albedo / double(n));
    est.coverage = float(coverage / double(n));
  }
  return est;
}

}  // namespace fdof
