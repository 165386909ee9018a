// Local bandwidth of a texture, from the energy of its detail at each scale (a Laplacian-style
// pyramid): goes beyond the paper, which could only use a texture's highest frequency.
//
// The pyramid is a Haar (box) pyramid of luminance (0.2126 R + 0.7152 G + 0.0722 B of linear RGB;
// non-finite luminance counts as 0). Level l has max(1, w >> l) x max(1, h >> l) texels; along each
// axis texel i of level l covers level-0 texels [i 2^l, (i + 1) 2^l), except the last one, which
// also takes the leftover texels of a non-power-of-two size (up to 2^(l+1) - 1 of them). Level l+1's
// texel is the area-weighted mean of its 1 to 3 x 1 to 3 children, so every texel holds the exact
// mean over its level-0 block. The detail D_l = L_l - nearest_upsample(L_{l+1}): nearest, because
// then detail is orthogonal to the coarser level and the detail energies add up to the variance
// (which is what local_texture_contrast reads), and a texture that is piecewise constant on
// aligned 2^k blocks has no detail below level k.
//
// Level l's detail is a +-1 pattern with a period of 2^(l+1) level-0 texels, so it is assigned the
// bandwidth 0.5 / 2^l cycles per level-0 texel (the top of its band [0.25, 0.5] / 2^l, so the
// assignment errs on the high side): level 0 -> 0.5, level 3 -> 1/16.
#pragma once
#include <vector>

#include "core/texture.h"

namespace fdof {

struct TextureBandwidth {
  int width = 0, height = 0;  // level 0 size (the texture's)
  // detail_energy[l]: the energy (mean squared luminance difference) of the detail lost between
  // level l and level l+1, pooled over siblings: the area-weighted mean of D_l^2 over the children
  // of each texel of level l + 1 (their variance), so a single-texel feature marks its whole 2x2
  // block. Stored once per parent, row-major per texel of level l + 1 (a quarter of the memory of
  // one value per texel of level l); read a texel of level l through detail_energy_at. The last
  // (1x1) level loses nothing: one 0.
  std::vector<std::vector<float>> detail_energy;
  std::vector<int> level_width, level_height;
  float mean_luminance = 0.0f;

  // level_mean[l], level_variance[l] for l >= 1, row-major per texel of level l: mean and variance
  // of the luminance over the texel's level-0 block. Entry 0 is left empty (a single texel has
  // no variance; contrast reads level 1 and up), which keeps the memory under ~3 floats per texel.
  std::vector<std::vector<float>> level_mean, level_variance;
  // max_energy[l][k]: per texel of level m = l + 2 + k, the max of detail_energy[l] over the
  // texel's block. Level l + 1 needs no table: detail_energy[l] is stored per texel of it.
  std::vector<std::vector<std::vector<float>>> max_energy;
};

// Throws InputError for textures of more than 2^28 texels (the loaders' limit). A texture with no
// texels (width or height <= 0) gives an empty TextureBandwidth, for which both queries return 0.
TextureBandwidth make_texture_bandwidth(const Texture& texture);

// Level l's detail energy at its texel (x, y) (the value pooled over its siblings); 0 out of range.
float detail_energy_at(const TextureBandwidth& bw, int level, int x, int y);

// Highest frequency, in cycles per texel of level 0 (0 to 0.5), whose detail is significant around
// uv within a footprint of `footprint_texels` level-0 texels (detail energy above
// `relative_threshold` times the squared mean luminance). Constant textures give 0.
//
// uv as in glTF ((0,0) top-left), wrapped as repeat whatever the texture's wrap mode. The footprint
// is the square of side footprint_texels centred on uv. Let m be the finest level whose texels
// span at least the footprint (2^m >= footprint_texels; 0 for footprints <= 1 or NaN; at most the
// top level); the region is the 1 to 2 x 1 to 2 texels of level m that contain a level-0 texel the
// square overlaps, i.e. between 1 and 4 footprints wide. Returns detail_level_bandwidth(l) for the
// finest l <= m whose detail energy exceeds the threshold somewhere in the region, else 0 (level m's
// own detail, pooled over siblings, describes the region's level m+1 parents: up to 8 footprints). Levels
// coarser than m are not examined: their frequencies are below 0.5 cycles per footprint. At most
// 4 (m + 1) table reads. Negative or NaN thresholds count as 0.
float local_texture_bandwidth(const TextureBandwidth& bw, glm::vec2 uv, float footprint_texels,
                              float relative_threshold = 1e-4f);
// Relative contrast (standard deviation over mean) of the texture around uv within the footprint.
// Exact standard deviation of the luminance over the region defined as above, with m at least 1
// (a region of at least 2x2 texels), divided by max(mean, 0) + 1e-4. 0 for 1x1 textures.
float local_texture_contrast(const TextureBandwidth& bw, glm::vec2 uv, float footprint_texels);

// Relative variance of the luminance over a square window of side `window_texels` level-0
// texels centred on uv (repeat wrap): (E[l^2] - E[l]^2) / (E[l]^2 + 1e-8) over the window,
// what a defocused lens sees of the texture. Read from the level whose texels are 1/4 to 1/2 of
// the window (at least level 1), each texel weighted by its overlap with the window and bringing
// its own block's variance, so that a window inside a flat patch reads 0 even next to an edge
// (the aligned blocks of local_texture_contrast see up to four windows around uv). Windows
// below two texels read as two; 0 for textures smaller than 2x2 or a window that is not positive.
float local_texture_variance(const TextureBandwidth& bw, glm::vec2 uv, float window_texels);

// The bandwidth assigned to level l's detail: 0.5 / 2^l cycles per level-0 texel.
float detail_level_bandwidth(int level);

}  // namespace fdof
