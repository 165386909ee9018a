#include "core/jump_refinement.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/sampling.h"

namespace fdof {
namespace {

// Samples on a regular lattice of `spacing` pixels over a w x h image, luminance from `value`.
template <class F>
std::vector<RefinementSample> lattice(int w, int h, float spacing, float squared_error, uint32_t lens, F value) {
  std::vector<RefinementSample> out;
  for (float y = 0.5f * spacing; y < float(h); y += spacing)
    for (float x = 0.5f * spacing; x < float(w); x += spacing) {
      RefinementSample s;
      s.film = glm::vec2(x, y);
      s.mean = value(x, y);
      s.squared_error = squared_error;
      s.lens_samples = lens;
      out.push_back(s);
    }
  return out;
}

TEST(JumpRefinement, AStepBetweenSparseSamplesIsFlaggedAlongTheStepOnly) {
  // 96 x 64 pixels at 0.04 samples per pixel (a sample every 5 pixels), dark left of x = 48
  // and 20 times brighter right of it, each sample's mean known to 1%.
  const int w = 96, h = 64;
  const Image density(w, h, 1, 0.04f);
  const auto samples = lattice(w, h, 5.0f, 1e-4f, 16, [](float x, float) { return x < 48.0f ? 0.1f : 2.0f; });
  Image floor;
  const int flagged = raise_refinement_floor(samples, density, 256, 4.0f, JumpRefinementParams(), floor);
  ASSERT_EQ(floor.width, 12);
  ASSERT_EQ(floor.height, 8);
  EXPECT_EQ(flagged, 2 * 8);  // the cells on either side of the step, every row
  for (int cy = 0; cy < floor.height; ++cy)
    for (int cx = 0; cx < floor.width; ++cx) {
      const bool beside = cx == 5 || cx == 6;  // cells [40, 48) and [48, 56)
      EXPECT_FLOAT_EQ(floor.at(cx, cy, 0), beside ? 4.0f * 0.04f : 0.0f) << cx << ", " << cy;
    }
}

TEST(JumpRefinement, AJumpThatTheSamplesNoiseExplainsIsNotFlagged) {
  // The same values scattered at random (a noisy region, not an edge), first with errors that
  // explain them, then with errors that do not.
  const int w = 64, h = 64;
  const Image density(w, h, 1, 0.1f);
  Rng rng(7, 0);
  std::vector<float> values;
  for (int i = 0; i < 400; ++i) values.push_back(rng.next_float() < 0.5f ? 0.0f : 1.0f);
  size_t next = 0;
  const auto value = [&](float, float) { return values[next++ % values.size()]; };
  Image noisy_floor, sure_floor;
  // Standard error 0.5 each: the jump of 1 is within sqrt(0.5) x 3.
  const auto noisy = lattice(w, h, 3.2f, 0.25f, 2, value);
  EXPECT_EQ(raise_refinement_floor(noisy, density, 256, 4.0f, JumpRefinementParams(), noisy_floor), 0);
  for (float f : noisy_floor.pixels) EXPECT_EQ(f, 0.0f);
  next = 0;
  const auto sure = lattice(w, h, 3.2f, 1e-4f, 2, value);
  EXPECT_EQ(raise_refinement_floor(sure, density, 256, 4.0f, JumpRefinementParams(), sure_floor), 64);
  // A dim region with one black sample: 0.4 above 0 is a jump of 0.4 over 0.1 of the normalisation
  // and 0.1 of the region's mean (0.39), below the ratio of 3 to them however sure it is.
  Image dim_floor;
  auto dim = lattice(w, h, 3.2f, 1e-6f, 16, [](float, float) { return 0.4f; });
  dim[210].mean = 0.0f;
  EXPECT_EQ(raise_refinement_floor(dim, density, 256, 4.0f, JumpRefinementParams(), dim_floor), 0);
  dim[210].mean = 0.0f;
  for (RefinementSample& s : dim)
    if (s.mean > 0.0f) s.mean = 0.5f;
  EXPECT_EQ(raise_refinement_floor(dim, density, 256, 4.0f, JumpRefinementParams(), dim_floor), 9);
  // A jump below jump_ratio times the darker side is not flagged however sure it is.
  Image mild_floor;
  const auto mild = lattice(w, h, 3.2f, 1e-6f, 16, [](float x, float) { return x < 32.0f ? 1.0f : 3.0f; });
  EXPECT_EQ(raise_refinement_floor(mild, density, 256, 4.0f, JumpRefinementParams(), mild_floor), 0);
}

TEST(JumpRefinement, SamplesAtTheLensLimitFlagAJumpAroundThemHoweverNoisy) {
  // A bright spot of four noisy samples (a defocused highlight seen through a sliver of the
  // lens: mean 5, standard error 2) among quiet ones of 0.5.
  const int w = 64, h = 64;
  const Image density(w, h, 1, 0.02f);
  auto samples = lattice(w, h, 7.0f, 1e-4f, 8, [](float, float) { return 0.5f; });
  for (RefinementSample& s : samples)
    if (s.film.x > 24.0f && s.film.x < 32.0f && s.film.y > 24.0f && s.film.y < 32.0f) {
      s.lens_samples = 64;
      s.mean = 5.0f;
      s.squared_error = 4.0f;
    }
  Image floor;
  EXPECT_EQ(raise_refinement_floor(samples, density, 64, 4.0f, JumpRefinementParams(), floor), 9);
  for (int cy = 0; cy < 8; ++cy)
    for (int cx = 0; cx < 8; ++cx) {
      const bool around = std::abs(cx - 3) <= 1 && std::abs(cy - 3) <= 1;
      EXPECT_FLOAT_EQ(floor.at(cx, cy, 0), around ? 0.08f : 0.0f) << cx << ", " << cy;
    }
  // With N_l = 256 the same samples are not at the limit, and their noise explains the jump.
  Image unlimited;
  EXPECT_EQ(raise_refinement_floor(samples, density, 256, 4.0f, JumpRefinementParams(), unlimited), 0);
  // At the limit but with no jump: nothing to place.
  for (RefinementSample& s : samples) s.mean = 0.5f;
  Image flat;
  EXPECT_EQ(raise_refinement_floor(samples, density, 64, 4.0f, JumpRefinementParams(), flat), 0);
}

TEST(JumpRefinement, TheFloorGrowsPassAfterPassUpToItsCapAndNeverFalls) {
  const int w = 32, h = 32;
  const auto step = lattice(w, h, 4.0f, 1e-4f, 16, [](float x, float) { return x < 16.0f ? 0.0f : 5.0f; });
  const auto flat = lattice(w, h, 4.0f, 1e-4f, 16, [](float, float) { return 1.0f; });
  Image floor, density(w, h, 1, 0.01f);
  const float expected[] = {0.04f, 0.16f, 0.5f, 0.5f};  // floor_cap 0.5
  for (float e : expected) {
    raise_refinement_floor(step, density, 256, 4.0f, JumpRefinementParams(), floor);
    EXPECT_FLOAT_EQ(floor.at(1, 0, 0), e);
    EXPECT_FLOAT_EQ(floor.at(0, 0, 0), 0.0f);  // [0, 8): no sample across the step within a cell
    apply_refinement_floor(floor, 8, density);
  }
  // What was raised stays raised when the samples agree.
  EXPECT_EQ(raise_refinement_floor(flat, density, 256, 4.0f, JumpRefinementParams(), floor), 0);
  EXPECT_FLOAT_EQ(floor.at(1, 0, 0), 0.5f);
  // Beside samples at N_l the cap is lens_limit_floor_cap, 1.
  Image limited, sparse_density(w, h, 1, 0.01f);
  auto at_limit = step;
  for (RefinementSample& s : at_limit) s.lens_samples = 256;
  for (float e : {0.04f, 0.16f, 0.64f, 1.0f, 1.0f}) {
    raise_refinement_floor(at_limit, sparse_density, 256, 4.0f, JumpRefinementParams(), limited);
    EXPECT_FLOAT_EQ(limited.at(1, 0, 0), e);
    apply_refinement_floor(limited, 8, sparse_density);
  }
  // N_s below the cap bounds the floor.
  Image bounded;
  Image sparse(w, h, 1, 0.3f);
  raise_refinement_floor(step, sparse, 256, 0.25f, JumpRefinementParams(), bounded);
  EXPECT_FLOAT_EQ(bounded.at(1, 0, 0), 0.25f);
  // Disabled: nothing flagged, the floor all zero.
  JumpRefinementParams off;
  off.enabled = false;
  Image none;
  EXPECT_EQ(raise_refinement_floor(step, density, 256, 4.0f, off, none), 0);
  for (float f : none.pixels) EXPECT_EQ(f, 0.0f);
}

TEST(JumpRefinement, TheFloorRaisesEachPixelOfItsCellAndKeepsDenserPixels) {
  Image floor(3, 2, 1, 0.0f);
  floor.at(1, 0, 0) = 0.5f;
  floor.at(2, 1, 0) = 2.0f;  // a partial cell at the image's corner
  Image density(20, 12, 1, 0.1f);
  density.at(9, 3, 0) = 3.0f;
  apply_refinement_floor(floor, 8, density);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 20; ++x) {
      float want = 0.1f;
      if (x >= 8 && x < 16 && y < 8) want = 0.5f;
      if (x >= 16 && y >= 8) want = 2.0f;
      if (x == 9 && y == 3) want = 3.0f;
      EXPECT_FLOAT_EQ(density.at(x, y, 0), want) << x << ", " << y;
    }
}

// The lens counts read a pixel's floor (where the noise term relaxes) as the density takes it.
TEST(JumpRefinement, APixelsFloorIsItsCellsAsTheDensityTakesIt) {
  Image floor(3, 2, 1, 0.0f);
  floor.at(1, 0, 0) = 0.5f;
  floor.at(0, 1, 0) = 0.25f;
  floor.at(2, 1, 0) = 2.0f;  // a partial cell at the image's corner
  Image density(20, 12, 1, 0.0f);
  apply_refinement_floor(floor, 8, density);
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 20; ++x) {
      const float want = x >= 8 && x < 16 && y < 8 ? 0.5f : x < 8 && y >= 8 ? 0.25f : x >= 16 && y >= 8 ? 2.0f : 0.0f;
      EXPECT_FLOAT_EQ(refinement_floor_at(floor, 8, x, y), want) << x << ", " << y;
      EXPECT_FLOAT_EQ(density.at(x, y, 0), want) << x << ", " << y;
    }
  // Past the cells (a film position clamped to the image's last pixel) the border cell's; no
  // floor made yet, none.
  EXPECT_FLOAT_EQ(refinement_floor_at(floor, 8, 40, 30), 2.0f);
  EXPECT_FLOAT_EQ(refinement_floor_at(floor, 8, -3, 9), 0.25f);
  EXPECT_FLOAT_EQ(refinement_floor_at(Image(), 8, 3, 3), 0.0f);
}

