// The Fourier analysis of depth of field (Soler et al. 2009, Sections 2 and 3.1-3.4): spectra
// of the local light field at the visible points, carried to the lens through free space,
// occluders and the aperture, give per pixel the image-space bandwidth, the image sample density,
// the variance over the lens and the lens sample count. See docs/method.md.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/integrator.h"
#include "core/render.h"

namespace fdof {

// The target errors E the analysis and the adaptive renders take; the command line refuses others.
constexpr float kMinTargetError = 1e-6f, kMaxTargetError = 1e9f;

struct AnalysisParams {
  int grid = 4;                   // one analysis ray per grid x grid pixels, 1 to 64 (the paper: 2 to 10, 1/4 to 1/100 of them)
  float max_image_spp = 4.0f;     // N_s: image samples per pixel at most (paper: 4)
  float min_image_spp = 1.0f / 64.0f;  // rho_min: image samples per pixel at least
  int max_lens_spp = 256;         // N_l: lens samples per image sample at most (paper: up to 2500)
  float target_error = 0.05f;     // E: target relative standard error per pixel; k = E^(-4/3)
  int spectrum_samples = 32;      // n_s: frequency samples per analysis ray
  uint64_t seed = 0;
  int threads = 0;                // 0 = all cores
};

struct AnalysisMaps {
  int width = 0, height = 0;
  Image depth;          // Z: depth along the view axis through the lens centre (kMissDepth: none)
  Image coc;            // coc.Y: circle-of-confusion diameter, pixels
  Image bandwidth;      // bandwidth.Y: image-space bandwidth xi, cycles per pixel (98th percentile)
  Image density;        // density.Y: image samples per pixel rho, in [min_image_spp, max_image_spp]
  Image lens_variance;  // lens_variance.Y: predicted variance of the radiance over the lens, relative
                        // (divided by L^2 + 0.01, the relMSE normalisation)
  Image lens_spp;       // lens_spp.Y: lens samples per image sample, in [1, max_lens_spp]
  Image occlusion;      // occlusion.Y: number of occluders found for the pixel (0 = none)
  std::vector<StageTime> stages;  // stages that ran, with their seconds
  std::vector<StageTime> stage_cpu_seconds;  // the same stages, with the process CPU seconds each took (all threads)
  double total_seconds = 0.0;
  // The density map summed, and its samples' lens samples: the render scales the density by
  // kDensityReferenceError / E (estimate_fourier_render in core/adaptive.h gives its plan).
  double image_samples = 0.0;
  double primary_rays = 0.0;
  uint64_t analysis_rays = 0;     // rays the analysis itself traced (depth map, shadow)
  uint64_t depth_rays = 0;        // of those, the depth stage's: every pixel's, or only the cells' where the map was drawn
  bool depth_drawn = false;       // the depth map was rasterized (its stage traced only the cells' rays)
  size_t transient_bytes = 0;     // per-cell and per-column data the analysis held beyond these maps
};

// What the analysis keeps between calls on one scene (texture pyramids, and its per-cell scratch
// memory): the viewer analyses again on every change of focus or aperture and pays for these
// once. One cache serves one call at a time.
// With keep_pose, the cache also keeps what depends only on the camera's pose, image size and grid
// (the depth map, the visible points, their shading and shadows): a call that changes only the
// focus or the aperture traces no ray, and its `stages` say so (`coc` for `depth`, `lens-texture`
// or nothing for `illumination`). Its maps are the same, bit for bit, as a fresh call's.
struct AnalysisCacheData;
struct AnalysisCache {
  std::shared_ptr<AnalysisCacheData> data;
  bool keep_pose = true;
};

// Runs every stage the scene needs; `maps.stages` says which ran.
AnalysisMaps analyze(const SceneContext& context, const Camera& camera, const AnalysisParams& params);
AnalysisMaps analyze(const SceneContext& context, const Camera& camera, const AnalysisParams& params, AnalysisCache& cache);

// The channel names and images of the maps, for EXR output: Z, coc.Y, bandwidth.Y, density.Y,
// lens_variance.Y, lens_spp.Y, occlusion.Y.
std::vector<std::pair<std::string, const Image*>> analysis_layers(const AnalysisMaps& maps);

}  // namespace fdof
