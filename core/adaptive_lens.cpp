#include "core/adaptive_lens.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "core/sampling.h"
#include "core/threads.h"

namespace fdof {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr int kTile = 16;  // pixels; a tile is one task

// The relMSE normalisation, so that E means the same as the metric and the fourier method's E.
constexpr double kRelativeEpsilon = 0.01;

}  // namespace

float adaptive_lens_count(float variance, float target_error, float floor_spp, int max_spp) {
  const float k = std::pow(target_error, -4.0f / 3.0f);
  const float n = k * std::pow(std::max(variance, 0.0f), 2.0f / 3.0f);
  return std::clamp(std::max(n, floor_spp), 1.0f, float(max_spp));
}

AdaptiveLensRender::AdaptiveLensRender(const SceneContext& context, const Camera& camera, const AdaptiveLensParams& params)
    : context_(context), camera_(camera), params_(params), width_(camera.width), height_(camera.height) {
  params_.pilot_spp = std::clamp(params_.pilot_spp, 2, std::max(2, params_.max_spp));
  const size_t n = size_t(width_) * size_t(height_);
  count_.assign(n, 0);
  sum_.assign(n, glm::dvec3(0.0));
  sum_sq_.assign(n, glm::dvec3(0.0));
  normal_sum_.assign(n, glm::vec3(0.0f));
  albedo_sum_.assign(n, glm::vec3(0.0f));
  coverage_sum_.assign(n, 0.0f);
  stats_.method = "adaptive-lens";
  const auto t0 = Clock::now();
  depth_ = render_depth_map(context, camera_, params_.threads);
  // Counted as primary rays, as the stratified method counts its depth map.
  stats_.rays.camera += n;
  const double dt = seconds_since(t0);
  stats_.add_stage("depth", dt);
  stats_.total_seconds += dt;
  trace_to_counts(0, nullptr, {});
}

float AdaptiveLensRender::error_of_pass(int pass) const {
  return pass <= 0 ? 0.0f : params_.first_pass_error * std::exp2(float(1 - pass));
}

// Beyond the paper: a floor pilot (E_1 / E_p)^(1/3), far slower than Eq. 6's E^(-4/3), so that a
// pixel whose few samples happened to agree (variance 0) still converges as E falls.
uint32_t AdaptiveLensRender::count_for(size_t p, int pass) const {
  if (pass <= 0) return uint32_t(params_.pilot_spp);
  const float e = error_of_pass(pass);
  const uint32_t n = count_[p];
  float variance = 0.0f;
  if (n >= 2) {
    double v = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double mean = sum_[p][c] / n;
      const double var = std::max(0.0, (sum_sq_[p][c] - n * mean * mean) / double(n - 1));
      v += var / (mean * mean + kRelativeEpsilon);
    }
    variance = float(v / 3.0);
  }
  const float floor_spp = float(params_.pilot_spp) * std::pow(params_.first_pass_error / e, 1.0f / 3.0f);
  const float want = adaptive_lens_count(variance, e, floor_spp, params_.max_spp);
  return std::max(n, uint32_t(std::ceil(want - 1e-4f)));
}

uint64_t AdaptiveLensRender::rays_at(int pass) const {
  uint64_t rays = 0;
  for (size_t p = 0; p < count_.size(); ++p) rays += count_for(p, pass) - count_[p];
  return rays;
}

// Passes whose counts add nothing (the floor and Eq. 6 below what the pixels hold) are
// skipped, so that every recorded pass adds rays.
int AdaptiveLensRender::next_useful_pass(uint64_t& rays) const {
  for (int p = next_pass_; p < next_pass_ + 64; ++p) {
    if (params_.stop_at_target && p > 1 && error_of_pass(p - 1) <= params_.target_error * 1.0001f) return -1;
    rays = rays_at(p);
    if (rays > 0) return p;
  }
  rays = 0;
  return -1;
}

uint64_t AdaptiveLensRender::planned_rays() const {
  uint64_t rays = 0;
  next_useful_pass(rays);
  return rays;
}

bool AdaptiveLensRender::finished() const {
  if (passes_.empty()) return false;
  uint64_t rays = 0;
  if (next_useful_pass(rays) < 0) return true;
  if (params_.ray_budget > 0 && stats_.rays.camera + rays > params_.ray_budget) return true;
  if (params_.time_budget > 0.0) {
    const double trace = stats_.stage_seconds("trace");
    const uint64_t traced = stats_.rays.camera - count_.size();  // the depth map aside
    const double per_ray = traced > 0 ? trace / double(traced) : 0.0;
    if (stats_.total_seconds + per_ray * double(rays) > params_.time_budget) return true;
  }
  return false;
}

