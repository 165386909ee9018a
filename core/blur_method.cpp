#include "core/blur_method.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/threads.h"

namespace fdof {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Camera pinhole_of(Camera camera) {
  camera.aperture_radius = 0.0f;
  return camera;
}

}  // namespace

Image coc_from_depth(const Camera& camera, const Image& depth) {
  Image out(depth.width, depth.height, 1);
  for (size_t p = 0; p < depth.pixel_count(); ++p) {
    const float z = depth.pixels[p * depth.channels];
    float c = 0.0f;
    if (camera.aperture_radius > 0.0f) {
      // At infinity the diameter tends to A / z_f * H / (2 tan(yfov/2)).
      c = z >= kMissDepth ? 2.0f * camera.aperture_radius / camera.focus_distance * pixels_per_radian(camera)
                          : coc_diameter_pixels(camera, std::max(z, 1e-6f));
    }
    // An overflowing diameter (a focus of 1e-38 m) is the widest blur, not none.
    out.pixels[p] = std::isnan(c) ? 0.0f : std::min(c, 3.0e38f);
  }
  return out;
}

Image blur_by_coc(const Image& image, const Image& depth, const Image& coc, int max_radius_pixels, int threads) {
  const int w = image.width, h = image.height, nc = image.channels;
  const float cap = float(std::max(max_radius_pixels, 1));
  // Radii at least half a pixel: a pixel in focus covers itself and nothing else.
  const size_t n = image.pixel_count();
  std::vector<float> radius(n), inv_area(n), z(n);
  float largest = 0.5f;
  for (size_t p = 0; p < n; ++p) {
    radius[p] = std::clamp(0.5f * coc.pixels[p * coc.channels], 0.5f, cap);
    inv_area[p] = 1.0f / (radius[p] * radius[p]);
    z[p] = depth.pixels[p * depth.channels];
    largest = std::max(largest, radius[p]);
  }
  const int reach = int(std::ceil(largest + 0.5f)), side = 2 * reach + 1;
  // Distances of the window's offsets, so that the inner loop takes no square root.
  std::vector<float> distance(size_t(side) * size_t(side));
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx)
      distance[size_t(dy + reach) * side + size_t(dx + reach)] = std::sqrt(float(dx * dx + dy * dy));
  Image out(w, h, nc);
  tbb::task_arena arena(arena_concurrency(threads));
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
      std::vector<double> acc(static_cast<size_t>(nc));
      for (int y = rows.begin(); y != rows.end(); ++y)
        for (int x = 0; x < w; ++x) {
          const size_t p = size_t(y) * w + x;
          const float zp = z[p], own = radius[p] + 0.5f;
          std::fill(acc.begin(), acc.end(), 0.0);
          double total = 0.0;
          const int x0 = std::max(0, x - reach), x1 = std::min(w - 1, x + reach);
          for (int qy = std::max(0, y - reach); qy <= std::min(h - 1, y + reach); ++qy) {
            const float* drow = &distance[size_t(qy - y + reach) * side + size_t(reach - x)];
            const size_t row = size_t(qy) * w;
            for (int qx = x0; qx <= x1; ++qx) {
              const size_t q = row + qx;
              const float d = drow[qx];
              const float cover = std::min(radius[q] + 0.5f - d, 1.0f);
              if (cover <= 0.0f) continue;
              // q behind p reaches p only within p's own circle of confusion.
              if (z[q] > zp && d >= own) continue;
              const double wq = double(cover * inv_area[q]);
              const float* v = &image.pixels[q * nc];
              for (int c = 0; c < nc; ++c) acc[size_t(c)] += wq * double(v[c]);
              total += wq;
            }
          }
          for (int c = 0; c < nc; ++c) out.pixels[p * nc + c] = float(acc[size_t(c)] / total);
        }
    });
  });
  return out;
}

BlurRender::BlurRender(const SceneContext& context, const Camera& camera, const RenderParams& render,
                       const BlurParams& params)
    : camera_(camera), params_(params), threads_(render.threads), pinhole_(context, pinhole_of(camera), render) {
  stats_ = pinhole_.stats();
  stats_.method = "blur";
  coc_ = coc_from_depth(camera_, pinhole_.result().depth);
}

bool BlurRender::add_samples(int count, const std::atomic<bool>* cancel, const ProgressFn& progress) {
  const bool ok = pinhole_.add_samples(count, cancel, progress);
  RenderStats s = pinhole_.stats();
  s.method = "blur";
  if (blur_seconds_ > 0.0) {
    s.add_stage("blur", blur_seconds_);
    s.total_seconds += blur_seconds_;
  }
  stats_ = s;
  return ok;
}

int BlurRender::samples_done() const { return pinhole_.samples_done(); }

RenderResult BlurRender::result() const {
  if (image_spp_ != pinhole_.samples_done()) {
    const auto t0 = Clock::now();
    RenderResult r = pinhole_.result();
    r.beauty = blur_by_coc(r.beauty, r.depth, coc_, params_.max_radius, threads_);
    const double dt = seconds_since(t0);
    blur_seconds_ += dt;
    stats_.add_stage("blur", dt);
    stats_.total_seconds += dt;
    image_ = std::move(r);
    image_spp_ = pinhole_.samples_done();
  }
  RenderResult out = image_;
  out.stats = stats_;
  return out;
}

}  // namespace fdof
