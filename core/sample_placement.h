// Image-sample placement for the adaptive renderer: points whose local count follows a density
// map (samples per pixel) and which stay well spread at every density up to 4 per pixel; above
// that, shifted copies of the tile are stacked, each well spread but independent of the others.
//
// A ranked blue-noise tile: N points on the unit torus, ordered so that every prefix is itself
// well spread (Mitchell's best-candidate algorithm). The tile is repeated over the image; a point
// of rank r in a tile covering A pixels is kept where r < rho * A, rho the density at the point.
// Like Ostromoukhov et al.'s hierarchical importance sampling this thresholds a precomputed
// progressive point set against the density, and a pass of higher density keeps every point of
// the passes before. See docs/method.md ("Image sample placement").
#pragma once
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "core/image.h"

namespace fdof {

constexpr int kTilePoints = 1024;       // points in one ranked tile
constexpr int kTilePixels = 16;         // the tile spans 16 x 16 pixels: 4 samples per pixel per layer
constexpr float kMaxImageDensity = 64;  // samples per pixel at most (16 shifted layers of the tile)
constexpr float kMinImageDensity = 1.0f / 256.0f;  // at least one sample per tile, whatever the scale

// The ranked tile: positions in [0,1)^2, in rank order: make_ranked_tile(kTilePoints, 1,
// 0x5eedb10e), stored in core/ranked_tile_data.inc.
const std::vector<glm::vec2>& ranked_blue_noise_tile();

// Builds a ranked tile of `count` points with `candidates_per_point` x (points so far + 1)
// candidates each; exposed for tests.
std::vector<glm::vec2> make_ranked_tile(int count, int candidates_per_point, uint64_t seed);

struct PlacedSample {
  glm::vec2 film{0.0f};  // continuous pixel coordinates
  uint64_t id = 0;       // unique for a seed and image size: keys the sample's random streams
  uint32_t tile = 0;     // which tile of the tiling it came from
  uint32_t rank = 0;     // its rank in the tile, over every layer: the samples of a region at any
                         // density are the ranks 0 .. rho A, so a sequence indexed by rank (the
                         // lens offsets) stays well spread over the samples kept
};

// The samples kept at density density_hi(x) but not at density_lo(x) (an empty density_lo
// keeps every sample of density_hi), densities in samples per pixel, clamped to
// kMaxImageDensity. A pass that raises the density everywhere thus adds samples and keeps the
// old ones. The tiling is shifted by the seed. Sorted by tile, then rank: neighbours in the
// list are neighbours in the image, which keeps packets of camera rays coherent.
std::vector<PlacedSample> place_image_samples(const Image& density_lo, const Image& density_hi, uint64_t seed);

// The expected number of samples place_image_samples keeps: the integral of the clamped density.
double expected_image_samples(const Image& density);

// The density to sample at so that reconstruction from `neighbours` nearest samples does not
// reach across a feature: `scale` x density, raised near dense regions. A pixel whose K
// nearest samples spread over a radius sqrt(K / (pi rho)) must not reach a feature at distance
// d (Chebyshev), so it gets at least min(rho_feature, K / (pi (1.5 d)^2)): the window radii
// double, which costs the factor 1.5 (see docs/adaptive.md). Never lower than
// scale x density nor kMinImageDensity; growing scale never lowers it anywhere.
Image reconstruction_safe_density(const Image& density, float scale, int neighbours);

// reconstruction_safe_density at any scale from windows computed once: the max filter commutes
// with a positive scale and with the clamp, so each pass of a progressive render needs only
// the cheap combination (the filters were most of a pass's placement). Holds one image per
// window radius (1, 2, 4, ... up to about 64 pixels for K = 12).
class SafeDensity {
 public:
  SafeDensity() = default;
  SafeDensity(const Image& density, int neighbours);
  Image at_scale(float scale) const;
  bool empty() const { return raw_.width == 0; }

 private:
  Image raw_;  // the density, NaN and negative values as 0
  std::vector<std::pair<int, Image>> windows_;  // radius, max of raw_ over it (Chebyshev)
  float reach2_ = 0.0f;  // K / pi
};

}  // namespace fdof
