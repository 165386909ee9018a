// Occluders from the depth map (Soler et al. 2009, Sec. 3.3.2, Fig. 5). A pixel q on the near side
// of a depth discontinuity blocks some lens rays of every pixel p behind it that lies inside q's
// circle of confusion: p's double cone of rays (aperture to focal point) has, at q's depth, the
// image-space diameter coc(z_q). So each discontinuity is splatted over its circle of confusion,
// on the analysis grid.
#pragma once
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/image.h"

namespace fdof {

struct OccluderRef {
  float depth = 0.0f;   // view depth of the blocking surface, metres
  float radius = 0.0f;  // its circle-of-confusion radius, pixels
  int source_cell = -1; // grid cell that holds the discontinuity
  float x = 0.0f, y = 0.0f;  // where the discontinuity lies: the mean of its cell's edge pixel centres, pixels
  // Unit normal of the edge in the image, pointing from the blocker to what lies behind it (the
  // mean direction to the far neighbours of the cell's edge pixels); 0 if they cancel out.
  float normal_x = 0.0f, normal_y = 0.0f;
};

struct OcclusionGrid {
  int cells_x = 0, cells_y = 0, grid = 1;
  // Per cell: how many discontinuity cells reach it, and the two that matter most for its
  // spectrum: the most blurred (largest circle) and the sharpest (smallest circle); and the
  // nearest relative to its circle (the smallest distance from the cell's centre over the
  // radius), which places the edge for the pixels of the cell.
  std::vector<uint16_t> count;
  std::vector<OccluderRef> widest, sharpest, nearest;
  size_t discontinuity_cells = 0;
};

// Relative depth jump that makes a discontinuity: z_far > z_near * (1 + kDepthJump).
constexpr float kDepthJump = 0.05f;

// Cells of `grid` x `grid` pixels; cell (i, j) covers pixels [i*grid, (i+1)*grid) x [j*grid, ...).
OcclusionGrid find_occluders(const Image& depth, const Camera& camera, int grid, int threads = 0);

}  // namespace fdof
