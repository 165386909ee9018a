#include "core/sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

namespace fdof {
namespace {

constexpr double kPi = std::numbers::pi;

using Point4 = std::array<float, 4>;

std::vector<Point4> sobol_points(uint32_t first, uint32_t count, uint64_t seed) {
  std::vector<Point4> pts(count);
  for (uint32_t i = 0; i < count; ++i) {
    for (int d = 0; d < 4; ++d) pts[i][d] = sobol_owen(first + i, d, seed);
  }
  return pts;
}

// True when every cell of the grid with 2^ks[d] divisions along dimension d holds exactly
// count / cells points.
bool stratified(const std::vector<Point4>& pts, std::array<int, 4> ks) {
  const int total_bits = ks[0] + ks[1] + ks[2] + ks[3];
  const size_t cells = size_t{1} << total_bits;
  if (pts.size() % cells != 0) return false;
  std::vector<uint32_t> count(cells, 0);
  for (const Point4& p : pts) {
    size_t cell = 0;
    for (int d = 0; d < 4; ++d) {
      const uint32_t c = static_cast<uint32_t>(std::floor(double(p[d]) * double(1u << ks[d])));
      cell = (cell << ks[d]) | c;
    }
    ++count[cell];
  }
  const uint32_t expected = static_cast<uint32_t>(pts.size() / cells);
  return std::all_of(count.begin(), count.end(), [&](uint32_t n) { return n == expected; });
}

// Upper critical value of chi-square (Wilson-Hilferty), z = 3.29 is p = 5e-4.
double chi2_critical(int dof, double z = 3.29) {
  const double k = dof;
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + z * std::sqrt(a), 3.0);
}

TEST(Hash, KnownValues) {
  // splitmix64 seeded with 0: its first output is mix_bits(golden ratio increment).
  EXPECT_EQ(mix_bits(0x9e3779b97f4a7c15ULL), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(mix_bits(0), 0u);
  EXPECT_NE(hash_keys(0), 0u);
  EXPECT_NE(hash_keys(1, 2), hash_keys(2, 1));
  EXPECT_NE(hash_keys(1, 0, 0, 0), hash_keys(0, 1, 0, 0));
  EXPECT_EQ(hash_keys(5, 6, 7, 8), hash_keys(5, 6, 7, 8));
}

TEST(Rng, MatchesPcg32Reference) {
  // pcg32-demo (O'Neill): pcg32_srandom_r(&rng, 42u, 54u), first six outputs.
  Rng rng(42u, 54u);
  const uint32_t expected[] = {0xa15c02b7u, 0x7b47f409u, 0xba1d3330u,
                               0x83d2f293u, 0xbfa4784bu, 0xcbed606eu};
  for (uint32_t e : expected) EXPECT_EQ(rng.next_u32(), e);
}

TEST(Rng, UniformFloatsBelowOne) {
  Rng rng(7, 3);
  double sum = 0.0, sum2 = 0.0;
  const int n = 1 << 20;
  for (int i = 0; i < n; ++i) {
    const float x = rng.next_float();
    ASSERT_GE(x, 0.0f);
    ASSERT_LT(x, 1.0f);
    sum += x;
    sum2 += double(x) * x;
  }
  EXPECT_NEAR(sum / n, 0.5, 2e-3);
  EXPECT_NEAR(sum2 / n, 1.0 / 3.0, 2e-3);
}

TEST(Sobol, PairsAreZeroTwoNets) {
  for (uint64_t seed : {0ull, 1ull, 0x1234567890ull}) {
    for (int m = 2; m <= 10; ++m) {
      const auto pts = sobol_points(0, 1u << m, seed);
      for (int k = 0; k <= m; ++k) {
        EXPECT_TRUE(stratified(pts, {k, m - k, 0, 0})) << "pixel pair m=" << m << " k=" << k;
        EXPECT_TRUE(stratified(pts, {0, 0, k, m - k})) << "lens pair m=" << m << " k=" << k;
      }
    }
  }
}

TEST(Sobol, PairsAreZeroTwoSequences) {
  // Every aligned block of 2^m points, not only the first, is a (0, m, 2)-net.
  for (uint32_t block : {1u, 3u, 1000u}) {
    const int m = 8;
    const auto pts = sobol_points(block << m, 1u << m, 99);
    for (int k = 0; k <= m; ++k) {
      EXPECT_TRUE(stratified(pts, {k, m - k, 0, 0})) << "block " << block << " k=" << k;
      EXPECT_TRUE(stratified(pts, {0, 0, k, m - k})) << "block " << block << " k=" << k;
    }
  }
}

TEST(Sobol, FourDimensionalJointStratification) {
  const uint64_t seed = 2024;
  // 16 points, 2x2 pixel x 2x2 lens cells.
  EXPECT_TRUE(stratified(sobol_points(0, 16, seed), {1, 1, 1, 1}));
  // Square pixel cells x square lens cells, one point each, up to 2^14 points.
  for (int m = 2; m <= 14; m += 2) {
    const auto pts = sobol_points(0, 1u << m, seed);
    for (int a = 0; 2 * a <= m; ++a) {
      const int b = (m - 2 * a) / 2;
      EXPECT_TRUE(stratified(pts, {a, a, b, b})) << "m=" << m << " pixel 2^" << a << " lens 2^" << b;
    }
  }
  // 4D t-value of the first 2^m points: every elementary interval of volume 2^(t-m) holds
  // 2^t points, t <= 2 up to 512 points and t <= 3 up to 4096.
  for (int m = 1; m <= 12; ++m) {
    const int t = m <= 9 ? 2 : 3;
    const int n = m - t;
    if (n <= 0) continue;
    const auto pts = sobol_points(0, 1u << m, seed);
    for (int a = 0; a <= n; ++a)
      for (int b = 0; a + b <= n; ++b)
        for (int c = 0; a + b + c <= n; ++c)
          EXPECT_TRUE(stratified(pts, {a, b, c, n - a - b - c}))
              << "m=" << m << " shape " << a << b << c << (n - a - b - c);
  }
}

TEST(Sobol, SeedsDecorrelateAndRepeat) {
  const auto a = sobol_points(0, 64, 1);
  const auto b = sobol_points(0, 64, 2);
  const auto a2 = sobol_points(0, 64, 1);
  int same = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    for (int d = 0; d < 4; ++d) {
      EXPECT_EQ(a[i][d], a2[i][d]);
      same += a[i][d] == b[i][d];
    }
  }
  EXPECT_LT(same, 4);
  // Different dimensions of one seed are scrambled differently too.
  int same_dims = 0;
  for (const auto& p : a) same_dims += p[0] == p[2];
  EXPECT_LT(same_dims, 4);
}

TEST(Sobol, MeanAndRange) {
  for (uint64_t seed : {3ull, 77ull}) {
    const auto pts = sobol_points(0, 4096, seed);
    for (int d = 0; d < 4; ++d) {
      double sum = 0.0;
      for (const auto& p : pts) {
        ASSERT_GE(p[d], 0.0f);
        ASSERT_LT(p[d], 1.0f);
        sum += p[d];
      }
      EXPECT_NEAR(sum / pts.size(), 0.5, 1e-3) << "dim " << d;
    }
  }
  Rng rng(5);
  for (int i = 0; i < 100000; ++i) {
    const uint32_t index = rng.next_u32();
    const uint64_t seed = (uint64_t(rng.next_u32()) << 32) | rng.next_u32();
    for (int d = 0; d < 4; ++d) {
      const float x = sobol_owen(index, d, seed);
      ASSERT_GE(x, 0.0f);
      ASSERT_LT(x, 1.0f);
    }
  }
  EXPECT_LT(sobol_owen(0xffffffffu, 1, 0), 1.0f);
}

TEST(Warp, ConcentricDiskUniform) {
  Rng rng(11);
  const int rings = 8, sectors = 16, n = 200000;
  std::vector<int> bins(rings * sectors, 0);
  for (int i = 0; i < n; ++i) {
    const glm::vec2 p = square_to_concentric_disk({rng.next_float(), rng.next_float()});
    const float r2 = glm::dot(p, p);
    ASSERT_LE(r2, 1.0f + 1e-5f);
    // Equal-area cells: rings equal in r^2, sectors equal in angle.
    const int ring = std::min(rings - 1, int(r2 * rings));
    double phi = std::atan2(double(p.y), double(p.x));
    if (phi < 0) phi += 2 * kPi;
    const int sector = std::min(sectors - 1, int(phi / (2 * kPi) * sectors));
    ++bins[ring * sectors + sector];
  }
  const double expected = double(n) / bins.size();
  double chi2 = 0.0;
  for (int c : bins) chi2 += (c - expected) * (c - expected) / expected;
  std::printf("[ measured ] concentric disk chi2 = %.1f, dof %zu, critical %.1f\n", chi2,
              bins.size() - 1, chi2_critical(int(bins.size()) - 1));
  EXPECT_LT(chi2, chi2_critical(int(bins.size()) - 1));
  EXPECT_EQ(square_to_concentric_disk({0.5f, 0.5f}), glm::vec2(0.0f));
}

// Area of the axis-aligned box clipped by a convex polygon (Sutherland-Hodgman).
double clipped_area(std::vector<glm::dvec2> poly, const std::vector<glm::dvec2>& clip) {
  for (size_t e = 0; e < clip.size() && !poly.empty(); ++e) {
    const glm::dvec2 a = clip[e], b = clip[(e + 1) % clip.size()];
    auto inside = [&](glm::dvec2 p) { return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x) >= 0; };
    std::vector<glm::dvec2> out;
    for (size_t i = 0; i < poly.size(); ++i) {
      const glm::dvec2 p = poly[i], q = poly[(i + 1) % poly.size()];
      const bool pin = inside(p), qin = inside(q);
      if (pin) out.push_back(p);
      if (pin != qin) {
        const double dp = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
        const double dq = (b.x - a.x) * (q.y - a.y) - (b.y - a.y) * (q.x - a.x);
        out.push_back(p + (q - p) * (dp / (dp - dq)));
      }
    }
    poly = out;
  }
  double area = 0.0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const glm::dvec2 p = poly[i], q = poly[(i + 1) % poly.size()];
    area += p.x * q.y - q.x * p.y;
  }
  return 0.5 * std::abs(area);
}

