#include "core/integrator.h"

#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "core/material.h"
#include "core/sampling.h"

namespace fdof {

// One triangle's hit data, copied out of its mesh's arrays (two cache lines instead of an index
// fetch followed by up to nine scattered vertex reads). Every field holds exactly the value the
// shading code would otherwise compute from the mesh, so results do not change.
struct alignas(64) TriangleRecord {
  glm::vec3 p0{0.0f}, e1{0.0f}, e2{0.0f};  // p = p0 + b1 e1 + b2 e2
  glm::vec3 ng{0.0f};                      // unit geometric normal (valid only if ng_valid)
  glm::vec3 n0{0.0f}, n1{0.0f}, n2{0.0f};  // vertex shading normals
  glm::vec2 uv0{0.0f}, duv1{0.0f}, duv2{0.0f};
  glm::vec3 tangent{0.0f};  // dp/du, zero without uvs or for a degenerate uv mapping
  uint32_t ng_valid = 0;    // the triangle has a nonzero area
};
static_assert(sizeof(TriangleRecord) == 128);

// A mesh's material facts, looked up once per scene instead of once per hit.
struct MeshShading {
  const Material* material = nullptr;
  const TriangleRecord* triangles = nullptr;
  const Texture* base_color = nullptr;
  const Texture* metallic_roughness = nullptr;
  const Texture* normal = nullptr;  // only with uvs: the map needs the uv tangent frame
  int first_emitter = -1;           // index of triangle 0 in LightSet::triangles; -1 = does not emit
  bool has_uvs = false;
};

struct ShadingTables {
  std::vector<TriangleRecord> triangles;  // all meshes' triangles, mesh after mesh
  std::vector<MeshShading> meshes;
};

namespace {

constexpr float kInfinity = 3.0e38f;

struct SurfacePoint {
  glm::vec3 p;
  glm::vec3 ng;  // geometric normal, unit, facing the incoming ray
  ShadingFrame frame;
  glm::vec2 uv;
};

float power_heuristic(float pdf_a, float pdf_b) {
  const float a = pdf_a * pdf_a;
  const float b = pdf_b * pdf_b;
  return a + b > 0.0f ? a / (a + b) : 0.0f;
}

bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::shared_ptr<const ShadingTables> make_shading_tables(const Scene& scene, const LightSet& lights) {
  auto tables = std::make_shared<ShadingTables>();
  size_t total = 0;
  for (const Mesh& mesh : scene.meshes) total += mesh.triangles.size();
  tables->triangles.resize(total);
  tables->meshes.resize(scene.meshes.size());
  size_t next = 0;
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const Mesh& mesh = scene.meshes[m];
    const Material& material = scene.materials[mesh.material];
    MeshShading& ms = tables->meshes[m];
    ms.material = &material;
    ms.triangles = tables->triangles.data() + next;
    ms.has_uvs = !mesh.uvs.empty();
    if (material.base_color_texture >= 0) ms.base_color = &scene.textures[material.base_color_texture];
    if (material.metallic_roughness_texture >= 0)
      ms.metallic_roughness = &scene.textures[material.metallic_roughness_texture];
    if (material.normal_texture >= 0 && ms.has_uvs) ms.normal = &scene.textures[material.normal_texture];
    if (material_is_emissive(scene, material) && m < lights.first_emitter_of_mesh.size())
      ms.first_emitter = lights.first_emitter_of_mesh[m];
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const glm::uvec3 tri = mesh.triangles[t];
      TriangleRecord& r = tables->triangles[next + t];
      r.p0 = mesh.positions[tri.x];
      r.e1 = mesh.positions[tri.y] - r.p0;
      r.e2 = mesh.positions[tri.z] - r.p0;
      const glm::vec3 ng = glm::cross(r.e1, r.e2);
      const float ng_len = glm::length(ng);
      r.ng_valid = ng_len > 0.0f ? 1u : 0u;
      if (r.ng_valid) r.ng = ng / ng_len;
      r.n0 = mesh.normals[tri.x];
      r.n1 = mesh.normals[tri.y];
      r.n2 = mesh.normals[tri.z];
      if (ms.has_uvs) {
        r.uv0 = mesh.uvs[tri.x];
        r.duv1 = mesh.uvs[tri.y] - r.uv0;
        r.duv2 = mesh.uvs[tri.z] - r.uv0;
        const float det = r.duv1.x * r.duv2.y - r.duv1.y * r.duv2.x;
        if (std::abs(det) > 1e-20f) r.tangent = (r.e1 * r.duv2.y - r.e2 * r.duv1.y) / det;
      }
    }
    next += mesh.triangles.size();
  }
  return tables;
}

