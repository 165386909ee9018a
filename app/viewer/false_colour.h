// The viewer's false-colour map (turbo), shared by the GL colour table and by tests that read
// the viewer's screenshots back into values. No GL.
#pragma once
#include <array>

namespace fdof::view {

// Display-encoded RGB in [0, 1] of position t in [0, 1] (clamped) on the map.
std::array<float, 3> false_colour(float t);

// The position whose colour is nearest (squared RGB distance, 8-bit) to `rgb` among the 256
// entries the viewer draws with, and that distance; a pixel far from every entry (grey no-data,
// the sample overlay's dots blended in) is not a map value.
struct ColourMatch {
  float t = 0.0f;
  int distance2 = 0;
};
ColourMatch match_false_colour(const unsigned char rgb[3]);

}  // namespace fdof::view
