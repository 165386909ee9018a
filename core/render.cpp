#include "core/render.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <mutex>

#include "core/sampling.h"
#include "core/threads.h"

namespace fdof {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kTile = 16;  // pixels; a tile is one task

template <class Body>
void parallel_tiles(int width, int height, int threads, Body&& body) {
  tbb::task_arena arena(arena_concurrency(threads));
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range2d<int>(0, (height + kTile - 1) / kTile, 1, 0, (width + kTile - 1) / kTile, 1),
                      [&](const tbb::blocked_range2d<int>& r) {
                        set_ftz_daz();
                        for (int ty = r.rows().begin(); ty != r.rows().end(); ++ty)
                          for (int tx = r.cols().begin(); tx != r.cols().end(); ++tx)
                            body(tx * kTile, ty * kTile, std::min(tx * kTile + kTile, width),
                                 std::min(ty * kTile + kTile, height));
                      });
  });
}

}  // namespace

double RenderStats::stage_seconds(const std::string& name) const {
  for (const StageTime& s : stages)
    if (s.name == name) return s.seconds;
  return 0.0;
}

void RenderStats::add_stage(const std::string& name, double seconds) {
  for (StageTime& s : stages)
    if (s.name == name) {
      s.seconds += seconds;
      return;
    }
  stages.push_back({name, seconds});
}

uint64_t pixel_seed(uint64_t seed, int x, int y) { return hash_keys(seed, uint64_t(uint32_t(x)), uint64_t(uint32_t(y)), 0x5eedULL); }

Image render_depth_map(const SceneContext& context, const Camera& camera, int threads) {
  Image depth(camera.width, camera.height, 1, kMissDepth);
  Camera pinhole = camera;
  pinhole.aperture_radius = 0.0f;
  parallel_tiles(camera.width, camera.height, threads, [&](int x0, int y0, int x1, int y1) {
    RayPacket16 packet;
    Hit hits[16];
    for (int by = y0; by < y1; by += 4)
      for (int bx = x0; bx < x1; bx += 4) {
        int n = 0;
        int px[16], py[16];
        for (int y = by; y < std::min(by + 4, y1); ++y)
          for (int x = bx; x < std::min(bx + 4, x1); ++x) {
            const Ray ray = generate_camera_ray(pinhole, glm::vec2(x + 0.5f, y + 0.5f), glm::vec2(0.5f));
            packet.origin[n] = ray.origin;
            packet.direction[n] = ray.direction;
            packet.tmin[n] = ray.tmin;
            px[n] = x;
            py[n] = y;
            ++n;
          }
        packet.active = n;
        context.tracer->intersect16(packet, hits);
        for (int i = 0; i < n; ++i)
          if (hits[i].valid()) {
            const float z = view_depth(camera, packet.origin[i] + hits[i].t * packet.direction[i]);
            depth.at(px[i], py[i], 0) = std::isfinite(z) ? std::max(z, 0.0f) : kMissDepth;
          }
      }
  });
  return depth;
}

StratifiedRender::StratifiedRender(const SceneContext& context, const Camera& camera, const RenderParams& params)
    : context_(context), camera_(camera), params_(params) {
  const size_t n = size_t(params.width) * size_t(params.height);
  radiance_sum_.assign(n, glm::vec3(0.0f));
  normal_sum_.assign(n, glm::vec3(0.0f));
  albedo_sum_.assign(n, glm::vec3(0.0f));
  coverage_sum_.assign(n, 0.0f);
  const auto t0 = Clock::now();
  depth_ = render_depth_map(context, camera_, params.threads);
  stats_.add_stage("depth", seconds_since(t0));
  stats_.rays.camera += n;
  stats_.total_seconds += seconds_since(t0);
}