TEST(Warp, PolygonApertureUniformAndShaped) {
  EXPECT_NEAR(aperture_shape_area(6), 3.0 * std::sin(2.0 * kPi / 6.0), 1e-6);
  EXPECT_NEAR(aperture_shape_area(0), kPi, 1e-6);
  EXPECT_NEAR(aperture_shape_area(3), 1.5 * std::sin(2.0 * kPi / 3.0), 1e-6);
  for (int blades : {3, 5, 6, 9}) {
    const float rotation = 0.3f;
    std::vector<glm::dvec2> verts;
    for (int k = 0; k < blades; ++k) {
      const double a = rotation + 2 * kPi * k / blades;
      verts.push_back({std::cos(a), std::sin(a)});
    }
    // The formula agrees with the polygon's own (shoelace) area.
    EXPECT_NEAR(aperture_shape_area(blades),
                clipped_area(verts, {{-2, -2}, {2, -2}, {2, 2}, {-2, 2}}), 1e-5);

    const int grid = 12, n = 200000;
    std::vector<int> bins(grid * grid, 0);
    Rng rng(13, blades);
    double max_vertex_proj = -1.0, max_edge_proj = -1.0;
    const double apothem = std::cos(kPi / blades);
    for (int i = 0; i < n; ++i) {
      const glm::vec2 p = square_to_aperture({rng.next_float(), rng.next_float()}, blades, rotation);
      for (int k = 0; k < blades; ++k) {
        const double edge_angle = rotation + 2 * kPi * (k + 0.5) / blades;
        const double proj = p.x * std::cos(edge_angle) + p.y * std::sin(edge_angle);
        ASSERT_LE(proj, apothem + 1e-5) << "outside the polygon";
        max_edge_proj = std::max(max_edge_proj, proj);
        max_vertex_proj = std::max(max_vertex_proj, double(p.x) * verts[k].x + double(p.y) * verts[k].y);
      }
      const int cx = std::clamp(int((p.x + 1.0f) * 0.5f * grid), 0, grid - 1);
      const int cy = std::clamp(int((p.y + 1.0f) * 0.5f * grid), 0, grid - 1);
      ++bins[cy * grid + cx];
    }
    EXPECT_GT(max_vertex_proj, 0.97) << "points reach the vertices";
    EXPECT_LE(max_vertex_proj, 1.0 + 1e-5);
    EXPECT_GT(max_edge_proj, apothem - 0.01) << "points reach the edges";
    // Chi-square against the exact area of each grid cell inside the polygon.
    double chi2 = 0.0;
    int dof = -1;
    double pooled_expected = 0.0, pooled_observed = 0.0;
    for (int cy = 0; cy < grid; ++cy) {
      for (int cx = 0; cx < grid; ++cx) {
        const double x0 = -1.0 + 2.0 * cx / grid, x1 = -1.0 + 2.0 * (cx + 1) / grid;
        const double y0 = -1.0 + 2.0 * cy / grid, y1 = -1.0 + 2.0 * (cy + 1) / grid;
        const double area = clipped_area({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, verts);
        const double expected = n * area / aperture_shape_area(blades);
        const int observed = bins[cy * grid + cx];
        if (expected < 20.0) {
          pooled_expected += expected;
          pooled_observed += observed;
          continue;
        }
        chi2 += (observed - expected) * (observed - expected) / expected;
        ++dof;
      }
    }
    if (pooled_expected > 0) {
      chi2 += (pooled_observed - pooled_expected) * (pooled_observed - pooled_expected) / pooled_expected;
      ++dof;
    }
    std::printf("[ measured ] %d blades: chi2 = %.1f, dof %d, critical %.1f; max vertex proj %.4f, "
                "max edge proj %.4f (apothem %.4f)\n",
                blades, chi2, dof, chi2_critical(dof), max_vertex_proj, max_edge_proj, apothem);
    EXPECT_LT(chi2, chi2_critical(dof)) << blades << " blades";
  }
  // Fewer than 3 blades is the disk.
  EXPECT_EQ(square_to_aperture({0.2f, 0.7f}, 0, 1.0f), square_to_concentric_disk({0.2f, 0.7f}));
}

TEST(Warp, DirectionsAndTriangleMoments) {
  const uint32_t n = 1u << 16;
  double hz = 0, hx = 0, hz2 = 0, sz = 0, sz2 = 0, sx2 = 0, b1m = 0, b2m = 0, b11 = 0, b12 = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const glm::vec2 u(sobol_owen(i, 0, 5), sobol_owen(i, 1, 5));
    const glm::vec3 h = square_to_cosine_hemisphere(u);
    ASSERT_NEAR(glm::length(h), 1.0f, 1e-5f);
    ASSERT_GE(h.z, 0.0f);
    hz += h.z;
    hx += h.x;
    hz2 += h.z * h.z;
    const glm::vec3 s = square_to_uniform_sphere(u);
    ASSERT_NEAR(glm::length(s), 1.0f, 1e-5f);
    sz += s.z;
    sz2 += s.z * s.z;
    sx2 += s.x * s.x;
    const glm::vec2 b = square_to_triangle(u);
    ASSERT_GE(b.x, 0.0f);
    ASSERT_GE(b.y, 0.0f);
    ASSERT_LE(b.x + b.y, 1.0f);
    b1m += b.x;
    b2m += b.y;
    b11 += b.x * b.x;
    b12 += b.x * b.y;
  }
  // Cosine-weighted: E[cos] = 2/3, E[cos^2] = 1/2. Uniform sphere: E[z] = 0, E[z^2] = 1/3.
  // Uniform triangle: E[b] = 1/3, E[b1^2] = 1/6, E[b1 b2] = 1/12.
  EXPECT_NEAR(hz / n, 2.0 / 3.0, 1e-3);
  EXPECT_NEAR(hx / n, 0.0, 1e-3);
  EXPECT_NEAR(hz2 / n, 0.5, 1e-3);
  EXPECT_NEAR(sz / n, 0.0, 1e-3);
  EXPECT_NEAR(sz2 / n, 1.0 / 3.0, 1e-3);
  EXPECT_NEAR(sx2 / n, 1.0 / 3.0, 1e-3);
  EXPECT_NEAR(b1m / n, 1.0 / 3.0, 1e-3);
  EXPECT_NEAR(b2m / n, 1.0 / 3.0, 1e-3);
  EXPECT_NEAR(b11 / n, 1.0 / 6.0, 1e-3);
  EXPECT_NEAR(b12 / n, 1.0 / 12.0, 1e-3);
}

