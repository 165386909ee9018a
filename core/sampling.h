// Sample generation: Owen-scrambled Sobol points, random numbers keyed by pixel and sample so
// results do not depend on the thread count, and warps from the unit square to the lens.
#pragma once
#include <cstdint>
#include <glm/glm.hpp>

namespace fdof {

// A 64-bit mix (splitmix64 finaliser); hash of several keys by chaining.
uint64_t mix_bits(uint64_t v);
uint64_t hash_keys(uint64_t a, uint64_t b = 0, uint64_t c = 0, uint64_t d = 0);

// A small, fast generator (PCG32) for the parts of a path that need no stratification.
struct Rng {
  uint64_t state = 0x853c49e6748fea9bULL;
  uint64_t inc = 0xda3e39cb94b95bdbULL;
  Rng() = default;
  explicit Rng(uint64_t seed, uint64_t stream = 0);
  uint32_t next_u32();
  float next_float();  // uniform in [0, 1), never 1
};

// Dimension `dim` (0..kSobolDimensions-1) of Sobol point `index`, Owen-scrambled with `seed`
// (nested uniform scrambling, hash-based, as in Burley 2020 / Laine-Karras), in [0, 1).
// The first four dimensions form a (t, 4)-sequence whose 2D projections (0,1) and (2,3) are
// (0, 2)-sequences, so a pixel's area (0,1) and the lens (2,3) are stratified jointly.
constexpr int kSobolDimensions = 4;
float sobol_owen(uint32_t index, int dim, uint64_t seed);
// The same value with the per-dimension scramble seed hoisted out of a loop over indices:
// sobol_owen(i, d, s) == sobol_owen_seeded(i, d, sobol_dimension_seed(d, s)).
uint32_t sobol_dimension_seed(int dim, uint64_t seed);
float sobol_owen_seeded(uint32_t index, int dim, uint32_t dimension_seed);

// Unit square to the unit disk, Shirley-Chiu concentric map (area preserving, continuous).
glm::vec2 square_to_concentric_disk(glm::vec2 u);
// Unit square to a regular polygon with `blades` >= 3 sides inscribed in the unit circle,
// rotated by `rotation` radians (a vertex at angle rotation); uniform in area.
// blades < 3 means a disk.
glm::vec2 square_to_aperture(glm::vec2 u, int blades, float rotation);
// Area of that aperture shape for unit circumradius (pi for a disk).
float aperture_shape_area(int blades);

// Directions: cosine-weighted hemisphere about +Z (pdf cos/pi), uniform sphere (pdf 1/4pi),
// uniform point on a triangle as barycentrics (b1, b2).
glm::vec3 square_to_cosine_hemisphere(glm::vec2 u);
glm::vec3 square_to_uniform_sphere(glm::vec2 u);
glm::vec2 square_to_triangle(glm::vec2 u);

// The spherical triangle of unit vectors a, b, c: its solid angle (steradians, in [0, 2pi)),
// by Van Oosterom and Strackee's formula, and a direction uniform in it (Arvo 1995, "Stratified
// Sampling of Spherical Triangles"), given that solid angle: u.x picks the sub-triangle of area
// u.x times the whole, u.y the point along its far edge. Degenerate triangles give solid angle 0;
// callers fall back to area sampling there, as below a small solid angle, where the uniform-area
// pdf is as good.
float spherical_triangle_solid_angle(glm::vec3 a, glm::vec3 b, glm::vec3 c);
glm::vec3 square_to_spherical_triangle(glm::vec3 a, glm::vec3 b, glm::vec3 c, float solid_angle, glm::vec2 u);

}  // namespace fdof