bool StratifiedRender::add_samples(int count, const std::atomic<bool>* cancel, const ProgressFn& progress) {
  if (count <= 0) return true;
  const auto t0 = Clock::now();
  const int width = params_.width, height = params_.height;
  const int first = spp_done_;
  const TraceSettings settings{params_.bounces};
  // Work into copies so a cancelled pass leaves the accumulated image untouched.
  std::vector<glm::vec3> radiance = radiance_sum_, normal = normal_sum_, albedo = albedo_sum_;
  std::vector<float> coverage = coverage_sum_;
  std::mutex ray_mutex;
  RayCounts rays;
  std::atomic<int> tiles_done{0};
  const int tile_count = ((width + kTile - 1) / kTile) * ((height + kTile - 1) / kTile);
  std::atomic<bool> cancelled{false};
  parallel_tiles(width, height, params_.threads, [&](int x0, int y0, int x1, int y1) {
    if (cancelled.load(std::memory_order_relaxed) || (cancel && cancel->load(std::memory_order_relaxed))) {
      cancelled = true;
      return;
    }
    std::vector<CameraSample> samples(static_cast<size_t>(count));
    RayCounts tile_rays;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const uint64_t seed = pixel_seed(params_.seed, x, y);
        uint32_t dim_seed[4];
        for (int d = 0; d < 4; ++d) dim_seed[d] = sobol_dimension_seed(d, seed);
        for (int i = 0; i < count; ++i) {
          const uint32_t index = uint32_t(first + i);
          samples[size_t(i)].film = glm::vec2(float(x) + sobol_owen_seeded(index, 0, dim_seed[0]),
                                              float(y) + sobol_owen_seeded(index, 1, dim_seed[1]));
          samples[size_t(i)].lens = glm::vec2(sobol_owen_seeded(index, 2, dim_seed[2]), sobol_owen_seeded(index, 3, dim_seed[3]));
        }
        const RadianceEstimate est = estimate_radiance(context_, camera_, settings, samples, seed, uint32_t(first));
        const size_t p = size_t(y) * size_t(width) + size_t(x);
        radiance[p] += est.mean * float(count);
        normal[p] += est.normal * float(count);
        albedo[p] += est.albedo * float(count);
        coverage[p] += est.coverage * float(count);
        tile_rays += est.rays;
      }
    {
      std::lock_guard<std::mutex> lock(ray_mutex);
      rays += tile_rays;
    }
    const int done = ++tiles_done;
    if (progress) progress(float(done) / float(tile_count));
  });
  if (cancelled) return false;
  radiance_sum_ = std::move(radiance);
  normal_sum_ = std::move(normal);
  albedo_sum_ = std::move(albedo);
  coverage_sum_ = std::move(coverage);
  spp_done_ += count;
  stats_.rays += rays;
  stats_.image_samples += uint64_t(count) * uint64_t(width) * uint64_t(height);
  stats_.spp = spp_done_;
  const double dt = seconds_since(t0);
  stats_.add_stage("trace", dt);
  stats_.total_seconds += dt;
  return true;
}

RenderResult StratifiedRender::result() const {
  const int width = params_.width, height = params_.height;
  RenderResult out;
  out.beauty = Image(width, height, 4);
  out.normal = Image(width, height, 3);
  out.albedo = Image(width, height, 3);
  out.depth = depth_;
  const float inv = spp_done_ > 0 ? 1.0f / float(spp_done_) : 0.0f;
  for (size_t p = 0; p < size_t(width) * size_t(height); ++p) {
    for (int c = 0; c < 3; ++c) {
      out.beauty.pixels[p * 4 + c] = radiance_sum_[p][c] * inv;
      out.normal.pixels[p * 3 + c] = normal_sum_[p][c] * inv;
      out.albedo.pixels[p * 3 + c] = albedo_sum_[p][c] * inv;
    }
    out.beauty.pixels[p * 4 + 3] = coverage_sum_[p] * inv;
  }
  out.stats = stats_;
  return out;
}

RenderResult render_stratified(const SceneContext& context, const Camera& camera, const RenderParams& params,
                               const ProgressFn& progress) {
  StratifiedRender render(context, camera, params);
  render.add_samples(params.spp, nullptr, progress);
  return render.result();
}

}  // namespace fdof
