#include "core/false_color.h"

#include <gtest/gtest.h>
#include <stb/stb_image.h>

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include "core/error.h"

namespace fdof {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

Rgb8 pixel(const FalseColorPicture& pic, int x, int y) {
  const unsigned char* p = &pic.rgb[(size_t(y) * pic.width + x) * 3];
  return {p[0], p[1], p[2]};
}

FalseColorScale linear(float lo, float hi) {
  FalseColorScale s;
  s.lo = lo;
  s.hi = hi;
  s.unit = "m";
  s.title = "depth";
  return s;
}

FalseColorScale logarithmic(float lo, float hi) {
  FalseColorScale s = linear(lo, hi);
  s.log = true;
  s.unit = "cycles/px";
  s.title = "bandwidth";
  return s;
}

Image gradient(int w, int h, float lo, float hi) {
  Image m(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at(x, y, 0) = lo + (hi - lo) * (w > 1 ? float(x) / (w - 1) : 0.0f);
  return m;
}

int ink_bits(const std::string& text) {
  int bits = 0;
  for (char c : text) {
    GlyphRows rows;
    font_glyph(c, &rows);
    for (unsigned char r : rows) bits += std::popcount(unsigned(r));
  }
  return bits;
}

bool overlap(const PixelRect& a, const PixelRect& b) {
  return a.x < b.x + b.width && b.x < a.x + a.width && a.y < b.y + b.height &&
         b.y < a.y + a.height;
}

bool inside(const PixelRect& r, const FalseColorPicture& pic) {
  return r.x >= 0 && r.y >= 0 && r.x + r.width <= pic.width && r.y + r.height <= pic.height;
}

// Every string's box holds exactly its glyphs' ink (count of set font bits x scale^2) on the
// legend background: the labels are really drawn, whole and unclipped, and nothing else is.
void expect_text_drawn(const FalseColorPicture& pic) {
  ASSERT_EQ(pic.text.size(), pic.strings.size());
  for (size_t i = 0; i < pic.text.size(); ++i) {
    const PixelRect& r = pic.text[i];
    ASSERT_TRUE(inside(r, pic)) << pic.strings[i];
    int ink = 0, other = 0;
    for (int y = r.y; y < r.y + r.height; ++y) {
      for (int x = r.x; x < r.x + r.width; ++x) {
        const Rgb8 c = pixel(pic, x, y);
        if (c == kLegendInk) ++ink;
        else if (!(c == kLegendBackground)) ++other;
      }
    }
    EXPECT_GT(ink, 0) << pic.strings[i];
    EXPECT_EQ(ink, ink_bits(pic.strings[i]) * pic.text_scale * pic.text_scale) << pic.strings[i];
    EXPECT_EQ(other, 0) << pic.strings[i];
    for (size_t j = 0; j < i; ++j) {
      EXPECT_FALSE(overlap(r, pic.text[j])) << pic.strings[i] << " / " << pic.strings[j];
    }
  }
}

// The title's lines above the colour bar, in reading order, joined by spaces.
std::string title_text(const FalseColorPicture& pic) {
  std::string joined;
  for (size_t i = 0; i < pic.strings.size(); ++i) {
    if (pic.text[i].y >= pic.bar.y || pic.text[i].y < pic.maps.back().y + pic.maps.back().height) continue;
    if (pic.strings[i] == "no data" || pic.strings[i] == "0" || pic.strings[i] == "0 or no data") continue;  // the swatch's
    joined += (joined.empty() ? "" : " ") + pic.strings[i];
  }
  return joined;
}

void expect_map_drawn(const FalseColorPicture& pic, const PixelRect& r, const Image& map,
                      const FalseColorScale& s) {
  ASSERT_EQ(r.width, map.width);
  ASSERT_EQ(r.height, map.height);
  ASSERT_TRUE(inside(r, pic));
  int wrong = 0;
  for (int y = 0; y < map.height; ++y)
    for (int x = 0; x < map.width; ++x)
      wrong += !(pixel(pic, r.x + x, r.y + y) == false_color(s, map.at(x, y, 0)));
  EXPECT_EQ(wrong, 0);
}

TEST(FalseColor, ColormapIsViridis) {
  // Published viridis ends and middle (matplotlib's table, 8-bit), within one step.
  auto near = [](Rgb8 a, int r, int g, int b) {
    return std::abs(a.r - r) <= 1 && std::abs(a.g - g) <= 1 && std::abs(a.b - b) <= 1;
  };
  EXPECT_TRUE(near(colormap_entry(0), 68, 1, 84));
  EXPECT_TRUE(near(colormap_entry(128), 33, 145, 140));
  EXPECT_TRUE(near(colormap_entry(255), 253, 231, 37));
  // Perceptually ordered: luminance rises monotonically along the map.
  double previous = -1.0;
  for (int i = 0; i < kColormapSize; ++i) {
    const Rgb8 c = colormap_entry(i);
    const double luma = 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b;
    EXPECT_GT(luma, previous - 0.5) << i;
    previous = luma;
  }
}

TEST(FalseColor, LinearEndsAndMiddle) {
  const FalseColorScale s = linear(2.0f, 6.0f);
  EXPECT_EQ(colormap_index(s, 2.0f), 0);
  EXPECT_EQ(colormap_index(s, 6.0f), 255);
  EXPECT_EQ(colormap_index(s, 4.0f), 128);
  EXPECT_EQ(colormap_index(s, 4.0f - 4.0f / 256.0f * 0.5f), 127);
  EXPECT_EQ(colormap_index(s, 1.0f), 0);   // clamped
  EXPECT_EQ(colormap_index(s, 60.0f), 255);
  EXPECT_EQ(false_color(s, 2.0f), colormap_entry(0));
  EXPECT_EQ(false_color(s, 6.0f), colormap_entry(255));
  EXPECT_EQ(false_color(s, 4.0f), colormap_entry(128));
}

TEST(FalseColor, LogEndsAndMiddle) {
  const FalseColorScale s = logarithmic(1e-3f, 10.0f);
  EXPECT_EQ(colormap_index(s, 1e-3f), 0);
  EXPECT_EQ(colormap_index(s, 10.0f), 255);
  EXPECT_EQ(colormap_index(s, 0.1f), 128);  // log10 halfway between -3 and 1
  // 0 and below have no place on a log scale: grey, as the viewer draws them.
  EXPECT_EQ(colormap_index(s, 0.0f), -1);
  EXPECT_EQ(colormap_index(s, -5.0f), -1);
  EXPECT_EQ(false_color(s, 0.0f), kNoDataColor);
  EXPECT_EQ(colormap_index(s, 1e-6f), 0);  // positive below lo: clamped to lo
  const FalseColorScale t = logarithmic(2.0f, 8.0f);
  EXPECT_EQ(false_color(t, 4.0f), colormap_entry(128));
  EXPECT_EQ(false_color(t, 2.0f), colormap_entry(0));
  EXPECT_EQ(false_color(t, 8.0f), colormap_entry(255));
  // Linear halfway (5) is not the log middle: log10(5/2)/log10(4) = 0.661 -> entry 169.
  EXPECT_EQ(colormap_index(t, 5.0f), int(std::floor(std::log10(2.5) / std::log10(4.0) * 256)));
}

TEST(FalseColor, NoDataIsGrey) {
  FalseColorScale s = linear(0.0f, 1.0f);
  for (float v : {kNaN, kInf, -kInf, 3.0e38f, 3.4e38f}) {
    EXPECT_EQ(colormap_index(s, v), -1) << v;
    EXPECT_EQ(false_color(s, v), kNoDataColor) << v;
  }
  EXPECT_EQ(colormap_index(s, -1.0f), 0);  // below lo but data
  s.missing_below = 0.0f;
  EXPECT_EQ(false_color(s, -1.0f), kNoDataColor);
  EXPECT_EQ(false_color(s, 0.0f), colormap_entry(0));
  // No viridis entry is the no-data grey.
  for (int i = 0; i < kColormapSize; ++i) EXPECT_FALSE(colormap_entry(i) == kNoDataColor);
}

TEST(FalseColor, PictureShowsMapAndLegend) {
  Image map = gradient(160, 120, 0.5f, 20.0f);
  map.at(3, 4, 0) = kNaN;
  map.at(100, 50, 0) = 3.0e38f;
  const FalseColorScale s = linear(0.5f, 20.0f);
  const FalseColorPicture pic = render_false_color(map, s);
  ASSERT_EQ(pic.rgb.size(), size_t(pic.width) * pic.height * 3);
  EXPECT_EQ(pic.width, 160);  // the legend fits under a 160-pixel map
  EXPECT_GT(pic.height, 120);
  EXPECT_EQ(pic.text_scale, 1);
  ASSERT_EQ(pic.maps.size(), 1u);
  EXPECT_EQ(pic.maps[0].x, 0);
  EXPECT_EQ(pic.maps[0].y, 0);
  expect_map_drawn(pic, pic.maps[0], map, s);
  EXPECT_EQ(pixel(pic, 3, 4), kNoDataColor);
  EXPECT_EQ(pixel(pic, 100, 50), kNoDataColor);
  expect_text_drawn(pic);
  EXPECT_TRUE(pic.all_glyphs_found);
  // Title with unit, the no-data key and lo / middle / hi labels.
  const std::set<std::string> strings(pic.strings.begin(), pic.strings.end());
  EXPECT_TRUE(strings.count("depth (m)"));
  EXPECT_TRUE(strings.count("no data"));
  ASSERT_GE(pic.tick_labels.size(), 3u);
  EXPECT_EQ(pic.tick_labels.front(), "0.5");
  EXPECT_EQ(pic.tick_labels.back(), "20");
  EXPECT_TRUE(std::count(pic.tick_labels.begin(), pic.tick_labels.end(), "10.2"));
  // The colour bar runs from the first entry to the last, below the map.
  ASSERT_TRUE(inside(pic.bar, pic));
  EXPECT_GE(pic.bar.y, 120);
  EXPECT_EQ(pixel(pic, pic.bar.x, pic.bar.y), colormap_entry(0));
  EXPECT_EQ(pixel(pic, pic.bar.x + pic.bar.width - 1, pic.bar.y), colormap_entry(255));
  EXPECT_EQ(pixel(pic, pic.bar.x + pic.bar.width / 2, pic.bar.y + pic.bar.height / 2),
            colormap_entry(int(std::floor(double(pic.bar.width / 2) / (pic.bar.width - 1) * 256))));
  for (const PixelRect& r : pic.text) EXPECT_FALSE(overlap(r, pic.bar));
}

TEST(FalseColor, ALongTitleWrapsToTheMapsWidth) {
  // analyze's lens-sample legend under a 160-pixel map: one line of it is 453 pixels wide.
  Image map = gradient(160, 120, 1.0f, 256.0f);
  map.at(5, 5, 0) = kNaN;
  FalseColorScale s = logarithmic(1.0f, 46.2f);
  s.title = "lens samples per image sample";
  s.unit = "samples";
  s.note = "data 1 to 256, clipped";
  const FalseColorPicture pic = render_false_color(map, s);
  EXPECT_EQ(pic.width, 160);
  expect_map_drawn(pic, pic.maps[0], map, s);
  expect_text_drawn(pic);
  // The title's lines, in reading order, are its words; the no-data key is on the last.
  std::string joined;
  int lines = 0, last_y = -1;
  for (size_t i = 0; i < pic.strings.size(); ++i) {
    if (pic.text[i].y >= pic.bar.y || pic.strings[i] == "no data") continue;
    EXPECT_GT(pic.text[i].y, last_y);
    last_y = pic.text[i].y;
    joined += (joined.empty() ? "" : " ") + pic.strings[i];
    ++lines;
  }
  EXPECT_EQ(joined, "lens samples per image sample (samples), log scale, data 1 to 256, clipped");
  EXPECT_GE(lines, 3);
  const auto key = std::find(pic.strings.begin(), pic.strings.end(), "no data");
  ASSERT_NE(key, pic.strings.end());
  EXPECT_EQ(pic.text[size_t(key - pic.strings.begin())].y, last_y);
  for (const PixelRect& r : pic.text) EXPECT_FALSE(overlap(r, pic.bar));
  EXPECT_EQ(title_text(pic), joined);
  // A word wider than the legend widens the picture to it and its margins, and no more.
  FalseColorScale short_title = linear(0.0f, 1.0f), wide = linear(0.0f, 1.0f);
  short_title.title = "x";
  wide.title = "an_overlong_single_word_title_of_a_map";
  const int base = render_false_color(gradient(96, 8, 0, 1), short_title).width;
  const FalseColorPicture w = render_false_color(gradient(96, 8, 0, 1), wide);
  ASSERT_GT(text_width(wide.title, 1) + 2 * 4, base);
  EXPECT_EQ(w.width, text_width(wide.title, 1) + 2 * 4);
  expect_text_drawn(w);
}

TEST(FalseColor, NoDataKeyOnlyWhenNeeded) {
  const FalseColorPicture pic = render_false_color(gradient(50, 20, 0, 1), linear(0, 1));
  EXPECT_EQ(std::count(pic.strings.begin(), pic.strings.end(), "no data"), 0);
  expect_text_drawn(pic);
}

TEST(FalseColor, Sizes) {
  struct Case {
    int w, h, scale;
  };
  for (const Case c : {Case{1, 1, 1}, Case{7, 3, 1}, Case{160, 120, 1}, Case{1280, 720, 2}}) {
    SCOPED_TRACE(std::to_string(c.w) + "x" + std::to_string(c.h));
    const Image map = gradient(c.w, c.h, 0.0125f, 3.5f);
    FalseColorScale s = linear(0.0125f, 3.5f);
    s.unit = "samples/px";
    s.title = "image samples per pixel";
    const FalseColorPicture pic = render_false_color(map, s);
    EXPECT_GE(pic.width, c.w);
    EXPECT_GT(pic.height, c.h);
    EXPECT_EQ(pic.text_scale, c.scale);
    ASSERT_EQ(pic.maps.size(), 1u);
    expect_map_drawn(pic, pic.maps[0], map, s);
    expect_text_drawn(pic);
    EXPECT_TRUE(pic.all_glyphs_found);
    EXPECT_GE(pic.tick_labels.size(), 3u);
    EXPECT_TRUE(inside(pic.bar, pic));
    EXPECT_FALSE(overlap(pic.bar, pic.maps[0]));
    int w = 0, h = 0;
    const std::vector<unsigned char> bytes = render_false_color(map, s, &w, &h);
    EXPECT_EQ(w, pic.width);
    EXPECT_EQ(h, pic.height);
    EXPECT_EQ(bytes, pic.rgb);
  }
}

TEST(FalseColor, LogTicksAtDecades) {
  const Image map = gradient(1280, 16, 1e-3f, 10.0f);
  const FalseColorPicture pic = render_false_color(map, logarithmic(1e-3f, 10.0f));
  EXPECT_EQ(pic.tick_labels, (std::vector<std::string>{"0.001", "0.01", "0.1", "1", "10"}));
  expect_text_drawn(pic);
  EXPECT_TRUE(std::count(pic.strings.begin(), pic.strings.end(),
                         "bandwidth (cycles/px), log scale"));
  // Without a decade inside: lo, geometric middle, hi.
  const FalseColorPicture narrow = render_false_color(gradient(64, 8, 2, 8), logarithmic(2, 8));
  EXPECT_EQ(narrow.tick_labels, (std::vector<std::string>{"2", "4", "8"}));
  // Many decades on a small map: thinned, still lo and hi at the ends.
  const FalseColorPicture wide =
      render_false_color(gradient(160, 8, 1e-6f, 1e6f), logarithmic(1e-6f, 1e6f));
  ASSERT_GE(wide.tick_labels.size(), 3u);
  EXPECT_EQ(wide.tick_labels.front(), "1e-06");
  EXPECT_EQ(wide.tick_labels.back(), "1e+06");
  expect_text_drawn(wide);
}

// A count (occluders per pixel) has no quarters: its ticks are whole numbers, every one where
// they fit, else every 2nd, 5th, ... (they were 0, 1.25, 2.5, 3.75, 5).
TEST(FalseColor, CountsTickAtWholeNumbers) {
  FalseColorScale s = linear(0.0f, 5.0f);
  s.counts = true;
  EXPECT_EQ(render_false_color(gradient(320, 8, 0, 5), s).tick_labels,
            (std::vector<std::string>{"0", "1", "2", "3", "4", "5"}));
  s.hi = 60.0f;
  const FalseColorPicture many = render_false_color(gradient(160, 8, 0, 60), s);
  ASSERT_GE(many.tick_labels.size(), 3u);
  for (const std::string& t : many.tick_labels) EXPECT_EQ(t.find('.'), std::string::npos) << t;
  expect_text_drawn(many);
  // A scale of 0 to 1: its ends, no 0.5 of an occluder.
  s.hi = 1.0f;
  EXPECT_EQ(render_false_color(gradient(320, 8, 0, 1), s).tick_labels, (std::vector<std::string>{"0", "1"}));
  // auto_scale's percentiles give ends between whole numbers (a review: 1 beside 1.01 did not
  // fit, and the picture threw): the whole numbers that fit, else the ends alone.
  for (const float hi : {1.01f, 1.17f, 2.3f, 11.6f})
    for (const int width : {16, 128, 200, 320, 640}) {
      s.hi = hi;
      std::vector<std::string> labels;
      ASSERT_NO_THROW(labels = render_false_color(gradient(width, 8, 0, hi), s).tick_labels) << hi << " " << width;
      ASSERT_GE(labels.size(), 2u);
      for (size_t i = 1; i + 1 < labels.size(); ++i) EXPECT_EQ(labels[i].find('.'), std::string::npos) << labels[i];
    }
  s.counts = false;
  s.hi = 5.0f;
  EXPECT_EQ(render_false_color(gradient(320, 8, 0, 5), s).tick_labels,
            (std::vector<std::string>{"0", "1.25", "2.5", "3.75", "5"}));
}

TEST(FalseColor, LabelsUseThreeDigitsUnlessAmbiguous) {
  const FalseColorPicture pic =
      render_false_color(gradient(200, 8, 0, 1), linear(0.123456f, 0.987654f));
  EXPECT_EQ(pic.tick_labels.front(), "0.123");
  EXPECT_EQ(pic.tick_labels.back(), "0.988");
  // 1000.1 .. 1000.2 would print "1e+03" three times at %.3g.
  const FalseColorPicture close = render_false_color(gradient(8, 8, 0, 1), linear(1000.1f, 1000.2f));
  ASSERT_GE(close.tick_labels.size(), 3u);
  std::set<std::string> unique(close.tick_labels.begin(), close.tick_labels.end());
  EXPECT_EQ(unique.size(), close.tick_labels.size());
  expect_text_drawn(close);
  // Symmetric range: the middle is 0, not rounding residue.
  const FalseColorPicture symmetric = render_false_color(gradient(160, 8, -1, 1), linear(-0.3f, 0.3f));
  EXPECT_TRUE(std::count(symmetric.tick_labels.begin(), symmetric.tick_labels.end(), "0"));
}

TEST(FalseColor, FontCoversLegendCharacters) {
  EXPECT_TRUE(font_has_glyphs("cycles/px 1.5e-3 (rel. var)"));
  EXPECT_TRUE(font_has_glyphs("0123456789.-+e/%() ^_"));
  EXPECT_TRUE(font_has_glyphs("abcdefghijklmnopqrstuvwxyz"));
  EXPECT_TRUE(font_has_glyphs("ABCDEFGHIJKLMNOPQRSTUVWXYZ"));
  EXPECT_TRUE(font_has_glyphs("lens variance (relative), log scale: [0, 1] = 5*x'!?<>|"));
  EXPECT_FALSE(font_has_glyphs("~"));
  EXPECT_FALSE(font_has_glyphs(std::string("\x01")));
  EXPECT_FALSE(font_has_glyphs("\xc3\xa9"));  // UTF-8 e-acute
  GlyphRows rows;
  EXPECT_FALSE(font_glyph('~', &rows));
  EXPECT_GT(ink_bits("~"), 0);  // the fallback box is visible
  // Every glyph but the space has ink, and no two glyphs look the same.
  std::set<GlyphRows> seen;
  const std::string all =
      "0123456789.,-+/%()[]^_:=<>*'!?|ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
  for (char c : all) {
    ASSERT_TRUE(font_glyph(c, &rows)) << c;
    EXPECT_GT(ink_bits(std::string(1, c)), 0) << c;
    for (unsigned char r : rows) EXPECT_LT(r, 1u << kGlyphWidth) << c;
    EXPECT_TRUE(seen.insert(rows).second) << "duplicate glyph " << c;
  }
  ASSERT_TRUE(font_glyph(' ', &rows));
  EXPECT_EQ(ink_bits(" "), 0);
  EXPECT_EQ(text_width("", 1), 0);
  EXPECT_EQ(text_width("ab", 1), 11);
  EXPECT_EQ(text_width("ab", 2), 22);
}

TEST(FalseColor, DrawTextReportsMissingGlyphsAndClips) {
  std::vector<unsigned char> rgb(20 * 12 * 3, 0);
  EXPECT_TRUE(draw_text(rgb, 20, 12, 1, 1, "1.5", 1, {255, 255, 255}));
  int lit = 0;
  for (size_t i = 0; i < rgb.size(); i += 3) lit += rgb[i] == 255;
  EXPECT_EQ(lit, ink_bits("1.5"));
  EXPECT_FALSE(draw_text(rgb, 20, 12, 15, 8, "a~", 2, {255, 255, 255}));  // clipped, no crash
}

TEST(FalseColor, AutoScaleIgnoresNoDataAndUsesPercentiles) {
  Image map(10, 11, 1);
  for (int i = 0; i < 100; ++i) map.pixels[i] = float(99 - i);  // 0 .. 99, any order
  const float extras[] = {kNaN, 3.0e38f, kInf, -kInf, 3.3e38f, kNaN, kNaN, 3.0e38f, kNaN, kNaN};
  for (int i = 0; i < 10; ++i) map.pixels[100 + i] = extras[i];
  const FalseColorScale s = auto_scale(map, false, "m", "depth");
  // Interpolated percentiles of 0..99: 0.01 * 99 = 0.99 and 0.99 * 99 = 98.01.
  EXPECT_NEAR(s.lo, 0.99f, 1e-4f);
  EXPECT_NEAR(s.hi, 98.01f, 1e-4f);
  EXPECT_FALSE(s.log);
  EXPECT_EQ(s.unit, "m");
  EXPECT_EQ(s.title, "depth");

  // Log: percentiles of log10, zeros and negatives left out.
  Image lmap(100, 2, 1, -1.0f);
  for (int i = 0; i < 100; ++i) lmap.pixels[i] = std::pow(10.0f, 4.0f * i / 99.0f);
  lmap.pixels[100] = 0.0f;
  const FalseColorScale l = auto_scale(lmap, true, "", "");
  EXPECT_NEAR(std::log10(l.lo), 0.04, 1e-5);
  EXPECT_NEAR(std::log10(l.hi), 4.0 * 98.01 / 99.0, 1e-5);
  EXPECT_TRUE(l.log);
  // The percentiles clip the data's ends, and the note says how far they reach.
  EXPECT_EQ(l.note, "data -1 to 1e+04, clipped");

  // missing_below drops the -1 markers of unmeasured pixels.
  Image marked(4, 1, 1);
  marked.pixels = {-1.0f, 2.0f, 2.0f, 2.0f};
  const FalseColorScale m = auto_scale(marked, false, "", "", 0.0f);
  EXPECT_NEAR(0.5f * (m.lo + m.hi), 2.0f, 1e-6f);
  EXPECT_EQ(m.missing_below, 0.0f);
}

TEST(FalseColor, AutoScaleConstantAndEmptyMaps) {
  const FalseColorScale c = auto_scale(Image(5, 5, 1, 5.0f), false, "", "");
  EXPECT_LT(c.lo, 5.0f);
  EXPECT_GT(c.hi, 5.0f);
  EXPECT_NEAR(0.5f * (c.lo + c.hi), 5.0f, 1e-6f);
  EXPECT_NEAR(c.hi - c.lo, 0.5f, 1e-5f);
  EXPECT_EQ(c.note, "every pixel 5");
  // A map of zeros (a pinhole's circles of confusion, a scene without occluders): 0 to 1, not
  // -0.5 to 0.5, whose negative ticks a count or a size cannot have.
  const FalseColorScale z = auto_scale(Image(5, 5, 1, 0.0f), false, "", "");
  EXPECT_FLOAT_EQ(z.lo, 0.0f);
  EXPECT_FLOAT_EQ(z.hi, 1.0f);
  EXPECT_EQ(z.note, "every pixel 0");
  const FalseColorScale g = auto_scale(Image(5, 5, 1, 5.0f), true, "", "");
  EXPECT_NEAR(std::sqrt(double(g.lo) * g.hi), 5.0, 1e-5);
  EXPECT_NEAR(std::log10(double(g.hi) / g.lo), 0.1, 1e-5);
  const FalseColorScale e = auto_scale(Image(3, 3, 1, kNaN), false, "", "");
  EXPECT_EQ(e.lo, 0.0f);
  EXPECT_EQ(e.hi, 1.0f);
  EXPECT_EQ(e.note, "");  // no data: nothing to say of it
  const FalseColorScale el = auto_scale(Image(3, 3, 1, -2.0f), true, "", "");
  EXPECT_EQ(el.lo, 1.0f);
  EXPECT_EQ(el.hi, 10.0f);
  EXPECT_EQ(el.note, "every pixel -2");
  // A log map of zeros (a pinhole's lens variance) says so rather than showing 1 to 10.
  const FalseColorScale zl = auto_scale(Image(3, 3, 1, 0.0f), true, "rel.", "lens variance");
  EXPECT_EQ(zl.note, "every pixel 0");
  const FalseColorPicture zeros = render_false_color(Image(3, 3, 1, 0.0f), zl);
  EXPECT_EQ(title_text(zeros), "lens variance (rel.), log scale, every pixel 0");
  // Drawn grey, with a swatch that says so.
  EXPECT_EQ(zeros.rgb[size_t(zeros.maps[0].y * zeros.width + zeros.maps[0].x) * 3], kNoDataColor.r);
  EXPECT_NE(std::find(zeros.strings.begin(), zeros.strings.end(), "0"), zeros.strings.end());
  Image mixed(3, 1, 1, 0.0f);
  mixed.pixels = {0.0f, 2.0f, kNaN};
  const FalseColorPicture both = render_false_color(mixed, logarithmic(1.0f, 4.0f));
  EXPECT_NE(std::find(both.strings.begin(), both.strings.end(), "0 or no data"), both.strings.end());
  // Every auto scale is drawable.
  for (const FalseColorScale* s : {&c, &z, &g, &e, &el}) {
    EXPECT_NO_THROW(render_false_color(Image(2, 2, 1, 5.0f), *s));
  }
}

TEST(FalseColor, AutoScaleOverTwoMaps) {
  Image a(100, 1, 1), b(100, 1, 1);
  for (int i = 0; i < 100; ++i) {
    a.pixels[i] = float(i);
    b.pixels[i] = float(100 + i);
  }
  const FalseColorScale s = auto_scale({&a, &b}, false, "", "");
  EXPECT_NEAR(s.lo, 0.01f * 199.0f, 1e-4f);
  EXPECT_NEAR(s.hi, 0.99f * 199.0f, 1e-3f);
}

TEST(FalseColor, SideBySide) {
  Image measured = gradient(40, 30, 0.0f, 1.0f);
  Image predicted = gradient(40, 30, 1.0f, 0.0f);
  predicted.at(0, 0, 0) = kNaN;
  FalseColorScale s = auto_scale({&measured, &predicted}, false, "cycles/px", "bandwidth");
  const FalseColorPicture pic = render_side_by_side(measured, predicted, s);
  ASSERT_EQ(pic.maps.size(), 2u);
  EXPECT_FALSE(overlap(pic.maps[0], pic.maps[1]));
  EXPECT_LT(pic.maps[0].x + pic.maps[0].width, pic.maps[1].x);  // left | gap | right
  EXPECT_EQ(pic.maps[0].y, pic.maps[1].y);
  expect_map_drawn(pic, pic.maps[0], measured, s);
  expect_map_drawn(pic, pic.maps[1], predicted, s);
  expect_text_drawn(pic);
  ASSERT_GE(pic.strings.size(), 2u);
  EXPECT_EQ(pic.strings[0], "measured");
  EXPECT_EQ(pic.strings[1], "predicted");
  EXPECT_LT(pic.text[0].x + pic.text[0].width, pic.text[1].x);
  EXPECT_LE(pic.text[0].y + pic.text[0].height, pic.maps[0].y);  // captions above the maps
  EXPECT_GE(pic.bar.y, pic.maps[0].y + pic.maps[0].height);
  EXPECT_GE(pic.tick_labels.size(), 3u);
  int w = 0, h = 0;
  EXPECT_EQ(side_by_side(measured, predicted, s, &w, &h), pic.rgb);
  EXPECT_EQ(w, pic.width);
  EXPECT_EQ(h, pic.height);
  // Tiny maps: the captions set the slot widths.
  const FalseColorPicture tiny = render_side_by_side(Image(1, 1, 1, 0.5f), Image(1, 1, 1, 0.5f), s);
  expect_text_drawn(tiny);
  EXPECT_FALSE(overlap(tiny.maps[0], tiny.maps[1]));
}

TEST(FalseColor, RejectsBadInput) {
  const Image map(4, 4, 1, 1.0f);
  EXPECT_THROW(render_false_color(map, linear(1.0f, 1.0f)), InputError);
  EXPECT_THROW(render_false_color(map, linear(2.0f, 1.0f)), InputError);
  EXPECT_THROW(render_false_color(map, linear(kNaN, 1.0f)), InputError);
  EXPECT_THROW(render_false_color(map, logarithmic(0.0f, 1.0f)), InputError);
  EXPECT_THROW(render_false_color(Image(4, 4, 3), linear(0, 1)), std::invalid_argument);
  EXPECT_THROW(render_false_color(Image(), linear(0, 1)), std::invalid_argument);
}

TEST(FalseColor, WritesPng) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("fdof_false_color_" + std::to_string(::getpid()) + ".png"))
          .string();
  Image map = gradient(37, 21, 0.0f, 3.0f);
  map.at(5, 5, 0) = 3.0e38f;
  const FalseColorScale s = linear(0.0f, 3.0f);
  write_false_color_png(path, map, s);
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 3);
  ASSERT_NE(data, nullptr);
  const FalseColorPicture pic = render_false_color(map, s);
  EXPECT_EQ(w, pic.width);
  EXPECT_EQ(h, pic.height);
  EXPECT_TRUE(std::equal(pic.rgb.begin(), pic.rgb.end(), data));
  stbi_image_free(data);
  std::filesystem::remove(path);
  EXPECT_THROW(write_false_color_png("/nonexistent-dir/x.png", map, s), InputError);
}

}  // namespace
}  // namespace fdof