TEST(Warp, TriangleUniformChiSquare) {
  // A k x k subdivision of the (b1, b2) triangle: k(k+1)/2 lower and k(k-1)/2 upper cells,
  // all of area 1/(2 k^2).
  const int k = 8, n = 200000;
  std::vector<int> bins(2 * k * k, 0);
  Rng rng(17);
  for (int i = 0; i < n; ++i) {
    const glm::vec2 b = square_to_triangle({rng.next_float(), rng.next_float()});
    const double x = double(b.x) * k, y = double(b.y) * k;
    const int ix = std::min(k - 1, int(x)), iy = std::min(k - 1, int(y));
    const int upper = (x - ix) + (y - iy) > 1.0 ? 1 : 0;
    ++bins[(ix * k + iy) * 2 + upper];
  }
  const double expected = double(n) / (k * k);
  double chi2 = 0.0;
  int outside = 0;
  for (int ix = 0; ix < k; ++ix) {
    for (int iy = 0; iy < k; ++iy) {
      for (int upper = 0; upper < 2; ++upper) {
        const int c = bins[(ix * k + iy) * 2 + upper];
        if (ix + iy + upper <= k - 1) {
          chi2 += (c - expected) * (c - expected) / expected;
        } else {
          outside += c;
        }
      }
    }
  }
  EXPECT_EQ(outside, 0);
  std::printf("[ measured ] triangle chi2 = %.1f, dof %d, critical %.1f\n", chi2, k * k - 1,
              chi2_critical(k * k - 1));
  EXPECT_LT(chi2, chi2_critical(k * k - 1));
}

