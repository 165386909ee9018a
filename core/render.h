// The stratified method: every pixel gets the same number of samples, its area and the lens
// stratified jointly by a 4D Owen-scrambled Sobol sequence. Progressive: samples are added in
// passes, each continuing the pixel's sequence, so any prefix is a stratified render.
#pragma once
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/integrator.h"

namespace fdof {

struct RenderParams {
  int width = 640;    // pixels
  int height = 480;   // pixels
  int spp = 64;       // samples per pixel (each one camera ray through its own lens point)
  int bounces = 1;    // 0 = direct lighting only
  uint64_t seed = 0;  // fixes every random choice
  int threads = 0;    // 0 = all cores
};

// Seconds spent per stage, in the order the stages ran.
struct StageTime {
  std::string name;
  double seconds = 0.0;
};

struct RenderStats {
  std::string method = "stratified";
  double total_seconds = 0.0;
  std::vector<StageTime> stages;
  std::vector<StageTime> analysis_stages;  // fourier: the analysis's own stages, which ran (AnalysisMaps::stages)
  uint64_t image_samples = 0;  // points of the image plane that got a radiance estimate
  RayCounts rays;              // rays.camera = primary rays
  // Samples per pixel where every pixel takes as many (stratified, blur); 0 where they differ
  // (fourier, adaptive-lens: image_samples and the samples.Y layer say how many).
  int spp = 0;
  double stage_seconds(const std::string& name) const;
  void add_stage(const std::string& name, double seconds);
};

struct RenderResult {
  Image beauty;  // R, G, B, A (A = fraction of samples that hit geometry)
  Image depth;   // Z: depth along the view axis of the surface seen through the lens centre
  Image normal;  // N.X, N.Y, N.Z: first-hit shading normal, averaged over samples (world space)
  Image albedo;  // albedo.R/G/B: first-hit reflectance, averaged over samples
  RenderStats stats;
};

// Called now and then from worker threads with the fraction done in [0,1].
using ProgressFn = std::function<void(float fraction)>;

// Depth map through the lens centre at pixel centres, in coherent 4x4 packets.
Image render_depth_map(const SceneContext& context, const Camera& camera, int threads = 0);

class StratifiedRender {
 public:
  StratifiedRender(const SceneContext& context, const Camera& camera, const RenderParams& params);
  // Adds samples [samples_done(), samples_done() + count) to every pixel. Returns false when
  // cancelled (the pass is then discarded and the image stays as it was).
  bool add_samples(int count, const std::atomic<bool>* cancel = nullptr, const ProgressFn& progress = {});
  int samples_done() const { return spp_done_; }
  RenderResult result() const;
  const RenderStats& stats() const { return stats_; }

 private:
  const SceneContext& context_;
  Camera camera_;
  RenderParams params_;
  int spp_done_ = 0;
  std::vector<glm::vec3> radiance_sum_, normal_sum_, albedo_sum_;
  std::vector<float> coverage_sum_;
  Image depth_;
  RenderStats stats_;
};

// Renders params.spp samples per pixel in one go.
RenderResult render_stratified(const SceneContext& context, const Camera& camera, const RenderParams& params,
                               const ProgressFn& progress = {});

// Pixel seeds: the same for a pixel whatever the pass or thread.
uint64_t pixel_seed(uint64_t seed, int x, int y);

}  // namespace fdof
