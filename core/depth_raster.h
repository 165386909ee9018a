// The depth map of a pinhole camera by rasterization: for each pixel centre, the view depth of
// the nearest triangle its ray through the lens centre meets, the same ray the ray tracer
// would trace (analysis.cpp's depth pass). A ray tracer pays for a BVH descent per pixel; a
// coherent full-resolution image of one viewpoint is cheaper to fill triangle by triangle.
#pragma once

#include <tbb/task_arena.h>

#include <cstddef>

#include "core/camera.h"
#include "core/scene.h"

namespace fdof {

struct DepthRasterStats {
  size_t triangles_drawn = 0;  // triangles that met the image in front of the camera
  size_t scratch_bytes = 0;    // memory held while drawing (the triangles in camera space, their
                               // boxes, the bands' lists), freed on return
};

// Fills depth[y * width + x] (width x height values) with the view depth, in metres along the
// camera's -z axis, of the nearest triangle whose interior the ray through pixel centre
// (x + 0.5, y + 0.5) meets at a positive distance; pixels that meet none keep the value they had
// (the caller's miss value). Film coordinates as the depth pass's: x_film = (2 (x + 0.5) / width
// - 1) tan_half_x, y_film = (1 - 2 (y + 0.5) / height) tan_half_y.
// Watertight: a ray through an edge two triangles share, or through a vertex a fan of them
// shares, meets one of them. Triangles with a non-finite corner or a degenerate plane are left
// out; a triangle that crosses the camera's plane is drawn where it lies in front. The camera's rotation may be any
// invertible matrix: the depth is t along rotation (x_film, y_film, -1), as the ray tracer's.
// The result does not depend on the thread count.
// The block loop that tests a row's pixels: eight at a time where the processor has AVX2, else
// four (SSE); the two draw the same bits (the tests compare them).
enum class RasterBlocks { widest, sse };

DepthRasterStats rasterize_depth(const Scene& scene, const Camera& camera, int width, int height, float* depth,
                                 tbb::task_arena& arena, RasterBlocks blocks = RasterBlocks::widest);

}  // namespace fdof
