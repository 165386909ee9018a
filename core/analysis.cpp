#include "core/analysis.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/aperture_spectrum.h"
#include "core/material.h"
#include "core/occlusion.h"
#include "core/sampling.h"
#include "core/texture_bandwidth.h"

namespace fdof {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr float kPi = 3.14159265358979f;
// Angular bandwidth of a Lambertian reflector: the clamped cosine's spectrum lies within about one
// cycle per radian (Ramamoorthi and Hanrahan 2001: three spherical-harmonic bands).
constexpr float kDiffuseAngularBandwidth = 1.0f;  // cycles per radian
// Relative energy of the slow variation of diffuse shading over a surface.
constexpr float kShadingContrast2 = 0.01f;
constexpr int kMaxLightPoints = 4;

// A light as seen by the illumination stage: a point (or a direction) and its size.
struct LightPoint {
  bool directional = false;
  glm::vec3 position{0.0f};   // or the direction toward the light for directional lights
  glm::vec3 radiant{0.0f};    // intensity (W/sr) for points, irradiance for directional, L*area for areas
  float size = 0.0f;          // metres across (0 = point)
  bool area = false;
  glm::vec3 normal{0.0f};     // area lights: emitting side
  int mesh = -1;              // area lights: the emitting mesh (it does not light itself)
};

std::vector<LightPoint> collect_light_points(const Scene& scene, const LightSet& lights) {
  std::vector<std::pair<float, LightPoint>> all;
  for (const PunctualLight& l : scene.lights) {
    LightPoint p;
    p.directional = l.type == LightType::directional;
    p.position = p.directional ? -l.direction : l.position;
    p.radiant = l.color * l.intensity;
    all.push_back({luminance(p.radiant) * (p.directional ? 100.0f : 1.0f), p});
  }
  // Emissive meshes as one light each, at their area-weighted centroid.
  std::vector<glm::vec3> centroid(scene.meshes.size(), glm::vec3(0.0f)), normal(scene.meshes.size(), glm::vec3(0.0f));
  std::vector<float> area(scene.meshes.size(), 0.0f);
  std::vector<Bounds> extent(scene.meshes.size());
  for (const EmissiveTriangle& t : lights.triangles) {
    const glm::vec3 c = t.p0 + (t.e1 + t.e2) / 3.0f;
    centroid[t.mesh] += c * t.area;
    normal[t.mesh] += t.front * t.area;
    area[t.mesh] += t.area;
    extent[t.mesh].extend(t.p0);
    extent[t.mesh].extend(t.p0 + t.e1);
    extent[t.mesh].extend(t.p0 + t.e2);
  }
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    if (area[m] <= 0.0f) continue;
    const Material& mat = scene.materials[scene.meshes[m].material];
    LightPoint p;
    p.area = true;
    p.mesh = int(m);
    p.position = centroid[m] / area[m];
    p.normal = glm::length(normal[m]) > 0.0f ? glm::normalize(normal[m]) : glm::vec3(0, 0, 1);
    p.radiant = mat.emissive_factor * mat.emissive_strength * area[m];
    p.size = glm::length(extent[m].max - extent[m].min);
    all.push_back({luminance(p.radiant), p});
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<LightPoint> out;
  for (size_t i = 0; i < all.size() && int(i) < kMaxLightPoints; ++i) out.push_back(all[i].second);
  return out;
}

// What the analysis knows about the surface seen through one grid cell.
struct CellPoint {
  bool hit = false;
  float depth = 0.0f;        // view depth, metres
  float cos_view = 1.0f;     // |cos| between the shading normal and the view ray
  float curvature = 0.0f;    // 1/m, from the variation of the vertex normals
  float texture_bandwidth = 0.0f;  // cycles per metre on the surface
  float texture_contrast = 0.0f;   // std / mean
  // The texture's local spectrum by octave: relative detail energy (over the mean luminance
  // squared) and the octave's top frequency in cycles per metre; octave l spans [hi/2, hi].
  static constexpr int kOctaves = 10;
  float octave_energy[kOctaves] = {};
  float octave_top[kOctaves] = {};
  float specular_share = 0.0f;     // of the reflectance
  float alpha = 1.0f;              // GGX alpha
  float radiance = 0.0f;           // luminance of a direct-light estimate
  float light_contrib[kMaxLightPoints] = {};  // luminance each light point adds, unshadowed
  uint8_t visible = 0;             // bit j: light point j visible
  float shadow_distance[kMaxLightPoints] = {};  // distance from the surface to what blocks light j
  float light_distance[kMaxLightPoints] = {};   // distance from the surface to light j
};

// Detail energy of each pyramid level at the texel of that level containing uv (repeat wrap).
void add_texture_octaves(const TextureBandwidth& tb, glm::vec2 uv, float texels_per_metre, float* energy, float* top) {
  const float mean = std::max(tb.mean_luminance, 1e-4f);
  const float u = uv.x - std::floor(uv.x), v = uv.y - std::floor(uv.y);
  const int levels = std::min<int>(CellPoint::kOctaves, int(tb.detail_energy.size()));
  for (int l = 0; l < levels; ++l) {
    const int lw = tb.level_width[size_t(l)], lh = tb.level_height[size_t(l)];
    if (lw <= 0 || lh <= 0 || tb.detail_energy[size_t(l)].empty()) continue;
    const int x = std::min(int(u * float(lw)), lw - 1), y = std::min(int(v * float(lh)), lh - 1);
    const float e = tb.detail_energy[size_t(l)][size_t(y) * size_t(lw) + size_t(x)] / (mean * mean);
    if (!(e > 0.0f) || !std::isfinite(e)) continue;
    // Octave l holds frequencies up to 0.5 / 2^l cycles per texel.
    energy[l] = std::max(energy[l], e);
    top[l] = std::max(top[l], 0.5f / float(1 << l) * texels_per_metre);
  }
}

// Texels per metre on a triangle: sqrt(uv area * texels / world area).
float texels_per_metre(const Mesh& mesh, glm::uvec3 tri, const Texture& tex) {
  if (mesh.uvs.empty()) return 0.0f;
  const glm::vec2 d1 = mesh.uvs[tri.y] - mesh.uvs[tri.x], d2 = mesh.uvs[tri.z] - mesh.uvs[tri.x];
  const float uv_area = 0.5f * std::abs(d1.x * d2.y - d1.y * d2.x);
  const float world_area = 0.5f * glm::length(glm::cross(mesh.positions[tri.y] - mesh.positions[tri.x],
                                                         mesh.positions[tri.z] - mesh.positions[tri.x]));
  if (!(world_area > 0.0f)) return 0.0f;
  const float v = std::sqrt(uv_area * float(tex.width) * float(tex.height) / world_area);
  return std::isfinite(v) ? v : 0.0f;
}

float mesh_curvature(const Mesh& mesh, glm::uvec3 tri) {
  const unsigned idx[3] = {tri.x, tri.y, tri.z};
  float k = 0.0f;
  for (int e = 0; e < 3; ++e) {
    const unsigned a = idx[e], b = idx[(e + 1) % 3];
    const float dp = glm::length(mesh.positions[a] - mesh.positions[b]);
    if (dp > 0.0f) k = std::max(k, glm::length(mesh.normals[a] - mesh.normals[b]) / dp);
  }
  return std::isfinite(k) ? k : 0.0f;
}

struct Sampler {
  Rng rng;
  float uniform() { return rng.next_float(); }
  float symmetric(float bound) { return (2.0f * uniform() - 1.0f) * bound; }
  // |nu| log-uniform in [lo, hi] with a random sign: the 1/|nu| spectrum of an edge.
  float edge(float lo, float hi) {
    const float m = lo * std::pow(hi / lo, uniform());
    return uniform() < 0.5f ? -m : m;
  }
};

// |a_hat|^2 tabulated over x = pi A |u| (and, for a polygon, over the direction): the spectra loop
// calls it for every sample.
class ApertureTable {
 public:
  explicit ApertureTable(const ApertureSpectrum& a) : a_(a) {
    if (!(a.diameter > 0.0)) return;
    angles_ = a.blades ? 32 : 1;
    table_.resize(size_t(angles_) * kSteps);
    for (int j = 0; j < angles_; ++j)
      for (int i = 0; i < kSteps; ++i) {
        const double x = kMaxX * double(i) / double(kSteps - 1);
        table_[size_t(j) * kSteps + i] = float(aperture_power(a, x / (M_PI * a.diameter), M_PI * (j + 0.5) / angles_));
      }
  }
  // u: cycles per metre; angle01: the direction as a fraction of a half turn (the power is even in u).
  float power(float u, float angle01) const {
    if (table_.empty()) return 1.0f;
    const double x = M_PI * a_.diameter * std::abs(double(u));
    if (x >= kMaxX) {
      // Far tail: the jinc^2 envelope 32 / (pi x^3).
      return float(32.0 / (M_PI * x * x * x));
    }
    const double f = x / kMaxX * (kSteps - 1);
    const int i = std::min(int(f), kSteps - 2);
    const int j = std::min(int(angle01 * float(angles_)), angles_ - 1);
    const float* row = &table_[size_t(j) * kSteps];
    const float t = float(f - i);
    return row[i] + (row[i + 1] - row[i]) * t;
  }

