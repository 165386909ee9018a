// The paper's Sec. 4.4 baseline, method `blur`: a pinhole render blurred by each pixel's circle
// of confusion. Biased by design: it knows one depth per pixel and no visibility, so it cannot
// show what a sharp foreground hides from the pinhole, nor a blurred foreground's partial
// occlusion (the paper's Fig. 11: small blurred leaves over a focused background).
//
// The blur is a scatter written as a gather: pixel q spreads its radiance uniformly over its
// circle of confusion (a disk of diameter coc_diameter_pixels(camera, z_q), at least one pixel,
// with a one-pixel soft edge), so it reaches pixel p with weight coverage / area_q. Depth-aware:
// q does not reach a pixel p in front of it unless p's own disk also reaches q, so that a
// sharp foreground is not smeared by the blurred background behind it. Each pixel is the
// weighted mean of what reaches it (it always reaches itself). Polygonal apertures are blurred
// as disks.
#pragma once
#include <atomic>
#include <cstdint>

#include "core/render.h"

namespace fdof {

// The pinhole render's settings (bounces, seed, threads) come from RenderParams.
struct BlurParams {
  int max_radius = 64;  // pixels: circles of confusion are clamped to this radius (the gather's cost)
};

// The circle-of-confusion diameter per pixel (coc.Y, pixels) of a depth map (Z, metres;
// kMissDepth: at infinity).
Image coc_from_depth(const Camera& camera, const Image& depth);

// Blurs an RGB(A) image by the circles of confusion `coc` (diameters, pixels), with depths
// `depth` for the occlusion test. Every channel is blurred with the same weights.
Image blur_by_coc(const Image& image, const Image& depth, const Image& coc, int max_radius_pixels, int threads = 0);

class BlurRender {
 public:
  // The camera's lens sets the blur; the render itself is a pinhole.
  BlurRender(const SceneContext& context, const Camera& camera, const RenderParams& render, const BlurParams& params);
  // Adds pinhole samples per pixel. Returns false when cancelled.
  bool add_samples(int count, const std::atomic<bool>* cancel = nullptr, const ProgressFn& progress = {});
  int samples_done() const;
  // The blurred image; the blur runs on the first call after new samples and its time is added
  // to the render's (stage "blur").
  RenderResult result() const;
  const RenderStats& stats() const { return stats_; }
  const Image& coc() const { return coc_; }

 private:
  Camera camera_;
  BlurParams params_;
  int threads_ = 0;
  StratifiedRender pinhole_;
  Image coc_;
  mutable RenderStats stats_;
  mutable RenderResult image_;
  mutable int image_spp_ = -1;
  mutable double blur_seconds_ = 0.0;
};

}  // namespace fdof