// The octant's spherical triangle covers an eighth of the sphere; a small far triangle subtends
// area cos / d^2.
TEST(SphericalTriangle, SolidAngleOfTheOctantAndOfAFarTriangle) {
  EXPECT_NEAR(spherical_triangle_solid_angle({1, 0, 0}, {0, 1, 0}, {0, 0, 1}), std::numbers::pi / 2.0, 1e-6);
  // Legs of 0.01 at distance 10, facing the origin: area 5e-5, solid angle 5e-7.
  const glm::vec3 p0(0, 0, 10), p1(0.01f, 0, 10), p2(0, 0.01f, 10);
  EXPECT_NEAR(spherical_triangle_solid_angle(glm::normalize(p0), glm::normalize(p1), glm::normalize(p2)), 5e-7, 5e-9);
  EXPECT_EQ(spherical_triangle_solid_angle({1, 0, 0}, {1, 0, 0}, {0, 1, 0}), 0.0f);
}

// Directions land inside the triangle, and each of the three sub-triangles about an inner point
// receives samples in proportion to its solid angle (binomial, 5 sigma).
TEST(SphericalTriangle, SamplesAreInsideAndUniformInSolidAngle) {
  const glm::vec3 p(0.2f, 0.3f, 0.0f);
  const glm::vec3 a = glm::normalize(glm::vec3(-1.0f, -0.5f, 1.0f) - p), b = glm::normalize(glm::vec3(2.0f, 0.0f, 1.5f) - p),
                  c = glm::normalize(glm::vec3(0.3f, 1.5f, 0.8f) - p);
  const float omega = spherical_triangle_solid_angle(a, b, c);
  ASSERT_GT(omega, 0.5f);
  const glm::vec3 m = glm::normalize(a + b + c);
  const std::array<std::array<glm::vec3, 3>, 3> parts = {{{a, b, m}, {b, c, m}, {c, a, m}}};
  const float orientation = glm::dot(a, glm::cross(b, c)) > 0.0f ? 1.0f : -1.0f;
  const auto inside = [&](glm::vec3 w, glm::vec3 x, glm::vec3 y, glm::vec3 z) {
    return orientation * glm::dot(w, glm::cross(x, y)) >= -1e-5f && orientation * glm::dot(w, glm::cross(y, z)) >= -1e-5f &&
           orientation * glm::dot(w, glm::cross(z, x)) >= -1e-5f;
  };
  const int n = 200000;
  std::array<int, 3> counts{};
  Rng rng(17);
  int outside = 0;
  for (int i = 0; i < n; ++i) {
    const glm::vec3 w = square_to_spherical_triangle(a, b, c, omega, {rng.next_float(), rng.next_float()});
    EXPECT_NEAR(glm::length(w), 1.0f, 1e-5f);
    if (!inside(w, a, b, c)) ++outside;
    for (int k = 0; k < 3; ++k)
      if (inside(w, parts[k][0], parts[k][1], parts[k][2])) {
        ++counts[k];
        break;
      }
  }
  EXPECT_EQ(outside, 0);
  for (int k = 0; k < 3; ++k) {
    const double share = spherical_triangle_solid_angle(parts[k][0], parts[k][1], parts[k][2]) / omega;
    const double sigma = std::sqrt(n * share * (1.0 - share));
    EXPECT_NEAR(counts[k], n * share, 5.0 * sigma) << "sub-triangle " << k;
  }
}

