#include "core/occlusion.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

#include "core/integrator.h"

namespace fdof {

OcclusionGrid find_occluders(const Image& depth, const Camera& camera, int grid, int threads) {
  OcclusionGrid out;
  const int w = depth.width, h = depth.height;
  out.grid = grid;
  out.cells_x = (w + grid - 1) / grid;
  out.cells_y = (h + grid - 1) / grid;
  const size_t cells = size_t(out.cells_x) * size_t(out.cells_y);
  out.count.assign(cells, 0);
  out.widest.assign(cells, OccluderRef{});
  out.sharpest.assign(cells, OccluderRef{});
  out.nearest.assign(cells, OccluderRef{});

  // Per cell: the discontinuity with the widest and the sharpest circle, and the farthest depth
  // in the cell (a target is behind an occluder if any of its pixels is).
  std::vector<OccluderRef> src_wide(cells), src_sharp(cells);
  std::vector<float> cell_far(cells, 0.0f);
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(0, out.cells_y, [&](int cy) {
      for (int cx = 0; cx < out.cells_x; ++cx) {
        const size_t c = size_t(cy) * out.cells_x + cx;
        OccluderRef wide, sharp;
        sharp.radius = 3e38f;
        float far = 0.0f, sum_x = 0.0f, sum_y = 0.0f, dir_x = 0.0f, dir_y = 0.0f;
        int edges = 0;
        for (int y = cy * grid; y < std::min(h, (cy + 1) * grid); ++y) {
          const float* row = &depth.pixels[size_t(y) * size_t(w)];
          const float* up = y > 0 ? row - w : nullptr;
          const float* down = y + 1 < h ? row + w : nullptr;
          for (int x = cx * grid; x < std::min(w, (cx + 1) * grid); ++x) {
            const float z = row[x];
            far = std::max(far, z);
            if (z >= kMissDepth) continue;
            const float threshold = z * (1.0f + kDepthJump);
            const bool left = x > 0 && row[x - 1] > threshold, right = x + 1 < w && row[x + 1] > threshold;
            const bool above = up && up[x] > threshold, below = down && down[x] > threshold;
            if (!(left || right || above || below)) continue;
            dir_x += float(right) - float(left);
            dir_y += float(below) - float(above);
            sum_x += float(x) + 0.5f;
            sum_y += float(y) + 0.5f;
            ++edges;
            const float r = 0.5f * coc_diameter_pixels(camera, z);
            if (r > wide.radius || wide.source_cell < 0) wide = {z, r, int(c)};
            if (r < sharp.radius) sharp = {z, r, int(c)};
          }
        }
        cell_far[c] = far;
        if (edges > 0) {
          wide.x = sharp.x = sum_x / float(edges);
          wide.y = sharp.y = sum_y / float(edges);
          const float len = std::sqrt(dir_x * dir_x + dir_y * dir_y);
          if (len > 0.0f) {
            wide.normal_x = sharp.normal_x = dir_x / len;
            wide.normal_y = sharp.normal_y = dir_y / len;
          }
        }
        src_wide[c] = wide;
        src_sharp[c] = sharp.source_cell >= 0 ? sharp : OccluderRef{};
      }
    });
  });
  std::vector<int> sources;
  for (size_t c = 0; c < cells; ++c)
    if (src_wide[c].source_cell >= 0) sources.push_back(int(c));
  out.discontinuity_cells = sources.size();
  if (sources.empty()) return out;

  // Scatter each source over its circle, in parallel over bands of target rows (each band
  // writes only its own rows, so no two threads touch the same cell).
  const float slack = 0.7071f * float(grid);  // half the cell diagonal: the edge may be anywhere in its cell
  const float max_reach = float(grid) * float(out.cells_x + out.cells_y);  // pixels
  // Each source's circle, set up once rather than once per band.
  struct Circle {
    int sx, sy, r_cells;
    float reach, inv_r2;
  };
  std::vector<Circle> circles(sources.size());
  int max_r_cells = 0;
  for (size_t i = 0; i < sources.size(); ++i) {
    const int s = sources[i];
    const float radius = src_wide[size_t(s)].radius;
    // Past the grid's extent a circle covers all of it; the clamp also keeps a huge circle
    // of confusion (a focus near 0) from overflowing the cell arithmetic below.
    const float reach = std::min(radius + slack, max_reach);  // pixels
    circles[i] = {s % out.cells_x, s / out.cells_x, int(std::ceil(reach / float(grid))), reach,
                  1.0f / std::max(radius * radius, 0.25f)};
    max_r_cells = std::max(max_r_cells, circles[i].r_cells);
  }
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, out.cells_y, 4), [&](const tbb::blocked_range<int>& band) {
      // The sources are in row order: only those within the largest reach of the band can touch it.
      const auto first = std::lower_bound(circles.begin(), circles.end(), band.begin() - max_r_cells,
                                          [](const Circle& c, int row) { return c.sy < row; });
      for (auto it = first; it != circles.end() && it->sy <= band.end() - 1 + max_r_cells; ++it) {
        const Circle& circle = *it;
        const int s = sources[size_t(it - circles.begin())];
        const int sx = circle.sx, sy = circle.sy, r_cells = circle.r_cells;
        const OccluderRef& wide = src_wide[size_t(s)];
        const OccluderRef& sharp = src_sharp[size_t(s)];
        const float reach = circle.reach, inv_r2 = circle.inv_r2;
        const int y0 = std::max(band.begin(), sy - r_cells), y1 = std::min(band.end() - 1, sy + r_cells);
        for (int ty = y0; ty <= y1; ++ty) {
          const float dy = float(ty - sy) * float(grid);
          const float span2 = reach * reach - dy * dy;
          if (span2 < 0.0f) continue;
          const int half = int(std::floor(std::sqrt(span2) / float(grid)));
          for (int tx = std::max(0, sx - half); tx <= std::min(out.cells_x - 1, sx + half); ++tx) {
            const size_t t = size_t(ty) * out.cells_x + tx;
            // The target must not lie in front of the occluder.
            if (cell_far[t] < wide.depth * (1.0f - kDepthJump)) continue;
            if (out.count[t] < 0xffff) ++out.count[t];
            if (out.widest[t].source_cell < 0 || wide.radius > out.widest[t].radius) out.widest[t] = wide;
            const float d2 = float(tx - sx) * float(tx - sx) * float(grid * grid) + dy * dy;
            // Nearest relative to the circle, from the target cell's centre to the edge's place.
            {
              const float ex = (float(tx) + 0.5f) * float(grid) - wide.x, ey = (float(ty) + 0.5f) * float(grid) - wide.y;
              const float rel = (ex * ex + ey * ey) * inv_r2;
              OccluderRef& n = out.nearest[t];
              if (n.source_cell < 0) {
                n = wide;
                n.depth = rel;  // the key while scattering; restored below
              } else if (rel < n.depth) {
                n = wide;
                n.depth = rel;
              }
            }
            if (d2 <= (sharp.radius + slack) * (sharp.radius + slack) &&
                (out.sharpest[t].source_cell < 0 || sharp.radius < out.sharpest[t].radius))
              out.sharpest[t] = sharp;
          }
        }
      }
    });
  });
  // The scatter kept the nearest's key in its depth: restore the source's depth.
  for (size_t t = 0; t < cells; ++t)
    if (out.nearest[t].source_cell >= 0) out.nearest[t].depth = src_wide[size_t(out.nearest[t].source_cell)].depth;
  return out;
}

}  // namespace fdof