TEST(JumpRefinement, NonFiniteSamplesAreIgnoredAndTheFloorStaysFinite) {
  const int w = 32, h = 16;
  auto samples = lattice(w, h, 4.0f, 1e-4f, 16, [](float x, float) { return x < 16.0f ? 0.0f : 5.0f; });
  samples[3].mean = NAN;
  samples[5].mean = INFINITY;
  samples[7].film = glm::vec2(NAN, 1e30f);
  samples[9].squared_error = INFINITY;
  samples[11].lens_samples = 0;
  Image floor;
  raise_refinement_floor(samples, Image(w, h, 1, INFINITY), 256, 4.0f, JumpRefinementParams(), floor);
  for (float f : floor.pixels) EXPECT_TRUE(std::isfinite(f) && f >= 0.0f && f <= 0.5f);
  Image empty_floor;
  EXPECT_EQ(raise_refinement_floor({}, Image(), 256, 4.0f, JumpRefinementParams(), empty_floor), 0);
}

TEST(JumpRefinement, ASamplesErrorIsItsOwnVarianceOverNButNotBelowAQuarterOfThePooled) {
  // Four lens samples 1, 3, 1, 3: mean 2, variance 4/3, so 1/3 for the mean.
  EXPECT_NEAR(refinement_squared_error(4, 8.0f, 20.0f, 0.1f), 1.0f / 3.0f, 1e-6f);
  // Four equal ones: the pooled share, 0.25 x 2 / 4.
  EXPECT_NEAR(refinement_squared_error(4, 4.0f, 4.0f, 2.0f), 0.125f, 1e-6f);
  // One: the pooled variance alone.
  EXPECT_NEAR(refinement_squared_error(1, 3.0f, 9.0f, 0.7f), 0.7f, 1e-6f);
  EXPECT_TRUE(std::isinf(refinement_squared_error(0, 0.0f, 0.0f, 1.0f)));
}

}  // namespace
}  // namespace fdof