// Brings a hit's record toward the cache ahead of its shading.
inline void prefetch_record(const ShadingTables& tables, const Hit& hit) {
  const TriangleRecord* r = tables.meshes[hit.mesh].triangles + hit.triangle;
  __builtin_prefetch(r);
  __builtin_prefetch(reinterpret_cast<const char*>(r) + 64);
}

SurfacePoint make_surface_point(const MeshShading& ms, const Hit& hit, glm::vec3 direction) {
  const TriangleRecord& r = ms.triangles[hit.triangle];
  const float b0 = 1.0f - hit.b1 - hit.b2;
  SurfacePoint sp;
  // Barycentric interpolation is more accurate than origin + t * direction far from the origin.
  sp.p = r.p0 + hit.b1 * r.e1 + hit.b2 * r.e2;
  glm::vec3 ng = r.ng_valid ? r.ng : -direction;
  if (glm::dot(ng, direction) > 0.0f) ng = -ng;
  sp.ng = ng;
  glm::vec3 ns = b0 * r.n0 + hit.b1 * r.n1 + hit.b2 * r.n2;
  sp.uv = ms.has_uvs ? r.uv0 + hit.b1 * r.duv1 + hit.b2 * r.duv2 : glm::vec2(0.0f);
  const float ns_len = glm::length(ns);
  ns = ns_len > 0.0f && std::isfinite(ns_len) ? ns / ns_len : ng;
  if (glm::dot(ns, ng) < 0.0f) ns = -ns;  // two-sided shading: the shading normal faces the viewer
  if (ms.normal) {
    const Material& m = *ms.material;
    const ShadingFrame f = make_frame(ns, r.tangent);
    const glm::vec4 t = eval_texture(*ms.normal, sp.uv);
    glm::vec3 local(2.0f * t.x - 1.0f, 2.0f * t.y - 1.0f, 2.0f * t.z - 1.0f);
    local.x *= m.normal_scale;
    local.y *= m.normal_scale;
    const glm::vec3 mapped = local.x * f.t + local.y * f.b + local.z * f.n;
    const float len = glm::length(mapped);
    if (len > 1e-6f && std::isfinite(len)) {
      glm::vec3 n = mapped / len;
      // Keep the mapped normal on the viewer's side so that neither side of the shading
      // hemisphere test loses the whole lobe.
      if (glm::dot(n, ng) > 0.05f) {
        sp.frame = make_frame(n, r.tangent);
        return sp;
      }
    }
    sp.frame = f;  // the unperturbed frame, already built
    return sp;
  }
  sp.frame = make_frame(ns, r.tangent);
  return sp;
}

// The uv of a hit, for the vertices that need nothing else.
inline glm::vec2 hit_uv(const MeshShading& ms, const Hit& hit) {
  if (!ms.has_uvs) return glm::vec2(0.0f);
  const TriangleRecord& r = ms.triangles[hit.triangle];
  return r.uv0 + hit.b1 * r.duv1 + hit.b2 * r.duv2;
}

Bsdf eval_material(const MeshShading& ms, glm::vec2 uv) {
  const Material& m = *ms.material;
  glm::vec3 base = m.base_color;
  if (ms.base_color) base *= glm::vec3(eval_texture(*ms.base_color, uv));
  float metallic = m.metallic;
  float roughness = m.roughness;
  if (ms.metallic_roughness) {
    const glm::vec4 t = eval_texture(*ms.metallic_roughness, uv);
    roughness *= t.y;
    metallic *= t.z;
  }
  return make_bsdf(m, base, metallic, roughness);
}

