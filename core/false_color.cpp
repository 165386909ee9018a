#include "core/false_color.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/error.h"
#include "core/exr_io.h"

namespace fdof {

namespace {

// ---- Colormap. Viridis (van der Walt and Smith, CC0) as a least-squares cubic per eighth of
// the range, fitted to matplotlib's 256-entry table: every entry within 0.83/255 of it, the
// pieces meet within 0.55/255. Per piece and channel: c0 + c1 u + c2 u^2 + c3 u^3, u in [0, 1].
constexpr float kViridisPieces[8][3][4] = {
    {{0.2669879f, 0.0494907f, -0.0379180f, 0.0003224f},
     {0.0030333f, 0.1926060f, -0.0183985f, -0.0031240f},
     {0.3293945f, 0.1930346f, -0.0316823f, -0.0078210f}},
    {{0.2789061f, -0.0241901f, -0.0358746f, 0.0113710f},
     {0.1748729f, 0.1558275f, -0.0075321f, -0.0018871f},
     {0.4829376f, 0.1081461f, -0.0555014f, 0.0098693f}},
    {{0.2302740f, -0.0627855f, 0.0031937f, 0.0026801f},
     {0.3212924f, 0.1356322f, -0.0123160f, 0.0027736f},
     {0.5455328f, 0.0265567f, -0.0198796f, 0.0056927f}},
    {{0.1732096f, -0.0478002f, -0.0000652f, 0.0026616f},
     {0.4473979f, 0.1191609f, -0.0028292f, 0.0013900f},
     {0.5578735f, 0.0024522f, -0.0046648f, -0.0047443f}},
    {{0.1283360f, -0.0399041f, 0.0289657f, 0.0382983f},
     {0.5651168f, 0.1172256f, 0.0011098f, -0.0019041f},
     {0.5508852f, -0.0212353f, -0.0212384f, -0.0051763f}},
    {{0.1552611f, 0.1269255f, 0.1009573f, -0.0203714f},
     {0.6815426f, 0.1135254f, -0.0050408f, -0.0033276f},
     {0.5032336f, -0.0786969f, -0.0367543f, -0.0011972f}},
    {{0.3628809f, 0.2688699f, 0.0486559f, -0.0110178f},
     {0.7866755f, 0.0938110f, -0.0165557f, -0.0017319f},
     {0.3864774f, -0.1535663f, -0.0465134f, 0.0089186f}},
    {{0.6692933f, 0.3332903f, 0.0090059f, -0.0184059f},
     {0.8621811f, 0.0567462f, -0.0228402f, 0.0100622f},
     {0.1974372f, -0.2380250f, 0.0140053f, 0.1737455f}},
};

const std::array<Rgb8, kColormapSize>& colormap_table() {
  static const std::array<Rgb8, kColormapSize> table = [] {
    std::array<Rgb8, kColormapSize> t{};
    for (int i = 0; i < kColormapSize; ++i) {
      const double x = double(i) / (kColormapSize - 1) * 8.0;
      const int piece = std::min(int(x), 7);
      const double u = x - piece;
      unsigned char bytes[3];
      for (int c = 0; c < 3; ++c) {
        const float* k = kViridisPieces[piece][c];
        const double v = k[0] + u * (k[1] + u * (k[2] + u * k[3]));
        bytes[c] = (unsigned char)std::lround(std::clamp(v, 0.0, 1.0) * 255.0);
      }
      t[i] = {bytes[0], bytes[1], bytes[2]};
    }
    return t;
  }();
  return table;
}

// ---- Font. '#' = ink. Rows 0-6 sit on the baseline, rows 7-8 hold descenders; rows left out
// are blank.
struct GlyphArt {
  char c;
  const char* rows[kGlyphHeight];
};

constexpr GlyphArt kGlyphArt[] = {
    {' ', {}},
    {'0', {".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."}},
    {'1', {"..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'2', {".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"}},
    {'3', {"#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."}},
    {'4', {"...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."}},
    {'5', {"#####", "#....", "####.", "....#", "....#", "#...#", ".###."}},
    {'6', {"..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."}},
    {'7', {"#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."}},
    {'8', {".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."}},
    {'9', {".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."}},
    {'.', {".....", ".....", ".....", ".....", ".....", ".##..", ".##.."}},
    {',', {".....", ".....", ".....", ".....", ".....", ".##..", ".##..", "..#..", ".#..."}},
    {'-', {".....", ".....", ".....", "#####", ".....", ".....", "....."}},
    {'+', {".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."}},
    {'/', {"....#", "....#", "...#.", "..#..", ".#...", "#....", "#...."}},
    {'%', {"##..#", "##..#", "...#.", "..#..", ".#...", "#..##", "#..##"}},
    {'(', {"...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."}},
    {')', {".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."}},
    {'[', {".###.", ".#...", ".#...", ".#...", ".#...", ".#...", ".###."}},
    {']', {".###.", "...#.", "...#.", "...#.", "...#.", "...#.", ".###."}},
    {'^', {"..#..", ".#.#.", "#...#"}},
    {'_', {".....", ".....", ".....", ".....", ".....", ".....", ".....", "#####"}},
    {':', {".....", ".....", ".##..", ".##..", ".....", ".##..", ".##.."}},
    {'=', {".....", ".....", "#####", ".....", "#####", ".....", "....."}},
    {'<', {"....#", "...#.", "..#..", ".#...", "..#..", "...#.", "....#"}},
    {'>', {"#....", ".#...", "..#..", "...#.", "..#..", ".#...", "#...."}},
    {'*', {".....", "..#..", "#.#.#", ".###.", "#.#.#", "..#..", "....."}},
    {'\'', {"..#..", "..#..", ".#..."}},
    {'!', {"..#..", "..#..", "..#..", "..#..", "..#..", ".....", "..#.."}},
    {'?', {".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."}},
    {'|', {"..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
    {'A', {".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {'B', {"####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."}},
    {'C', {".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."}},
    {'D', {"###..", "#..#.", "#...#", "#...#", "#...#", "#..#.", "###.."}},
    {'E', {"#####", "#....", "#....", "####.", "#....", "#....", "#####"}},
    {'F', {"#####", "#....", "#....", "####.", "#....", "#....", "#...."}},
    {'G', {".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"}},
    {'H', {"#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {'I', {".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'J', {"..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."}},
    {'K', {"#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"}},
    {'L', {"#....", "#....", "#....", "#....", "#....", "#....", "#####"}},
    {'M', {"#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"}},
    {'N', {"#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"}},
    {'O', {".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {'P', {"####.", "#...#", "#...#", "####.", "#....", "#....", "#...."}},
    {'Q', {".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"}},
    {'R', {"####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"}},
    {'S', {".####", "#....", "#....", ".###.", "....#", "....#", "####."}},
    {'T', {"#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
    {'U', {"#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {'V', {"#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
    {'W', {"#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."}},
    {'X', {"#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"}},
    {'Y', {"#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."}},
    {'Z', {"#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"}},
    {'a', {".....", ".....", ".###.", "....#", ".####", "#...#", ".####"}},
    {'b', {"#....", "#....", "####.", "#...#", "#...#", "#...#", "####."}},
    {'c', {".....", ".....", ".####", "#....", "#....", "#....", ".####"}},
    {'d', {"....#", "....#", ".####", "#...#", "#...#", "#...#", ".####"}},
    {'e', {".....", ".....", ".###.", "#...#", "#####", "#....", ".###."}},
    {'f', {"..##.", ".#..#", ".#...", "###..", ".#...", ".#...", ".#..."}},
    {'g', {".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", ".###."}},
    {'h', {"#....", "#....", "#.##.", "##..#", "#...#", "#...#", "#...#"}},
    {'i', {"..#..", ".....", ".##..", "..#..", "..#..", "..#..", ".###."}},
    {'j', {"...#.", ".....", "..##.", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."}},
    {'k', {"#....", "#....", "#..#.", "#.#..", "##...", "#.#..", "#..#."}},
    {'l', {".##..", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'m', {".....", ".....", "##.#.", "#.#.#", "#.#.#", "#.#.#", "#.#.#"}},
    {'n', {".....", ".....", "#.##.", "##..#", "#...#", "#...#", "#...#"}},
    {'o', {".....", ".....", ".###.", "#...#", "#...#", "#...#", ".###."}},
    {'p', {".....", ".....", "####.", "#...#", "#...#", "#...#", "####.", "#....", "#...."}},
    {'q', {".....", ".....", ".####", "#...#", "#...#", "#...#", ".####", "....#", "....#"}},
    {'r', {".....", ".....", "#.##.", "##..#", "#....", "#....", "#...."}},
    {'s', {".....", ".....", ".####", "#....", ".###.", "....#", "####."}},
    {'t', {".#...", ".#...", "###..", ".#...", ".#...", ".#..#", "..##."}},
    {'u', {".....", ".....", "#...#", "#...#", "#...#", "#..##", ".##.#"}},
    {'v', {".....", ".....", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
    {'w', {".....", ".....", "#...#", "#...#", "#.#.#", "#.#.#", ".#.#."}},
    {'x', {".....", ".....", "#...#", ".#.#.", "..#..", ".#.#.", "#...#"}},
    {'y', {".....", ".....", "#...#", "#...#", "#...#", "#...#", ".####", "....#", ".###."}},
    {'z', {".....", ".....", "#####", "...#.", "..#..", ".#...", "#####"}},
};

struct FontTable {
  std::array<GlyphRows, 128> rows{};
  std::array<bool, 128> present{};
};

const FontTable& font_table() {
  static const FontTable table = [] {
    FontTable t;
    for (const GlyphArt& art : kGlyphArt) {
      const int code = (unsigned char)art.c;
      t.present[code] = true;
      for (int r = 0; r < kGlyphHeight; ++r) {
        unsigned char bits = 0;
        for (int col = 0; art.rows[r] && col < kGlyphWidth && art.rows[r][col]; ++col) {
          if (art.rows[r][col] == '#') bits |= (unsigned char)(1u << (kGlyphWidth - 1 - col));
        }
        t.rows[code][r] = bits;
      }
    }
    return t;
  }();
  return table;
}

// ---- Canvas helpers.
struct Canvas {
  int width = 0, height = 0;
  std::vector<unsigned char>& rgb;
  void set(int x, int y, Rgb8 c) {
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    unsigned char* p = &rgb[(size_t(y) * width + x) * 3];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
  void fill(int x0, int y0, int w, int h, Rgb8 c) {
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x) set(x, y, c);
  }
};

std::string format_value(double value, int digits) {
  if (value == 0.0) return "0";  // never "-0"
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
  return buffer;
}

void check_scale(const FalseColorScale& s) {
  const std::string item = s.title.empty() ? "false-colour scale" : s.title;
  if (!std::isfinite(s.lo) || !std::isfinite(s.hi)) {
    throw InputError("false-colour scale", item, "range limits must be finite");
  }
  if (!(s.lo < s.hi)) {
    throw InputError("false-colour scale", item,
                     "lo " + format_value(s.lo, 6) + " must be below hi " + format_value(s.hi, 6));
  }
  if (s.log && !(s.lo > 0.0f)) {
    throw InputError("false-colour scale", item,
                     "a log scale needs lo > 0 (got " + format_value(s.lo, 6) + ")");
  }
}

void check_map(const Image& map, const char* what) {
  if (map.width <= 0 || map.height <= 0) {
    throw std::invalid_argument(std::string("false colour: empty ") + what + " map");
  }
  if (map.channels != 1) {
    throw std::invalid_argument(std::string("false colour: ") + what + " map has " +
                                std::to_string(map.channels) + " channels, expected 1");
  }
  if (map.pixels.size() != map.pixel_count()) {
    throw std::invalid_argument(std::string("false colour: ") + what +
                                " map's pixel buffer does not match its size");
  }
}

// Interpolated percentile (fraction in [0, 1]) of `v`; reorders `v`.
double percentile(std::vector<double>& v, double fraction) {
  const double position = fraction * double(v.size() - 1);
  const size_t k = size_t(position);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  const double a = v[k];
  if (k + 1 >= v.size()) return a;
  const double b = *std::min_element(v.begin() + k + 1, v.end());
  return a + (position - double(k)) * (b - a);
}

struct Tick {
  double position = 0.0;  // on the bar, [0, 1]
  double value = 0.0;
};

// Labels for `ticks` with the fewest digits (3 at least) that tell neighbours apart.
std::vector<std::string> tick_texts(const std::vector<Tick>& ticks) {
  std::vector<std::string> texts;
  for (int digits = 3; digits <= 7; ++digits) {
    texts.clear();
    for (const Tick& t : ticks) texts.push_back(format_value(t.value, digits));
    bool distinct = true;
    for (size_t i = 1; i < texts.size(); ++i) distinct = distinct && texts[i] != texts[i - 1];
    if (distinct) break;
  }
  return texts;
}

double log10_position(const FalseColorScale& s, double value) {
  const double l0 = std::log10(double(s.lo)), l1 = std::log10(double(s.hi));
  return (std::log10(value) - l0) / (l1 - l0);
}

std::vector<Tick> required_ticks(const FalseColorScale& s) {
  const double lo = s.lo, hi = s.hi;
  double mid = s.log ? std::sqrt(lo * hi) : 0.5 * (lo + hi);
  // A symmetric range's middle should print as 0, not as rounding residue.
  if (!s.log && std::abs(mid) < 1e-6 * (hi - lo)) mid = 0.0;
  return {{0.0, lo}, {0.5, mid}, {1.0, hi}};
}

// Candidates that replace or join the middle label when they fit: decades (log) or quarters.
std::vector<Tick> optional_ticks(const FalseColorScale& s) {
  std::vector<Tick> ticks;
  if (s.log) {
    const int d0 = int(std::ceil(std::log10(double(s.lo)) - 1e-9));
    const int d1 = int(std::floor(std::log10(double(s.hi)) + 1e-9));
    for (int d = d0; d <= d1 && d - d0 < 100; ++d) {
      const double value = std::pow(10.0, d);
      const double position = log10_position(s, value);
      if (position > 1e-6 && position < 1.0 - 1e-6) ticks.push_back({position, value});
    }
  } else {
    for (double q : {0.25, 0.75}) {
      double value = double(s.lo) + q * (double(s.hi) - double(s.lo));
      if (std::abs(value) < 1e-6 * (double(s.hi) - double(s.lo))) value = 0.0;
      ticks.push_back({q, value});
    }
  }
  return ticks;
}

struct Layout {
  int scale = 1;    // text scale
  int margin = 4;   // pixels
  int line = 9;     // text line height, pixels
};

Layout layout_for(int content_width_px) {
  Layout l;
  l.scale = content_width_px < 640 ? 1 : content_width_px < 1920 ? 2 : 3;
  l.margin = 4 * l.scale;
  l.line = text_height(l.scale);
  return l;
}

bool has_no_data(const Image& map, const FalseColorScale& s) {
  for (float v : map.pixels)
    if (is_no_data(s, v)) return true;
  return false;
}

// Values a log scale cannot place (0 and below), drawn grey as the viewer draws them.
bool has_log_zero(const Image& map, const FalseColorScale& s) {
  if (!s.log) return false;
  for (float v : map.pixels)
    if (!is_no_data(s, v) && !(v > 0.0f)) return true;
  return false;
}

// Label boxes left to right for the ticks at bar columns `centre_x`; false if any two come
// closer than `gap_px` or leave [min_x, max_x).
bool place_labels(const std::vector<int>& centre_x, const std::vector<int>& widths, int min_x,
                  int max_x, int gap_px, std::vector<int>* left_x) {
  left_x->clear();
  for (size_t i = 0; i < centre_x.size(); ++i) {
    int x = centre_x[i] - widths[i] / 2;
    x = std::clamp(x, min_x, std::max(min_x, max_x - widths[i]));
    if (x + widths[i] > max_x) return false;
    if (!left_x->empty() && x < left_x->back() + widths[i - 1] + gap_px) return false;
    left_x->push_back(x);
  }
  return true;
}

FalseColorPicture compose(const std::vector<const Image*>& maps,
                          const std::vector<std::string>& captions, const FalseColorScale& s) {
  check_scale(s);
  for (const Image* m : maps) check_map(*m, maps.size() == 1 ? "scalar" : "side-by-side");

  // Widths first: the text scale follows the maps' width, the picture's width follows the text.
  int maps_width = 0, maps_height = 0;
  for (const Image* m : maps) {
    maps_width += m->width;
    maps_height = std::max(maps_height, m->height);
  }
  const Layout L = layout_for(maps_width);
  const int S = L.scale, M = L.margin, gap = M;

  std::vector<int> slot_widths;
  int content_width = 0;
  for (size_t i = 0; i < maps.size(); ++i) {
    int w = maps[i]->width;
    if (i < captions.size()) w = std::max(w, text_width(captions[i], S));
    slot_widths.push_back(w);
    content_width += w + (i > 0 ? gap : 0);
  }
  const int caption_height = captions.empty() ? 0 : L.line + 4 * S;

  std::string title = s.title;
  if (!s.unit.empty()) title += (title.empty() ? "(" : " (") + s.unit + ")";
  if (s.log) title += title.empty() ? "log scale" : ", log scale";
  if (!s.note.empty()) title += (title.empty() ? "" : ", ") + s.note;
  bool any_missing = false, any_zero = false;
  for (const Image* m : maps) {
    any_missing = any_missing || has_no_data(*m, s);
    any_zero = any_zero || has_log_zero(*m, s);
  }
  const bool any_no_data = any_missing || any_zero;
  const std::string no_data_text = !any_zero ? "no data" : any_missing ? "0 or no data" : "0";
  const int swatch = L.line;
  const int no_data_width = any_no_data ? swatch + 2 * S + text_width(no_data_text, S) : 0;
  // The title wraps at spaces to the width the maps and the labels need; only a single word
  // wider than that widens the picture (before, the whole line did: a 160-pixel map's PNG came
  // out 451 pixels wide for the lens samples' legend).
  std::vector<std::string> words;
  for (size_t at = 0; at < title.size();) {
    const size_t space = title.find(' ', at);
    const size_t end = space == std::string::npos ? title.size() : space;
    if (end > at) words.push_back(title.substr(at, end - at));
    at = end + 1;
  }
  int widest_word = 0;
  for (const std::string& w : words) widest_word = std::max(widest_word, text_width(w, S));
  const int title_needs = 2 * M + std::max(widest_word, no_data_width);

  const std::vector<Tick> required = required_ticks(s);
  const std::vector<std::string> required_texts = tick_texts(required);
  const int label_gap = kGlyphAdvance * S;
  const int end_width = std::max(text_width(required_texts[0], S), text_width(required_texts[2], S));
  const int labels_need = 2 * (M + end_width + label_gap) + text_width(required_texts[1], S) + 4;
  const int min_bar = 96 * S;

  const int width = std::max({content_width, title_needs, labels_need, min_bar + 2 * M + 2 * S});
  std::vector<std::string> title_lines;
  for (const std::string& w : words) {
    if (!title_lines.empty() && text_width(title_lines.back() + " " + w, S) <= width - 2 * M)
      title_lines.back() += " " + w;
    else
      title_lines.push_back(w);
  }
  // The no-data key at the right end of the last line, or on a line of its own.
  const int key_gap = 3 * kGlyphAdvance * S;
  const bool key_own_line = any_no_data && !title_lines.empty() &&
                            text_width(title_lines.back(), S) + key_gap + no_data_width > width - 2 * M;
  const int lines = std::max<int>(1, int(title_lines.size()) + (key_own_line ? 1 : 0));
  const int line_pitch = L.line + S;
  const int legend_top = caption_height + maps_height;
  const int title_y = legend_top + M;
  const int frame_y = title_y + lines * line_pitch + S;
  PixelRect bar{M + S, frame_y + S, width - 2 * M - 2 * S, 10 * S};
  const int tick_y = bar.y + bar.height + S;
  const int tick_length = 3 * S;
  const int labels_y = tick_y + tick_length + S;
  const int height = labels_y + L.line + M;

  FalseColorPicture pic;
  pic.width = width;
  pic.height = height;
  pic.text_scale = S;
  pic.bar = bar;
  pic.rgb.assign(size_t(width) * height * 3, 0);
  Canvas canvas{width, height, pic.rgb};
  canvas.fill(0, 0, width, height, kLegendBackground);

  auto text = [&](int x, int y, const std::string& str) {
    if (str.empty()) return;
    pic.all_glyphs_found = draw_text(pic.rgb, width, height, x, y, str, S, kLegendInk) &&
                           pic.all_glyphs_found;
    pic.text.push_back({x, y, text_width(str, S), L.line});
    pic.strings.push_back(str);
  };

  // Maps, centred as a group, each centred in its slot under its caption.
  int slot_x = (width - content_width) / 2;
  for (size_t i = 0; i < maps.size(); ++i) {
    const Image& m = *maps[i];
    const int x0 = slot_x + (slot_widths[i] - m.width) / 2;
    const int y0 = caption_height;
    if (i < captions.size()) {
      text(slot_x + (slot_widths[i] - text_width(captions[i], S)) / 2, 2 * S, captions[i]);
    }
    for (int y = 0; y < m.height; ++y)
      for (int x = 0; x < m.width; ++x) canvas.set(x0 + x, y0 + y, false_color(s, m.at(x, y, 0)));
    pic.maps.push_back({x0, y0, m.width, m.height});
    slot_x += slot_widths[i] + gap;
  }

  // Title lines, with the no-data swatch at the right end of the last.
  for (size_t i = 0; i < title_lines.size(); ++i) text(M, title_y + int(i) * line_pitch, title_lines[i]);
  if (any_no_data) {
    const int x = width - M - no_data_width, y = title_y + (lines - 1) * line_pitch;
    canvas.fill(x, y, swatch, swatch, kLegendInk);
    canvas.fill(x + S, y + S, swatch - 2 * S, swatch - 2 * S, kNoDataColor);
    text(x + swatch + 2 * S, y, no_data_text);
  }

  // Colour bar in a frame, so its light end stays visible against the background.
  canvas.fill(bar.x - S, bar.y - S, bar.width + 2 * S, bar.height + 2 * S, kLegendInk);
  for (int i = 0; i < bar.width; ++i) {
    const double position = bar.width > 1 ? double(i) / (bar.width - 1) : 0.0;
    const int index = std::clamp(int(std::floor(position * kColormapSize + 1e-6)), 0,
                                 kColormapSize - 1);
    canvas.fill(bar.x + i, bar.y, 1, bar.height, colormap_entry(index));
  }

  // Tick labels: lo and hi always; between them the decades (log; every 2nd, 3rd, ... decade
  // if all do not fit; those crowding lo or hi dropped) or the quarters (linear) when they fit,
  // else the middle, for which the width was chosen.
  auto column = [&](double position) {
    return bar.x + int(std::lround(position * (bar.width - 1)));
  };
  auto try_ticks = [&](const std::vector<Tick>& candidate, std::vector<std::string>* texts,
                       std::vector<int>* left_x) {
    *texts = tick_texts(candidate);
    std::vector<int> centres, widths;
    for (size_t i = 0; i < candidate.size(); ++i) {
      centres.push_back(column(candidate[i].position));
      widths.push_back(text_width((*texts)[i], S));
    }
    return place_labels(centres, widths, M, width - M, label_gap, left_x);
  };
  std::vector<Tick> ticks;
  std::vector<std::string> texts;
  std::vector<int> left_x;
  const std::vector<Tick> optional = optional_ticks(s);
  if (s.log) {
    std::vector<std::string> unused_texts;
    std::vector<int> unused_x;
    for (int step : {1, 2, 3, 5, 10, 20, 50}) {
      std::vector<Tick> candidate = {required[0]};
      for (const Tick& t : optional) {
        const int decade = int(std::lround(std::log10(t.value)));
        if (decade % step != 0) continue;
        if (!try_ticks({required[0], t}, &unused_texts, &unused_x)) continue;
        if (!try_ticks({t, required[2]}, &unused_texts, &unused_x)) continue;
        candidate.push_back(t);
      }
      candidate.push_back(required[2]);
      if (candidate.size() >= 3 && try_ticks(candidate, &texts, &left_x)) {
        ticks = candidate;
        break;
      }
    }
  } else if (s.counts) {
    // Whole numbers only: every one between the ends, or every 2nd, 5th, 10th, ... that fits.
    const double lo = s.lo, hi = s.hi;
    for (double step : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0}) {
      std::vector<Tick> candidate = {required[0]};
      for (double v = std::floor(lo / step + 1.0) * step; v < hi && candidate.size() < 64; v += step)
        if (v > lo) candidate.push_back({(v - lo) / (hi - lo), v});
      candidate.push_back(required[2]);
      if (try_ticks(candidate, &texts, &left_x)) {
        ticks = candidate;
        break;
      }
    }
    // No whole number between the ends fits beside them (0 to 1.17, say): the ends alone, which
    // the picture's width was made for.
    if (ticks.empty() && try_ticks({required[0], required[2]}, &texts, &left_x)) ticks = {required[0], required[2]};
  } else {
    const std::vector<Tick> quarters = {required[0], optional[0], required[1], optional[1],
                                        required[2]};
    if (try_ticks(quarters, &texts, &left_x)) ticks = quarters;
  }
  if (ticks.empty()) {
    ticks = required;
    if (!try_ticks(ticks, &texts, &left_x)) {
      throw std::logic_error("false colour: legend labels do not fit (layout bug)");
    }
  }
  for (size_t i = 0; i < ticks.size(); ++i) {
    canvas.fill(column(ticks[i].position) - S / 2, tick_y, S, tick_length, kLegendInk);
    text(left_x[i], labels_y, texts[i]);
    pic.tick_labels.push_back(texts[i]);
  }
  return pic;
}

}  // namespace

FalseColorScale auto_scale(const std::vector<const Image*>& maps, bool log,
                           const std::string& unit, const std::string& title,
                           float missing_below) {
  FalseColorScale s;
  s.log = log;
  s.unit = unit;
  s.title = title;
  s.missing_below = missing_below;
  std::vector<double> values;
  float data_min = std::numeric_limits<float>::infinity(), data_max = -data_min;  // every value with data
  for (const Image* map : maps) {
    for (float v : map->pixels) {
      if (is_no_data(s, v)) continue;
      data_min = std::min(data_min, v);
      data_max = std::max(data_max, v);
      if (log && !(v > 0.0f)) continue;
      values.push_back(log ? std::log10(double(v)) : double(v));
    }
  }
  const auto number = [](float v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", double(v));
    return std::string(text);
  };
  if (values.empty()) {
    s.lo = log ? 1.0f : 0.0f;
    s.hi = log ? 10.0f : 1.0f;
    if (data_min == data_max) s.note = "every pixel " + number(data_max);
    return s;
  }
  double lo = percentile(values, 0.01);
  double hi = percentile(values, 0.99);
  if (log) {
    lo = std::pow(10.0, lo);
    hi = std::pow(10.0, hi);
  }
  s.lo = float(lo);
  s.hi = float(hi);
  if (!(s.lo < s.hi)) {
    const double c = 0.5 * (lo + hi);
    if (log) {
      s.lo = float(c * std::pow(10.0, -0.05));
      s.hi = float(c * std::pow(10.0, 0.05));
    } else if (c != 0.0) {
      s.lo = float(c - 0.05 * std::abs(c));
      s.hi = float(c + 0.05 * std::abs(c));
    } else {
      s.lo = 0.0f;  // not -0.5: a count or a size of 0 is no reason for negative ticks
      s.hi = 1.0f;
    }
  }
  if (data_min == data_max) {
    s.note = "every pixel " + number(data_max);
  } else if (data_min < s.lo || data_max > s.hi) {
    s.note = "data " + number(data_min) + " to " + number(data_max) + ", clipped";
  }
  return s;
}

FalseColorScale auto_scale(const Image& map, bool log, const std::string& unit,
                           const std::string& title, float missing_below) {
  return auto_scale(std::vector<const Image*>{&map}, log, unit, title, missing_below);
}

Rgb8 colormap_entry(int index) {
  return colormap_table()[std::clamp(index, 0, kColormapSize - 1)];
}

bool is_no_data(const FalseColorScale& scale, float value) {
  return !std::isfinite(value) || value >= kFalseColorNoData || value < scale.missing_below;
}

double scale_position(const FalseColorScale& scale, float value) {
  double t;
  if (scale.log) {
    if (!(value > 0.0f)) return 0.0;
    t = log10_position(scale, value);
  } else {
    t = (double(value) - double(scale.lo)) / (double(scale.hi) - double(scale.lo));
  }
  return std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0);
}

int colormap_index(const FalseColorScale& scale, float value) {
  if (is_no_data(scale, value)) return -1;
  if (scale.log && !(value > 0.0f)) return -1;
  // The 1e-6 keeps a value on an entry boundary (the geometric middle of a log scale) from
  // falling one entry low through rounding of the logarithms.
  const double t = scale_position(scale, value);
  return std::clamp(int(std::floor(t * kColormapSize + 1e-6)), 0, kColormapSize - 1);
}

Rgb8 false_color(const FalseColorScale& scale, float value) {
  const int index = colormap_index(scale, value);
  return index < 0 ? kNoDataColor : colormap_entry(index);
}

bool font_glyph(char c, GlyphRows* rows) {
  const int code = (unsigned char)c;
  const FontTable& t = font_table();
  if (code < 128 && t.present[code]) {
    if (rows) *rows = t.rows[code];
    return true;
  }
  if (rows) *rows = {0x1F, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1F, 0, 0};
  return false;
}

bool font_has_glyphs(const std::string& text) {
  for (char c : text)
    if (!font_glyph(c, nullptr)) return false;
  return true;
}

int text_width(const std::string& text, int scale) {
  if (text.empty()) return 0;
  return (int(text.size()) * kGlyphAdvance - (kGlyphAdvance - kGlyphWidth)) * scale;
}

int text_height(int scale) { return kGlyphHeight * scale; }

bool draw_text(std::vector<unsigned char>& rgb, int width_px, int height_px, int x_px, int y_px,
               const std::string& text, int scale, Rgb8 color) {
  if (rgb.size() < size_t(width_px) * size_t(height_px) * 3) {
    throw std::invalid_argument("draw_text: buffer smaller than width * height * 3");
  }
  Canvas canvas{width_px, height_px, rgb};
  bool all_found = true;
  int x = x_px;
  for (char c : text) {
    GlyphRows rows;
    all_found = font_glyph(c, &rows) && all_found;
    for (int r = 0; r < kGlyphHeight; ++r) {
      for (int col = 0; col < kGlyphWidth; ++col) {
        if (rows[r] & (1u << (kGlyphWidth - 1 - col))) {
          canvas.fill(x + col * scale, y_px + r * scale, scale, scale, color);
        }
      }
    }
    x += kGlyphAdvance * scale;
  }
  return all_found;
}

FalseColorPicture render_false_color(const Image& map, const FalseColorScale& scale) {
  return compose({&map}, {}, scale);
}

std::vector<unsigned char> render_false_color(const Image& map, const FalseColorScale& scale,
                                              int* out_width_px, int* out_height_px) {
  FalseColorPicture pic = render_false_color(map, scale);
  if (out_width_px) *out_width_px = pic.width;
  if (out_height_px) *out_height_px = pic.height;
  return std::move(pic.rgb);
}

void write_false_color_png(const std::string& path, const Image& map,
                           const FalseColorScale& scale) {
  const FalseColorPicture pic = render_false_color(map, scale);
  write_png_bytes(path, pic.width, pic.height, 3, pic.rgb.data());
}

FalseColorPicture render_side_by_side(const Image& left, const Image& right,
                                      const FalseColorScale& scale,
                                      const std::string& left_caption,
                                      const std::string& right_caption) {
  return compose({&left, &right}, {left_caption, right_caption}, scale);
}

std::vector<unsigned char> side_by_side(const Image& left, const Image& right,
                                        const FalseColorScale& scale, int* out_width_px,
                                        int* out_height_px, const std::string& left_caption,
                                        const std::string& right_caption) {
  FalseColorPicture pic = render_side_by_side(left, right, scale, left_caption, right_caption);
  if (out_width_px) *out_width_px = pic.width;
  if (out_height_px) *out_height_px = pic.height;
  return std::move(pic.rgb);
}

void write_side_by_side_png(const std::string& path, const Image& left, const Image& right,
                            const FalseColorScale& scale, const std::string& left_caption,
                            const std::string& right_caption) {
  const FalseColorPicture pic =
      render_side_by_side(left, right, scale, left_caption, right_caption);
  write_png_bytes(path, pic.width, pic.height, 3, pic.rgb.data());
}

}  // namespace fdof