// A strip light seen across: 1 m by 1 mm, 0.3 m away, a at a short-edge corner. The part of it
// between the long edge a-b and the line from b to a point a fraction f along the short edge gets
// its share of the solid angle (binomial, 5 sigma). In float, the short arc from a to c left
// cos(b_hat) about a hundred values and the samples bunched: 9.2% of them where 2% belong, 22.0%
// where 25% belong.
TEST(SphericalTriangle, AThinSliverIsSampledUniformlyAcrossItsWidth) {
  const glm::vec3 pa(0.0f, 0.0f, -0.3f), pb(1.0f, 0.0f, -0.3f), pc(0.0f, 0.001f, -0.3f);
  const glm::vec3 a = glm::normalize(pa), b = glm::normalize(pb), c = glm::normalize(pc);
  const float omega = spherical_triangle_solid_angle(a, b, c);
  ASSERT_GT(omega, 5e-4f);
  const int count = 200000;
  std::vector<glm::vec3> samples(count);
  Rng rng(29);
  for (glm::vec3& w : samples) w = square_to_spherical_triangle(a, b, c, omega, {rng.next_float(), rng.next_float()});
  for (float f : {0.02f, 0.1f, 0.25f, 0.5f, 0.9f}) {
    const glm::vec3 m = glm::normalize(pa + f * (pc - pa));
    const double share = spherical_triangle_solid_angle(a, b, m) / double(omega);
    // Which side of the plane through the origin, b and m a direction lies on (a's side or c's).
    const glm::vec3 n = glm::cross(b, m);
    const float a_side = glm::dot(a, n);
    int on_a_side = 0;
    for (const glm::vec3& w : samples) on_a_side += glm::dot(w, n) * a_side > 0.0f;
    EXPECT_NEAR(on_a_side, count * share, 5.0 * std::sqrt(count * share * (1.0 - share))) << "fraction " << f;
  }
}

