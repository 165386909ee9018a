// False-colour pictures of scalar maps (depth, circle of confusion, bandwidth, sample counts,
// lens variance, occluder counts) with a legend in real units, for `fdof analyze --png` and
// `fdof validate`. The colormap is viridis (perceptually uniform, readable in grey and by most
// colour-blind readers); text uses an embedded 5x9 bitmap font so no font files are needed.
#pragma once
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "core/image.h"

namespace fdof {

// Map values at or above this mark "no data" (the depth map's kMissDepth background).
constexpr float kFalseColorNoData = 3.0e38f;

struct FalseColorScale {
  float lo = 0.0f;     // value drawn with the colormap's first entry, in the map's unit
  float hi = 1.0f;     // value drawn with the last entry; values outside [lo, hi] are clamped
  bool log = false;    // colour by log10(value); needs lo > 0; values <= 0 are drawn grey (as no data)
  bool counts = false; // a count (occluders): ticks between the ends only at whole numbers
  std::string unit;    // printed in brackets after the title: "m", "px", "cycles/px"
  std::string title;   // "depth", "circle of confusion", ...
  // Values below this are "no data" too (validation marks unmeasured pixels with -1).
  float missing_below = -std::numeric_limits<float>::infinity();
  // Printed after the title: what the colours cannot say (auto_scale: a constant map's value, the
  // data's range where the scale clips it).
  std::string note;
};

// Robust range of the map's data: 1st to 99th percentile (interpolated; in log10 for log
// scales) of the values that are finite, below kFalseColorNoData, not below missing_below
// and, for log scales, > 0. A constant map gets value -+5% (log: value / 10^0.05 .. value *
// 10^0.05; value 0: 0 .. 1) and the note "every pixel V"; a map without such values gets 0 .. 1
// (log: 1 .. 10), noted "every pixel 0" where its data are all 0. Where data lie outside the
// range, the note gives their whole range ("data 0 to 196, clipped").
FalseColorScale auto_scale(const Image& map, bool log, const std::string& unit,
                           const std::string& title,
                           float missing_below = -std::numeric_limits<float>::infinity());
// One range over several maps (measured and predicted share a scale).
FalseColorScale auto_scale(const std::vector<const Image*>& maps, bool log,
                           const std::string& unit, const std::string& title,
                           float missing_below = -std::numeric_limits<float>::infinity());

struct Rgb8 {
  unsigned char r = 0, g = 0, b = 0;
  bool operator==(const Rgb8&) const = default;
};

constexpr int kColormapSize = 256;
constexpr Rgb8 kNoDataColor{48, 48, 48};        // non-finite, >= 3e38, < missing_below
constexpr Rgb8 kLegendBackground{236, 236, 236};
constexpr Rgb8 kLegendInk{16, 16, 16};          // text, ticks, colour-bar frame

Rgb8 colormap_entry(int index);  // 0 .. kColormapSize - 1 (clamped)
bool is_no_data(const FalseColorScale& scale, float value);
// Position of `value` on the scale in [0, 1] (clamped); meaningless for no-data values.
double scale_position(const FalseColorScale& scale, float value);
// The entry a value is drawn with: floor(position * 256), so each entry covers 1/256 of the
// range, lo gets 0, hi gets 255 and the (geometric, for log) middle gets 128. -1 for no data
// and, on a log scale, for 0 and below (grey, as in the viewer; the legend's swatch says "0").
int colormap_index(const FalseColorScale& scale, float value);
Rgb8 false_color(const FalseColorScale& scale, float value);

// ---- Bitmap font: 5 columns x 9 rows per glyph (rows 0-6 above the baseline, 7-8 descenders),
// advance 6 columns. Covers printable ASCII letters, digits and . , - + e / % ( ) [ ] ^ _ : = < >
// * ' ! ? | and space.
constexpr int kGlyphWidth = 5;
constexpr int kGlyphHeight = 9;
constexpr int kGlyphAdvance = 6;
using GlyphRows = std::array<unsigned char, kGlyphHeight>;  // bit 4 = leftmost column

// False (and a hollow box in `rows`) when the font has no glyph for `c`.
bool font_glyph(char c, GlyphRows* rows);
bool font_has_glyphs(const std::string& text);
int text_width(const std::string& text, int scale);  // pixels; 0 for ""
int text_height(int scale);                          // pixels

// Draws `text` into an RGB byte buffer (width_px * height_px * 3, row 0 = top) with its top-left
// corner at (x_px, y_px), each font pixel as a scale x scale block, clipped to the buffer.
// Returns false if some character had no glyph (a box was drawn for it).
bool draw_text(std::vector<unsigned char>& rgb, int width_px, int height_px, int x_px, int y_px,
               const std::string& text, int scale, Rgb8 color);

// ---- Pictures.
struct PixelRect {
  int x = 0, y = 0;           // top-left, pixels
  int width = 0, height = 0;  // pixels
};

struct FalseColorPicture {
  int width = 0, height = 0;         // pixels
  std::vector<unsigned char> rgb;    // width * height * 3, row 0 = top
  std::vector<PixelRect> maps;       // map pixel (x, y) is picture pixel (r.x + x, r.y + y)
  PixelRect bar;                     // colour bar; column i shows position i / (width - 1)
  std::vector<PixelRect> text;       // tight box of every string drawn, in `strings` order
  std::vector<std::string> strings;  // captions, title line, "no data", tick labels
  std::vector<std::string> tick_labels;  // left to right, as printed
  int text_scale = 1;                // font pixels are text_scale x text_scale blocks
  bool all_glyphs_found = true;
};

// The map (one channel) in false colour above a legend: title and unit, colour bar, at least
// three tick labels (lo, middle, hi; log scales: lo, decades between, hi or the geometric
// middle), printed with %.3g (more digits if neighbours would print alike), and a "no data"
// swatch if the map has such pixels. The title wraps at spaces to the width of the map; the
// picture is wider than the map only where the colour bar's labels or a single word need it
// (tiny maps); the map keeps one picture pixel per map pixel. Text is 1x below 640 pixels
// of width, 2x below 1920, 3x above. Throws InputError for an unusable scale (lo >= hi,
// non-finite, log with lo <= 0) and std::invalid_argument for an empty or multi-channel map.
FalseColorPicture render_false_color(const Image& map, const FalseColorScale& scale);
std::vector<unsigned char> render_false_color(const Image& map, const FalseColorScale& scale,
                                              int* out_width_px, int* out_height_px);
void write_false_color_png(const std::string& path, const Image& map,
                           const FalseColorScale& scale);

// Two maps on one scale, left | right, each under its caption, with one legend.
FalseColorPicture render_side_by_side(const Image& left, const Image& right,
                                      const FalseColorScale& scale,
                                      const std::string& left_caption = "measured",
                                      const std::string& right_caption = "predicted");
std::vector<unsigned char> side_by_side(const Image& left, const Image& right,
                                        const FalseColorScale& scale, int* out_width_px,
                                        int* out_height_px,
                                        const std::string& left_caption = "measured",
                                        const std::string& right_caption = "predicted");
void write_side_by_side_png(const std::string& path, const Image& left, const Image& right,
                            const FalseColorScale& scale,
                            const std::string& left_caption = "measured",
                            const std::string& right_caption = "predicted");

}  // namespace fdof