// Adds the emission seen from direction -wo at a hit (zero from the back of an emitter), with
// its MIS weight against light sampling from the previous vertex `prev`. `uv_of_hit` is only
// called for textured emission.
template <class UvFn>
inline void add_emission(const SceneContext& ctx, const MeshShading& ms, const Hit& hit, glm::vec3 wo,
                         glm::vec3 beta, float prev_bsdf_pdf, const ShadingSite& prev, UvFn&& uv_of_hit,
                         glm::vec3& radiance) {
  if (ms.first_emitter < 0) return;
  const LightSet& lights = ctx.lights;
  const glm::vec3 front = lights.triangles[size_t(ms.first_emitter) + hit.triangle].front;
  const float cos_light = glm::dot(front, wo);
  if (cos_light <= 0.0f) return;
  const glm::vec2 uv = ms.material->emissive_texture >= 0 ? uv_of_hit() : glm::vec2(0.0f);
  const glm::vec3 le = eval_emission(*ctx.scene, *ms.material, uv);
  if (le.x > 0.0f || le.y > 0.0f || le.z > 0.0f) {
    float w = 1.0f;
    if (prev_bsdf_pdf > 0.0f) {
      w = power_heuristic(prev_bsdf_pdf, pdf_emissive_triangle(lights, hit.mesh, hit.triangle, prev, hit.t, cos_light));
    }
    radiance += beta * le * w;
  }
}

struct PathState {
  glm::vec3 radiance{0.0f};
  glm::vec3 normal{0.0f};
  glm::vec3 albedo{0.0f};
  float coverage = 0.0f;
};

// A next-event-estimation query held back until the continuation ray has been issued, so that
// the next hit's record loads while the shadow ray traverses.
struct PendingShadow {
  glm::vec3 origin{0.0f};
  glm::vec3 direction{0.0f};
  float tmax = 0.0f;
  glm::vec3 contribution{0.0f};  // added to the radiance if the segment is unoccluded
  bool active = false;
};