TEST(Sobol, ConvergesFasterThanRandomOnTheLens) {
  // exp(x) cos(y) is harmonic (mean over the disk = value at the centre = 1); mean of r^2 is 1/2.
  auto f = [](glm::vec2 p) { return std::exp(double(p.x)) * std::cos(double(p.y)) + p.x * p.x + p.y * p.y; };
  const double exact = 1.5;
  const int n = 256, seeds = 32;
  double err_sobol = 0.0, err_rng = 0.0;
  for (int s = 0; s < seeds; ++s) {
    double sum_sobol = 0.0, sum_rng = 0.0;
    Rng rng(1000 + s);
    for (int i = 0; i < n; ++i) {
      sum_sobol += f(square_to_concentric_disk({sobol_owen(i, 2, s), sobol_owen(i, 3, s)}));
      sum_rng += f(square_to_concentric_disk({rng.next_float(), rng.next_float()}));
    }
    err_sobol += std::pow(sum_sobol / n - exact, 2);
    err_rng += std::pow(sum_rng / n - exact, 2);
  }
  const double rms_sobol = std::sqrt(err_sobol / seeds), rms_rng = std::sqrt(err_rng / seeds);
  std::printf("[ measured ] disk integral, 256 points, RMS error over 32 seeds: Owen-Sobol %.3g, "
              "PCG32 %.3g (ratio %.1f)\n",
              rms_sobol, rms_rng, rms_rng / rms_sobol);
  EXPECT_LT(rms_sobol * 10.0, rms_rng);
}

}  // namespace
}  // namespace fdof
