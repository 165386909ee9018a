// Refinement where a fourier render's samples contradict its analysis: after each pass, a floor
// on the image density for the passes after it, in the cells where
//  - neighbouring image samples differ by far more than their noise and by several times the
//    darker one's radiance: a defocused highlight's disk, whose edge is sharp at any blur, a
//    glint or a shadow edge between sparse samples. The analysis sees a highlight only where a
//    ray through the lens centre meets it, and predicts the smooth blur around it; or
//  - the same, however noisy, where a sample's lens samples reached N_l: its error can then only
//    fall with more image samples, and so can the jump's place.
// A flagged cell's floor is `growth` times its densest pixel, up to a cap in samples per pixel,
// so a feature that stays unresolved keeps being refined pass after pass. See docs/adaptive.md,
// "Refinement where the samples disagree".
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "core/image.h"

namespace fdof {

struct JumpRefinementParams {
  bool enabled = true;
  // The passes whose samples set floors: those at a target error E_p of at most this, within
  // half a pass's step (2^(1/4)), so that a schedule that steps over it (0.113, 0.08 for a
  // target of 0.01) starts at the pass next to it. Above it, at the low budgets those passes
  // end, the image's error is mostly noise, which the rays a floor takes would lower more.
  float start_error = 0.1f;
  int cell_px = 8;            // pixels per side of the cells samples are binned and floored in
  float jump_ratio = 3.0f;    // a jump counts where hi - lo > ratio (lo + 0.1 mean + 0.1), luminance
  float significance = 3.0f;  // ... and hi - lo > significance x the two samples' errors combined
  // Samples per pixel a floor reaches at most: 1 where a sample of the 3x3 cells reached N_l
  // (a highlight's disk, whose edge is sharp to the pixel), half that elsewhere (an edge the
  // density blurs, where 1 cost the noise more than it took off the bias at low budgets).
  float floor_cap = 0.5f;
  float lens_limit_floor_cap = 1.0f;
  float growth = 4.0f;        // a flagged cell's floor, times its densest pixel's density
  // In a cell with a floor, the fraction of its lens samples the measured-noise term asks for
  // (FourierRender::lens_ask). The jump says that the error there is the reconstruction's, which
  // the image samples lower and the lens samples do not; the rays go to the next passes. Where
  // no jump is seen, the same relaxation made the error worse. 1: none.
  float noise_samples_fraction = 0.5f;
};

// What the refinement reads of one image sample.
struct RefinementSample {
  glm::vec2 film{0.0f};        // pixels
  float mean = 0.0f;           // luminance of its lens samples' mean
  float squared_error = 0.0f;  // of that mean
  uint32_t lens_samples = 0;
};

// The unbiased variance of one lens sample's luminance from n of them (their luminance sum and
// sum of squares); 0 below 2.
float path_variance(uint32_t n, float luminance_sum, float luminance_sq_sum);

// The squared error of an image sample's mean from its n lens samples' luminance sum and sum of
// squares: their own variance, but not below a quarter of the region's pooled variance per path
// (`pooled_variance`, in luminance^2), since two or three lens samples often agree by chance; the
// pooled alone for n = 1. Divided by n.
float refinement_squared_error(uint32_t n, float luminance_sum, float luminance_sq_sum, float pooled_variance);

// Raises `floor` (cells of params.cell_px pixels, one channel; made on first use) where the
// samples show an unresolved jump, or a jump beside a sample at `max_lens_spp`, from the density
// the samples were placed at. Never lowers it, and never above the cap (and max_image_spp).
// Returns the cells flagged this time.
int raise_refinement_floor(const std::vector<RefinementSample>& samples, const Image& density,
                           int max_lens_spp, float max_image_spp, const JumpRefinementParams& params, Image& floor);

// The floor of pixel (x, y)'s cell (clamped to the floor's cells), 0 where there is none.
float refinement_floor_at(const Image& floor, int cell_px, int x, int y);

// `density` raised to the floor of each pixel's cell, in place.
void apply_refinement_floor(const Image& floor, int cell_px, Image& density);

}  // namespace fdof