 private:
  static constexpr int kSteps = 2048;
  static constexpr double kMaxX = 64.0;
  ApertureSpectrum a_;
  int angles_ = 0;
  std::vector<float> table_;
};

}  // namespace

struct AnalysisCacheData {
  const Scene* scene = nullptr;
  std::vector<TextureBandwidth> textures;
};

std::vector<std::pair<std::string, const Image*>> analysis_layers(const AnalysisMaps& m) {
  return {{"Z", &m.depth},           {"coc.Y", &m.coc},           {"bandwidth.Y", &m.bandwidth}, {"density.Y", &m.density},
          {"lens_variance.Y", &m.lens_variance}, {"lens_spp.Y", &m.lens_spp}, {"occlusion.Y", &m.occlusion}};
}

AnalysisMaps analyze(const SceneContext& context, const Camera& camera, const AnalysisParams& params) {
  AnalysisCache cache;
  return analyze(context, camera, params, cache);
}

AnalysisMaps analyze(const SceneContext& context, const Camera& camera, const AnalysisParams& params, AnalysisCache& cache) {
  const auto t_start = Clock::now();
  const Scene& scene = *context.scene;
  const int w = camera.width, h = camera.height;
  const int grid = std::clamp(params.grid, 1, 64);
  const int n_s = std::clamp(params.spectrum_samples, 4, 1024);
  const float n_s_max = std::clamp(params.max_image_spp, 1e-6f, 1e6f);
  const float rho_min = std::clamp(params.min_image_spp, 1e-9f, n_s_max);
  const float n_l_max = float(std::clamp(params.max_lens_spp, 1, 1 << 24));
  const float target = std::clamp(params.target_error, 1e-6f, 1e9f);
  const float k = std::pow(target, -4.0f / 3.0f);
  const bool lens = camera.aperture_radius > 0.0f;
  const float aperture = 2.0f * camera.aperture_radius;
  const float z_f = camera.focus_distance;
  const float ppr = pixels_per_radian(camera);
  // Image angular frequencies past what N_s samples per pixel can represent are not worth telling apart.
  const float b_max = ppr * std::sqrt(n_s_max) * 0.5f * 2.0f;  // cycles per radian, with a factor 2 of margin
  tbb::task_arena arena(params.threads > 0 ? params.threads : tbb::task_arena::automatic);

  AnalysisMaps maps;
  maps.width = w;
  maps.height = h;
  auto stage = [&](const char* name, Clock::time_point t0) { maps.stages.push_back({name, seconds_since(t0)}); };

  // Stage: the full-resolution depth map, in coherent packets.
  auto t0 = Clock::now();
  maps.depth = render_depth_map(context, camera, params.threads);
  maps.analysis_rays += uint64_t(w) * uint64_t(h);
  stage("depth", t0);

  // Stage: circles of confusion (a lens only).
  maps.coc = Image(w, h, 1, 0.0f);
  if (lens) {
    t0 = Clock::now();
    arena.execute([&] {
      tbb::parallel_for(0, h, [&](int y) {
        for (size_t p = size_t(y) * w; p < size_t(y + 1) * w; ++p) {
          const float z = maps.depth.pixels[p];
          // Seen nothing: the blur of a point at infinity, A / z_f in radians.
          maps.coc.pixels[p] = z < kMissDepth ? coc_diameter_pixels(camera, z) : aperture / z_f * ppr;
        }
      });
    });
    stage("coc", t0);
  }

  // Stage: occluders from the depth map's discontinuities (skipped where none). With a pinhole
  // no ray is partly blocked, but the discontinuities still are silhouettes: edges that raise
  // the image bandwidth of their own cell (their circle of confusion is 0).
  t0 = Clock::now();
  OcclusionGrid occ = find_occluders(maps.depth, camera, grid, params.threads);
  stage(lens ? "occlusion" : "edges", t0);
  const int cx_n = occ.cells_x, cy_n = occ.cells_y;
  const size_t cells = size_t(cx_n) * size_t(cy_n);

  // Stage: texture pyramids (only scenes with textures; cached across calls).
  if (!scene.textures.empty() && (cache.data == nullptr || cache.data->scene != &scene)) {
    t0 = Clock::now();
    cache.data = std::make_shared<AnalysisCacheData>();
    cache.data->scene = &scene;
    cache.data->textures.resize(scene.textures.size());
    arena.execute([&] {
      tbb::parallel_for(size_t(0), scene.textures.size(),
                        [&](size_t i) { cache.data->textures[i] = make_texture_bandwidth(scene.textures[i]); });
    });
    stage("texture", t0);
  }

  // Stage: the visible point of each cell: material, curvature, texture, direct light and shadows.
  t0 = Clock::now();
  const std::vector<LightPoint> light_points = collect_light_points(scene, context.lights);
  std::vector<CellPoint> points(cells);
  const RayTracer& tracer = *context.tracer;
  Camera pinhole = camera;
  pinhole.aperture_radius = 0.0f;
  std::atomic<uint64_t> shadow_rays{0};
  arena.execute([&] {
    tbb::parallel_for(0, cy_n, [&](int cy) {
      set_ftz_daz();
      uint64_t local_shadow = 0;
      for (int cx0 = 0; cx0 < cx_n; cx0 += 16) {
        RayPacket16 packet;
        Hit hits[16];
        const int n = std::min(16, cx_n - cx0);
        packet.active = n;
        for (int i = 0; i < n; ++i) {
          const float px = std::min(float(w), (float(cx0 + i) + 0.5f) * float(grid));
          const float py = std::min(float(h), (float(cy) + 0.5f) * float(grid));
          const Ray r = generate_camera_ray(pinhole, glm::vec2(px, py), glm::vec2(0.5f));
          packet.origin[i] = r.origin;
          packet.direction[i] = r.direction;
          packet.tmin[i] = r.tmin;
        }
        tracer.intersect16(packet, hits);
        for (int i = 0; i < n; ++i) {
          CellPoint& cp = points[size_t(cy) * cx_n + cx0 + i];
          const Hit& hit = hits[i];
          if (!hit.valid()) {
            cp.radiance = luminance(scene.environment);
            continue;
          }
          const Mesh& mesh = scene.meshes[hit.mesh];
          const glm::uvec3 tri = mesh.triangles[hit.triangle];
          const Material& mat = scene.materials[mesh.material];
          const float b0 = 1.0f - hit.b1 - hit.b2;
          const glm::vec3 p = b0 * mesh.positions[tri.x] + hit.b1 * mesh.positions[tri.y] + hit.b2 * mesh.positions[tri.z];
          glm::vec3 ng = glm::cross(mesh.positions[tri.y] - mesh.positions[tri.x], mesh.positions[tri.z] - mesh.positions[tri.x]);
          const glm::vec3 dir = packet.direction[i];
          ng = glm::length(ng) > 0.0f ? glm::normalize(ng) : -dir;
          if (glm::dot(ng, dir) > 0.0f) ng = -ng;
          glm::vec3 ns = b0 * mesh.normals[tri.x] + hit.b1 * mesh.normals[tri.y] + hit.b2 * mesh.normals[tri.z];
          ns = glm::length(ns) > 0.0f ? glm::normalize(ns) : ng;
          if (glm::dot(ns, ng) < 0.0f) ns = -ns;
          glm::vec2 uv(0.0f);
          if (!mesh.uvs.empty()) uv = b0 * mesh.uvs[tri.x] + hit.b1 * mesh.uvs[tri.y] + hit.b2 * mesh.uvs[tri.z];
          cp.hit = true;
          cp.depth = std::max(view_depth(camera, p), 1e-30f);
          cp.cos_view = std::max(std::abs(glm::dot(ns, dir)), 1e-3f);
          cp.curvature = mesh_curvature(mesh, tri);
          glm::vec3 base = mat.base_color;
          float metallic = mat.metallic, roughness = mat.roughness;
          // Texture: local bandwidth around uv over the cell's footprint, for every texture the
          // material reads (base colour, metallic-roughness, normal, emission).
          if (cache.data) {
            const float footprint_m = float(grid) * cp.depth / ppr / cp.cos_view;  // metres on the surface
            for (int tex : {mat.base_color_texture, mat.metallic_roughness_texture, mat.normal_texture, mat.emissive_texture}) {
              if (tex < 0) continue;
              const float tpm = texels_per_metre(mesh, tri, scene.textures[size_t(tex)]);
              if (tpm <= 0.0f) continue;
              const TextureBandwidth& tb = cache.data->textures[size_t(tex)];
              const float footprint_texels = std::max(footprint_m * tpm, 1.0f);
              cp.texture_bandwidth = std::max(cp.texture_bandwidth, local_texture_bandwidth(tb, uv, footprint_texels) * tpm);
              cp.texture_contrast = std::max(cp.texture_contrast, local_texture_contrast(tb, uv, footprint_texels));
              add_texture_octaves(tb, uv, tpm, cp.octave_energy, cp.octave_top);
            }
            if (mat.base_color_texture >= 0) base *= glm::vec3(eval_texture(scene.textures[size_t(mat.base_color_texture)], uv));
            if (mat.metallic_roughness_texture >= 0) {
              const glm::vec4 t = eval_texture(scene.textures[size_t(mat.metallic_roughness_texture)], uv);
              roughness *= t.y;
              metallic *= t.z;
            }
          }
          const Bsdf bsdf = make_bsdf(mat, base, metallic, roughness);
          const float spec = luminance(bsdf.f0), diff = luminance(bsdf.diffuse);
          cp.specular_share = spec + diff > 0.0f ? spec / (spec + diff) : 0.0f;
          cp.alpha = bsdf.alpha;
          // Direct light: each light point's unshadowed contribution and its visibility.
          const ShadingFrame frame = make_frame(ns);
          const glm::vec3 wo = -dir;
          float radiance = luminance(eval_emission(scene, mat, uv)) + luminance(scene.environment) * (diff + spec);
          const glm::vec3 origin = offset_ray_origin(p, ng, ng, tracer.min_offset());
          for (size_t j = 0; j < light_points.size(); ++j) {
            const LightPoint& lp = light_points[j];
            if (lp.mesh == int(hit.mesh)) continue;
            glm::vec3 wi;
            float dist, scale;
            if (lp.directional) {
              wi = glm::normalize(lp.position);
              dist = 3e38f;
              scale = 1.0f;
            } else {
              const glm::vec3 d = lp.position - p;
              dist = glm::length(d);
              if (!(dist > 0.0f)) continue;
              wi = d / dist;
              scale = 1.0f / (dist * dist);
              if (lp.area) scale *= std::max(0.0f, -glm::dot(lp.normal, wi));
            }
            cp.light_distance[j] = dist;
            const float contrib = luminance(eval_bsdf_cos(bsdf, frame, wo, wi) * lp.radiant) * scale;
            cp.light_contrib[j] = std::isfinite(contrib) ? contrib : 0.0f;
            if (glm::dot(wi, ng) <= 0.0f) continue;
            const float tmax = dist >= 3e38f ? 3e38f : dist * (1.0f - 1e-3f) - (lp.area ? 0.5f * lp.size * 1e-3f : 0.0f);
            ++local_shadow;
            // Only an area light's penumbra needs the blocker's distance.
            bool blocked;
            if (lp.size > 0.0f) {
              const Hit blocker = tracer.intersect(origin, wi, 0.0f, tmax);
              blocked = blocker.valid();
              if (blocked) cp.shadow_distance[j] = blocker.t;
            } else {
              blocked = tracer.occluded(origin, wi, 0.0f, tmax);
            }
            if (!blocked) {
              cp.visible |= uint8_t(1u << j);
              radiance += cp.light_contrib[j];
            }
          }
          cp.radiance = std::isfinite(radiance) ? radiance : 0.0f;
        }
      }
      shadow_rays += local_shadow;
    });
  });
  maps.analysis_rays += cells + shadow_rays.load();
  stage(light_points.empty() ? "visible-points" : "illumination", t0);

  // Stage: spectra. Each cell draws n_s frequency samples (omega_s cycles/m across the ray,
  // omega_a cycles/rad) from its local light field, carries them to the lens (shear, occluders),
  // and, with a lens, lets the aperture reject them; then the 98th percentile of the surviving
  // angular frequencies is the image bandwidth and the energy the aperture removes is the
  // variance over the lens (Parseval).
  t0 = Clock::now();
  const ApertureTable aperture_table(make_aperture_spectrum(aperture, camera.blades, camera.blade_rotation));
  std::vector<float> cell_xi(cells, 0.0f), cell_var(cells, 0.0f);
  arena.execute([&] {
    tbb::parallel_for(0, cy_n, [&](int cy) {
      std::vector<std::pair<float, float>> surviving;  // (|b|, aperture weight)
      surviving.reserve(size_t(n_s));
      for (int cx = 0; cx < cx_n; ++cx) {
        const size_t c = size_t(cy) * cx_n + cx;
        const CellPoint& cp = points[c];
        if (!cp.hit) continue;
        Sampler rng{Rng(hash_keys(params.seed, uint64_t(cx), uint64_t(cy), 0xa7a1ULL), 0)};
        const float z = cp.depth;
        const float norm = cp.radiance * cp.radiance + 0.01f;  // relMSE normalisation
        const float rel = cp.radiance * cp.radiance / norm;
        // Spatial frequencies past what reaches the image or the lens are not told apart.
        const float nu_max = 2.0f * b_max / z;
        // The BRDF's angular bandwidth, clamped to what N_l lens samples can resolve.
        const float omega_clamp = lens ? std::max(kDiffuseAngularBandwidth, std::sqrt(n_l_max) * z_f / aperture) : b_max;
        const float omega_spec = std::min(0.5f / cp.alpha, omega_clamp);
        // Components of the local light field with their relative energies.
        struct Component {
          int kind;  // 0 shading, 1 texture, 2 specular, 3 shadow edge, 4 widest occluder, 5 sharpest occluder
          float energy;
          float bound;   // spatial bound (kinds 1,3,4,5) or angular bound (kind 2), natural units
          float depth;   // occluders: their depth
        };
        Component comps[24];
        int nc = 0;
        comps[nc++] = {0, kShadingContrast2 * rel, 0.0f, 0.0f};
        // Texture: the finest octave with significant detail over the cell (the local bandwidth)
        // bounds the spectrum; below it, each octave carries the detail energy the pyramid holds
        // at P, so a texture whose energy sits at low frequencies keeps it through mild defocus.
        if (cp.texture_bandwidth > 0.0f) {
          for (int l = 0; l < CellPoint::kOctaves; ++l) {
            if (cp.octave_energy[l] <= 0.0f || cp.octave_top[l] > 1.001f * cp.texture_bandwidth) continue;
            comps[nc++] = {1, cp.octave_energy[l] * rel, std::min(cp.octave_top[l], nu_max), 0.0f};
          }
          // The local bandwidth's own octave, so that it is never lost to a texel-sized sample.
          comps[nc++] = {6, std::max(cp.texture_contrast * cp.texture_contrast * 0.1f, 0.001f) * rel,
                         std::min(cp.texture_bandwidth, nu_max), 0.0f};
        }
        if (cp.specular_share > 0.0f && omega_spec > kDiffuseAngularBandwidth)
          comps[nc++] = {2, cp.specular_share * cp.specular_share * std::min(0.1f / cp.alpha, 10.0f) * rel, omega_spec, 0.0f};
        // Shadow edges: a light whose visibility differs from a neighbouring cell's.
        for (size_t j = 0; j < light_points.size(); ++j) {
          const uint8_t bit = uint8_t(1u << j);
          bool edge = false;
          for (const auto [dx, dy] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
            const int nx = cx + dx, ny = cy + dy;
            if (nx < 0 || ny < 0 || nx >= cx_n || ny >= cy_n) continue;
            const CellPoint& q = points[size_t(ny) * cx_n + nx];
            if (q.hit && ((q.visible ^ cp.visible) & bit)) edge = true;
          }
          if (!edge) continue;
          const float contrast = std::max(cp.light_contrib[j], cp.radiance) / std::sqrt(norm);
          // Penumbra of an area light: size * (blocker distance) / (light-to-blocker distance).
          float bound = nu_max;
          const LightPoint& lp = light_points[j];
          const float t = cp.shadow_distance[j], d_light = cp.light_distance[j];
          if (lp.size > 0.0f && t > 0.0f && d_light > t) {
            const float penumbra = lp.size * t / (d_light - t);  // metres on the surface
            bound = std::min(nu_max, 1.0f / std::max(penumbra, 1e-9f));
          }
          if (nc < 6) comps[nc++] = {3, contrast * contrast, bound, 0.0f};
        }
        const uint16_t occluders = occ.count[c];
        if (occluders > 0) {
          for (const OccluderRef* o : {&occ.widest[c], &occ.sharpest[c]}) {
            if (o->source_cell < 0) continue;
            const float l_occ = points[size_t(o->source_cell)].radiance;
            // A partly covering blocker: variance f (1 - f) (L_occ - L)^2 <= (L_occ - L)^2 / 4; and
            // a silhouette against a similar background still has texture and shading: floor 0.01.
            const float delta = (l_occ - cp.radiance) * (l_occ - cp.radiance) / norm;
            comps[nc++] = {o == &occ.widest[c] ? 4 : 5, std::max(0.25f * delta, 0.01f), 2.0f * b_max / o->depth, o->depth};
            if (o == &occ.widest[c] && occ.sharpest[c].source_cell == o->source_cell) break;
          }
        }
        double total_energy = 0.0;
        for (int i = 0; i < nc; ++i) total_energy += comps[i].energy;
        if (!(total_energy > 0.0)) continue;
        // Draw the samples: each picks a component with probability proportional to its energy.
        surviving.clear();
        double removed = 0.0, kept = 0.0;
        for (int s = 0; s < n_s; ++s) {
          float pick = rng.uniform() * float(total_energy);
          int ci = 0;
          while (ci + 1 < nc && pick >= comps[ci].energy) pick -= comps[ci++].energy;
          const Component& comp = comps[ci];
          float omega_s = 0.0f;                                      // cycles per metre, on the surface
          float omega_a = rng.symmetric(kDiffuseAngularBandwidth);   // cycles per radian
          float nu = 0.0f, nu_depth = 0.0f;                          // an occluder's spatial sample
          switch (comp.kind) {
            case 1: {  // an octave [bound / 2, bound]
              const float m = comp.bound * (0.5f + 0.5f * rng.uniform());
              omega_s = rng.uniform() < 0.5f ? -m : m;
              break;
            }
            case 6: omega_s = rng.symmetric(comp.bound); break;
            case 2: omega_a = rng.symmetric(comp.bound); break;
            case 3: omega_s = rng.edge(comp.bound * 1e-3f, comp.bound); break;
            case 4:
            case 5:
              nu = rng.edge(comp.bound * 1e-3f, comp.bound);
              nu_depth = comp.depth;
              break;
            default: break;
          }
          // Curvature shears the angular part into space (a curved mirror maps directions onto
          // positions at 2 kappa per metre); the spatial frequency across the ray grows as the
          // surface turns away (1 / cos).
          omega_s = (omega_s + 2.0f * cp.curvature * omega_a) / cp.cos_view;
          // Free-space transport from P to the lens: the angular part shears by the distance.
          float a = omega_s;
          float b = omega_a + z * omega_s;
          // An occluder at depth z_o adds its own sample there, sheared over the rest of the way.
          a += nu;
          b += nu_depth * nu;
          b = std::clamp(b, -b_max, b_max);
          if (!std::isfinite(a) || !std::isfinite(b)) continue;
          float keep = 1.0f;
          if (lens) {
            // The frequency across the aperture: the focal-plane spatial frequency a - b / z_f.
            const float u = a - b / z_f;
            keep = aperture_table.power(u, rng.uniform());
            removed += 1.0 - double(keep);
          }
          // Weighting by |a_hat|^2 is the paper's rejection without its noise.
          surviving.push_back({std::abs(b), keep});
          kept += keep;
        }
        // xi: the 98th percentile of the kept energy over |b|, ignoring a tail whose energy is
        // below the target variance: frequencies that weak do not show at the error asked for.
        float xi = 0.0f;
        if (kept > 0.0) {
          std::sort(surviving.begin(), surviving.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
          const double tail = 0.02 * kept;
          double acc = 0.0;
          for (const auto& [freq, weight] : surviving) {
            acc += weight;
            if (acc > tail) {
              xi = freq;
              break;
            }
          }
        }
        cell_xi[c] = xi;
        cell_var[c] = lens ? float(total_energy * removed / double(n_s)) : 0.0f;
      }
    });
  });
  stage(lens ? "spectra+aperture" : "spectra", t0);

  // Stage: splat the grid to pixels with a per-pixel max over the 3x3 cells around each pixel's
  // cell: the max is taken per cell first, then each pixel reads its cell.
  t0 = Clock::now();
  maps.bandwidth = Image(w, h, 1, 0.0f);
  maps.density = Image(w, h, 1, rho_min);
  maps.lens_variance = Image(w, h, 1, 0.0f);
  maps.lens_spp = Image(w, h, 1, 1.0f);
  maps.occlusion = Image(w, h, 1, 0.0f);
  const double fov_h = 2.0 * std::atan(double(camera.tan_half_x)), fov_v = 2.0 * std::atan(double(camera.tan_half_y));
  struct CellOut {
    float bandwidth, density, variance, lens_spp;
  };
  std::vector<CellOut> cell_out(cells);
  arena.execute([&] {
    tbb::parallel_for(0, cy_n, [&](int cy) {
      for (int cx = 0; cx < cx_n; ++cx) {
        float xi = 0.0f, var = 0.0f;
        for (int ny = std::max(0, cy - 1); ny <= std::min(cy_n - 1, cy + 1); ++ny)
          for (int nx = std::max(0, cx - 1); nx <= std::min(cx_n - 1, cx + 1); ++nx) {
            const size_t c = size_t(ny) * cx_n + nx;
            xi = std::max(xi, cell_xi[c]);
            var = std::max(var, cell_var[c]);
          }
        const float n_l = lens ? std::clamp(k * std::pow(var, 1.0f / 1.5f), 1.0f, n_l_max) : 1.0f;
        // Past sqrt(N_s)/2 cycles per pixel no sampling rate on offer resolves the image.
        xi = std::min(xi, 0.5f * std::sqrt(n_s_max) * ppr);
        const double rho = 4.0 * double(xi) * double(xi) * fov_h * fov_v / (double(w) * double(h));
        cell_out[size_t(cy) * cx_n + cx] = {xi / ppr, float(std::clamp(rho, double(rho_min), double(n_s_max))), var,
                                            std::isfinite(n_l) ? n_l : n_l_max};
      }
    });
  });
  std::vector<double> row_samples(size_t(h), 0.0), row_rays(size_t(h), 0.0);
  arena.execute([&] {
    tbb::parallel_for(0, h, [&](int y) {
      const int cy = std::min(y / grid, cy_n - 1);
      float* bw = &maps.bandwidth.pixels[size_t(y) * w];
      float* de = &maps.density.pixels[size_t(y) * w];
      float* va = &maps.lens_variance.pixels[size_t(y) * w];
      float* nl = &maps.lens_spp.pixels[size_t(y) * w];
      float* oc = &maps.occlusion.pixels[size_t(y) * w];
      double samples = 0.0, rays = 0.0;
      for (int x = 0; x < w; ++x) {
        const size_t c = size_t(cy) * cx_n + std::min(x / grid, cx_n - 1);
        const CellOut& o = cell_out[c];
        bw[x] = o.bandwidth;
        de[x] = o.density;
        va[x] = o.variance;
        nl[x] = o.lens_spp;
        oc[x] = lens ? float(occ.count[c]) : 0.0f;
        samples += o.density;
        rays += double(o.density) * double(o.lens_spp);
      }
      row_samples[size_t(y)] = samples;
      row_rays[size_t(y)] = rays;
    });
  });
  for (int y = 0; y < h; ++y) {
    maps.image_samples += row_samples[size_t(y)];
    maps.primary_rays += row_rays[size_t(y)];
  }
  stage("splat", t0);
  maps.total_seconds = seconds_since(t_start);
  return maps;
}

}  // namespace fdof