// Continues a path whose camera ray (origin, direction) hit `hit` (or missed).
PathState trace_path(const SceneContext& ctx, const TraceSettings& settings, glm::vec3 origin, glm::vec3 direction,
                     Hit hit, Rng& rng, RayCounts& rays) {
  const Scene& scene = *ctx.scene;
  const LightSet& lights = ctx.lights;
  const RayTracer& tracer = *ctx.tracer;
  const ShadingTables& tables = *ctx.shading;
  const float min_offset = tracer.min_offset();
  PathState out;
  glm::vec3 beta(1.0f);
  float prev_bsdf_pdf = 0.0f;  // 0 for the camera ray: emission seen directly takes full weight
  ShadingSite prev;            // the vertex the BSDF ray left from, where light sampling was done
  const int max_vertices = settings.bounces + 1;
  PendingShadow shadow;
  const auto flush_shadow = [&] {
    if (!shadow.active) return;
    shadow.active = false;
    ++rays.shadow;
    if (!tracer.occluded(shadow.origin, shadow.direction, 0.0f, shadow.tmax)) out.radiance += shadow.contribution;
  };

  for (int vertex = 1;; ++vertex) {
    if (!hit.valid()) {
      if (lights.has_environment()) {
        const float w = prev_bsdf_pdf > 0.0f ? power_heuristic(prev_bsdf_pdf, pdf_environment(lights, prev)) : 1.0f;
        out.radiance += beta * lights.environment * w;
      }
      break;
    }
    const glm::vec3 wo = -direction;
    const MeshShading& ms = tables.meshes[hit.mesh];
    if (vertex > max_vertices) {
      // The path ends here: only emission counts, and most surfaces have none.
      add_emission(ctx, ms, hit, wo, beta, prev_bsdf_pdf, prev, [&] { return hit_uv(ms, hit); }, out.radiance);
      break;
    }
    const SurfacePoint sp = make_surface_point(ms, hit, direction);
    add_emission(ctx, ms, hit, wo, beta, prev_bsdf_pdf, prev, [&] { return sp.uv; }, out.radiance);

    const Bsdf bsdf = eval_material(ms, sp.uv);
    if (vertex == 1) {
      out.normal = sp.frame.n;
      out.albedo = bsdf.diffuse + bsdf.f0 * (1.0f - glm::vec3(bsdf.diffuse));
      out.coverage = 1.0f;
    }

    // Next-event estimation; its shadow ray is traced after the continuation ray.
    if (!lights.empty()) {
      const float u_select = rng.next_float();
      const glm::vec2 u(rng.next_float(), rng.next_float());
      const LightSample ls = sample_light(lights, scene, ShadingSite{sp.p, sp.ng}, u_select, u);
      if (ls.pdf > 0.0f && glm::dot(ls.wi, sp.ng) > 0.0f) {
        const BsdfEval be = eval_bsdf(bsdf, sp.frame, wo, ls.wi);
        const glm::vec3 f = be.f_cos;
        if (f.x > 0.0f || f.y > 0.0f || f.z > 0.0f) {
          shadow.origin = offset_ray_origin(sp.p, sp.ng, ls.wi, min_offset);
          shadow.direction = ls.wi;
          // Stop short of the emitter's own surface.
          shadow.tmax = ls.distance >= kInfinity ? kInfinity : ls.distance * (1.0f - 1e-4f);
          if (ls.delta) {
            shadow.contribution = beta * f * ls.radiance / ls.pdf;
          } else {
            const float w = power_heuristic(ls.pdf, be.pdf);
            shadow.contribution = beta * f * ls.radiance * (w / ls.pdf);
          }
          shadow.active = true;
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
    prev = ShadingSite{sp.p, sp.ng};
    origin = offset_ray_origin(sp.p, sp.ng, bs.wi, min_offset);
    direction = bs.wi;
    ++rays.bounce;
    hit = tracer.intersect(origin, direction, 0.0f);
    if (hit.valid() && vertex + 1 <= max_vertices) prefetch_record(tables, hit);
    flush_shadow();
  }
  flush_shadow();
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
  ctx->shading = make_shading_tables(scene, ctx->lights);
  return ctx;
}

void trace_camera_samples(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                          std::span<const KeyedCameraSample> samples, std::span<PathRadiance> out, RayCounts& rays) {
  if (!context.shading || context.shading->meshes.size() != context.scene->meshes.size())
    throw std::invalid_argument("trace_camera_samples: SceneContext not built by make_scene_context");
  if (out.size() < samples.size()) throw std::invalid_argument("trace_camera_samples: output span too short");
  RayPacket16 packet;
  Hit hits[16];
  for (size_t start = 0; start < samples.size(); start += 16) {
    const int count = int(std::min<size_t>(16, samples.size() - start));
    packet.active = count;
    for (int i = 0; i < count; ++i) {
      const CameraSample& cs = samples[start + i].sample;
      const Ray ray = generate_camera_ray(camera, cs.film, cs.lens);
      packet.origin[i] = ray.origin;
      packet.direction[i] = ray.direction;
      packet.tmin[i] = ray.tmin;
    }
    context.tracer->intersect16(packet, hits);
    rays.camera += uint64_t(count);
    for (int i = 0; i < count; ++i)
      if (hits[i].valid()) prefetch_record(*context.shading, hits[i]);
    for (int i = 0; i < count; ++i) {
      const KeyedCameraSample& ks = samples[start + i];
      Rng rng(hash_keys(ks.rng_key, uint64_t(ks.index)), 0);
      const PathState path = trace_path(context, settings, packet.origin[i], packet.direction[i], hits[i], rng, rays);
      out[start + i] = {path.radiance, path.coverage, path.normal, path.albedo};
    }
  }
}

glm::vec3 trace_direct_light(const SceneContext& context, const Ray& ray, std::span<const glm::vec3> area_numbers,
                             RayCounts& rays) {
  if (!context.shading || context.shading->meshes.size() != context.scene->meshes.size())
    throw std::invalid_argument("trace_direct_light: SceneContext not built by make_scene_context");
  const Scene& scene = *context.scene;
  const LightSet& lights = context.lights;
  const RayTracer& tracer = *context.tracer;
  ++rays.camera;
  const Hit hit = tracer.intersect(ray.origin, ray.direction, ray.tmin);
  if (!hit.valid()) return lights.has_environment() ? lights.environment : glm::vec3(0.0f);
  const MeshShading& ms = context.shading->meshes[hit.mesh];
  const glm::vec3 wo = -ray.direction;
  const SurfacePoint sp = make_surface_point(ms, hit, ray.direction);
  glm::vec3 radiance(0.0f);
  // prev_bsdf_pdf = 0: the emission seen directly takes its full weight.
  add_emission(context, ms, hit, wo, glm::vec3(1.0f), 0.0f, ShadingSite{}, [&] { return sp.uv; }, radiance);
  if (lights.empty()) return radiance;
  const Bsdf bsdf = eval_material(ms, sp.uv);
  const auto add_light = [&](const LightSample& ls, float weight) {
    if (!(ls.pdf > 0.0f) || glm::dot(ls.wi, sp.ng) <= 0.0f) return;
    const glm::vec3 f = eval_bsdf(bsdf, sp.frame, wo, ls.wi).f_cos;
    if (!(f.x > 0.0f || f.y > 0.0f || f.z > 0.0f)) return;
    ++rays.shadow;
    const float tmax = ls.distance >= kInfinity ? kInfinity : ls.distance * (1.0f - 1e-4f);
    if (tracer.occluded(offset_ray_origin(sp.p, sp.ng, ls.wi, tracer.min_offset()), ls.wi, 0.0f, tmax)) return;
    const glm::vec3 c = f * ls.radiance * (weight / ls.pdf);
    if (finite(c)) radiance += c;
  };
  // Every punctual light that emits, once.
  const size_t n_punctual = lights.punctual.size();
  for (size_t i = 0; i < n_punctual; ++i)
    if (lights.pmf[i] > 0.0f) add_light(sample_light_entry(lights, scene, i, sp.p, glm::vec2(0.5f)), 1.0f);
  // The rest of the global distribution (emitters, environment), by the numbers given: u.x in
  // [0, 1) picks entry i past the punctual lights with probability pmf[i] / rest.
  const float punctual_mass = n_punctual > 0 ? lights.cdf[n_punctual - 1] : 0.0f;
  const float rest = 1.0f - punctual_mass;
  if (rest > 1e-6f && !area_numbers.empty()) {
    const float weight = rest / float(area_numbers.size());
    for (const glm::vec3& u : area_numbers) {
      const float u_select = std::min(punctual_mass + u.x * rest, std::nextafter(1.0f, 0.0f));
      const size_t index = std::min(std::max(pick_global_entry(lights, u_select), n_punctual), lights.cdf.size() - 1);
      if (lights.pmf[index] > 0.0f)
        add_light(sample_light_entry(lights, scene, index, sp.p, glm::vec2(u.y, u.z)), weight / lights.pmf[index]);
    }
  }
  return finite(radiance) ? radiance : glm::vec3(0.0f);
}

RadianceEstimate estimate_radiance(const SceneContext& context, const Camera& camera, const TraceSettings& settings,
                                   std::span<const CameraSample> samples, uint64_t rng_key, uint32_t first_index) {
  if (!context.shading || context.shading->meshes.size() != context.scene->meshes.size())
    throw std::invalid_argument("estimate_radiance: SceneContext not built by make_scene_context");
  RadianceEstimate est;
  // Welford's running mean and variance: stable for many samples of very different sizes.
  glm::dvec3 mean(0.0), m2(0.0);
  glm::dvec3 normal(0.0), albedo(0.0);
  double coverage = 0.0;
  int n = 0;
  KeyedCameraSample keyed[16];
  PathRadiance paths[16];
  for (size_t start = 0; start < samples.size(); start += 16) {
    const size_t count = std::min<size_t>(16, samples.size() - start);
    for (size_t i = 0; i < count; ++i) keyed[i] = {samples[start + i], rng_key, uint32_t(first_index + start + i)};
    trace_camera_samples(context, camera, settings, std::span(keyed, count), std::span(paths, count), est.rays);
    for (size_t i = 0; i < count; ++i) {
      ++n;
      const glm::dvec3 x(paths[i].radiance);
      const glm::dvec3 delta = x - mean;
      mean += delta / double(n);
      m2 += delta * (x - mean);
      normal += glm::dvec3(paths[i].normal);
      albedo += glm::dvec3(paths[i].albedo);
      coverage += paths[i].coverage;
    }
  }
  est.count = n;
  if (n > 0) {
    est.mean = glm::vec3(mean);
    est.variance = n > 1 ? m2 / double(n - 1) : glm::dvec3(0.0);
    est.normal = glm::vec3(normal / double(n));
    est.albedo = glm::vec3(albedo / double(n));
    est.coverage = float(coverage / double(n));
  }
  return est;
}

}  // namespace fdof