bool AdaptiveLensRender::trace_to_counts(int pass, const std::atomic<bool>* cancel, const ProgressFn& progress) {
  const auto t0 = Clock::now();
  std::vector<uint32_t> target(count_.size());
  uint64_t total = 0;
  for (size_t p = 0; p < count_.size(); ++p) {
    target[p] = count_for(p, pass);
    total += target[p] - count_[p];
  }
  next_pass_ = pass + 1;
  if (total == 0) return true;
  // Work into copies so a cancelled pass leaves the render as it was.
  std::vector<glm::dvec3> sum = sum_, sum_sq = sum_sq_;
  std::vector<glm::vec3> normal = normal_sum_, albedo = albedo_sum_;
  std::vector<float> coverage = coverage_sum_;
  const TraceSettings settings{params_.bounces};
  std::mutex ray_mutex;
  RayCounts rays;
  std::atomic<bool> cancelled{false};
  std::atomic<uint64_t> done{0};
  const int tiles_y = (height_ + kTile - 1) / kTile, tiles_x = (width_ + kTile - 1) / kTile;
  tbb::task_arena arena(arena_concurrency(params_.threads));
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range2d<int>(0, tiles_y, 1, 0, tiles_x, 1), [&](const tbb::blocked_range2d<int>& r) {
      set_ftz_daz();
      std::vector<CameraSample> samples;
      RayCounts tile_rays;
      for (int ty = r.rows().begin(); ty != r.rows().end(); ++ty)
        for (int tx = r.cols().begin(); tx != r.cols().end(); ++tx) {
          if (cancelled.load(std::memory_order_relaxed) || (cancel && cancel->load(std::memory_order_relaxed))) {
            cancelled = true;
            return;
          }
          uint64_t tile_added = 0;
          for (int y = ty * kTile; y < std::min(height_, ty * kTile + kTile); ++y)
            for (int x = tx * kTile; x < std::min(width_, tx * kTile + kTile); ++x) {
              const size_t p = size_t(y) * size_t(width_) + size_t(x);
              const uint32_t first = count_[p], count = target[p] - first;
              if (count == 0) continue;
              // The same sequence as the stratified method's pixel: its first samples are the pilot.
              const uint64_t seed = pixel_seed(params_.seed, x, y);
              uint32_t dim_seed[4];
              for (int d = 0; d < 4; ++d) dim_seed[d] = sobol_dimension_seed(d, seed);
              samples.resize(count);
              for (uint32_t i = 0; i < count; ++i) {
                const uint32_t index = first + i;
                samples[i].film = glm::vec2(float(x) + sobol_owen_seeded(index, 0, dim_seed[0]),
                                            float(y) + sobol_owen_seeded(index, 1, dim_seed[1]));
                samples[i].lens = glm::vec2(sobol_owen_seeded(index, 2, dim_seed[2]), sobol_owen_seeded(index, 3, dim_seed[3]));
              }
              const RadianceEstimate est = estimate_radiance(context_, camera_, settings, samples, seed, first);
              const double n = double(count);
              for (int c = 0; c < 3; ++c) {
                const double m = double(est.mean[c]);
                sum[p][c] += m * n;
                sum_sq[p][c] += est.variance[c] * (n - 1.0) + n * m * m;
              }
              normal[p] += est.normal * float(count);
              albedo[p] += est.albedo * float(count);
              coverage[p] += est.coverage * float(count);
              tile_rays += est.rays;
              tile_added += count;
            }
          {
            std::lock_guard<std::mutex> lock(ray_mutex);
            rays += tile_rays;
            tile_rays = RayCounts{};
          }
          const uint64_t now = done += tile_added;
          if (progress) progress(float(double(now) / double(total)));
        }
    });
  });
  if (cancelled) return false;
  sum_ = std::move(sum);
  sum_sq_ = std::move(sum_sq);
  normal_sum_ = std::move(normal);
  albedo_sum_ = std::move(albedo);
  coverage_sum_ = std::move(coverage);
  count_ = std::move(target);
  stats_.rays += rays;
  stats_.image_samples += total;
  stats_.spp = 0;  // the pixels' counts differ (RenderStats::spp); samples.Y has them
  const double dt = seconds_since(t0);
  stats_.add_stage("trace", dt);
  stats_.total_seconds += dt;
  passes_.push_back({error_of_pass(pass), stats_.total_seconds, stats_.rays.camera});
  return true;
}

bool AdaptiveLensRender::run_pass(const std::atomic<bool>* cancel, const ProgressFn& progress) {
  uint64_t rays = 0;
  const int pass = next_useful_pass(rays);
  if (pass < 0) return true;
  const int before = next_pass_;
  if (!trace_to_counts(pass, cancel, progress)) {
    next_pass_ = before;
    return false;
  }
  return true;
}

void AdaptiveLensRender::run(const std::atomic<bool>* cancel, const ProgressFn& progress) {
  while (!finished())
    if (!run_pass(cancel, progress)) return;
}

RenderResult AdaptiveLensRender::result() const {
  RenderResult out;
  out.beauty = Image(width_, height_, 4);
  out.normal = Image(width_, height_, 3);
  out.albedo = Image(width_, height_, 3);
  out.depth = depth_;
  for (size_t p = 0; p < count_.size(); ++p) {
    const float inv = count_[p] > 0 ? 1.0f / float(count_[p]) : 0.0f;
    for (int c = 0; c < 3; ++c) {
      out.beauty.pixels[p * 4 + c] = float(sum_[p][c] * double(inv));
      out.normal.pixels[p * 3 + c] = normal_sum_[p][c] * inv;
      out.albedo.pixels[p * 3 + c] = albedo_sum_[p][c] * inv;
    }
    out.beauty.pixels[p * 4 + 3] = coverage_sum_[p] * inv;
  }
  out.stats = stats_;
  return out;
}

Image AdaptiveLensRender::samples_per_pixel() const {
  Image out(width_, height_, 1);
  for (size_t p = 0; p < count_.size(); ++p) out.pixels[p] = float(count_[p]);
  return out;
}

Image AdaptiveLensRender::relative_variance() const {
  Image out(width_, height_, 1);
  for (size_t p = 0; p < count_.size(); ++p) {
    const uint32_t n = count_[p];
    if (n < 2) continue;
    double v = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double mean = sum_[p][c] / n;
      v += std::max(0.0, (sum_sq_[p][c] - n * mean * mean) / double(n - 1)) / (mean * mean + kRelativeEpsilon);
    }
    // Finite whatever the radiance (an emitter near the float limit squares past it).
    out.pixels[p] = float(std::min(v / 3.0, 3e38));
  }
  return out;
}

}  // namespace fdof
