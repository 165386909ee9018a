// Reconstruction of an image from scattered samples (the adaptive renderer's image samples):
// each pixel is a Gaussian-weighted local-linear fit of its K nearest samples, the Gaussian's
// width set by the local sample spacing. See docs/method.md ("Reconstruction").
//
// Why local-linear rather than the plain weighted mean: where the density changes, a weighted
// mean leans toward the denser side; the fit reproduces any linear function exactly, so a
// ramp is exact and a density gradient does not shift edges. The result is clamped to the range
// of the neighbours' values, which keeps it from overshooting (no negative radiance).
// Reconstruction interpolates: it is consistent (the filter shrinks to the pixel box as the
// density grows) but not unbiased at any finite density.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <span>
#include <vector>

#include "core/image.h"

namespace fdof {

struct ReconstructionParams {
  int neighbours = 12;            // K: samples per pixel fit (more are taken where a pixel holds more)
  float width_in_spacings = 0.5f;  // Gaussian standard deviation, in units of the local spacing
  // The first `radiance_channels` channels are RGB radiance (0 or 3): where samples are denser
  // than one per pixel, a neighbour outside a pixel that holds samples of its own enters the fit
  // no brighter than `bright_limit` times the brightest of them (in luminance, plus
  // `bright_floor`), so that a bright edge (an emitter, a glint) does not bleed into the dark
  // pixels beside it; the limit rises toward the median neighbour as far as the own samples'
  // witness allows (reconstruct_into).
  int radiance_channels = 0;
  float bright_limit = 4.0f;
  float bright_floor = 0.01f;
};

// Samples bucketed in grids of 1, 2, 4, ... pixel cells, so that a K-nearest query scans a few
// cells whatever the local density (densities here range over four decades).
class SampleIndex {
 public:
  SampleIndex() = default;
  // confidence: optional per-sample weights multiplying the filter's (e.g. a sample's lens
  // count: its mean's variance is sigma^2 / n, so n is its inverse-variance weight); empty = 1.
  SampleIndex(std::span<const glm::vec2> positions, int width, int height, std::span<const float> confidence = {});
  // The k nearest samples to q (fewer if there are fewer), nearest first; dist2 their squared
  // distances in pixels^2.
  void nearest(glm::vec2 q, int k, std::vector<uint32_t>& indices, std::vector<float>& dist2) const;
  // Samples whose position lies in pixel (x, y).
  int count_in_pixel(int x, int y) const;
  // The smallest spacing (pixels, sqrt of the area per sample) of the samples in any block of
  // 3 x 3 cells of 4 pixels about a cell that meets the rectangle [x0, x1) x [y0, y1) (12 pixels
  // wide, less where the image's edge cuts them); +inf where they hold no sample.
  float densest_spacing(int x0, int y0, int x1, int y1) const;
  int width() const { return width_; }
  int height() const { return height_; }
  size_t size() const { return positions_.size(); }
  glm::vec2 position(uint32_t i) const { return positions_[i]; }
  float confidence(uint32_t i) const { return confidence_.empty() ? 1.0f : confidence_[i]; }

 private:
  struct Level {
    int cell = 1;  // pixels per cell side
    int cells_x = 0, cells_y = 0;
    std::vector<uint32_t> start;  // CSR: samples of cell c are order[start[c] .. start[c+1])
    std::vector<uint32_t> order;
    std::vector<glm::vec2> sorted;  // positions_[order[o]]: a cell's samples side by side
    std::vector<uint32_t> block;    // samples in the 3x3 cells around each cell
  };
  int width_ = 0, height_ = 0;
  std::vector<glm::vec2> positions_;
  std::vector<float> confidence_;
  std::vector<Level> levels_;
  int cell_count(const Level& level, int cx, int cy) const;
  // The rings of level li's cells around q, nearest first, into `best`; returns how many of
  // the k were found.
  template <class Best>
  int scan(const Level& level, int li, glm::vec2 q, int k, Best& best) const;
};

// The reconstruction filter of one pixel: sample indices and weights (summing to one; some may
// be negative, from the linear term).
struct PixelFilter {
  std::vector<uint32_t> samples;
  std::vector<float> weights;
};

// Fills `filter` for pixel (x, y); `scratch` is reused between calls.
void reconstruction_filter(const SampleIndex& index, int x, int y, const ReconstructionParams& params, PixelFilter& filter,
                           std::vector<float>& scratch);

// Reconstructs an image with values.size() / index.size() channels per sample (values laid
// out sample-major). Pixels with no sample in the whole image are zero. In 16-pixel tiles
// whose samples are 2 or more pixels apart, at the centre and (within sqrt(2)) in the densest
// 12-pixel block, the fit is evaluated on a lattice every 2, 4 or 8 pixels (never more
// than the spacing), whose nodes on a tile's edges serve both tiles, and
// interpolated bilinearly: it varies over the spacing, so this changes little and makes the
// sparse first passes cheap.
Image reconstruct_image(const SampleIndex& index, std::span<const float> values, int channels,
                        const ReconstructionParams& params);

// The same into images the caller made (at most 4, of the index's size), each taking the next
// of the values' channels: a renderer's layers filled in place, with no image of every channel
// to unpack (whose fresh pages cost the first image about 30 ms on these VMs). Every pixel is
// written. Throws std::invalid_argument if the images do not fit.
// witness: optional, per sample, the brightest luminance its estimate allows (its mean plus a
// few standard errors): the bright-neighbour limit rises toward the median neighbour up to the
// own samples' witness, since a sample of one path that found its light blocked reads 0 and is
// no evidence that its pixel is dark. Empty: the mean (the limit from the own samples alone).
// low_witness: optional, per sample, the darkest luminance its estimate allows (its mean less a
// few standard errors, >= 0); given, fireflies are limited. A firefly reads above `bright_limit`
// times the mean of the samples in its 24-pixel block (plus `bright_floor`), and either its low
// witness is under half its reading (one path carries it) or it lies in no bright region (of its
// 4 nearest samples, 2 or more in other pixels over their limit and sure too, or one that has 2
// or more itself): nothing says the pixels around it are bright (a point on a glint smaller
// than the spacing, however sure its paths). It enters the fits of the pixels it does not lie
// in no brighter than `bright_limit` times their median neighbour (plus `bright_floor`): it is
// a dot in its own pixel, not a blotch over its neighbours'. It spreads again once its paths
// are sure of it and sure bright samples in other pixels surround it. At every density.
// Throws std::invalid_argument if a witness is neither empty nor one per sample.
void reconstruct_into(const SampleIndex& index, std::span<const float> values, int channels,
                      const ReconstructionParams& params, std::span<Image* const> images,
                      std::span<const float> witness = {}, std::span<const float> low_witness = {});

}  // namespace fdof
