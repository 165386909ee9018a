// The paper's Sec. 4.3 baseline, method `adaptive-lens`: every pixel gets a pilot of stratified
// samples (its area and the lens jointly, as the stratified method), whose variance estimates
// the variance over the lens; Eq. 6 then gives each pixel its count n = k (sigma^2)^(2/3),
// k = E^(-4/3). Image sampling stays uniform: every pixel is sampled over its own area.
//
// Progressive: pass 0 is the pilot; pass p >= 1 has target error E_p = first_pass_error 2^(1-p),
// down to target_error (or on, below it, until a budget stops it). Each pass raises every
// pixel to its count at E_p, continuing the pixel's Sobol sequence, with the variance measured
// on all the pixel's samples so far. Beyond the paper, a floor pilot_spp (E_1 / E_p)^(1/3) keeps
// pixels whose pilot happened to show no variance converging.
#pragma once
#include <atomic>
#include <cstdint>
#include <vector>

#include "core/render.h"

namespace fdof {

struct AdaptiveLensParams {
  int bounces = 1;                  // indirect bounces of the radiance estimator
  uint64_t seed = 0;
  int threads = 0;                  // 0 = all cores
  int pilot_spp = 8;                // samples per pixel of the variance estimate
  int max_spp = 4096;               // samples per pixel at most
  float target_error = 0.05f;       // E of the last pass; k = E^(-4/3)
  float first_pass_error = 0.4f;    // E of the first pass after the pilot
  bool stop_at_target = true;       // false: passes go on below target_error until a budget stops them
  double time_budget = 0.0;         // seconds, 0 = none: stop after the last pass that fits
  uint64_t ray_budget = 0;          // primary rays, 0 = none: stop after the last pass that fits
};

// One finished pass; times and counts are totals since the render started. Passes of the
// schedule that would add no ray are skipped.
struct AdaptiveLensPass {
  float target_error = 0.0f;  // 0 for the pilot
  double seconds = 0.0;
  uint64_t primary_rays = 0;
};

class AdaptiveLensRender {
 public:
  // Traces the depth map (the Z layer) and the pilot.
  AdaptiveLensRender(const SceneContext& context, const Camera& camera, const AdaptiveLensParams& params);

  // Primary rays the next pass would add (0: nothing left to add, or the target error reached).
  uint64_t planned_rays() const;
  bool finished() const;
  // Runs the next pass. Returns false when cancelled (the pass is discarded).
  bool run_pass(const std::atomic<bool>* cancel = nullptr, const ProgressFn& progress = {});
  void run(const std::atomic<bool>* cancel = nullptr, const ProgressFn& progress = {});

  RenderResult result() const;
  const std::vector<AdaptiveLensPass>& passes() const { return passes_; }
  const RenderStats& stats() const { return stats_; }
  // samples.Y: samples per pixel so far.
  Image samples_per_pixel() const;
  // variance.Y: the measured relative variance of one sample, mean over RGB of var / (mean^2 + 0.01).
  Image relative_variance() const;

 private:
  float error_of_pass(int pass) const;
  uint32_t count_for(size_t pixel, int pass) const;
  bool trace_to_counts(int pass, const std::atomic<bool>* cancel, const ProgressFn& progress);
  uint64_t rays_at(int pass) const;
  int next_useful_pass(uint64_t& rays) const;  // -1: none

  const SceneContext& context_;
  Camera camera_;
  AdaptiveLensParams params_;
  int width_ = 0, height_ = 0;
  std::vector<uint32_t> count_;
  std::vector<glm::dvec3> sum_, sum_sq_;
  std::vector<glm::vec3> normal_sum_, albedo_sum_;
  std::vector<float> coverage_sum_;
  Image depth_;
  std::vector<AdaptiveLensPass> passes_;
  RenderStats stats_;
  int next_pass_ = 0;  // index in the schedule of E of the next pass to consider
};

// Samples per pixel for a relative variance of one sample at target error E (Eq. 6):
// n = E^(-4/3) (sigma^2)^(2/3), at least `floor_spp`, at most max_spp.
float adaptive_lens_count(float variance, float target_error, float floor_spp, int max_spp);

}  // namespace fdof
