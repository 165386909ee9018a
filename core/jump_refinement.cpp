#include "core/jump_refinement.h"

#include <algorithm>
#include <cmath>

namespace fdof {
namespace {

// Of two or three lens samples' own variance, this share of the region's is trusted at least.
constexpr float kPooledShare = 0.25f;
// Luminance below which a jump does not count (relMSE's normalisation L^2 + 0.01).
constexpr float kDarkLuminance = 0.1f;

struct CellSummary {
  float lo = INFINITY, hi = -INFINITY;  // the darkest and brightest sample mean
  float lo_error = 0.0f, hi_error = 0.0f;  // their squared errors
  double sum = 0.0;  // of the sample means
  int count = 0;
  bool lens_capped = false;
  float densest = 0.0f;  // the largest density of its pixels
};

}  // namespace

float path_variance(uint32_t n, float luminance_sum, float luminance_sq_sum) {
  if (n < 2) return 0.0f;
  const float count = float(n);
  const float mean = luminance_sum / count;
  return std::max(0.0f, (luminance_sq_sum - luminance_sum * mean) / (count - 1.0f));
}

float refinement_squared_error(uint32_t n, float luminance_sum, float luminance_sq_sum, float pooled_variance) {
  if (n == 0) return INFINITY;
  const float own = n > 1 ? path_variance(n, luminance_sum, luminance_sq_sum) : pooled_variance;
  const float error = std::max(own, kPooledShare * pooled_variance) / float(n);
  return std::isfinite(error) ? error : INFINITY;
}

int raise_refinement_floor(const std::vector<RefinementSample>& samples, const Image& density,
                           int max_lens_spp, float max_image_spp, const JumpRefinementParams& params, Image& floor) {
  const int cell = std::max(1, params.cell_px);
  const int cells_x = (density.width + cell - 1) / cell, cells_y = (density.height + cell - 1) / cell;
  if (floor.width != cells_x || floor.height != cells_y || floor.channels != 1) floor = Image(cells_x, cells_y, 1, 0.0f);
  if (!params.enabled || cells_x == 0 || cells_y == 0) return 0;
  std::vector<CellSummary> cells(size_t(cells_x) * cells_y);
  const auto cell_of = [&](glm::vec2 film) -> CellSummary& {
    // Clamped as floats first: a NaN or a far-off position lands in a border cell.
    const float x = film.x >= 0.0f ? std::min(film.x, float(density.width - 1)) : 0.0f;
    const float y = film.y >= 0.0f ? std::min(film.y, float(density.height - 1)) : 0.0f;
    return cells[size_t(int(y) / cell) * cells_x + size_t(int(x) / cell)];
  };
  for (const RefinementSample& s : samples) {
    if (s.lens_samples == 0 || !std::isfinite(s.mean)) continue;
    CellSummary& c = cell_of(s.film);
    if (s.lens_samples >= uint32_t(std::max(1, max_lens_spp))) c.lens_capped = true;
    if (s.mean < c.lo) { c.lo = s.mean; c.lo_error = s.squared_error; }
    if (s.mean > c.hi) { c.hi = s.mean; c.hi_error = s.squared_error; }
    c.sum += s.mean;
    ++c.count;
  }
  for (int y = 0; y < density.height; ++y)
    for (int x = 0; x < density.width; ++x) {
      CellSummary& c = cells[size_t(y / cell) * cells_x + size_t(x / cell)];
      c.densest = std::max(c.densest, density.at(x, y, 0));
    }
  const float cap = std::min(params.floor_cap, max_image_spp);
  const float lens_limit_cap = std::min(params.lens_limit_floor_cap, max_image_spp);
  int flagged = 0;
  for (int cy = 0; cy < cells_y; ++cy)
    for (int cx = 0; cx < cells_x; ++cx) {
      // The darkest and the brightest sample of the 3x3 cells around: a jump across a cell's
      // border counts on both sides.
      CellSummary around;
      for (int y = std::max(0, cy - 1); y <= std::min(cells_y - 1, cy + 1); ++y)
        for (int x = std::max(0, cx - 1); x <= std::min(cells_x - 1, cx + 1); ++x) {
          const CellSummary& c = cells[size_t(y) * cells_x + x];
          if (c.count == 0) continue;
          around.lens_capped = around.lens_capped || c.lens_capped;
          if (c.lo < around.lo) { around.lo = c.lo; around.lo_error = c.lo_error; }
          if (c.hi > around.hi) { around.hi = c.hi; around.hi_error = c.hi_error; }
          around.sum += c.sum;
          around.count += c.count;
        }
      if (around.count < 2) continue;
      const float mean = float(around.sum / around.count);
      const float jump = around.hi - around.lo;
      const float noise = std::sqrt(around.lo_error + around.hi_error);
      if (!(jump > params.jump_ratio * (around.lo + 0.1f * mean + kDarkLuminance))) continue;
      // Where samples reached N_l the jump counts however noisy: their noise does not fall by
      // more lens samples, and the jump's place only by more image samples (a defocused
      // highlight, each sample seeing it through a sliver of the lens).
      if (!around.lens_capped && !(jump > params.significance * noise)) continue;
      float& f = floor.at(cx, cy, 0);
      const float raised = std::min(around.lens_capped ? lens_limit_cap : cap,
                                    params.growth * cells[size_t(cy) * cells_x + cx].densest);
      if (std::isfinite(raised)) f = std::max(f, raised);
      ++flagged;
    }
  return flagged;
}

namespace {

// The floor's cell along one axis for pixel coordinate v, clamped to its `cells`.
int floor_cell(int v, int cell_px, int cells) { return std::clamp(v / std::max(1, cell_px), 0, cells - 1); }

}  // namespace

float refinement_floor_at(const Image& floor, int cell_px, int x, int y) {
  if (floor.width == 0 || floor.height == 0) return 0.0f;
  return floor.at(floor_cell(x, cell_px, floor.width), floor_cell(y, cell_px, floor.height), 0);
}

void apply_refinement_floor(const Image& floor, int cell_px, Image& density) {
  if (floor.width == 0 || floor.height == 0) return;
  for (int y = 0; y < density.height; ++y) {
    const int cy = floor_cell(y, cell_px, floor.height);  // per row; the cells refinement_floor_at reads
    for (int x = 0; x < density.width; ++x) {
      float& d = density.at(x, y, 0);
      d = std::max(d, floor.at(floor_cell(x, cell_px, floor.width), cy, 0));
    }
  }
}

}  // namespace fdof
